//! Progress for long jobs: an indicatif bar per seed on a terminal, plain
//! periodic lines otherwise (CI logs), behind `lunarlab_train::Progress`;
//! a job of many seeds (`reproduce`) adds one overall line on top and,
//! off a terminal, prints only that line now and then and each seed's last.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use lunarlab_train::{Budget, SeedProgress, Snapshot};

/// Off a terminal, how often the overall line is printed.
const OVERALL_LINE_EVERY: Duration = Duration::from_secs(60);

/// Off a terminal, how often a seed's line is printed (jobs without an
/// overall line).
const SEED_LINE_EVERY: Duration = Duration::from_secs(10);

/// The bars of a job with several seeds.
pub struct Progress {
    bars: Option<MultiProgress>,
    started: Instant,
    /// The overall line: its bar on a terminal, or when it was last printed.
    overall: Option<Overall>,
}

/// The overall line's display.
enum Overall {
    Bar(ProgressBar),
    Printed(std::sync::Mutex<Option<Instant>>),
}

/// One seed's bar (or its plain-line reporter).
struct SeedBar {
    bar: Option<ProgressBar>,
    /// Whether the bar counts env steps (an env-step budget) or episodes.
    in_steps: bool,
    /// Off a terminal, print periodic lines (not when an overall line does).
    lines: bool,
    label: String,
    started: Instant,
    last_line: Instant,
}

impl Progress {
    /// Bars on a terminal, plain lines when stderr is not one.
    pub fn new() -> Progress {
        let bars = std::io::stderr()
            .is_terminal()
            .then(|| MultiProgress::with_draw_target(ProgressDrawTarget::stderr_with_hz(8)));
        Progress {
            bars,
            started: Instant::now(),
            overall: None,
        }
    }

    /// Bars (or lines) with one overall line on top, told by
    /// [`Progress::overall`].
    pub fn with_overall() -> Progress {
        let mut progress = Progress::new();
        progress.overall = Some(match &progress.bars {
            Some(bars) => {
                let bar = bars.add(ProgressBar::new_spinner());
                bar.set_style(
                    ProgressStyle::with_template("{elapsed_precise} {wide_msg}")
                        .expect("a valid template"),
                );
                Overall::Bar(bar)
            }
            None => Overall::Printed(std::sync::Mutex::new(None)),
        });
        progress
    }

    /// Shows the overall line: on its bar, or off a terminal printed at most
    /// every [`OVERALL_LINE_EVERY`] (so a CI log gets a line a minute).
    pub fn overall(&self, line: &str) {
        match &self.overall {
            Some(Overall::Bar(bar)) => bar.set_message(line.to_string()),
            Some(Overall::Printed(last)) => {
                let mut last = last.lock().unwrap_or_else(|e| e.into_inner());
                if last.is_none_or(|t| t.elapsed() >= OVERALL_LINE_EVERY) {
                    eprintln!(
                        "[{:.0?}] {line}",
                        Duration::from_secs(self.elapsed().as_secs())
                    );
                    *last = Some(Instant::now());
                }
            }
            None => {}
        }
    }

    /// Ends the overall line's bar.
    pub fn finish_overall(&self) {
        if let Some(Overall::Bar(bar)) = &self.overall {
            bar.finish_and_clear();
        }
    }

    /// Time since the job started.
    pub fn elapsed(&self) -> Duration {
        self.started.elapsed()
    }
}

/// No bars, but notes (a seed waiting for another process) on stderr: a
/// Slurm task's log.
pub struct NotesOnly;

impl lunarlab_train::Progress for NotesOnly {
    fn seed(&self, label: &str, budget: Budget) -> Box<dyn SeedProgress> {
        lunarlab_train::Quiet.seed(label, budget)
    }

    fn note(&self, label: &str, message: &str) {
        eprintln!("lunarlab: {label}: {message}");
    }
}

impl lunarlab_train::Progress for Progress {
    /// Above the bars on a terminal, a plain line otherwise.
    fn note(&self, label: &str, message: &str) {
        let line = format!("{label}: {message}");
        match &self.bars {
            Some(bars) if bars.println(&line).is_ok() => {}
            _ => eprintln!("{line}"),
        }
    }

    fn seed(&self, label: &str, budget: Budget) -> Box<dyn SeedProgress> {
        let (length, unit) = match budget {
            Budget::Episodes(n) => (n, "ep"),
            Budget::EnvSteps(n) => (n, "steps"),
        };
        let bar = self.bars.as_ref().map(|bars| {
            let bar = bars.add(ProgressBar::new(length));
            bar.set_style(
                ProgressStyle::with_template(&format!(
                    "{{prefix:>14}} {{bar:24.cyan/blue}} {{pos:>5}}/{{len}} {unit}  {{msg}}  {{elapsed_precise}} (ETA {{eta}})",
                ))
                .expect("a valid template")
                .progress_chars("=> "),
            );
            bar.set_prefix(label.to_string());
            bar
        });
        Box::new(SeedBar {
            bar,
            in_steps: matches!(budget, Budget::EnvSteps(_)),
            lines: self.overall.is_none(),
            label: label.to_string(),
            started: Instant::now(),
            last_line: Instant::now(),
        })
    }
}

impl SeedProgress for SeedBar {
    /// Shows the latest numbers (plain lines at most every
    /// [`SEED_LINE_EVERY`], and none under an overall line).
    fn update(&mut self, s: &Snapshot) {
        let rate = s.env_steps as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        let validation = s
            .validation
            .map_or(String::new(), |v| format!(", validation {v:.1}"));
        let msg = format!(
            "{} steps, {:.0} steps/s, mean100 {:.1}, eps {:.3}{validation}",
            s.env_steps, rate, s.mean_100, s.epsilon
        );
        match &self.bar {
            Some(bar) => {
                bar.set_position(if self.in_steps {
                    s.env_steps
                } else {
                    s.episode
                });
                bar.set_message(msg);
            }
            None if self.lines && self.last_line.elapsed() >= SEED_LINE_EVERY => {
                eprintln!("{}: episode {}: {msg}", self.label, s.episode);
                self.last_line = Instant::now();
            }
            None => {}
        }
    }

    fn finish(&mut self, message: &str) {
        match &self.bar {
            Some(bar) => bar.finish_with_message(message.to_string()),
            None => eprintln!("{}: {message}", self.label),
        }
    }
}
