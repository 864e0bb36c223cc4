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
        let got = (batch.rewards[0], batch.terminated[0], batch.truncated[0]);
        if single_needs_reset {
            single_needs_reset = false;
            assert_eq!(batch.obs[0], single.reset(None));
            assert_eq!(got, (0.0, false, false));
            continue;
        }
        let want = single.step(actions[0]).unwrap();
        assert_eq!(got, (want.reward, want.terminated, want.truncated));
        if want.done() {
            episodes_ended += 1;
            match mode {
                AutoresetMode::NextStep => {
                    assert_eq!(batch.obs[0], want.obs);
                    assert_eq!(batch.final_obs(0), None);
                    single_needs_reset = true;
                }
                AutoresetMode::SameStep => {
                    assert_eq!(batch.final_obs(0), Some(want.obs));
                    assert_eq!(batch.obs[0], single.reset(None));
                }
                AutoresetMode::Disabled => unreachable!("not followed here"),
            }
        } else {
            assert_eq!(batch.obs[0], want.obs);
            assert_eq!(batch.final_obs(0), None);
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
                    .obs
                    .iter()
                    .zip(&batch.rewards)
                    .map(|(obs, reward)| (obs.map(f32::to_bits), reward.to_bits())),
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
        vec.step(&[Action::Discrete(0); 2]).unwrap().obs[0],
        step.obs
    );
    assert!(VectorEnv::new(config, 0, AutoresetMode::NextStep, 1).is_err());
}

#[test]
fn disabled_autoreset_refuses_finished_copies_until_a_masked_reset() {
    let config = LunarLanderConfig::default();
    let mut vec = VectorEnv::new(config, 2, AutoresetMode::Disabled, 2).unwrap();
    vec.reset(Some(5));
    // Noop crashes every lander within a few hundred steps.
    let noop = [Action::Discrete(0); 2];
    let mut ended = None;
    for _ in 0..1000 {
        let batch = vec.step(&noop).unwrap();
        if let Some(i) = (0..2).find(|&i| batch.terminated[i] || batch.truncated[i]) {
            ended = Some(i);
            break;
        }
    }
    let ended = ended.expect("a noop lander crashes");
    let before: Vec<_> = (0..2)
        .map(|i| vec.envs().nth(i).unwrap().elapsed_steps())
        .collect();
    let err = vec.step(&noop).unwrap_err();
    assert_eq!(err, EnvError::CopyEpisodeOver { index: ended });
    let after: Vec<_> = (0..2)
        .map(|i| vec.envs().nth(i).unwrap().elapsed_steps())
        .collect();
    assert_eq!(before, after, "a refused batch moves nothing");

    // Reset only the finished copy; the other keeps its observation.
    let mut mask = [false; 2];
    mask[ended] = true;
    let mut obs = [[0.0; 8]; 2];
    vec.reset_into(&[Some(42), Some(42)], Some(&mask), &mut obs)
        .unwrap();
    let mut single = LunarLander::new(config).unwrap();
    assert_eq!(obs[ended], single.reset(Some(42)));
    assert_eq!(
        vec.envs().nth(1 - ended).unwrap().elapsed_steps(),
        before[1 - ended]
    );
    vec.step(&noop).unwrap();
}

#[test]
fn partial_resets_report_the_others_latest_observation() {
    let config = LunarLanderConfig::default();
    let mut vec = VectorEnv::new(config, 3, AutoresetMode::NextStep, 1).unwrap();
    vec.reset(Some(0));
    let latest = vec.step(&[Action::Discrete(2); 3]).unwrap().obs.clone();
    let mut obs = [[0.0; 8]; 3];
    vec.reset_into(
        &[None, Some(7), None],
        Some(&[false, true, false]),
        &mut obs,
    )
    .unwrap();
    assert_eq!(obs[0], latest[0]);
    assert_eq!(obs[2], latest[2]);
    assert_eq!(obs[1], LunarLander::new(config).unwrap().reset(Some(7)));
    let err = vec.reset_into(&[None], None, &mut obs).unwrap_err();
    assert!(
        matches!(err, EnvError::BatchSize { what: "seeds", .. }),
        "{err}"
    );
}
