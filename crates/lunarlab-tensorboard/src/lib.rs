//! TensorBoard event files, as TensorBoard, SB3 and CleanRL read and
//! write them: a file `events.out.tfevents.*` of TFRecord records (the
//! data's length as a little-endian u64, the masked CRC32C of those 8
//! bytes, the data, the masked CRC32C of the data), each holding one
//! `tensorflow.Event` protobuf. The first record is the file version
//! (`brain.Event:2`); each later one holds scalars (`Summary.Value` with a
//! tag and a `simple_value`) at one step.
//!
//! [`EventWriter`] writes scalars and tells the file's length once
//! flushed, so that a run that resumes from a checkpoint can cut the file
//! back to what it held then ([`EventWriter::resume`]); [`read_events`]
//! reads a file back, checking every CRC.

mod event;

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

pub use event::{Event, Summary, Value};
use prost::Message;

/// What the first record of every event file says.
pub const FILE_VERSION: &str = "brain.Event:2";

/// The CRC of TFRecord framing: CRC32C, rotated right by 15 bits and
/// offset by a constant, as TensorFlow's `crc32c::Mask` does.
pub fn masked_crc(data: &[u8]) -> u32 {
    let crc = crc32c::crc32c(data);
    crc.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// `data` framed as one TFRecord record.
pub fn record(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(data.len() + 16);
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
    out
}

/// Seconds since the Unix epoch, as events record their wall time.
fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// An event file being written: one run's scalars.
#[derive(Debug)]
pub struct EventWriter {
    file: BufWriter<File>,
    path: PathBuf,
    len: u64,
}

impl EventWriter {
    /// Creates a new event file in `dir` (made if missing), named
    /// `events.out.tfevents.<unix seconds>.<host>.<pid>` as TensorFlow
    /// names them, holding the file-version record.
    pub fn create(dir: &Path) -> io::Result<EventWriter> {
        std::fs::create_dir_all(dir)?;
        let wall_time = now();
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .ok()
            .map(|h| h.trim().to_string())
            .filter(|h| !h.is_empty() && !h.contains(['/', '\\']))
            .unwrap_or_else(|| "lunarlab".to_string());
        let name = format!(
            "events.out.tfevents.{}.{host}.{}",
            wall_time as u64,
            std::process::id()
        );
        let path = dir.join(name);
        let file = File::create(&path)?;
        let mut writer = EventWriter {
            file: BufWriter::new(file),
            path,
            len: 0,
        };
        writer.write(&Event {
            wall_time,
            step: 0,
            file_version: Some(FILE_VERSION.to_string()),
            summary: None,
        })?;
        Ok(writer)
    }

    /// Opens the event file at `path` to append to it, cut back to its
    /// first `len` bytes (the length [`EventWriter::flush`] told when the
    /// run's checkpoint was written), so that what was written after that
    /// checkpoint is written once, again, by the resumed run. A file
    /// shorter than `len` is an error: it lost records.
    pub fn resume(path: &Path, len: u64) -> io::Result<EventWriter> {
        let mut file = OpenOptions::new().read(true).write(true).open(path)?;
        let found = file.metadata()?.len();
        if found < len {
            return Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                format!(
                    "{} holds {found} bytes, fewer than the {len} recorded at the checkpoint",
                    path.display()
                ),
            ));
        }
        file.set_len(len)?;
        file.seek(SeekFrom::Start(len))?;
        Ok(EventWriter {
            file: BufWriter::new(file),
            path: path.to_path_buf(),
            len,
        })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one event.
    pub fn write(&mut self, event: &Event) -> io::Result<()> {
        let framed = record(&event.encode_to_vec());
        self.file.write_all(&framed)?;
        self.len += framed.len() as u64;
        Ok(())
    }

    /// Writes scalars (tag, value) at `step`, stamped with the time now,
    /// as one event.
    pub fn scalars(&mut self, step: u64, scalars: &[(&str, f32)]) -> io::Result<()> {
        let value = scalars
            .iter()
            .map(|&(tag, value)| Value {
                tag: tag.to_string(),
                simple_value: Some(value),
            })
            .collect();
        self.write(&Event {
            wall_time: now(),
            step: i64::try_from(step).unwrap_or(i64::MAX),
            file_version: None,
            summary: Some(Summary { value }),
        })
    }

    /// Writes out what is buffered and returns the file's length: every
    /// record written so far is then in the file.
    pub fn flush(&mut self) -> io::Result<u64> {
        self.file.flush()?;
        Ok(self.len)
    }
}

/// The events of an event file's bytes, every length and data CRC checked;
/// an error names the record that is torn or corrupt.
pub fn read_events(bytes: &[u8]) -> io::Result<Vec<Event>> {
    let bad = |at: usize, what: &str| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("record at byte {at}: {what}"),
        )
    };
    let mut events = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let header = bytes
            .get(at..at + 12)
            .ok_or_else(|| bad(at, "torn header"))?;
        let (len, crc) = header.split_at(8);
        if masked_crc(len).to_le_bytes() != crc {
            return Err(bad(at, "length CRC mismatch"));
        }
        let len = usize::try_from(u64::from_le_bytes(len.try_into().expect("8 bytes")))
            .map_err(|_| bad(at, "length out of range"))?;
        let data = bytes
            .get(at + 12..at + 12 + len)
            .ok_or_else(|| bad(at, "torn data"))?;
        let crc = bytes
            .get(at + 12 + len..at + 16 + len)
            .ok_or_else(|| bad(at, "torn data CRC"))?;
        if masked_crc(data).to_le_bytes() != crc {
            return Err(bad(at, "data CRC mismatch"));
        }
        events.push(Event::decode(data).map_err(|e| bad(at, &e.to_string()))?);
        at += 16 + len;
    }
    Ok(events)
}

/// The scalars of events, as (tag, step, value), in file order.
pub fn scalars(events: &[Event]) -> Vec<(String, i64, f32)> {
    events
        .iter()
        .filter_map(|e| e.summary.as_ref().map(|s| (e.step, s)))
        .flat_map(|(step, s)| {
            s.value
                .iter()
                .filter_map(move |v| v.simple_value.map(|x| (v.tag.clone(), step, x)))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Made with TensorBoard 2.21's own `RecordWriter` and `event_pb2`:
    /// the file-version event at wall time 1700000000.25, then
    /// `episode/return` = -123.5 at step 1234, wall time 1700000001.5.
    const FIXTURE: &[u8] = include_bytes!("../tests/fixtures/two-events.tfevents");

    fn fixture_events() -> [Event; 2] {
        [
            Event {
                wall_time: 1_700_000_000.25,
                step: 0,
                file_version: Some(FILE_VERSION.into()),
                summary: None,
            },
            Event {
                wall_time: 1_700_000_001.5,
                step: 1234,
                file_version: None,
                summary: Some(Summary {
                    value: vec![Value {
                        tag: "episode/return".into(),
                        simple_value: Some(-123.5),
                    }],
                }),
            },
        ]
    }

    #[test]
    fn records_are_framed_as_tensorboard_frames_them() {
        let ours: Vec<u8> = fixture_events()
            .iter()
            .flat_map(|e| record(&e.encode_to_vec()))
            .collect();
        assert_eq!(ours, FIXTURE);
        // The header of the first record: length 24 and its masked CRC.
        assert_eq!(
            &FIXTURE[..12],
            &[24, 0, 0, 0, 0, 0, 0, 0, 0xa3, 0x7f, 0x4b, 0x22]
        );
        assert_eq!(read_events(FIXTURE).unwrap(), fixture_events());
    }

    #[test]
    fn a_corrupt_or_torn_record_is_refused() {
        let mut corrupt = FIXTURE.to_vec();
        corrupt[40] ^= 1;
        let err = read_events(&corrupt).unwrap_err().to_string();
        assert!(err.contains("CRC"), "{err}");
        let err = read_events(&FIXTURE[..FIXTURE.len() - 2]).unwrap_err();
        assert!(err.to_string().contains("torn"), "{err}");
    }

    #[test]
    fn resuming_cuts_the_file_back_to_the_recorded_length() {
        let dir = std::env::temp_dir().join(format!("lunarlab-tb-{}", std::process::id()));
        let mut writer = EventWriter::create(&dir).unwrap();
        writer.scalars(10, &[("a", 1.0), ("b", 2.0)]).unwrap();
        let mark = writer.flush().unwrap();
        writer.scalars(20, &[("a", 3.0)]).unwrap();
        writer.flush().unwrap();
        let path = writer.path().to_path_buf();
        drop(writer);
        let mut again = EventWriter::resume(&path, mark).unwrap();
        again.scalars(20, &[("a", 4.0)]).unwrap();
        assert!(again.flush().unwrap() > mark);
        let events = read_events(&std::fs::read(&path).unwrap()).unwrap();
        assert_eq!(events[0].file_version.as_deref(), Some(FILE_VERSION));
        let found = scalars(&events);
        let want = [("a", 10, 1.0), ("b", 10, 2.0), ("a", 20, 4.0)];
        let want: Vec<_> = want
            .iter()
            .map(|&(t, s, v)| (t.to_string(), s, v))
            .collect();
        assert_eq!(found, want);
        assert!(EventWriter::resume(&path, 1 << 20).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
