//! Microseconds per DQN update (batch 64 and 1024) and per greedy action,
//! on one thread, with the paper's network; prints one JSON object per line.
//!
//! `cargo run --release -p lunarlab-dqn --example bench_update -- [--ms 2000] [--no-ftz] [--rule dqn] [--batch 64] [--threads 2] [--updates N] [--layer-norm]`
//!
//! `us` is thread CPU time per call (robust to other processes sharing the
//! cores), `wall_us` wall-clock time; both medians over rounds. Each line
//! names the kernel path it ran (`LUNARLAB_KERNELS` forces one) and the
//! CPU, and compares GFLOP/s with one core's FMA peak measured here by a
//! plain FMA loop (`lunarlab_nn::fma_peak`: the clock `/proc/cpuinfo`
//! reports is the nominal one in VMs, and the vector width is the CPU's,
//! not an assumption).
//!
//! The update is online forward on x, target forward on x', targets, MSE,
//! backward, Adam and soft update: about `4 * batch * 43.3k * 2` FLOP.

use std::time::Instant;

use lunarlab_dqn::{Batch, DqnAgent, DqnConfig, KernelPath, ReplayBuffer, TargetRule, Transition};
use lunarlab_rng::Generator;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Nanoseconds this thread has spent on a CPU (Linux `schedstat`), so the
/// figures hold on a machine shared with other work; `None` elsewhere.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Runs `f` in rounds of `inner` calls for about `ms` milliseconds of wall
/// time and returns the median microseconds per call over the rounds, as
/// (thread CPU time, wall time); CPU time falls back to wall time.
fn time_us(ms: u64, inner: usize, mut f: impl FnMut()) -> (f64, f64) {
    for _ in 0..inner {
        f();
    }
    let start = Instant::now();
    let (mut cpu, mut wall) = (Vec::new(), Vec::new());
    while start.elapsed().as_millis() < ms as u128 || wall.len() < 5 {
        let (t, c) = (Instant::now(), thread_cpu_ns());
        for _ in 0..inner {
            f();
        }
        let w = t.elapsed().as_secs_f64() * 1e6 / inner as f64;
        wall.push(w);
        cpu.push(match (c, thread_cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 / 1e3 / inner as f64,
            _ => w,
        });
    }
    (median(cpu), median(wall))
}

/// The CPU's model name, as `/proc/cpuinfo` gives it.
fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| Some(l.split(':').nth(1)?.trim().to_string()))
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

/// A replay buffer of 10,000 random transitions.
fn filled_buffer(rng: &mut Generator) -> ReplayBuffer {
    let mut buf = ReplayBuffer::new(10_000);
    for _ in 0..10_000 {
        let mut obs = [0.0f32; 8];
        let mut next = [0.0f32; 8];
        for i in 0..8 {
            obs[i] = rng.uniform(-1.0, 1.0) as f32;
            next[i] = obs[i] + rng.uniform(-0.05, 0.05) as f32;
        }
        buf.push(&Transition {
            obs,
            action: rng.integers(0, 4) as u8,
            reward: rng.uniform(-2.0, 2.0) as f32,
            next_obs: next,
            terminated: rng.random() < 0.01,
            steps: 1,
        });
    }
    buf
}

/// The target rule `--rule` names (DQN by default).
fn rule_of(name: Option<&str>) -> TargetRule {
    match name {
        None | Some("dqn") => TargetRule::Dqn,
        Some("double-dqn") => TargetRule::DoubleDqn,
        Some("clipped-dqn" | "clipped-double-q") => TargetRule::ClippedDoubleQ,
        Some(other) => {
            eprintln!("error: unknown --rule {other}; choose dqn, double-dqn or clipped-dqn");
            std::process::exit(2);
        }
    }
}

fn main() {
    if let Err(e) = KernelPath::requested() {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let ms: u64 = flag("--ms").map_or(2000, |s| s.parse().expect("--ms takes milliseconds"));
    let ftz = !args.iter().any(|a| a == "--no-ftz");
    let layer_norm = args.iter().any(|a| a == "--layer-norm");
    let updates: Option<usize> =
        flag("--updates").map(|s| s.parse().expect("--updates takes a count"));
    let threads: usize =
        flag("--threads").map_or(1, |s| s.parse().expect("--threads takes 1 or 2"));
    let rule = rule_of(flag("--rule").as_deref());
    let path = KernelPath::selected();
    let lunarlab_nn::FmaPeak {
        gflops: peak_gflops,
        simd: peak_simd,
    } = lunarlab_nn::fma_peak();
    let batches: Vec<usize> = match flag("--batch") {
        Some(b) => vec![b.parse().expect("--batch takes a batch size")],
        None => vec![64, 1024],
    };
    for batch_size in batches {
        let config = DqnConfig {
            batch_size,
            flush_denormals: ftz,
            algorithm: rule,
            layer_norm,
            ..DqnConfig::default()
        };
        let mut rng = Generator::from_seed(0);
        let mut agent = DqnAgent::new(&config, &mut rng).unwrap();
        agent.set_threads(threads);
        let buf = filled_buffer(&mut rng);
        let mut batch = Batch::with_size(batch_size);
        // Warm up into a realistic regime (Adam moments small, some subnormal).
        for _ in 0..300 {
            buf.sample(&mut rng, &mut batch);
            agent.update(&batch, 0.99);
        }
        buf.sample(&mut rng, &mut batch);
        if let Some(count) = updates {
            // A fixed amount of work, for timing the whole process from
            // outside (A/B comparisons of two builds).
            for _ in 0..count {
                agent.update(&batch, 0.99);
            }
            continue;
        }
        let inner = if batch_size == 64 { 200 } else { 20 };
        let (us, wall_us) = time_us(ms, inner, || {
            agent.update(&batch, 0.99);
        });
        let macs = agent.online().macs_per_row() as f64;
        let flop = 4.0 * batch_size as f64 * macs * 2.0;
        let gflops = flop / us / 1e3;
        println!(
            "{{\"what\":\"update\",\"batch\":{batch_size},\"threads\":{threads},\"layer_norm\":{layer_norm},\"rule\":\"{}\",\"ftz\":{ftz},\"path\":\"{path}\",\"cpu\":{:?},\"us\":{us:.1},\"wall_us\":{wall_us:.1},\"gflops\":{gflops:.1},\"peak_gflops\":{peak_gflops:.1},\"peak_simd\":\"{peak_simd}\",\"fraction_of_peak\":{:.3}}}",
            rule.name(),
            cpu_name(),
            gflops / peak_gflops
        );
        if batch_size == 64 {
            let obs = [0.1f32, 1.2, 0.0, -0.3, 0.05, 0.0, 0.0, 0.0];
            let (us, wall_us) = time_us(ms, 2000, || {
                std::hint::black_box(agent.greedy_action(std::hint::black_box(&obs)));
            });
            println!("{{\"what\":\"act\",\"batch\":1,\"ftz\":{ftz},\"path\":\"{path}\",\"us\":{us:.2},\"wall_us\":{wall_us:.2}}}");
        }
    }
}
