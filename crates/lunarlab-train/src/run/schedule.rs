//! Training many seeds on a few cores: [`train_all`] starts them in the
//! caller's order (so a caller that puts the longest first, by
//! [`expected_cost`], has a short tail) and shares the cores among the seeds
//! running at the time, so a seed left alone (the tail, or a lone batch-1024
//! run) gets both threads a DQN update can use.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use lunarlab_runs::SeedResult;

use super::{threads_per_seed, Ended, Task, TrainOptions};
use crate::{AgentConfig, RunConfig, StopKind, TrainError};

/// Trains every task, `jobs` at a time, starting them in the tasks' order,
/// and returns their results in that order; `None` if an interrupt stopped
/// them (every unfinished seed has written a checkpoint). Before each
/// episode a seed's learner is given the cores divided among the seeds
/// still running (at most `options.threads_per_seed`): the results are the
/// same bits whatever it gets.
pub fn train_all(
    tasks: &[Task],
    jobs: usize,
    options: &TrainOptions,
) -> Result<Option<Vec<SeedResult>>, TrainError> {
    let workers = jobs.clamp(1, tasks.len().max(1));
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    // The seeds that are or will be training at once: every worker while
    // there are tasks for all of them, then only those left.
    let sharing = || workers.min(tasks.len() - finished.load(Ordering::Relaxed));
    let threads = || share(sharing(), options.threads_per_seed);
    let ended: Mutex<Vec<Option<Result<Ended, TrainError>>>> =
        Mutex::new((0..tasks.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(task) = tasks.get(i) else { break };
                let outcome =
                    task.run
                        .train_seed_sharing(task.seed, &task.label, options, &threads);
                finished.fetch_add(1, Ordering::Relaxed);
                ended.lock().expect("no worker panicked holding it")[i] = Some(outcome);
            });
        }
    });
    let mut results = Vec::with_capacity(tasks.len());
    let mut interrupted = false;
    for outcome in ended.into_inner().expect("no worker panicked holding it") {
        match outcome.expect("every task ran")? {
            Ended::Done(result) => results.push(*result),
            Ended::Interrupted => interrupted = true,
        }
    }
    Ok((!interrupted).then_some(results))
}

/// Threads for each of `sharing` seeds training at once, at most `cap`:
/// the cores divided among them, so a seed alone gets what a DQN update
/// can use (two).
fn share(sharing: usize, cap: usize) -> usize {
    threads_per_seed(sharing, sharing).min(cap.max(1))
}

/// Env steps a tile-coded or deep episode is expected to last, for budgets
/// in episodes: the mean over the committed full run's training episodes
/// (`results/full/data/training-episodes.csv.gz`: 200 to 800 for the
/// tile-coded agents, 330 to 620 for the deep ones).
const EPISODE_STEPS: f64 = 400.0;

/// Seconds per env step on one core of this project's 2-core VMs (the AVX2
/// one): the environment and acting, with a tile-coded update (about
/// 12 s for 2,000 episodes of a tile-coded agent, in the quick preset).
const TABULAR_STEP: f64 = 25e-6;

/// The same for a deep agent without its updates: the environment and one
/// forward pass at batch 1.
const DQN_STEP: f64 = 17e-6;

/// One DQN update at batch `b` on one thread: about 430 µs at 64 and 14
/// times that at 1024 on the AVX2 VM (`examples/bench_update.rs`),
/// linear in between.
fn update_seconds(batch: usize) -> f64 {
    30e-6 + 6.2e-6 * batch as f64
}

/// One SAC or TD3 update of `c` on one thread: its multiply-adds (each
/// critic's forward and backward, their targets' forward, the critics'
/// forward and backward to the action for the actor, the actor's forward
/// at `s` and `s'` and its backward) at the rate a 2-core VM's one core
/// sustains on these sizes.
fn continuous_update_seconds(c: &lunarlab_ac::AcConfig) -> f64 {
    const MACS_PER_SECOND: f64 = 20e9;
    let macs = |sizes: &[usize]| sizes.windows(2).map(|w| (w[0] * w[1]) as f64).sum::<f64>();
    let (critic, actor) = (macs(&c.critic_sizes()), macs(&c.actor_sizes()));
    let per_row = critic * (2.0 * 3.0 + 2.0 + 2.0 * 3.0) + actor * 4.0;
    per_row * c.batch_size as f64 / MACS_PER_SECOND
}

/// What a seed of `config` is expected to cost, in seconds on one core: a
/// static model of its budget (env steps, or episodes of [`EPISODE_STEPS`]
/// steps, whichever ends it first) times the cost of an env step of its
/// family and batch size, plus its validation and held-out episodes. It
/// orders the seeds of a reproduction (longest first) and scales its ETA;
/// only the ratios between configurations matter there, and the ETA is
/// corrected by the time measured.
pub fn expected_cost(config: &RunConfig, eval_episodes: usize) -> f64 {
    let episodes = config.agent.episodes() as f64;
    let capped = episodes * EPISODE_STEPS;
    let steps = match config.stop.rule {
        StopKind::EnvSteps => capped.min(config.stop.env_steps as f64),
        _ => capped,
    };
    let (per_step, greedy_step) = match &config.agent {
        AgentConfig::Tabular(_) => (TABULAR_STEP, TABULAR_STEP),
        AgentConfig::Dqn(c) => (
            DQN_STEP + update_seconds(c.batch_size) * c.replay_ratio(),
            DQN_STEP,
        ),
        AgentConfig::Continuous(c) => (
            DQN_STEP + continuous_update_seconds(c) * c.replay_ratio(),
            DQN_STEP,
        ),
    };
    let trained_episodes = steps / EPISODE_STEPS;
    let v = &config.validation;
    let by_episodes = if v.every > 0 {
        trained_episodes / v.every as f64
    } else {
        0.0
    };
    let by_steps = if v.every_steps > 0 {
        steps / v.every_steps as f64
    } else {
        0.0
    };
    let checks = by_episodes.max(by_steps) * v.episodes as f64;
    let greedy = (checks + eval_episodes as f64) * EPISODE_STEPS * greedy_step;
    steps * per_step + greedy
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{resolve, Overrides, Protocol};

    fn cost(preset: &str, protocol: Protocol, sets: &[&str]) -> f64 {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let config = resolve(&Overrides {
            preset: Some(preset),
            protocol,
            sets: &sets,
            ..Overrides::default()
        })
        .unwrap();
        expected_cost(&config, 100)
    }

    #[test]
    fn a_seed_alone_gets_the_threads_of_all_and_never_more_than_its_cap() {
        let cores = std::thread::available_parallelism().map_or(1, usize::from);
        assert_eq!(share(1, 2), cores.min(2));
        assert_eq!(share(2, 2), (cores / 2).clamp(1, 2));
        assert_eq!(share(0, 2), cores.min(2));
        assert_eq!(share(1, 1), 1);
        assert_eq!(share(1, 0), 1);
    }

    #[test]
    fn batch_1024_costs_most_and_an_env_step_budget_caps_the_cost() {
        let fig2 = cost("fig2-dqn-b1024", Protocol::Paper, &["episodes=300"]);
        let dqn = cost("dqn", Protocol::Paper, &["episodes=600"]);
        let short = cost("dqn", Protocol::Lunarlab, &["stop.env_steps=100000"]);
        let tiles = cost("table1-q-learning", Protocol::Paper, &["episodes=2000"]);
        assert!(
            fig2 > 5.0 * dqn && dqn > short && dqn > tiles,
            "{fig2} {dqn} {short} {tiles}"
        );
        // A budget of env steps counts only the steps an episode cap allows.
        let capped = cost(
            "dqn",
            Protocol::Lunarlab,
            &["stop.env_steps=100000", "episodes=3"],
        );
        assert!(capped < short / 10.0, "{capped} {short}");
    }
}
