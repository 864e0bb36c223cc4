//! [`VectorEnv`]: N Lunar Landers stepped as one batch, auto-reset the way
//! gymnasium's vector environments do, optionally on several threads.
//!
//! Results are written as a struct of arrays ([`BatchMut`]): one slice per
//! field with a slot per copy, which is the layout of gymnasium's batched
//! numpy arrays, so a caller can hand in those arrays' memory and the copies
//! write their results straight into it.

use std::sync::Mutex;

use crate::{Action, ConfigError, EnvError, LunarLander, LunarLanderConfig, Observation};
use lunarlab_pool::SpinPool;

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
    /// observation of the old one is in the batch's `final_obs`.
    SameStep,
    /// Gymnasium's `DISABLED`: nothing is reset automatically; the caller
    /// resets finished copies with [`VectorEnv::reset_into`] and a mask, and
    /// stepping a finished copy is an error.
    Disabled,
}

/// Where one batch's results go: a slot per copy in every slice.
#[derive(Debug)]
pub struct BatchMut<'a> {
    /// Each copy's observation.
    pub obs: &'a mut [Observation],
    /// Each copy's reward.
    pub rewards: &'a mut [f64],
    /// Each copy's `terminated` flag.
    pub terminated: &'a mut [bool],
    /// Each copy's `truncated` flag.
    pub truncated: &'a mut [bool],
    /// In [`AutoresetMode::SameStep`], whether the copy's episode ended in
    /// this step (and was reset); always false in the other modes.
    pub ended: &'a mut [bool],
    /// The last observation of each copy whose `ended` is set; the slots of
    /// the others are left as they were.
    pub final_obs: &'a mut [Observation],
}

impl<'a> BatchMut<'a> {
    fn len(&self) -> usize {
        self.obs.len()
    }

    fn check_len(&self, expected: usize) -> Result<(), EnvError> {
        let lengths = [
            self.obs.len(),
            self.rewards.len(),
            self.terminated.len(),
            self.truncated.len(),
            self.ended.len(),
            self.final_obs.len(),
        ];
        match lengths.into_iter().find(|&n| n != expected) {
            Some(got) => Err(EnvError::BatchSize {
                what: "output slots",
                expected,
                got,
            }),
            None => Ok(()),
        }
    }

    /// Consecutive runs of `size` slots (the last may be shorter).
    fn into_chunks(self, size: usize) -> Vec<BatchMut<'a>> {
        let mut chunks = Vec::new();
        let mut rest = self;
        while rest.len() > size {
            let (head, tail) = rest.split_at(size);
            chunks.push(head);
            rest = tail;
        }
        chunks.push(rest);
        chunks
    }

    fn split_at(self, mid: usize) -> (BatchMut<'a>, BatchMut<'a>) {
        let (obs, obs_rest) = self.obs.split_at_mut(mid);
        let (rewards, rewards_rest) = self.rewards.split_at_mut(mid);
        let (terminated, terminated_rest) = self.terminated.split_at_mut(mid);
        let (truncated, truncated_rest) = self.truncated.split_at_mut(mid);
        let (ended, ended_rest) = self.ended.split_at_mut(mid);
        let (final_obs, final_obs_rest) = self.final_obs.split_at_mut(mid);
        (
            BatchMut {
                obs,
                rewards,
                terminated,
                truncated,
                ended,
                final_obs,
            },
            BatchMut {
                obs: obs_rest,
                rewards: rewards_rest,
                terminated: terminated_rest,
                truncated: truncated_rest,
                ended: ended_rest,
                final_obs: final_obs_rest,
            },
        )
    }
}

/// The results of one [`VectorEnv::step`], owned: the same fields as
/// [`BatchMut`], as vectors.
#[derive(Debug, Clone, Default)]
pub struct VectorStep {
    /// Each copy's observation.
    pub obs: Vec<Observation>,
    /// Each copy's reward.
    pub rewards: Vec<f64>,
    /// Each copy's `terminated` flag.
    pub terminated: Vec<bool>,
    /// Each copy's `truncated` flag.
    pub truncated: Vec<bool>,
    /// Whether the copy's episode ended and was reset in this step
    /// ([`AutoresetMode::SameStep`] only).
    pub ended: Vec<bool>,
    /// Final observations, meaningful where `ended` is set.
    pub final_obs: Vec<Observation>,
}

impl VectorStep {
    /// Copy `i`'s final observation if its episode ended in this step in
    /// [`AutoresetMode::SameStep`] (its `obs[i]` is then the next episode's).
    pub fn final_obs(&self, i: usize) -> Option<Observation> {
        self.ended[i].then_some(self.final_obs[i])
    }

    fn resize(&mut self, n: usize) {
        self.obs.resize(n, [0.0; 8]);
        self.rewards.resize(n, 0.0);
        self.terminated.resize(n, false);
        self.truncated.resize(n, false);
        self.ended.resize(n, false);
        self.final_obs.resize(n, [0.0; 8]);
    }

    fn as_batch(&mut self) -> BatchMut<'_> {
        BatchMut {
            obs: &mut self.obs,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            ended: &mut self.ended,
            final_obs: &mut self.final_obs,
        }
    }
}

/// One copy and what the vector env remembers about it.
struct Copy {
    env: LunarLander,
    /// Its episode ended in the last step ([`AutoresetMode::NextStep`]
    /// resets it on the next one).
    needs_reset: bool,
    /// Its latest observation, which a partial reset reports for the copies
    /// it leaves alone (as gymnasium's vector envs do).
    last_obs: Observation,
}

/// N copies of one configuration, stepped together.
///
/// Seeding follows gymnasium: `reset(Some(seed))` seeds copy `i` with
/// `seed + i`; automatic resets continue each copy's own random stream.
pub struct VectorEnv {
    copies: Vec<Copy>,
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
        let envs = (0..num_envs)
            .map(|_| LunarLander::new(config))
            .collect::<Result<Vec<_>, _>>()?;
        VectorEnv::from_envs(envs, mode, threads)
    }

    /// A vector env of environments built by the caller (for example with
    /// [`LunarLander::new_as_gymnasium`]). They must share one configuration.
    pub fn from_envs(
        envs: Vec<LunarLander>,
        mode: AutoresetMode,
        threads: usize,
    ) -> Result<VectorEnv, EnvError> {
        let Some(first) = envs.first() else {
            return Err(EnvError::Config(ConfigError::new(
                "num_envs",
                0,
                "at least 1",
            )));
        };
        if envs.iter().any(|env| env.config() != first.config()) {
            return Err(EnvError::MixedConfigs);
        }
        let copies = envs
            .into_iter()
            .map(|env| Copy {
                env,
                needs_reset: false,
                last_obs: [0.0; 8],
            })
            .collect();
        // The calling thread steps one share itself, so the pool needs one
        // thread fewer than `threads`.
        let pool = (threads > 1).then(|| SpinPool::new("lunarlab-vec", threads - 1));
        Ok(VectorEnv {
            copies,
            mode,
            pool,
            out: VectorStep::default(),
        })
    }

    /// Number of copies.
    pub fn num_envs(&self) -> usize {
        self.copies.len()
    }

    /// The copies' shared configuration.
    pub fn config(&self) -> &LunarLanderConfig {
        self.copies[0].env.config()
    }

    /// The auto-reset mode.
    pub fn mode(&self) -> AutoresetMode {
        self.mode
    }

    /// Threads a batch is stepped on (the caller included).
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |pool| pool.shares())
    }

    /// The copies themselves, e.g. to draw one.
    pub fn envs(&self) -> impl Iterator<Item = &LunarLander> {
        self.copies.iter().map(|copy| &copy.env)
    }

    /// Resets every copy (copy `i` with `seed + i`, as gymnasium seeds them)
    /// and returns their first observations.
    pub fn reset(&mut self, seed: Option<u64>) -> Vec<Observation> {
        let seeds: Vec<Option<u64>> = (0..self.num_envs())
            .map(|i| seed.map(|s| s.wrapping_add(i as u64)))
            .collect();
        let mut obs = vec![[0.0; 8]; self.num_envs()];
        self.reset_into(&seeds, None, &mut obs)
            .expect("one seed and one slot per copy");
        obs
    }

    /// Resets the copies `mask` selects (all of them when `None`), copy `i`
    /// with `seeds[i]` (`None` continues its stream), and writes every
    /// copy's current observation into `obs`: the new one for a reset copy,
    /// the latest one for the others.
    pub fn reset_into(
        &mut self,
        seeds: &[Option<u64>],
        mask: Option<&[bool]>,
        obs: &mut [Observation],
    ) -> Result<(), EnvError> {
        let n = self.num_envs();
        for (what, got) in [
            ("seeds", seeds.len()),
            ("mask entries", mask.map_or(n, <[bool]>::len)),
            ("observation slots", obs.len()),
        ] {
            if got != n {
                return Err(EnvError::BatchSize {
                    what,
                    expected: n,
                    got,
                });
            }
        }
        let chunk = self.chunk_size();
        let shares: Vec<_> = self
            .copies
            .chunks_mut(chunk)
            .zip(seeds.chunks(chunk))
            .zip(obs.chunks_mut(chunk))
            .enumerate()
            .map(|(k, share)| (k * chunk, share))
            .collect();
        run_shares(
            self.pool.as_ref(),
            shares,
            |(start, ((copies, seeds), obs))| {
                for (i, ((copy, seed), obs)) in copies.iter_mut().zip(seeds).zip(obs).enumerate() {
                    if mask.is_none_or(|mask| mask[start + i]) {
                        copy.needs_reset = false;
                        copy.last_obs = copy.env.reset(*seed);
                    }
                    *obs = copy.last_obs;
                }
            },
        );
        Ok(())
    }

    /// Steps every copy with its action, auto-resetting finished copies,
    /// and returns the batch.
    ///
    /// All actions are checked before any copy moves, so an error leaves the
    /// batch untouched.
    pub fn step(&mut self, actions: &[Action]) -> Result<&VectorStep, EnvError> {
        let mut out = std::mem::take(&mut self.out);
        out.resize(self.num_envs());
        let result = self.step_into(actions, out.as_batch());
        self.out = out;
        result.map(|()| &self.out)
    }

    /// [`VectorEnv::step`], writing the results into `out` (for example the
    /// memory of the caller's numpy arrays) instead of the env's own buffer.
    pub fn step_into(&mut self, actions: &[Action], out: BatchMut<'_>) -> Result<(), EnvError> {
        let n = self.num_envs();
        if actions.len() != n {
            return Err(EnvError::BatchSize {
                what: "actions",
                expected: n,
                got: actions.len(),
            });
        }
        out.check_len(n)?;
        for (index, (copy, &action)) in self.copies.iter().zip(actions).enumerate() {
            copy.env.check_action(action)?;
            if !copy.env.has_episode() {
                return Err(EnvError::StepBeforeReset);
            }
            if self.mode == AutoresetMode::Disabled && copy.env.episode_over() {
                return Err(EnvError::CopyEpisodeOver { index });
            }
        }
        let mode = self.mode;
        let chunk = self.chunk_size();
        let shares: Vec<_> = self
            .copies
            .chunks_mut(chunk)
            .zip(actions.chunks(chunk))
            .zip(out.into_chunks(chunk))
            .collect();
        run_shares(
            self.pool.as_ref(),
            shares,
            |((copies, actions), mut out)| {
                for (i, (copy, &action)) in copies.iter_mut().zip(actions).enumerate() {
                    step_one(copy, action, mode, &mut out, i);
                }
            },
        );
        Ok(())
    }

    /// Copies per share: one contiguous run per thread.
    fn chunk_size(&self) -> usize {
        self.num_envs().div_ceil(self.threads())
    }
}

/// Runs `work` on every share, on the pool's threads if there is a pool
/// (the calling thread takes the first share).
fn run_shares<T: Send>(pool: Option<&SpinPool>, shares: Vec<T>, work: impl Fn(T) + Sync) {
    let Some(pool) = pool else {
        shares.into_iter().for_each(work);
        return;
    };
    let shares: Vec<Mutex<Option<T>>> = shares.into_iter().map(|s| Mutex::new(Some(s))).collect();
    pool.run(&|index| {
        if let Some(share) = shares.get(index).and_then(|s| s.lock().ok()?.take()) {
            work(share);
        }
    });
}

/// Steps one copy, or resets it if its episode ended in the previous step
/// (next-step mode), and writes its results into slot `i` of `out`.
fn step_one(
    copy: &mut Copy,
    action: Action,
    mode: AutoresetMode,
    out: &mut BatchMut<'_>,
    i: usize,
) {
    out.ended[i] = false;
    if copy.needs_reset {
        copy.needs_reset = false;
        copy.last_obs = copy.env.reset(None);
        out.obs[i] = copy.last_obs;
        (out.rewards[i], out.terminated[i], out.truncated[i]) = (0.0, false, false);
        return;
    }
    let step = copy
        .env
        .step(action)
        .expect("actions were checked and the copy is live");
    (out.rewards[i], out.terminated[i], out.truncated[i]) =
        (step.reward, step.terminated, step.truncated);
    copy.last_obs = step.obs;
    if step.done() {
        match mode {
            AutoresetMode::NextStep => copy.needs_reset = true,
            AutoresetMode::SameStep => {
                out.ended[i] = true;
                out.final_obs[i] = step.obs;
                copy.last_obs = copy.env.reset(None);
            }
            AutoresetMode::Disabled => {}
        }
    }
    out.obs[i] = copy.last_obs;
}
