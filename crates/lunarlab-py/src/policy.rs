//! `load_policy`: a trained lunarlab agent (DQN weights or a tile-coded
//! table) as a Python callable giving greedy actions and Q-values.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use lunarlab_train::{Run, Trainer};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{errors, observations};

/// A trained agent acting greedily, as `lunarlab eval` evaluates it: with
/// its best-validated policy when the run selects that one.
#[pyclass(module = "lunarlab._lunarlab")]
pub struct Policy {
    trainer: Mutex<Box<dyn Trainer>>,
    run: Run,
    seed: u64,
}

#[pymethods]
impl Policy {
    /// Greedy actions. A discrete agent: an `int` for one observation
    /// (8,), an int64 array (N,) for a batch (N, 8). A continuous agent
    /// (SAC, TD3): a float32 array (2,) in gymnasium's Box(-1, 1, (2,)),
    /// or (N, 2) for a batch.
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (batch, single) = observations(py, obs)?;
        let trainer = self.trainer.lock().map_err(|_| poisoned())?;
        let mut policy = trainer.policy(0.0);
        let actions: Vec<lunarlab_env::Action> = batch.iter().map(|o| policy.act(o)).collect();
        if self.run.config().agent.env().continuous {
            let values: Vec<f32> = actions
                .iter()
                .flat_map(|a| match a {
                    // The f32 actions the actor computed, widened for the env.
                    lunarlab_env::Action::Continuous(v) => v.map(|x| x as f32),
                    lunarlab_env::Action::Discrete(_) => [f32::NAN; 2],
                })
                .collect();
            let array = PyArray1::from_vec(py, values);
            if single {
                return Ok(array.into_any());
            }
            return Ok(array.reshape([batch.len(), 2])?.into_any());
        }
        let actions: Vec<i64> = actions
            .iter()
            .map(|a| match a {
                lunarlab_env::Action::Discrete(a) => i64::from(*a),
                lunarlab_env::Action::Continuous(_) => -1,
            })
            .collect();
        if single {
            return Ok(actions[0].into_pyobject(py)?.into_any());
        }
        Ok(PyArray1::from_vec(py, actions).into_any())
    }

    /// Q-values: float64 (4,) for one observation, (N, 4) for a batch; a
    /// `ValueError` for a continuous agent, which has none per action.
    fn q_values<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (batch, single) = observations(py, obs)?;
        let trainer = self.trainer.lock().map_err(|_| poisoned())?;
        let algorithm = self.run.config().agent.algorithm();
        let no_values = || {
            errors::value_error(lunarlab_train::TrainError::NoActionValues(algorithm).to_string())
        };
        let values: Vec<f64> = batch
            .iter()
            .map(|o| trainer.q_values(o).ok_or_else(no_values))
            .collect::<PyResult<Vec<_>>>()?
            .concat();
        let array = PyArray1::from_vec(py, values);
        if single {
            return Ok(array.into_any());
        }
        Ok(array
            .reshape([batch.len(), lunarlab_env::ACTIONS])?
            .into_any())
    }

    /// The algorithm, as `lunarlab train --algo` names it.
    #[getter]
    fn algorithm(&self) -> &'static str {
        self.run.config().agent.algorithm()
    }

    /// The heuristic mode it trained with (`off`, `vanishing`, ...).
    #[getter]
    fn heuristic(&self) -> &'static str {
        self.run.config().agent.heuristic_mode()
    }

    /// The training seed of this agent.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// The run folder.
    #[getter]
    fn run_dir(&self) -> PathBuf {
        self.run.path().to_path_buf()
    }

    /// The environment it trained in, as `gymnasium.make` kwargs.
    #[getter]
    fn env_kwargs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let env = self.run.config().agent.env();
        let kwargs = PyDict::new(py);
        kwargs.set_item("continuous", env.continuous)?;
        kwargs.set_item("gravity", env.gravity)?;
        kwargs.set_item("enable_wind", env.enable_wind)?;
        kwargs.set_item("wind_power", env.wind_power)?;
        kwargs.set_item("turbulence_power", env.turbulence_power)?;
        kwargs.set_item("max_episode_steps", env.max_episode_steps)?;
        Ok(kwargs)
    }

    fn __repr__(&self) -> String {
        format!(
            "<lunarlab.Policy {} (heuristic {}) seed {} from {}>",
            self.algorithm(),
            self.heuristic(),
            self.seed,
            self.run.path().display()
        )
    }
}

fn poisoned() -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err("the policy panicked earlier and cannot be used")
}

/// Loads a trained agent from a run folder (the one `lunarlab train --out`
/// wrote) or one of its `seed-N` folders. A run of several seeds needs
/// `seed=`; a seed folder names its own. A finished seed's files are
/// checked against the sizes and sha256 its `result.json` recorded (by
/// `Run::load_seed`, as for `lunarlab eval`): a damaged one is a
/// `ValueError` naming the file and both checksums.
#[pyfunction]
#[pyo3(signature = (path, seed = None))]
pub fn load_policy(path: PathBuf, seed: Option<u64>) -> PyResult<Policy> {
    let (run_path, folder_seed) = locate(&path)?;
    let run = Run::open(&run_path).map_err(|e| errors::value_error(e.to_string()))?;
    let seed = match (folder_seed, seed) {
        (Some(folder), Some(asked)) if folder != asked => {
            return Err(errors::value_error(format!(
                "{} is seed {folder}'s folder, but seed={asked} was asked for",
                path.display()
            )))
        }
        (Some(folder), _) => folder,
        (None, Some(asked)) => asked,
        (None, None) => match run.seeds() {
            [only] => *only,
            seeds => {
                return Err(errors::value_error(format!(
                    "the run at {} has seeds {seeds:?}: pass seed= to choose one",
                    run_path.display()
                )))
            }
        },
    };
    let trainer = run
        .load_seed(seed)
        .map_err(|e| errors::value_error(e.to_string()))?;
    Ok(Policy {
        trainer: Mutex::new(trainer),
        run,
        seed,
    })
}

/// The run folder and, for a `seed-N` folder inside one, its seed.
fn locate(path: &Path) -> PyResult<(PathBuf, Option<u64>)> {
    if path.join(lunarlab_runs::MANIFEST).is_file() {
        return Ok((path.to_path_buf(), None));
    }
    let seed = path
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_prefix("seed-"))
        .and_then(|n| n.parse::<u64>().ok());
    match (seed, path.parent()) {
        (Some(seed), Some(parent)) if parent.join(lunarlab_runs::MANIFEST).is_file() => {
            Ok((parent.to_path_buf(), Some(seed)))
        }
        _ => Err(pyo3::exceptions::PyFileNotFoundError::new_err(format!(
            "no lunarlab run at {}: expected a run folder with {} (made by `lunarlab train --out DIR`) or a seed-N folder inside one",
            path.display(),
            lunarlab_runs::MANIFEST
        ))),
    }
}
