//! One face for the two agent families, so `train`, `eval`, `render` and
//! `qsurface` are written once: each method dispatches to the tabular or the
//! DQN crate's own API.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use lunarlab_env::{LunarLander, LunarLanderConfig, Observation};
use lunarlab_eval::{evaluate, EvalConfig, Evaluation, Policy};
use lunarlab_runs::{LogRow, RunDir};
use serde::Serialize;

/// Which crate trains an algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Tile-coded Q-learning, SARSA, Monte Carlo.
    Tabular,
    /// DQN, Double DQN, Clipped Double Q.
    Dqn,
}

/// The `--algo` names, their family and the config value that selects them.
pub const ALGORITHMS: [(&str, Family, &str); 8] = [
    ("q-learning", Family::Tabular, "q-learning"),
    ("sarsa", Family::Tabular, "sarsa"),
    ("mc-first-visit", Family::Tabular, "mc-first-visit"),
    ("mc-every-visit", Family::Tabular, "mc-every-visit"),
    ("dqn", Family::Dqn, "dqn"),
    ("double-dqn", Family::Dqn, "double-dqn"),
    ("double-dqn-paper", Family::Dqn, "double-dqn-paper"),
    ("clipped-dqn", Family::Dqn, "clipped-double-q"),
];

impl Family {
    /// The config key that names the algorithm.
    pub fn algorithm_key(self) -> &'static str {
        match self {
            Family::Tabular => "algorithm",
            Family::Dqn => "target_rule",
        }
    }

    /// The config table that holds the heuristic.
    pub fn heuristic_table(self) -> &'static str {
        match self {
            Family::Tabular => "shaping",
            Family::Dqn => "heuristic",
        }
    }

    /// The episode budget of a resolved configuration: the tabular
    /// `episodes`, or the DQN cap `max_episodes`.
    pub fn episode_budget(self, toml: &str) -> Result<u64> {
        Ok(match self {
            Family::Tabular => {
                lunarlab_tabular::TabularConfig::from_toml_str(toml, "config.toml")?.episodes
            }
            Family::Dqn => lunarlab_dqn::DqnConfig::from_toml_str(toml)?.max_episodes,
        })
    }

    /// Parses and validates a resolved TOML configuration.
    pub fn check_config(self, toml: &str, origin: &str) -> Result<()> {
        match self {
            Family::Tabular => {
                lunarlab_tabular::TabularConfig::from_toml_str(toml, origin)?;
            }
            Family::Dqn => {
                lunarlab_dqn::DqnConfig::from_toml_str(toml).with_context(|| origin.to_string())?;
            }
        }
        Ok(())
    }
}

/// What a training episode reported, for progress and logs.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeInfo {
    /// Return of the episode.
    pub score: f64,
    /// Exploration rate used.
    pub epsilon: f64,
}

/// A seed's training log, rows in the agent crate's own format.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Log {
    /// Tabular rows.
    Tabular(Vec<lunarlab_tabular::EpisodeLog>),
    /// DQN rows.
    Dqn(Vec<lunarlab_dqn::EpisodeLog>),
}

impl Log {
    /// Returns per episode, in order.
    pub fn scores(&self) -> Vec<f64> {
        match self {
            Log::Tabular(rows) => rows.iter().map(|r| r.score).collect(),
            Log::Dqn(rows) => rows.iter().map(|r| r.score).collect(),
        }
    }

    /// The columns both families log, per episode, in order.
    pub fn rows(&self) -> Vec<LogRow> {
        // The two crates' rows are different types with the same fields.
        macro_rules! common {
            ($rows:expr) => {
                $rows
                    .iter()
                    .map(|r| LogRow {
                        score: r.score,
                        length: r.length,
                        fuel: r.fuel,
                        epsilon: r.epsilon,
                        heuristic_weight: r.heuristic_weight,
                    })
                    .collect()
            };
        }
        match self {
            Log::Tabular(rows) => common!(rows),
            Log::Dqn(rows) => common!(rows),
        }
    }

    fn write(&self, run: &RunDir, seed: u64) -> Result<()> {
        match self {
            Log::Tabular(rows) => run.write_log(seed, rows)?,
            Log::Dqn(rows) => run.write_log(seed, rows)?,
        }
        Ok(())
    }

    /// Reads a seed's log back.
    pub fn read(family: Family, run: &RunDir, seed: u64) -> Result<Log> {
        Ok(match family {
            Family::Tabular => Log::Tabular(run.read_log(seed)?),
            Family::Dqn => Log::Dqn(run.read_log(seed)?),
        })
    }
}

/// One seed's training run, of either family.
pub enum SeedRun {
    /// A tabular trainer and its log.
    Tabular(
        Box<lunarlab_tabular::Trainer<LunarLander>>,
        Vec<lunarlab_tabular::EpisodeLog>,
    ),
    /// A DQN trainer (it keeps its own log).
    Dqn(Box<lunarlab_dqn::Trainer>),
}

/// The checkpoint file of a seed.
pub fn checkpoint_path(seed_dir: &Path) -> PathBuf {
    seed_dir.join("checkpoint.bin")
}

impl SeedRun {
    /// A fresh run of the resolved `config` with run seed `seed`.
    pub fn start(family: Family, config: &str, seed: u64) -> Result<SeedRun> {
        Ok(match family {
            Family::Tabular => {
                let config = lunarlab_tabular::TabularConfig::from_toml_str(config, "config.toml")?;
                let env = LunarLander::new(config.env)?;
                SeedRun::Tabular(
                    Box::new(lunarlab_tabular::Trainer::new(config, seed, env)?),
                    Vec::new(),
                )
            }
            Family::Dqn => {
                let config = lunarlab_dqn::DqnConfig::from_toml_str(config)?;
                SeedRun::Dqn(Box::new(lunarlab_dqn::Trainer::new(config, seed)?))
            }
        })
    }

    /// Continues from the checkpoint in `seed_dir`, refusing one whose
    /// configuration differs from `config`.
    pub fn resume(family: Family, config: &str, run: &RunDir, seed: u64) -> Result<SeedRun> {
        let path = checkpoint_path(&run.seed_dir(seed)?);
        Ok(match family {
            Family::Tabular => {
                let expected =
                    lunarlab_tabular::TabularConfig::from_toml_str(config, "config.toml")?;
                let checkpoint = lunarlab_tabular::Checkpoint::load(&path)?;
                if checkpoint.config != expected {
                    bail!(
                        "{} was written with a different configuration than config.toml",
                        path.display()
                    );
                }
                let env = LunarLander::new(expected.env)?;
                let log: Vec<lunarlab_tabular::EpisodeLog> = run.read_log(seed)?;
                let trainer = lunarlab_tabular::Trainer::resume(checkpoint, env)?;
                let done = trainer.episodes_completed() as usize;
                if log.len() < done {
                    bail!(
                        "{}: the log has {} episodes but the checkpoint {done}",
                        path.display(),
                        log.len()
                    );
                }
                SeedRun::Tabular(Box::new(trainer), log[..done].to_vec())
            }
            Family::Dqn => {
                let expected = lunarlab_dqn::DqnConfig::from_toml_str(config)?;
                SeedRun::Dqn(Box::new(lunarlab_dqn::Trainer::resume_expecting(
                    &path, &expected,
                )?))
            }
        })
    }

    /// Whether training is over (episode budget spent or solved).
    pub fn finished(&self) -> bool {
        match self {
            SeedRun::Tabular(t, _) => t.episodes_completed() >= t.config().episodes,
            SeedRun::Dqn(t) => t.finished(),
        }
    }

    /// The episode budget.
    pub fn max_episodes(&self) -> u64 {
        match self {
            SeedRun::Tabular(t, _) => t.config().episodes,
            SeedRun::Dqn(t) => t.config().max_episodes,
        }
    }

    /// Episodes completed.
    pub fn episodes(&self) -> u64 {
        match self {
            SeedRun::Tabular(t, _) => t.episodes_completed(),
            SeedRun::Dqn(t) => t.episodes_done(),
        }
    }

    /// Environment steps taken.
    pub fn env_steps(&self) -> u64 {
        match self {
            SeedRun::Tabular(_, log) => log.iter().map(|r| u64::from(r.length)).sum(),
            SeedRun::Dqn(t) => t.env_steps(),
        }
    }

    /// Trains one episode.
    pub fn train_episode(&mut self) -> Result<EpisodeInfo> {
        Ok(match self {
            SeedRun::Tabular(t, log) => {
                let row = t.train_episode()?;
                log.push(row);
                EpisodeInfo {
                    score: row.score,
                    epsilon: row.epsilon,
                }
            }
            SeedRun::Dqn(t) => {
                let row = t.run_episode()?;
                EpisodeInfo {
                    score: row.score,
                    epsilon: row.epsilon,
                }
            }
        })
    }

    /// The log so far.
    pub fn log(&self) -> Log {
        match self {
            SeedRun::Tabular(_, log) => Log::Tabular(log.clone()),
            SeedRun::Dqn(t) => Log::Dqn(t.log().to_vec()),
        }
    }

    /// Writes the log, then the checkpoint. In that order a crash between
    /// the two leaves a log that is ahead of the checkpoint, which `resume`
    /// cuts back, never one that is behind it.
    pub fn save(&self, run: &RunDir, seed: u64) -> Result<()> {
        self.log().write(run, seed)?;
        let path = checkpoint_path(&run.seed_dir(seed)?);
        match self {
            SeedRun::Tabular(t, _) => t.checkpoint().save(&path)?,
            SeedRun::Dqn(t) => t.save_checkpoint(&path)?,
        }
        Ok(())
    }

    /// Writes the final model beside the checkpoint (DQN weights as
    /// safetensors; a tabular agent's checkpoint is its model).
    pub fn save_model(&self, run: &RunDir, seed: u64) -> Result<()> {
        if let SeedRun::Dqn(t) = self {
            let path = run.seed_dir(seed)?.join("model.safetensors");
            lunarlab_dqn::save_weights(t.agent().online(), &path)?;
        }
        Ok(())
    }

    /// Evaluates the greedy agent (or with `epsilon`) on held-out episodes.
    pub fn evaluate(&self, eval: &EvalConfig, epsilon: f64) -> Result<Evaluation> {
        let mut policy = self.policy(epsilon);
        Ok(evaluate(policy.as_mut(), eval)?)
    }

    /// The agent as a policy acting with `epsilon` (DQN agents are greedy).
    pub fn policy(&self, epsilon: f64) -> Box<dyn Policy + '_> {
        match self {
            SeedRun::Tabular(t, _) => Box::new(t.policy(epsilon, 0)),
            SeedRun::Dqn(t) => Box::new(t.agent().greedy_policy()),
        }
    }

    /// The environment the agent was trained in.
    pub fn env_config(&self) -> LunarLanderConfig {
        match self {
            SeedRun::Tabular(t, _) => t.config().env,
            SeedRun::Dqn(t) => LunarLanderConfig {
                max_episode_steps: t.config().max_episode_steps,
                ..LunarLanderConfig::default()
            },
        }
    }

    /// Q-values of every action at `obs`.
    pub fn q_values(&self, obs: &Observation) -> [f64; 4] {
        match self {
            SeedRun::Tabular(t, _) => lunarlab_tabular::QFunction::values(t.q(), obs),
            SeedRun::Dqn(t) => {
                let net = t.agent().online();
                let mut workspace = lunarlab_dqn::Workspace::new(net.sizes(), 1);
                let q = net.forward(obs, 1, &mut workspace);
                [0, 1, 2, 3].map(|a| f64::from(q[a]))
            }
        }
    }
}

/// The family of a run, from its manifest's algorithm.
pub fn family_of_run(manifest: &lunarlab_runs::Manifest) -> Result<Family> {
    ALGORITHMS
        .iter()
        .find(|(name, _, _)| *name == manifest.algo)
        .map(|a| a.1)
        .with_context(|| {
            format!(
                "the run's algorithm {:?} is not one this lunarlab knows",
                manifest.algo
            )
        })
}

/// Loads the final (or latest) state of one seed of a run.
pub fn load_seed(run: &RunDir, seed: u64) -> Result<SeedRun> {
    let manifest = run.manifest()?;
    if !manifest.seeds.contains(&seed) {
        bail!(
            "{} has no seed {seed}; its seeds are {:?}",
            run.path().display(),
            manifest.seeds
        );
    }
    let config_path = run.path().join(lunarlab_runs::CONFIG);
    let config = std::fs::read_to_string(&config_path)
        .with_context(|| format!("cannot read {}", config_path.display()))?;
    SeedRun::resume(family_of_run(&manifest)?, &config, run, seed)
}
