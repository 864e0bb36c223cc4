//! Criterion benchmark of one DQN update (batch 64 and 1024) and one greedy
//! action with the paper's network. `examples/bench_update.rs` prints the
//! same figures as JSON with GFLOP/s, for `bench/dqn_vs_pytorch.py`.

use criterion::{criterion_group, criterion_main, Criterion};
use lunarlab_dqn::{Batch, DqnAgent, DqnConfig, ReplayBuffer, Transition};
use lunarlab_rng::Generator;

fn filled_buffer(rng: &mut Generator) -> ReplayBuffer {
    let mut buf = ReplayBuffer::new(10_000);
    for _ in 0..10_000 {
        let obs: [f32; 8] = std::array::from_fn(|_| rng.uniform(-1.0, 1.0) as f32);
        let next_obs: [f32; 8] = std::array::from_fn(|i| obs[i] + rng.uniform(-0.05, 0.05) as f32);
        buf.push(&Transition {
            obs,
            action: rng.integers(0, 4) as u8,
            reward: rng.uniform(-2.0, 2.0) as f32,
            next_obs,
            terminated: rng.random() < 0.01,
            steps: 1,
        });
    }
    buf
}

fn bench(c: &mut Criterion) {
    let mut rng = Generator::from_seed(0);
    let buf = filled_buffer(&mut rng);
    for batch_size in [64usize, 1024] {
        let config = DqnConfig {
            batch_size,
            ..DqnConfig::default()
        };
        let mut agent = DqnAgent::new(&config, &mut rng).unwrap();
        let mut batch = Batch::with_size(batch_size);
        for _ in 0..300 {
            buf.sample(&mut rng, &mut batch);
            agent.update(&batch, 0.99);
        }
        c.bench_function(&format!("update_batch_{batch_size}"), |b| {
            b.iter(|| agent.update(&batch, 0.99))
        });
        if batch_size == 64 {
            let obs = [0.1f32, 1.2, 0.0, -0.3, 0.05, 0.0, 0.0, 0.0];
            c.bench_function("greedy_action", |b| {
                b.iter(|| agent.greedy_action(std::hint::black_box(&obs)))
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
