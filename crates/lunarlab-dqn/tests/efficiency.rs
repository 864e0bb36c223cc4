//! The data-efficiency options (gradient steps per update, a learning
//! start, epsilon on an env-step schedule, hard target updates, resets,
//! pretraining on the demonstrations): their counts and schedules against
//! values worked out by hand, resume bit for bit, and bad values refused.

use lunarlab_dqn::{DqnConfig, GuideConfig, ResetConfig, ResetMode};

mod common;
use common::{refusal, trainer};

/// Every efficiency option on, on a network small enough for a test.
fn efficient() -> DqnConfig {
    DqnConfig {
        hidden: vec![16, 8],
        batch_size: 16,
        replay_capacity: 2_000,
        episodes: 6,
        learn_every: 2,
        gradient_steps: 3,
        learning_starts: 150,
        epsilon_decay_steps: 400,
        target_update_every: 7,
        n_step: 5,
        reset: ResetConfig {
            every_updates: 40,
            mode: ResetMode::ShrinkPerturb,
            until_updates: 500,
            ..ResetConfig::default()
        },
        guide: GuideConfig {
            demo_episodes: 1,
            pretrain_updates: 25,
            margin_weight: 5.0,
            ..GuideConfig::default()
        },
        env: lunarlab_env::LunarLanderConfig {
            max_episode_steps: 120,
            ..Default::default()
        },
        ..DqnConfig::default()
    }
}

#[test]
fn updates_follow_the_ratio_the_start_and_the_pretraining_count() {
    let config = efficient();
    let mut t = trainer(&config, 3);
    // The demonstration episode: updates every 2nd env step from step 150
    // (a batch of 16 is stored by then), 3 each, then 25 pretraining updates.
    let first = t.train_episode().unwrap();
    let steps = t.env_steps();
    let due = |n: u64| (config.learning_starts..=n).filter(|s| s % 2 == 0).count() as u64;
    assert_eq!(first.updates, Some(3 * due(steps) + 25));
    assert_eq!(t.updates(), 3 * due(steps) + 25);
    let second = t.train_episode().unwrap();
    assert_eq!(second.updates, Some(3 * due(t.env_steps()) + 25));
    assert_eq!(config.replay_ratio(), 1.5);
}

#[test]
fn epsilon_falls_linearly_in_env_steps_to_its_floor() {
    let config = efficient();
    assert_eq!(config.epsilon_now(0, 0), 1.0);
    assert_eq!(config.epsilon_now(9, 100), 1.0 + (0.01 - 1.0) * 0.25);
    assert_eq!(config.epsilon_now(3, 200), 1.0 + (0.01 - 1.0) * 0.5);
    assert_eq!(config.epsilon_now(0, 400), 0.01);
    assert_eq!(config.epsilon_now(0, 10_000), 0.01);
    // Off, it is the paper's per-episode decay whatever the steps.
    let paper = DqnConfig::default();
    assert_eq!(paper.epsilon_now(1, 10_000), 0.995);
    // A training episode logs the value at its first step.
    let mut t = trainer(&config, 3);
    t.train_episode().unwrap();
    let steps = t.env_steps();
    let row = t.train_episode().unwrap();
    assert_eq!(row.epsilon, config.epsilon_now(1, steps));
}

#[test]
fn a_hard_target_update_copies_the_online_network_every_n_updates() {
    let config = DqnConfig {
        reset: ResetConfig::default(),
        ..efficient()
    };
    let mut t = trainer(&config, 5);
    t.train_episode().unwrap();
    t.train_episode().unwrap();
    let agent = t.agent();
    // The last sync was at the last multiple of 7; every update since moved
    // only the online network.
    let since = t.updates() % 7;
    assert_eq!(
        agent.target().params() == agent.online().params(),
        since == 0
    );
    let mut copy = agent.clone();
    copy.sync_target();
    assert_eq!(copy.target().params(), copy.online().params());
}

#[test]
fn a_last_layer_reset_keeps_the_first_layers_and_resets_both_networks() {
    let config = efficient();
    let mut t = trainer(&config, 7);
    t.train_episode().unwrap();
    let mut agent = t.agent().clone();
    let before = agent.online().params().to_vec();
    let last = ResetConfig {
        every_updates: 1,
        layers: 1,
        ..ResetConfig::default()
    };
    let mut rng = lunarlab_rng::Generator::from_seed(1);
    agent.reset(&last, &mut rng).unwrap();
    let from = agent.online().last_layers_offset(1);
    // 8*16 + 16 + 16*8 + 8 parameters before the last layer.
    assert_eq!(from, 8 * 16 + 16 + 16 * 8 + 8);
    assert_eq!(agent.online().params()[..from], before[..from]);
    let mut fresh_rng = lunarlab_rng::Generator::from_seed(1);
    let fresh = lunarlab_dqn::Mlp::new(agent.online().sizes(), &mut fresh_rng).unwrap();
    assert_eq!(agent.online().params()[from..], fresh.params()[from..]);
    assert_eq!(agent.target().params()[from..], fresh.params()[from..]);
}

#[test]
fn every_efficiency_option_resumes_bit_identically() {
    let (whole, _) = common::assert_resumes_bit_identically(&efficient(), 6, &[1, 3], |_| {});
    assert!(whole.updates() > 40, "a reset happened");
}

#[test]
fn bad_values_are_refused_with_the_key_the_value_and_the_range() {
    for (toml, key, range) in [
        ("gradient_steps = 0", "gradient_steps", "1 to 64"),
        ("gradient_steps = 65", "gradient_steps", "1 to 64"),
        ("n_step = 21", "n_step", "1 to 20"),
        (
            "learning_starts = 1000000000",
            "learning_starts",
            "0 to 100000000",
        ),
        (
            "[reset]\nlayers = 9",
            "reset.layers",
            "1 to the number of layers",
        ),
        ("[reset]\nshrink = 1.0", "reset.shrink", "in [0, 1)"),
        ("[reset]\nmode = \"sideways\"", "mode", "last-layers"),
        (
            "[guide]\npretrain_updates = 10",
            "guide.pretrain_updates",
            "demo_episodes >= 1",
        ),
    ] {
        let err = refusal(toml);
        assert!(err.contains(key) && err.contains(range), "{toml}: {err}");
    }
    let err = refusal("[reset]\nevery_updates = 10\nlayers = 0");
    assert!(err.contains("reset.layers") && err.contains('0'), "{err}");
}

#[test]
fn off_by_default_and_left_out_of_written_configurations() {
    let paper = DqnConfig::default();
    let text = paper.to_toml();
    for key in [
        "gradient_steps",
        "learning_starts",
        "epsilon_decay_steps",
        "target_update_every",
        "reset",
        "pretrain_updates",
    ] {
        assert!(!text.contains(key), "{key} in {text}");
    }
    let on = efficient();
    assert_eq!(DqnConfig::from_toml_str(&on.to_toml()).unwrap(), on);
}
