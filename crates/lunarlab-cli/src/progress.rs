//! Progress for long jobs: an indicatif bar per seed on a terminal, plain
//! periodic lines otherwise (CI logs), behind `lunarlab_train::Progress`.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use lunarlab_train::{Budget, SeedProgress, Snapshot};

/// The bars of a job with several seeds.
pub struct Progress {
    bars: Option<MultiProgress>,
    started: Instant,
}

/// One seed's bar (or its plain-line reporter).
struct SeedBar {
    bar: Option<ProgressBar>,
    /// Whether the bar counts env steps (an env-step budget) or episodes.
    in_steps: bool,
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
            label: label.to_string(),
            started: Instant::now(),
            last_line: Instant::now(),
        })
    }
}

impl SeedProgress for SeedBar {
    /// Shows the latest numbers (plain lines at most every 10 seconds).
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
            None if self.last_line.elapsed() >= Duration::from_secs(10) => {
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
