//! Env steps per second of DQN training with the paper's hyperparameters
//! (`DqnConfig::default()`), from a fresh agent, on 1 or 2 threads; prints
//! one JSON line. `bench/train_vs_sb3.py` runs it beside Stable-Baselines3.
//!
//! `cargo run --release -p lunarlab-dqn --example bench_train -- [--steps 50000] [--threads 1] [--seed 0]`
//!
//! Whole episodes are played until at least `--steps` env steps; the time
//! covers everything training does: env steps, epsilon-greedy actions,
//! replay, updates (one per 4 steps), and the per-episode logs. The line
//! names the kernel path that ran (`LUNARLAB_KERNELS` forces one).

use std::time::Instant;

use lunarlab_dqn::{DqnConfig, DqnLearner, KernelPath};
use lunarlab_env::LunarLander;

fn main() {
    if let Err(e) = KernelPath::requested() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str, default: u64| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .map_or(default, |s| {
                s.parse()
                    .unwrap_or_else(|_| panic!("{name} takes a whole number, not {s}"))
            })
    };
    let (steps, threads, seed) = (
        flag("--steps", 50_000),
        flag("--threads", 1),
        flag("--seed", 0),
    );
    let config = DqnConfig::default();
    let env = LunarLander::new(config.env).expect("the default env config is valid");
    let mut trainer = DqnLearner::new(config, seed, env).expect("the default DQN config is valid");
    trainer.agent_mut().set_threads(threads as usize);
    let started = Instant::now();
    while trainer.env_steps() < steps {
        trainer
            .train_episode()
            .expect("training the default config");
    }
    let seconds = started.elapsed().as_secs_f64();
    println!(
        "{{\"what\":\"train\",\"path\":\"{}\",\"threads\":{threads},\"seed\":{seed},\"env_steps\":{},\"episodes\":{},\"seconds\":{seconds:.3},\"steps_per_s\":{:.1}}}",
        KernelPath::selected(),
        trainer.env_steps(),
        trainer.episodes_done(),
        trainer.env_steps() as f64 / seconds
    );
}
