//! [`HeuristicValue`]: a heuristic *value* `h(s)` for HuRL (Cheng, Kolobov,
//! Swaminathan, NeurIPS 2021), the Monte Carlo return of gymnasium's
//! landing controller projected on a few features of the state.
//!
//! HuRL wants `h` to estimate the optimal value; the landing controller is a
//! decent pilot, so its discounted return-to-go from each state it visits
//! is a fair estimate, and a linear fit over squared distances, speeds and
//! tilt generalises it to states the controller never visits. The fit uses
//! its own reset seeds (from [`FIT_SEED_BASE`] = 2^38), apart from the
//! training seeds (below 2^32), the validation seeds (2^39) and the test
//! seeds (2^40).

use crate::linalg::solve;
use lunarlab_env::seeds::FIT_SEED_BASE;
use std::convert::Infallible;

use lunarlab_env::{
    play, BaselinePolicy, EnvError, Episode, LunarLanderConfig, Observation, Pilot, PlayError,
};

/// Controller episodes the value is fitted on.
pub const FIT_EPISODES: u64 = 50;
const FEATURES: usize = 12;

/// `h(s) = w . f(s)`, fitted by least squares to the landing controller's
/// discounted returns-to-go on [`FIT_EPISODES`] episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeuristicValue {
    weights: [f64; FEATURES],
}

/// `[1, |x|, x^2, y, y^2, |vx|, vy, vy^2, |theta|, theta^2, |omega|, legs
/// in contact]`: the magnitudes the environment's own shaping rewards.
fn features(s: &Observation) -> [f64; FEATURES] {
    let f = |i: usize| f64::from(s[i]);
    [
        1.0,
        f(0).abs(),
        f(0) * f(0),
        f(1),
        f(1) * f(1),
        f(2).abs(),
        f(3),
        f(3) * f(3),
        f(4).abs(),
        f(4) * f(4),
        f(5).abs(),
        f(6) + f(7),
    ]
}

/// The states gymnasium's landing controller visits on the episode of
/// reset seed `seed`, each with the reward its step earned.
fn controller_episode(
    env: LunarLanderConfig,
    seed: u64,
) -> Result<Vec<(Observation, f64)>, EnvError> {
    let mut visited = Vec::new();
    // The state each step starts from: set by the reset, then by each step.
    let state = std::cell::Cell::new(None);
    let episode = Episode {
        config: env,
        seed,
        pilot: Pilot::Policy(Box::new(BaselinePolicy::heuristic(false))),
    };
    play::<Infallible>(
        episode,
        |_, obs| {
            state.set(Some(*obs));
            Ok(())
        },
        |_, _, step| {
            visited.extend(state.get().map(|s| (s, step.reward)));
            state.set(Some(step.obs));
            Ok(())
        },
    )
    .map_err(PlayError::into_env_error)?;
    Ok(visited)
}

impl HeuristicValue {
    /// Fits the value of the landing controller in an environment of
    /// `env`, discounting by `gamma`.
    pub fn fit(env: LunarLanderConfig, gamma: f64) -> Result<HeuristicValue, EnvError> {
        // Normal equations, with a small ridge so that features the
        // controller never varies cannot make them singular.
        let mut gram = [[0.0f64; FEATURES]; FEATURES];
        let mut rhs = [0.0f64; FEATURES];
        for episode in 0..FIT_EPISODES {
            let visited = controller_episode(env, FIT_SEED_BASE + episode)?;
            let mut to_go = 0.0;
            for (obs, reward) in visited.iter().rev() {
                let f = features(obs);
                to_go = reward + gamma * to_go;
                for i in 0..FEATURES {
                    rhs[i] += f[i] * to_go;
                    for j in 0..FEATURES {
                        gram[i][j] += f[i] * f[j];
                    }
                }
            }
        }
        for (i, row) in gram.iter_mut().enumerate() {
            row[i] += 1e-6;
        }
        Ok(HeuristicValue {
            weights: solve(gram, rhs),
        })
    }

    /// `h(s)`.
    pub fn at(&self, s: &Observation) -> f64 {
        features(s)
            .iter()
            .zip(&self.weights)
            .map(|(f, w)| f * w)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_solver_inverts_a_known_system() {
        let mut a = [[0.0; FEATURES]; FEATURES];
        let mut want = [0.0; FEATURES];
        for i in 0..FEATURES {
            a[i][i] = 2.0 + i as f64;
            if i + 1 < FEATURES {
                a[i][i + 1] = 0.5;
                a[i + 1][i] = 0.5;
            }
            want[i] = i as f64 - 3.0;
        }
        let b: [f64; FEATURES] =
            std::array::from_fn(|i| (0..FEATURES).map(|j| a[i][j] * want[j]).sum());
        let x = solve(a, b);
        for i in 0..FEATURES {
            assert!((x[i] - want[i]).abs() < 1e-9, "{x:?}");
        }
    }

    /// The controller's states and discounted returns-to-go on `episodes`
    /// episodes from reset seed `base`.
    fn returns_to_go(base: u64, episodes: u64, gamma: f64) -> Vec<(Observation, f64)> {
        let mut all = Vec::new();
        for episode in 0..episodes {
            let visited = controller_episode(LunarLanderConfig::default(), base + episode).unwrap();
            let mut to_go = 0.0;
            let mut rows: Vec<(Observation, f64)> = visited
                .iter()
                .rev()
                .map(|(s, r)| {
                    to_go = r + gamma * to_go;
                    (*s, to_go)
                })
                .collect();
            all.append(&mut rows);
        }
        all
    }

    #[test]
    fn the_fit_predicts_the_controllers_returns_on_episodes_it_never_saw() {
        let h = HeuristicValue::fit(LunarLanderConfig::default(), 0.99).unwrap();
        assert_eq!(
            h,
            HeuristicValue::fit(LunarLanderConfig::default(), 0.99).unwrap()
        );
        let held_out = returns_to_go(FIT_SEED_BASE + FIT_EPISODES, 10, 0.99);
        let mean = held_out.iter().map(|(_, g)| g).sum::<f64>() / held_out.len() as f64;
        let squared = |predict: &dyn Fn(&Observation) -> f64| {
            held_out
                .iter()
                .map(|(s, g)| (predict(s) - g).powi(2))
                .sum::<f64>()
        };
        let explained = 1.0 - squared(&|s| h.at(s)) / squared(&|_| mean);
        // A linear fit of twelve features explains about half the variance
        // of the controller's returns on fresh episodes (0.54 measured):
        // a rough value, as a heuristic is.
        assert!(explained > 0.5, "R^2 = {explained}, {h:?}");
        let spawn = [0.0, 1.41, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let tumbling = [0.8, 0.5, 0.5, -1.0, 1.2, 1.0, 0.0, 0.0];
        assert!(h.at(&spawn) > h.at(&tumbling), "{h:?}");
    }
}
