//! Learning on tasks with a known answer, and run management: resume,
//! checkpoints that refuse bad files, divergence handling.

use lunarlab_dqn::{
    load_weights, save_weights, Batch, DqnAgent, DqnConfig, DqnError, DqnLearner, Head,
    ReplayBuffer, TargetRule, Transition,
};
use lunarlab_env::LunarLander;
use lunarlab_episode::EpisodeLog;
use lunarlab_rng::Generator;
use lunarlab_shaping::{HeuristicConfig, ShapingMode};

mod common;
use common::{assert_same_state, lander, refusal, trainer};

fn onehot(i: usize) -> [f32; 8] {
    let mut o = [0.0; 8];
    o[i] = 1.0;
    o
}

/// A two-state chain with gamma 0.9. From s0: action 0 goes to s1 (reward
/// 0), action 1 ends with 0.5, actions 2 and 3 end with 0. From s1: action 2
/// ends with 1, the others end with 0. So Q*(s1) = [0, 0, 1, 0] and
/// Q*(s0) = [0.9, 0.5, 0, 0].
fn chain_buffer() -> ReplayBuffer {
    let mut buf = ReplayBuffer::new(8);
    let terminal = onehot(7);
    for a in 0..4u8 {
        let (reward, next, terminated) = match a {
            0 => (0.0, onehot(1), false),
            1 => (0.5, terminal, true),
            _ => (0.0, terminal, true),
        };
        buf.push(&Transition {
            obs: onehot(0),
            action: a,
            reward,
            next_obs: next,
            terminated,
            steps: 1,
        });
        let reward = if a == 2 { 1.0 } else { 0.0 };
        buf.push(&Transition {
            obs: onehot(1),
            action: a,
            reward,
            next_obs: terminal,
            terminated: true,
            steps: 1,
        });
    }
    buf
}

#[test]
fn every_target_rule_learns_a_short_chain() {
    let expected = [[0.9f32, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]];
    for rule in [
        TargetRule::Dqn,
        TargetRule::DoubleDqn,
        TargetRule::DoubleDqnPaper,
        TargetRule::ClippedDoubleQ,
    ] {
        let config = DqnConfig {
            algorithm: rule,
            hidden: vec![32],
            batch_size: 32,
            learning_rate: 3e-3,
            tau: 0.05,
            gamma: 0.9,
            ..DqnConfig::default()
        };
        let mut rng = Generator::from_seed(11);
        let mut agent = DqnAgent::new(&config, &mut rng).unwrap();
        let buf = chain_buffer();
        let mut batch = Batch::with_size(32);
        for _ in 0..1500 {
            buf.sample(&mut rng, &mut batch);
            agent.update(&batch, config.gamma as f32);
        }
        for (s, want) in expected.iter().enumerate() {
            let q = agent.q_values(&onehot(s));
            for a in 0..4 {
                assert!(
                    (q[a] - want[a]).abs() < 0.05,
                    "{rule:?}: Q(s{s}) = {q:?}, want {want:?}"
                );
            }
        }
    }
}

#[test]
fn contextual_bandit_converges_to_expected_rewards() {
    // Context c in 0..4 (one-hot), reward of action a is 1 if a == c else -0.5
    // plus noise; gamma irrelevant (every transition terminal).
    let config = DqnConfig {
        hidden: vec![32],
        batch_size: 64,
        learning_rate: 3e-3,
        ..DqnConfig::default()
    };
    let mut rng = Generator::from_seed(2);
    let mut agent = DqnAgent::new(&config, &mut rng).unwrap();
    let mut buf = ReplayBuffer::new(4000);
    for _ in 0..4000 {
        let c = rng.integers(0, 4) as usize;
        let a = rng.integers(0, 4) as u8;
        let mean = if a as usize == c { 1.0 } else { -0.5 };
        let reward = mean + rng.uniform(-0.3, 0.3) as f32;
        buf.push(&Transition {
            obs: onehot(c),
            action: a,
            reward,
            next_obs: onehot(c),
            terminated: true,
            steps: 1,
        });
    }
    let mut batch = Batch::with_size(64);
    for _ in 0..1500 {
        buf.sample(&mut rng, &mut batch);
        agent.update(&batch, 0.99);
    }
    for c in 0..4 {
        let q = agent.q_values(&onehot(c));
        assert_eq!(
            agent.greedy_action(&onehot(c)) as usize,
            c,
            "context {c}: {q:?}"
        );
        for (a, &qa) in q.iter().enumerate() {
            let want = if a == c { 1.0 } else { -0.5 };
            assert!((qa - want).abs() < 0.1, "context {c}: Q = {q:?}");
        }
    }
}

/// A small, fast LunarLander run (tiny network) for run-management tests.
fn small_config() -> DqnConfig {
    DqnConfig {
        hidden: vec![16],
        batch_size: 16,
        replay_capacity: 300,
        episodes: 4,
        algorithm: TargetRule::ClippedDoubleQ,
        heuristic: HeuristicConfig {
            mode: ShapingMode::Vanishing,
            ..HeuristicConfig::default()
        },
        ..DqnConfig::default()
    }
}

/// Trains until `episodes` are done and returns the new rows.
fn train_to(t: &mut DqnLearner<LunarLander>, episodes: u64) -> Vec<EpisodeLog> {
    common::train_to(t, episodes, |_| {})
}

#[test]
fn resume_continues_bit_identically() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt");
    let config = small_config();

    let mut whole = trainer(&config, 3);
    let whole_log = train_to(&mut whole, 4);
    assert!(whole.replay().len() == 300, "the buffer wrapped around");

    let mut first = trainer(&config, 3);
    let mut log = train_to(&mut first, 2);
    first.save_checkpoint(&path).unwrap();
    drop(first);
    let mut resumed = DqnLearner::resume(&path, lander(&config)).unwrap();
    assert_eq!(resumed.episodes_done(), 2);
    log.extend(train_to(&mut resumed, 4));

    assert_eq!(log, whole_log);
    assert_same_state(&resumed, &whole);
    assert!(whole_log.iter().all(|l| l.loss.is_some_and(f64::is_finite)));
    let steps: u64 = whole_log.iter().map(|l| u64::from(l.length)).sum();
    assert_eq!(whole_log.last().unwrap().env_steps, steps);
    assert!(whole_log
        .iter()
        .all(|l| l.tiles.is_none() && l.updates.is_some()));
}

#[test]
fn same_seed_same_run_other_seed_other_run() {
    let config = DqnConfig {
        episodes: 2,
        ..small_config()
    };
    let run = |seed| {
        let mut t = trainer(&config, seed);
        (train_to(&mut t, 2), t.agent().online().params().to_vec())
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5).1, run(6).1);
}

#[test]
fn episode_seeds_follow_the_shared_rule_and_seeds_are_bounded() {
    let config = DqnConfig {
        episodes: 2,
        ..small_config()
    };
    let mut t = trainer(&config, 9);
    let seeds: Vec<u64> = train_to(&mut t, 2).iter().map(|r| r.seed).collect();
    let (_, mut rule) = lunarlab_episode::EpisodeSeeds::for_run(9);
    assert_eq!(seeds, vec![rule.next_seed(), rule.next_seed()]);
    let err = DqnLearner::new(config.clone(), 1 << 32, lander(&config))
        .err()
        .unwrap();
    assert!(matches!(err, DqnError::Seed(_)), "{err}");
}

#[test]
fn the_agent_trains_in_the_configured_environment() {
    let windy = DqnConfig {
        episodes: 1,
        env: lunarlab_env::LunarLanderConfig {
            enable_wind: true,
            wind_power: 15.0,
            max_episode_steps: 50,
            ..Default::default()
        },
        ..small_config()
    };
    let calm = DqnConfig {
        env: lunarlab_env::LunarLanderConfig {
            enable_wind: false,
            ..windy.env
        },
        ..windy.clone()
    };
    let row = |c: &DqnConfig| train_to(&mut trainer(c, 2), 1)[0];
    let (w, c) = (row(&windy), row(&calm));
    assert!(w.length <= 50 && c.length <= 50);
    assert_ne!(w.score, c.score, "wind changes the episode");
    let err = refusal("[env]\ncontinuous = true");
    assert!(err.contains("env.continuous"), "{err}");
    let err = refusal("[env]\ngravity = 2.0");
    assert!(err.contains("env.gravity") && err.contains('2'), "{err}");
}

#[test]
fn corrupt_truncated_and_mismatched_checkpoints_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt");
    let config = DqnConfig {
        episodes: 1,
        ..small_config()
    };
    let mut t = trainer(&config, 1);
    train_to(&mut t, 1);
    t.save_checkpoint(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let resume = |p: &std::path::Path| DqnLearner::resume(p, lander(&config)).err().unwrap();

    let truncated = dir.path().join("truncated.ckpt");
    std::fs::write(&truncated, &bytes[..bytes.len() - 100]).unwrap();
    let err = resume(&truncated).to_string();
    assert!(err.contains("truncated"), "{err}");

    let flipped = dir.path().join("flipped.ckpt");
    let mut corrupt = bytes.clone();
    let last = corrupt.len() - 1;
    corrupt[last] ^= 0x40;
    std::fs::write(&flipped, &corrupt).unwrap();
    let err = resume(&flipped).to_string();
    assert!(err.contains("checksum"), "{err}");

    let other = DqnConfig {
        hidden: vec![32],
        ..small_config()
    };
    let err = DqnLearner::resume_expecting(&path, &other, lander(&config))
        .err()
        .unwrap();
    assert!(matches!(err, DqnError::Shape(_)), "{err}");
    assert!(err.to_string().contains("[8, 16, 4]"), "{err}");
    let other = DqnConfig {
        gamma: 0.5,
        ..config.clone()
    };
    let err = DqnLearner::resume_expecting(&path, &other, lander(&config))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("another configuration"), "{err}");

    let weights = dir.path().join("online.safetensors");
    save_weights(t.agent().online(), Head::Plain, &weights).unwrap();
    assert_eq!(
        load_weights(&weights, &[8, 16, 4], Head::Plain)
            .unwrap()
            .params(),
        t.agent().online().params()
    );
    let err = load_weights(&weights, &[8, 32, 4], Head::Plain)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("[8, 32, 4]"), "{err}");
    let err = resume(&weights).to_string();
    assert!(err.contains("metadata") || err.contains("format"), "{err}");
}

#[test]
fn a_nan_loss_stops_training_and_keeps_the_last_good_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt");
    let config = DqnConfig {
        episodes: 2,
        ..small_config()
    };
    let mut t = trainer(&config, 4);
    train_to(&mut t, 2);
    t.save_checkpoint(&path).unwrap();
    let good = std::fs::read(&path).unwrap();

    let mut t = DqnLearner::resume(&path, lander(&config)).unwrap();
    t.agent_mut().online_mut().params_mut()[0] = f32::NAN;
    let err = t.train_episode().err().unwrap();
    assert!(matches!(err, DqnError::NonFiniteLoss { .. }), "{err}");
    assert!(err.to_string().contains("diverged"), "{err}");
    assert_eq!(
        std::fs::read(&path).unwrap(),
        good,
        "the checkpoint was not touched"
    );
    let back = DqnLearner::resume(&path, lander(&config)).unwrap();
    assert_eq!(back.episodes_done(), 2);
    assert!(back.agent().online().params().iter().all(|p| p.is_finite()));
}
