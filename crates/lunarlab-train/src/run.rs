//! Runs: a run folder with its typed configuration ([`Run`]), the one loop
//! that trains a seed of it to the end ([`Run::train_seed`]), and the one
//! way to train many (run, seed) pairs in parallel ([`train_all`]), which
//! `lunarlab train` and `lunarlab reproduce` both use.

use lunarlab_env::seeds::{EVAL_SEED_BASE, MAX_RUN_SEED, VALIDATION_SEED_BASE};
use std::path::{Path, PathBuf};

use lunarlab_episode::{first_reached, EpisodeLog, TrailingMean};
use lunarlab_eval::{
    evaluate, evaluate_while, EvalConfig, Evaluation, MetricsAcross, PaperMetrics,
};
use lunarlab_runs::{
    FileLock, Manifest, RunDir, SeedResult, ValidationRow, CONFIG, MANIFEST, RESULT, RUN_FORMAT,
    SEED_LOCK,
};
use serde::Serialize;

use crate::trainer::{checkpoint_path, CHECKPOINT_FILE};
use crate::{RunConfig, Select, StopKind, TrainError, Trainer};

/// The file of a run's latest evaluation ([`Run::evaluate_and_record`]).
pub const EVALUATION: &str = "eval.json";

/// Seeds trained at once: `requested`, or one per core, and never more
/// than there are seeds.
pub fn jobs_for(requested: Option<usize>, seeds: usize) -> usize {
    requested
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, seeds.max(1))
}

/// The table of validation checks in a seed folder.
const VALIDATION_ROWS: &str = "validation";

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
    /// Tells, once, something about seed `label` that is not progress
    /// (that it waits for another process); ignored unless shown.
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

/// How a seed's training ended.
pub enum Ended {
    /// Trained (or found finished) and evaluated.
    Done(Box<SeedResult>),
    /// Interrupted: a checkpoint was written.
    Interrupted,
}

/// What to do with a run folder that already exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Existing {
    /// Refuse to touch it (`lunarlab train` without `--force`).
    Refuse,
    /// Delete it and start over (`--force`).
    Replace,
    /// Keep it if it holds this configuration, so finished seeds are reused
    /// and unfinished ones resume (`lunarlab reproduce`); one of another
    /// configuration is replaced if `replace_other`, refused otherwise.
    KeepSame {
        /// Replace a folder of another configuration.
        replace_other: bool,
    },
}

/// What [`Run::train_seed`] does with a seed that another process is
/// training (holds its `train.lock`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Busy {
    /// Wait until it is free, telling the progress display once, then go on
    /// from where the other left it (a seed it finished is reused). What a
    /// run does unless told otherwise, so that a reproduction beside Slurm
    /// tasks of the same folders trains nothing twice.
    Wait,
    /// Fail with [`TrainError::SeedBusy`], naming the holder (`lunarlab
    /// train` without `--wait`).
    Refuse,
}

/// How often a waiting trainer tries the lock again (and asks whether it
/// was interrupted).
const BUSY_POLL: std::time::Duration = std::time::Duration::from_millis(500);

/// Who asked for a run, for its manifest.
#[derive(Debug, Clone, Default)]
pub struct Origin {
    /// The training preset the configuration started from.
    pub preset: Option<String>,
    /// The command line.
    pub command: Vec<String>,
    /// The lunarlab version and git commit that made it.
    pub version: (String, String),
}

/// The "episodes to 200" every seed result records, whatever its stop
/// rule: the first trailing 100-episode mean training return of 200.
const TO_200: (usize, f64) = (100, 200.0);

/// Checks a run's seeds before anything is written: at least one, each
/// below 2^32, none twice (two trainers in one seed folder would clash).
pub fn check_seeds(seeds: &[u64]) -> Result<(), TrainError> {
    if seeds.is_empty() {
        return Err(TrainError::Seeds(String::new()));
    }
    if let Some(&seed) = seeds.iter().find(|&&s| s >= MAX_RUN_SEED) {
        return Err(TrainError::SeedRange(seed));
    }
    let mut sorted = seeds.to_vec();
    sorted.sort_unstable();
    match sorted.windows(2).find(|w| w[0] == w[1]) {
        Some(twice) => Err(TrainError::SeedTwice(twice[0])),
        None => Ok(()),
    }
}

/// Parses `0..5` (0 to 4), `1,3,7` or `4`, and checks every seed.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, TrainError> {
    let bad = || TrainError::Seeds(text.to_string());
    let number = |s: &str| s.trim().parse::<u64>().map_err(|_| bad());
    let seeds: Vec<u64> = match text.split_once("..") {
        Some((a, b)) => {
            let (first, end) = (number(a)?, number(b)?);
            // Checked before the range is made, so a huge one is an error,
            // not an allocation.
            if end > MAX_RUN_SEED {
                return Err(TrainError::SeedRange(end - 1));
            }
            (first..end).collect()
        }
        None => text.split(',').map(number).collect::<Result<_, _>>()?,
    };
    if seeds.is_empty() {
        return Err(bad());
    }
    check_seeds(&seeds)?;
    Ok(seeds)
}

/// A run folder and its configuration, parsed once when it is opened.
#[derive(Debug, Clone)]
pub struct Run {
    dir: RunDir,
    manifest: Manifest,
    config: RunConfig,
    busy: Busy,
}

impl Run {
    /// Makes (or, as `existing` says, reuses) the run folder at `path` for
    /// `config` trained on `seeds`. Seeds are checked before anything is
    /// written.
    pub fn create(
        path: &Path,
        config: &RunConfig,
        seeds: &[u64],
        origin: &Origin,
        existing: Existing,
    ) -> Result<Run, TrainError> {
        check_seeds(seeds)?;
        if let Existing::KeepSame { replace_other } = existing {
            if path.join(MANIFEST).exists() {
                match Run::open(path) {
                    Ok(mut run) if run.config == *config => {
                        if run.manifest.seeds != seeds {
                            run.manifest.seeds = seeds.to_vec();
                            run.dir.write_toml(MANIFEST, &run.manifest)?;
                        }
                        return Ok(run);
                    }
                    // Another configuration, an older format, or a folder
                    // that no longer parses: all replaced when asked to.
                    _ if replace_other => {}
                    Ok(_) => return Err(TrainError::OtherConfig(path.to_path_buf())),
                    Err(err) => return Err(err),
                }
            }
        }
        // Only a reproduction's own folders are remade when they lack a
        // manifest (a crash left them half-made); `train` never deletes a
        // folder unless told to.
        let replace = match existing {
            Existing::Refuse => false,
            Existing::Replace | Existing::KeepSame { .. } => true,
        };
        if replace {
            refuse_busy_seeds(path)?;
        }
        let dir = RunDir::create(path, replace)?;
        let manifest = Manifest {
            format: RUN_FORMAT,
            algo: config.agent.algorithm().to_string(),
            heuristic: config.agent.heuristic_mode().to_string(),
            preset: origin.preset.clone(),
            seeds: seeds.to_vec(),
            lunarlab_version: origin.version.0.clone(),
            git_commit: origin.version.1.clone(),
            command: origin.command.clone(),
        };
        let config_path = dir.path().join(CONFIG);
        lunarlab_io::write_atomic(&config_path, config.to_toml().as_bytes()).map_err(|source| {
            TrainError::Write {
                path: config_path,
                source,
            }
        })?;
        dir.write_toml(MANIFEST, &manifest)?;
        Ok(Run {
            dir,
            manifest,
            config: config.clone(),
            busy: Busy::Wait,
        })
    }

    /// Opens the run at `path`: its manifest and configuration, parsed and
    /// validated. A folder of an older format is refused with the command
    /// that retrains it.
    pub fn open(path: &Path) -> Result<Run, TrainError> {
        let dir = RunDir::open(path)?;
        let manifest = dir.manifest()?;
        check_seeds(&manifest.seeds)?;
        if manifest.format != RUN_FORMAT {
            return Err(TrainError::OldRun {
                path: path.to_path_buf(),
                format: manifest.format,
                retrain: retrain_command(path, &manifest),
            });
        }
        let config_path = path.join(CONFIG);
        let text = std::fs::read_to_string(&config_path).map_err(|source| TrainError::Read {
            path: config_path.clone(),
            source,
        })?;
        let config = RunConfig::from_toml(&text, &config_path.display().to_string())?;
        Ok(Run {
            dir,
            manifest,
            config,
            busy: Busy::Wait,
        })
    }

    /// The run, doing `busy` with a seed another process trains
    /// ([`Busy::Wait`] unless told).
    pub fn when_busy(self, busy: Busy) -> Run {
        Run { busy, ..self }
    }

    /// The folder.
    pub fn dir(&self) -> &RunDir {
        &self.dir
    }

    /// The folder's path.
    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// The manifest.
    pub fn manifest(&self) -> &Manifest {
        &self.manifest
    }

    /// The configuration.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// The run's seeds.
    pub fn seeds(&self) -> &[u64] {
        &self.manifest.seeds
    }

    /// A seed's training log.
    pub fn log(&self, seed: u64) -> Result<Vec<EpisodeLog>, TrainError> {
        Ok(self.dir.read_log(seed)?)
    }

    /// A seed's `result.json`, if it finished (one that does not parse is
    /// taken for unfinished, and trained again).
    pub fn result(&self, seed: u64) -> Option<SeedResult> {
        self.dir.read_result(seed).ok().flatten()
    }

    /// The saved agent of one seed, as evaluation uses it: the latest state
    /// (the final one once it finished), acting with its best-validated
    /// policy if the run selects that one and has checked it. A finished
    /// seed's files are checked first against the sizes and checksums its
    /// `result.json` recorded, and refused if they changed; a `result.json`
    /// that does not parse is refused too, since it may have recorded them.
    pub fn load_seed(&self, seed: u64) -> Result<Box<dyn Trainer>, TrainError> {
        if !self.manifest.seeds.contains(&seed) {
            return Err(TrainError::NoSeed {
                path: self.path().to_path_buf(),
                seed,
                seeds: self.manifest.seeds.clone(),
            });
        }
        if let Some(result) = self.dir.read_result(seed)? {
            self.dir.verify_exports(seed, &result)?;
        }
        let seed_dir = self.path().join(format!("seed-{seed}"));
        let mut trainer = self.config.agent.resume(&checkpoint_path(&seed_dir))?;
        let best = seed_dir.join(trainer.best_file());
        if self.config.validation.select == Select::BestValidated && best.exists() {
            trainer.load_policy(&best)?;
        }
        Ok(trainer)
    }

    /// A seed's validation checks so far (none if the run does not
    /// validate).
    pub fn validation(&self, seed: u64) -> Result<Vec<ValidationRow>, TrainError> {
        let path = self
            .path()
            .join(format!("seed-{seed}"))
            .join(format!("{VALIDATION_ROWS}.jsonl"));
        if !path.exists() {
            return Ok(Vec::new());
        }
        Ok(self.dir.read_rows(seed, VALIDATION_ROWS)?)
    }

    /// Evaluates one seed's saved agent on `episodes` held-out episodes
    /// from reset seed `seed_base`, acting with `epsilon`.
    pub fn evaluate_seed(
        &self,
        seed: u64,
        episodes: usize,
        seed_base: u64,
        epsilon: f64,
    ) -> Result<Evaluation, TrainError> {
        if epsilon != 0.0 && self.config.agent.family() == crate::Family::Dqn {
            return Err(TrainError::GreedyOnly(epsilon));
        }
        let agent = self.load_seed(seed)?;
        evaluate_agent(agent.as_ref(), &self.config, episodes, seed_base, epsilon)
    }

    /// The summary of a finished run, from its seeds' results, written to
    /// `summary.json`.
    pub fn summarise(&self, per_seed: Vec<SeedResult>) -> Result<RunSummary, TrainError> {
        let summary = RunSummary {
            algo: self.manifest.algo.clone(),
            heuristic: self.manifest.heuristic.clone(),
            seeds: per_seed.len(),
            eval_episodes_per_seed: per_seed.first().map_or(0, |r| r.evaluation.episodes.len()),
            metrics: MetricsAcross::of(per_seed.iter().map(|r| &r.evaluation.metrics)),
            per_seed,
        };
        self.dir.write_json("summary.json", &summary)?;
        Ok(summary)
    }

    /// Evaluates every seed's saved agent (see [`Run::evaluate_seed`]) and
    /// aggregates the paper's four metrics across them.
    pub fn evaluate(
        &self,
        episodes: usize,
        seed_base: u64,
        epsilon: f64,
    ) -> Result<RunEvaluation, TrainError> {
        let per_seed = self
            .seeds()
            .iter()
            .map(|&seed| {
                let metrics = self
                    .evaluate_seed(seed, episodes, seed_base, epsilon)?
                    .metrics;
                Ok(SeedMetrics { seed, metrics })
            })
            .collect::<Result<Vec<_>, TrainError>>()?;
        Ok(RunEvaluation {
            episodes_per_seed: episodes,
            first_seed: seed_base,
            epsilon,
            metrics: MetricsAcross::of(per_seed.iter().map(|s| &s.metrics)),
            per_seed,
        })
    }

    /// Evaluates every seed as [`Run::evaluate`] does and records the
    /// result in the run's `eval.json` (what `lunarlab eval` and Python's
    /// `lunarlab.evaluate` do).
    pub fn evaluate_and_record(
        &self,
        episodes: usize,
        seed_base: u64,
        epsilon: f64,
    ) -> Result<RunEvaluation, TrainError> {
        let report = self.evaluate(episodes, seed_base, epsilon)?;
        self.dir.write_json(EVALUATION, &report)?;
        Ok(report)
    }

    /// Trains every seed of the run, `jobs` at a time (see [`crate::train_all`]),
    /// and writes its summary: what `lunarlab train` and Python's
    /// `lunarlab.train` do. `None` if an interrupt stopped it (every
    /// unfinished seed has written a checkpoint).
    pub fn train(
        &self,
        jobs: usize,
        options: &TrainOptions,
    ) -> Result<Option<RunSummary>, TrainError> {
        let tasks: Vec<Task> = self
            .seeds()
            .iter()
            .map(|&seed| Task {
                run: self,
                seed,
                label: format!("seed {seed}"),
            })
            .collect();
        match crate::train_all(&tasks, jobs, options)? {
            Some(results) => self.summarise(results).map(Some),
            None => Ok(None),
        }
    }

    /// Trains seed `seed` to the end of its budget or stop rule (resuming
    /// from its checkpoint if there is one), evaluates it on held-out
    /// episodes and writes `seed-N/result.json`, with the size and checksum
    /// of each file the agent is loaded from. A seed whose `result.json`
    /// exists with `eval_episodes` evaluation episodes is returned as it is,
    /// so finished work is never redone; one evaluated on another number is
    /// evaluated again.
    ///
    /// The seed's `train.lock` is held from before its checkpoint is read
    /// until its result is written, so two processes never train one seed
    /// at once; if another holds it, this one waits or refuses as the run's
    /// [`Busy`] says. Interrupted while waiting, it returns
    /// [`Ended::Interrupted`] having written nothing.
    pub fn train_seed(
        &self,
        seed: u64,
        label: &str,
        options: &TrainOptions,
    ) -> Result<Ended, TrainError> {
        self.train_seed_sharing(seed, label, options, &|| options.threads_per_seed)
    }

    /// [`Run::train_seed`] with the learner's threads asked of `threads`
    /// before every episode, so that a seed the others leave alone takes the
    /// cores they freed ([`train_all`]).
    pub(crate) fn train_seed_sharing(
        &self,
        seed: u64,
        label: &str,
        options: &TrainOptions,
        threads: &dyn Fn() -> usize,
    ) -> Result<Ended, TrainError> {
        let finished = |done: &SeedResult| done.evaluation.episodes.len() == options.eval_episodes;
        // A finished seed is read without the lock: nothing is written.
        if let Some(done) = self.result(seed).filter(finished) {
            return Ok(Ended::Done(Box::new(done)));
        }
        let Some(_lock) = self.lock_seed(seed, label, options)? else {
            return Ok(Ended::Interrupted);
        };
        // The process waited for may have finished it meanwhile.
        if let Some(done) = self.result(seed).filter(finished) {
            return Ok(Ended::Done(Box::new(done)));
        }
        let mut state = self.resume_or_start(seed)?;
        let mut bar = options.progress.seed(label, self.bar_budget());
        if !self.train_to_stop(&mut state, bar.as_mut(), options, threads)? {
            return Ok(Ended::Interrupted);
        }
        let result = self.finish_seed(&mut state, options.eval_episodes)?;
        bar.finish(&done_message(&result));
        Ok(Ended::Done(Box::new(result)))
    }

    /// Seed `seed` as its checkpoint left it, with its logs and validation
    /// checks cut back to the checkpoint's episode; a fresh start if it has
    /// no checkpoint.
    fn resume_or_start(&self, seed: u64) -> Result<SeedState, TrainError> {
        let dir = self.dir.seed_dir(seed)?;
        let checkpoint = checkpoint_path(&dir);
        if !checkpoint.exists() {
            return Ok(SeedState {
                seed,
                trainer: self.config.agent.start(seed)?,
                dir,
                log: Vec::new(),
                checks: Vec::new(),
            });
        }
        let trainer = self.config.agent.resume(&checkpoint)?;
        let mut log = self.log(seed)?;
        let done = trainer.episodes_done();
        if log.len() < done as usize {
            return Err(TrainError::ShortLog {
                path: dir,
                rows: log.len(),
                episodes: done as usize,
            });
        }
        // The logs are written before the checkpoint, so after a crash
        // between them they may be ahead: cut back to the checkpoint.
        log.truncate(done as usize);
        let mut checks = self.validation(seed)?;
        checks.retain(|c| c.episode <= done);
        Ok(SeedState {
            seed,
            trainer,
            dir,
            log,
            checks,
        })
    }

    /// What a seed's progress bar runs to: env steps under that stop rule,
    /// episodes under any other.
    fn bar_budget(&self) -> Budget {
        let stop = self.config.stop;
        match stop.rule {
            StopKind::EnvSteps => Budget::EnvSteps(stop.env_steps),
            _ => Budget::Episodes(self.config.agent.episodes()),
        }
    }

    /// Whether `state` has reached the episode budget or the run's stop
    /// rule, `stop_mean` being the trailing mean that rule's window takes.
    fn stop_reached(&self, state: &SeedState, stop_mean: &TrailingMean) -> bool {
        let stop = self.config.stop;
        let (trainer, checks) = (state.trainer.as_ref(), &state.checks);
        trainer.episodes_done() >= self.config.agent.episodes()
            || match stop.rule {
                StopKind::Budget => false,
                StopKind::Paper => stop_mean.reached(stop.threshold),
                StopKind::EnvSteps => trainer.env_steps() >= stop.env_steps,
                StopKind::Validated => {
                    checks.len() >= stop.checks
                        && checks[checks.len() - stop.checks..]
                            .iter()
                            .all(|c| c.score >= stop.threshold)
                }
            }
    }

    /// Trains episode after episode until the stop rule, validating every
    /// `validation.every` episodes and writing a checkpoint after each check
    /// and every `options.checkpoint_every` episodes. `false` if an
    /// interrupt stopped it (a checkpoint was written).
    fn train_to_stop(
        &self,
        state: &mut SeedState,
        bar: &mut dyn SeedProgress,
        options: &TrainOptions,
        threads: &dyn Fn() -> usize,
    ) -> Result<bool, TrainError> {
        let validation = self.config.validation;
        let mut mean_100 = TrailingMean::new(TO_200.0);
        let mut stop_mean = TrailingMean::new(self.config.stop.window);
        for row in &state.log {
            mean_100.push(row.score);
            stop_mean.push(row.score);
        }
        while !self.stop_reached(state, &stop_mean) {
            if (options.interrupted)() {
                self.save(state)?;
                bar.finish(&format!(
                    "interrupted at episode {}, checkpoint written",
                    state.trainer.episodes_done()
                ));
                return Ok(false);
            }
            let trainer = &mut state.trainer;
            trainer.set_threads(threads());
            let row = trainer
                .train_episode()
                .map_err(|source| TrainError::Episode {
                    seed: state.seed,
                    episode: trainer.episodes_done() + 1,
                    source: Box::new(source),
                })?;
            let epsilon = row.epsilon;
            mean_100.push(row.score);
            stop_mean.push(row.score);
            state.log.push(row);
            let done = state.trainer.episodes_done();
            // A check is always followed by a checkpoint, so a best policy
            // written by a check that a crash then loses is written again,
            // the same, when the resumed run reaches it.
            let check_due = validation.is_on() && done.is_multiple_of(validation.every);
            if check_due {
                self.validate(state)?;
                if let Some(check) = state.checks.last() {
                    state.trainer.validated(check.score);
                }
            }
            bar.update(&Snapshot {
                episode: done,
                env_steps: state.trainer.env_steps(),
                mean_100: mean_100.mean(),
                epsilon,
                validation: state.checks.last().map(|c| c.score),
            });
            if check_due || done.is_multiple_of(options.checkpoint_every.max(1)) {
                self.save(state)?;
            }
        }
        Ok(true)
    }

    /// Ends a trained seed: a last validation check if the last episode had
    /// none, a last checkpoint, the selected weights (the final or the
    /// best-validated ones) evaluated on `eval_episodes` held-out episodes
    /// and written as the model file, and `result.json`.
    fn finish_seed(
        &self,
        state: &mut SeedState,
        eval_episodes: usize,
    ) -> Result<SeedResult, TrainError> {
        let validation = self.config.validation;
        let done = state.trainer.episodes_done();
        if validation.is_on() && state.checks.last().map(|c| c.episode) != Some(done) {
            self.validate(state)?;
        }
        self.save(state)?;
        let (seed, seed_dir, trainer) = (state.seed, &state.dir, &mut state.trainer);
        let selected = match validation.select {
            Select::Final => None,
            Select::BestValidated => {
                trainer.load_policy(&seed_dir.join(trainer.best_file()))?;
                best_check(&state.checks).copied()
            }
        };
        // The model file holds the weights that are evaluated.
        trainer.save_model(seed_dir)?;
        let best = trainer.best_file();
        let exports: Vec<&str> = std::iter::once(CHECKPOINT_FILE)
            .chain(trainer.model_file())
            .chain(seed_dir.join(best).exists().then_some(best))
            .collect();
        let exports = self.dir.digests(seed, &exports)?;
        let evaluation = evaluate_agent(
            trainer.as_ref(),
            &self.config,
            eval_episodes,
            EVAL_SEED_BASE,
            0.0,
        )?;
        let result = SeedResult {
            seed,
            episodes: trainer.episodes_done(),
            env_steps: trainer.env_steps(),
            solved_at: first_reached(&state.log, TO_200.0, TO_200.1),
            selected,
            exports,
            evaluation,
        };
        self.dir
            .write_json(format!("seed-{seed}/{RESULT}"), &result)?;
        Ok(result)
    }

    /// Takes seed `seed`'s lock, waiting for it (telling `options.progress`
    /// once) or refusing as [`Run::when_busy`] said; `None` if interrupted
    /// while waiting.
    fn lock_seed(
        &self,
        seed: u64,
        label: &str,
        options: &TrainOptions,
    ) -> Result<Option<FileLock>, TrainError> {
        let mut told = false;
        loop {
            let holder = match self.dir.try_lock_seed(seed)? {
                Ok(lock) => return Ok(Some(lock)),
                Err(holder) => holder,
            };
            let lock = self.path().join(format!("seed-{seed}")).join(SEED_LOCK);
            if self.busy == Busy::Refuse {
                return Err(TrainError::SeedBusy {
                    seed,
                    run: self.path().to_path_buf(),
                    holder,
                    lock,
                });
            }
            if !told {
                options.progress.note(
                    label,
                    &format!(
                        "seed {seed} of {} is being trained by {holder} (lock {}); waiting for it",
                        self.path().display(),
                        lock.display()
                    ),
                );
                told = true;
            }
            if (options.interrupted)() {
                return Ok(None);
            }
            std::thread::sleep(BUSY_POLL);
        }
    }

    /// One greedy check on the validation episodes; a new best score saves
    /// the policy as the seed's best. With `[validation.race]` the check
    /// races the best full check so far and may stop early (see
    /// [`crate::Race`]); the first check has nothing to race and plays
    /// every episode. The best is recomputed from the checks, so a resumed
    /// run races exactly as an uninterrupted one.
    fn validate(&self, state: &mut SeedState) -> Result<(), TrainError> {
        let (trainer, seed_dir, checks) = (state.trainer.as_ref(), &state.dir, &mut state.checks);
        let validation = self.config.validation;
        let eval = EvalConfig {
            episodes: validation.episodes,
            seed_base: VALIDATION_SEED_BASE,
            env: self.config.agent.env(),
        };
        let race = validation
            .race
            .zip(best_check(checks))
            .map(|(race, best)| (race, self.config.race_target(best.score)));
        let mut scores = Vec::with_capacity(validation.episodes);
        let played = evaluate_while(trainer.policy(0.0).as_mut(), &eval, |episodes| {
            let Some((race, target)) = race else {
                return true;
            };
            scores.extend(episodes[scores.len()..].iter().map(|e| e.score));
            !race.stops(&scores, validation.episodes, target)
        })?;
        let count = played.episodes.len();
        let row = ValidationRow {
            episode: trainer.episodes_done(),
            env_steps: trainer.env_steps(),
            score: played.metrics.average_score.mean,
            success: played.metrics.probability_of_success.mean,
            played: (count < validation.episodes).then_some(count as u32),
            steps: Some(played.episodes.iter().map(|e| u64::from(e.length)).sum()),
        };
        if row.is_full() && best_check(checks).is_none_or(|best| row.score > best.score) {
            trainer.save_policy(&seed_dir.join(trainer.best_file()))?;
        }
        checks.push(row);
        Ok(())
    }

    /// Writes the logs, then the checkpoint. In that order a crash between
    /// them leaves logs that are ahead of the checkpoint, which resuming
    /// cuts back, never behind it.
    fn save(&self, state: &SeedState) -> Result<(), TrainError> {
        let seed = state.seed;
        self.dir.write_log(seed, &state.log)?;
        if self.config.validation.is_on() {
            self.dir.write_rows(seed, VALIDATION_ROWS, &state.checks)?;
        }
        state
            .trainer
            .save_checkpoint(&checkpoint_path(&self.dir.seed_dir(seed)?))
    }
}

/// One seed while it trains: its trainer, folder, episode log and
/// validation checks, which [`Run::save`] writes together.
struct SeedState {
    seed: u64,
    trainer: Box<dyn Trainer>,
    dir: PathBuf,
    log: Vec<EpisodeLog>,
    checks: Vec<ValidationRow>,
}

/// A finished seed's last progress line: its episodes, evaluation, and
/// which weights were evaluated if not the final ones.
fn done_message(result: &SeedResult) -> String {
    let m = &result.evaluation.metrics;
    let chosen = match &result.selected {
        Some(c) => format!(
            " (weights of episode {}, validation {:.1})",
            c.episode, c.score
        ),
        None => String::new(),
    };
    format!(
        "done: {} episodes; eval score {:.1}, success {:.2}{chosen}",
        result.episodes, m.average_score.mean, m.probability_of_success.mean
    )
}

/// The full check with the best score (the first of equals): the one
/// whose policy a run that selects its best-validated weights is evaluated
/// with. A check that racing stopped early is never the best: its score is
/// over its first episodes only.
pub fn best_check(checks: &[ValidationRow]) -> Option<&ValidationRow> {
    checks
        .iter()
        .filter(|c| c.is_full())
        .fold(None, |best: Option<&ValidationRow>, c| match best {
            Some(b) if b.score >= c.score => Some(b),
            _ => Some(c),
        })
}

/// What a finished run amounts to (`summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// The algorithm.
    pub algo: String,
    /// The heuristic's mode.
    pub heuristic: String,
    /// Seeds trained.
    pub seeds: usize,
    /// Held-out episodes each seed was evaluated on.
    pub eval_episodes_per_seed: usize,
    /// The four metrics across seeds.
    #[serde(flatten)]
    pub metrics: MetricsAcross,
    /// Each seed's result.
    pub per_seed: Vec<SeedResult>,
}

/// One seed's metrics in a [`RunEvaluation`].
#[derive(Debug, Clone, Serialize)]
pub struct SeedMetrics {
    /// The run seed.
    pub seed: u64,
    /// The paper's four metrics over its held-out episodes.
    pub metrics: PaperMetrics,
}

/// Every seed of a run evaluated on the same held-out episodes (what
/// `lunarlab eval` prints and writes to `eval.json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunEvaluation {
    /// Held-out episodes per seed.
    pub episodes_per_seed: usize,
    /// Reset seed of the first.
    pub first_seed: u64,
    /// The agents' exploration while evaluated.
    pub epsilon: f64,
    /// Each seed's metrics.
    pub per_seed: Vec<SeedMetrics>,
    /// The four metrics across seeds.
    #[serde(flatten)]
    pub metrics: MetricsAcross,
}

/// Plays `episodes` held-out episodes with `agent` in its configuration's
/// environment.
fn evaluate_agent(
    agent: &dyn Trainer,
    config: &RunConfig,
    episodes: usize,
    seed_base: u64,
    epsilon: f64,
) -> Result<Evaluation, TrainError> {
    let eval = EvalConfig {
        episodes,
        seed_base,
        env: config.agent.env(),
    };
    let mut policy = agent.policy(epsilon);
    Ok(evaluate(policy.as_mut(), &eval)?)
}

/// Refuses to replace the run folder at `path` while a process trains one
/// of its seeds (it would go on writing into a folder that is no longer
/// its run). A seed whose training starts between this check and the
/// removal is not caught: replacing is a deliberate act on a folder its
/// owner is not using.
fn refuse_busy_seeds(path: &Path) -> Result<(), TrainError> {
    let Ok(entries) = std::fs::read_dir(path) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(seed) = name
            .to_str()
            .and_then(|n| n.strip_prefix("seed-"))
            .and_then(|n| n.parse::<u64>().ok())
        else {
            continue;
        };
        let lock = entry.path().join(SEED_LOCK);
        if !lock.is_file() {
            continue;
        }
        let taken = FileLock::try_acquire(&lock).map_err(|source| TrainError::Write {
            path: lock.clone(),
            source,
        })?;
        if let Err(holder) = taken {
            return Err(TrainError::ReplaceBusy {
                run: path.to_path_buf(),
                seed,
                holder,
                lock,
            });
        }
    }
    Ok(())
}

/// How to make an old run folder again in this build's format: the
/// command that made it (as its manifest recorded it) with `--force`, or,
/// without one, the `train` command of its preset or algorithm.
fn retrain_command(path: &Path, manifest: &Manifest) -> String {
    if !manifest.command.is_empty() {
        return format!(
            "{} --force\n(renamed keys: max_episodes is episodes, target_rule is algorithm, \
             [shaping] is [heuristic], max_episode_steps is env.max_episode_steps)",
            manifest.command.join(" ")
        );
    }
    let from = match &manifest.preset {
        Some(preset) => format!("--preset {preset}"),
        None => format!(
            "--algo {} --heuristic {}",
            manifest.algo, manifest.heuristic
        ),
    };
    let seeds: Vec<String> = manifest.seeds.iter().map(u64::to_string).collect();
    format!(
        "lunarlab train {from} --seeds {} --out '{}' --force",
        seeds.join(","),
        path.display()
    )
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

/// The default run folder of a configuration: `runs/<preset or algorithm>`.
pub fn default_out(config: &RunConfig, preset: Option<&str>) -> PathBuf {
    PathBuf::from("runs").join(preset.unwrap_or(config.agent.algorithm()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_parse_as_ranges_lists_or_one() {
        assert_eq!(parse_seeds("0..3").unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_seeds("4, 7").unwrap(), vec![4, 7]);
        assert_eq!(parse_seeds("9").unwrap(), vec![9]);
        assert!(parse_seeds("3..3").is_err());
        assert!(parse_seeds("x").is_err());
        let err = parse_seeds("5000000000").unwrap_err().to_string();
        assert!(err.contains("5000000000") && err.contains("2^32"), "{err}");
        assert!(parse_seeds(&(MAX_RUN_SEED - 1).to_string()).is_ok());
    }
}
