//! Running the real `lunarlab` binary from the end-to-end tests, to its
//! end or paused for a signal.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use assert_cmd::cargo::CommandCargoExt;

/// The binary cargo built for these tests.
pub fn lunarlab() -> Command {
    Command::cargo_bin("lunarlab").expect("the lunarlab binary is built")
}

/// Runs `lunarlab args` to its end.
pub fn run(args: &[&str]) -> Output {
    lunarlab().args(args).output().expect("lunarlab runs")
}

/// Runs `lunarlab args`, which must succeed; its stdout then its stderr.
pub fn ok(args: &[&str]) -> String {
    let out = run(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "lunarlab {args:?} failed:\n{stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned() + &stderr
}

/// Runs `lunarlab args`, which must fail with an error and no panic; its
/// stderr from the error on (what it printed before failing is dropped).
pub fn fails(args: &[&str]) -> String {
    let out = run(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "lunarlab {args:?} should have failed"
    );
    assert!(
        !stderr.contains("panicked"),
        "lunarlab {args:?} panicked:\n{stderr}"
    );
    let at = stderr
        .find("error: ")
        .unwrap_or_else(|| panic!("lunarlab {args:?}: {stderr}"));
    stderr[at..].to_string()
}

/// The testing hook that pauses every seed after that many episodes until
/// it is interrupted (docs/training.md).
pub const PAUSE_AFTER: &str = "LUNARLAB_PAUSE_AFTER_EPISODES";

/// A `lunarlab` whose seeds pause (see [`paused`]): the process, and its
/// stderr, which a thread reads to the end.
pub struct Paused {
    /// The process.
    pub child: Child,
    stderr: JoinHandle<String>,
}

/// Starts `lunarlab args` with every seed pausing after its episode
/// `episodes`, and returns once one has said it paused: its checkpoint is
/// written and it waits for a signal, so the run cannot end before one.
pub fn paused(args: &[&str], episodes: u64) -> Paused {
    let mut child = lunarlab()
        .args(args)
        .env(PAUSE_AFTER, episodes.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("lunarlab runs");
    let stderr = child.stderr.take().expect("stderr is piped");
    let (told, pause) = mpsc::channel();
    let stderr = std::thread::spawn(move || {
        let mut text = String::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if line.contains("paused after episode") {
                let _ = told.send(());
            }
            text.push_str(&line);
            text.push('\n');
        }
        text
    });
    if pause.recv_timeout(Duration::from_secs(300)).is_err() {
        let _ = child.kill();
        let text = stderr.join().expect("the reader ends");
        panic!("lunarlab {args:?} never paused:\n{text}");
    }
    Paused { child, stderr }
}

impl Paused {
    /// Sends it `signal` (`INT`, `TERM`, `KILL`) with kill(1).
    pub fn signal(&self, signal: &str) {
        let sent = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(self.child.id().to_string())
            .status()
            .expect("kill runs");
        assert!(sent.success(), "kill -{signal} failed");
    }

    /// Waits for it to end: its exit status and all its stderr.
    pub fn finish(mut self) -> (ExitStatus, String) {
        let status = self.child.wait().expect("lunarlab ends");
        (status, self.stderr.join().expect("the reader ends"))
    }
}
