//! The update rules on hand-computed examples, and shaping wired into the
//! targets exactly as `Shaping::shape` says.

mod common;

use common::{known_q, known_q_with, observation, train_all, Chain, GOAL};
use lunarlab_shaping::{HeuristicConfig, Shaping, ShapingMode};
use lunarlab_tabular::{
    every_visit_update, first_visit_update, Algorithm, PaperTileCoder, QFunction, Resolution,
    TabularConfig, TabularLearner,
};

fn table() -> PaperTileCoder {
    PaperTileCoder::new(1, Resolution::new([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0])).unwrap()
}

/// An episode visiting (0, a=2), (1, a=1), (0, a=2), (1, a=3) with rewards
/// 1, 2, 3, 4: state-action (0, 2) occurs twice.
fn episode() -> Vec<([f32; 8], usize, f64)> {
    vec![
        (observation(0), 2, 1.0),
        (observation(1), 1, 2.0),
        (observation(0), 2, 3.0),
        (observation(1), 3, 4.0),
    ]
}

#[test]
fn first_visit_updates_each_pair_once_with_the_return_of_its_first_occurrence() {
    // gamma = 0.5, backwards: L3 = 4, L2 = 3 + 2 = 5, L1 = 2 + 2.5 = 4.5,
    // L0 = 1 + 2.25 = 3.25. (0, 2) first occurs at t = 0: its return is 3.25.
    let mut q = table();
    first_visit_update(&mut q, &episode(), 0.5, 0.1);
    assert!((q.value(&observation(0), 2) - 0.325).abs() < 1e-12);
    assert!((q.value(&observation(1), 1) - 0.45).abs() < 1e-12);
    assert!((q.value(&observation(1), 3) - 0.4).abs() < 1e-12);
    assert_eq!(q.tiles_stored(), 2);
}

#[test]
fn every_visit_updates_each_pair_once_towards_the_average_of_its_returns() {
    // (0, 2) occurs at t = 0 and t = 2 with returns 3.25 and 5: average 4.125.
    let mut q = table();
    every_visit_update(&mut q, &episode(), 0.5, 0.1);
    assert!((q.value(&observation(0), 2) - 0.4125).abs() < 1e-12);
    assert!((q.value(&observation(1), 1) - 0.45).abs() < 1e-12);
    assert!((q.value(&observation(1), 3) - 0.4).abs() < 1e-12);
}

#[test]
fn monte_carlo_updates_move_towards_the_return_from_the_current_value() {
    let mut q = table();
    q.update(&observation(1), 3, 2.0);
    first_visit_update(&mut q, &episode(), 0.5, 0.25);
    // 2 + 0.25 * (4 - 2)
    assert!((q.value(&observation(1), 3) - 2.5).abs() < 1e-12);
}

fn shaped_chain_config(mode: ShapingMode) -> TabularConfig {
    let mut config = TabularConfig {
        algorithm: Algorithm::QLearning,
        episodes: 20_000,
        gamma: 0.9,
        ..TabularConfig::default()
    };
    config.learning_rate.alpha0 = 0.5;
    config.learning_rate.decay_every = 20;
    config.exploration.epsilon = 0.3;
    config.coder.resolution = Resolution::new([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0]);
    config.heuristic = HeuristicConfig {
        mode,
        alpha0: 1.0,
        decay: 1.0,
        ..HeuristicConfig::default()
    };
    config
}

fn learned(config: TabularConfig) -> Vec<[f64; 4]> {
    let mut trainer = TabularLearner::new(config, 4, Chain::new()).unwrap();
    train_all(&mut trainer);
    (0..GOAL)
        .map(|s| trainer.q().values(&observation(s)))
        .collect()
}

fn assert_close(got: &[[f64; 4]], want: &[[f64; 4]], tolerance: f64) {
    for (s, (g, w)) in got.iter().zip(want).enumerate() {
        for a in 0..4 {
            assert!(
                (g[a] - w[a]).abs() < tolerance,
                "state {s} action {a}: learned {}, known {}",
                g[a],
                w[a]
            );
        }
    }
}

#[test]
fn potential_shaping_shifts_q_learnings_answer_by_minus_the_potential() {
    // Ng, Harada and Russell: with F = gamma * Phi(s') - Phi(s) (Phi = 0 at
    // the terminal goal), Q'*(s, a) = Q*(s, a) - w * Phi(s). Here w = 1.
    let config = shaped_chain_config(ShapingMode::Potential);
    let shaping = Shaping::new(config.heuristic).unwrap();
    let got = learned(config);
    let q_star = known_q(0.9, 0.0);
    let want: Vec<[f64; 4]> = (0..GOAL)
        .map(|s| q_star[s].map(|q| q - shaping.potential(&observation(s))))
        .collect();
    assert!(
        shaping.potential(&observation(4)) < -1.0,
        "the shift is large"
    );
    assert_close(&got, &want, 0.02);
}

#[test]
fn vanishing_shaping_learns_the_chain_whose_reward_is_r_minus_w_h() {
    // h(x') = k2 * x'^2 away from the pad (position 0 is inside it): at
    // weight 0.2, reaching the goal (x' = 5) costs 0.5 of its reward of 1.
    let mut config = shaped_chain_config(ShapingMode::Vanishing);
    config.heuristic.alpha0 = 0.2;
    let shaping = Shaping::new(config.heuristic).unwrap();
    let got = learned(config);
    let want = known_q_with(0.9, 0.0, |s, next| {
        let r = if next == GOAL { 1.0 } else { -0.1 };
        shaping.shape(
            r,
            &observation(s),
            &observation(next),
            next == GOAL,
            0.9,
            0.2,
        )
    });
    assert_close(&got, &want, 0.02);
}

#[test]
fn the_heuristic_weight_and_learning_rate_in_the_log_follow_their_schedules() {
    let mut config = shaped_chain_config(ShapingMode::Vanishing);
    config.episodes = 45;
    config.heuristic.alpha0 = 100.0;
    config.heuristic.decay = 0.5;
    config.heuristic.decay_every = 10;
    config.learning_rate.decay_every = 20;
    let mut trainer = TabularLearner::new(config, 0, Chain::new()).unwrap();
    let rows = train_all(&mut trainer);
    assert_eq!(rows.len(), 45);
    assert_eq!(trainer.episodes_done(), 45);
    assert_eq!(rows[9].heuristic_weight, 100.0);
    assert_eq!(rows[10].heuristic_weight, 50.0);
    assert_eq!(rows[44].heuristic_weight, 6.25);
    assert_eq!(rows[19].learning_rate, 0.5);
    assert_eq!(rows[20].learning_rate, 0.5 * 5.0 / 6.0);
    assert!(rows.iter().all(|r| r.shaped_return < r.score));
    assert!(rows.iter().all(|r| r.epsilon == 0.3));
    // env_steps counts every step so far, this episode's included.
    let mut steps = 0;
    for row in &rows {
        steps += u64::from(row.length);
        assert_eq!(row.env_steps, steps, "episode {}", row.episode);
    }
    assert_eq!(trainer.env_steps(), steps);
}
