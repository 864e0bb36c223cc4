//! `lunarlab eval`: the paper's four metrics for every seed of a trained run,
//! with standard deviations and bootstrap intervals across seeds.

use lunarlab_env::seeds::EVAL_SEED_BASE;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use lunarlab_train::{Run, EVALUATION};

/// Examples shown by `lunarlab eval --help`.
pub const EXAMPLES: &str = "Examples:
  lunarlab eval runs/dqn-h
  lunarlab eval runs/q --episodes 200 --epsilon 0.05";

/// Flags of `lunarlab eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The run folder.
    run: PathBuf,
    /// Held-out episodes per seed.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    episodes: u64,
    /// First evaluation seed is 2^40 + OFFSET (keeps them apart from training seeds).
    #[arg(long, default_value_t = 0)]
    seed_offset: u64,
    /// Exploration during evaluation (tabular agents; the paper's epsilon table).
    #[arg(long, default_value_t = 0.0)]
    epsilon: f64,
}

/// Runs `lunarlab eval`.
pub fn run(args: &EvalArgs) -> Result<()> {
    if !(0.0..=1.0).contains(&args.epsilon) {
        anyhow::bail!(
            "--epsilon {} is out of range; allowed: 0 to 1",
            args.epsilon
        );
    }
    let run = Run::open(&args.run)?;
    let report = run.evaluate_and_record(
        args.episodes as usize,
        EVAL_SEED_BASE + args.seed_offset,
        args.epsilon,
    )?;
    println!(
        "{} ({}), {} held-out episodes per seed from seed 2^40+{}, epsilon {}",
        run.path().display(),
        run.manifest().algo,
        args.episodes,
        args.seed_offset,
        args.epsilon
    );
    println!(
        "{:<6} {:>16} {:>16} {:>16} {:>16}",
        "seed", "average score", "success", "fuel", "terminal score"
    );
    for s in &report.per_seed {
        let m = &s.metrics;
        println!(
            "{:<6} {:>8.2} ± {:<6.2} {:>8.2} ± {:<5.2} {:>8.1} ± {:<5.1} {:>8.2} ± {:<5.2}",
            s.seed,
            m.average_score.mean,
            m.average_score.std,
            m.probability_of_success.mean,
            m.probability_of_success.std,
            m.average_fuel.mean,
            m.average_fuel.std,
            m.average_terminal_score.mean,
            m.average_terminal_score.std
        );
    }
    for (name, a) in report.metrics.named() {
        println!(
            "across seeds, {name}: mean {:.2} (95% CI {:.2} to {:.2}), IQM {:.2}",
            a.mean, a.mean_ci.0, a.mean_ci.1, a.iqm
        );
    }
    eprintln!("wrote {}", run.path().join(EVALUATION).display());
    Ok(())
}
