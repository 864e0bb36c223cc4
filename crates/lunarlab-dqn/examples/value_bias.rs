//! Each target rule's value-estimation bias over training, measured as van
//! Hasselt, Guez and Silver (AAAI 2016) did: the Q the online network
//! predicts at the states its greedy policy visits, against the discounted
//! return that policy then actually collects from them.
//!
//! ```text
//! cargo run --release -p lunarlab-dqn --example value_bias -- \
//!     [--seeds 3] [--steps 300000] [--every 25000] [--episodes 10] [--out value-bias.csv]
//! ```
//!
//! Every rule trains with the paper's hyperparameters and lunarlab's buffer
//! of 10^5 on training seeds 0..seeds. Every `every` env steps (at the end of
//! the episode that crosses it) the greedy policy flies `episodes` episodes
//! on reset seeds from 2^36 (apart from the training, validation 2^39 and
//! test 2^40 seeds); at each visited state `s_t` with greedy action `a_t` it
//! records `Q(s_t, a_t)` and `G_t = sum_k gamma^k r_{t+k}`. Only episodes
//! that terminate count: a hovering episode cut at the time limit has no
//! return for its tail (the CSV counts them). Runs go two at a time.

use lunarlab_env::seeds::MEASURE_SEED_BASE;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use lunarlab_dqn::{DqnConfig, DqnLearner, TargetRule};
use lunarlab_env::{Action, LunarLander};

struct Args {
    seeds: u64,
    steps: u64,
    every: u64,
    episodes: u64,
    out: String,
}

fn parse() -> Result<Args, String> {
    let mut args = Args {
        seeds: 3,
        steps: 300_000,
        every: 25_000,
        episodes: 10,
        out: "value-bias.csv".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let value = it.next().ok_or(format!("{flag} needs a value"))?;
        let number = || {
            value
                .parse::<u64>()
                .ok()
                .filter(|&n| n > 0)
                .ok_or(format!("{flag} = {value}: a positive integer is needed"))
        };
        match flag.as_str() {
            "--seeds" => args.seeds = number()?,
            "--steps" => args.steps = number()?,
            "--every" => args.every = number()?,
            "--episodes" => args.episodes = number()?,
            "--out" => args.out = value,
            _ => return Err(format!("unknown flag {flag}")),
        }
    }
    Ok(args)
}

/// One measurement: mean Q, mean return and the number of states, over the
/// terminated episodes, and how many episodes were cut at the time limit.
fn measure(trainer: &DqnLearner<LunarLander>, episodes: u64) -> (f64, f64, usize, u64) {
    let config = trainer.config();
    let gamma = config.gamma;
    let mut agent = trainer.agent().clone();
    let mut env = LunarLander::new(config.env).expect("the trainer's env config is valid");
    let (mut sum_q, mut sum_g, mut states, mut truncated) = (0.0, 0.0, 0usize, 0u64);
    for k in 0..episodes {
        let mut obs = env.reset(Some(MEASURE_SEED_BASE + k));
        let (mut qs, mut rewards) = (Vec::new(), Vec::new());
        let ended_by_termination = loop {
            let q = agent.q_values(&obs);
            let action = lunarlab_dqn::argmax(&q);
            let step = env
                .step(Action::Discrete(action as u8))
                .expect("a discrete action");
            qs.push(f64::from(q[action]));
            rewards.push(step.reward);
            if step.done() {
                break step.terminated;
            }
            obs = step.obs;
        };
        if !ended_by_termination {
            truncated += 1;
            continue;
        }
        let mut to_go = 0.0;
        for (q, r) in qs.iter().zip(&rewards).rev() {
            to_go = r + gamma * to_go;
            sum_q += q;
            sum_g += to_go;
        }
        states += qs.len();
    }
    if states == 0 {
        return (f64::NAN, f64::NAN, 0, truncated);
    }
    let n = states as f64;
    (sum_q / n, sum_g / n, states, truncated)
}

fn main() -> Result<(), String> {
    let args = parse()?;
    let rules = [
        TargetRule::Dqn,
        TargetRule::DoubleDqn,
        TargetRule::DoubleDqnPaper,
        TargetRule::ClippedDoubleQ,
    ];
    let jobs: Vec<(TargetRule, u64)> = rules
        .iter()
        .flat_map(|&r| (0..args.seeds).map(move |s| (r, s)))
        .collect();
    let next = AtomicUsize::new(0);
    let rows = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                while let Some(&(rule, seed)) = jobs.get(next.fetch_add(1, Ordering::SeqCst)) {
                    let config = DqnConfig {
                        algorithm: rule,
                        replay_capacity: 100_000,
                        episodes: 1_000_000,
                        ..DqnConfig::default()
                    };
                    let env = LunarLander::new(config.env).expect("default env");
                    let mut t = DqnLearner::new(config, seed, env).expect("a valid config");
                    let mut due = args.every;
                    while t.env_steps() < args.steps {
                        t.train_episode().expect("training runs");
                        if t.env_steps() >= due {
                            let (q, g, states, truncated) = measure(&t, args.episodes);
                            let line = format!(
                                "{},{seed},{},{q},{g},{},{states},{truncated}",
                                rule.name(),
                                t.env_steps(),
                                q - g
                            );
                            rows.lock()
                                .unwrap()
                                .push(((rule.name(), seed, t.env_steps()), line));
                            due += args.every;
                        }
                    }
                    eprintln!("{} seed {seed}: done", rule.name());
                }
            });
        }
    });
    let mut rows = rows.into_inner().unwrap();
    rows.sort();
    let lines: Vec<String> = rows.into_iter().map(|(_, line)| line).collect();
    let text = format!(
        "rule,seed,env_steps,mean_q,mean_return,bias,states,truncated_episodes\n{}\n",
        lines.join("\n")
    );
    std::fs::write(&args.out, text).map_err(|e| format!("cannot write {}: {e}", args.out))?;
    eprintln!("wrote {}", args.out);
    Ok(())
}
