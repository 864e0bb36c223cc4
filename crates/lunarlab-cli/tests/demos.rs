//! `[guide] demos`: demonstrations from a recorded episode file. A file of
//! the controller's own episodes (with their seeds) trains the same bits as
//! the compiled controller; another policy's episodes train, their steps
//! counted; a doctored observation, another environment, a missing file
//! are refused before anything is written; a changed file is refused on
//! resume, naming both digests.

#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};

use common::{fails, ok};
use lunarlab_demos::{record, EpisodeFile, Header, RecordedEpisode};
use lunarlab_env::{BaselinePolicy, LunarLanderConfig, Policy};
use lunarlab_episode::EpisodeSeeds;

/// dqn-guided, small: a few episodes, the first `DEMOS` demonstrations.
const DEMOS: u32 = 3;

fn train(out: &Path, demos: Option<&Path>) -> Vec<String> {
    let mut args: Vec<String> = [
        "train",
        "--preset",
        "dqn-guided",
        "--seeds",
        "0",
        "--eval-episodes",
        "2",
    ]
    .map(String::from)
    .to_vec();
    let mut sets = vec![
        "episodes=5".to_string(),
        format!("guide.demo_episodes={DEMOS}"),
    ];
    if let Some(file) = demos {
        sets.push(format!("guide.demos={}", file.display()));
    }
    for set in sets {
        args.extend(["--set".to_string(), set]);
    }
    args.extend(["--out".to_string(), out.display().to_string()]);
    args
}

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

/// The first `n` training episode seeds of run seed `seed`.
fn episode_seeds(seed: u64, n: u32) -> Vec<u64> {
    let (_, mut seeds) = EpisodeSeeds::for_run(seed);
    (0..n).map(|_| seeds.next_seed()).collect()
}

fn recorded(policy: &mut dyn Policy, seeds: &[u64]) -> Vec<RecordedEpisode> {
    let env = LunarLanderConfig::default();
    seeds
        .iter()
        .map(|&seed| record(&env, seed, policy).unwrap())
        .collect()
}

fn write(path: &Path, env: LunarLanderConfig, episodes: &[RecordedEpisode]) -> PathBuf {
    EpisodeFile::write(path, &Header::new(env, "test"), episodes).unwrap();
    path.to_path_buf()
}

/// A checkpoint's tensors and its state without the configuration (which
/// names the file).
fn checkpoint_without_config(path: &Path) -> (Vec<u8>, serde_json::Value) {
    let bytes = std::fs::read(path).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let state = header["__metadata__"]["state"]
        .as_str()
        .unwrap()
        .to_string();
    let mut state: serde_json::Value = serde_json::from_str(&state).unwrap();
    state.as_object_mut().unwrap().remove("config");
    header["__metadata__"]
        .as_object_mut()
        .unwrap()
        .remove("state");
    (bytes[8 + n..].to_vec(), serde_json::json!([header, state]))
}

fn result_without_checkpoint(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap();
    let mut result: serde_json::Value = serde_json::from_str(&text).unwrap();
    result["exports"]
        .as_object_mut()
        .unwrap()
        .remove("checkpoint.bin");
    result
}

#[test]
fn a_file_of_the_controllers_episodes_trains_the_same_bits_as_the_controller() {
    let dir = tempfile::tempdir().unwrap();
    let mut controller = BaselinePolicy::heuristic(false);
    let episodes = recorded(&mut controller, &episode_seeds(0, DEMOS));
    let file = write(
        &dir.path().join("controller.jsonl"),
        LunarLanderConfig::default(),
        &episodes,
    );
    let (compiled, from_file) = (dir.path().join("compiled"), dir.path().join("file"));
    ok(&strs(&train(&compiled, None)));
    ok(&strs(&train(&from_file, Some(&file))));

    let seed = |run: &Path, name: &str| run.join("seed-0").join(name);
    let mut names: Vec<String> = std::fs::read_dir(compiled.join("seed-0"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert!(names.contains(&"episodes.jsonl".to_string()), "{names:?}");
    let last = std::fs::read_to_string(seed(&compiled, "episodes.jsonl")).unwrap();
    let last: serde_json::Value = serde_json::from_str(last.lines().last().unwrap()).unwrap();
    assert!(
        last["updates"].as_u64().unwrap() > 100,
        "too few updates to compare: {last}"
    );
    for name in &names {
        let (a, b) = (seed(&compiled, name), seed(&from_file, name));
        match name.as_str() {
            "checkpoint.bin" => {
                assert_eq!(checkpoint_without_config(&a), checkpoint_without_config(&b))
            }
            "result.json" => {
                assert_eq!(result_without_checkpoint(&a), result_without_checkpoint(&b))
            }
            _ => assert_eq!(
                std::fs::read(&a).unwrap(),
                std::fs::read(&b).unwrap(),
                "{name} differs"
            ),
        }
    }
    let record = std::fs::read_to_string(from_file.join("demos.toml")).unwrap();
    let sha = lunarlab_demos::sha256_hex(&std::fs::read(&file).unwrap());
    assert!(
        record.contains(&sha) && record.contains("replayed = 3"),
        "{record}"
    );
    assert!(!compiled.join("demos.toml").exists());
}

/// The training log's (length, env_steps) of each episode.
fn lengths(run: &Path) -> Vec<(u64, u64)> {
    std::fs::read_to_string(run.join("seed-0/episodes.jsonl"))
        .unwrap()
        .lines()
        .map(|line| {
            let row: serde_json::Value = serde_json::from_str(line).unwrap();
            (
                row["length"].as_u64().unwrap(),
                row["env_steps"].as_u64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn another_policys_episodes_train_and_count_as_env_steps() {
    let dir = tempfile::tempdir().unwrap();
    let mut random = BaselinePolicy::random(5, false);
    let mut episodes = recorded(&mut random, &[11, 12, 13]);
    episodes[2].seed = None;
    let file = write(
        &dir.path().join("random.jsonl"),
        LunarLanderConfig::default(),
        &episodes,
    );
    let out = dir.path().join("run");
    ok(&strs(&train(&out, Some(&file))));
    let rows = lengths(&out);
    let mut steps = 0;
    for (row, episode) in rows.iter().zip(&episodes) {
        steps += episode.actions.len() as u64;
        assert_eq!(*row, (episode.actions.len() as u64, steps));
    }
    let record = std::fs::read_to_string(out.join("demos.toml")).unwrap();
    assert!(
        record.contains("replayed = 2") && record.contains("as_recorded = 1"),
        "{record}"
    );
}

#[test]
fn bad_demonstrations_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let mut controller = BaselinePolicy::heuristic(false);
    let mut episodes = recorded(&mut controller, &[1, 2, 3]);
    let out = dir.path().join("run");

    let missing = dir.path().join("missing.jsonl");
    let err = fails(&strs(&train(&out, Some(&missing))));
    assert!(
        err.contains("guide.demos") && err.contains("missing.jsonl"),
        "{err}"
    );

    let windy = LunarLanderConfig {
        gravity: -9.0,
        ..LunarLanderConfig::default()
    };
    let file = write(&dir.path().join("windy.jsonl"), windy, &episodes);
    let err = fails(&strs(&train(&out, Some(&file))));
    assert!(
        err.contains("another environment") && err.contains("\"gravity\":-9.0"),
        "{err}"
    );

    let few = write(
        &dir.path().join("few.jsonl"),
        LunarLanderConfig::default(),
        &episodes[..2],
    );
    let err = fails(&strs(&train(&out, Some(&few))));
    assert!(err.contains("holds only 2 episodes"), "{err}");

    episodes[1].observations[9][1] += 1e-4;
    let doctored = write(
        &dir.path().join("doctored.jsonl"),
        LunarLanderConfig::default(),
        &episodes,
    );
    let err = fails(&strs(&train(&out, Some(&doctored))));
    assert!(
        err.contains("episode 1 (seed 2)") && err.contains("after step 9"),
        "{err}"
    );
    assert!(!out.exists(), "a refused run wrote {out:?}");
}

#[test]
fn a_changed_file_is_refused_on_resume_naming_both_digests() {
    let dir = tempfile::tempdir().unwrap();
    let mut controller = BaselinePolicy::heuristic(false);
    let episodes = recorded(&mut controller, &[1, 2, 3, 4]);
    let file = write(
        &dir.path().join("demos.jsonl"),
        LunarLanderConfig::default(),
        &episodes[..3],
    );
    let before = lunarlab_demos::sha256_hex(&std::fs::read(&file).unwrap());
    let out = dir.path().join("run");
    ok(&strs(&train(&out, Some(&file))));
    std::fs::remove_file(out.join("seed-0/result.json")).unwrap();
    write(&file, LunarLanderConfig::default(), &episodes[1..]);
    let after = lunarlab_demos::sha256_hex(&std::fs::read(&file).unwrap());
    let err = fails(&["train", "--resume", &out.display().to_string()]);
    assert!(err.contains("changed since the run began"), "{err}");
    assert!(err.contains(&before) && err.contains(&after), "{err}");
}

/// The continuous controller, its actions rounded to f32 as the continuous
/// agents' buffers store the controller's (and so fly them).
struct ContinuousController;

impl Policy for ContinuousController {
    fn act(&mut self, obs: &lunarlab_env::Observation) -> lunarlab_env::Action {
        match lunarlab_env::heuristic_action(obs, true) {
            lunarlab_env::Action::Continuous(a) => {
                lunarlab_env::Action::Continuous(a.map(|x| f64::from(x as f32)))
            }
            discrete => discrete,
        }
    }
}

#[test]
fn continuous_agents_train_the_same_bits_from_a_file_of_the_controllers_episodes() {
    let dir = tempfile::tempdir().unwrap();
    let continuous = LunarLanderConfig {
        continuous: true,
        ..LunarLanderConfig::default()
    };
    let episodes: Vec<RecordedEpisode> = episode_seeds(0, 2)
        .iter()
        .map(|&seed| record(&continuous, seed, &mut ContinuousController).unwrap())
        .collect();
    let file = write(&dir.path().join("controller.jsonl"), continuous, &episodes);
    let sac = |out: &Path, demos: Option<&Path>| {
        let mut args: Vec<String> = ["train", "--preset", "sac-guided", "--seeds", "0"]
            .map(String::from)
            .to_vec();
        let mut sets = vec![
            "episodes=3".to_string(),
            "guide.demo_episodes=2".to_string(),
            "guide.pretrain_updates=20".to_string(),
        ];
        sets.extend(demos.map(|f| format!("guide.demos={}", f.display())));
        for set in sets {
            args.extend(["--set".to_string(), set]);
        }
        args.extend(["--eval-episodes", "1", "--out"].map(String::from));
        args.push(out.display().to_string());
        ok(&strs(&args));
    };
    let (compiled, from_file) = (dir.path().join("compiled"), dir.path().join("file"));
    sac(&compiled, None);
    sac(&from_file, Some(&file));
    for name in ["episodes.jsonl", "episodes.csv", "model.safetensors"] {
        let read = |run: &Path| std::fs::read(run.join("seed-0").join(name)).unwrap();
        assert_eq!(read(&compiled), read(&from_file), "{name} differs");
    }
    let record = std::fs::read_to_string(from_file.join("demos.toml")).unwrap();
    assert!(record.contains("replayed = 2"), "{record}");

    let discrete = write(
        &dir.path().join("discrete.jsonl"),
        LunarLanderConfig::default(),
        &recorded(&mut BaselinePolicy::heuristic(false), &episode_seeds(0, 2)),
    );
    let refused = dir.path().join("refused");
    let err = fails(&strs(&{
        let mut a = train(&refused, Some(&discrete));
        a[2] = "sac-guided".to_string();
        a
    }));
    assert!(err.contains("another environment"), "{err}");
    assert!(!refused.exists());
}
