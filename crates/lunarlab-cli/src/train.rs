//! `lunarlab train`: trains one configuration on several seeds in parallel
//! into a run folder, with progress bars, periodic checkpoints, Ctrl-C that
//! checkpoints and exits, and `--resume`.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use lunarlab_train::{
    default_out, jobs_for, parse_seeds, resolve, Busy, Existing, Origin, Overrides, Protocol, Run,
    RunSummary, TrainOptions,
};

use crate::interrupt;
use crate::progress::Progress;
use crate::slurm::{Backend, SlurmArgs, Sweep};

/// Examples shown by `lunarlab train --help`.
pub const EXAMPLES: &str = "Examples:
  lunarlab train --preset dqn-heuristic --seeds 0..5 --out runs/dqn-h
  lunarlab train --preset dqn --protocol lunarlab --seeds 0..5 --out runs/dqn-lunarlab
  lunarlab train --algo q-learning --set episodes=500 --out runs/q
  lunarlab train --algo dqn --heuristic potential --set batch_size=128 --out runs/dqn-pot
  lunarlab train --preset dqn --set env.enable_wind=true --set env.wind_power=15
  lunarlab train --preset dqn --seeds 0..3 --out runs/dqn --tensorboard tb/dqn
  lunarlab train --resume runs/dqn-h
  lunarlab train --resume runs/dqn-h --wait

Ctrl-C finishes the current episode, writes a checkpoint and prints how to
resume; a resumed run continues bit for bit as if it had not stopped. One
process at a time trains a seed: another that tries is refused, naming the
first (or, with --wait, waits for it).";

/// Flags of `lunarlab train`.
#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Algorithm: q-learning, sarsa, mc-first-visit, mc-every-visit, dqn,
    /// double-dqn, double-dqn-paper, clipped-dqn.
    #[arg(long)]
    algo: Option<String>,
    /// The paper's vanishing heuristic, its potential-based form, HuRL
    /// (deep agents), or off.
    #[arg(long, value_parser = ["off", "vanishing", "potential", "hurl"])]
    heuristic: Option<String>,
    /// paper: the paper's stop rule, final weights and buffer; lunarlab: a
    /// fixed budget and the best-validated weights (configs/protocols/).
    #[arg(long, default_value = "paper", value_parser = ["paper", "lunarlab"])]
    protocol: String,
    /// Start from a named preset (`lunarlab presets` lists them).
    #[arg(long)]
    preset: Option<String>,
    /// Merge a TOML configuration file over the preset.
    #[arg(long, value_name = "FILE.toml")]
    config: Option<PathBuf>,
    /// Override one key (dotted for tables: heuristic.decay=0.95,
    /// env.gravity=-5, stop.rule=budget); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Also write TensorBoard scalars (`[log] tensorboard`): one run per
    /// seed in DIR/seed-N; kept outside the run folder.
    #[arg(long, value_name = "DIR")]
    tensorboard: Option<PathBuf>,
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
    #[arg(long, value_name = "DIR", conflicts_with_all = ["algo", "heuristic", "preset", "config", "sets", "out", "force", "protocol", "tensorboard"])]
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
    /// Only summarise: every seed must have finished (the Slurm finishing
    /// job runs this).
    #[arg(long, hide = true)]
    finished_only: bool,
    #[command(flatten)]
    slurm: SlurmArgs,
}

/// Runs `lunarlab train`.
pub fn run(args: &TrainArgs) -> Result<()> {
    let run = match &args.resume {
        Some(path) => Run::open(path)?,
        None => create(args)?,
    };
    if args.slurm.backend == Backend::Slurm {
        return submit_to_slurm(&run, args);
    }
    // A seed another process trains is refused unless asked to wait: two
    // `train --resume` of one folder are more often a mistake than a plan.
    let run = run.when_busy(if args.slurm.wait {
        Busy::Wait
    } else {
        Busy::Refuse
    });
    if args.finished_only {
        ensure_finished(&run)?;
    }
    train_here(&run, args)
}

/// A new run folder from the flags: the resolved configuration, its seeds
/// and where it came from, so `--resume` needs nothing but the folder.
fn create(args: &TrainArgs) -> Result<Run> {
    let config = resolve(&Overrides {
        preset: args.preset.as_deref(),
        file: args.config.as_deref(),
        algo: args.algo.as_deref(),
        heuristic: args.heuristic.as_deref(),
        protocol: Protocol::from_name(&args.protocol)?,
        tensorboard: args.tensorboard.as_deref(),
        sets: &args.sets,
    })?;
    let seeds = parse_seeds(&args.seeds)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&config, args.preset.as_deref()));
    let origin = Origin {
        preset: args.preset.clone(),
        command: std::env::args_os()
            .map(|a| a.to_string_lossy().into_owned())
            .collect(),
        version: crate::version(),
    };
    let existing = if args.force {
        Existing::Replace
    } else {
        Existing::Refuse
    };
    Ok(Run::create(&out, &config, &seeds, &origin, existing)?)
}

/// `--finished-only`: the Slurm finishing job must not train a seed whose
/// task failed, only summarise seeds that all finished.
fn ensure_finished(run: &Run) -> Result<()> {
    let unfinished: Vec<u64> = run
        .seeds()
        .iter()
        .copied()
        .filter(|&s| run.result(s).is_none())
        .collect();
    if !unfinished.is_empty() {
        anyhow::bail!(
            "seeds {unfinished:?} of {} are not trained (see `lunarlab status {}`)",
            run.path().display(),
            run.path().display()
        );
    }
    Ok(())
}

/// Trains the run's seeds in this process with progress bars; Ctrl-C
/// checkpoints and exits with 130 and the command that resumes.
fn train_here(run: &Run, args: &TrainArgs) -> Result<()> {
    let manifest = run.manifest();
    let seeds = run.seeds();
    let jobs = jobs_for(args.jobs, seeds.len());
    eprintln!(
        "training {} (heuristic {}) on seeds {seeds:?} into {} ({jobs} at a time)",
        manifest.algo,
        manifest.heuristic,
        run.path().display()
    );
    interrupt::install();
    let progress = Progress::new();
    let options = TrainOptions {
        checkpoint_every: args.checkpoint_every,
        eval_episodes: args.eval_episodes,
        interrupted: &interrupt::requested,
        progress: &progress,
        // As many as a seed alone can use: train_all shares them out.
        threads_per_seed: lunarlab_train::threads_per_seed(1, 1),
    };
    let Some(summary) = run.train(jobs, &options)? else {
        eprintln!(
            "interrupted after {:.0?}: checkpoints are in {}; resume with\n  lunarlab train --resume {}",
            progress.elapsed(),
            run.path().display(),
            run.path().display()
        );
        std::process::exit(130);
    };
    print_summary(&summary, progress.elapsed());
    Ok(())
}

/// `--backend slurm`: one task per seed, then the summary as a job.
fn submit_to_slurm(run: &Run, args: &TrainArgs) -> Result<()> {
    let path = std::path::absolute(run.path())?;
    let name = format!("lunarlab-{}", run.manifest().algo);
    let tasks = run
        .seeds()
        .iter()
        .map(|&seed| lunarlab_slurm::TaskEntry {
            run: path.clone(),
            seed,
            label: format!("seed {seed}"),
        })
        .collect();
    let finish = [
        "train",
        "--resume",
        &path.display().to_string(),
        "--eval-episodes",
        &args.eval_episodes.to_string(),
        "--checkpoint-every",
        &args.checkpoint_every.to_string(),
        "--finished-only",
    ]
    .map(String::from)
    .to_vec();
    let sweep = Sweep {
        out: path.clone(),
        tasks,
        checkpoint_every: args.checkpoint_every,
        eval_episodes: args.eval_episodes,
        finish,
        name,
    };
    crate::slurm::submit(sweep, &args.slurm)
}

fn print_summary(s: &RunSummary, elapsed: std::time::Duration) {
    println!(
        "{} (heuristic {}): {} seeds x {} held-out episodes, {:.0?}",
        s.algo, s.heuristic, s.seeds, s.eval_episodes_per_seed, elapsed
    );
    for (name, a) in s.metrics.named() {
        println!(
            "  {name:<26} mean {:>8.2}  [{:.2}, {:.2}]  IQM {:>8.2}",
            a.mean, a.mean_ci.0, a.mean_ci.1, a.iqm
        );
    }
    for r in &s.per_seed {
        let solved = r.solved_at.map_or("not reached".to_string(), |(e, steps)| {
            format!("episode {e} ({steps} steps)")
        });
        let selected = r.selected.map_or(String::new(), |c| {
            format!(
                "  evaluated: best-validated weights of episode {} (validation {:.2})",
                c.episode, c.score
            )
        });
        println!(
            "  seed {:<3} {:>5} episodes {:>8} steps  score {:>7.2}  success {:.2}  mean100 >= 200: {solved}{selected}",
            r.seed, r.episodes, r.env_steps, r.evaluation.metrics.average_score.mean, r.evaluation.metrics.probability_of_success.mean
        );
    }
}
