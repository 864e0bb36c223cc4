//! Determinism, time limits, seeding and errors of a single environment.

use lunarlab_env::{heuristic_action, Action, EnvError, LunarLander, LunarLanderConfig, Step};

fn play(env: &mut LunarLander, seed: Option<u64>, actions: &[Action]) -> Vec<Step> {
    env.reset(seed);
    let mut steps = Vec::new();
    for &a in actions {
        let step = env.step(a).unwrap();
        steps.push(step);
        if step.done() {
            break;
        }
    }
    steps
}

fn bits(steps: &[Step]) -> Vec<([u32; 8], u64, bool, bool)> {
    steps
        .iter()
        .map(|s| {
            (
                s.obs.map(f32::to_bits),
                s.reward.to_bits(),
                s.terminated,
                s.truncated,
            )
        })
        .collect()
}

fn some_actions() -> Vec<Action> {
    (0..400)
        .map(|i| Action::Discrete(((i * 7 + i / 13) % 4) as u8))
        .collect()
}

#[test]
fn same_seed_and_actions_give_the_same_episode_whatever_ran_before() {
    let actions = some_actions();
    let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
    let first = bits(&play(&mut env, Some(7), &actions));
    for seed in [1, 2, 3] {
        play(&mut env, Some(seed), &actions);
    }
    let again = bits(&play(&mut env, Some(7), &actions));
    let mut fresh = LunarLander::new(LunarLanderConfig::default()).unwrap();
    let other_instance = bits(&play(&mut fresh, Some(7), &actions));
    assert_eq!(first, again);
    assert_eq!(first, other_instance);
    assert!(first.len() > 10);
}

#[test]
fn reset_without_seed_continues_the_stream_like_gymnasium() {
    let config = LunarLanderConfig::default();
    let (mut a, mut b) = (
        LunarLander::new(config).unwrap(),
        LunarLander::new(config).unwrap(),
    );
    let first = a.reset(Some(3));
    b.reset(Some(3));
    let (second_a, second_b) = (a.reset(None), b.reset(None));
    assert_eq!(second_a, second_b, "the continued stream is deterministic");
    assert_ne!(second_a, first, "the next episode is a new one");
    let mut unseeded = LunarLander::new(config).unwrap();
    let mut unseeded_too = LunarLander::new(config).unwrap();
    assert_ne!(
        unseeded.reset(None),
        unseeded_too.reset(None),
        "fresh entropy per env"
    );
}

#[test]
fn time_limit_truncates_without_terminating() {
    let config = LunarLanderConfig {
        max_episode_steps: 30,
        ..LunarLanderConfig::default()
    };
    let mut env = LunarLander::new(config).unwrap();
    let mut obs = env.reset(Some(0));
    for t in 1..=30 {
        let step = env.step(heuristic_action(&obs, false)).unwrap();
        assert_eq!(step.truncated, t == 30, "step {t}");
        assert!(!step.terminated);
        obs = step.obs;
    }
    assert_eq!(env.step(Action::Discrete(0)), Err(EnvError::EpisodeOver));
    env.reset(Some(0));
    assert_eq!(env.elapsed_steps(), 0);
}

#[test]
fn engine_power_is_reported_for_the_fuel_metric() {
    let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
    env.reset(Some(0));
    let main = env.step(Action::Discrete(2)).unwrap();
    assert_eq!((main.main_power, main.side_power), (1.0, 0.0));
    let side = env.step(Action::Discrete(1)).unwrap();
    assert_eq!((side.main_power, side.side_power), (0.0, 1.0));
    assert!(side.fired_engine() && !env.step(Action::Discrete(0)).unwrap().fired_engine());

    let config = LunarLanderConfig {
        continuous: true,
        ..LunarLanderConfig::default()
    };
    let mut env = LunarLander::new(config).unwrap();
    env.reset(Some(0));
    let both = env.step(Action::Continuous([0.5, -0.8])).unwrap();
    // Float64 throttles, as gymnasium's `action.astype(np.float64)`.
    assert_eq!((both.main_power, both.side_power), (0.75, 0.8));
    let clipped = env.step(Action::Continuous([7.0, -3.0])).unwrap();
    assert_eq!((clipped.main_power, clipped.side_power), (1.0, 1.0));
    let idle = env.step(Action::Continuous([0.0, 0.5])).unwrap();
    assert_eq!((idle.main_power, idle.side_power), (0.0, 0.0));
}

#[test]
fn bad_actions_are_refused_and_change_nothing() {
    let actions = some_actions();
    let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
    let clean = bits(&play(&mut env, Some(5), &actions));

    env.reset(Some(5));
    let mut steps = Vec::new();
    for &a in &actions {
        assert_eq!(
            env.step(Action::Discrete(4)),
            Err(EnvError::DiscreteActionOutOfRange(4))
        );
        assert!(matches!(
            env.step(Action::Continuous([0.0, 0.0])),
            Err(EnvError::WrongActionKind { .. })
        ));
        let step = env.step(a).unwrap();
        steps.push(step);
        if step.done() {
            break;
        }
    }
    assert_eq!(bits(&steps), clean);

    let mut continuous = LunarLander::new(LunarLanderConfig {
        continuous: true,
        ..LunarLanderConfig::default()
    })
    .unwrap();
    continuous.reset(Some(0));
    for bad in [
        [f64::NAN, 0.0],
        [0.0, f64::INFINITY],
        [f64::NEG_INFINITY, f64::NAN],
    ] {
        let err = continuous.step(Action::Continuous(bad)).unwrap_err();
        assert!(matches!(err, EnvError::NonFiniteAction(..)), "{err}");
        assert!(err.to_string().contains("finite"));
    }
    assert!(continuous.step(Action::Discrete(1)).is_err());
}

#[test]
fn step_before_reset_is_an_error() {
    let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
    let err = env.step(Action::Discrete(0)).unwrap_err();
    assert_eq!(err, EnvError::StepBeforeReset);
    assert!(err.to_string().contains("reset"));
}

#[test]
fn configs_out_of_gymnasiums_ranges_are_refused_with_the_field_named() {
    let base = LunarLanderConfig::default();
    let with = |f: &dyn Fn(&mut LunarLanderConfig)| {
        let mut c = base;
        f(&mut c);
        c
    };
    let cases = [
        ("gravity", with(&|c| c.gravity = -12.0)),
        ("gravity", with(&|c| c.gravity = 0.0)),
        ("gravity", with(&|c| c.gravity = 3.0)),
        ("gravity", with(&|c| c.gravity = f64::NAN)),
        ("wind_power", with(&|c| c.wind_power = 20.5)),
        ("wind_power", with(&|c| c.wind_power = -1.0)),
        ("wind_power", with(&|c| c.wind_power = f64::INFINITY)),
        ("turbulence_power", with(&|c| c.turbulence_power = 2.1)),
        ("turbulence_power", with(&|c| c.turbulence_power = f64::NAN)),
        ("max_episode_steps", with(&|c| c.max_episode_steps = 0)),
    ];
    for (field, config) in cases {
        let err = LunarLander::new(config)
            .err()
            .unwrap_or_else(|| panic!("{config:?} accepted"));
        assert!(
            matches!(&err, EnvError::Config(c) if c.key == field),
            "{err}"
        );
        assert!(err.to_string().contains(field), "{err}");
    }
    for gravity in [-11.99, -0.01, -10.0] {
        assert!(LunarLander::new(LunarLanderConfig { gravity, ..base }).is_ok());
    }
}

#[test]
fn public_state_matches_the_observation_and_gymnasiums_definitions() {
    use lunarlab_env::consts::{CHUNKS, FPS, H, W};
    let mut env = LunarLander::new(LunarLanderConfig::default()).unwrap();
    assert!(env.public_state().is_none());
    let mut obs = env.reset(Some(3));
    let mut state = env.public_state().unwrap();
    assert_eq!((state.wind_idx, state.torque_idx), (None, None));
    assert_eq!(state.helipad_y, H / 4.0);
    assert_eq!(state.helipad_x1, state.terrain_x[CHUNKS / 2 - 1]);
    assert_eq!(state.helipad_x2, state.terrain_x[CHUNKS / 2 + 1]);
    assert_eq!(state.terrain_y[CHUNKS / 2], 0.99 * H / 4.0);
    for _ in 0..2000 {
        let lander = state.lander;
        let x = (f64::from(lander.position.0) - W / 2.0) / (W / 2.0);
        assert_eq!(obs[0], x as f32);
        assert_eq!(
            obs[2],
            (f64::from(lander.linear_velocity.0) * (W / 2.0) / FPS) as f32
        );
        assert_eq!(obs[4], lander.angle);
        assert_eq!(obs[6] == 1.0, state.ground_contact[0]);
        assert_eq!(obs[7] == 1.0, state.ground_contact[1]);
        assert!(state.prev_shaping.is_some());
        let step = env.step(Action::Discrete(0)).unwrap();
        obs = step.obs;
        state = env.public_state().unwrap();
        if step.termination == Some(lunarlab_env::Termination::Crashed) {
            assert!(state.game_over);
        }
        if step.done() {
            break;
        }
    }
    let mut windy = LunarLander::new(LunarLanderConfig {
        enable_wind: true,
        ..LunarLanderConfig::default()
    })
    .unwrap();
    windy.reset(Some(0));
    let (w, t) = {
        let s = windy.public_state().unwrap();
        (s.wind_idx.unwrap(), s.torque_idx.unwrap())
    };
    windy.step(Action::Discrete(0)).unwrap();
    let s = windy.public_state().unwrap();
    assert_eq!((s.wind_idx, s.torque_idx), (Some(w + 1), Some(t + 1)));
}
