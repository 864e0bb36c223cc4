//! Checkpoints and weight files, both in the safetensors format.
//!
//! A **checkpoint** holds everything a run needs to continue bit for bit:
//! online and target weights, Adam's moments and step count, the replay
//! buffer, the agent's and the episode seeds' random states and the
//! counters (the training log is the run folder's, `lunarlab-train`). Its tensors
//! are `online`, `target`, `adam.m`, `adam.v` (flat f32, in
//! [`Mlp::params`] order) and `replay.{obs,next_obs,actions,rewards,terminated}`;
//! its metadata has `format` = [`CHECKPOINT_FORMAT`], `version` =
//! [`CHECKPOINT_VERSION`], `state` (JSON: config, seed, counters, random
//! states) and `checksum` (FNV-1a 64 over every tensor's bytes, in name
//! order). Training checkpoints only between episodes, where the
//! environment holds no state that the next episode's seed does not reset.
//!
//! lunarlab's options add tensors only when they are on, so a paper run's
//! checkpoint is what it was before they existed: `replay.steps` (U8, the
//! rewards summed in each slot) with `n_step > 1`, `demos.*` (the
//! controller's demonstrations, the replay's columns) with
//! `guide.demo_episodes > 0`, and `priorities` (F64, each slot's
//! priority) with `[prioritized]`.
//!
//! A **weights file** holds one network as `layers.{i}.weight`
//! (`[fan_in, fan_out]`) and `layers.{i}.bias`, with metadata `head` =
//! `plain`; with `layer_norm`, each hidden layer also has
//! `layers.{i}.ln.weight` (`gamma`) and `layers.{i}.ln.bias` (`beta`),
//! both `[fan_out]`, and computes
//! `relu(gamma * (z - mean(z)) / sqrt(var(z) + 1e-5) + beta)` per row on
//! `z = x @ weight + bias` (population variance over the layer's units).
//! With a dueling head (metadata `head` = `dueling`) the last layer is
//! stored as `value.weight` (`[fan_in, 1]`), `value.bias` (`[1]`),
//! `advantage.weight` (`[fan_in, 4]`) and `advantage.bias` (`[4]`), and
//! `Q = V + A - mean(A)`, with `V = h @ value.weight + value.bias` and
//! `A = h @ advantage.weight + advantage.bias` on the last hidden layer `h`.
//!
//! Files are written to `<path>.tmp`, synced, then renamed over `path`, so a
//! crash leaves either the old file or the new one.

use std::collections::HashMap;
use std::path::Path;

use lunarlab_env::Env;
use lunarlab_episode::EpisodeSeeds;
use lunarlab_nn::Mlp;
use lunarlab_rng::Generator;
use safetensors::tensor::{Dtype, SafeTensors};
use serde::{Deserialize, Serialize};

use crate::agent::DqnAgent;
use crate::priority::SumTree;
use crate::replay::{ReplayBuffer, ReplayParts};
use crate::sampler::Sampler;
use crate::train::DqnLearner;
use crate::{DqnConfig, DqnError, Head};
use lunarlab_nn::tensor_file::{self, le_bytes, RngState};

/// A checkpoint error naming the file, so a refused resume says which one.
fn bad(path: &Path, reason: impl Into<String>) -> DqnError {
    lunarlab_nn::tensor_file::bad(path, reason).into()
}

fn read(path: &Path) -> Result<Vec<u8>, DqnError> {
    Ok(lunarlab_nn::tensor_file::read(path)?)
}

fn parse_safetensors<'a>(path: &Path, bytes: &'a [u8]) -> Result<SafeTensors<'a>, DqnError> {
    Ok(lunarlab_nn::tensor_file::parse_safetensors(path, bytes)?)
}

fn f32s(path: &Path, st: &SafeTensors, name: &str, len: usize) -> Result<Vec<f32>, DqnError> {
    Ok(lunarlab_nn::tensor_file::f32s(path, st, name, len)?)
}

fn u8s(path: &Path, st: &SafeTensors, name: &str, len: usize) -> Result<Vec<u8>, DqnError> {
    Ok(lunarlab_nn::tensor_file::u8s(path, st, name, len)?)
}

/// The `format` metadata value of a checkpoint.
pub const CHECKPOINT_FORMAT: &str = "lunarlab-dqn-checkpoint";
/// The checkpoint format version this build writes and reads.
pub const CHECKPOINT_VERSION: u32 = 2;

#[derive(Serialize, Deserialize)]
struct State {
    config: DqnConfig,
    seed: u64,
    layer_sizes: Vec<usize>,
    episodes_done: u64,
    env_steps: u64,
    updates: u64,
    adam_t: u64,
    /// The agent's stream.
    rng: RngState,
    /// The episode seeds' stream.
    episode_seeds: RngState,
    replay_len: usize,
    replay_next: usize,
    /// The demonstrations' `(len, next)`, when `[guide]` has any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    demos: Option<(usize, usize)>,
    /// The largest priority so far, under prioritized replay.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_priority: Option<f64>,
    /// Passed stages of the jump-start curriculum.
    #[serde(default, skip_serializing_if = "is_zero")]
    jumpstart_stage: u32,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// A buffer's columns as `(name, dtype, shape, bytes)`, under `prefix`
/// (`replay`, `demos`); `replay.steps` only when `steps` is asked for.
fn buffer_blobs(
    prefix: &str,
    buffer: &ReplayBuffer,
    steps: bool,
) -> Vec<(String, Dtype, Vec<usize>, Vec<u8>)> {
    let cap = buffer.capacity();
    let mut out = vec![
        (
            format!("{prefix}.obs"),
            Dtype::F32,
            vec![cap, 8],
            le_bytes(&buffer.obs),
        ),
        (
            format!("{prefix}.next_obs"),
            Dtype::F32,
            vec![cap, 8],
            le_bytes(&buffer.next_obs),
        ),
        (
            format!("{prefix}.rewards"),
            Dtype::F32,
            vec![cap],
            le_bytes(&buffer.rewards),
        ),
        (
            format!("{prefix}.actions"),
            Dtype::U8,
            vec![cap],
            buffer.actions.clone(),
        ),
        (
            format!("{prefix}.terminated"),
            Dtype::U8,
            vec![cap],
            buffer.terminated.clone(),
        ),
    ];
    if steps {
        out.push((
            format!("{prefix}.steps"),
            Dtype::U8,
            vec![cap],
            buffer.steps.clone(),
        ));
    }
    out
}

/// The columns [`buffer_blobs`] wrote, read back (`steps` all 1 when absent).
fn buffer_parts(
    path: &Path,
    st: &SafeTensors,
    prefix: &str,
    cap: usize,
    steps: bool,
) -> Result<ReplayParts, DqnError> {
    Ok(ReplayParts {
        obs: f32s(path, st, &format!("{prefix}.obs"), cap * 8)?,
        next_obs: f32s(path, st, &format!("{prefix}.next_obs"), cap * 8)?,
        actions: u8s(path, st, &format!("{prefix}.actions"), cap)?,
        rewards: f32s(path, st, &format!("{prefix}.rewards"), cap)?,
        terminated: u8s(path, st, &format!("{prefix}.terminated"), cap)?,
        steps: if steps {
            u8s(path, st, &format!("{prefix}.steps"), cap)?
        } else {
            vec![1; cap]
        },
    })
}

/// The sampler's tensors: the replay buffer's columns, the
/// demonstrations' when `[guide]` has any, and `priorities` under
/// `[prioritized]`.
fn sampler_blobs(sampler: &Sampler, steps: bool) -> Vec<(String, Dtype, Vec<usize>, Vec<u8>)> {
    let mut blobs = buffer_blobs("replay", &sampler.replay, steps);
    if let Some(demos) = &sampler.demos {
        blobs.extend(buffer_blobs("demos", demos, steps));
    }
    if let Some(p) = &sampler.prioritized {
        let leaves = p.tree.priorities();
        let bytes = leaves.iter().flat_map(|v| v.to_le_bytes()).collect();
        blobs.push((
            "priorities".to_string(),
            Dtype::F64,
            vec![leaves.len()],
            bytes,
        ));
    }
    blobs
}

/// Refills the buffers of a fresh `sampler` (made for `state.config`) from
/// the tensors [`sampler_blobs`] wrote: the replay buffer, the
/// demonstrations if it has room for them, the priorities under
/// `[prioritized]`.
fn restore_sampler(
    path: &Path,
    st: &SafeTensors,
    state: &State,
    sampler: &mut Sampler,
) -> Result<(), DqnError> {
    let n_step = state.config.n_step > 1;
    let counts = (state.replay_len, state.replay_next);
    let cap = state.config.replay_capacity;
    sampler.replay = restore_buffer(path, st, ("replay", "replay"), cap, counts, n_step)?;
    if let Some(demos) = &mut sampler.demos {
        let counts = state
            .demos
            .ok_or_else(|| bad(path, "state has no `demos`"))?;
        let cap = demos.capacity();
        *demos = restore_buffer(path, st, ("demos", "demonstration"), cap, counts, n_step)?;
    }
    if let Some(p) = &mut sampler.prioritized {
        p.tree = SumTree::from_priorities(&priorities(path, st, cap)?);
        p.max_priority = state
            .max_priority
            .ok_or_else(|| bad(path, "state has no `max_priority`"))?;
    }
    Ok(())
}

/// The `priorities` tensor: F64, one per replay slot.
fn priorities(path: &Path, st: &SafeTensors, cap: usize) -> Result<Vec<f64>, DqnError> {
    let t = st
        .tensor("priorities")
        .map_err(|e| bad(path, format!("tensor priorities: {e}")))?;
    if t.dtype() != Dtype::F64 || t.data().len() != cap * 8 {
        return Err(bad(
            path,
            format!("tensor priorities is not F64 with {cap} values"),
        ));
    }
    Ok(t.data()
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect())
}

impl<E: Env> DqnLearner<E> {
    /// Writes a checkpoint of the whole run to `path` (atomically).
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), DqnError> {
        let state = State {
            config: self.config.clone(),
            seed: self.seed,
            layer_sizes: self.agent.online.sizes().to_vec(),
            episodes_done: self.episodes_done,
            env_steps: self.env_steps,
            updates: self.updates,
            adam_t: self.agent.adam.t,
            rng: RngState::of(self.rng.state()),
            episode_seeds: RngState::of(self.episode_seeds.state()),
            replay_len: self.sampler.replay.len(),
            replay_next: self.sampler.replay.write_index(),
            demos: self
                .sampler
                .demos
                .as_ref()
                .map(|d| (d.len(), d.write_index())),
            max_priority: self.sampler.prioritized.as_ref().map(|p| p.max_priority),
            jumpstart_stage: self.jumpstart_stage,
        };
        let n = self.agent.online.params().len();
        let n_step = self.config.n_step > 1;
        let mut blobs = vec![
            (
                "online".to_string(),
                Dtype::F32,
                vec![n],
                le_bytes(self.agent.online.params()),
            ),
            (
                "target".to_string(),
                Dtype::F32,
                vec![n],
                le_bytes(self.agent.target.params()),
            ),
            (
                "adam.m".to_string(),
                Dtype::F32,
                vec![n],
                le_bytes(&self.agent.adam.m),
            ),
            (
                "adam.v".to_string(),
                Dtype::F32,
                vec![n],
                le_bytes(&self.agent.adam.v),
            ),
        ];
        blobs.extend(sampler_blobs(&self.sampler, n_step));
        let state = serde_json::to_string(&state).expect("state serialises");
        let format = (CHECKPOINT_FORMAT, CHECKPOINT_VERSION);
        Ok(tensor_file::write_checkpoint(path, format, &blobs, state)?)
    }

    /// Continues a run from a checkpoint written by
    /// [`DqnLearner::save_checkpoint`], in `env`.
    pub fn resume(path: &Path, env: E) -> Result<DqnLearner<E>, DqnError> {
        DqnLearner::resume_checked(path, None, env)
    }

    /// Like [`DqnLearner::resume`], but refuses a checkpoint whose
    /// configuration differs from `expected`.
    pub fn resume_expecting(
        path: &Path,
        expected: &DqnConfig,
        env: E,
    ) -> Result<DqnLearner<E>, DqnError> {
        DqnLearner::resume_checked(path, Some(expected), env)
    }

    /// Reads, checks and restores a checkpoint, in the order its parts
    /// depend on each other: the file and its state, the networks and
    /// Adam, the random streams, then the buffers of the assembled run.
    fn resume_checked(
        path: &Path,
        expected: Option<&DqnConfig>,
        env: E,
    ) -> Result<DqnLearner<E>, DqnError> {
        let bytes = read(path)?;
        let (st, state) = read_state(path, &bytes)?;
        state.check_config(path, expected)?;
        let agent = restore_agent(path, &st, &state)?;
        let streams = (
            Generator::from_state(state.rng.parse(path)?),
            EpisodeSeeds::from_state(state.episode_seeds.parse(path)?),
        );
        let config = state.config.clone();
        let mut trainer = DqnLearner::assemble(config, state.seed, agent, streams, env)?;
        restore_sampler(path, &st, &state, &mut trainer.sampler)?;
        trainer.jumpstart_stage = state.jumpstart_stage;
        trainer.episodes_done = state.episodes_done;
        trainer.env_steps = state.env_steps;
        trainer.updates = state.updates;
        Ok(trainer)
    }
}

/// The checkpoint's tensors and state, once [`tensor_file::read_checkpoint`]
/// has checked its format, version and checksum.
fn read_state<'a>(path: &Path, bytes: &'a [u8]) -> Result<(SafeTensors<'a>, State), DqnError> {
    let format = (CHECKPOINT_FORMAT, "a DQN checkpoint", CHECKPOINT_VERSION);
    let (st, state) = tensor_file::read_checkpoint(path, bytes, format)?;
    let state = serde_json::from_str(&state).map_err(|e| bad(path, format!("state: {e}")))?;
    Ok((st, state))
}

impl State {
    /// Checks the stored config is valid and agrees with the stored layer
    /// sizes, and, when the caller expects one, that it is that config: a
    /// run resumed with other settings would not be the run it claims.
    fn check_config(&self, path: &Path, expected: Option<&DqnConfig>) -> Result<(), DqnError> {
        self.config.validate()?;
        let sizes = self.config.layer_sizes();
        if sizes != self.layer_sizes {
            return Err(bad(path, "layer sizes disagree with the stored config"));
        }
        if let Some(expected) = expected {
            if expected.layer_sizes() != sizes {
                return Err(DqnError::Shape(format!(
                    "checkpoint {} holds a {:?} network, this run expects {:?}",
                    path.display(),
                    sizes,
                    expected.layer_sizes()
                )));
            }
            if *expected != self.config {
                return Err(bad(
                    path,
                    "it was written with another configuration than this run's",
                ));
            }
        }
        Ok(())
    }
}

/// The agent as saved: online and target weights, Adam's moments and step.
fn restore_agent(path: &Path, st: &SafeTensors, state: &State) -> Result<DqnAgent, DqnError> {
    let mut online = Mlp::zeros_with_layer_norm(&state.layer_sizes, state.config.layer_norm)?;
    let n = online.params().len();
    online
        .params_mut()
        .copy_from_slice(&f32s(path, st, "online", n)?);
    let mut agent = DqnAgent::from_network(&state.config, online);
    agent
        .target
        .params_mut()
        .copy_from_slice(&f32s(path, st, "target", n)?);
    agent.adam.m = f32s(path, st, "adam.m", n)?;
    agent.adam.v = f32s(path, st, "adam.v", n)?;
    agent.adam.t = state.adam_t;
    Ok(agent)
}

/// A buffer of `cap` slots from the columns under `prefix`, with its
/// `(len, next)` counters; counters that do not fit the capacity mean a
/// damaged state, reported as `what` buffer's.
fn restore_buffer(
    path: &Path,
    st: &SafeTensors,
    (prefix, what): (&str, &str),
    cap: usize,
    (len, next): (usize, usize),
    steps: bool,
) -> Result<ReplayBuffer, DqnError> {
    let parts = buffer_parts(path, st, prefix, cap, steps)?;
    ReplayBuffer::from_parts(cap, len, next, parts)
        .ok_or_else(|| bad(path, format!("{what} buffer counters are inconsistent")))
}

/// The tensors of a weights file: the network's layers, with a dueling
/// head's last layer split into its value and advantage parts.
fn weight_tensors(net: &Mlp, head: Head) -> Vec<(String, Vec<usize>, Vec<f32>)> {
    let mut tensors: Vec<(String, Vec<usize>, Vec<f32>)> = net
        .tensors()
        .into_iter()
        .map(|(name, shape, values)| (name, shape, values.to_vec()))
        .collect();
    if head == Head::Dueling {
        let (_, _, bias) = tensors.pop().expect("a bias");
        let (_, shape, weight) = tensors.pop().expect("a weight");
        let (fan_in, outputs) = (shape[0], shape[1]);
        let column = |j: usize| (0..fan_in).map(move |i| i * outputs + j);
        let value: Vec<f32> = column(0).map(|k| weight[k]).collect();
        let advantage: Vec<f32> = (0..fan_in)
            .flat_map(|i| weight[i * outputs + 1..(i + 1) * outputs].to_vec())
            .collect();
        tensors.push(("value.weight".into(), vec![fan_in, 1], value));
        tensors.push(("value.bias".into(), vec![1], vec![bias[0]]));
        tensors.push((
            "advantage.weight".into(),
            vec![fan_in, outputs - 1],
            advantage,
        ));
        tensors.push((
            "advantage.bias".into(),
            vec![outputs - 1],
            bias[1..].to_vec(),
        ));
    }
    tensors
}

/// Saves one network with its head as a safetensors weights file (atomically).
pub fn save_weights(net: &Mlp, head: Head, path: &Path) -> Result<(), DqnError> {
    let tensors = weight_tensors(net, head);
    let tensors: Vec<(&str, &[usize], &[f32])> = tensors
        .iter()
        .map(|(name, shape, values)| (name.as_str(), shape.as_slice(), values.as_slice()))
        .collect();
    let sizes = serde_json::to_string(net.sizes()).expect("sizes serialise");
    let mut metadata = HashMap::from([
        ("format".to_string(), "lunarlab-dqn-weights".to_string()),
        ("layer_sizes".to_string(), sizes),
    ]);
    if head == Head::Dueling {
        metadata.insert("head".to_string(), "dueling".to_string());
    }
    Ok(tensor_file::write_f32_tensors(path, &tensors, metadata)?)
}

/// Loads a weights file into a network of `sizes` with `head`, layer
/// normalised when the file has `layers.0.ln.weight`; refuses another shape
/// or head.
pub fn load_weights(path: &Path, sizes: &[usize], head: Head) -> Result<Mlp, DqnError> {
    let bytes = read(path)?;
    let st = parse_safetensors(path, &bytes)?;
    let layer_norm = st.tensor("layers.0.ln.weight").is_ok();
    let mut net = Mlp::zeros_with_layer_norm(sizes, layer_norm)?;
    let wanted: Vec<(String, Vec<usize>)> = weight_tensors(&net, head)
        .into_iter()
        .map(|(n, s, _)| (n, s))
        .collect();
    if st.len() != wanted.len() {
        return Err(DqnError::Shape(format!(
            "{} has {} tensors, a {sizes:?} network with a {head:?} head has {}",
            path.display(),
            st.len(),
            wanted.len()
        )));
    }
    let mut values = Vec::with_capacity(net.params().len());
    for (name, shape) in wanted {
        let t = st
            .tensor(&name)
            .map_err(|e| DqnError::Shape(format!("{}: tensor {name}: {e}", path.display())))?;
        if t.shape() != shape.as_slice() || t.dtype() != Dtype::F32 {
            return Err(DqnError::Shape(format!(
                "{}: {name} is {:?} {:?}, a {sizes:?} network needs F32 {shape:?}",
                path.display(),
                t.dtype(),
                t.shape()
            )));
        }
        values.push(
            t.data()
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
                .collect::<Vec<f32>>(),
        );
    }
    if head == Head::Dueling {
        // value.weight, value.bias, advantage.weight, advantage.bias back
        // into the last layer's columns.
        let advantage_bias = values.pop().expect("four head tensors");
        let advantage = values.pop().expect("four head tensors");
        let value_bias = values.pop().expect("four head tensors");
        let value = values.pop().expect("four head tensors");
        let fan_in = value.len();
        let actions = advantage_bias.len();
        let mut weight = Vec::with_capacity(fan_in * (actions + 1));
        for i in 0..fan_in {
            weight.push(value[i]);
            weight.extend_from_slice(&advantage[i * actions..(i + 1) * actions]);
        }
        values.push(weight);
        values.push([value_bias, advantage_bias].concat());
    }
    net.params_mut().copy_from_slice(&values.concat());
    Ok(net)
}
