//! Criterion benchmarks of the environment: one step, one reset, a vector
//! step. `bench/compare_gymnasium.py` puts the same figures next to
//! gymnasium's; these are for tracking lunarlab's own speed over time.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use lunarlab_env::{
    Action, AutoresetMode, BaselinePolicy, LunarLander, LunarLanderConfig, Policy, VectorEnv,
};

fn step_random_autoreset(c: &mut Criterion) {
    let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
    let mut policy = BaselinePolicy::by_name("random", 1, false).unwrap();
    let mut obs = env.reset(Some(0));
    c.bench_function("step (random actions, auto-reset)", |b| {
        b.iter(|| {
            let step = env.step(policy.act(&obs)).unwrap();
            obs = if step.done() {
                env.reset(None)
            } else {
                step.obs
            };
        })
    });
}

fn reset(c: &mut Criterion) {
    let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
    let mut seed = 0;
    c.bench_function("reset (fresh world, seeded)", |b| {
        b.iter(|| {
            seed += 1;
            env.reset(Some(seed))
        })
    });
}

fn vector_step(c: &mut Criterion) {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let envs = 16;
    let mut group = c.benchmark_group("vector step");
    group.throughput(Throughput::Elements(envs as u64));
    for threads in [1, threads] {
        let config = LunarLanderConfig::default();
        let mut vec = VectorEnv::new(config, envs, AutoresetMode::NextStep, threads).unwrap();
        let mut policy = BaselinePolicy::by_name("random", 1, false).unwrap();
        vec.reset(Some(0));
        group.bench_function(format!("{envs} envs, {threads} threads"), |b| {
            b.iter_batched(
                || -> Vec<Action> { (0..envs).map(|_| policy.act(&[0.0; 8])).collect() },
                |actions| {
                    vec.step(&actions).unwrap();
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, step_random_autoreset, reset, vector_step);
criterion_main!(benches);
