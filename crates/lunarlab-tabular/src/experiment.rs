//! Many configurations times many seeds: train, evaluate on held-out
//! episodes, aggregate across seeds, and set the result beside the paper's
//! published numbers.
//!
//! Configurations that differ only in how they are evaluated (name,
//! description, `[eval]`: the paper's epsilon table) share one training run
//! per seed, evaluated once per configuration.

use std::path::{Path, PathBuf};
use std::time::Instant;

use lunarlab_env::LunarLander;
use lunarlab_eval::{aggregate, Aggregate, PaperMetrics};
use rayon::prelude::*;
use serde::Serialize;

use crate::{EpisodeLog, LogFormat, LogWriter, QFunction, TabularConfig, TabularError, Trainer};

pub use lunarlab_eval::paper::{paper_row, PaperRow, PAPER_ROWS};

/// One configuration trained with one seed and evaluated.
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// The configuration's name.
    pub config: String,
    /// The run seed.
    pub seed: u64,
    /// The paper's four metrics on the held-out episodes.
    pub metrics: PaperMetrics,
    /// Mean score of the last 100 training episodes.
    pub final_training_score: f64,
    /// Training steps.
    pub training_steps: u64,
    /// Tiles holding a value at the end.
    pub tiles: u64,
    /// Share of training steps whose greedy choice was a tie.
    pub tie_share: f64,
    /// Share of evaluation steps whose greedy choice was a tie.
    pub eval_tie_share: f64,
    /// Wall time of training, in seconds.
    pub train_seconds: f64,
}

impl RunResult {
    /// One line for progress output: the four metrics and what training cost.
    pub fn progress_line(&self) -> String {
        format!(
            "{} seed {}: score {:.2}, success {:.2}, fuel {:.1}, terminal {:.2} (last-100 training {:.1}; trained {:.0} s, {} steps, {} tiles, greedy ties {:.1}% in training, {:.1}% in evaluation)",
            self.config,
            self.seed,
            self.metrics.average_score.mean,
            self.metrics.probability_of_success.mean,
            self.metrics.average_fuel.mean,
            self.metrics.average_terminal_score.mean,
            self.final_training_score,
            self.train_seconds,
            self.training_steps,
            self.tiles,
            100.0 * self.tie_share,
            100.0 * self.eval_tie_share
        )
    }
}

/// Where runs write their logs (`<dir>/<config>/seed-<seed>.csv`) and, if
/// asked, their final checkpoints (`.../seed-<seed>.ckpt`).
#[derive(Debug, Clone, Default)]
pub struct Output {
    /// The folder, or none to write nothing.
    pub dir: Option<PathBuf>,
    /// Whether to save each run's final table.
    pub checkpoints: bool,
}

/// The part of a configuration that determines training: everything but
/// its name, description and evaluation settings.
fn training_identity(config: &TabularConfig) -> String {
    let mut c = config.clone();
    c.name.clear();
    c.description.clear();
    c.eval = Default::default();
    c.to_toml()
}

fn io_error(path: &Path, source: std::io::Error) -> TabularError {
    TabularError::Io {
        action: "cannot write",
        path: path.to_path_buf(),
        source,
    }
}

/// Trains `group[0]`'s training setup with `seed` and evaluates it once per
/// configuration of the group.
fn run_group(
    group: &[&TabularConfig],
    seed: u64,
    output: &Output,
) -> Result<Vec<RunResult>, TabularError> {
    let config = group[0].clone();
    let env = LunarLander::new(config.env)?;
    let mut trainer = Trainer::new(config, seed, env)?;
    let mut rows: Vec<EpisodeLog> = Vec::new();
    let start = Instant::now();
    trainer.train(|row| rows.push(*row))?;
    let train_seconds = start.elapsed().as_secs_f64();

    let steps: u64 = rows.iter().map(|r| u64::from(r.length)).sum();
    let ties: u64 = rows.iter().map(|r| u64::from(r.greedy_ties)).sum();
    let tail = &rows[rows.len().saturating_sub(100)..];
    let final_training_score = tail.iter().map(|r| r.score).sum::<f64>() / tail.len() as f64;

    if output.checkpoints {
        if let Some(dir) = &output.dir {
            let folder = dir.join(&group[0].name);
            std::fs::create_dir_all(&folder).map_err(|e| io_error(&folder, e))?;
            trainer
                .checkpoint()
                .save(&folder.join(format!("seed-{seed}.ckpt")))?;
        }
    }
    let mut results = Vec::new();
    for config in group {
        let evaluated = trainer.evaluate_with(&config.eval)?;
        if let Some(dir) = &output.dir {
            let folder = dir.join(&config.name);
            std::fs::create_dir_all(&folder).map_err(|e| io_error(&folder, e))?;
            let log_path = folder.join(format!("seed-{seed}.csv"));
            let file = std::fs::File::create(&log_path).map_err(|e| io_error(&log_path, e))?;
            let mut writer = LogWriter::new(std::io::BufWriter::new(file), LogFormat::Csv);
            for row in &rows {
                writer.write(row).map_err(|e| io_error(&log_path, e))?;
            }
            writer.into_inner().map_err(|e| io_error(&log_path, e))?;
            let eval_path = folder.join(format!("seed-{seed}.eval.json"));
            let json = serde_json::to_vec(&evaluated).expect("evaluations serialise");
            std::fs::write(&eval_path, json).map_err(|e| io_error(&eval_path, e))?;
        }
        results.push(RunResult {
            config: config.name.clone(),
            seed,
            metrics: evaluated.evaluation.metrics,
            final_training_score,
            training_steps: steps,
            tiles: trainer.q().tiles_stored() as u64,
            tie_share: ties as f64 / steps.max(1) as f64,
            eval_tie_share: evaluated.greedy_ties as f64 / evaluated.steps.max(1) as f64,
            train_seconds,
        });
    }
    Ok(results)
}

/// Trains every configuration with every seed on `threads` threads
/// (configurations differing only in evaluation share their training),
/// evaluates each, and returns the results in (configuration, seed) order.
/// `on_done` sees each result as it arrives (for progress lines).
pub fn run_all(
    configs: &[TabularConfig],
    seeds: &[u64],
    threads: usize,
    output: &Output,
    on_done: impl Fn(&RunResult) + Sync,
) -> Result<Vec<RunResult>, TabularError> {
    let mut groups: Vec<(String, Vec<&TabularConfig>)> = Vec::new();
    for config in configs {
        let identity = training_identity(config);
        match groups.iter_mut().find(|(id, _)| *id == identity) {
            Some((_, members)) => members.push(config),
            None => groups.push((identity, vec![config])),
        }
    }
    let jobs: Vec<(&[&TabularConfig], u64)> = groups
        .iter()
        .flat_map(|(_, members)| seeds.iter().map(move |s| (members.as_slice(), *s)))
        .collect();
    let run = || {
        jobs.par_iter()
            .with_max_len(1)
            .map(|(group, seed)| {
                let done = run_group(group, *seed, output)?;
                done.iter().for_each(&on_done);
                Ok(done)
            })
            .collect::<Result<Vec<Vec<RunResult>>, TabularError>>()
    };
    // A pool that cannot start its threads leaves the work to this thread.
    let done = match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.clamp(1, jobs.len().max(1)))
        .build()
    {
        Ok(pool) => pool.install(run)?,
        Err(_) => run()?,
    };
    let mut results: Vec<RunResult> = done.into_iter().flatten().collect();
    let position = |name: &str| configs.iter().position(|c| c.name == name);
    results.sort_by_key(|r| (position(&r.config), r.seed));
    Ok(results)
}

/// One configuration's results across seeds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The configuration's name.
    pub config: String,
    /// Seeds run.
    pub seeds: usize,
    /// Average score across seeds: mean, IQM and 95% bootstrap intervals.
    pub score: Aggregate,
    /// Probability of success, mean across seeds.
    pub success: f64,
    /// Average fuel, mean across seeds.
    pub fuel: f64,
    /// Average terminal score, mean across seeds.
    pub terminal: f64,
    /// Share of evaluation steps with a greedy tie, mean across seeds.
    pub eval_ties: f64,
    /// Mean training wall time per seed, in seconds.
    pub train_seconds: f64,
    /// The paper's numbers, if the configuration reproduces one of its rows.
    pub paper: Option<PaperRow>,
}

/// Aggregates `results` per configuration, in first-seen order, with 10,000
/// bootstrap resamples (seeded, so tables are reproducible).
pub fn summarise(results: &[RunResult]) -> Vec<Summary> {
    let mut names: Vec<&str> = Vec::new();
    for r in results {
        if !names.contains(&r.config.as_str()) {
            names.push(&r.config);
        }
    }
    names
        .into_iter()
        .map(|name| {
            let runs: Vec<&RunResult> = results.iter().filter(|r| r.config == name).collect();
            let mean = |f: &dyn Fn(&RunResult) -> f64| {
                runs.iter().map(|r| f(r)).sum::<f64>() / runs.len() as f64
            };
            let scores: Vec<f64> = runs.iter().map(|r| r.metrics.average_score.mean).collect();
            Summary {
                config: name.to_string(),
                seeds: runs.len(),
                score: aggregate(&scores, 10_000, 0),
                success: mean(&|r| r.metrics.probability_of_success.mean),
                fuel: mean(&|r| r.metrics.average_fuel.mean),
                terminal: mean(&|r| r.metrics.average_terminal_score.mean),
                eval_ties: mean(&|r| r.eval_tie_share),
                train_seconds: mean(&|r| r.train_seconds),
                paper: paper_row(name),
            }
        })
        .collect()
}

/// The summaries as a Markdown table, lunarlab's numbers beside the paper's.
pub fn markdown_table(summaries: &[Summary]) -> String {
    let mut out = String::from(
        "| config | seeds | avg score (95% CI) | paper | success | paper | fuel | paper | terminal | paper | eval ties |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for s in summaries {
        let paper = |f: fn(&PaperRow) -> f64, digits: usize| {
            s.paper
                .as_ref()
                .map_or("-".to_string(), |p| format!("{:.*}", digits, f(p)))
        };
        out.push_str(&format!(
            "| {} | {} | {:.2} ({:.2} to {:.2}) | {} | {:.2} | {} | {:.1} | {} | {:.2} | {} | {:.1}% |\n",
            s.config,
            s.seeds,
            s.score.mean,
            s.score.mean_ci.0,
            s.score.mean_ci.1,
            paper(|p| p.score, 2),
            s.success,
            paper(|p| p.success, 2),
            s.fuel,
            paper(|p| p.fuel, 1),
            s.terminal,
            paper(|p| p.terminal, 2),
            100.0 * s.eval_ties,
        ));
    }
    out
}
