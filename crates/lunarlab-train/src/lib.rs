//! One training seam for every lunarlab agent, between the agent crates
//! (`lunarlab-tabular`, `lunarlab-dqn`) and their users (the command line,
//! `lunarlab-reproduce`'s reproduction, scripts):
//!
//! * [`RunConfig`]: a run's configuration, parsed once into typed values
//!   ([`AgentConfig`] and [`StopRule`]) by [`resolve`] from a preset, a file
//!   and overrides, in one vocabulary for both families;
//! * [`Trainer`]: what every family implements (one episode, checkpoints,
//!   the greedy policy, a discrete agent's Q-values);
//! * [`Run`]: a run folder with its configuration, and [`Run::train_seed`],
//!   the one loop that trains a seed to its end, checkpoints, resumes bit
//!   for bit and evaluates on held-out episodes; [`Run::train`] trains all
//!   of a run's seeds and writes its summary; [`train_all`] runs many
//!   (run, seed) pairs in parallel, in the caller's order (longest first by
//!   [`expected_cost`]), sharing the cores among the seeds still running.
//!
//! ```no_run
//! use lunarlab_train::{resolve, Existing, Origin, Overrides, Quiet, Run, TrainOptions};
//!
//! let config = resolve(&Overrides { preset: Some("dqn-heuristic"), ..Overrides::default() })?;
//! let run = Run::create("runs/dqn-h".as_ref(), &config, &[0, 1], &Origin::default(), Existing::Refuse)?;
//! let options = TrainOptions { checkpoint_every: 50, eval_episodes: 100, interrupted: &|| false, progress: &Quiet, threads_per_seed: 1 };
//! let summary = run.train(2, &options)?.expect("not interrupted");
//! for result in &summary.per_seed {
//!     println!("seed {}: {:.1}", result.seed, result.evaluation.metrics.average_score.mean);
//! }
//! # Ok::<(), lunarlab_train::TrainError>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod config;
mod demos;
mod error;
mod run;
mod trainer;

pub use config::{
    family_of, leading_comment, preset, resolve, AgentConfig, Family, Log, Overrides, Protocol,
    Race, RunConfig, Select, StopKind, StopRule, Validation, ALGORITHMS, PRESETS,
};
pub use demos::{load_demos, DemosRecord, DEMOS_RECORD};
pub use error::TrainError;
pub use run::{
    best_check, check_seeds, default_out, in_parallel, jobs_for, parse_seeds, threads_per_seed,
    Budget, Busy, Ended, Existing, Origin, Progress, Quiet, Run, RunEvaluation, RunSummary,
    SeedMetrics, SeedProgress, Snapshot, Task, TrainOptions, EVALUATION, PAUSE_VAR,
    TENSORBOARD_MARKS,
};
pub use run::{expected_cost, train_all};
pub use trainer::{action_values_at, checkpoint_path, Trainer, CHECKPOINT_FILE};
