//! [`VectorEnv`]: N Lunar Landers stepped as one batch, auto-reset the way
//! gymnasium's vector environments do, optionally on several threads.

use std::sync::Mutex;

use crate::spin_pool::SpinPool;
use crate::{Action, EnvError, LunarLander, LunarLanderConfig, Observation, Step};

/// When a finished sub-environment is reset, as in gymnasium's `AutoresetMode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AutoresetMode {
    /// Gymnasium's default (`NEXT_STEP`): the step after an episode ends
    /// ignores that copy's action, resets it and returns the reset
    /// observation with reward 0 and both flags false.
    #[default]
    NextStep,
    /// Gymnasium's `SAME_STEP`: the copy is reset within the step that ended
    /// it; `obs` is the new episode's first observation and the last
    /// observation of the old one is in [`VectorStep::final_obs`].
    SameStep,
}

/// The batch a [`VectorEnv::step`] returns: one [`Step`] per copy.
#[derive(Debug, Clone, Default)]
pub struct VectorStep {
    /// Each copy's step, in order.
    pub steps: Vec<Step>,
    /// In [`AutoresetMode::SameStep`], the final observation of each copy
    /// whose episode ended in this step (its `steps[i].obs` already belongs
    /// to the next episode); `None` otherwise.
    pub final_obs: Vec<Option<Observation>>,
}

/// One thread's share of a batch: its copies, their reset flags, actions
/// and output slots.
type Share<'a> = (
    ((&'a mut [LunarLander], &'a mut [bool]), &'a [Action]),
    (&'a mut [Step], &'a mut [Option<Observation>]),
);

/// N copies of one configuration, stepped together.
///
/// Seeding follows gymnasium: `reset(Some(seed))` seeds copy `i` with
/// `seed + i`; automatic resets continue each copy's own random stream.
pub struct VectorEnv {
    envs: Vec<LunarLander>,
    needs_reset: Vec<bool>,
    mode: AutoresetMode,
    pool: Option<SpinPool>,
    out: VectorStep,
}

impl VectorEnv {
    /// `num_envs` copies; `threads` > 1 steps them on that many threads (the
    /// caller and `threads - 1` workers that spin briefly between batches).
    pub fn new(
        config: LunarLanderConfig,
        num_envs: usize,
        mode: AutoresetMode,
        threads: usize,
    ) -> Result<VectorEnv, EnvError> {
        if num_envs == 0 {
            return Err(EnvError::Config {
                field: "num_envs",
                value: 0.0,
                allowed: "at least 1",
            });
        }
        let envs = (0..num_envs)
            .map(|_| LunarLander::new(config))
            .collect::<Result<Vec<_>, _>>()?;
        // The calling thread steps one share itself, so the pool needs one
        // thread fewer than `threads`.
        let pool = (threads > 1).then(|| SpinPool::new(threads - 1));
        Ok(VectorEnv {
            envs,
            needs_reset: vec![false; num_envs],
            mode,
            pool,
            out: VectorStep::default(),
        })
    }

    /// Number of copies.
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// The copies' shared configuration.
    pub fn config(&self) -> &LunarLanderConfig {
        self.envs[0].config()
    }

    /// Resets every copy (copy `i` with `seed + i`, as gymnasium seeds them)
    /// and returns their first observations.
    pub fn reset(&mut self, seed: Option<u64>) -> Vec<Observation> {
        self.needs_reset.iter_mut().for_each(|r| *r = false);
        self.envs
            .iter_mut()
            .enumerate()
            .map(|(i, env)| env.reset(seed.map(|s| s.wrapping_add(i as u64))))
            .collect()
    }

    /// Steps every copy with its action, auto-resetting finished copies.
    ///
    /// All actions are checked before any copy moves, so an error leaves the
    /// batch untouched.
    pub fn step(&mut self, actions: &[Action]) -> Result<&VectorStep, EnvError> {
        if actions.len() != self.envs.len() {
            return Err(EnvError::BatchSize {
                what: "actions",
                expected: self.envs.len(),
                got: actions.len(),
            });
        }
        for (env, &action) in self.envs.iter().zip(actions) {
            env.check_action(action)?;
            if !env.has_episode() {
                return Err(EnvError::StepBeforeReset);
            }
        }
        let n = self.envs.len();
        let mode = self.mode;
        self.out.steps.resize(n, blank_step());
        self.out.final_obs.resize(n, None);
        let Some(pool) = &self.pool else {
            step_slice(
                &mut self.envs,
                &mut self.needs_reset,
                actions,
                &mut self.out.steps,
                &mut self.out.final_obs,
                mode,
            );
            return Ok(&self.out);
        };
        // One contiguous chunk of copies per share; the calling thread steps
        // the first while the pool's workers take the others.
        let chunk = n.div_ceil(pool.shares());
        let shares: Vec<Mutex<Option<Share>>> = self
            .envs
            .chunks_mut(chunk)
            .zip(self.needs_reset.chunks_mut(chunk))
            .zip(actions.chunks(chunk))
            .zip(
                self.out
                    .steps
                    .chunks_mut(chunk)
                    .zip(self.out.final_obs.chunks_mut(chunk)),
            )
            .map(|share| Mutex::new(Some(share)))
            .collect();
        pool.run(&|index| {
            let share = shares.get(index).and_then(|s| s.lock().ok()?.take());
            if let Some((((envs, needs_reset), actions), (steps, final_obs))) = share {
                step_slice(envs, needs_reset, actions, steps, final_obs, mode);
            }
        });
        Ok(&self.out)
    }
}

/// Steps a run of copies in order, writing their results side by side.
fn step_slice(
    envs: &mut [LunarLander],
    needs_reset: &mut [bool],
    actions: &[Action],
    steps: &mut [Step],
    final_obs: &mut [Option<Observation>],
    mode: AutoresetMode,
) {
    let copies = envs.iter_mut().zip(needs_reset).zip(actions);
    for (((env, needs_reset), &action), (step, final_obs)) in
        copies.zip(steps.iter_mut().zip(final_obs))
    {
        (*step, *final_obs) = step_one(env, needs_reset, action, mode);
    }
}

/// Steps one copy, or resets it if its episode ended in the previous step;
/// returns its step and, in same-step mode, the final observation.
fn step_one(
    env: &mut LunarLander,
    needs_reset: &mut bool,
    action: Action,
    mode: AutoresetMode,
) -> (Step, Option<Observation>) {
    if *needs_reset {
        *needs_reset = false;
        let obs = env.reset(None);
        return (
            Step {
                obs,
                ..blank_step()
            },
            None,
        );
    }
    let mut step = env
        .step(action)
        .expect("actions were checked and the copy is live");
    let mut final_obs = None;
    if step.done() {
        match mode {
            AutoresetMode::NextStep => *needs_reset = true,
            AutoresetMode::SameStep => {
                final_obs = Some(step.obs);
                step.obs = env.reset(None);
            }
        }
    }
    (step, final_obs)
}

/// A step with no reward and no flags: what an auto-reset step reports.
fn blank_step() -> Step {
    Step {
        obs: [0.0; 8],
        reward: 0.0,
        terminated: false,
        truncated: false,
        termination: None,
        main_power: 0.0,
        side_power: 0.0,
    }
}
