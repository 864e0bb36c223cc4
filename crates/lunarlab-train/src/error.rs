//! [`TrainError`]: what can go wrong between a configuration and a trained,
//! evaluated run. Each message says what this layer knows (the key, the
//! file, the value); the cause is its `source()`, never repeated.

use std::path::PathBuf;

use thiserror::Error;

/// An error of configuration, run folders or training.
#[derive(Debug, Error)]
pub enum TrainError {
    /// No preset has this name.
    #[error("unknown preset {0:?}; `lunarlab presets` lists them")]
    UnknownPreset(String),
    /// No algorithm has this name.
    #[error("unknown algorithm {name}; choose one of {choices}")]
    UnknownAlgorithm {
        /// The name given.
        name: String,
        /// The algorithms there are.
        choices: String,
    },
    /// The configuration does not say which algorithm to train.
    #[error("{0} names no algorithm: give --algo NAME, or --preset NAME (`lunarlab presets` lists them)")]
    NoAlgorithm(String),
    /// `--algo` names an algorithm of another family than the preset's.
    #[error("--algo {algo} does not fit preset {preset} (a {family} preset)")]
    PresetFamily {
        /// The `--algo` value.
        algo: String,
        /// The preset.
        preset: String,
        /// The preset's family.
        family: &'static str,
    },
    /// Text that should be TOML is not, or does not fit its table.
    #[error("{origin} is not a valid configuration: {message}")]
    Toml {
        /// Where the text came from.
        origin: String,
        /// The parser's message (it names the line and key).
        message: String,
    },
    /// A `--set` assignment is malformed.
    #[error("--set {key}: {reason}")]
    Set {
        /// The key (or the whole assignment, if it has no `=`).
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// A configuration is invalid; the cause names the key and value.
    #[error("{origin}")]
    Invalid {
        /// Where the configuration came from (its file, or its sources).
        origin: String,
        /// What is wrong.
        source: Box<TrainError>,
    },
    /// A run-level value is out of range.
    #[error("invalid config: {0}")]
    Range(lunarlab_env::ConfigError),
    /// `--protocol` names no protocol.
    #[error("--protocol {0}: choose paper or lunarlab")]
    Protocol(String),
    /// `--seeds` does not parse.
    #[error("--seeds {0:?}: expected a range like 0..5, a list like 1,3,7, or one seed")]
    Seeds(String),
    /// A seed is given twice.
    #[error("run seed {0} is given twice; each seed trains once")]
    SeedTwice(u64),
    /// Exploration asked of an agent that only acts greedily.
    #[error(
        "--epsilon {0}: the deep and continuous agents are evaluated greedily; epsilon applies to the tabular agents"
    )]
    GreedyOnly(f64),
    /// Per-action values asked of an agent of continuous actions.
    #[error("{0} acts in a continuous action space: it has a critic of (s, a), not one value per discrete action (Q-value surfaces are for the tabular and DQN agents)")]
    NoActionValues(&'static str),
    /// A run seed is out of range.
    #[error("run seed {0} is out of range: run seeds must be below 2^32")]
    SeedRange(u64),
    /// A run has no such seed.
    #[error("{path} has no seed {seed}; its seeds are {seeds:?}")]
    NoSeed {
        /// The run folder.
        path: PathBuf,
        /// The seed asked for.
        seed: u64,
        /// The run's seeds.
        seeds: Vec<u64>,
    },
    /// A seed's TensorBoard marks have none for the state it resumes from.
    #[error("{marks} records no length of the TensorBoard event file for episode {episodes} with {checks} validation checks, where the checkpoint resumes; remove it to write the steps from here on to a new event file")]
    NoTensorboardMark {
        /// The seed's `tensorboard.json`.
        marks: PathBuf,
        /// Episodes the checkpoint had trained.
        episodes: u64,
        /// Validation checks it had made.
        checks: usize,
    },
    /// A run folder of an older format.
    #[error("{path} was made by an older lunarlab (run folder format {format}; this build reads format {}); train it again with\n  {retrain}", lunarlab_runs::RUN_FORMAT)]
    OldRun {
        /// The run folder.
        path: PathBuf,
        /// Its format.
        format: u32,
        /// The command that retrains it.
        retrain: String,
    },
    /// A run folder holds another configuration than the one asked for.
    #[error("{0} holds a run of another configuration (made with another preset?); give another --out, or --force to retrain it")]
    OtherConfig(PathBuf),
    /// Another process is training the seed (and this one does not wait).
    #[error("seed {seed} of {run} is being trained by {holder} (lock {lock}); wait for it, or pass --wait")]
    SeedBusy {
        /// The seed.
        seed: u64,
        /// The run folder.
        run: PathBuf,
        /// Who holds the seed's lock.
        holder: lunarlab_runs::Holder,
        /// The lock file.
        lock: PathBuf,
    },
    /// A run folder cannot be replaced while a process trains one of its
    /// seeds.
    #[error("cannot replace {run}: seed {seed} is being trained by {holder} (lock {lock}); stop it first, or give another --out")]
    ReplaceBusy {
        /// The run folder.
        run: PathBuf,
        /// The seed.
        seed: u64,
        /// Who holds the seed's lock.
        holder: lunarlab_runs::Holder,
        /// The lock file.
        lock: PathBuf,
    },
    /// A checkpoint was trained with another configuration.
    #[error("{0} was written with another configuration than the run's config.toml")]
    CheckpointConfig(PathBuf),
    /// A seed's log has fewer episodes than its checkpoint.
    #[error("{path}: the log has {rows} episodes but the checkpoint {episodes}")]
    ShortLog {
        /// The seed folder.
        path: PathBuf,
        /// Rows in the log.
        rows: usize,
        /// Episodes in the checkpoint.
        episodes: usize,
    },
    /// The pause hook's variable is not a number of episodes.
    #[error("{var}={value:?}: expected a number of episodes from 1 (a testing hook: unset it to train without pausing)")]
    PauseVar {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
    },
    /// Training one episode failed.
    #[error("seed {seed}, episode {episode}")]
    Episode {
        /// The seed.
        seed: u64,
        /// The episode (from 1).
        episode: u64,
        /// Why.
        source: Box<TrainError>,
    },
    /// A file could not be read.
    #[error("cannot read {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A file could not be written.
    #[error("cannot write {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The demonstrations of `guide.demos` were refused.
    #[error("guide.demos = {path:?}")]
    Demos {
        /// The file, as the configuration gives it.
        path: String,
        /// Why.
        source: Box<lunarlab_demos::DemosError>,
    },
    /// The file of `guide.demos` holds fewer episodes than `guide.demo_episodes`.
    #[error("guide.demo_episodes = {want}, but guide.demos = {path:?} holds only {have} episodes")]
    FewDemos {
        /// The file.
        path: String,
        /// Its episodes.
        have: usize,
        /// `guide.demo_episodes`.
        want: u32,
    },
    /// The file of `guide.demos` changed since the run began.
    #[error("guide.demos = {path:?} changed since the run began (sha256 {recorded} in {record}, {now} now); restore it, or retrain with --force")]
    DemosChanged {
        /// The file.
        path: String,
        /// The run folder's record of it.
        record: PathBuf,
        /// Its digest when the run began.
        recorded: String,
        /// Its digest now.
        now: String,
    },
    /// The tabular crate's error.
    #[error(transparent)]
    Tabular(#[from] lunarlab_tabular::TabularError),
    /// The DQN crate's error.
    #[error(transparent)]
    Dqn(#[from] lunarlab_dqn::DqnError),
    /// The continuous agents' crate's error.
    #[error(transparent)]
    Continuous(#[from] lunarlab_ac::AcError),
    /// The network code's error (a weights file that cannot be used).
    #[error(transparent)]
    Nn(#[from] lunarlab_nn::NnError),
    /// The environment's error.
    #[error(transparent)]
    Env(#[from] lunarlab_env::EnvError),
    /// A run folder's error.
    #[error(transparent)]
    Run(#[from] lunarlab_runs::RunError),
}
