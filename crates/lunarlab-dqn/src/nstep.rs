//! [`NStep`]: turns an episode's steps into n-step transitions.
//!
//! Step `t` becomes `(x_t, a_t, sum_{k<m} gamma^k r_{t+k}, x_{t+m},
//! terminated, m)` with `m = n`, or fewer at the episode's end: the last
//! `n - 1` steps are flushed with the rewards left. A terminal end stores
//! `terminated = true`, so the target adds nothing after it; a time-limit
//! truncation stores `false`, so the target bootstraps from the last state
//! with `gamma^m`, as the one-step target does.

use std::collections::VecDeque;

use lunarlab_env::Observation;

use crate::Transition;

/// The steps of the current episode not yet turned into transitions.
#[derive(Debug, Clone)]
pub struct NStep {
    n: usize,
    gamma: f64,
    pending: VecDeque<(Observation, u8, f64)>,
}

impl NStep {
    /// An accumulator of `n`-step returns discounted by `gamma`.
    pub fn new(n: u8, gamma: f64) -> NStep {
        NStep {
            n: usize::from(n.max(1)),
            gamma,
            pending: VecDeque::with_capacity(usize::from(n.max(1))),
        }
    }

    /// Records the step `obs --action--> next_obs` with `reward`, and
    /// appends the transitions it completes to `out`: one once `n` steps
    /// are pending, and every pending one when the episode is `done`
    /// (`terminated` or truncated).
    pub fn push(
        &mut self,
        (obs, action, reward): (Observation, u8, f64),
        next_obs: &Observation,
        terminated: bool,
        done: bool,
        out: &mut Vec<Transition>,
    ) {
        self.pending.push_back((obs, action, reward));
        if self.pending.len() == self.n {
            out.push(self.front(next_obs, terminated));
            self.pending.pop_front();
        }
        if done {
            while !self.pending.is_empty() {
                out.push(self.front(next_obs, terminated));
                self.pending.pop_front();
            }
        }
    }

    /// The oldest pending step's transition to `next_obs`: its rewards
    /// summed from the back, `r_t + gamma (r_{t+1} + gamma (...))`, in f64.
    fn front(&self, next_obs: &Observation, terminated: bool) -> Transition {
        let ret = self
            .pending
            .iter()
            .rev()
            .fold(0.0, |acc, &(_, _, r)| r + self.gamma * acc);
        let (obs, action, _) = self.pending[0];
        Transition {
            obs,
            action,
            reward: ret as f32,
            next_obs: *next_obs,
            terminated,
            steps: self.pending.len() as u8,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{td_targets, TargetRule};

    fn s(k: u8) -> Observation {
        [f32::from(k); 8]
    }

    /// Five steps with rewards 1, 2, 4, 8, 16 from states s0..s4 to s5,
    /// n = 3, gamma 0.5.
    fn episode(terminated: bool) -> Vec<Transition> {
        let mut acc = NStep::new(3, 0.5);
        let mut out = Vec::new();
        for k in 0..5u8 {
            let done = k == 4;
            let r = f64::from(1u32 << k);
            acc.push(
                (s(k), k % 4, r),
                &s(k + 1),
                done && terminated,
                done,
                &mut out,
            );
        }
        out
    }

    #[test]
    fn returns_by_hand_across_a_terminal_end() {
        let out = episode(true);
        let got: Vec<(f32, f32, bool, u8)> = out
            .iter()
            .map(|t| (t.obs[0], t.reward, t.terminated, t.steps))
            .collect();
        // s0: 1 + 0.5*2 + 0.25*4 = 3, to s3; s1: 2 + 2 + 2 = 6, to s4;
        // s2: 4 + 4 + 4 = 12, to s5 (terminal); then the tail: s3: 8 + 8 =
        // 16 in 2 steps, s4: 16 in 1, both terminal.
        assert_eq!(
            got,
            vec![
                (0.0, 3.0, false, 3),
                (1.0, 6.0, false, 3),
                (2.0, 12.0, true, 3),
                (3.0, 16.0, true, 2),
                (4.0, 16.0, true, 1),
            ]
        );
        assert_eq!(out[0].next_obs, s(3));
        assert!(out[2..].iter().all(|t| t.next_obs == s(5)));
    }

    #[test]
    fn a_truncated_end_bootstraps_with_gamma_to_the_steps_left() {
        let out = episode(false);
        assert!(out.iter().all(|t| !t.terminated));
        // Targets with V(next) = 10 for every row: r + 0.5^m * 10.
        let rewards: Vec<f32> = out.iter().map(|t| t.reward).collect();
        let discounts: Vec<f32> = out
            .iter()
            .map(|t| 0.5f32.powi(i32::from(t.steps)))
            .collect();
        let q = vec![10.0; 4 * out.len()];
        let mut y = vec![0.0; out.len()];
        let open = vec![0.0; out.len()];
        td_targets(TargetRule::Dqn, &discounts, &rewards, &open, &q, &q, &mut y);
        assert_eq!(y, vec![4.25, 7.25, 13.25, 18.5, 21.0]);
        // Terminated instead: the tail adds nothing after the end.
        let ends = vec![0.0, 0.0, 1.0, 1.0, 1.0];
        td_targets(TargetRule::Dqn, &discounts, &rewards, &ends, &q, &q, &mut y);
        assert_eq!(y, vec![4.25, 7.25, 12.0, 16.0, 16.0]);
    }

    #[test]
    fn one_step_is_the_plain_transition() {
        let mut acc = NStep::new(1, 0.99);
        let mut out = Vec::new();
        acc.push((s(0), 2, -1.2345678), &s(1), false, false, &mut out);
        assert_eq!(out.len(), 1);
        assert_eq!(out[0].reward, -1.2345678f64 as f32);
        assert_eq!((out[0].steps, out[0].next_obs), (1, s(1)));
    }
}
