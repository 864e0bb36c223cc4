//! Episode files: recorded, written, read back and replayed; refused when
//! doctored, of another environment, or misshapen, naming the problem.

use lunarlab_demos::{load, record, DemosError, EpisodeFile, Header, RecordedEpisode};
use lunarlab_env::{BaselinePolicy, LunarLanderConfig};

fn controller_episodes(env: &LunarLanderConfig, seeds: &[u64]) -> Vec<RecordedEpisode> {
    let mut policy = BaselinePolicy::heuristic(env.continuous);
    seeds
        .iter()
        .map(|&seed| record(env, seed, &mut policy).unwrap())
        .collect()
}

fn written(episodes: &[RecordedEpisode], env: LunarLanderConfig) -> tempfile::TempPath {
    let path = tempfile::NamedTempFile::new().unwrap().into_temp_path();
    EpisodeFile::write(&path, &Header::new(env, "test"), episodes).unwrap();
    path
}

#[test]
fn a_recorded_file_replays_to_the_steps_it_recorded() {
    let env = LunarLanderConfig::default();
    let episodes = controller_episodes(&env, &[0, 1, 2]);
    let path = written(&episodes, env);
    let demos = load(&path, &env).unwrap();
    assert_eq!(demos.replayed(), 3);
    assert_eq!(
        demos.sha256,
        lunarlab_demos::sha256_hex(&std::fs::read(&path).unwrap())
    );
    for (demo, recorded) in demos.episodes.iter().zip(&episodes) {
        assert_eq!(demo.first, recorded.observations[0]);
        assert_eq!(demo.steps.len(), recorded.actions.len());
        let rewards: Vec<f64> = demo.steps.iter().map(|(_, s)| s.reward).collect();
        assert_eq!(rewards, recorded.rewards);
        assert!(demo.steps.last().unwrap().1.done());
    }
}

#[test]
fn an_episode_without_a_seed_is_taken_as_recorded() {
    let env = LunarLanderConfig::default();
    let mut episodes = controller_episodes(&env, &[3]);
    episodes[0].seed = None;
    episodes[0].observations[5][0] += 1.0;
    let demos = load(&written(&episodes, env), &env).unwrap();
    assert_eq!((demos.replayed(), demos.as_recorded()), (0, 1));
    assert_eq!(
        demos.episodes[0].steps[4].1.obs,
        episodes[0].observations[5]
    );
}

#[test]
fn a_doctored_observation_before_contact_is_refused_naming_its_step() {
    let env = LunarLanderConfig::default();
    let mut episodes = controller_episodes(&env, &[0, 4]);
    episodes[1].observations[7][2] += 1e-3;
    let err = load(&written(&episodes, env), &env).unwrap_err();
    assert!(
        matches!(
            err,
            DemosError::Differs {
                episode: 1,
                seed: 4,
                step: 7,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("after step 7"), "{err}");
}

#[test]
fn another_environment_or_a_bad_file_is_refused_by_name() {
    let env = LunarLanderConfig::default();
    let episodes = controller_episodes(&env, &[0]);
    let windy = LunarLanderConfig {
        enable_wind: true,
        ..env
    };
    let err = load(&written(&episodes, env), &windy)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("another environment") && err.contains("\"enable_wind\":true"),
        "{err}"
    );

    let missing = load(std::path::Path::new("/nonexistent/demos.jsonl"), &env).unwrap_err();
    assert!(
        missing.to_string().contains("/nonexistent/demos.jsonl"),
        "{missing}"
    );

    let path = tempfile::NamedTempFile::new().unwrap().into_temp_path();
    std::fs::write(&path, "{\"format\":\"minari\",\"version\":1,\"env\":{}}\n").unwrap();
    let err = load(&path, &env).unwrap_err().to_string();
    assert!(err.contains("format \"minari\""), "{err}");

    let mut short = episodes.clone();
    short[0].rewards.pop();
    let err = load(&written(&short, env), &env).unwrap_err().to_string();
    assert!(
        err.contains("episode 0") && err.contains("rewards for"),
        "{err}"
    );

    let continuous = LunarLanderConfig {
        continuous: true,
        ..env
    };
    let err = load(&written(&episodes, continuous), &continuous)
        .unwrap_err()
        .to_string();
    assert!(err.contains("action 0 is Discrete"), "{err}");
}

#[test]
fn a_minari_dataset_is_refused_naming_the_conversion() {
    let env = LunarLanderConfig::default();
    let dataset = tempfile::tempdir().unwrap();
    std::fs::create_dir(dataset.path().join("data")).unwrap();
    let hdf5 = dataset.path().join("data").join("main_data.hdf5");
    std::fs::write(&hdf5, b"\x89HDF\r\n\x1a\n").unwrap();
    for path in [dataset.path(), hdf5.as_path()] {
        let err = load(path, &env).unwrap_err();
        assert!(matches!(err, DemosError::Minari { .. }), "{err}");
        assert!(
            err.to_string().contains("is a Minari dataset")
                && err.to_string().contains("lunarlab.convert_minari"),
            "{err}"
        );
    }
}

#[test]
fn a_learner_takes_enough_episodes_of_its_own_kind_of_action() {
    let env = LunarLanderConfig::default();
    let demos = load(&written(&controller_episodes(&env, &[0, 1]), env), &env).unwrap();
    let episodes = &demos.episodes;
    assert!(lunarlab_demos::check_taken("d.jsonl", episodes, 2, false).is_ok());
    let few = lunarlab_demos::check_taken("d.jsonl", episodes, 3, false).unwrap_err();
    assert_eq!(
        few.to_string(),
        "guide.demo_episodes = 3, but d.jsonl holds only 2 episodes"
    );
    let kind = lunarlab_demos::check_taken("d.jsonl", episodes, 1, true).unwrap_err();
    assert_eq!(
        kind.to_string(),
        "d.jsonl, episode 0: action 0 is not continuous, as the agent's actions are"
    );
}
