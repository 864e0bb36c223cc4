//! Writes training-log rows ([`EpisodeLog`]) as CSV or JSON lines.

use std::io::Write;

use crate::EpisodeLog;

/// The two log formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogFormat {
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object per line.
    JsonLines,
}

/// The CSV header, in the order of [`EpisodeLog`]'s fields.
pub const CSV_HEADER: &str = "episode,seed,score,shaped_return,length,fuel,terminal_reward,epsilon,alpha,heuristic_weight,greedy_ties,tiles";

/// Writes log rows to any writer; floats in their shortest round-trip form,
/// so the same run always gives the same bytes.
pub struct LogWriter<W: Write> {
    out: W,
    format: LogFormat,
    header_written: bool,
}

impl<W: Write> LogWriter<W> {
    /// A writer of `format` rows to `out` (the CSV header goes out with the
    /// first row).
    pub fn new(out: W, format: LogFormat) -> LogWriter<W> {
        LogWriter {
            out,
            format,
            header_written: false,
        }
    }

    /// Writes one row.
    pub fn write(&mut self, row: &EpisodeLog) -> std::io::Result<()> {
        match self.format {
            LogFormat::JsonLines => {
                serde_json::to_writer(&mut self.out, row)?;
                writeln!(self.out)
            }
            LogFormat::Csv => {
                if !self.header_written {
                    writeln!(self.out, "{CSV_HEADER}")?;
                    self.header_written = true;
                }
                writeln!(
                    self.out,
                    "{},{},{},{},{},{},{},{},{},{},{},{}",
                    row.episode,
                    row.seed,
                    row.score,
                    row.shaped_return,
                    row.length,
                    row.fuel,
                    row.terminal_reward,
                    row.epsilon,
                    row.alpha,
                    row.heuristic_weight,
                    row.greedy_ties,
                    row.tiles
                )
            }
        }
    }

    /// Flushes and returns the writer.
    pub fn into_inner(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}
