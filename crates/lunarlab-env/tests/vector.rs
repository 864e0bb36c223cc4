//! The vector environment: gymnasium's per-copy seeding, both auto-reset
//! modes, and identical results on one thread or several.

use lunarlab_env::{
    Action, AutoresetMode, BaselinePolicy, EnvError, LunarLander, LunarLanderConfig, Policy,
    VectorEnv,
};

fn random_actions(policy: &mut BaselinePolicy, n: usize) -> Vec<Action> {
    (0..n).map(|_| policy.act(&[0.0; 8])).collect()
}

#[test]
fn copies_are_seeded_seed_plus_index() {
    let config = LunarLanderConfig::default();
    let mut vec = VectorEnv::new(config, 4, AutoresetMode::NextStep, 1).unwrap();
    let obs = vec.reset(Some(10));
    for (i, o) in obs.iter().enumerate() {
        let mut single = LunarLander::new(config).unwrap();
        assert_eq!(*o, single.reset(Some(10 + i as u64)));
    }
}

/// Copy 0 of a vector env, stepped with the same actions as a single env
/// that is reset by hand the way each mode prescribes.
fn follow_copy_zero(mode: AutoresetMode) {
    let config = LunarLanderConfig::default();
    let mut vec = VectorEnv::new(config, 3, mode, 1).unwrap();
    let mut single = LunarLander::new(config).unwrap();
    vec.reset(Some(0));
    single.reset(Some(0));
    let mut policy = BaselinePolicy::by_name("random", 9, false).unwrap();
    let mut single_needs_reset = false;
    let mut episodes_ended = 0;
    for _ in 0..600 {
        let actions = random_actions(&mut policy, 3);
        let batch = vec.step(&actions).unwrap();
        let got = batch.steps[0];
        if single_needs_reset {
            single_needs_reset = false;
            assert_eq!(got.obs, single.reset(None));
            assert_eq!(
                (got.reward, got.terminated, got.truncated),
                (0.0, false, false)
            );
            continue;
        }
        let want = single.step(actions[0]).unwrap();
        assert_eq!(
            (got.reward, got.terminated, got.truncated),
            (want.reward, want.terminated, want.truncated)
        );
        if want.done() {
            episodes_ended += 1;
            match mode {
                AutoresetMode::NextStep => {
                    assert_eq!(got.obs, want.obs);
                    assert_eq!(batch.final_obs[0], None);
                    single_needs_reset = true;
                }
                AutoresetMode::SameStep => {
                    assert_eq!(batch.final_obs[0], Some(want.obs));
                    assert_eq!(got.obs, single.reset(None));
                }
            }
        } else {
            assert_eq!(got.obs, want.obs);
            assert_eq!(batch.final_obs[0], None);
        }
    }
    assert!(episodes_ended >= 3, "only {episodes_ended} episodes ended");
}

#[test]
fn next_step_autoreset_matches_gymnasiums_default() {
    follow_copy_zero(AutoresetMode::NextStep);
}

#[test]
fn same_step_autoreset_reports_the_final_observation() {
    follow_copy_zero(AutoresetMode::SameStep);
}

#[test]
fn threads_do_not_change_results() {
    let config = LunarLanderConfig::default();
    let run = |threads| {
        let mut vec = VectorEnv::new(config, 7, AutoresetMode::NextStep, threads).unwrap();
        let mut policy = BaselinePolicy::by_name("random", 4, false).unwrap();
        vec.reset(Some(100));
        let mut trace = Vec::new();
        for _ in 0..300 {
            let actions = random_actions(&mut policy, 7);
            let batch = vec.step(&actions).unwrap();
            trace.extend(
                batch
                    .steps
                    .iter()
                    .map(|s| (s.obs.map(f32::to_bits), s.reward.to_bits())),
            );
        }
        trace
    };
    assert_eq!(run(1), run(2));
    assert_eq!(run(1), run(3));
}

#[test]
fn bad_batches_are_refused_before_anything_moves() {
    let config = LunarLanderConfig::default();
    let mut vec = VectorEnv::new(config, 2, AutoresetMode::NextStep, 1).unwrap();
    assert_eq!(
        vec.step(&[Action::Discrete(0); 2]).unwrap_err(),
        EnvError::StepBeforeReset
    );
    let first = vec.reset(Some(1));
    let err = vec.step(&[Action::Discrete(0)]).unwrap_err();
    assert!(
        matches!(
            err,
            EnvError::BatchSize {
                expected: 2,
                got: 1,
                ..
            }
        ),
        "{err}"
    );
    assert!(vec
        .step(&[Action::Discrete(0), Action::Discrete(9)])
        .is_err());
    let mut single = LunarLander::new(config).unwrap();
    assert_eq!(single.reset(Some(1)), first[0]);
    let step = single.step(Action::Discrete(0)).unwrap();
    assert_eq!(
        vec.step(&[Action::Discrete(0); 2]).unwrap().steps[0].obs,
        step.obs
    );
    assert!(VectorEnv::new(config, 0, AutoresetMode::NextStep, 1).is_err());
}
