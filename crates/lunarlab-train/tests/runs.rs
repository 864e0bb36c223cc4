//! The run loop through the library: stop rules, interrupting and resuming
//! bit for bit, reusing finished seeds, and run folders kept or refused.

use std::sync::atomic::{AtomicUsize, Ordering};

use lunarlab_train::{
    resolve, train_all, Existing, Origin, Overrides, Quiet, Run, RunConfig, StopKind, Task,
    TrainError, TrainOptions,
};

fn config(algo: &str, sets: &[&str]) -> RunConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    resolve(&Overrides {
        algo: Some(algo),
        sets: &sets,
        ..Overrides::default()
    })
    .unwrap()
}

fn options(interrupted: &(dyn Fn() -> bool + Sync)) -> TrainOptions<'_> {
    TrainOptions {
        checkpoint_every: 2,
        eval_episodes: 2,
        interrupted,
        progress: &Quiet,
    }
}

fn train(run: &Run, interrupted: &(dyn Fn() -> bool + Sync)) -> Option<Vec<u64>> {
    let tasks: Vec<Task> = run
        .seeds()
        .iter()
        .map(|&seed| Task {
            run,
            seed,
            label: String::new(),
        })
        .collect();
    let results = train_all(&tasks, 2, &options(interrupted)).unwrap()?;
    Some(results.iter().map(|r| r.episodes).collect())
}

fn create(dir: &std::path::Path, name: &str, config: &RunConfig, existing: Existing) -> Run {
    Run::create(
        &dir.join(name),
        config,
        &[0, 1],
        &Origin::default(),
        existing,
    )
    .unwrap()
}

#[test]
fn the_paper_stop_ends_at_the_first_window_that_reaches_the_threshold() {
    let dir = tempfile::tempdir().unwrap();
    let short = ["episodes=6", "env.max_episode_steps=40"];
    let budget = config("q-learning", &short);
    assert_eq!(budget.stop.rule, StopKind::Budget);
    let run = create(dir.path(), "budget", &budget, Existing::Refuse);
    assert_eq!(train(&run, &|| false), Some(vec![6, 6]));

    // Any 40-step return is above -10^4: the mean of the first full
    // 3-episode window reaches it, so training stops after 3 episodes.
    let stop = ["stop.rule=paper", "stop.window=3", "stop.threshold=-1e4"];
    let paper = config("q-learning", &[&short[..], &stop].concat());
    let run = create(dir.path(), "paper", &paper, Existing::Refuse);
    assert_eq!(train(&run, &|| false), Some(vec![3, 3]));
    assert_eq!(run.log(1).unwrap().len(), 3);
}

#[test]
fn an_interrupted_run_resumes_to_the_same_log_and_weights() {
    let dir = tempfile::tempdir().unwrap();
    for algo in ["sarsa", "dqn"] {
        let c = config(
            algo,
            &["episodes=7", "env.max_episode_steps=60", "stop.rule=budget"],
        );
        let whole = create(dir.path(), &format!("{algo}-whole"), &c, Existing::Refuse);
        assert_eq!(train(&whole, &|| false), Some(vec![7, 7]));

        let cut = create(dir.path(), &format!("{algo}-cut"), &c, Existing::Refuse);
        // Stop each seed after a few episodes: the loop asks once per episode.
        let asked = AtomicUsize::new(0);
        let interrupt = || asked.fetch_add(1, Ordering::SeqCst) >= 8;
        assert_eq!(train(&cut, &interrupt), None);
        assert!(cut.result(0).is_none() || cut.result(1).is_none());
        let reopened = Run::open(cut.path()).unwrap();
        assert_eq!(train(&reopened, &|| false), Some(vec![7, 7]));
        for seed in [0, 1] {
            assert_eq!(whole.log(seed).unwrap(), cut.log(seed).unwrap(), "{algo}");
            for file in ["checkpoint.bin", "episodes.csv", "result.json"] {
                let read =
                    |run: &Run| std::fs::read(run.path().join(format!("seed-{seed}/{file}")));
                assert_eq!(read(&whole).unwrap(), read(&cut).unwrap(), "{algo} {file}");
            }
        }
    }
}

#[test]
fn a_kept_folder_reuses_finished_seeds_and_refuses_another_configuration() {
    let dir = tempfile::tempdir().unwrap();
    let c = config("q-learning", &["episodes=2", "env.max_episode_steps=30"]);
    let run = create(dir.path(), "r", &c, Existing::Refuse);
    train(&run, &|| false).unwrap();
    let before = std::fs::read(run.path().join("seed-0/result.json")).unwrap();

    let keep = Existing::KeepSame {
        replace_other: false,
    };
    let again = create(dir.path(), "r", &c, keep);
    let never = || panic!("a finished seed is not trained again");
    assert_eq!(train(&again, &never), Some(vec![2, 2]));
    assert_eq!(
        std::fs::read(run.path().join("seed-0/result.json")).unwrap(),
        before
    );

    let other = config("q-learning", &["episodes=3", "env.max_episode_steps=30"]);
    let err = Run::create(
        &dir.path().join("r"),
        &other,
        &[0],
        &Origin::default(),
        keep,
    )
    .unwrap_err();
    assert!(matches!(err, TrainError::OtherConfig(_)), "{err}");
    assert!(err.to_string().contains("--force"), "{err}");
    let err = Run::create(
        &dir.path().join("r"),
        &c,
        &[0],
        &Origin::default(),
        Existing::Refuse,
    )
    .unwrap_err();
    assert!(err.to_string().contains("--force"), "{err}");
    let replaced = Run::create(
        &dir.path().join("r"),
        &other,
        &[0],
        &Origin::default(),
        Existing::KeepSame {
            replace_other: true,
        },
    )
    .unwrap();
    assert!(replaced.result(0).is_none());
    assert_eq!(Run::open(replaced.path()).unwrap().config(), &other);
}
