//! Runs: a run folder with its typed configuration ([`Run`], here), the one
//! loop that trains a seed of it to the end (`seed.rs`:
//! [`Run::train_seed`]), its held-out evaluation and summary
//! (`evaluation.rs`), and what a caller gives and is told while seeds train
//! (`progress.rs`); [`crate::train_all`] trains many (run, seed) pairs in
//! parallel, which `lunarlab train` and `lunarlab reproduce` both use.

mod evaluation;
mod events;
mod pause;
mod progress;
mod schedule;
mod seed;

use crate::demos::{self, load_demos};
pub use evaluation::{RunEvaluation, RunSummary, SeedMetrics, EVALUATION};
pub use events::TENSORBOARD_MARKS;
pub use pause::PAUSE_VAR;
pub use progress::{
    in_parallel, jobs_for, threads_per_seed, Budget, Ended, Progress, Quiet, SeedProgress,
    Snapshot, Task, TrainOptions,
};
pub use schedule::{expected_cost, train_all};
pub use seed::best_check;

use lunarlab_env::seeds::MAX_RUN_SEED;
use std::path::{Path, PathBuf};

use lunarlab_episode::EpisodeLog;
use lunarlab_runs::{
    FileLock, Manifest, RunDir, SeedResult, ValidationRow, CONFIG, MANIFEST, RUN_FORMAT, SEED_LOCK,
};

use crate::trainer::checkpoint_path;
use crate::{RunConfig, Select, TrainError, Trainer};

/// The table of validation checks in a seed folder.
const VALIDATION_ROWS: &str = "validation";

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
        let demos = load_demos(&config.agent)?;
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
        if let Some((_, record)) = &demos {
            demos::write_record(&dir, record)?;
        }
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
