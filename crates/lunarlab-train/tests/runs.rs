//! The run loop through the library: stop rules, interrupting and resuming
//! bit for bit, reusing finished seeds, and run folders kept or refused.

use lunarlab_env::seeds::EVAL_SEED_BASE;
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
        threads_per_seed: 1,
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

/// Asserts that two runs wrote the same bytes to each of `files` of a seed.
fn same_files(a: &Run, b: &Run, seed: u64, files: &[&str]) {
    for file in files {
        let read = |run: &Run| std::fs::read(run.path().join(format!("seed-{seed}/{file}")));
        assert_eq!(
            read(a).unwrap(),
            read(b).unwrap(),
            "{} {file}",
            a.path().display()
        );
    }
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
            same_files(
                &whole,
                &cut,
                seed,
                &["checkpoint.bin", "episodes.csv", "result.json"],
            );
        }
    }
}

/// The same training stopped between checks and resumed: the same
/// validation history, best policy and evaluation as a run never stopped.
#[test]
fn validation_checks_and_the_best_policy_survive_an_interrupt() {
    let dir = tempfile::tempdir().unwrap();
    for algo in ["q-learning", "dqn"] {
        let c = config(
            algo,
            &[
                "episodes=9",
                "env.max_episode_steps=50",
                "stop.rule=budget",
                "validation.every=2",
                "validation.episodes=3",
                "validation.select=best-validated",
            ],
        );
        let whole = create(dir.path(), &format!("{algo}-whole"), &c, Existing::Refuse);
        assert_eq!(train(&whole, &|| false), Some(vec![9, 9]));
        let checks = whole.validation(0).unwrap();
        // Every 2 episodes, and once more at the end.
        let episodes: Vec<u64> = checks.iter().map(|c| c.episode).collect();
        assert_eq!(episodes, vec![2, 4, 6, 8, 9], "{algo}");
        let result = whole.result(0).unwrap();
        let best = lunarlab_train::best_check(&checks).copied();
        assert_eq!(result.selected, best, "{algo}");
        let best_file = if algo == "dqn" {
            "best.safetensors"
        } else {
            "best.bin"
        };
        assert!(whole.path().join("seed-0").join(best_file).exists());
        // The saved agent, as `eval` loads it, is the selected one: its
        // evaluation on the same episodes is the run's.
        let again = whole.evaluate_seed(0, 2, EVAL_SEED_BASE, 0.0).unwrap();
        assert_eq!(again, result.evaluation, "{algo}");

        let cut = create(dir.path(), &format!("{algo}-cut"), &c, Existing::Refuse);
        let asked = AtomicUsize::new(0);
        let interrupt = || asked.fetch_add(1, Ordering::SeqCst) >= 7;
        assert_eq!(train(&cut, &interrupt), None);
        let reopened = Run::open(cut.path()).unwrap();
        assert_eq!(train(&reopened, &|| false), Some(vec![9, 9]));
        for seed in [0, 1] {
            assert_eq!(
                whole.validation(seed).unwrap(),
                cut.validation(seed).unwrap()
            );
            let files = [best_file, "validation.csv", "result.json", "checkpoint.bin"];
            same_files(&whole, &cut, seed, &files);
        }
    }
}

/// Racing checks: some stop early and say how many episodes they played,
/// only full checks are ever the best (and selected), and a run stopped
/// between checks resumes to the same checks, best policy and evaluation.
#[test]
fn racing_checks_stop_early_select_a_full_check_and_resume_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for algo in ["q-learning", "dqn"] {
        // With z = 0 a check stops as soon as its mean after two episodes
        // is below the best: short random-ish episodes make that common.
        let c = config(
            algo,
            &[
                "episodes=16",
                "env.max_episode_steps=60",
                "stop.rule=budget",
                "validation.every=1",
                "validation.episodes=6",
                "validation.select=best-validated",
                "validation.race.first=2",
                "validation.race.z=0.0",
            ],
        );
        let whole = create(dir.path(), &format!("{algo}-race"), &c, Existing::Refuse);
        assert_eq!(train(&whole, &|| false), Some(vec![16, 16]));
        for seed in [0, 1] {
            let checks = whole.validation(seed).unwrap();
            assert_eq!(checks.len(), 16, "{algo}");
            assert!(checks[0].is_full(), "the first check has nothing to race");
            assert!(
                checks.iter().any(|c| !c.is_full()),
                "{algo} seed {seed}: no check raced: {checks:?}"
            );
            for c in checks.iter().filter(|c| !c.is_full()) {
                assert!((2..6).contains(&c.played.unwrap()), "{c:?}");
            }
            let result = whole.result(seed).unwrap();
            let selected = result.selected.unwrap();
            assert!(selected.is_full());
            assert_eq!(Some(&selected), lunarlab_train::best_check(&checks));
            assert!(checks
                .iter()
                .filter(|c| c.is_full())
                .all(|c| c.score <= selected.score));
        }
        let cut = create(
            dir.path(),
            &format!("{algo}-race-cut"),
            &c,
            Existing::Refuse,
        );
        let asked = AtomicUsize::new(0);
        let interrupt = || asked.fetch_add(1, Ordering::SeqCst) >= 11;
        assert_eq!(train(&cut, &interrupt), None);
        let reopened = Run::open(cut.path()).unwrap();
        assert_eq!(train(&reopened, &|| false), Some(vec![16, 16]));
        let best_file = if algo == "dqn" {
            "best.safetensors"
        } else {
            "best.bin"
        };
        for seed in [0, 1] {
            let files = [
                best_file,
                "validation.csv",
                "validation.jsonl",
                "result.json",
                "checkpoint.bin",
            ];
            same_files(&whole, &cut, seed, &files);
        }
    }
}

/// A run folder written before checks recorded the episodes they played
/// and their env steps (its validation rows lack both) resumes, and its old
/// checks count as the full checks they were.
#[test]
fn a_run_whose_checks_predate_racing_resumes() {
    let dir = tempfile::tempdir().unwrap();
    let c = config(
        "q-learning",
        &[
            "episodes=8",
            "env.max_episode_steps=50",
            "stop.rule=budget",
            "validation.every=2",
            "validation.episodes=3",
            "validation.select=best-validated",
        ],
    );
    let whole = create(dir.path(), "whole", &c, Existing::Refuse);
    train(&whole, &|| false).unwrap();
    let cut = create(dir.path(), "cut", &c, Existing::Refuse);
    let asked = AtomicUsize::new(0);
    assert_eq!(
        train(&cut, &|| asked.fetch_add(1, Ordering::SeqCst) >= 5),
        None
    );
    for seed in [0, 1] {
        let path = cut.path().join(format!("seed-{seed}/validation.jsonl"));
        let text = std::fs::read_to_string(&path).unwrap();
        let old: String = text
            .lines()
            .map(|line| {
                let cut_at = line.find(",\"played\"").unwrap();
                format!("{}}}\n", &line[..cut_at])
            })
            .collect();
        assert!(!old.contains("played") && !old.is_empty());
        std::fs::write(&path, old).unwrap();
    }
    let reopened = Run::open(cut.path()).unwrap();
    assert_eq!(train(&reopened, &|| false), Some(vec![8, 8]));
    for seed in [0, 1] {
        let scores = |run: &Run| -> Vec<(u64, f64)> {
            let checks = run.validation(seed).unwrap();
            assert!(checks.iter().all(|c| c.is_full()));
            checks.iter().map(|c| (c.episode, c.score)).collect()
        };
        assert_eq!(scores(&whole), scores(&reopened));
        // The same weights selected and evaluated; the old selected row
        // just does not know its steps.
        same_files(&whole, &reopened, seed, &["best.bin", "checkpoint.bin"]);
        let (a, b) = (whole.result(seed).unwrap(), reopened.result(seed).unwrap());
        assert_eq!(a.evaluation, b.evaluation);
        assert_eq!(a.selected.map(|c| c.episode), b.selected.map(|c| c.episode));
    }
}

/// Racing only saves episodes: a configuration that races, but whose race
/// never stops a check (z so large no bound falls below the best), trains
/// and selects exactly as full checks do.
#[test]
fn a_race_that_never_stops_is_the_full_schedule() {
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "episodes=8",
        "env.max_episode_steps=50",
        "stop.rule=budget",
        "validation.every=2",
        "validation.episodes=4",
        "validation.select=best-validated",
    ];
    let mut racing = base.to_vec();
    racing.extend(["validation.race.first=3", "validation.race.z=10.0"]);
    let full = create(dir.path(), "full", &config("dqn", &base), Existing::Refuse);
    let raced = create(
        dir.path(),
        "raced",
        &config("dqn", &racing),
        Existing::Refuse,
    );
    train(&full, &|| false).unwrap();
    train(&raced, &|| false).unwrap();
    for seed in [0, 1] {
        assert!(raced.validation(seed).unwrap().iter().all(|c| c.is_full()));
        let files = [
            "best.safetensors",
            "validation.jsonl",
            "result.json",
            "checkpoint.bin",
        ];
        same_files(&full, &raced, seed, &files);
    }
}

#[test]
fn the_env_step_and_validated_stops_end_where_they_say() {
    let dir = tempfile::tempdir().unwrap();
    let steps = config(
        "dqn",
        &[
            "episodes=50",
            "env.max_episode_steps=40",
            "stop.rule=env-steps",
            "stop.env_steps=100",
        ],
    );
    let run = create(dir.path(), "steps", &steps, Existing::Refuse);
    train(&run, &|| false).unwrap();
    let result = run.result(0).unwrap();
    let log = run.log(0).unwrap();
    // It stops after the episode that reaches the budget, not before.
    assert!(result.env_steps >= 100, "{}", result.env_steps);
    assert!(log[log.len() - 2].env_steps < 100);

    // Any 40-step validation score is above -10^4: two checks in a row
    // reach it at the second check, episode 4.
    let validated = config(
        "q-learning",
        &[
            "episodes=50",
            "env.max_episode_steps=40",
            "validation.every=2",
            "validation.episodes=1",
            "stop.rule=validated",
            "stop.threshold=-1e4",
            "stop.checks=2",
        ],
    );
    let run = create(dir.path(), "validated", &validated, Existing::Refuse);
    assert_eq!(train(&run, &|| false), Some(vec![4, 4]));
}

#[test]
fn validation_settings_that_cannot_work_are_refused_by_name() {
    let sets = |s: &[&str]| -> Vec<String> { s.iter().map(|x| x.to_string()).collect() };
    for (given, key) in [
        (sets(&["stop.rule=validated"]), "stop.rule"),
        (
            sets(&["validation.select=best-validated"]),
            "validation.select",
        ),
        (
            sets(&["validation.every=5", "validation.episodes=0"]),
            "validation.episodes",
        ),
        (sets(&["stop.env_steps=0"]), "stop.env_steps"),
    ] {
        let err = resolve(&Overrides {
            algo: Some("dqn"),
            sets: &given,
            ..Overrides::default()
        })
        .unwrap_err();
        let text = format!("{err}: {}", std::error::Error::source(&err).unwrap());
        assert!(text.contains(key), "{text}");
    }
    let err = resolve(&Overrides {
        algo: Some("sarsa"),
        heuristic: Some("hurl"),
        ..Overrides::default()
    })
    .unwrap_err();
    let text = format!("{err}: {}", std::error::Error::source(&err).unwrap());
    assert!(text.contains("heuristic.mode"), "{text}");
}

#[test]
fn the_lunarlab_protocol_sets_its_keys_over_any_preset() {
    use lunarlab_train::{Protocol, Select, PRESETS};
    assert!(PRESETS.len() > 20);
    for &(_, preset, _) in PRESETS {
        let config = resolve(&Overrides {
            preset: Some(preset),
            protocol: Protocol::Lunarlab,
            ..Overrides::default()
        })
        .unwrap();
        assert_eq!(config.validation.select, Select::BestValidated, "{preset}");
        if let lunarlab_train::AgentConfig::Dqn(c) = &config.agent {
            assert_eq!(c.replay_capacity, 100_000);
            assert_eq!(config.stop.rule, StopKind::EnvSteps);
        }
        let paper = resolve(&Overrides {
            preset: Some(preset),
            ..Overrides::default()
        })
        .unwrap();
        assert!(!paper.validation.is_on(), "{preset}");
        assert_eq!(paper.agent.algorithm(), config.agent.algorithm());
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

#[test]
fn seeds_start_in_task_order_and_a_seed_left_alone_keeps_its_bits() {
    // Batch 128 is the smallest that splits an update across two threads.
    let dqn = |episodes: &str| {
        config(
            "dqn",
            &[
                episodes,
                "env.max_episode_steps=60",
                "batch_size=128",
                "learn_every=1",
            ],
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let one_seed = |name: &str, config: &RunConfig| {
        Run::create(
            &dir.path().join(name),
            config,
            &[0],
            &Origin::default(),
            Existing::Refuse,
        )
        .unwrap()
    };
    // On two cores the long seed trains beside the short one on one thread,
    // then on two once the short one is done; alone with one thread, the same
    // bits.
    let long = one_seed("long", &dqn("episodes=8"));
    let short = one_seed("short", &dqn("episodes=2"));
    let task = |run| Task {
        run,
        seed: 0,
        label: String::new(),
    };
    let sharing = TrainOptions {
        threads_per_seed: 2,
        ..options(&|| false)
    };
    let results = train_all(&[task(&long), task(&short)], 2, &sharing)
        .unwrap()
        .unwrap();
    assert_eq!(
        results.iter().map(|r| r.episodes).collect::<Vec<_>>(),
        vec![8, 2]
    );
    let alone = one_seed("alone", &dqn("episodes=8"));
    train_all(&[task(&alone)], 1, &options(&|| false)).unwrap();
    same_files(
        &long,
        &alone,
        0,
        &["checkpoint.bin", "episodes.csv", "result.json"],
    );

    // One job: the tasks start one after the other, in their order.
    struct Started(std::sync::Mutex<Vec<String>>);
    impl lunarlab_train::Progress for Started {
        fn seed(
            &self,
            label: &str,
            _: lunarlab_train::Budget,
        ) -> Box<dyn lunarlab_train::SeedProgress> {
            self.0.lock().unwrap().push(label.to_string());
            Box::new(Quiet)
        }
    }
    let started = Started(Default::default());
    let tabular = config("q-learning", &["episodes=2", "env.max_episode_steps=20"]);
    let runs: Vec<Run> = ["c", "a", "b"]
        .iter()
        .map(|name| one_seed(name, &tabular))
        .collect();
    let tasks: Vec<Task> = runs
        .iter()
        .zip(["c", "a", "b"])
        .map(|(run, label)| Task {
            run,
            seed: 0,
            label: label.into(),
        })
        .collect();
    let in_order = TrainOptions {
        progress: &started,
        ..options(&|| false)
    };
    train_all(&tasks, 1, &in_order).unwrap().unwrap();
    assert_eq!(*started.0.lock().unwrap(), ["c", "a", "b"]);
}
