//! Property tests: random and extreme actions, under extreme configurations,
//! never panic and never produce a NaN or infinite observation or reward.
//! Each case flies up to 4000 steps with auto-reset; 64 cases per test make
//! about 250,000 steps per action kind (`PROPTEST_CASES=1024` for a longer
//! search).

use lunarlab_env::{Action, LunarLander, LunarLanderConfig};
use proptest::prelude::*;

fn extreme_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1.0f64..1.0,
        Just(0.0),
        Just(-0.0),
        Just(0.5),
        Just(-0.5),
        Just(f64::MAX),
        Just(f64::MIN),
        Just(f64::MIN_POSITIVE),
        Just(5e-324),
        -1e300f64..1e300,
    ]
}

fn config() -> impl Strategy<Value = LunarLanderConfig> {
    (
        any::<bool>(),
        prop_oneof![Just(-11.999), Just(-0.001), -11.99f64..-0.01],
        any::<bool>(),
        prop_oneof![Just(0.0), Just(20.0), 0.0f64..20.0],
        prop_oneof![Just(0.0), Just(2.0), 0.0f64..2.0],
    )
        .prop_map(
            |(continuous, gravity, enable_wind, wind_power, turbulence_power)| LunarLanderConfig {
                continuous,
                gravity,
                enable_wind,
                wind_power,
                turbulence_power,
                max_episode_steps: 1000,
            },
        )
}

fn fly(config: LunarLanderConfig, seed: u64, actions: &[Action]) -> Result<(), TestCaseError> {
    let mut env = LunarLander::new(config).unwrap();
    let obs = env.reset(Some(seed));
    prop_assert!(obs.iter().all(|v| v.is_finite()));
    for (t, &action) in actions.iter().cycle().take(4000).enumerate() {
        let step = env.step(action).unwrap();
        prop_assert!(
            step.obs.iter().all(|v| v.is_finite()),
            "step {t}: {:?}",
            step.obs
        );
        prop_assert!(step.reward.is_finite(), "step {t}: reward {}", step.reward);
        if step.done() {
            env.reset(None);
        }
    }
    Ok(())
}

/// 64 cases, or `PROPTEST_CASES` when it is set.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn discrete_actions_never_break_the_physics(
        config in config(),
        seed in any::<u64>(),
        actions in prop::collection::vec(0u8..4, 1..500),
    ) {
        let config = LunarLanderConfig { continuous: false, ..config };
        let actions: Vec<Action> = actions.into_iter().map(Action::Discrete).collect();
        fly(config, seed, &actions)?;
    }

    #[test]
    fn continuous_actions_never_break_the_physics(
        config in config(),
        seed in any::<u64>(),
        actions in prop::collection::vec((extreme_f64(), extreme_f64()), 1..500),
    ) {
        let config = LunarLanderConfig { continuous: true, ..config };
        let actions: Vec<Action> = actions.into_iter().map(|(a, b)| Action::Continuous([a, b])).collect();
        fly(config, seed, &actions)?;
    }

    #[test]
    fn out_of_range_discrete_actions_are_errors(action in 4u8..=255, seed in any::<u64>()) {
        let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
        env.reset(Some(seed));
        prop_assert!(env.step(Action::Discrete(action)).is_err());
    }
}
