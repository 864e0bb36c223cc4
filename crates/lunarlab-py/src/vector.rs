//! [`VectorLander`]: N landers stepped on a Rust thread pool with the GIL
//! released, writing into the numpy arrays the Python `VectorEnv` hands in.

use std::sync::{Mutex, MutexGuard};

use lunarlab_env::{Action, AutoresetMode, BatchMut, LunarLander, Observation, VectorEnv};
use lunarlab_render::Renderer;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadwriteArray1, PyReadwriteArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;

use crate::config::EnvKwargs;
use crate::env::parse_seed;
use crate::{errors, frames};

/// The vector env, its per-copy renderers, and a reusable action buffer.
struct State {
    vec: VectorEnv,
    renderers: Option<Vec<Renderer>>,
    actions: Vec<Action>,
}

/// The core of `lunarlab.LunarLanderVectorEnv`: use that.
#[pyclass(module = "lunarlab._lunarlab")]
pub struct VectorLander {
    state: Mutex<State>,
    continuous: bool,
    num_envs: usize,
}

impl VectorLander {
    fn state(&self) -> PyResult<MutexGuard<'_, State>> {
        errors::lock(&self.state)
    }
}

#[pymethods]
impl VectorLander {
    #[new]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        autoreset_mode: &str,
        num_threads: usize,
        render_mode: Option<&str>,
        env: EnvKwargs,
    ) -> PyResult<VectorLander> {
        let mode = match autoreset_mode {
            "NextStep" => AutoresetMode::NextStep,
            "SameStep" => AutoresetMode::SameStep,
            "Disabled" => AutoresetMode::Disabled,
            other => {
                return Err(errors::value_error(format!(
                    "autoreset_mode {other:?} is not one of NextStep, SameStep, Disabled"
                )))
            }
        };
        if num_envs == 0 {
            return Err(errors::value_error("num_envs must be at least 1, got 0"));
        }
        if num_threads == 0 {
            return Err(errors::value_error("num_threads must be at least 1, got 0"));
        }
        let renderers = frames::renderer_for(render_mode)?.map(|r| vec![r; num_envs]);
        let config = env.config(py)?;
        let envs = (0..num_envs)
            .map(|_| LunarLander::new_as_gymnasium(config))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| errors::env_error(py, e))?;
        let vec = VectorEnv::from_envs(envs, mode, num_threads.min(num_envs))
            .map_err(|e| errors::env_error(py, e))?;
        Ok(VectorLander {
            state: Mutex::new(State {
                vec,
                renderers,
                actions: Vec::with_capacity(num_envs),
            }),
            continuous: env.continuous,
            num_envs,
        })
    }

    /// Resets the copies `mask` selects (all when `None`), copy `i` with
    /// `seeds[i]`, and writes every copy's observation into `obs` (N, 8).
    #[pyo3(signature = (seeds, mask, obs))]
    fn reset_into(
        &self,
        py: Python<'_>,
        seeds: Vec<Option<Bound<'_, PyAny>>>,
        mask: Option<PyReadonlyArray1<'_, bool>>,
        mut obs: PyReadwriteArray2<'_, f32>,
    ) -> PyResult<()> {
        let seeds = seeds
            .iter()
            .map(|s| {
                s.as_ref()
                    .filter(|s| !s.is_none())
                    .map(parse_seed)
                    .transpose()
            })
            .collect::<PyResult<Vec<_>>>()?;
        let mask = mask.as_ref().map(|m| m.as_slice()).transpose()?;
        let obs = observation_rows(&mut obs, self.num_envs, "obs")?;
        let mut state = self.state()?;
        let state = &mut *state;
        let vec = &mut state.vec;
        py.detach(|| vec.reset_into(&seeds, mask, obs))
            .map_err(|e| errors::env_error(py, e))?;
        if let Some(renderers) = &mut state.renderers {
            for (i, (renderer, env)) in renderers.iter_mut().zip(state.vec.envs()).enumerate() {
                if mask.is_none_or(|m| m[i]) {
                    renderer.reset();
                }
                frames::follow(renderer, env);
            }
        }
        Ok(())
    }

    /// Steps every copy with `actions` (int64 (N,) or float64 (N, 2)) and
    /// writes the results into the given arrays, with the GIL released
    /// while the copies move.
    #[allow(clippy::too_many_arguments)]
    fn step_into(
        &self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        mut obs: PyReadwriteArray2<'_, f32>,
        mut rewards: PyReadwriteArray1<'_, f64>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut ended: PyReadwriteArray1<'_, bool>,
        mut final_obs: PyReadwriteArray2<'_, f32>,
    ) -> PyResult<()> {
        let mut state = self.state()?;
        let state = &mut *state;
        parse_actions(
            py,
            actions,
            self.continuous,
            self.num_envs,
            &mut state.actions,
        )?;
        let batch = BatchMut {
            obs: observation_rows(&mut obs, self.num_envs, "obs")?,
            rewards: rewards.as_slice_mut()?,
            terminated: terminated.as_slice_mut()?,
            truncated: truncated.as_slice_mut()?,
            ended: ended.as_slice_mut()?,
            final_obs: observation_rows(&mut final_obs, self.num_envs, "final_obs")?,
        };
        let (vec, actions) = (&mut state.vec, &state.actions);
        py.detach(|| vec.step_into(actions, batch))
            .map_err(|e| errors::env_error(py, e))?;
        if let Some(renderers) = &mut state.renderers {
            for (renderer, env) in renderers.iter_mut().zip(state.vec.envs()) {
                frames::follow(renderer, env);
            }
        }
        Ok(())
    }

    /// Every copy's current frame, (400, 600, 3) uint8 each, in
    /// `rgb_array` mode; `None` without a render mode.
    fn render<'py>(&self, py: Python<'py>) -> PyResult<Option<Vec<Bound<'py, PyAny>>>> {
        let state = self.state()?;
        let Some(renderers) = &state.renderers else {
            return Ok(None);
        };
        renderers
            .iter()
            .zip(state.vec.envs())
            .map(|(renderer, env)| frames::frame(py, renderer, env))
            .collect::<PyResult<Vec<_>>>()
            .map(Some)
    }

    /// Threads a batch is stepped on.
    #[getter]
    fn num_threads(&self) -> PyResult<usize> {
        Ok(self.state()?.vec.threads())
    }

    /// Gymnasium's warnings for values outside its recommended ranges.
    #[pyo3(name = "_config_warnings")]
    fn config_warnings(&self) -> PyResult<Vec<String>> {
        Ok(self.state()?.vec.config().warnings())
    }
}

/// A (N, 8) float32 array's memory as N observations.
fn observation_rows<'a>(
    array: &'a mut PyReadwriteArray2<'_, f32>,
    n: usize,
    name: &str,
) -> PyResult<&'a mut [Observation]> {
    let shape = array.shape().to_vec();
    if shape != [n, 8] {
        return Err(errors::value_error(format!(
            "{name} must have shape ({n}, 8), got {shape:?}"
        )));
    }
    Ok(bytemuck::cast_slice_mut(array.as_slice_mut()?))
}

/// The batch of actions, refused whole if any one is bad.
fn parse_actions(
    py: Python<'_>,
    actions: &Bound<'_, PyAny>,
    continuous: bool,
    n: usize,
    out: &mut Vec<Action>,
) -> PyResult<()> {
    out.clear();
    if continuous {
        let array = actions.cast::<PyArray2<f64>>().map_err(|_| {
            errors::invalid_action(
                py,
                format!("continuous actions must be a float array of shape ({n}, 2)"),
            )
        })?;
        let array = array.readonly();
        if array.shape() != [n, 2] {
            return Err(errors::invalid_action(
                py,
                format!(
                    "continuous actions must have shape ({n}, 2), got {:?}",
                    array.shape()
                ),
            ));
        }
        let pairs: &[[f64; 2]] = bytemuck::cast_slice(array.as_slice()?);
        for &[main, lateral] in pairs {
            if !(main.is_finite() && lateral.is_finite()) {
                return Err(errors::env_error(
                    py,
                    lunarlab_env::EnvError::NonFiniteAction(main, lateral),
                ));
            }
            out.push(Action::Continuous([main, lateral]));
        }
    } else {
        let array = actions.cast::<PyArray1<i64>>().map_err(|_| {
            errors::invalid_action(
                py,
                format!("discrete actions must be an integer array of shape ({n},)"),
            )
        })?;
        let array: PyReadonlyArray1<i64> = array.readonly();
        if array.shape() != [n] {
            return Err(errors::invalid_action(
                py,
                format!(
                    "discrete actions must have shape ({n},), got {:?}",
                    array.shape()
                ),
            ));
        }
        for &index in array.as_slice()? {
            match u8::try_from(index).ok().filter(|&a| a <= 3) {
                Some(a) => out.push(Action::Discrete(a)),
                None => {
                    return Err(errors::env_error(
                        py,
                        lunarlab_env::EnvError::DiscreteActionOutOfRange(index),
                    ))
                }
            }
        }
    }
    Ok(())
}
