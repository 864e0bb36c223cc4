//! Determinism, checkpoints and resume: the same seed and configuration give
//! the same table and log bit for bit; a checkpoint round-trips exactly and
//! resuming from it continues as if training had never stopped; damaged or
//! foreign files are refused with an error that says what is wrong.

mod common;

use std::error::Error;

use common::{train, train_all};
use lunarlab_env::{LunarLander, LunarLanderConfig};
use lunarlab_tabular::{
    Algorithm, Checkpoint, CheckpointError, CoderKind, TabularConfig, TabularError, TabularLearner,
    TieBreak, FORMAT_VERSION, MAGIC,
};

/// A short Lunar Lander run: episodes capped at 200 steps so the debug
/// build stays quick.
fn config(algorithm: Algorithm, kind: CoderKind, tilings: usize) -> TabularConfig {
    let mut config = TabularConfig {
        algorithm,
        episodes: 12,
        tie_break: TieBreak::Random,
        env: LunarLanderConfig {
            max_episode_steps: 200,
            ..LunarLanderConfig::default()
        },
        ..TabularConfig::default()
    };
    config.exploration.epsilon = 0.2;
    config.coder.kind = kind;
    config.coder.tilings = tilings;
    config.learning_rate.decay_every = 4;
    config.coder.table_size = 4096;
    config
}

fn trainer(config: &TabularConfig, seed: u64) -> TabularLearner<LunarLander> {
    TabularLearner::new(config.clone(), seed, LunarLander::new(config.env).unwrap()).unwrap()
}

/// An error and its sources, as one line.
fn chain(err: &dyn Error) -> String {
    let mut message = err.to_string();
    let mut source = err.source();
    while let Some(cause) = source {
        message.push_str(": ");
        message.push_str(&cause.to_string());
        source = cause.source();
    }
    message
}

fn all_setups() -> Vec<TabularConfig> {
    vec![
        config(Algorithm::QLearning, CoderKind::Paper, 2),
        config(Algorithm::Sarsa, CoderKind::Paper, 1),
        config(Algorithm::McFirstVisit, CoderKind::Hashed, 4),
        config(Algorithm::McEveryVisit, CoderKind::Paper, 2),
    ]
}

#[test]
fn same_seed_and_config_give_the_same_table_and_log_bit_for_bit() {
    for config in all_setups() {
        let (mut a, mut b) = (trainer(&config, 5), trainer(&config, 5));
        let (log_a, log_b) = (train(&mut a, 6), train(&mut b, 6));
        assert_eq!(log_a.len(), 6);
        assert_eq!(log_a, log_b, "{:?}", config.algorithm);
        assert_eq!(a.checkpoint().to_bytes(), b.checkpoint().to_bytes());
        assert!(log_a.iter().any(|r| r.tiles.is_some_and(|t| t > 0)));
        // A tabular row fills the tabular columns and leaves DQN's empty.
        assert!(log_a.iter().all(|r| r.greedy_ties.is_some()
            && r.loss.is_none()
            && r.mean_q.is_none()
            && r.updates.is_none()));
        assert_eq!(a.env_steps(), log_a.last().unwrap().env_steps);
        assert_eq!(
            a.env_steps(),
            log_a.iter().map(|r| u64::from(r.length)).sum::<u64>()
        );
        assert_eq!((a.episodes_done(), a.run_seed()), (6, 5));
        let mut c = trainer(&config, 6);
        assert_ne!(train(&mut c, 6), log_a, "another seed differs");
    }
}

#[test]
fn resuming_from_a_checkpoint_file_continues_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    for (i, config) in all_setups().into_iter().enumerate() {
        let mut straight = trainer(&config, 11);
        let straight_log = train_all(&mut straight);
        assert_eq!(straight_log.len(), 12);

        let mut first = trainer(&config, 11);
        let mut resumed_log = train(&mut first, 5);
        let path = dir.path().join(format!("run{i}.ckpt"));
        first.checkpoint().save(&path).unwrap();
        let steps = first.env_steps();
        drop(first);
        let loaded = Checkpoint::load(&path).unwrap();
        assert_eq!(loaded.episodes_completed, 5);
        assert_eq!(loaded.env_steps, steps);
        assert_eq!(loaded.run_seed, 11);
        let mut second =
            TabularLearner::resume(loaded, LunarLander::new(config.env).unwrap()).unwrap();
        assert_eq!(
            (
                second.episodes_done(),
                second.env_steps(),
                second.run_seed()
            ),
            (5, steps, 11)
        );
        resumed_log.extend(train_all(&mut second));

        assert_eq!(resumed_log, straight_log, "{:?}", config.algorithm);
        assert_eq!(
            second.checkpoint().to_bytes(),
            straight.checkpoint().to_bytes()
        );
    }
}

#[test]
fn a_checkpoint_round_trips_exactly() {
    for config in all_setups() {
        let mut t = trainer(&config, 2);
        train(&mut t, 3);
        let bytes = t.checkpoint().to_bytes();
        assert_eq!(&bytes[..8], &MAGIC);
        assert_eq!(&bytes[8..12], &FORMAT_VERSION.to_le_bytes());
        let back = Checkpoint::from_bytes(&bytes).unwrap();
        assert_eq!(back.config, config);
        assert_eq!(
            (back.run_seed, back.episodes_completed, back.env_steps),
            (2, 3, t.env_steps())
        );
        assert_eq!(back.to_bytes(), bytes);
    }
}

fn valid_bytes() -> Vec<u8> {
    let config = config(Algorithm::QLearning, CoderKind::Paper, 2);
    let mut t = trainer(&config, 1);
    train(&mut t, 2);
    t.checkpoint().to_bytes()
}

#[test]
fn a_foreign_file_is_not_a_checkpoint() {
    let toml = b"algorithm = \"q-learning\"\nepisodes = 5000\n";
    let png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR";
    for bytes in [&toml[..], &png[..], b"X"] {
        assert_eq!(
            Checkpoint::from_bytes(bytes).unwrap_err(),
            CheckpointError::NotACheckpoint
        );
    }
    // A text-mode copy that turned \r\n into \n breaks the magic too.
    let mut mangled = valid_bytes();
    mangled.remove(5);
    assert_eq!(
        Checkpoint::from_bytes(&mangled).unwrap_err(),
        CheckpointError::NotACheckpoint
    );
}

#[test]
fn a_truncated_checkpoint_says_how_much_is_missing() {
    let bytes = valid_bytes();
    for cut in [0, 5, 8, 27, 28, 100, bytes.len() - 1] {
        match Checkpoint::from_bytes(&bytes[..cut]).unwrap_err() {
            CheckpointError::Truncated { needed, available } => {
                assert_eq!(available, cut as u64);
                assert!(needed > available);
            }
            other => panic!("cut at {cut}: {other:?}"),
        }
    }
}

#[test]
fn a_flipped_byte_is_reported_as_corrupt() {
    let bytes = valid_bytes();
    for at in [28, 40, bytes.len() / 2, bytes.len() - 1] {
        let mut damaged = bytes.clone();
        damaged[at] ^= 0x20;
        let err = Checkpoint::from_bytes(&damaged).unwrap_err();
        assert!(
            matches!(err, CheckpointError::Corrupt { .. }),
            "byte {at}: {err:?}"
        );
        assert!(err.to_string().contains("corrupt"));
    }
}

#[test]
fn another_format_version_or_trailing_bytes_are_refused() {
    let mut newer = valid_bytes();
    newer[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    assert_eq!(
        Checkpoint::from_bytes(&newer).unwrap_err(),
        CheckpointError::UnsupportedVersion {
            found: FORMAT_VERSION + 1,
            supported: FORMAT_VERSION
        }
    );
    // Version 1 (before checkpoints recorded environment steps) is refused
    // too, rather than misread.
    let mut older = valid_bytes();
    older[8..12].copy_from_slice(&1u32.to_le_bytes());
    assert_eq!(FORMAT_VERSION, 2);
    assert_eq!(
        Checkpoint::from_bytes(&older).unwrap_err(),
        CheckpointError::UnsupportedVersion {
            found: 1,
            supported: FORMAT_VERSION
        }
    );
    let mut longer = valid_bytes();
    longer.extend_from_slice(b"extra");
    assert!(matches!(
        Checkpoint::from_bytes(&longer).unwrap_err(),
        CheckpointError::Malformed(_)
    ));
}

#[test]
fn loading_a_bad_file_names_the_file_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("not-a-checkpoint.ckpt");
    std::fs::write(&path, "hello").unwrap();
    let err = Checkpoint::load(&path).unwrap_err();
    assert!(matches!(err, TabularError::Checkpoint { .. }));
    // The message names the file; its source says what is wrong with it.
    assert!(err.to_string().contains("not-a-checkpoint.ckpt"), "{err}");
    let message = chain(&err);
    assert!(message.contains("bad magic"), "{message}");
    let missing = Checkpoint::load(&dir.path().join("missing.ckpt")).unwrap_err();
    assert!(matches!(missing, TabularError::Io { .. }));
    assert!(missing.to_string().contains("missing.ckpt"), "{missing}");
}

#[test]
fn saving_is_atomic_and_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt");
    std::fs::write(&path, "old contents").unwrap();
    let config = config(Algorithm::QLearning, CoderKind::Hashed, 2);
    let mut t = trainer(&config, 3);
    train(&mut t, 2);
    t.checkpoint().save(&path).unwrap();
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("run.ckpt")]);
    assert_eq!(
        std::fs::read(&path).unwrap(),
        t.checkpoint().to_bytes(),
        "the new checkpoint replaced the old file"
    );
    let err = t
        .checkpoint()
        .save(&dir.path().join("no-such-folder").join("run.ckpt"))
        .unwrap_err();
    assert!(err.to_string().contains("cannot write checkpoint"), "{err}");
    assert!(
        err.source().is_some(),
        "the operating system's error is the source"
    );
}

#[test]
fn run_seeds_from_2_to_the_32_are_refused() {
    let config = config(Algorithm::QLearning, CoderKind::Paper, 1);
    let env = || LunarLander::new(config.env).unwrap();
    assert!(TabularLearner::new(config.clone(), (1 << 32) - 1, env()).is_ok());
    match TabularLearner::new(config.clone(), 1 << 32, env()) {
        Err(TabularError::RunSeed(seed)) => assert_eq!(seed, 1 << 32),
        Err(other) => panic!("{other}"),
        Ok(_) => panic!("run seed 2^32 accepted"),
    }
}
