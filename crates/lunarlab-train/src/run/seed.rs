//! Training one seed of a run to its end: its lock, resuming (or starting),
//! the episode loop with its stop rule and validation checks, and
//! finishing (selection, held-out evaluation, `result.json`).

use lunarlab_env::seeds::{EVAL_SEED_BASE, VALIDATION_SEED_BASE};
use std::path::PathBuf;

use lunarlab_episode::{first_reached, EpisodeLog, TrailingMean};
use lunarlab_eval::{evaluate_while, EvalConfig};
use lunarlab_runs::{FileLock, SeedResult, ValidationRow, RESULT, SEED_LOCK};

use crate::trainer::{checkpoint_path, CHECKPOINT_FILE};
use crate::{Select, StopKind, TrainError, Trainer};

use super::evaluation::evaluate_agent;
use super::events::Scalars;
use super::pause::Pause;
use super::{
    Budget, Busy, Ended, Run, RunSummary, SeedProgress, Snapshot, Task, TrainOptions,
    VALIDATION_ROWS,
};

/// How often a waiting trainer tries the lock again (and asks whether it
/// was interrupted).
const BUSY_POLL: std::time::Duration = std::time::Duration::from_millis(500);

/// The "episodes to 200" every seed result records, whatever its stop
/// rule: the first trailing 100-episode mean training return of 200.
const TO_200: (usize, f64) = (100, 200.0);

/// One seed while it trains: its trainer, folder, episode log and
/// validation checks, which [`Run::save`] writes together.
struct SeedState {
    seed: u64,
    trainer: Box<dyn Trainer>,
    dir: PathBuf,
    log: Vec<EpisodeLog>,
    checks: Vec<ValidationRow>,
    /// The TensorBoard event file, if the run writes one.
    scalars: Option<Scalars>,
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

impl Run {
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
        let pause = Pause::of(label)?;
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
        if !self.train_to_stop(&mut state, bar.as_mut(), options, threads, &pause)? {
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
        let demos = crate::demos::demos_for_run(&self.dir, &self.config.agent)?;
        if !checkpoint.exists() {
            return Ok(SeedState {
                seed,
                trainer: self.config.agent.start_with(seed, demos.as_deref())?,
                dir,
                log: Vec::new(),
                checks: Vec::new(),
                scalars: self.scalars(seed, (0, 0, 0))?,
            });
        }
        let trainer = self
            .config
            .agent
            .resume_with(&checkpoint, demos.as_deref())?;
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
        let scalars = self.scalars(seed, (done, checks.len(), trainer.env_steps()))?;
        Ok(SeedState {
            seed,
            trainer,
            dir,
            log,
            checks,
            scalars,
        })
    }

    /// Seed `seed`'s TensorBoard event file if the run writes one, opened
    /// for the state of (episodes, checks, env steps) it resumes from.
    fn scalars(&self, seed: u64, at: (u64, usize, u64)) -> Result<Option<Scalars>, TrainError> {
        self.config
            .log
            .tensorboard
            .as_deref()
            .map(|dir| Scalars::open(&self.dir, dir, seed, at))
            .transpose()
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
    /// interrupt stopped it (a checkpoint was written). After the episode
    /// `pause` names it writes a checkpoint and waits for the interrupt.
    fn train_to_stop(
        &self,
        state: &mut SeedState,
        bar: &mut dyn SeedProgress,
        options: &TrainOptions,
        threads: &dyn Fn() -> usize,
        pause: &Pause,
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
                return self.interrupt(state, bar);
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
            if let Some(scalars) = &mut state.scalars {
                scalars.episode(&row)?;
            }
            mean_100.push(row.score);
            stop_mean.push(row.score);
            state.log.push(row);
            let done = state.trainer.episodes_done();
            // A check is always followed by a checkpoint, so a best policy
            // written by a check that a crash then loses is written again,
            // the same, when the resumed run reaches it.
            let last_check = state.checks.last().map_or(0, |c| c.env_steps);
            let check_due = validation.due(done, state.trainer.env_steps(), last_check);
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
            let paused = pause.is_due(done);
            if paused || check_due || done.is_multiple_of(options.checkpoint_every.max(1)) {
                self.save(state)?;
            }
            if paused {
                pause.wait(options);
                return self.interrupt(state, bar);
            }
        }
        Ok(true)
    }

    /// Stops an interrupted seed: writes its checkpoint and ends its
    /// display; `false`, as [`Run::train_to_stop`] returns then.
    fn interrupt(
        &self,
        state: &mut SeedState,
        bar: &mut dyn SeedProgress,
    ) -> Result<bool, TrainError> {
        self.save(state)?;
        bar.finish(&format!(
            "interrupted at episode {}, checkpoint written",
            state.trainer.episodes_done()
        ));
        Ok(false)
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
        let race = validation.race.zip(best_check(checks)).map(|(race, best)| {
            let target = self
                .config
                .race_target(best.score, trainer.validation_target());
            (race, target)
        });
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
        if let Some(scalars) = &mut state.scalars {
            scalars.check(&row)?;
        }
        if row.is_full() && best_check(checks).is_none_or(|best| row.score > best.score) {
            trainer.save_policy(&seed_dir.join(trainer.best_file()))?;
        }
        checks.push(row);
        Ok(())
    }

    /// Writes the TensorBoard mark (if the run logs scalars), the logs,
    /// then the checkpoint. In that order a crash between them leaves logs
    /// that are ahead of the checkpoint, which resuming cuts back, never
    /// behind it, and a mark for whichever state it resumes from.
    fn save(&self, state: &mut SeedState) -> Result<(), TrainError> {
        let seed = state.seed;
        if let Some(scalars) = &mut state.scalars {
            let episodes = state.trainer.episodes_done();
            scalars.mark(&self.dir, seed, (episodes, state.checks.len()))?;
        }
        self.dir.write_log(seed, &state.log)?;
        if self.config.validation.is_on() {
            self.dir.write_rows(seed, VALIDATION_ROWS, &state.checks)?;
        }
        state
            .trainer
            .save_checkpoint(&checkpoint_path(&self.dir.seed_dir(seed)?))
    }
}
