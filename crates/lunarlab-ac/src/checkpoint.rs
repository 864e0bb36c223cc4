//! Checkpoints and the exported actor, both safetensors files written
//! atomically (`lunarlab_nn::tensor_file`).
//!
//! A **checkpoint** holds everything a run needs to continue bit for bit:
//! the tensors `actor`, `critic.{0,1}`, `critic_target.{0,1}` (and TD3's
//! `actor_target`), Adam's moments as `{name}.adam.m` and `{name}.adam.v`
//! (flat f32 in `Mlp::params` order; `alpha.adam.*` for SAC's entropy
//! coefficient), the buffers' columns `replay.{obs,actions,rewards,next_obs,terminated}`
//! (and `demos.*` with `[guide]`), and metadata `format` =
//! [`CHECKPOINT_FORMAT`], `version` = [`CHECKPOINT_VERSION`], `state` (JSON:
//! config, seed, counters, Adam's step counts, `log_alpha`'s bits, the
//! random streams' states) and `checksum`. A full buffer of 1,000,000
//! transitions is 80 MB of it (20 f32 per transition).
//!
//! The **exported actor** (`model.safetensors`, [`MODEL_FORMAT`]) is
//! `layers.{i}.weight` (`[fan_in, fan_out]`) and `layers.{i}.bias`, ReLU
//! between layers and none after the last, with metadata `algorithm` and
//! `layer_sizes`. The greedy action is `tanh` of the first two outputs (SAC's
//! mean; TD3 has only those two): in numpy,
//! `h = np.maximum(h @ w + b, 0)` for every layer but the last, then
//! `np.tanh((h @ w + b)[..., :2])`.

use std::collections::HashMap;
use std::path::Path;

use lunarlab_env::Env;
use lunarlab_episode::EpisodeSeeds;
use lunarlab_nn::tensor_file::{self, bad, f32s, le_bytes, Blob, RngState};
use lunarlab_nn::{Adam, Mlp, NnError};
use lunarlab_rng::Generator;
use safetensors::tensor::{Dtype, SafeTensors};
use serde::{Deserialize, Serialize};

use crate::agent::AcAgent;
use crate::critics::TwinCritics;
use crate::learner::AcLearner;
use crate::replay::ReplayBuffer;
use crate::{AcConfig, AcError, Algorithm, ACTION_DIM, OBS_DIM};

/// The `format` metadata value of a checkpoint.
pub const CHECKPOINT_FORMAT: &str = "lunarlab-ac-checkpoint";
/// The checkpoint format version this build writes and reads.
pub const CHECKPOINT_VERSION: u32 = 1;
/// The `format` metadata value of an exported actor.
pub const MODEL_FORMAT: &str = "lunarlab-ac-actor";

#[derive(Serialize, Deserialize)]
struct State {
    config: AcConfig,
    seed: u64,
    episodes_done: u64,
    env_steps: u64,
    updates: u64,
    /// Adam's step counts: actor, critic 0, critic 1, alpha.
    adam_t: [u64; 4],
    /// `log_alpha`'s f32 bits.
    log_alpha_bits: u32,
    rng: RngState,
    episode_seeds: RngState,
    /// `(len, next)` of the replay buffer and of the demonstrations.
    replay: (usize, usize),
    demos: Option<(usize, usize)>,
}

fn f32_blob(name: &str, values: &[f32]) -> Blob {
    (
        name.to_string(),
        Dtype::F32,
        vec![values.len()],
        le_bytes(values),
    )
}

fn buffer_blobs(prefix: &str, buffer: &ReplayBuffer, out: &mut Vec<Blob>) {
    for (column, values) in [
        ("obs", &buffer.obs),
        ("actions", &buffer.actions),
        ("rewards", &buffer.rewards),
        ("next_obs", &buffer.next_obs),
        ("terminated", &buffer.terminated),
    ] {
        out.push(f32_blob(&format!("{prefix}.{column}"), values));
    }
}

fn restore_buffer(
    path: &Path,
    st: &SafeTensors,
    prefix: &str,
    capacity: usize,
    (len, next): (usize, usize),
) -> Result<ReplayBuffer, AcError> {
    let column =
        |name: &str, width: usize| f32s(path, st, &format!("{prefix}.{name}"), len * width);
    let columns = [
        column("obs", OBS_DIM)?,
        column("actions", ACTION_DIM)?,
        column("rewards", 1)?,
        column("next_obs", OBS_DIM)?,
        column("terminated", 1)?,
    ];
    ReplayBuffer::from_parts(capacity, len, next, columns).ok_or_else(|| {
        bad(
            path,
            format!(
                "{prefix}: {len} transitions, next slot {next}, do not fit capacity {capacity}"
            ),
        )
        .into()
    })
}

impl<E: Env> AcLearner<E> {
    /// Writes a checkpoint of the whole run to `path` (atomically).
    pub fn save_checkpoint(&self, path: &Path) -> Result<(), AcError> {
        let agent = &self.agent;
        let critics = &agent.critics;
        let state = State {
            config: self.config.clone(),
            seed: self.seed,
            episodes_done: self.episodes_done,
            env_steps: self.env_steps,
            updates: agent.updates,
            adam_t: [
                agent.actor_adam.t,
                critics.adam[0].t,
                critics.adam[1].t,
                agent.alpha_adam.t,
            ],
            log_alpha_bits: agent.log_alpha.to_bits(),
            rng: RngState::of(self.rng.state()),
            episode_seeds: RngState::of(self.episode_seeds.state()),
            replay: (self.replay.len(), self.replay.next_slot()),
            demos: self.demos.as_ref().map(|d| (d.len(), d.next_slot())),
        };
        let mut blobs = Vec::new();
        let mut net = |name: &str, net: &Mlp, adam: Option<&Adam>| {
            blobs.push(f32_blob(name, net.params()));
            if let Some(adam) = adam {
                blobs.push(f32_blob(&format!("{name}.adam.m"), &adam.m));
                blobs.push(f32_blob(&format!("{name}.adam.v"), &adam.v));
            }
        };
        net("actor", &agent.actor, Some(&agent.actor_adam));
        if let Some(target) = &agent.actor_target {
            net("actor_target", target, None);
        }
        for j in 0..2 {
            net(
                &format!("critic.{j}"),
                &critics.online[j],
                Some(&critics.adam[j]),
            );
            net(&format!("critic_target.{j}"), &critics.target[j], None);
        }
        blobs.push(f32_blob("alpha.adam.m", &agent.alpha_adam.m));
        blobs.push(f32_blob("alpha.adam.v", &agent.alpha_adam.v));
        buffer_blobs("replay", &self.replay, &mut blobs);
        if let Some(demos) = &self.demos {
            buffer_blobs("demos", demos, &mut blobs);
        }
        let state = serde_json::to_string(&state).expect("state serialises");
        Ok(tensor_file::write_checkpoint(
            path,
            (CHECKPOINT_FORMAT, CHECKPOINT_VERSION),
            &blobs,
            state,
        )?)
    }

    /// Continues a run from a checkpoint, refused if it was written with
    /// another configuration than `expected` (a run resumed with other
    /// settings would not be the run it claims).
    pub fn resume_expecting(
        path: &Path,
        expected: &AcConfig,
        env: E,
    ) -> Result<AcLearner<E>, AcError> {
        let bytes = tensor_file::read(path)?;
        let format = (
            CHECKPOINT_FORMAT,
            "a continuous-agent checkpoint",
            CHECKPOINT_VERSION,
        );
        let (st, state) = tensor_file::read_checkpoint(path, &bytes, format)?;
        let state: State =
            serde_json::from_str(&state).map_err(|e| bad(path, format!("state: {e}")))?;
        state.config.validate()?;
        if state.config != *expected {
            return Err(bad(
                path,
                "it was written with another configuration than this run's",
            )
            .into());
        }
        let config = state.config.clone();
        let agent = restore_agent(path, &st, &state)?;
        let replay = restore_buffer(path, &st, "replay", config.buffer_size, state.replay)?;
        let demos = match state.demos {
            Some(at) => Some(restore_buffer(path, &st, "demos", config.buffer_size, at)?),
            None => None,
        };
        let streams = (
            Generator::from_state(state.rng.parse(path)?),
            EpisodeSeeds::from_state(state.episode_seeds.parse(path)?),
        );
        let mut learner =
            AcLearner::assemble(config, state.seed, agent, (replay, demos), streams, env)?;
        learner.episodes_done = state.episodes_done;
        learner.env_steps = state.env_steps;
        Ok(learner)
    }
}

fn restore_agent(path: &Path, st: &SafeTensors, state: &State) -> Result<AcAgent, AcError> {
    let config = &state.config;
    let net = |name: &str, sizes: &[usize]| -> Result<Mlp, AcError> {
        let mut net = Mlp::zeros(sizes)?;
        let n = net.params().len();
        net.params_mut().copy_from_slice(&f32s(path, st, name, n)?);
        Ok(net)
    };
    let adam = |name: &str, n: usize, t: u64| -> Result<Adam, AcError> {
        let mut adam = Adam::new(n, config.learning_rate as f32);
        adam.m = f32s(path, st, &format!("{name}.adam.m"), n)?;
        adam.v = f32s(path, st, &format!("{name}.adam.v"), n)?;
        adam.t = t;
        Ok(adam)
    };
    let (actor_sizes, critic_sizes) = (config.actor_sizes(), config.critic_sizes());
    let online = [
        net("critic.0", &critic_sizes)?,
        net("critic.1", &critic_sizes)?,
    ];
    let target = [
        net("critic_target.0", &critic_sizes)?,
        net("critic_target.1", &critic_sizes)?,
    ];
    let n = online[0].params().len();
    let mut critics = TwinCritics::assemble(
        online,
        target,
        config.batch_size,
        config.learning_rate as f32,
    );
    critics.adam = [
        adam("critic.0", n, state.adam_t[1])?,
        adam("critic.1", n, state.adam_t[2])?,
    ];
    let actor = net("actor", &actor_sizes)?;
    let mut agent = AcAgent::assemble(config, actor, critics, f32::from_bits(state.log_alpha_bits));
    agent.actor_adam = adam("actor", agent.actor.params().len(), state.adam_t[0])?;
    agent.alpha_adam = adam("alpha", 1, state.adam_t[3])?;
    if config.algorithm == Algorithm::Td3 {
        agent.actor_target = Some(net("actor_target", &actor_sizes)?);
    }
    agent.updates = state.updates;
    Ok(agent)
}

/// Saves an actor as an exported model (see the module's documentation).
pub fn save_actor(actor: &Mlp, algorithm: Algorithm, path: &Path) -> Result<(), AcError> {
    let tensors = actor.tensors();
    let tensors: Vec<(&str, &[usize], &[f32])> = tensors
        .iter()
        .map(|(name, shape, values)| (name.as_str(), shape.as_slice(), *values))
        .collect();
    let metadata = HashMap::from([
        ("format".to_string(), MODEL_FORMAT.to_string()),
        ("algorithm".to_string(), algorithm.name().to_string()),
        (
            "layer_sizes".to_string(),
            serde_json::to_string(actor.sizes()).expect("sizes serialise"),
        ),
    ]);
    Ok(tensor_file::write_f32_tensors(path, &tensors, metadata)?)
}

/// Loads an exported actor of layer sizes `sizes`; refuses another format
/// or shape.
pub fn load_actor(path: &Path, sizes: &[usize]) -> Result<Mlp, AcError> {
    let bytes = tensor_file::read(path)?;
    let st = tensor_file::parse_safetensors(path, &bytes)?;
    let (_, meta) = SafeTensors::read_metadata(&bytes).map_err(|e| bad(path, e.to_string()))?;
    let format = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get("format"))
        .cloned();
    if format.as_deref() != Some(MODEL_FORMAT) {
        return Err(bad(
            path,
            format!("format is {format:?}, not an exported actor ({MODEL_FORMAT})"),
        )
        .into());
    }
    let mut net = Mlp::zeros(sizes)?;
    let wanted: Vec<(String, Vec<usize>)> =
        net.tensors().into_iter().map(|(n, s, _)| (n, s)).collect();
    if st.len() != wanted.len() {
        return Err(NnError::Shape(format!(
            "{} has {} tensors, a {sizes:?} actor has {}",
            path.display(),
            st.len(),
            wanted.len()
        ))
        .into());
    }
    let mut values = Vec::with_capacity(net.params().len());
    for (name, shape) in wanted {
        let len = shape.iter().product();
        values.extend(f32s(path, &st, &name, len)?);
        let t = st
            .tensor(&name)
            .map_err(|e| bad(path, format!("tensor {name}: {e}")))?;
        if t.shape() != shape.as_slice() {
            return Err(NnError::Shape(format!(
                "{}: {name} is {:?}, a {sizes:?} actor needs {shape:?}",
                path.display(),
                t.shape()
            ))
            .into());
        }
    }
    net.params_mut().copy_from_slice(&values);
    Ok(net)
}

#[cfg(test)]
mod tests {
    use lunarlab_env::LunarLander;

    use crate::{load_actor, save_actor, AcConfig, AcLearner};

    #[test]
    fn exported_actor_loads_back() {
        let dir = tempfile::tempdir().unwrap();
        let config = AcConfig::from_toml_str("algorithm = \"td3\"\nhidden = [32, 32]\n").unwrap();
        let learner =
            AcLearner::new(config.clone(), 3, LunarLander::new(config.env).unwrap()).unwrap();
        let path = dir.path().join("model.safetensors");
        save_actor(learner.agent().actor(), config.algorithm, &path).unwrap();
        let actor = load_actor(&path, &config.actor_sizes()).unwrap();
        assert_eq!(&actor, learner.agent().actor());
        let wrong = load_actor(&path, &[8, 16, 2]).unwrap_err().to_string();
        assert!(wrong.contains("[8, 16, 2]"), "{wrong}");
    }
}
