//! Environment throughput, printed as one JSON line for `bench/compare_gymnasium.py`.
//!
//! ```text
//! cargo run --release -p lunarlab-env --features profile --example throughput -- --seconds 5
//! ```
//!
//! Measures, like the gymnasium half of the benchmark: random actions with
//! auto-reset on one env (steps/s), `reset` alone (µs), and a vector env on
//! all cores (env steps/s). With `--features profile` it also reports the
//! share of the single-env time spent inside Box2D's `world.Step`.

use std::time::{Duration, Instant};

use lunarlab_env::{
    Action, AutoresetMode, BaselinePolicy, LunarLander, LunarLanderConfig, Policy, VectorEnv,
};

struct Options {
    seconds: f64,
    envs: usize,
    threads: usize,
}

fn options() -> Options {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut options = Options {
        seconds: 5.0,
        envs: 16,
        threads,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    for pair in args.chunks(2) {
        let value = pair.get(1).map(String::as_str).unwrap_or("");
        let ok = match pair[0].as_str() {
            "--seconds" => value.parse().map(|v| options.seconds = v).is_ok(),
            "--envs" => value.parse().map(|v| options.envs = v).is_ok(),
            "--threads" => value.parse().map(|v| options.threads = v).is_ok(),
            _ => false,
        };
        if !ok {
            eprintln!("usage: throughput [--seconds S] [--envs N] [--threads T]");
            std::process::exit(2);
        }
    }
    options
}

/// Random actions with auto-reset for `budget`; returns (steps, elapsed).
fn single_env(budget: Duration) -> (u64, Duration) {
    let mut env = LunarLander::new(LunarLanderConfig::default()).expect("default config");
    let mut policy = BaselinePolicy::by_name("random", 1, false).expect("random policy");
    let mut obs = env.reset(Some(0));
    let started = Instant::now();
    let mut steps = 0u64;
    while started.elapsed() < budget {
        for _ in 0..256 {
            let step = env.step(policy.act(&obs)).expect("valid action");
            obs = if step.done() {
                env.reset(None)
            } else {
                step.obs
            };
        }
        steps += 256;
    }
    (steps, started.elapsed())
}

fn reset_micros(budget: Duration) -> f64 {
    let mut env = LunarLander::new(LunarLanderConfig::default()).expect("default config");
    let started = Instant::now();
    let mut resets = 0u64;
    while started.elapsed() < budget {
        for seed in 0..64 {
            std::hint::black_box(env.reset(Some(resets + seed)));
        }
        resets += 64;
    }
    started.elapsed().as_secs_f64() * 1e6 / resets as f64
}

fn vector_env(budget: Duration, envs: usize, threads: usize) -> f64 {
    let config = LunarLanderConfig::default();
    let mut vec = VectorEnv::new(config, envs, AutoresetMode::NextStep, threads).expect("config");
    let mut policy = BaselinePolicy::by_name("random", 1, false).expect("random policy");
    vec.reset(Some(0));
    let mut actions = vec![Action::Discrete(0); envs];
    let started = Instant::now();
    let mut steps = 0u64;
    while started.elapsed() < budget {
        for _ in 0..32 {
            for a in &mut actions {
                *a = policy.act(&[0.0; 8]);
            }
            vec.step(&actions).expect("valid actions");
        }
        steps += 32 * envs as u64;
    }
    steps as f64 / started.elapsed().as_secs_f64()
}

fn main() {
    let options = options();
    let budget = Duration::from_secs_f64(options.seconds);

    #[cfg(feature = "profile")]
    let physics_before = lunarlab_env::profile::world_step_time();
    let (steps, elapsed) = single_env(budget);
    let single = steps as f64 / elapsed.as_secs_f64();
    #[cfg(feature = "profile")]
    let world_step_share = {
        let physics = lunarlab_env::profile::world_step_time() - physics_before;
        format!("{:.4}", physics.as_secs_f64() / elapsed.as_secs_f64())
    };
    #[cfg(not(feature = "profile"))]
    let world_step_share = "null".to_string();

    let reset_us = reset_micros(budget / 2);
    let vector = vector_env(budget, options.envs, options.threads);
    println!(
        "{{\"single_steps_per_s\":{single:.1},\"reset_us\":{reset_us:.2},\"vector_steps_per_s\":{vector:.1},\"vector_envs\":{},\"threads\":{},\"world_step_share\":{world_step_share}}}",
        options.envs, options.threads
    );
}
