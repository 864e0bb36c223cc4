//! What the integration tests share: a trainer on Lunar Lander, training to
//! an episode count, and the comparison of two runs' whole state.

use lunarlab_dqn::{DqnConfig, DqnLearner};
use lunarlab_env::LunarLander;
use lunarlab_episode::EpisodeLog;

pub fn lander(config: &DqnConfig) -> LunarLander {
    LunarLander::new(config.env).unwrap()
}

pub fn trainer(config: &DqnConfig, seed: u64) -> DqnLearner<LunarLander> {
    DqnLearner::new(config.clone(), seed, lander(config)).unwrap()
}

/// Trains until `episodes` are done, calling `after` after each episode,
/// and returns the new rows.
pub fn train_to(
    t: &mut DqnLearner<LunarLander>,
    episodes: u64,
    mut after: impl FnMut(&mut DqnLearner<LunarLander>),
) -> Vec<EpisodeLog> {
    let mut rows = Vec::new();
    while t.episodes_done() < episodes {
        rows.push(t.train_episode().unwrap());
        after(t);
    }
    rows
}

/// Asserts that two runs hold the same networks, optimiser, buffers and counters.
pub fn assert_same_state(a: &DqnLearner<LunarLander>, b: &DqnLearner<LunarLander>) {
    assert_eq!(a.agent().online().params(), b.agent().online().params());
    assert_eq!(a.agent().target().params(), b.agent().target().params());
    assert_eq!(a.agent().adam(), b.agent().adam());
    assert_eq!(a.replay(), b.replay());
    assert_eq!(a.demos(), b.demos());
    assert_eq!(a.env_steps(), b.env_steps());
    assert_eq!(a.updates(), b.updates());
    assert_eq!(a.guided_steps(), b.guided_steps());
}

/// Trains `config` (run seed 4) to `episodes` in one go, then again cut
/// after each of `cuts` episodes: checkpointed, dropped and resumed.
/// `after` runs after every episode of every run. Asserts that the logs
/// and the whole state match, and returns the uninterrupted run and log.
// Each test binary compiles this module; `training.rs` tests plain
// `resume` on its own and leaves this unused.
#[allow(dead_code)]
pub fn assert_resumes_bit_identically(
    config: &DqnConfig,
    episodes: u64,
    cuts: &[u64],
    mut after: impl FnMut(&mut DqnLearner<LunarLander>),
) -> (DqnLearner<LunarLander>, Vec<EpisodeLog>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.ckpt");
    let mut whole = trainer(config, 4);
    let whole_log = train_to(&mut whole, episodes, &mut after);
    for &cut in cuts {
        let mut first = trainer(config, 4);
        let mut log = train_to(&mut first, cut, &mut after);
        first.save_checkpoint(&path).unwrap();
        drop(first);
        let mut resumed = DqnLearner::resume_expecting(&path, config, lander(config)).unwrap();
        log.extend(train_to(&mut resumed, episodes, &mut after));
        assert_eq!(log, whole_log, "cut at {cut}");
        assert_same_state(&resumed, &whole);
    }
    (whole, whole_log)
}

/// The error a configuration is refused with, as text.
pub fn refusal(toml: &str) -> String {
    match DqnConfig::from_toml_str(toml) {
        Ok(_) => panic!("{toml:?} was accepted"),
        Err(e) => e.to_string(),
    }
}
