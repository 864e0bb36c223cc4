//! [`GuideConfig`]: gymnasium's landing controller, or a file of recorded
//! demonstrations, as a teacher (lunarlab's; off in the paper), with
//! everything the guide decides: its schedules, the controller's action,
//! and the jump-start curriculum's horizon and stages.

use lunarlab_env::{heuristic_action, Action, Observation};
use serde::{Deserialize, Serialize};

use crate::keys::check;
use crate::losses::LargeMargin;
use crate::DqnError;

/// The `[guide]` table: gymnasium's landing controller as a teacher, in
/// three ways that can be combined, each vanishing by a schedule.
///
/// * Demonstrations (DQfD, RLPD): the first `demo_episodes` training
///   episodes are flown by the controller, or, with `demos`, are the first
///   `demo_episodes` episodes of that episode file (`lunarlab-demos`; the
///   caller loads it and hands it over with
///   [`crate::DqnLearner::set_demonstrations`]); their transitions go to a buffer
///   of their own that is never overwritten, and each batch takes a share
///   `demo_ratio` of its rows from it, falling linearly to 0 at
///   `demo_decay_steps` env steps, with DQfD's large-margin loss
///   `max_a [Q(s, a) + margin [a != a_E]] - Q(s, a_E)` on those rows,
///   weighted by `margin_weight` on the same schedule (or, with
///   `margin_decay_steps`, one of its own).
/// * Guided exploration (pi-reuse): an exploration step takes the
///   controller's action with probability `explore_prob`, falling linearly
///   to 0 at `explore_decay_steps`, else a random action.
/// * Jump-start (JSRL): the controller flies the first `h` steps of each
///   training episode. `h` starts at `jumpstart_steps` and falls by
///   `jumpstart_steps / jumpstart_stages` after each greedy validation
///   check scoring at least `jumpstart_threshold`; it never exceeds a
///   linear fall to 0 at `jumpstart_decay_steps`, so it vanishes anyway.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuideConfig {
    /// Demonstration episodes at the start (0: none).
    pub demo_episodes: u32,
    /// The episode file the demonstrations come from (lunarlab's format;
    /// empty: the controller flies them). A relative path is the working
    /// directory's.
    #[serde(skip_serializing_if = "String::is_empty")]
    pub demos: String,
    /// Share of each batch drawn from the demonstrations at the start.
    pub demo_ratio: f64,
    /// Env steps at which the share and the margin loss reach 0.
    pub demo_decay_steps: u64,
    /// The large-margin loss's margin (DQfD: 0.8).
    pub margin: f64,
    /// The large-margin loss's weight at the start (0: no margin loss).
    pub margin_weight: f64,
    /// Env steps at which the margin's weight reaches 0 (0: at
    /// `demo_decay_steps`, with the share). The margin applies to
    /// demonstration rows only, so it ends with the share at the latest.
    #[serde(skip_serializing_if = "crate::keys::is_zero")]
    pub margin_decay_steps: u64,
    /// Probability that an exploration step follows the controller, at the start.
    pub explore_prob: f64,
    /// Env steps at which that probability reaches 0.
    pub explore_decay_steps: u64,
    /// Steps the controller flies at the start of each episode, at first (0: off).
    pub jumpstart_steps: u32,
    /// Stages of the jump-start curriculum.
    pub jumpstart_stages: u32,
    /// Validation score that moves the curriculum one stage on.
    pub jumpstart_threshold: f64,
    /// Env steps by which the jump-start horizon has fallen to 0 whatever
    /// the checks say.
    pub jumpstart_decay_steps: u64,
    /// Updates on the demonstrations alone, with the large-margin loss,
    /// after the demonstration episodes and before the agent's first env
    /// step (DQfD's pretraining; 0: none). They count as updates, not env
    /// steps.
    #[serde(skip_serializing_if = "crate::keys::is_zero")]
    pub pretrain_updates: u64,
}

impl Default for GuideConfig {
    fn default() -> Self {
        GuideConfig {
            demo_episodes: 0,
            demos: String::new(),
            demo_ratio: 0.5,
            demo_decay_steps: 100_000,
            margin: 0.8,
            margin_weight: 1.0,
            margin_decay_steps: 0,
            explore_prob: 0.0,
            explore_decay_steps: 100_000,
            jumpstart_steps: 0,
            jumpstart_stages: 5,
            jumpstart_threshold: 100.0,
            jumpstart_decay_steps: 200_000,
            pretrain_updates: 0,
        }
    }
}

/// `start`, falling linearly to 0 at `over` env steps.
fn linear_to_zero(start: f64, env_steps: u64, over: u64) -> f64 {
    start * (1.0 - env_steps as f64 / over as f64).max(0.0)
}

impl GuideConfig {
    /// Whether the controller takes no part (the default).
    pub fn is_off(&self) -> bool {
        *self == GuideConfig::default()
    }

    /// The demonstrations' share of a batch after `env_steps` env steps.
    pub fn demo_ratio_at(&self, env_steps: u64) -> f64 {
        linear_to_zero(self.demo_ratio, env_steps, self.demo_decay_steps)
    }

    /// The large-margin loss's weight after `env_steps` env steps.
    pub fn margin_weight_at(&self, env_steps: u64) -> f64 {
        let over = match self.margin_decay_steps {
            0 => self.demo_decay_steps,
            own => own,
        };
        linear_to_zero(self.margin_weight, env_steps, over)
    }

    /// The large-margin loss after `env_steps` env steps.
    pub(crate) fn large_margin_at(&self, env_steps: u64) -> LargeMargin {
        LargeMargin {
            margin: self.margin as f32,
            weight: self.margin_weight_at(env_steps) as f32,
        }
    }

    /// The probability that exploration follows the controller.
    pub fn explore_prob_at(&self, env_steps: u64) -> f64 {
        linear_to_zero(self.explore_prob, env_steps, self.explore_decay_steps)
    }

    /// The jump-start horizon after `stage` passed checks and `env_steps`
    /// env steps.
    pub fn jumpstart_at(&self, stage: u32, env_steps: u64) -> u32 {
        let h0 = f64::from(self.jumpstart_steps);
        let left = f64::from(self.jumpstart_stages.saturating_sub(stage));
        let by_stage = h0 * left / f64::from(self.jumpstart_stages);
        let cap = linear_to_zero(h0, env_steps, self.jumpstart_decay_steps);
        by_stage.min(cap).floor() as u32
    }

    /// Steps the controller flies at the start of episode `episode`
    /// (0-based): every one, up to `max_steps`, of a demonstration episode;
    /// else the jump-start horizon.
    pub(crate) fn guided_steps(
        &self,
        episode: u64,
        stage: u32,
        env_steps: u64,
        max_steps: u32,
    ) -> u32 {
        if episode < u64::from(self.demo_episodes) {
            max_steps
        } else {
            self.jumpstart_at(stage, env_steps)
        }
    }

    /// The validation score that moves the jump-start curriculum on, if
    /// jump-start is on.
    pub(crate) fn jumpstart_target(&self) -> Option<f64> {
        (self.jumpstart_steps > 0).then_some(self.jumpstart_threshold)
    }

    /// The curriculum's stage after a greedy validation check scoring
    /// `score` at stage `stage`: one on if the score reaches the threshold
    /// and a stage is left.
    pub(crate) fn stage_after(&self, stage: u32, score: f64) -> u32 {
        let passed = self
            .jumpstart_target()
            .is_some_and(|threshold| score >= threshold);
        if passed && stage < self.jumpstart_stages {
            stage + 1
        } else {
            stage
        }
    }

    /// Checks the table: demonstrations, the large-margin loss, guided
    /// exploration and the jump-start curriculum, and a discrete
    /// environment (`continuous` false) for the controller to fly.
    pub(crate) fn validate(&self, continuous: bool) -> Result<(), DqnError> {
        check(
            self.demo_episodes <= 1000,
            "guide.demo_episodes",
            self.demo_episodes,
            "0 to 1000",
        )?;
        check(
            (0.0..=1.0).contains(&self.demo_ratio),
            "guide.demo_ratio",
            self.demo_ratio,
            "in [0, 1]",
        )?;
        for (key, steps) in [
            ("guide.demo_decay_steps", self.demo_decay_steps),
            ("guide.explore_decay_steps", self.explore_decay_steps),
            ("guide.jumpstart_decay_steps", self.jumpstart_decay_steps),
        ] {
            check(
                (1..=100_000_000).contains(&steps),
                key,
                steps,
                "1 to 100000000",
            )?;
        }
        check(
            (0.0..=10.0).contains(&self.margin),
            "guide.margin",
            self.margin,
            "in [0, 10] (DQfD uses 0.8)",
        )?;
        check(
            (0.0..=10.0).contains(&self.margin_weight),
            "guide.margin_weight",
            self.margin_weight,
            "in [0, 10]",
        )?;
        check(
            self.margin_decay_steps <= 100_000_000,
            "guide.margin_decay_steps",
            self.margin_decay_steps,
            "0 (the share's schedule) to 100000000",
        )?;
        check(
            (0.0..=1.0).contains(&self.explore_prob),
            "guide.explore_prob",
            self.explore_prob,
            "in [0, 1]",
        )?;
        self.validate_jumpstart()?;
        check(
            self.demos.is_empty() || self.demo_episodes > 0,
            "guide.demos",
            format!("{:?}", self.demos),
            "\"\" unless guide.demo_episodes >= 1 (how many of its episodes to take)",
        )?;
        check(
            self.pretrain_updates <= 10_000_000,
            "guide.pretrain_updates",
            self.pretrain_updates,
            "0 to 10000000",
        )?;
        check(
            self.pretrain_updates == 0 || self.demo_episodes > 0,
            "guide.pretrain_updates",
            self.pretrain_updates,
            "0 unless guide.demo_episodes >= 1 (pretraining needs demonstrations)",
        )?;
        check(
            self.is_off() || !continuous,
            "guide",
            "on",
            "off with env.continuous = true (the agents act discretely)",
        )
    }

    /// The jump-start keys: the horizon, the stages and the threshold.
    fn validate_jumpstart(&self) -> Result<(), DqnError> {
        check(
            self.jumpstart_steps <= 100_000,
            "guide.jumpstart_steps",
            self.jumpstart_steps,
            "0 to 100000 (an episode shorter than it is flown whole)",
        )?;
        check(
            (1..=100).contains(&self.jumpstart_stages),
            "guide.jumpstart_stages",
            self.jumpstart_stages,
            "1 to 100",
        )?;
        check(
            self.jumpstart_threshold.is_finite(),
            "guide.jumpstart_threshold",
            self.jumpstart_threshold,
            "a finite score",
        )
    }
}

/// Gymnasium's landing controller's discrete action.
pub(crate) fn controller(obs: &Observation) -> u8 {
    match heuristic_action(obs, false) {
        Action::Discrete(a) => a,
        Action::Continuous(_) => unreachable!("asked for a discrete action"),
    }
}
