//! Gymnasium's `LunarLander-v3` in Rust, on Box2D 2.3 (through `wrapped2d`).
//!
//! * [`LunarLander`]: one environment, Gymnasium-style `reset` / `step`, with
//!   `terminated` and `truncated` kept apart. `reset(Some(seed))` starts the
//!   same episode as `env.reset(seed=seed)` in gymnasium: the random stream is
//!   numpy's (see `lunarlab-rng`) and is drawn in gymnasium's order.
//! * [`VectorEnv`]: N copies stepped as a batch with gymnasium's auto-reset.
//! * [`Env`] and [`Policy`]: gymnasium's reset/step and a policy, as traits
//!   every trainer and evaluator is written against.
//! * [`heuristic_action`]: gymnasium's hand-written landing controller, also
//!   a [`Policy`] as [`BaselinePolicy::heuristic`].
//! * [`play`]: one [`Episode`] from a reset seed, flown by a policy or by
//!   replayed actions, with a callback after every step.
//! * [`Scene`]: what a renderer needs; this crate draws nothing itself.
//!
//! The crate knows nothing of agents: it is the world they act in.

#![warn(missing_docs)]
// Box2D's world is moved across threads by an `unsafe impl Send`: it and
// any other unsafe code carry the reason they hold.
#![deny(unsafe_op_in_unsafe_fn)]
#![deny(clippy::undocumented_unsafe_blocks)]

mod api;
mod baseline;
mod config;
pub mod consts;
mod episode;
mod error;
mod heuristic;
mod lander;
mod physics;
pub mod scene;
pub mod seeds;
mod vector;

pub use api::{Env, Policy, ACTIONS};
pub use baseline::BaselinePolicy;
pub use config::LunarLanderConfig;
pub use episode::{play, Episode, Pilot, PlayError, StepError};
pub use error::{ConfigError, EnvError};
pub use heuristic::heuristic_action;
pub use lander::{Action, BodyState, LunarLander, Observation, PublicState, Step, Termination};
/// Time spent inside Box2D, for measuring the environment's own overhead.
#[cfg(feature = "profile")]
pub use physics::profile;
pub use scene::{EngineFire, EngineKind, Scene};
pub use vector::{AutoresetMode, BatchMut, VectorEnv, VectorStep};
