//! One seed, one trainer; a finished seed's files checked before they are
//! loaded. Through the library: the lock a second trainer of a seed meets
//! (refused or waiting), and the checksums `result.json` records.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex};
use std::time::Duration;

use lunarlab_train::{
    resolve, Budget, Busy, Ended, Existing, Origin, Overrides, Progress, Quiet, Run, RunConfig,
    SeedProgress, TrainError, TrainOptions,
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

fn options<'a>(
    interrupted: &'a (dyn Fn() -> bool + Sync),
    progress: &'a dyn Progress,
) -> TrainOptions<'a> {
    TrainOptions {
        checkpoint_every: 2,
        eval_episodes: 2,
        interrupted,
        progress,
        threads_per_seed: 1,
    }
}

fn create(path: &Path, config: &RunConfig) -> Run {
    Run::create(path, config, &[0], &Origin::default(), Existing::Refuse).unwrap()
}

fn train(run: &Run) -> Ended {
    run.train_seed(0, "seed 0", &options(&|| false, &Quiet))
        .unwrap()
}

/// Keeps the notes a run tells.
#[derive(Default)]
struct Notes(Mutex<Vec<String>>);

impl Progress for Notes {
    fn seed(&self, label: &str, budget: Budget) -> Box<dyn SeedProgress> {
        Quiet.seed(label, budget)
    }

    fn note(&self, label: &str, message: &str) {
        self.0.lock().unwrap().push(format!("{label}: {message}"));
    }
}

#[test]
fn a_held_seed_is_refused_or_waited_for_and_trains_once_free() {
    let dir = tempfile::tempdir().unwrap();
    let c = config("q-learning", &["episodes=4", "env.max_episode_steps=30"]);
    let run = create(&dir.path().join("r"), &c);
    // Another trainer of seed 0: another open of its lock file conflicts
    // as another process would.
    let held = run.dir().try_lock_seed(0).unwrap().unwrap();
    let lock = run.path().join("seed-0/train.lock");

    let refusing = Run::open(run.path()).unwrap().when_busy(Busy::Refuse);
    let err = refusing
        .train_seed(0, "seed 0", &options(&|| false, &Quiet))
        .err()
        .expect("a held seed is refused");
    assert!(matches!(err, TrainError::SeedBusy { seed: 0, .. }), "{err}");
    let message = err.to_string();
    let expected = format!(
        "seed 0 of {} is being trained by process {} on host ",
        run.path().display(),
        std::process::id()
    );
    assert!(message.starts_with(&expected), "{message}");
    assert!(
        message.contains(&format!("(lock {})", lock.display())),
        "{message}"
    );
    assert!(
        message.ends_with("wait for it, or pass --wait"),
        "{message}"
    );
    assert!(!run.path().join("seed-0/checkpoint.bin").exists());

    // Waiting (the default) tells once whom it waits for; an interrupt
    // ends the wait with nothing written.
    let notes = Notes::default();
    let asked = Mutex::new(0);
    let interrupted = || {
        let mut asked = asked.lock().unwrap();
        *asked += 1;
        *asked > 2
    };
    let waiting = Run::open(run.path()).unwrap();
    let ended = waiting
        .train_seed(0, "seed 0", &options(&interrupted, &notes))
        .unwrap();
    assert!(matches!(ended, Ended::Interrupted));
    let notes = notes.0.into_inner().unwrap();
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(
        notes[0].contains(&format!("process {}", std::process::id()))
            && notes[0].contains("waiting for it"),
        "{notes:?}"
    );
    assert!(!run.path().join("seed-0/checkpoint.bin").exists());

    drop(held);
    assert!(matches!(train(&refusing), Ended::Done(_)));
    // Released: the lock file stays, names no one and blocks no one.
    assert_eq!(std::fs::read_to_string(&lock).unwrap(), "");
    let _again = run.dir().try_lock_seed(0).unwrap().unwrap();
}

#[test]
fn a_waiting_trainer_reuses_the_seed_the_holder_finished() {
    let dir = tempfile::tempdir().unwrap();
    let c = config("q-learning", &["episodes=6", "env.max_episode_steps=30"]);
    let run = create(&dir.path().join("r"), &c);
    let lock = run.path().join("seed-0/train.lock");
    let (waiting, told) = mpsc::channel::<()>();
    let told = Mutex::new(told);
    let waiter_notes = Signals {
        waiting: Mutex::new(waiting),
        bars: AtomicUsize::new(0),
    };
    std::thread::scope(|scope| {
        // The holder trains; between its first two episodes it lets the
        // waiter find the seed held.
        let holder = scope.spawn(|| {
            let once = AtomicUsize::new(0);
            let hold = || {
                if once.fetch_add(1, Ordering::SeqCst) == 0 {
                    let told = told.lock().unwrap();
                    told.recv_timeout(Duration::from_secs(120))
                        .expect("the waiter never said it waits");
                }
                false
            };
            run.train_seed(0, "holder", &options(&hold, &Quiet))
        });
        while std::fs::read_to_string(&lock).map_or(true, |t| t.is_empty()) {
            std::thread::sleep(Duration::from_millis(5));
        }
        let other = Run::open(run.path()).unwrap();
        let notes = &waiter_notes;
        let waiter = scope.spawn(move || other.train_seed(0, "waiter", &options(&|| false, notes)));
        let Ended::Done(trained) = holder.join().unwrap().unwrap() else {
            panic!("the holder was interrupted");
        };
        let Ended::Done(reused) = waiter.join().unwrap().unwrap() else {
            panic!("the waiter was interrupted");
        };
        assert_eq!(reused.episodes, 6);
        assert_eq!(
            serde_json::to_string(&reused).unwrap(),
            serde_json::to_string(&trained).unwrap()
        );
    });
    assert_eq!(
        waiter_notes.bars.load(Ordering::SeqCst),
        0,
        "the waiter trained the seed again"
    );
}

/// Says when a seed waits, and counts the seeds that start training.
struct Signals {
    waiting: Mutex<mpsc::Sender<()>>,
    bars: AtomicUsize,
}

impl Progress for Signals {
    fn seed(&self, label: &str, budget: Budget) -> Box<dyn SeedProgress> {
        self.bars.fetch_add(1, Ordering::SeqCst);
        Quiet.seed(label, budget)
    }

    fn note(&self, _label: &str, _message: &str) {
        self.waiting.lock().unwrap().send(()).unwrap();
    }
}

#[test]
fn a_finished_seed_records_its_files_and_refuses_a_damaged_one() {
    let dir = tempfile::tempdir().unwrap();
    let c = config("dqn", &["episodes=2", "env.max_episode_steps=30"]);
    let run = create(&dir.path().join("dqn"), &c);
    let Ended::Done(result) = train(&run) else {
        panic!("not interrupted");
    };
    let names: Vec<&str> = result.exports.keys().map(String::as_str).collect();
    assert_eq!(names, ["checkpoint.bin", "model.safetensors"]);
    let model = run.path().join("seed-0/model.safetensors");
    let recorded = &result.exports["model.safetensors"];
    assert_eq!(recorded.bytes, std::fs::metadata(&model).unwrap().len());
    assert_eq!(recorded.sha256.len(), 64);
    run.load_seed(0).unwrap();

    let bytes = std::fs::read(&model).unwrap();
    std::fs::write(&model, &bytes[..bytes.len() / 2]).unwrap();
    let found = lunarlab_runs::FileDigest::of(&model).unwrap();
    let err = run
        .load_seed(0)
        .err()
        .expect("a truncated model is refused");
    let message = err.to_string();
    for part in [
        format!("{} is damaged", model.display()),
        recorded.sha256.clone(),
        found.sha256.clone(),
        format!("{} bytes", recorded.bytes),
        format!("{} bytes", found.bytes),
    ] {
        assert!(message.contains(&part), "{part} missing from: {message}");
    }
    std::fs::write(&model, &bytes).unwrap();
    run.load_seed(0).unwrap();
}

#[test]
fn tabular_seeds_record_their_table_and_best_policy() {
    let dir = tempfile::tempdir().unwrap();
    let c = config(
        "q-learning",
        &[
            "episodes=4",
            "env.max_episode_steps=30",
            "validation.every=2",
            "validation.episodes=1",
            "validation.select=best-validated",
        ],
    );
    let run = create(&dir.path().join("q"), &c);
    let Ended::Done(result) = train(&run) else {
        panic!("not interrupted");
    };
    let names: Vec<&str> = result.exports.keys().map(String::as_str).collect();
    assert_eq!(names, ["best.bin", "checkpoint.bin"]);
    let best = run.path().join("seed-0/best.bin");
    let mut bytes = std::fs::read(&best).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    std::fs::write(&best, &bytes).unwrap();
    let err = run.load_seed(0).err().expect("a changed table is refused");
    assert!(
        err.to_string()
            .starts_with(&format!("{} is damaged", best.display())),
        "{err}"
    );
}

#[test]
fn results_without_checksums_load_and_unreadable_ones_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let c = config("q-learning", &["episodes=2", "env.max_episode_steps=30"]);
    let run = create(&dir.path().join("q"), &c);
    train(&run);
    let path = run.path().join("seed-0/result.json");
    let mut result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(result["exports"]["checkpoint.bin"]["sha256"].is_string());
    result.as_object_mut().unwrap().remove("exports");
    std::fs::write(&path, serde_json::to_string(&result).unwrap()).unwrap();
    run.load_seed(0).unwrap();

    std::fs::write(&path, "{\"seed\": 0, \"episodes\": ").unwrap();
    let err = run
        .load_seed(0)
        .err()
        .expect("a torn result.json is refused");
    assert!(
        err.to_string().contains(&path.display().to_string()),
        "{err}"
    );
}
