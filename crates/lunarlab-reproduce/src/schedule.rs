//! How a reproduction uses the machine: every seed of every stage in one
//! queue, the longest first by [`lunarlab_train::expected_cost`] (the
//! stages do not depend on each other's training, so they overlap and only
//! the whole plan has a tail, made of its shortest seeds), and one overall
//! progress line with each stage's ETA from that cost model, scaled by the
//! time the finished work took.

use std::sync::mpsc::{channel, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use lunarlab_train::{Budget, Progress, SeedProgress, Snapshot};

use lunarlab_paper::Stage;

/// One seed to train, as the schedule sees it.
#[derive(Debug, Clone)]
pub struct Job {
    /// Its progress label (unique in the plan).
    pub label: String,
    /// Its stage.
    pub stage: Stage,
    /// Its expected cost, in seconds on one core.
    pub cost: f64,
    /// Already trained (found finished, it costs nothing).
    pub done: bool,
}

/// The order seeds start in: unfinished ones by expected cost, longest
/// first (ties keep the plan's order, so the order is deterministic), then
/// the finished ones, which cost nothing.
pub fn longest_first(jobs: &[Job]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by(|&a, &b| {
        let key = |j: &Job| (j.done, -j.cost);
        key(&jobs[a])
            .partial_cmp(&key(&jobs[b]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    order
}

/// How much the cost model's own scale weighs in the ETA's rate, in
/// seconds of expected cost: measured work outweighs it after a minute or
/// two.
const PRIOR_SECONDS: f64 = 60.0;

/// Where one seed stands.
#[derive(Debug, Clone, Copy, Default)]
struct Standing {
    started: Option<Instant>,
    finished: Option<Instant>,
    /// The fraction of its budget done, from its latest snapshot.
    fraction: f64,
}

/// The seeds in queue order and where each stands.
struct State {
    jobs: Vec<Job>,
    standing: Vec<Standing>,
}

/// A stage's place in the overall progress.
#[derive(Debug, Clone, PartialEq)]
pub struct StageEta {
    /// The stage.
    pub stage: Stage,
    /// Its seeds, and how many of them are done.
    pub seeds: usize,
    /// Done so far.
    pub done: usize,
    /// Seconds until its last seed is expected to finish.
    pub eta: f64,
}

/// Seconds from now until each of `remaining` (expected seconds left of
/// each seed, in queue order, the running ones first) finishes when `jobs`
/// train at once, each starting on the first free one: list scheduling,
/// as [`lunarlab_train::train_all`] does.
pub fn finish_times(remaining: &[f64], jobs: usize) -> Vec<f64> {
    let mut free = vec![0.0_f64; jobs.max(1)];
    remaining
        .iter()
        .map(|&r| {
            let (i, _) = free
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .expect("at least one job");
            free[i] += r;
            free[i]
        })
        .collect()
}

impl State {
    /// Seconds of measured time per second of expected cost: the time the
    /// seeds took so far over the cost of the work they did, starting from
    /// the cost model's 1 with the weight of [`PRIOR_SECONDS`] (a seed's
    /// first episodes are short and make no updates, so the first seconds
    /// alone would promise far too early an end).
    fn rate(&self, now: Instant) -> f64 {
        let (mut took, mut cost) = (0.0, 0.0);
        for (job, s) in self.jobs.iter().zip(&self.standing) {
            if let Some(start) = s.started {
                took += s
                    .finished
                    .unwrap_or(now)
                    .duration_since(start)
                    .as_secs_f64();
                cost += job.cost * s.fraction;
            }
        }
        (took + PRIOR_SECONDS) / (cost + PRIOR_SECONDS)
    }

    /// Every stage with seeds to train, with its ETA, and the ETA of all.
    fn etas(&self, jobs: usize, now: Instant) -> (Vec<StageEta>, f64) {
        let rate = self.rate(now);
        let open: Vec<usize> = (0..self.jobs.len())
            .filter(|&i| !self.jobs[i].done && self.standing[i].finished.is_none())
            .collect();
        // The running seeds hold a job each; the queue follows.
        let (running, queued): (Vec<usize>, Vec<usize>) = open
            .iter()
            .partition(|&&i| self.standing[i].started.is_some());
        let order: Vec<usize> = running.into_iter().chain(queued).collect();
        let remaining: Vec<f64> = order
            .iter()
            .map(|&i| self.jobs[i].cost * (1.0 - self.standing[i].fraction).max(0.0) * rate)
            .collect();
        let ends = finish_times(&remaining, jobs);
        let mut stages = Vec::new();
        for stage in Stage::ALL {
            let of: Vec<usize> = (0..self.jobs.len())
                .filter(|&i| self.jobs[i].stage == stage)
                .collect();
            if of.is_empty() {
                continue;
            }
            let done = of
                .iter()
                .filter(|&&i| self.jobs[i].done || self.standing[i].finished.is_some())
                .count();
            let eta = order
                .iter()
                .zip(&ends)
                .filter(|(&i, _)| self.jobs[i].stage == stage)
                .map(|(_, &e)| e)
                .fold(0.0, f64::max);
            stages.push(StageEta {
                stage,
                seeds: of.len(),
                done,
                eta,
            });
        }
        (stages, ends.iter().copied().fold(0.0, f64::max))
    }
}

/// "3m10s", "45s".
pub fn duration(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        format!("{s}s")
    }
}

/// The overall progress line: every seed, then each stage still training
/// with its ETA.
pub fn overall_line(stages: &[StageEta], all: f64) -> String {
    let seeds: usize = stages.iter().map(|s| s.seeds).sum();
    let done: usize = stages.iter().map(|s| s.done).sum();
    let mut line = format!("all: {done}/{seeds} seeds, ETA {}", duration(all));
    for s in stages.iter().filter(|s| s.done < s.seeds) {
        line.push_str(&format!(
            "; {}: {}/{}, ETA {}",
            s.stage.name(),
            s.done,
            s.seeds,
            duration(s.eta)
        ));
    }
    line
}

/// The tracker behind the overall line: a [`Progress`] that records when
/// each seed starts, how far it is and when it ends, and passes everything
/// on to the display it wraps.
pub struct Tracker<'a> {
    inner: &'a dyn Progress,
    state: Arc<Mutex<State>>,
    started: Instant,
}

/// One seed's display, wrapped.
struct Tracked {
    inner: Box<dyn SeedProgress>,
    state: Arc<Mutex<State>>,
    index: usize,
    budget: Budget,
}

impl<'a> Tracker<'a> {
    /// A tracker of `jobs` (in queue order) in front of `inner`.
    pub fn new(jobs: Vec<Job>, inner: &'a dyn Progress) -> Tracker<'a> {
        let standing = vec![Standing::default(); jobs.len()];
        Tracker {
            inner,
            state: Arc::new(Mutex::new(State { jobs, standing })),
            started: Instant::now(),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Each stage's ETA and the overall one, now.
    pub fn etas(&self, jobs: usize) -> (Vec<StageEta>, f64) {
        self.lock().etas(jobs, Instant::now())
    }

    /// Seconds from the start of training until the last seed of `stage`
    /// finished (0 if they were all trained before), once all have.
    pub fn stage_seconds(&self, stage: Stage) -> Option<f64> {
        let state = self.lock();
        let mut last = 0.0_f64;
        for (job, s) in state.jobs.iter().zip(&state.standing) {
            if job.stage != stage || job.done {
                continue;
            }
            let finished = s.finished?;
            last = last.max(finished.duration_since(self.started).as_secs_f64());
        }
        Some(last)
    }

    /// Runs `train` while a reporter tells `on_line` the overall line
    /// every `every` (and when it ends), and `on_stage_done` each stage as
    /// its last seed finishes.
    pub fn run<T: Send>(
        &self,
        jobs: usize,
        every: Duration,
        on_line: &(dyn Fn(&str) + Sync),
        on_stage_done: &(dyn Fn(Stage, f64) + Sync),
        train: impl FnOnce() -> T + Send,
    ) -> T {
        let (stop, stopped) = channel::<()>();
        std::thread::scope(|scope| {
            scope.spawn(move || {
                let mut told: Vec<Stage> = Vec::new();
                let mut tell = |final_pass: bool| {
                    let (stages, all) = self.etas(jobs);
                    for s in &stages {
                        if s.done == s.seeds && !told.contains(&s.stage) {
                            told.push(s.stage);
                            on_stage_done(s.stage, self.stage_seconds(s.stage).unwrap_or(0.0));
                        }
                    }
                    if !final_pass {
                        on_line(&overall_line(&stages, all));
                    }
                };
                loop {
                    match stopped.recv_timeout(every) {
                        Err(RecvTimeoutError::Timeout) => tell(false),
                        _ => {
                            tell(true);
                            break;
                        }
                    }
                }
            });
            let value = train();
            drop(stop);
            value
        })
    }
}

impl Progress for Tracker<'_> {
    fn seed(&self, label: &str, budget: Budget) -> Box<dyn SeedProgress> {
        let index = {
            let mut state = self.lock();
            let index = state
                .jobs
                .iter()
                .position(|j| j.label == label)
                .unwrap_or(usize::MAX);
            if let Some(s) = state.standing.get_mut(index) {
                s.started = Some(Instant::now());
            }
            index
        };
        Box::new(Tracked {
            inner: self.inner.seed(label, budget),
            state: Arc::clone(&self.state),
            index,
            budget,
        })
    }
}

impl Tracked {
    fn with(&self, f: impl FnOnce(&mut Standing)) {
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(s) = state.standing.get_mut(self.index) {
            f(s);
        }
    }
}

impl SeedProgress for Tracked {
    fn update(&mut self, snapshot: &Snapshot) {
        let fraction = match self.budget {
            Budget::Episodes(n) => snapshot.episode as f64 / n.max(1) as f64,
            Budget::EnvSteps(n) => snapshot.env_steps as f64 / n.max(1) as f64,
        };
        self.with(|s| s.fraction = fraction.min(1.0));
        self.inner.update(snapshot);
    }

    fn finish(&mut self, message: &str) {
        // An interrupted seed ends its display too: the reproduction stops
        // then, so counting it as finished changes nothing.
        self.with(|s| {
            s.fraction = 1.0;
            s.finished = Some(Instant::now());
        });
        self.inner.finish(message);
    }
}

#[cfg(test)]
mod tests {
    use super::{
        finish_times, longest_first, overall_line, Budget, Job, Progress, Snapshot, Stage, Tracker,
    };

    fn job(label: &str, stage: Stage, cost: f64, done: bool) -> Job {
        Job {
            label: label.into(),
            stage,
            cost,
            done,
        }
    }

    #[test]
    fn the_longest_seeds_start_first_and_finished_ones_last() {
        let jobs = [
            job("tiles", Stage::Tabular, 12.0, false),
            job("dqn s0", Stage::Deep, 30.0, false),
            job("done", Stage::Deep, 99.0, true),
            job("dqn s1", Stage::Deep, 30.0, false),
            job("fig2", Stage::Figure2, 180.0, false),
        ];
        assert_eq!(longest_first(&jobs), vec![4, 1, 3, 0, 2]);
    }

    #[test]
    fn list_scheduling_predicts_each_seeds_end() {
        // Two jobs: 180 on one, then 30 + 30 + 12 on the other.
        assert_eq!(
            finish_times(&[180.0, 30.0, 30.0, 12.0], 2),
            vec![180.0, 30.0, 60.0, 72.0]
        );
        assert_eq!(finish_times(&[5.0, 5.0], 1), vec![5.0, 10.0]);
    }

    #[test]
    fn the_overall_line_gives_every_open_stage_its_eta() {
        let quiet = lunarlab_train::Quiet;
        let jobs = vec![
            job("fig2", Stage::Figure2, 180.0, false),
            job("dqn s0", Stage::Deep, 30.0, false),
            job("dqn s1", Stage::Deep, 30.0, false),
            job("tiles", Stage::Tabular, 12.0, true),
        ];
        let tracker = Tracker::new(jobs, &quiet);
        let (stages, all) = tracker.etas(2);
        assert_eq!(all, 180.0);
        assert_eq!(
            overall_line(&stages, all),
            "all: 1/4 seeds, ETA 3m00s; deep agents (batch 64): 0/2, ETA 1m00s; \
             Figure 2 (batch 1024): 0/1, ETA 3m00s"
        );
        assert_eq!(tracker.stage_seconds(Stage::Tabular), Some(0.0));
        assert_eq!(tracker.stage_seconds(Stage::Deep), None);
        let mut bar = tracker.seed("dqn s0", Budget::Episodes(10));
        bar.update(&Snapshot {
            episode: 5,
            ..Snapshot::default()
        });
        let (stages, _) = tracker.etas(2);
        assert_eq!(stages[1].done, 0);
        bar.finish("done");
        let (stages, _) = tracker.etas(2);
        assert_eq!((stages[1].done, stages[1].seeds), (1, 2));
    }
}
