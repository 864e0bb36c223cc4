//! Env steps per second of SAC or TD3 training with Stable-Baselines3's
//! defaults, from a fresh agent, on 1 or 2 threads, and the time of one
//! update on its own; prints one JSON line. `bench/train_vs_sb3.py` runs it
//! beside Stable-Baselines3.
//!
//! `cargo run --release -p lunarlab-ac --example bench_train_ac -- [--algo sac|td3] [--steps 5000] [--threads 1] [--seed 0] [--updates 200]`
//!
//! The settings are SB3's (2.x) defaults for each algorithm: SAC with
//! `[256, 256]` networks, Adam 3e-4, batch 256, tau 0.005, gamma 0.99, a
//! replay of 1e6, learned entropy; TD3 with `[400, 300]`, Adam 1e-3, batch
//! 256, Gaussian action noise 0.1 (SB3 has none by default; the script
//! gives it 0.1 too). Both: 100 random steps first, then one update per env
//! step.
//!
//! Whole episodes are played until at least `--steps` env steps; the time
//! covers everything training does (env steps, actions, replay, updates,
//! the per-episode logs). Then `--updates` more updates are timed alone
//! (`AcLearner::update_once`, batches sampled from the run's buffer), in
//! rounds of 20, and `update_us` is the median round's wall-clock time per
//! update. Its GFLOP/s counts the matrix products' multiply-adds from the
//! layer sizes ([`update_macs_per_row`]), 2 FLOP each, and
//! `fraction_of_peak` divides it by `threads` times one core's FMA peak
//! measured here (`lunarlab_nn::fma_peak`). The line names the kernel path
//! that ran (`LUNARLAB_KERNELS` forces one).

use std::time::Instant;

use lunarlab_ac::{AcConfig, AcLearner, Algorithm, Td3Config};
use lunarlab_env::LunarLander;
use lunarlab_nn::KernelPath;

/// Updates per timed round (a multiple of TD3's policy delay, so every
/// round has the same share of actor updates).
const ROUND: u64 = 20;

/// SB3's defaults for `algorithm`, as the script's SB3 side runs them.
fn sb3_config(algorithm: Algorithm) -> AcConfig {
    let shared = AcConfig {
        algorithm,
        batch_size: 256,
        learning_starts: 100,
        train_every: 1,
        gradient_steps: 1,
        ..AcConfig::default()
    };
    match algorithm {
        Algorithm::Sac => AcConfig {
            hidden: vec![256, 256],
            ..shared
        },
        Algorithm::Td3 => AcConfig {
            hidden: vec![400, 300],
            learning_rate: 1e-3,
            td3: Td3Config {
                action_noise: 0.1,
                ..Td3Config::default()
            },
            ..shared
        },
    }
}

/// Multiply-adds per row of one pass through an MLP of layer sizes
/// `sizes`, forward or back to its input: each weight matrix once.
fn pass(sizes: &[usize]) -> u64 {
    sizes.windows(2).map(|w| (w[0] * w[1]) as u64).sum()
}

/// Multiply-adds per row of a backward pass for the parameters'
/// gradients: each layer's weight gradient, and the delta below each
/// layer but the first (none flows into the input).
fn backward(sizes: &[usize]) -> u64 {
    2 * pass(sizes) - (sizes[0] * sizes[1]) as u64
}

/// Multiply-adds per batch row of one update, from the layer sizes (the
/// matrix products only; activations, losses, Adam and the soft updates
/// are a few operations per parameter or value, not counted). With `A` the
/// actor's sizes, `C` a critic's, `d` TD3's policy delay:
///
/// * SAC: the actor forward on s and on s' (`2 pass(A)`), both target
///   critics forward on `[s', a']` (`2 pass(C)`), both critics forward and
///   backward on `[s, a]` (`2 (pass(C) + backward(C))`), both critics
///   forward and back to their input at `[s, pi(s)]` for the actor's loss
///   (`4 pass(C)`), the actor's backward (`backward(A)`): in all
///   `2 pass(A) + backward(A) + 8 pass(C) + 2 backward(C)`.
/// * TD3, averaged over the delay: every update the target actor forward
///   on s' (`pass(A)`), both target critics (`2 pass(C)`), both critics
///   forward and backward (`2 (pass(C) + backward(C))`); every `d`-th
///   update also the actor forward on s (`pass(A)`), the first critic
///   forward and back to its input (`2 pass(C)`) and the actor's backward
///   (`backward(A)`): in all `pass(A) + 4 pass(C) + 2 backward(C) +
///   (pass(A) + 2 pass(C) + backward(A)) / d`.
///
/// At SB3's sizes that is 1,087,488 multiply-adds per row for SAC (557
/// MFLOP per update of 256 rows) and 1,418,600 for TD3 (726 MFLOP). SB3's
/// update does more than this: the backward of its actor's loss also
/// computes the critics' weight gradients (autograd), which it discards.
fn update_macs_per_row(config: &AcConfig) -> f64 {
    let (a, c) = (config.actor_sizes(), config.critic_sizes());
    let (pa, ba, pc, bc) = (pass(&a), backward(&a), pass(&c), backward(&c));
    match config.algorithm {
        Algorithm::Sac => (2 * pa + ba + 8 * pc + 2 * bc) as f64,
        Algorithm::Td3 => {
            let every = (pa + 4 * pc + 2 * bc) as f64;
            let delayed = (pa + 2 * pc + ba) as f64;
            every + delayed / config.td3.policy_delay as f64
        }
    }
}

fn main() {
    if let Err(e) = KernelPath::requested() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
    let args: Vec<String> = std::env::args().collect();
    let value = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
    };
    let flag = |name: &str, default: u64| {
        value(name).map_or(default, |s| {
            s.parse()
                .unwrap_or_else(|_| panic!("{name} takes a whole number, not {s}"))
        })
    };
    let (steps, threads, seed, updates) = (
        flag("--steps", 5_000),
        flag("--threads", 1),
        flag("--seed", 0),
        flag("--updates", 200).max(ROUND),
    );
    let algorithm = match value("--algo").map(String::as_str) {
        None | Some("sac") => Algorithm::Sac,
        Some("td3") => Algorithm::Td3,
        Some(other) => {
            eprintln!("error: unknown --algo {other}; choose sac or td3");
            std::process::exit(2);
        }
    };
    let config = sb3_config(algorithm);
    let peak = lunarlab_nn::fma_peak();
    let env = LunarLander::new(config.env).expect("the default env config is valid");
    let mut learner = AcLearner::new(config.clone(), seed, env).expect("SB3's config is valid");
    learner.agent_mut().set_threads(threads as usize);

    let started = Instant::now();
    while learner.env_steps() < steps {
        learner.train_episode().expect("training SB3's config");
    }
    let seconds = started.elapsed().as_secs_f64();
    let (env_steps, episodes, trained) = (
        learner.env_steps(),
        learner.episodes_done(),
        learner.updates(),
    );

    let mut rounds = Vec::new();
    for _ in 0..updates / ROUND {
        let t = Instant::now();
        for _ in 0..ROUND {
            learner
                .update_once()
                .expect("an update of SB3's config")
                .expect("the run stored transitions");
        }
        rounds.push(t.elapsed().as_secs_f64() * 1e6 / ROUND as f64);
    }
    rounds.sort_by(f64::total_cmp);
    let update_us = rounds[rounds.len() / 2];
    let flop = 2.0 * config.batch_size as f64 * update_macs_per_row(&config);
    let gflops = flop / update_us / 1e3;
    println!(
        "{{\"what\":\"train\",\"algo\":\"{}\",\"path\":\"{}\",\"threads\":{threads},\"seed\":{seed},\"env_steps\":{env_steps},\"episodes\":{episodes},\"updates\":{trained},\"seconds\":{seconds:.3},\"steps_per_s\":{:.1},\"update_us\":{update_us:.1},\"update_flop\":{flop:.0},\"gflops\":{gflops:.2},\"peak_gflops\":{:.1},\"peak_simd\":\"{}\",\"fraction_of_peak\":{:.4}}}",
        algorithm.name(),
        KernelPath::selected(),
        env_steps as f64 / seconds,
        peak.gflops,
        peak.simd,
        gflops / (peak.gflops * threads as f64),
    );
}
