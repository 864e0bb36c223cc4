//! TensorBoard scalars through the library: a seed resumed after a crash
//! between a save's TensorBoard mark and logs and its checkpoint (the
//! checkpoint on disk one save behind the logs) writes every step once,
//! the same scalars as a seed never stopped.

use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use lunarlab_train::{
    resolve, Ended, Existing, Origin, Overrides, Quiet, Run, TrainOptions, TENSORBOARD_MARKS,
};

/// A tiny DQN run of one seed that validates every 3 episodes and writes
/// TensorBoard scalars to `tb`.
fn create(dir: &Path, name: &str) -> Run {
    let tb = format!(
        "log.tensorboard={}",
        dir.join(format!("tb-{name}")).display()
    );
    let sets: Vec<String> = [
        "episodes=9",
        "validation.every=3",
        "validation.episodes=2",
        &tb,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let config = resolve(&Overrides {
        algo: Some("dqn"),
        sets: &sets,
        ..Overrides::default()
    })
    .unwrap();
    Run::create(
        &dir.join(name),
        &config,
        &[0],
        &Origin::default(),
        Existing::Refuse,
    )
    .unwrap()
}

/// Trains seed 0 for at most `episodes` more episodes (to its end if
/// `None`); whether it finished.
fn train(run: &Run, episodes: Option<u64>) -> bool {
    let calls = AtomicU64::new(0);
    let interrupted = || episodes.is_some_and(|n| calls.fetch_add(1, Ordering::SeqCst) >= n);
    let options = TrainOptions {
        checkpoint_every: 50,
        eval_episodes: 2,
        interrupted: &interrupted,
        progress: &Quiet,
        threads_per_seed: 1,
    };
    matches!(run.train_seed(0, "", &options).unwrap(), Ended::Done(_))
}

/// The scalars of the seed's one event file, without the wall-clock ones.
fn scalars(tb: &Path) -> Vec<(String, i64, f32)> {
    let files: Vec<_> = std::fs::read_dir(tb.join("seed-0")).unwrap().collect();
    assert_eq!(files.len(), 1, "one event file");
    let bytes = std::fs::read(files[0].as_ref().unwrap().path()).unwrap();
    let events = lunarlab_tensorboard::read_events(&bytes).unwrap();
    let mut found = lunarlab_tensorboard::scalars(&events);
    found.retain(|(tag, _, _)| !tag.starts_with("time/"));
    found
}

#[test]
fn a_checkpoint_one_save_behind_its_marks_resumes_with_every_step_once() {
    let dir = tempfile::tempdir().unwrap();
    let whole = create(dir.path(), "whole");
    assert!(train(&whole, None));

    let cut = create(dir.path(), "cut");
    let seed_dir = cut.path().join("seed-0");
    // Stopped after episode 5: its checkpoint is kept aside.
    assert!(!train(&cut, Some(5)));
    let checkpoint = std::fs::read(seed_dir.join("checkpoint.bin")).unwrap();
    // Episode 6 validates and saves; the checkpoint of episode 6 is then
    // lost, as a crash after the marks and logs, before it, would lose it.
    assert!(!train(&cut, Some(1)));
    std::fs::write(seed_dir.join("checkpoint.bin"), checkpoint).unwrap();
    let marks = std::fs::read_to_string(seed_dir.join(TENSORBOARD_MARKS)).unwrap();
    assert!(marks.contains("\"episodes\": 6"), "{marks}");
    assert_eq!(cut.log(0).unwrap().len(), 6, "the logs are ahead");

    assert!(train(&cut, None));
    let (want, found) = (
        scalars(&dir.path().join("tb-whole")),
        scalars(&dir.path().join("tb-cut")),
    );
    assert_eq!(found, want);
    let returns = found.iter().filter(|(t, _, _)| t == "episode/return");
    assert_eq!(returns.count(), 9);
    let checks = found.iter().filter(|(t, _, _)| t == "validation/score");
    assert_eq!(checks.count(), 3, "after episodes 3, 6 and 9");
}
