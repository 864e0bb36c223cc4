//! `lunarlab train`: trains one configuration on several seeds in parallel
//! into a run folder, with progress bars, periodic checkpoints, Ctrl-C that
//! checkpoints and exits, and `--resume`.

use std::collections::VecDeque;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Args;
use lunarlab_eval::{aggregate, EvalConfig, Evaluation, EVAL_SEED_BASE};
use lunarlab_runs::{solved_at, Manifest, RunDir, SeedResult, CONFIG, MANIFEST};
use serde::Serialize;

use crate::agents::{checkpoint_path, Family, SeedRun};
use crate::config::{resolve, Overrides};
use crate::interrupt;
use crate::progress::{Progress, Snapshot};

/// Examples shown by `lunarlab train --help`.
pub const EXAMPLES: &str = "Examples:
  lunarlab train --preset dqn-heuristic --seeds 0..5 --out runs/dqn-h
  lunarlab train --algo q-learning --set episodes=500 --out runs/q
  lunarlab train --algo dqn --heuristic potential --set batch_size=128 --out runs/dqn-pot
  lunarlab train --resume runs/dqn-h

Ctrl-C finishes the current episode, writes a checkpoint and prints how to
resume; a resumed run continues bit for bit as if it had not stopped.";

/// Flags of `lunarlab train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Algorithm: q-learning, sarsa, mc-first-visit, mc-every-visit, dqn,
    /// double-dqn, double-dqn-paper, clipped-dqn.
    #[arg(long)]
    algo: Option<String>,
    /// The paper's vanishing heuristic, its potential-based form, or off.
    #[arg(long, value_parser = ["off", "vanishing", "potential"])]
    heuristic: Option<String>,
    /// Start from a named preset (`lunarlab presets` lists them).
    #[arg(long)]
    preset: Option<String>,
    /// Merge a TOML configuration file over the preset.
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Override one key (dotted for tables: heuristic.decay=0.95); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Training seeds: 0..5 (0 to 4), 1,3,7, or one number.
    #[arg(long, default_value = "0")]
    seeds: String,
    /// The run folder.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Replace an existing run folder.
    #[arg(long)]
    force: bool,
    /// Continue an interrupted run (all other flags come from its folder).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["algo", "heuristic", "preset", "config", "sets", "out", "force"])]
    resume: Option<PathBuf>,
    /// Seeds trained at once [default: min(seeds, cores)].
    #[arg(long)]
    jobs: Option<usize>,
    /// Write a checkpoint every N episodes.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: u64,
    /// Evaluation episodes per seed at the end of training.
    #[arg(long, default_value_t = 100)]
    eval_episodes: usize,
}

/// Parses `0..5`, `1,3,7` or `4`.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>> {
    let bad =
        || format!("--seeds {text:?}: expected a range like 0..5, a list like 1,3,7, or one seed");
    let seeds: Vec<u64> = if let Some((a, b)) = text.split_once("..") {
        let (a, b): (u64, u64) = (
            a.trim().parse().with_context(bad)?,
            b.trim().parse().with_context(bad)?,
        );
        (a..b).collect()
    } else {
        text.split(',')
            .map(|s| s.trim().parse())
            .collect::<Result<_, _>>()
            .with_context(bad)?
    };
    if seeds.is_empty() {
        bail!("{}", bad());
    }
    if let Some(&big) = seeds.iter().find(|&&s| s >= 1 << 32) {
        bail!("--seeds: {big} is too large; training seeds must be below 2^32 (evaluation uses seeds from 2^40)");
    }
    Ok(seeds)
}

/// How a seed's training ended.
pub enum Ended {
    /// Trained (or found finished) and evaluated.
    Done(Box<SeedResult>),
    /// Ctrl-C: a checkpoint was written.
    Interrupted,
}

/// Trains seed `seed` of `run` to the end of its budget (resuming from its
/// checkpoint if there is one), evaluates it on held-out episodes and writes
/// `seed-N/result.json`; a seed whose `result.json` exists (with
/// `eval_episodes` evaluation episodes) is returned as it is, so finished
/// work is never redone.
pub fn train_seed(
    family: Family,
    config: &str,
    (run, seed, label): (&RunDir, u64, String),
    progress: &Progress,
    (checkpoint_every, eval_episodes): (u64, usize),
) -> Result<Ended> {
    let seed_dir = run.seed_dir(seed)?;
    // A finished seed is reused, unless it was evaluated on another number
    // of episodes: then the finished trainer resumes and is evaluated again.
    if let Ok(done) = run.read_json::<SeedResult>(format!("seed-{seed}/result.json")) {
        if done.evaluation.episodes.len() == eval_episodes {
            return Ok(Ended::Done(Box::new(done)));
        }
    }
    let mut trainer = if checkpoint_path(&seed_dir).exists() {
        SeedRun::resume(family, config, run, seed)?
    } else {
        SeedRun::start(family, config, seed)?
    };
    let mut bar = progress.seed(label, trainer.max_episodes());
    let scores = trainer.log().scores();
    let mut window: VecDeque<f64> = scores.iter().rev().take(100).rev().copied().collect();

    let mut epsilon = 0.0;
    while !trainer.finished() {
        if interrupt::requested() {
            trainer.save(run, seed)?;
            bar.finish(&format!(
                "interrupted at episode {}, checkpoint written",
                trainer.episodes()
            ));
            return Ok(Ended::Interrupted);
        }
        let info = trainer
            .train_episode()
            .with_context(|| format!("seed {seed}, episode {}", trainer.episodes() + 1))?;
        epsilon = info.epsilon;
        window.push_back(info.score);
        if window.len() > 100 {
            window.pop_front();
        }
        bar.update(&Snapshot {
            episode: trainer.episodes(),
            env_steps: trainer.env_steps(),
            mean_100: window.iter().sum::<f64>() / window.len() as f64,
            epsilon,
        });
        if trainer.episodes() % checkpoint_every == 0 {
            trainer.save(run, seed)?;
        }
    }
    trainer.save(run, seed)?;
    trainer.save_model(run, seed)?;
    let eval = EvalConfig {
        episodes: eval_episodes,
        seed_base: EVAL_SEED_BASE,
        env: trainer.env_config(),
    };
    let evaluation = trainer.evaluate(&eval, 0.0)?;
    let log = trainer.log();
    let lengths: Vec<u64> = log.rows().iter().map(|r| u64::from(r.length)).collect();
    let result = SeedResult {
        seed,
        episodes: trainer.episodes(),
        env_steps: trainer.env_steps(),
        solved_at: solved_at(&log.scores(), &lengths),
        evaluation,
    };
    run.write_json(format!("seed-{seed}/result.json"), &result)?;
    let m = &result.evaluation.metrics;
    bar.finish(&format!(
        "done: {} episodes; eval score {:.1}, success {:.2}, eps {epsilon:.3}",
        result.episodes, m.average_score.mean, m.probability_of_success.mean
    ));
    Ok(Ended::Done(Box::new(result)))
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

/// The summary a run prints at the end, also written to `summary.json`.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    algo: &'a str,
    heuristic: &'a str,
    seeds: usize,
    eval_episodes_per_seed: usize,
    average_score: lunarlab_eval::Aggregate,
    probability_of_success: lunarlab_eval::Aggregate,
    average_fuel: lunarlab_eval::Aggregate,
    average_terminal_score: lunarlab_eval::Aggregate,
    per_seed: &'a [SeedResult],
}

/// Runs `lunarlab train`.
pub fn run(args: &TrainArgs) -> Result<()> {
    let (run, manifest, config) = match &args.resume {
        Some(path) => {
            let run = RunDir::open(path)?;
            let manifest = run.manifest()?;
            let config = std::fs::read_to_string(run.path().join(CONFIG))
                .with_context(|| format!("cannot read {}", run.path().join(CONFIG).display()))?;
            (run, manifest, config)
        }
        None => {
            let resolved = resolve(&Overrides {
                preset: args.preset.as_deref(),
                file: args.config.as_deref(),
                algo: args.algo.as_deref(),
                heuristic: args.heuristic.as_deref(),
                sets: &args.sets,
            })?;
            let seeds = parse_seeds(&args.seeds)?;
            let out = args.out.clone().unwrap_or_else(|| {
                PathBuf::from("runs")
                    .join(args.preset.clone().unwrap_or_else(|| resolved.algo.clone()))
            });
            let run = RunDir::create(&out, args.force)?;
            let manifest = Manifest {
                algo: resolved.algo.clone(),
                heuristic: resolved.heuristic.clone(),
                preset: args.preset.clone(),
                seeds,
                lunarlab_version: env!("CARGO_PKG_VERSION").to_string(),
                git_commit: env!("LUNARLAB_GIT_COMMIT").to_string(),
                command: std::env::args().collect(),
            };
            lunarlab_io::write_atomic(run.path().join(CONFIG), resolved.toml.as_bytes())
                .with_context(|| format!("cannot write {}", run.path().join(CONFIG).display()))?;
            run.write_toml(MANIFEST, &manifest)?;
            (run, manifest, resolved.toml)
        }
    };
    let family = crate::agents::family_of_run(&manifest)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, manifest.seeds.len());
    eprintln!(
        "training {} (heuristic {}) on seeds {:?} into {} ({jobs} at a time)",
        manifest.algo,
        manifest.heuristic,
        manifest.seeds,
        run.path().display()
    );
    interrupt::install();
    let progress = Progress::new();
    let outcomes = in_parallel(jobs, &manifest.seeds, |&seed| {
        train_seed(
            family,
            &config,
            (&run, seed, format!("seed {seed}")),
            &progress,
            (args.checkpoint_every, args.eval_episodes),
        )
    });
    let mut results = Vec::new();
    let mut interrupted = false;
    for outcome in outcomes {
        match outcome? {
            Ended::Done(result) => results.push(*result),
            Ended::Interrupted => interrupted = true,
        }
    }
    if interrupted {
        eprintln!(
            "interrupted after {:.0?}: checkpoints are in {}; resume with\n  lunarlab train --resume {}",
            progress.elapsed(),
            run.path().display(),
            run.path().display()
        );
        std::process::exit(130);
    }
    let metric = |f: fn(&Evaluation) -> f64| {
        let values: Vec<f64> = results.iter().map(|r| f(&r.evaluation)).collect();
        aggregate(&values, 2000, 0)
    };
    let summary = Summary {
        algo: &manifest.algo,
        heuristic: &manifest.heuristic,
        seeds: results.len(),
        eval_episodes_per_seed: args.eval_episodes,
        average_score: metric(|e| e.metrics.average_score.mean),
        probability_of_success: metric(|e| e.metrics.probability_of_success.mean),
        average_fuel: metric(|e| e.metrics.average_fuel.mean),
        average_terminal_score: metric(|e| e.metrics.average_terminal_score.mean),
        per_seed: &results,
    };
    run.write_json("summary.json", &summary)?;
    print_summary(&summary, progress.elapsed());
    Ok(())
}

fn print_summary(s: &Summary, elapsed: std::time::Duration) {
    println!(
        "{} (heuristic {}): {} seeds x {} held-out episodes, {:.0?}",
        s.algo, s.heuristic, s.seeds, s.eval_episodes_per_seed, elapsed
    );
    for (name, a) in [
        ("average score", &s.average_score),
        ("probability of success", &s.probability_of_success),
        ("average fuel consumption", &s.average_fuel),
        ("average terminal score", &s.average_terminal_score),
    ] {
        println!(
            "  {name:<26} mean {:>8.2}  [{:.2}, {:.2}]  IQM {:>8.2}",
            a.mean, a.mean_ci.0, a.mean_ci.1, a.iqm
        );
    }
    for r in s.per_seed {
        let solved = r.solved_at.map_or("not reached".to_string(), |(e, steps)| {
            format!("episode {e} ({steps} steps)")
        });
        println!(
            "  seed {:<3} {:>5} episodes {:>8} steps  score {:>7.2}  success {:.2}  mean100 >= 200: {solved}",
            r.seed, r.episodes, r.env_steps, r.evaluation.metrics.average_score.mean, r.evaluation.metrics.probability_of_success.mean
        );
    }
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
        assert!(parse_seeds("5000000000").is_err());
    }
}
