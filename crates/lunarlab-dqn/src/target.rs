//! The three target rules of the paper's Algorithms 1-3 (and the standard
//! reading of Double DQN). They are the only difference between the agents.
//!
//! Every rule multiplies the bootstrap term by `(1 - terminated)`: a
//! time-limit truncation is *not* a terminal state, so its target still
//! bootstraps from `x'`. The paper's base code (ranjitation/DQN-for-LunarLander,
//! written for gym's `done`) used `done`, which is also true at the time limit,
//! and so treated a truncated episode as if the lander had stopped there.

use serde::{Deserialize, Serialize};

/// How the TD target `y = r + gamma * (1 - terminated) * V(x')` values `x'`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TargetRule {
    /// DQN (Algorithm 1): `V = max_a' Q(x', a'; theta')`.
    #[default]
    Dqn,
    /// Double DQN as van Hasselt et al. (2016) define it: select with the
    /// online network, evaluate with the target network:
    /// `V = Q(x', argmax_a' Q(x', a'; theta); theta')`.
    DoubleDqn,
    /// Double DQN as the paper's Algorithm 2 writes it: select with the
    /// target network, evaluate with the online network:
    /// `V = Q(x', argmax_a' Q(x', a'; theta'); theta)`. (The paper writes
    /// `Q(x_t, a*; theta)`; we read `x_t` as the evident typo for `x_{t+1}`.)
    DoubleDqnPaper,
    /// Clipped Double Q (Algorithm 3):
    /// `V = min over w in {theta', theta} of max_a' Q(x', a'; w)`.
    /// Named `clipped-dqn`, as `--algo` names it (`clipped-double-q` is
    /// accepted too).
    #[serde(rename = "clipped-dqn", alias = "clipped-double-q")]
    ClippedDoubleQ,
}

impl TargetRule {
    /// Whether the rule needs the online network's values at `x'`.
    pub fn needs_online_next(self) -> bool {
        self != TargetRule::Dqn
    }

    /// The name used in configurations (`algorithm = ...`), tables and
    /// file names.
    pub fn name(self) -> &'static str {
        match self {
            TargetRule::Dqn => "dqn",
            TargetRule::DoubleDqn => "double-dqn",
            TargetRule::DoubleDqnPaper => "double-dqn-paper",
            TargetRule::ClippedDoubleQ => "clipped-dqn",
        }
    }

    /// `V(x')` for one row, from the target net's and (when the rule needs
    /// it) the online net's action values at `x'`.
    pub fn next_value(self, q_target: &[f32], q_online: &[f32]) -> f32 {
        match self {
            TargetRule::Dqn => max(q_target),
            TargetRule::DoubleDqn => q_target[argmax(q_online)],
            TargetRule::DoubleDqnPaper => q_online[argmax(q_target)],
            TargetRule::ClippedDoubleQ => max(q_target).min(max(q_online)),
        }
    }
}

/// TD targets for a batch:
/// `out[i] = rewards[i] + discounts[i] * (1 - terminated[i]) * V(x'_i)`,
/// where `discounts[i]` is `gamma` for a one-step row and `gamma^n` for an
/// n-step one. `q_next_target` and `q_next_online` are `batch x actions`
/// row-major; `q_next_online` is ignored by [`TargetRule::Dqn`].
pub fn td_targets(
    rule: TargetRule,
    discounts: &[f32],
    rewards: &[f32],
    terminated: &[f32],
    q_next_target: &[f32],
    q_next_online: &[f32],
    out: &mut [f32],
) {
    let n = rewards.len();
    assert!(n > 0 && terminated.len() == n && discounts.len() == n && out.len() == n);
    let actions = q_next_target.len() / n;
    assert_eq!(q_next_target.len(), n * actions);
    if rule.needs_online_next() {
        assert_eq!(q_next_online.len(), n * actions);
    }
    for i in 0..n {
        let qt = &q_next_target[i * actions..(i + 1) * actions];
        let qo = if rule.needs_online_next() {
            &q_next_online[i * actions..(i + 1) * actions]
        } else {
            qt
        };
        out[i] = rewards[i] + discounts[i] * (1.0 - terminated[i]) * rule.next_value(qt, qo);
    }
}

/// Index of the largest value; the first one on ties (as `torch.argmax`).
pub fn argmax(values: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate().skip(1) {
        if v > values[best] {
            best = i;
        }
    }
    best
}

fn max(values: &[f32]) -> f32 {
    values[argmax(values)]
}

#[cfg(test)]
mod tests {
    use super::*;

    // Two transitions, three actions, gamma 0.5; the second is terminal.
    const R: [f32; 2] = [1.0, -2.0];
    const TERM: [f32; 2] = [0.0, 1.0];
    const QT: [f32; 6] = [4.0, 10.0, 6.0, 3.0, 1.0, 2.0];
    const QO: [f32; 6] = [8.0, 2.0, 9.0, 5.0, 7.0, 0.0];

    fn targets(rule: TargetRule, term: [f32; 2]) -> [f32; 2] {
        let mut out = [0.0; 2];
        td_targets(rule, &[0.5, 0.5], &R, &term, &QT, &QO, &mut out);
        out
    }

    #[test]
    fn dqn_uses_the_target_max() {
        // 1 + 0.5 * max(4, 10, 6) = 6; terminal: just the reward.
        assert_eq!(targets(TargetRule::Dqn, TERM), [6.0, -2.0]);
    }

    #[test]
    fn double_dqn_selects_online_evaluates_target() {
        // argmax online row 0 = action 2 -> target value 6: 1 + 3 = 4.
        assert_eq!(targets(TargetRule::DoubleDqn, TERM), [4.0, -2.0]);
    }

    #[test]
    fn paper_double_dqn_selects_target_evaluates_online() {
        // argmax target row 0 = action 1 -> online value 2: 1 + 1 = 2.
        assert_eq!(targets(TargetRule::DoubleDqnPaper, TERM), [2.0, -2.0]);
    }

    #[test]
    fn clipped_takes_the_smaller_max() {
        // min(max target 10, max online 9) = 9: 1 + 4.5 = 5.5.
        assert_eq!(targets(TargetRule::ClippedDoubleQ, TERM), [5.5, -2.0]);
    }

    #[test]
    fn truncated_transitions_still_bootstrap() {
        // Row 1 truncated (not terminated): -2 + 0.5 * V(x').
        let open = [0.0, 0.0];
        assert_eq!(targets(TargetRule::Dqn, open), [6.0, -2.0 + 0.5 * 3.0]);
        assert_eq!(targets(TargetRule::DoubleDqn, open)[1], -2.0 + 0.5 * 1.0);
        assert_eq!(
            targets(TargetRule::DoubleDqnPaper, open)[1],
            -2.0 + 0.5 * 5.0
        );
        assert_eq!(
            targets(TargetRule::ClippedDoubleQ, open)[1],
            -2.0 + 0.5 * 3.0
        );
    }

    #[test]
    fn argmax_takes_the_first_of_ties() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 0.0]), 1);
    }
}
