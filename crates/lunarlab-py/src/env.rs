//! [`Lander`]: one Lunar Lander with gymnasium's `reset` and `step`, the base
//! class of the Python `lunarlab.LunarLanderEnv`.

use std::sync::{Mutex, MutexGuard};

use lunarlab_env::{Action, LunarLander, LunarLanderConfig};
use lunarlab_render::Renderer;
use lunarlab_rng::Pcg64State;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::config::EnvKwargs;
use crate::{errors, frames};

/// What the Python object owns: the environment, its renderer when a render
/// mode is set, and gymnasium's record of the seed.
struct State {
    env: LunarLander,
    renderer: Option<Renderer>,
    /// Gymnasium's `np_random_seed`: the reset seed or the OS entropy an
    /// unseeded first reset drew (`Some`), -1 once the generator was
    /// assigned, `None` before either.
    np_random_seed: Option<SeedRecord>,
    /// `_public_state`'s dict for the current step, built on the first
    /// read after a `reset` or `step` (each attribute a gymnasium user
    /// reads, `env.lander.position.x` say, goes through it).
    public: Option<Py<PyDict>>,
}

/// Where the generator came from, as gymnasium's `_np_random_seed` says.
#[derive(Clone, Copy)]
enum SeedRecord {
    /// Seeded from this integer (a reset seed or 128 bits of entropy).
    Known(u128),
    /// Assigned directly: gymnasium records -1.
    Unknown,
}

/// Gymnasium's `LunarLander` (without `TimeLimit`, which `gymnasium.make`
/// adds). Subclassed in Python by `lunarlab.LunarLanderEnv`; use that.
#[pyclass(subclass, module = "lunarlab._lunarlab")]
pub struct Lander {
    state: Mutex<State>,
    continuous: bool,
    config: LunarLanderConfig,
    render_mode: Option<String>,
}

impl Lander {
    fn state(&self) -> PyResult<MutexGuard<'_, State>> {
        errors::lock(&self.state)
    }
}

#[pymethods]
impl Lander {
    #[new]
    #[pyo3(signature = (
        render_mode = None,
        continuous = false,
        gravity = -10.0,
        enable_wind = false,
        wind_power = 15.0,
        turbulence_power = 1.5,
        max_episode_steps = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        render_mode: Option<String>,
        continuous: bool,
        gravity: f64,
        enable_wind: bool,
        wind_power: f64,
        turbulence_power: f64,
        max_episode_steps: Option<u64>,
    ) -> PyResult<Lander> {
        let renderer = frames::renderer_for(render_mode.as_deref())?;
        let config = EnvKwargs {
            continuous,
            gravity,
            enable_wind,
            wind_power,
            turbulence_power,
            max_episode_steps,
        }
        .config(py)?;
        let env = LunarLander::new_as_gymnasium(config).map_err(|e| errors::env_error(py, e))?;
        Ok(Lander {
            state: Mutex::new(State {
                env,
                renderer,
                np_random_seed: None,
                public: None,
            }),
            continuous,
            config,
            render_mode,
        })
    }

    /// Starts an episode; returns `(observation, info)` as gymnasium does.
    /// `seed` reseeds the generator exactly as gymnasium does; `options` is
    /// accepted and ignored, as gymnasium's Lunar Lander ignores it.
    #[pyo3(signature = (*, seed = None, options = None))]
    fn reset<'py>(
        &self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        options: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let _ = options;
        let seed = seed.filter(|s| !s.is_none()).map(parse_seed).transpose()?;
        let mut state = self.state()?;
        let state = &mut *state;
        match seed {
            Some(seed) => state.np_random_seed = Some(SeedRecord::Known(u128::from(seed))),
            None if state.env.rng_state().is_none() => {
                // Gymnasium's first unseeded reset seeds from OS entropy and
                // remembers that entropy as `np_random_seed`.
                let (generator, entropy) = lunarlab_rng::np_random(None);
                state.env.set_rng_state(generator.state());
                state.np_random_seed = Some(SeedRecord::Known(entropy));
            }
            None => {}
        }
        let obs = state.env.reset(seed);
        state.public = None;
        if let Some(renderer) = &mut state.renderer {
            renderer.reset();
            frames::follow(renderer, &state.env);
        }
        (PyArray1::from_slice(py, &obs), PyDict::new(py)).into_pyobject(py)
    }

    /// Applies one action; returns `(observation, reward, terminated,
    /// truncated, info)`. A bad action raises `lunarlab.errors.InvalidAction`
    /// and leaves the episode as it was.
    fn step<'py>(
        &self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let action = parse_action(py, action, self.continuous)?;
        let mut state = self.state()?;
        let state = &mut *state;
        let step = state
            .env
            .step(action)
            .map_err(|e| errors::env_error(py, e))?;
        state.public = None;
        if let Some(renderer) = &mut state.renderer {
            frames::follow(renderer, &state.env);
        }
        (
            PyArray1::from_slice(py, &step.obs),
            step.reward,
            step.terminated,
            step.truncated,
            PyDict::new(py),
        )
            .into_pyobject(py)
    }

    /// The current frame as a (400, 600, 3) uint8 array in `rgb_array`
    /// mode; `None` without a render mode (the Python class warns first).
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let state = self.state()?;
        let Some(renderer) = &state.renderer else {
            return Ok(None);
        };
        frames::frame(py, renderer, &state.env).map(Some)
    }

    /// The render mode given at construction.
    #[getter]
    fn render_mode(&self) -> Option<String> {
        self.render_mode.clone()
    }

    /// Continuous (two throttles) or discrete (four) actions.
    #[getter]
    fn continuous(&self) -> bool {
        self.continuous
    }

    /// Gravity along y.
    #[getter]
    fn gravity(&self) -> f64 {
        self.config.gravity
    }

    /// Whether wind and turbulence act.
    #[getter]
    fn enable_wind(&self) -> bool {
        self.config.enable_wind
    }

    /// Peak wind force.
    #[getter]
    fn wind_power(&self) -> f64 {
        self.config.wind_power
    }

    /// Peak turbulence torque.
    #[getter]
    fn turbulence_power(&self) -> f64 {
        self.config.turbulence_power
    }

    /// Gymnasium's warnings for values outside its recommended ranges.
    #[pyo3(name = "_config_warnings")]
    fn config_warnings(&self) -> Vec<String> {
        self.config.warnings()
    }

    /// The generator's numpy `PCG64` state as `(state, inc, has_uint32,
    /// uinteger)`, or `None` before it exists.
    #[pyo3(name = "_rng_state")]
    fn rng_state(&self) -> PyResult<Option<(u128, u128, bool, u32)>> {
        Ok(self
            .state()?
            .env
            .rng_state()
            .map(|s| (s.state, s.inc, s.has_uint32, s.uinteger)))
    }

    /// Replaces the generator's state (what assigning `np_random` does).
    #[pyo3(name = "_set_rng_state")]
    fn set_rng_state(
        &self,
        state: u128,
        inc: u128,
        has_uint32: bool,
        uinteger: u32,
    ) -> PyResult<()> {
        self.state()?.env.set_rng_state(Pcg64State {
            state,
            inc,
            has_uint32,
            uinteger,
        });
        Ok(())
    }

    /// Gymnasium's public episode state as a dict, or `None` before the
    /// first reset (what `LunarLanderEnv`'s properties read). Keys:
    /// `wind_idx`, `torque_idx` (only with wind), `game_over`,
    /// `prev_shaping`, `helipad_x1`, `helipad_x2`, `helipad_y`, `terrain_x`,
    /// `terrain_y`, `bodies` (hull, left leg, right leg: `((x, y), angle,
    /// (vx, vy), omega)`) and `ground_contact`.
    #[pyo3(name = "_public_state")]
    fn public_state<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let mut state = self.state()?;
        if let Some(dict) = &state.public {
            return Ok(Some(dict.bind(py).clone()));
        }
        let Some(s) = state.env.public_state() else {
            return Ok(None);
        };
        let dict = PyDict::new(py);
        if let (Some(wind), Some(torque)) = (s.wind_idx, s.torque_idx) {
            dict.set_item("wind_idx", wind)?;
            dict.set_item("torque_idx", torque)?;
        }
        dict.set_item("game_over", s.game_over)?;
        dict.set_item("prev_shaping", s.prev_shaping)?;
        dict.set_item("helipad_x1", s.helipad_x1)?;
        dict.set_item("helipad_x2", s.helipad_x2)?;
        dict.set_item("helipad_y", s.helipad_y)?;
        dict.set_item("terrain_x", PyTuple::new(py, s.terrain_x)?)?;
        dict.set_item("terrain_y", PyTuple::new(py, s.terrain_y)?)?;
        let body = |b: lunarlab_env::BodyState| {
            let f = f64::from;
            (
                (f(b.position.0), f(b.position.1)),
                f(b.angle),
                (f(b.linear_velocity.0), f(b.linear_velocity.1)),
                f(b.angular_velocity),
            )
        };
        let bodies = [body(s.lander), body(s.legs[0]), body(s.legs[1])];
        dict.set_item("bodies", bodies)?;
        dict.set_item("ground_contact", s.ground_contact)?;
        state.public = Some(dict.clone().unbind());
        Ok(Some(dict))
    }

    /// Gymnasium's `_np_random_seed`.
    #[getter(_np_random_seed)]
    fn np_random_seed<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Ok(match self.state()?.np_random_seed {
            None => None,
            Some(SeedRecord::Known(seed)) => Some(seed.into_pyobject(py)?.into_any()),
            Some(SeedRecord::Unknown) => Some((-1i64).into_pyobject(py)?.into_any()),
        })
    }

    /// Set by gymnasium's `np_random` setter (to -1) and `np_random_seed`.
    #[setter(_np_random_seed)]
    fn set_np_random_seed(&self, seed: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let record = seed
            .filter(|s| !s.is_none())
            .map(|seed| match seed.extract::<u128>() {
                Ok(seed) => SeedRecord::Known(seed),
                Err(_) => SeedRecord::Unknown,
            });
        self.state()?.np_random_seed = record;
        Ok(())
    }
}

/// A reset seed as gymnasium accepts it: a non-negative integer (here also
/// a numpy integer), at most 64 bits wide.
pub(crate) fn parse_seed(seed: &Bound<'_, PyAny>) -> PyResult<u64> {
    if seed.is_instance_of::<pyo3::types::PyFloat>() {
        return Err(errors::bad_seed(seed));
    }
    seed.extract::<u64>().map_err(|_| errors::bad_seed(seed))
}

/// One action as gymnasium's action space holds it: an integer for the
/// discrete lander, a pair of floats (float32 or float64) for the continuous.
fn parse_action(py: Python<'_>, action: &Bound<'_, PyAny>, continuous: bool) -> PyResult<Action> {
    if !continuous {
        if action.is_instance_of::<pyo3::types::PyFloat>() {
            return Err(bad_discrete(py, action));
        }
        let index = action
            .extract::<i64>()
            .map_err(|_| bad_discrete(py, action))?;
        return u8::try_from(index)
            .ok()
            .filter(|&a| a <= 3)
            .map(Action::Discrete)
            .ok_or_else(|| {
                errors::env_error(py, lunarlab_env::EnvError::DiscreteActionOutOfRange(index))
            });
    }
    let pair = if let Ok(array) = action.cast::<PyArray1<f32>>() {
        let array: PyReadonlyArray1<f32> = array.readonly();
        array
            .as_slice()
            .ok()
            .and_then(|s| <[f32; 2]>::try_from(s).ok())
            .map(|[a, b]| [f64::from(a), f64::from(b)])
    } else if let Ok(array) = action.cast::<PyArray1<f64>>() {
        let array: PyReadonlyArray1<f64> = array.readonly();
        array
            .as_slice()
            .ok()
            .and_then(|s| <[f64; 2]>::try_from(s).ok())
    } else {
        action.extract::<[f64; 2]>().ok()
    };
    let Some(pair) = pair else {
        return Err(errors::invalid_action(
            py,
            format!(
                "invalid action {}: continuous actions are two floats [main, lateral], e.g. np.array([0.5, -0.8], dtype=np.float32)",
                shown(action)
            ),
        ));
    };
    if !pair.iter().all(|v| v.is_finite()) {
        return Err(errors::env_error(
            py,
            lunarlab_env::EnvError::NonFiniteAction(pair[0], pair[1]),
        ));
    }
    Ok(Action::Continuous(pair))
}

fn bad_discrete(py: Python<'_>, action: &Bound<'_, PyAny>) -> PyErr {
    errors::invalid_action(
        py,
        format!(
            "invalid action {}: discrete actions are the integers 0 (noop), 1 (left), 2 (main) and 3 (right)",
            shown(action)
        ),
    )
}

/// `repr(value)` and its type, for error messages.
pub(crate) fn shown(value: &Bound<'_, PyAny>) -> String {
    let repr = value
        .repr()
        .map_or_else(|_| "?".to_string(), |r| r.to_string());
    let type_name = value
        .get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string());
    format!("{repr} ({type_name})")
}
