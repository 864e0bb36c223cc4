//! Evaluation shared by every agent: the paper's four metrics over held-out
//! episodes, and aggregation across training seeds with the interquartile
//! mean and stratified-bootstrap intervals, as rliable computes them.
//!
//! The paper's metrics (its "Metrics" section), over N episodes:
//! * **average score**: mean episode return;
//! * **probability of success**: fraction of episodes whose return exceeds 200;
//! * **average fuel consumption**: mean number of steps that fire an engine;
//! * **average terminal score**: mean reward of an episode's last step
//!   (+100 at rest, -100 crashed or out of bounds, a shaping difference if the
//!   time limit ended it).
//!
//! Evaluation episodes use seeds `seed_base + i` with [`EVAL_SEED_BASE`] =
//! 2^40 by default, apart from every other range
//! ([`lunarlab_env::seeds`]). What an episode amounts to, and what training
//! loops share, is `lunarlab-episode`'s.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod flight;

pub use flight::{fly, Flight, PAD_HALF_WIDTH, STILL_SPEED};
use lunarlab_env::seeds::EVAL_SEED_BASE;
use lunarlab_episode::{EpisodeSummary, EpisodeTracker};
use std::convert::Infallible;

use lunarlab_env::{play, EnvError, Episode, LunarLanderConfig, Pilot, PlayError, Policy, Step};
use lunarlab_rng::Generator;
use serde::{Deserialize, Serialize};

/// A mean and a standard deviation (population, ddof = 0, as numpy's default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
}

impl Stat {
    /// Mean and standard deviation of `values` (NaN for none).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Stat {
        let values: Vec<f64> = values.into_iter().collect();
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        Stat {
            mean,
            std: var.sqrt(),
        }
    }
}

/// The paper's four metrics over a set of episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperMetrics {
    /// Episode return.
    pub average_score: Stat,
    /// Success indicator (return > 200): its mean is the probability.
    pub probability_of_success: Stat,
    /// Steps firing an engine.
    pub average_fuel: Stat,
    /// Reward of the last step.
    pub average_terminal_score: Stat,
    /// Number of episodes.
    pub episodes: usize,
}

impl PaperMetrics {
    /// The four metrics of `episodes`.
    pub fn from_episodes(episodes: &[EpisodeSummary]) -> PaperMetrics {
        PaperMetrics {
            average_score: Stat::of(episodes.iter().map(|e| e.score)),
            probability_of_success: Stat::of(
                episodes.iter().map(|e| f64::from(u8::from(e.success()))),
            ),
            average_fuel: Stat::of(episodes.iter().map(|e| f64::from(e.fuel))),
            average_terminal_score: Stat::of(episodes.iter().map(|e| e.terminal_reward)),
            episodes: episodes.len(),
        }
    }
}

/// Which held-out episodes to play.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EvalConfig {
    /// Number of episodes (the paper: 100).
    pub episodes: usize,
    /// Seed of the first episode; episode `i` uses `seed_base + i`.
    pub seed_base: u64,
    /// The environment to evaluate in.
    pub env: LunarLanderConfig,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            episodes: 100,
            seed_base: EVAL_SEED_BASE,
            env: LunarLanderConfig::default(),
        }
    }
}

/// Every evaluation episode and the paper's metrics over them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// One summary per episode, in seed order.
    pub episodes: Vec<EpisodeSummary>,
    /// The four metrics.
    pub metrics: PaperMetrics,
}

/// Plays one episode of `env` from reset seed `seed` with `policy` (through
/// [`lunarlab_env::play`], the one episode loop) and sums it up.
pub fn run_episode(
    env: LunarLanderConfig,
    seed: u64,
    policy: &mut dyn Policy,
) -> Result<EpisodeSummary, EnvError> {
    let mut tracker = EpisodeTracker::new();
    fly_episode(env, seed, policy, |step| tracker.record(step))?;
    Ok(tracker.finish())
}

/// Plays one episode of `env` from reset seed `seed` with `policy`, handing
/// each step to `record`.
fn fly_episode(
    env: LunarLanderConfig,
    seed: u64,
    policy: &mut dyn Policy,
    mut record: impl FnMut(&Step),
) -> Result<(), EnvError> {
    let episode = Episode {
        config: env,
        seed,
        pilot: Pilot::Policy(Box::new(policy)),
    };
    play::<Infallible>(
        episode,
        |_, _| Ok(()),
        |_, _, step| {
            record(step);
            Ok(())
        },
    )
    .map_err(PlayError::into_env_error)
}

/// Plays `config.episodes` held-out episodes with `policy`.
pub fn evaluate(policy: &mut dyn Policy, config: &EvalConfig) -> Result<Evaluation, EnvError> {
    evaluate_while(policy, config, |_| true)
}

/// Plays held-out episodes in seed order, as [`evaluate`] does, but asks
/// `go_on` after each one (with every episode played so far) whether to
/// play the next: a racing validation check stops early this way once it
/// can no longer win. The episodes it does play are the same, bit for bit,
/// as the first ones of a full evaluation, and the metrics are theirs.
pub fn evaluate_while(
    policy: &mut dyn Policy,
    config: &EvalConfig,
    mut go_on: impl FnMut(&[EpisodeSummary]) -> bool,
) -> Result<Evaluation, EnvError> {
    config.env.validate()?;
    let mut episodes = Vec::with_capacity(config.episodes);
    for i in 0..config.episodes as u64 {
        episodes.push(run_episode(config.env, config.seed_base + i, policy)?);
        if episodes.len() < config.episodes && !go_on(&episodes) {
            break;
        }
    }
    let metrics = PaperMetrics::from_episodes(&episodes);
    Ok(Evaluation { episodes, metrics })
}

/// A statistic across training runs, with 95% bootstrap intervals.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aggregate {
    /// Number of runs.
    pub n: usize,
    /// Mean over runs.
    pub mean: f64,
    /// Interquartile mean: the mean of the middle 50% (rliable's IQM,
    /// `scipy.stats.trim_mean(x, 0.25)`).
    pub iqm: f64,
    /// 95% percentile-bootstrap interval of the mean.
    pub mean_ci: (f64, f64),
    /// 95% percentile-bootstrap interval of the IQM.
    pub iqm_ci: (f64, f64),
}

/// Bootstrap resamples behind every interval across seeds that lunarlab
/// reports (`train`, `eval`, `reproduce`).
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// One value per training seed aggregated as lunarlab reports it:
/// [`BOOTSTRAP_RESAMPLES`] resamples from a stream seeded with 0, so the
/// same values always give the same interval.
pub fn across_seeds(values: &[f64]) -> Aggregate {
    aggregate(values, BOOTSTRAP_RESAMPLES, 0)
}

/// The paper's four metrics aggregated across training seeds, each seed
/// counted by its mean over its held-out episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MetricsAcross {
    /// Average score.
    pub average_score: Aggregate,
    /// Probability of success.
    pub probability_of_success: Aggregate,
    /// Average fuel consumption.
    pub average_fuel: Aggregate,
    /// Average terminal score.
    pub average_terminal_score: Aggregate,
}

impl MetricsAcross {
    /// The four metrics of one evaluation per seed.
    ///
    /// # Panics
    /// If there are no seeds.
    pub fn of<'a>(seeds: impl IntoIterator<Item = &'a PaperMetrics>) -> MetricsAcross {
        let seeds: Vec<&PaperMetrics> = seeds.into_iter().collect();
        let metric = |f: fn(&PaperMetrics) -> f64| {
            across_seeds(&seeds.iter().map(|m| f(m)).collect::<Vec<f64>>())
        };
        MetricsAcross {
            average_score: metric(|m| m.average_score.mean),
            probability_of_success: metric(|m| m.probability_of_success.mean),
            average_fuel: metric(|m| m.average_fuel.mean),
            average_terminal_score: metric(|m| m.average_terminal_score.mean),
        }
    }

    /// The four, named as the paper's tables name them.
    pub fn named(&self) -> [(&'static str, &Aggregate); 4] {
        [
            ("average score", &self.average_score),
            ("probability of success", &self.probability_of_success),
            ("average fuel consumption", &self.average_fuel),
            ("average terminal score", &self.average_terminal_score),
        ]
    }
}

/// rliable's interquartile mean: sort, drop `floor(n / 4)` values at each
/// end, average the rest.
pub fn interquartile_mean(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let cut = sorted.len() / 4;
    let middle = &sorted[cut..sorted.len() - cut];
    middle.iter().sum::<f64>() / middle.len() as f64
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// Aggregates one value per run (one task) over `resamples` bootstrap
/// resamples drawn from a stream seeded with `seed`.
pub fn aggregate(values: &[f64], resamples: usize, seed: u64) -> Aggregate {
    aggregate_tasks(&[values.to_vec()], resamples, seed)
}

/// Aggregates a score matrix given task by task (`tasks[t][r]` = run `r` on
/// task `t`) like rliable: point estimates over all scores, and a 95%
/// stratified bootstrap that resamples runs with replacement independently
/// within each task; the interval is the 2.5th and 97.5th percentiles.
///
/// # Panics
/// If there are no tasks or a task has no runs.
pub fn aggregate_tasks(tasks: &[Vec<f64>], resamples: usize, seed: u64) -> Aggregate {
    assert!(
        !tasks.is_empty() && tasks.iter().all(|t| !t.is_empty()),
        "no scores to aggregate"
    );
    let all: Vec<f64> = tasks.iter().flatten().copied().collect();
    let mut rng = Generator::from_seed(seed);
    let mut means = Vec::with_capacity(resamples);
    let mut iqms = Vec::with_capacity(resamples);
    let mut sample = Vec::with_capacity(all.len());
    for _ in 0..resamples {
        sample.clear();
        for task in tasks {
            for _ in 0..task.len() {
                sample.push(task[rng.integers(0, task.len() as i64) as usize]);
            }
        }
        means.push(mean(&sample));
        iqms.push(interquartile_mean(&sample));
    }
    Aggregate {
        n: all.len(),
        mean: mean(&all),
        iqm: interquartile_mean(&all),
        mean_ci: percentile_interval(&mut means),
        iqm_ci: percentile_interval(&mut iqms),
    }
}

/// The 2.5th and 97.5th percentiles (linear interpolation, numpy's default);
/// NaN without resamples.
fn percentile_interval(values: &mut [f64]) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    values.sort_by(f64::total_cmp);
    let at = |q: f64| {
        let pos = q * (values.len() - 1) as f64;
        let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
        values[lo] + (values[hi] - values[lo]) * (pos - lo as f64)
    };
    (at(0.025), at(0.975))
}

#[cfg(test)]
mod tests {
    use super::*;
    use lunarlab_env::BaselinePolicy;
    use lunarlab_env::Termination;

    #[test]
    fn iqm_drops_a_quarter_at_each_end() {
        assert_eq!(interquartile_mean(&[1.0, 2.0, 3.0, 4.0, 100.0]), 3.0);
        assert_eq!(
            interquartile_mean(&[5.0, 1.0, 9.0, 3.0, 7.0, 100.0, -50.0, 4.0]),
            4.75
        );
        assert_eq!(interquartile_mean(&[2.0, 4.0]), 3.0);
    }

    #[test]
    fn bootstrap_intervals_bracket_the_estimates_and_are_deterministic() {
        let runs = [180.0, 210.0, 250.0, 240.0, 199.0];
        let a = aggregate(&runs, 2000, 7);
        assert_eq!(a, aggregate(&runs, 2000, 7));
        assert!((a.mean - 215.8).abs() < 1e-9);
        assert!(a.mean_ci.0 < a.mean && a.mean < a.mean_ci.1);
        assert!(a.mean_ci.0 >= 180.0 && a.mean_ci.1 <= 250.0);
        assert!(a.iqm_ci.0 <= a.iqm && a.iqm <= a.iqm_ci.1);
        let constant = aggregate(&[3.0; 4], 100, 1);
        assert_eq!(
            (constant.mean_ci, constant.iqm_ci),
            ((3.0, 3.0), (3.0, 3.0))
        );
    }

    #[test]
    fn stratified_bootstrap_keeps_each_tasks_run_count() {
        // Two tasks with very different scales: if resampling mixed tasks the
        // interval of the mean would widen far beyond the within-task spread.
        let tasks = vec![vec![0.0, 1.0, 2.0], vec![1000.0, 1001.0, 1002.0]];
        let a = aggregate_tasks(&tasks, 2000, 3);
        assert!((a.mean - 501.0).abs() < 1e-9);
        assert!(
            a.mean_ci.0 >= 500.0 && a.mean_ci.1 <= 502.0,
            "{:?}",
            a.mean_ci
        );
    }

    #[test]
    fn metrics_follow_the_papers_definitions() {
        let ep = |score: f64, fuel: u32, terminal: f64| EpisodeSummary {
            score,
            length: 100,
            fuel,
            main_engine_steps: fuel,
            side_engine_steps: 0,
            terminal_reward: terminal,
            termination: None,
            truncated: false,
        };
        let m = PaperMetrics::from_episodes(&[ep(250.0, 100, 100.0), ep(150.0, 300, -100.0)]);
        assert_eq!(
            m.average_score,
            Stat {
                mean: 200.0,
                std: 50.0
            }
        );
        assert_eq!(m.probability_of_success.mean, 0.5);
        assert_eq!(m.average_fuel.mean, 200.0);
        assert_eq!(m.average_terminal_score.mean, 0.0);
    }

    #[test]
    fn evaluating_gymnasiums_heuristic_reproduces_its_known_numbers() {
        // Seeds 0..99 of gymnasium's heuristic: mean 252.83, 91 successes
        // (fixtures/gymnasium/heuristic_0_999.json).
        let config = EvalConfig {
            episodes: 100,
            seed_base: 0,
            ..EvalConfig::default()
        };
        let eval = evaluate(&mut BaselinePolicy::heuristic(false), &config).unwrap();
        assert_eq!(eval.episodes.len(), 100);
        assert!(
            (eval.metrics.average_score.mean - 252.83).abs() < 1.0,
            "{:?}",
            eval.metrics
        );
        assert!((eval.metrics.probability_of_success.mean - 0.91).abs() <= 0.02);
        let first = &eval.episodes[0];
        assert_eq!(
            (first.length, first.terminal_reward, first.termination),
            (152, 100.0, Some(Termination::Rested))
        );
        assert!(first.fuel > 0 && first.fuel == first.main_engine_steps + first.side_engine_steps);
    }

    #[test]
    fn an_evaluation_stopped_early_plays_the_first_episodes_of_the_full_one() {
        let config = EvalConfig {
            episodes: 6,
            seed_base: 0,
            ..EvalConfig::default()
        };
        let full = evaluate(&mut BaselinePolicy::heuristic(false), &config).unwrap();
        let mut asked = Vec::new();
        let cut = evaluate_while(&mut BaselinePolicy::heuristic(false), &config, |played| {
            asked.push(played.len());
            played.len() < 4
        })
        .unwrap();
        assert_eq!(cut.episodes, full.episodes[..4]);
        assert_eq!(
            cut.metrics,
            PaperMetrics::from_episodes(&full.episodes[..4])
        );
        assert_eq!(asked, vec![1, 2, 3, 4]);
        // Never asked after the last episode: a full evaluation is the same.
        let mut asked = 0;
        let all = evaluate_while(&mut BaselinePolicy::heuristic(false), &config, |_| {
            asked += 1;
            true
        })
        .unwrap();
        assert_eq!((all, asked), (full, 5));
    }
}
