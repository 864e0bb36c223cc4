//! Each algorithm, on a chain whose Q is known exactly, converges to it.
//!
//! Q-learning learns the optimal Q whatever the behaviour; SARSA and both
//! Monte Carlo variants, acting with a fixed epsilon, learn the Q of the best
//! epsilon-greedy policy (`common::known_q(gamma, eps)`). One grid of width
//! 1 makes the paper's coder an exact table (position p is tile p), and the
//! same holds for the hashed coder with one tiling. 20,000 episodes with
//! `alpha_t = 0.5 * 5 / (5 + t)`, `t` counting periods of 20 episodes; the
//! tolerances (0.02 for the TD methods, 0.03 first-visit, 0.05 every-visit,
//! on values between 0.26 and 0.97) are about twice the errors measured.

mod common;

use common::{known_q, observation, train_all, Chain, GOAL};
use lunarlab_tabular::{
    Algorithm, CoderConfig, CoderKind, Exploration, LearningRate, QFunction, Resolution,
    TabularConfig, TabularLearner, TieBreak,
};

const GAMMA: f64 = 0.9;
const EPSILON: f64 = 0.3;
const EPISODES: u64 = 20_000;

fn chain_config(algorithm: Algorithm, kind: CoderKind, episodes: u64) -> TabularConfig {
    TabularConfig {
        algorithm,
        episodes,
        gamma: GAMMA,
        tie_break: TieBreak::Lowest,
        learning_rate: LearningRate {
            alpha0: 0.5,
            c: 5.0,
            decay_every: 20,
        },
        exploration: Exploration {
            epsilon: EPSILON,
            epsilon_final: EPSILON,
            decay_episodes: 0,
        },
        coder: CoderConfig {
            kind,
            tilings: 1,
            resolution: Resolution::new([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0]),
            clip_low: [0.0; 8],
            clip_high: [GOAL as f64, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            ..CoderConfig::default()
        },
        ..TabularConfig::default()
    }
}

/// Trains and returns the largest |Q - Q_known| over every non-goal state
/// and action, with the two tables side by side for the failure message.
fn worst_error(
    algorithm: Algorithm,
    kind: CoderKind,
    episodes: u64,
    epsilon: f64,
) -> (f64, String) {
    let mut trainer =
        TabularLearner::new(chain_config(algorithm, kind, episodes), 7, Chain::new()).unwrap();
    train_all(&mut trainer);
    let want = known_q(GAMMA, epsilon);
    let mut worst: f64 = 0.0;
    let mut report = String::new();
    for (s, row) in want.iter().enumerate() {
        let got = trainer.q().values(&observation(s));
        report.push_str(&format!(
            "\n  state {s}: learned {got:.4?}, known {row:.4?}"
        ));
        for a in 0..4 {
            worst = worst.max((got[a] - row[a]).abs());
        }
    }
    (worst, report)
}

#[test]
fn the_known_q_is_what_the_chain_says() {
    // Spot check of the solver by hand: from position 4, jumping or going
    // right reaches the goal with probability 0.8; slipping stays at 4.
    let q = known_q(GAMMA, 0.0);
    let v4 = q[4].iter().copied().fold(f64::MIN, f64::max);
    assert!((q[4][2] - (0.8 * 1.0 + 0.2 * (-0.1 + GAMMA * v4))).abs() < 1e-9);
    assert_eq!(q[4][2], q[4][3]);
    assert!(q[4][2] > q[4][0]);
}

#[test]
fn q_learning_converges_to_the_optimal_q() {
    let (error, report) = worst_error(Algorithm::QLearning, CoderKind::Paper, EPISODES, 0.0);
    assert!(error < 0.02, "max |Q - Q*| = {error}{report}");
}

#[test]
fn one_hashed_tiling_learns_the_paper_coders_table_bit_for_bit() {
    // Both are then an exact table with weight 1, so every algorithm must
    // produce identical values on either coder.
    for algorithm in [
        Algorithm::QLearning,
        Algorithm::Sarsa,
        Algorithm::McFirstVisit,
        Algorithm::McEveryVisit,
    ] {
        let learned = |kind| {
            let mut trainer =
                TabularLearner::new(chain_config(algorithm, kind, 500), 3, Chain::new()).unwrap();
            train_all(&mut trainer);
            (0..GOAL)
                .map(|s| trainer.q().values(&observation(s)))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            learned(CoderKind::Paper),
            learned(CoderKind::Hashed),
            "{algorithm:?}"
        );
    }
}

#[test]
fn q_learning_on_the_hashed_coder_converges_too() {
    let (error, report) = worst_error(Algorithm::QLearning, CoderKind::Hashed, EPISODES, 0.0);
    assert!(error < 0.02, "max |Q - Q*| = {error}{report}");
}

#[test]
fn sarsa_converges_to_the_epsilon_greedy_optimum() {
    let (error, report) = worst_error(Algorithm::Sarsa, CoderKind::Paper, EPISODES, EPSILON);
    assert!(error < 0.02, "max |Q - Q_eps| = {error}{report}");
}

#[test]
fn first_visit_monte_carlo_converges_to_the_epsilon_greedy_optimum() {
    let (error, report) = worst_error(Algorithm::McFirstVisit, CoderKind::Paper, EPISODES, EPSILON);
    assert!(error < 0.03, "max |Q - Q_eps| = {error}{report}");
}

/// The paper's every-visit variant averages the returns of a state-action's
/// visits *within* an episode before one update; how often a pair recurs is
/// correlated with how the episode goes, so that average is a biased
/// estimate of Q. On this chain the bias is about +0.02 (measured: the error
/// stays at 0.025 after 80,000 episodes while first-visit's falls to 0.011),
/// hence the wider tolerance.
#[test]
fn every_visit_monte_carlo_converges_to_the_epsilon_greedy_optimum() {
    let (error, report) = worst_error(Algorithm::McEveryVisit, CoderKind::Paper, EPISODES, EPSILON);
    assert!(error < 0.05, "max |Q - Q_eps| = {error}{report}");
}
