//! What a caller gives training and is told while it runs: the options, the
//! progress displays, how a seed ended, and the seeds' share of the cores.

use lunarlab_runs::SeedResult;

use super::Run;

/// Live numbers of one seed's training, for progress displays.
#[derive(Debug, Clone, Copy, Default)]
pub struct Snapshot {
    /// Episodes completed.
    pub episode: u64,
    /// Environment steps taken.
    pub env_steps: u64,
    /// Mean return of the last 100 episodes.
    pub mean_100: f64,
    /// Exploration rate of the last episode.
    pub epsilon: f64,
    /// Score of the latest validation check, if the run validates.
    pub validation: Option<f64>,
}

/// What a seed's training runs to, for a progress bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Budget {
    /// This many episodes (or fewer, if a stop rule ends it first).
    Episodes(u64),
    /// This many env steps.
    EnvSteps(u64),
}

/// Where training progress is shown (the command line draws bars).
pub trait Progress: Sync {
    /// A display for one seed, labelled `label`, running to `budget`.
    fn seed(&self, label: &str, budget: Budget) -> Box<dyn SeedProgress>;
    /// Tells something about seed `label` that is not progress (once, that
    /// it waits for another process; that it paused for a test); ignored
    /// unless shown.
    fn note(&self, _label: &str, _message: &str) {}
}

/// One seed's progress display.
pub trait SeedProgress {
    /// Shows the latest numbers.
    fn update(&mut self, snapshot: &Snapshot);
    /// Ends the display with a last line.
    fn finish(&mut self, message: &str);
}

/// No progress shown (scripts, tests).
pub struct Quiet;

impl Progress for Quiet {
    fn seed(&self, _label: &str, _budget: Budget) -> Box<dyn SeedProgress> {
        Box::new(Quiet)
    }
}

impl SeedProgress for Quiet {
    fn update(&mut self, _snapshot: &Snapshot) {}
    fn finish(&mut self, _message: &str) {}
}

/// How seeds are trained, whichever run they belong to.
pub struct TrainOptions<'a> {
    /// Write a checkpoint every this many episodes (and at the end).
    pub checkpoint_every: u64,
    /// Held-out episodes each finished seed is evaluated on.
    pub eval_episodes: usize,
    /// Asked between episodes; `true` checkpoints and stops (Ctrl-C).
    pub interrupted: &'a (dyn Fn() -> bool + Sync),
    /// Where progress goes.
    pub progress: &'a dyn Progress,
    /// The most threads each seed's learner may use ([`threads_per_seed`]);
    /// [`crate::train_all`] gives a seed fewer while others share the cores. The
    /// results do not depend on it.
    pub threads_per_seed: usize,
}

/// Threads for each of `seeds` seeds trained `jobs` at a time: the cores
/// left over, up to the two a DQN update can use (`--jobs 1` on two cores
/// gives each update both).
pub fn threads_per_seed(jobs: usize, seeds: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    (cores / jobs.clamp(1, seeds.max(1))).clamp(1, 2)
}

/// Seeds trained at once: `requested`, or one per core, and never more
/// than there are seeds.
pub fn jobs_for(requested: Option<usize>, seeds: usize) -> usize {
    requested
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, seeds.max(1))
}

/// How a seed's training ended.
pub enum Ended {
    /// Trained (or found finished) and evaluated.
    Done(Box<SeedResult>),
    /// Interrupted: a checkpoint was written.
    Interrupted,
}

/// Runs `work` on every item with `jobs` threads of a rayon pool, and
/// returns the results in the items' order. Each item is an independent run
/// with its own seed, so the results do not depend on `jobs`.
pub fn in_parallel<T: Sync, R: Send>(
    jobs: usize,
    items: &[T],
    work: impl Fn(&T) -> R + Sync + Send,
) -> Vec<R> {
    use rayon::prelude::*;
    match rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.clamp(1, items.len().max(1)))
        .build()
    {
        Ok(pool) => pool.install(|| items.par_iter().with_max_len(1).map(&work).collect()),
        Err(_) => items.iter().map(work).collect(),
    }
}

/// One seed of one run, to train.
pub struct Task<'a> {
    /// The run.
    pub run: &'a Run,
    /// The seed.
    pub seed: u64,
    /// Its progress label.
    pub label: String,
}
