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
    assert_eq!(a.guided_steps(), b.guided_steps());
}
