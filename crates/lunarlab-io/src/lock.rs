//! [`FileLock`]: an exclusive advisory lock on a file, held by one process
//! at a time, that names its holder.
//!
//! The lock is the operating system's (`flock` on Unix, through
//! `File::try_lock`), not the file's existence: the OS drops it when its
//! process exits, however it exits, so a lock file left behind by a killed
//! process never blocks anyone. The holder writes its pid and host into the
//! file, only so that whoever is refused can be told who holds it. The file
//! is never deleted or replaced: a process waiting on the old file while a
//! new one took its place would think it holds the lock beside the other.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{self, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Who holds a lock, as its lock file says.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Holder {
    /// The holder's process id, if it has written it yet.
    pub pid: Option<u32>,
    /// The host the holder runs on (locks on a shared file system are seen
    /// from other hosts).
    pub host: Option<String>,
}

impl std::fmt::Display for Holder {
    /// "process 1234 on host h", or "another process" before the holder has
    /// written its name.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.pid {
            Some(pid) => write!(f, "process {pid}")?,
            None => write!(f, "another process")?,
        }
        match &self.host {
            Some(host) => write!(f, " on host {host}"),
            None => Ok(()),
        }
    }
}

/// An exclusive lock on a file, released when dropped (or when the process
/// ends).
#[derive(Debug)]
pub struct FileLock {
    file: File,
    path: PathBuf,
}

impl FileLock {
    /// Takes the lock on `path` (creating the file) if no one holds it, and
    /// writes this process's pid and host into it; `Ok(Err(holder))` if
    /// another open of the file holds it, in this process or another.
    pub fn try_acquire(path: impl AsRef<Path>) -> io::Result<Result<FileLock, Holder>> {
        let path = path.as_ref().to_path_buf();
        // Not truncated on open: the holder's name stays readable to those
        // who are refused.
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => return Ok(Err(read_holder(&mut file)?)),
            Err(TryLockError::Error(err)) => return Err(err),
        }
        file.set_len(0)?;
        file.seek(SeekFrom::Start(0))?;
        let me = format!("pid {}\nhost {}\n", std::process::id(), host_name());
        file.write_all(me.as_bytes())?;
        file.flush()?;
        Ok(Ok(FileLock { file, path }))
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for FileLock {
    /// Empties the file before the lock goes, so that it names no one who
    /// no longer holds it.
    fn drop(&mut self) {
        // Best effort: the lock itself goes with the file handle either way.
        let _ = self.file.set_len(0);
    }
}

/// What the lock file says of its holder. The holder writes its name right
/// after taking the lock, so an empty file is read again a few times before
/// the holder is reported as unnamed.
fn read_holder(file: &mut File) -> io::Result<Holder> {
    let mut text = String::new();
    for _ in 0..20 {
        text.clear();
        file.seek(SeekFrom::Start(0))?;
        file.read_to_string(&mut text)?;
        if !text.is_empty() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let field = |key: &str| {
        text.lines()
            .find_map(|line| line.strip_prefix(key)?.strip_prefix(' '))
            .map(str::trim)
            .filter(|value| !value.is_empty())
    };
    Ok(Holder {
        pid: field("pid").and_then(|pid| pid.parse().ok()),
        host: field("host").map(str::to_string),
    })
}

/// This machine's name, for lock files read from other hosts of a cluster.
fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|name| name.trim().to_string())
        .filter(|name| !name.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok().filter(|n| !n.is_empty()))
        .or_else(|| std::env::var("COMPUTERNAME").ok().filter(|n| !n.is_empty()))
        .unwrap_or_else(|| "unknown".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_lock_names_its_holder_and_is_free_again_once_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("train.lock");
        let held = FileLock::try_acquire(&path).unwrap().unwrap();
        let holder = FileLock::try_acquire(&path).unwrap().unwrap_err();
        assert_eq!(holder.pid, Some(std::process::id()));
        assert_eq!(holder.host, Some(host_name()));
        assert!(
            holder
                .to_string()
                .starts_with(&format!("process {} on host ", std::process::id())),
            "{holder}"
        );
        drop(held);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "");
        let again = FileLock::try_acquire(&path).unwrap().unwrap();
        assert_eq!(again.path(), path);
    }

    #[test]
    fn a_lock_file_left_by_a_dead_holder_does_not_block() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("train.lock");
        std::fs::write(&path, "pid 999999\nhost elsewhere\n").unwrap();
        let lock = FileLock::try_acquire(&path).unwrap().unwrap();
        let text = std::fs::read_to_string(lock.path()).unwrap();
        assert!(
            text.starts_with(&format!("pid {}\n", std::process::id())),
            "{text}"
        );
    }

    #[test]
    fn an_unnamed_holder_is_another_process() {
        let holder = Holder::default();
        assert_eq!(holder.to_string(), "another process");
    }
}
