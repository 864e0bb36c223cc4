//! The training loop: one function, [`TabularLearner::train_episode`], that plays
//! an episode and applies the configured algorithm's updates exactly as the
//! paper's pseudo-code orders them.
//!
//! # Readings of the pseudo-code
//!
//! * **Terminal states.** The pseudo-code observes `o_t` (done) with every
//!   step and the paper's target equation multiplies the bootstrap by
//!   `1 - o_t`; Q-learning and SARSA here bootstrap from `x_{t+1}` only when
//!   the step did not *terminate*. A time-limit truncation is not terminal
//!   (gymnasium's distinction), so it still bootstraps.
//! * **SARSA's delayed update.** At step `t` the paper updates
//!   `(x_{t-1}, a_{t-1})` towards `r_{t-1} + gamma * Q(x_t, a_t)` after
//!   sampling `a_t`; that is what happens here. Its `S` is initialised once,
//!   before all episodes, so read literally the last transition of an
//!   episode would bootstrap from the first state of the next one and the
//!   last transition of training would never be updated; here `S` is flushed
//!   at the end of each episode instead, towards `r` if the episode
//!   terminated and `r + gamma * Q(x_T, a_T)` (with `a_T` drawn from the
//!   policy) if it was truncated.
//! * **Monte Carlo.** Returns `L <- gamma * L + r_t` are accumulated from the
//!   last step backwards. First-visit updates, during that backward pass,
//!   only the step that is the earliest occurrence of its state-action;
//!   every-visit collects the returns of every occurrence, then updates each
//!   state-action once towards their average, in the order in which the
//!   backward pass first met them (a Python dict's order). "The same
//!   state-action" means the same tiles in every tiling and the same action
//!   ([`crate::VisitKey`]), i.e. exactly the pairs that share table entries.
//! * **Shaping.** Every algorithm uses `shaping.shape(r_t, ...)` in place of
//!   `r_t` when it computes a target or a return, with the heuristic's weight
//!   for the current episode; the log's `score` is the environment's own
//!   return, unshaped.
//! * **Seeds.** Training episode seeds come from `lunarlab_episode::EpisodeSeeds`,
//!   the rule every trainer shares (numpy `integers(0, 2^32)` from the run
//!   seed's second child stream; exploration draws from the first), so they
//!   never meet the evaluation seeds (`2^40 + i`), and a checkpoint (which
//!   stores both streams) resumes on exactly the episode that would have
//!   come next.

use ahash::AHashMap;
use lunarlab_env::seeds::MAX_RUN_SEED;
use lunarlab_env::{Action, Env, Observation, ACTIONS};
use lunarlab_episode::{EpisodeLog, EpisodeSeeds, EpisodeStart, EpisodeTracker};
use lunarlab_rng::Generator;
use lunarlab_shaping::Shaping;

use crate::config::Algorithm;
use crate::policy::{epsilon_greedy, AgentPolicy};
use crate::table::Coder;
use crate::{Checkpoint, QFunction, TabularConfig, TabularError, VisitKey};

/// A training run in progress: configuration, environment, table, streams.
pub struct TabularLearner<E> {
    config: TabularConfig,
    shaping: Shaping,
    env: E,
    q: Coder,
    run_seed: u64,
    episodes_completed: u64,
    env_steps: u64,
    exploration_rng: Generator,
    seed_rng: EpisodeSeeds,
}

impl<E: Env> TabularLearner<E> {
    /// A fresh run: zero table, exploration and episode seeds from
    /// `run_seed` (below `MAX_RUN_SEED`).
    pub fn new(
        config: TabularConfig,
        run_seed: u64,
        env: E,
    ) -> Result<TabularLearner<E>, TabularError> {
        config.validate()?;
        if run_seed >= MAX_RUN_SEED {
            return Err(TabularError::RunSeed(run_seed));
        }
        let shaping = Shaping::new(config.heuristic).expect("validated with the config");
        let (exploration_rng, seed_rng) = EpisodeSeeds::for_run(run_seed);
        Ok(TabularLearner {
            q: Coder::new(&config.coder)?,
            config,
            shaping,
            env,
            run_seed,
            episodes_completed: 0,
            env_steps: 0,
            exploration_rng,
            seed_rng,
        })
    }

    /// Continues the run saved in `checkpoint`, in `env`.
    pub fn resume(checkpoint: Checkpoint, env: E) -> Result<TabularLearner<E>, TabularError> {
        checkpoint.config.validate()?;
        Ok(TabularLearner {
            shaping: Shaping::new(checkpoint.config.heuristic).expect("validated with the config"),
            config: checkpoint.config,
            env,
            q: checkpoint.q,
            run_seed: checkpoint.run_seed,
            episodes_completed: checkpoint.episodes_completed,
            env_steps: checkpoint.env_steps,
            exploration_rng: Generator::from_state(checkpoint.exploration_rng),
            seed_rng: EpisodeSeeds::from_state(checkpoint.seed_rng),
        })
    }

    /// Everything needed to continue this run later, bit for bit.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            config: self.config.clone(),
            run_seed: self.run_seed,
            episodes_completed: self.episodes_completed,
            env_steps: self.env_steps,
            exploration_rng: self.exploration_rng.state(),
            seed_rng: self.seed_rng.state(),
            q: self.q.clone(),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &TabularConfig {
        &self.config
    }

    /// The learned action values.
    pub fn q(&self) -> &Coder {
        &self.q
    }

    /// Replaces the table (to act with one saved earlier, e.g. the
    /// best-validated one).
    pub fn replace_q(&mut self, q: Coder) {
        self.q = q;
    }

    /// The environment.
    pub fn env(&self) -> &E {
        &self.env
    }

    /// The run seed.
    pub fn run_seed(&self) -> u64 {
        self.run_seed
    }

    /// Training episodes completed so far.
    pub fn episodes_done(&self) -> u64 {
        self.episodes_completed
    }

    /// Environment steps taken so far.
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// Plays one training episode and learns from it.
    #[allow(
        clippy::too_many_lines,
        reason = "one episode of each of the paper's four update rules, read in the order they act"
    )]
    pub fn train_episode(&mut self) -> Result<EpisodeLog, TabularError> {
        let episode = self.episodes_completed;
        let algorithm = self.config.algorithm;
        let gamma = self.config.gamma;
        let tie_break = self.config.tie_break;
        let alpha = self.config.learning_rate.at(episode);
        let epsilon = self.config.exploration.at(episode);
        let weight = self.shaping.weight_at(episode);
        let seed = self.seed_rng.next_seed();

        let mut tracker = EpisodeTracker::new();
        let mut ties = 0u32;
        let mut shaped_return = 0.0;
        let mut pending: Option<(Observation, usize, f64)> = None;
        let mut trajectory: Vec<(Observation, usize, f64)> = Vec::new();

        // Sample a_t from pi^eps(x_t); `values` is Q(x_t, .) at that moment.
        let mut obs = self.env.reset(Some(seed));
        let mut values = self.q.values(&obs);
        let (mut action, tied) =
            epsilon_greedy(&values, epsilon, tie_break, &mut self.exploration_rng);
        ties += u32::from(tied);
        let step = loop {
            // Execute a_t, observe x_{t+1}, r_t, o_t; shape r_t.
            let step = self.env.step(Action::Discrete(action as u8))?;
            tracker.record(&step);
            let reward =
                self.shaping
                    .shape(step.reward, &obs, &step.obs, step.terminated, gamma, weight);
            shaped_return += reward;
            match algorithm {
                // dQ = alpha * (r_t + gamma * max_u Q(x_{t+1}, u) - Q(x_t, a_t)).
                Algorithm::QLearning => {
                    let next_best = if step.terminated {
                        0.0
                    } else {
                        max(&self.q.values(&step.obs))
                    };
                    let target = reward + gamma * next_best;
                    self.q
                        .update(&obs, action, alpha * (target - values[action]));
                }
                // One step late: dQ(x_{t-1}, a_{t-1}) = alpha * (r_{t-1}
                // + gamma * Q(x_t, a_t) - Q(x_{t-1}, a_{t-1})); S <- (x_t, a_t, r_t).
                Algorithm::Sarsa => {
                    if let Some((prev_obs, prev_action, prev_reward)) = pending {
                        let target = prev_reward + gamma * values[action];
                        move_towards(&mut self.q, &prev_obs, prev_action, target, alpha);
                    }
                    pending = Some((obs, action, reward));
                }
                // S <- S + (x_t, a_t, r_t); learning waits for the episode's end.
                Algorithm::McFirstVisit | Algorithm::McEveryVisit => {
                    trajectory.push((obs, action, reward));
                }
            }
            if step.done() {
                break step;
            }
            // Sample a_{t+1} from the updated Q.
            obs = step.obs;
            values = self.q.values(&obs);
            let (next_action, tied) =
                epsilon_greedy(&values, epsilon, tie_break, &mut self.exploration_rng);
            action = next_action;
            ties += u32::from(tied);
        };

        // End of the episode: SARSA's last pending transition, Monte Carlo's
        // backward pass.
        match algorithm {
            Algorithm::QLearning => {}
            Algorithm::Sarsa => {
                if let Some((prev_obs, prev_action, prev_reward)) = pending {
                    let bootstrap = if step.terminated {
                        0.0
                    } else {
                        let final_values = self.q.values(&step.obs);
                        let (final_action, _) = epsilon_greedy(
                            &final_values,
                            epsilon,
                            tie_break,
                            &mut self.exploration_rng,
                        );
                        final_values[final_action]
                    };
                    let target = prev_reward + gamma * bootstrap;
                    move_towards(&mut self.q, &prev_obs, prev_action, target, alpha);
                }
            }
            Algorithm::McFirstVisit => first_visit_update(&mut self.q, &trajectory, gamma, alpha),
            Algorithm::McEveryVisit => every_visit_update(&mut self.q, &trajectory, gamma, alpha),
        }

        self.episodes_completed += 1;
        let summary = tracker.finish();
        self.env_steps += u64::from(summary.length);
        let start = EpisodeStart {
            episode,
            seed,
            epsilon,
            heuristic_weight: weight,
            learning_rate: alpha,
        };
        Ok(EpisodeLog {
            greedy_ties: Some(ties),
            tiles: Some(self.q.tiles_stored() as u64),
            ..EpisodeLog::new(start, &summary, shaped_return, self.env_steps)
        })
    }

    /// The trained agent as an evaluation policy acting with `epsilon`,
    /// its exploration drawn from a stream seeded with `seed`.
    pub fn policy(&self, epsilon: f64, seed: u64) -> AgentPolicy<'_, Coder> {
        AgentPolicy::new(&self.q, epsilon, self.config.tie_break, seed)
    }
}

/// The paper's `dQ = alpha * (target - GetFromTile(x, u))` followed by
/// `UpdateTile(dQ)`.
fn move_towards<Q: QFunction + ?Sized>(
    q: &mut Q,
    obs: &Observation,
    action: usize,
    target: f64,
    alpha: f64,
) {
    let delta = alpha * (target - q.value(obs, action));
    q.update(obs, action, delta);
}

/// The largest of four values.
fn max(values: &[f64; ACTIONS]) -> f64 {
    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// The paper's "Monte Carlo - First Visit" update of one episode's
/// `(x_t, a_t, r_t)` (rewards already shaped): backwards from the last step,
/// `L <- gamma * L + r_t`, and where step `t` is the first occurrence of its
/// state-action, `Q(x_t, a_t) += alpha * (L - Q(x_t, a_t))`.
pub fn first_visit_update<Q: QFunction + ?Sized>(
    q: &mut Q,
    trajectory: &[(Observation, usize, f64)],
    gamma: f64,
    alpha: f64,
) {
    let keys: Vec<VisitKey> = trajectory
        .iter()
        .map(|(obs, action, _)| q.visit_key(obs, *action))
        .collect();
    let mut first: AHashMap<&VisitKey, usize> = AHashMap::with_capacity(keys.len());
    for (t, key) in keys.iter().enumerate() {
        first.entry(key).or_insert(t);
    }
    let mut ret = 0.0;
    for (t, (obs, action, reward)) in trajectory.iter().enumerate().rev() {
        ret = gamma * ret + reward;
        if first[&keys[t]] == t {
            move_towards(q, obs, *action, ret, alpha);
        }
    }
}

/// The paper's "Monte Carlo - Every Visit" update: backwards from the last
/// step, `L <- gamma * L + r_t` is added to the list of returns of
/// `(x_t, a_t)`; then each state-action, in the order first met, moves by
/// `alpha * (average of its returns - Q)`.
pub fn every_visit_update<Q: QFunction + ?Sized>(
    q: &mut Q,
    trajectory: &[(Observation, usize, f64)],
    gamma: f64,
    alpha: f64,
) {
    let mut order: Vec<(Observation, usize)> = Vec::new();
    let mut returns: AHashMap<VisitKey, (usize, f64, u32)> = AHashMap::new();
    let mut ret = 0.0;
    for (obs, action, reward) in trajectory.iter().rev() {
        ret = gamma * ret + reward;
        let entry = returns.entry(q.visit_key(obs, *action)).or_insert_with(|| {
            order.push((*obs, *action));
            (order.len() - 1, 0.0, 0)
        });
        entry.1 += ret;
        entry.2 += 1;
    }
    let mut averages = vec![0.0; order.len()];
    for (index, sum, count) in returns.values() {
        averages[*index] = sum / f64::from(*count);
    }
    for ((obs, action), average) in order.iter().zip(averages) {
        move_towards(q, obs, *action, average, alpha);
    }
}
