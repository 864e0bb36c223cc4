//! The paper's heuristic as a reward-shaping layer any agent can use.
//!
//! The paper (Li and Xiang, "Vanishing Bias Heuristic-guided Reinforcement
//! Learning") replaces the reward `r_t` by `r_t - alpha_t * h(x_t, x_{t+1})`
//! when computing a target, with a weight `alpha_t` that starts at 100 and is
//! multiplied by `p` every 10 episodes, so the human bias of `h` vanishes as
//! training goes on. This crate implements that ([`ShapingMode::Vanishing`])
//! and a potential-based form ([`ShapingMode::Potential`]),
//! `r + alpha_t * (gamma * Phi(x') - Phi(x))`, which by Ng, Harada and
//! Russell (1999) cannot change which policy is optimal, whatever the weight.
//!
//! # Reading of the paper's heuristic
//!
//! * `phi1(x, x') = x'_x^2 + x'_y^2`: the squared distance of the next state
//!   from the pad, which sits at the origin of the observation's coordinates.
//! * `phi2(x, x')`: the paper calls it "the relative angle change with respect
//!   to the vertical axis" and says it grows as the angle moves "far away from
//!   the angle of the terminal state" (upright). We read it as `|theta'|`, the
//!   next state's tilt away from vertical, in radians; with the pad horizontal
//!   no coordinate transform is needed.
//! * `phi = a * phi1 + b * phi2`, and `h = k1 * phi` when the next state lies
//!   in the ball `B` of radius `pad_radius` around the pad, `k2 * phi`
//!   outside it. The paper's inequality says `k1 << k2` while its setup says
//!   `k1 = 1, k2 = 0.1`; we take the setup's numbers as defaults.
//! * The paper gives neither `p` nor the radius of `B`. The defaults here,
//!   `decay = 0.9` and `pad_radius = 0.2` (the pad's half-width in
//!   observation units), came out of two small sweeps: for tabular
//!   Q-learning (p in {0.9, 0.97, 0.99} x radius in {0.1, 0.2, 0.4}, 3 seeds)
//!   p = 0.9 was best and the radius made no difference beyond seed noise
//!   (0.4 led by 20 points on the sweep seeds and by none on fresh ones); for
//!   DQN (p in {0.5, 0.7, 0.9}, 2 seeds) all three gave the same greedy score
//!   within noise (171, 173, 171). `configs/tabular/README.md` and
//!   `crates/lunarlab-dqn/README.md` have the tables.
//!
//! The potential is `Phi(x) = -k(x) * phi(x)` with the same `k1`/`k2` ball
//! rule applied to `x` itself, and `Phi` of a terminal state is 0, as
//! potential-based shaping of episodic tasks requires.
//!
//! # Beyond the paper (lunarlab's, each a named variant in `configs/dqn/`)
//!
//! * `bias_terminal = false` leaves the reward of a transition into a
//!   terminal state as it is (the landing bonus or crash penalty is the
//!   environment's, unbiased).
//! * `alpha_per_spawn_step = true` reads `alpha0` as the penalty per step at
//!   the spawn point, `alpha0 / h(spawn)`, so that one number means the same
//!   whatever `k1`, `k2`, `a` and `b` are (the paper's 100 is about 20 reward
//!   units a step at spawn, against an environment reward of a few).
//! * HuRL ([`ShapingMode::Hurl`]; Cheng, Kolobov, Swaminathan, NeurIPS
//!   2021) with a heuristic value from [`HeuristicValue`]; the weight is `1 -
//!   lambda_t`, with `lambda` rising from `lambda0` to 1 on the same
//!   schedule as the paper's `alpha_t`.
//!
//! # How much the heuristics add
//!
//! Gymnasium's reward is already potential-based shaping on distance,
//! speed, tilt and leg contact. [`overlap`] measures, on transitions of the
//! landing controller and of random actions, how much of the paper's term
//! and of HuRL's term a linear function of that shaping already explains.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod linalg;
pub mod overlap;
mod value;

pub use overlap::{
    collect_transitions, gym_potential, gym_potential_terms, gym_shaping_difference, linear_fit,
    measure_overlap, multiple_fit, Behaviour, LinearFit, MultipleFit, OverlapReport, SourceOverlap,
    TermOverlap, Transition,
};
pub use value::{HeuristicValue, FIT_EPISODES};

use lunarlab_env::{ConfigError, Observation};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Which form of shaping to apply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapingMode {
    /// No shaping: the environment's reward as it is.
    #[default]
    Off,
    /// The paper's `r - alpha_t * h(x, x')`.
    Vanishing,
    /// `r + alpha_t * (gamma * Phi(x') - Phi(x))`, policy-invariant.
    Potential,
    /// HuRL: reward `r + (1 - lambda_t) * gamma * h(x')` (`h` of a terminal
    /// state is 0) and discount `lambda_t * gamma`, with `h` a heuristic
    /// value ([`HeuristicValue`]).
    Hurl,
}

impl ShapingMode {
    /// Its name in configurations.
    pub fn name(self) -> &'static str {
        match self {
            ShapingMode::Off => "off",
            ShapingMode::Vanishing => "vanishing",
            ShapingMode::Potential => "potential",
            ShapingMode::Hurl => "hurl",
        }
    }
}

/// The observation at spawn (the lander at rest before the random push),
/// where `alpha_per_spawn_step` measures the penalty.
pub const SPAWN_OBSERVATION: Observation = [0.0, 1.41, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

/// The heuristic's constants and its vanishing schedule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HeuristicConfig {
    /// Off, the paper's vanishing heuristic, or the potential-based form.
    pub mode: ShapingMode,
    /// Scale of `phi` inside the ball around the pad (paper: 1).
    pub k1: f64,
    /// Scale of `phi` outside the ball (paper: 0.1).
    pub k2: f64,
    /// Weight of the squared distance `phi1` (paper: 1).
    pub a: f64,
    /// Weight of the tilt `phi2` (paper: 0.1).
    pub b: f64,
    /// Radius of the ball `B` around the pad, in observation units (the
    /// paper's epsilon_1, which it does not give).
    pub pad_radius: f64,
    /// Initial weight alpha_0 (paper: 100).
    pub alpha0: f64,
    /// Factor p applied to the weight every `decay_every` episodes (the
    /// paper's p, which it does not give), in (0, 1].
    pub decay: f64,
    /// Episodes between two decays (paper: 10).
    pub decay_every: u64,
    /// Whether transitions into a terminal state are biased too (the
    /// paper's algorithms bias every target).
    pub bias_terminal: bool,
    /// Read `alpha0` as the penalty per step at the spawn point (ours).
    pub alpha_per_spawn_step: bool,
    /// HuRL's initial `lambda`, in [0, 1) (its MuJoCo runs: 0.9-0.99).
    pub lambda0: f64,
}

impl Default for HeuristicConfig {
    fn default() -> Self {
        HeuristicConfig {
            mode: ShapingMode::Off,
            k1: 1.0,
            k2: 0.1,
            a: 1.0,
            b: 0.1,
            pad_radius: 0.2,
            alpha0: 100.0,
            decay: 0.9,
            decay_every: 10,
            bias_terminal: true,
            alpha_per_spawn_step: false,
            lambda0: 0.9,
        }
    }
}

/// A heuristic configuration value out of range (its key as the
/// `[heuristic]` table names it).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("invalid heuristic config: {0}")]
pub struct ShapingError(pub ConfigError);

impl HeuristicConfig {
    /// The paper's vanishing heuristic with its published constants.
    pub fn paper() -> HeuristicConfig {
        HeuristicConfig {
            mode: ShapingMode::Vanishing,
            ..HeuristicConfig::default()
        }
    }

    /// Checks every value; the error names the key and the allowed range.
    pub fn validate(&self) -> Result<(), ShapingError> {
        let checks: [(&'static str, f64, bool, &'static str); 9] = [
            ("k1", self.k1, self.k1 >= 0.0, "a finite number >= 0"),
            ("k2", self.k2, self.k2 >= 0.0, "a finite number >= 0"),
            ("a", self.a, self.a >= 0.0, "a finite number >= 0"),
            ("b", self.b, self.b >= 0.0, "a finite number >= 0"),
            (
                "pad_radius",
                self.pad_radius,
                self.pad_radius >= 0.0,
                "a finite number >= 0",
            ),
            (
                "alpha0",
                self.alpha0,
                self.alpha0 >= 0.0,
                "a finite number >= 0",
            ),
            (
                "decay",
                self.decay,
                self.decay > 0.0 && self.decay <= 1.0,
                "in (0, 1]",
            ),
            (
                "decay_every",
                self.decay_every as f64,
                self.decay_every >= 1,
                "an integer >= 1",
            ),
            (
                "lambda0",
                self.lambda0,
                (0.0..1.0).contains(&self.lambda0),
                "in [0, 1)",
            ),
        ];
        for (key, value, ok, allowed) in checks {
            if !(ok && value.is_finite()) {
                return Err(ShapingError(ConfigError::new(key, value, allowed)));
            }
        }
        let spawn = Shaping {
            config: *self,
            value: None,
        }
        .scaled_phi(&SPAWN_OBSERVATION);
        if self.alpha_per_spawn_step && spawn <= 0.0 {
            return Err(ShapingError(ConfigError::new(
                "alpha_per_spawn_step",
                spawn,
                "on only when h(spawn) > 0 (k and a large enough at the spawn point)",
            )));
        }
        Ok(())
    }
}

/// A validated heuristic, ready to shape rewards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaping {
    config: HeuristicConfig,
    value: Option<HeuristicValue>,
}

impl Shaping {
    /// Validates the configuration. HuRL needs its heuristic value too
    /// ([`Shaping::with_value`]); until it has one it shapes nothing.
    pub fn new(config: HeuristicConfig) -> Result<Shaping, ShapingError> {
        config.validate()?;
        Ok(Shaping {
            config,
            value: None,
        })
    }

    /// HuRL's heuristic value.
    pub fn with_value(self, value: HeuristicValue) -> Shaping {
        Shaping {
            value: Some(value),
            ..self
        }
    }

    /// The configuration.
    pub fn config(&self) -> &HeuristicConfig {
        &self.config
    }

    /// Whether shaping changes rewards at all.
    pub fn is_on(&self) -> bool {
        self.config.mode != ShapingMode::Off
    }

    /// The weight alpha_t after `episodes_completed` training episodes:
    /// `alpha0 * decay^(episodes_completed / decay_every)` (0 when off),
    /// divided by `h(spawn)` when `alpha_per_spawn_step`; for HuRL, `1 -
    /// lambda_t = (1 - lambda0) * decay^(...)`. A pure function of the
    /// episode count, so a resumed run needs no state.
    pub fn weight_at(&self, episodes_completed: u64) -> f64 {
        let c = &self.config;
        let vanishing = c.decay.powf((episodes_completed / c.decay_every) as f64);
        match c.mode {
            ShapingMode::Off => 0.0,
            ShapingMode::Hurl => (1.0 - c.lambda0) * vanishing,
            _ if c.alpha_per_spawn_step => {
                c.alpha0 / self.scaled_phi(&SPAWN_OBSERVATION) * vanishing
            }
            _ => c.alpha0 * vanishing,
        }
    }

    /// The discount of the targets at weight `weight`: `gamma`, or HuRL's
    /// `lambda_t * gamma`.
    pub fn discount(&self, gamma: f64, weight: f64) -> f64 {
        match (self.config.mode, &self.value) {
            (ShapingMode::Hurl, Some(_)) => (1.0 - weight) * gamma,
            _ => gamma,
        }
    }

    /// `phi(x) = a * (x^2 + y^2) + b * |theta|`, scaled by `k1` inside the
    /// ball around the pad and by `k2` outside it.
    pub fn scaled_phi(&self, state: &Observation) -> f64 {
        let c = &self.config;
        let (x, y, theta) = (
            f64::from(state[0]),
            f64::from(state[1]),
            f64::from(state[4]),
        );
        let distance_sq = x * x + y * y;
        let phi = c.a * distance_sq + c.b * theta.abs();
        let inside = distance_sq <= c.pad_radius * c.pad_radius;
        if inside {
            c.k1 * phi
        } else {
            c.k2 * phi
        }
    }

    /// The paper's `h(x, x')`: it depends only on the next state.
    pub fn heuristic(&self, _state: &Observation, next_state: &Observation) -> f64 {
        self.scaled_phi(next_state)
    }

    /// The potential `Phi(x) = -k(x) * phi(x)`: higher near the pad, upright.
    pub fn potential(&self, state: &Observation) -> f64 {
        -self.scaled_phi(state)
    }

    /// The shaped reward for the transition `state -> next_state` with
    /// reward `reward`, at weight `weight` (see [`Shaping::weight_at`]).
    /// `terminated` marks a terminal `next_state` (potential 0 there); a
    /// time-limit truncation is not terminal.
    pub fn shape(
        &self,
        reward: f64,
        state: &Observation,
        next_state: &Observation,
        terminated: bool,
        gamma: f64,
        weight: f64,
    ) -> f64 {
        match self.config.mode {
            ShapingMode::Off => reward,
            ShapingMode::Vanishing if terminated && !self.config.bias_terminal => reward,
            ShapingMode::Vanishing => reward - weight * self.heuristic(state, next_state),
            ShapingMode::Hurl => match (&self.value, terminated) {
                (Some(h), false) => reward + weight * gamma * h.at(next_state),
                _ => reward,
            },
            ShapingMode::Potential => {
                let next = if terminated {
                    0.0
                } else {
                    self.potential(next_state)
                };
                reward + weight * (gamma * next - self.potential(state))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(x: f32, y: f32, theta: f32) -> Observation {
        [x, y, 0.3, -0.2, theta, 0.1, 0.0, 0.0]
    }

    #[test]
    fn heuristic_matches_the_papers_formula_inside_and_outside_the_ball() {
        let s = Shaping::new(HeuristicConfig::paper()).unwrap();
        let inside = obs(0.1, 0.1, -0.5);
        let want_inside = 1.0 * (1.0 * f64::from(0.1f32).powi(2) * 2.0 + 0.1 * 0.5);
        assert!((s.heuristic(&obs(0.0, 1.0, 0.0), &inside) - want_inside).abs() < 1e-9);
        let outside = obs(0.6, 0.8, 0.25);
        let want_outside =
            0.1 * (f64::from(0.6f32).powi(2) + f64::from(0.8f32).powi(2) + 0.1 * 0.25);
        assert!((s.heuristic(&inside, &outside) - want_outside).abs() < 1e-9);
    }

    #[test]
    fn vanishing_shaping_subtracts_the_weighted_heuristic() {
        let s = Shaping::new(HeuristicConfig::paper()).unwrap();
        let (a, b) = (obs(0.5, 0.5, 0.0), obs(0.4, 0.4, 0.1));
        let w = s.weight_at(0);
        assert_eq!(w, 100.0);
        let shaped = s.shape(1.5, &a, &b, false, 0.99, w);
        assert!((shaped - (1.5 - 100.0 * s.heuristic(&a, &b))).abs() < 1e-12);
    }

    #[test]
    fn the_weight_decays_by_p_every_n_episodes() {
        let s = Shaping::new(HeuristicConfig {
            decay: 0.5,
            ..HeuristicConfig::paper()
        })
        .unwrap();
        assert_eq!(s.weight_at(9), 100.0);
        assert_eq!(s.weight_at(10), 50.0);
        assert_eq!(s.weight_at(25), 25.0);
        let off = Shaping::new(HeuristicConfig::default()).unwrap();
        assert_eq!(off.weight_at(0), 0.0);
        assert_eq!(
            off.shape(
                3.0,
                &obs(0.1, 0.1, 0.1),
                &obs(0.9, 0.9, 0.9),
                false,
                0.99,
                100.0
            ),
            3.0
        );
    }

    #[test]
    fn potential_shaping_telescopes_and_is_zero_at_terminal_states() {
        let s = Shaping::new(HeuristicConfig {
            mode: ShapingMode::Potential,
            ..HeuristicConfig::default()
        })
        .unwrap();
        let path = [obs(0.9, 1.2, 0.3), obs(0.5, 0.8, 0.2), obs(0.1, 0.1, 0.05)];
        let w = 2.0;
        // With gamma = 1 the shaping terms of an episode sum to -Phi(x0) * w.
        let mut total = 0.0;
        for pair in path.windows(2) {
            total += s.shape(0.0, &pair[0], &pair[1], false, 1.0, w);
        }
        total += s.shape(0.0, &path[2], &obs(0.0, 0.0, 0.0), true, 1.0, w);
        assert!((total - (-w * s.potential(&path[0]))).abs() < 1e-12);
    }

    #[test]
    fn a_normalised_alpha0_is_the_penalty_per_step_at_spawn() {
        let s = Shaping::new(HeuristicConfig {
            alpha_per_spawn_step: true,
            alpha0: 1.0,
            ..HeuristicConfig::paper()
        })
        .unwrap();
        let penalty = s.weight_at(0) * s.heuristic(&obs(0.0, 0.0, 0.0), &SPAWN_OBSERVATION);
        assert!((penalty - 1.0).abs() < 1e-12, "{penalty}");
        // The paper's alpha0 = 100 is about 20 reward units a step there.
        let paper = Shaping::new(HeuristicConfig::paper()).unwrap();
        let paper_penalty = paper.weight_at(0) * paper.scaled_phi(&SPAWN_OBSERVATION);
        assert!((19.0..21.0).contains(&paper_penalty), "{paper_penalty}");
        let zero = HeuristicConfig {
            alpha_per_spawn_step: true,
            k2: 0.0,
            ..HeuristicConfig::paper()
        };
        assert_eq!(
            Shaping::new(zero).unwrap_err().0.key,
            "alpha_per_spawn_step"
        );
    }

    #[test]
    fn unbiased_terminal_transitions_keep_their_reward() {
        let s = Shaping::new(HeuristicConfig {
            bias_terminal: false,
            ..HeuristicConfig::paper()
        })
        .unwrap();
        let (a, b) = (obs(0.5, 0.5, 0.0), obs(0.9, 0.1, 0.3));
        assert_eq!(s.shape(-100.0, &a, &b, true, 0.99, 100.0), -100.0);
        assert!(s.shape(-1.0, &a, &b, false, 0.99, 100.0) < -1.0);
    }

    #[test]
    fn hurl_mixes_in_the_value_and_shortens_the_discount_as_lambda_rises() {
        let config = HeuristicConfig {
            mode: ShapingMode::Hurl,
            lambda0: 0.9,
            decay: 0.5,
            ..HeuristicConfig::default()
        };
        let bare = Shaping::new(config).unwrap();
        // Without a heuristic value it changes nothing.
        assert_eq!(bare.discount(0.99, bare.weight_at(0)), 0.99);
        let h = HeuristicValue::fit(lunarlab_env::LunarLanderConfig::default(), 0.99).unwrap();
        let s = bare.with_value(h);
        let w = s.weight_at(0);
        assert!((w - 0.1).abs() < 1e-12);
        assert!((s.weight_at(10) - 0.05).abs() < 1e-12);
        assert!((s.discount(0.99, w) - 0.9 * 0.99).abs() < 1e-12);
        let (a, b) = (obs(0.2, 0.4, 0.0), obs(0.1, 0.3, 0.0));
        let shaped = s.shape(1.0, &a, &b, false, 0.99, w);
        assert!((shaped - (1.0 + w * 0.99 * h.at(&b))).abs() < 1e-9);
        assert_eq!(s.shape(1.0, &a, &b, true, 0.99, w), 1.0);
    }

    #[test]
    fn out_of_range_values_name_their_key() {
        let bad = [
            HeuristicConfig {
                decay: 0.0,
                ..HeuristicConfig::paper()
            },
            HeuristicConfig {
                decay: 1.5,
                ..HeuristicConfig::paper()
            },
            HeuristicConfig {
                k1: -1.0,
                ..HeuristicConfig::paper()
            },
            HeuristicConfig {
                alpha0: f64::NAN,
                ..HeuristicConfig::paper()
            },
            HeuristicConfig {
                decay_every: 0,
                ..HeuristicConfig::paper()
            },
        ];
        let keys = ["decay", "decay", "k1", "alpha0", "decay_every"];
        for (config, key) in bad.iter().zip(keys) {
            let err = Shaping::new(*config).unwrap_err();
            assert_eq!(err.0.key, key);
            assert!(err.to_string().contains(key));
        }
    }
}
