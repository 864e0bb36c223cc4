//! Tabular training speed on one core, with the environment's own share
//! measured inside the same run, so the agent's overhead is visible.
//!
//! ```text
//! cargo run --release -p lunarlab-tabular --example train_throughput -- --episodes 1000
//! ```
//!
//! For each setup it trains from an empty table for `--episodes` episodes
//! (default 1000) in Lunar Lander wrapped in `Timed`, which adds up the wall
//! time spent inside `reset` and `step`. It prints one JSON line per setup:
//! training steps/s, environment steps/s (steps over time inside the env),
//! agent µs per step, and the agent's overhead as a share of the env step
//! (the target is under 20%). A first line times the environment alone with
//! uniformly random actions, for reference.

use std::time::{Duration, Instant};

use lunarlab_env::{
    Action, BaselinePolicy, Env, EnvError, LunarLander, LunarLanderConfig, Observation, Policy,
    Step,
};
use lunarlab_tabular::{Algorithm, CoderKind, Preset, Resolution, TabularConfig, TabularLearner};

/// Wraps an environment and adds up the wall time spent inside it, so a
/// training step splits into the environment's share and the agent's.
struct Timed<E> {
    /// The wrapped environment.
    inner: E,
    /// Time spent in `reset` and `step` so far.
    elapsed: Duration,
    /// Steps taken so far.
    steps: u64,
}

impl<E> Timed<E> {
    /// Starts timing `inner` from zero.
    fn new(inner: E) -> Timed<E> {
        Timed {
            inner,
            elapsed: Duration::ZERO,
            steps: 0,
        }
    }
}

impl<E: Env> Env for Timed<E> {
    fn reset(&mut self, seed: Option<u64>) -> Observation {
        let start = Instant::now();
        let obs = self.inner.reset(seed);
        self.elapsed += start.elapsed();
        obs
    }

    fn step(&mut self, action: Action) -> Result<Step, EnvError> {
        let start = Instant::now();
        let step = self.inner.step(action);
        self.elapsed += start.elapsed();
        self.steps += 1;
        step
    }
}

fn setups() -> Vec<(&'static str, TabularConfig)> {
    let with = |algorithm, kind, tilings, preset| {
        let mut c = TabularConfig {
            algorithm,
            ..TabularConfig::default()
        };
        c.coder.kind = kind;
        c.coder.tilings = tilings;
        c.coder.resolution = Resolution::preset(preset);
        c
    };
    vec![
        (
            "q-learning paper T=1 res1",
            with(Algorithm::QLearning, CoderKind::Paper, 1, Preset::Res1),
        ),
        (
            "q-learning paper T=8 res2",
            with(Algorithm::QLearning, CoderKind::Paper, 8, Preset::Res2),
        ),
        (
            "q-learning hashed T=8 res2",
            with(Algorithm::QLearning, CoderKind::Hashed, 8, Preset::Res2),
        ),
        (
            "sarsa paper T=1 res1",
            with(Algorithm::Sarsa, CoderKind::Paper, 1, Preset::Res1),
        ),
        (
            "mc-first-visit paper T=1 res1",
            with(Algorithm::McFirstVisit, CoderKind::Paper, 1, Preset::Res1),
        ),
        (
            "mc-every-visit paper T=1 res1",
            with(Algorithm::McEveryVisit, CoderKind::Paper, 1, Preset::Res1),
        ),
    ]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut episodes = 1000u64;
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [flag, value] = args.as_slice() {
        if flag == "--episodes" {
            episodes = value.parse()?;
        }
    }

    let mut env = LunarLander::new(LunarLanderConfig::default())?;
    let mut random = BaselinePolicy::by_name("random", 1, false).expect("random is a baseline");
    let (mut steps, start) = (0u64, Instant::now());
    let mut obs = env.reset(Some(0));
    while start.elapsed().as_secs_f64() < 3.0 {
        let step = env.step(random.act(&obs))?;
        steps += 1;
        obs = if step.done() {
            env.reset(None)
        } else {
            step.obs
        };
    }
    println!(
        "{{\"setup\":\"env alone, random actions\",\"steps\":{steps},\"steps_per_s\":{:.0}}}",
        steps as f64 / start.elapsed().as_secs_f64()
    );

    for (name, mut config) in setups() {
        config.episodes = episodes;
        let env = Timed::new(LunarLander::new(config.env)?);
        let mut trainer = TabularLearner::new(config, 0, env)?;
        let start = Instant::now();
        while trainer.episodes_done() < episodes {
            trainer.train_episode()?;
        }
        let total = start.elapsed().as_secs_f64();
        let timed = trainer.env();
        let env_s = timed.elapsed.as_secs_f64();
        let steps = timed.steps as f64;
        println!(
            "{{\"setup\":\"{name}\",\"episodes\":{episodes},\"steps\":{},\"train_steps_per_s\":{:.0},\"env_steps_per_s\":{:.0},\"env_us_per_step\":{:.3},\"agent_us_per_step\":{:.3},\"agent_overhead\":{:.4}}}",
            timed.steps,
            steps / total,
            steps / env_s,
            1e6 * env_s / steps,
            1e6 * (total - env_s) / steps,
            (total - env_s) / env_s
        );
    }
    Ok(())
}
