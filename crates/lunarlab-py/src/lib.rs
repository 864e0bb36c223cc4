//! `lunarlab._lunarlab`: the Rust half of the `lunarlab` Python package.
//!
//! The classes here are the fast cores; `python/lunarlab` wraps them into a
//! `gymnasium.Env` (which subclasses [`env::Lander`], so `step` and `reset`
//! are these methods, not Python ones), a `gymnasium.vector.VectorEnv`
//! (which hands its numpy arrays to [`vector::VectorLander`] to be filled in
//! place), and `load_policy`. Errors carry the Rust layers' messages, raised
//! as the Python exception a gymnasium user would catch.

#![forbid(unsafe_code)]

mod config;
mod env;
mod errors;
mod frames;
mod policy;
mod reproduction;
mod scoring;
mod training;
mod vector;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use lunarlab_env::{Action, Observation};

/// Gymnasium's landing controller (`gymnasium.envs.box2d.lunar_lander.heuristic`)
/// for one observation, shape (8,), or a batch, shape (N, 8).
///
/// One observation gives an `int` (discrete) or a float32 array of shape (2,)
/// (continuous), as gymnasium's function does; a batch gives an int64 array
/// of shape (N,) or a float32 array of shape (N, 2). Observations are read as
/// float32, the environment's dtype, in which gymnasium's controller computes.
#[pyfunction]
#[pyo3(signature = (obs, continuous = false))]
fn heuristic_action<'py>(
    py: Python<'py>,
    obs: &Bound<'py, PyAny>,
    continuous: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let (batch, single) = observations(py, obs)?;
    let actions = batch
        .iter()
        .map(|o| lunarlab_env::heuristic_action(o, continuous));
    if continuous {
        let throttles: Vec<[f32; 2]> = actions
            .map(|a| match a {
                Action::Continuous([main, lateral]) => [main as f32, lateral as f32],
                Action::Discrete(_) => unreachable!("asked for continuous actions"),
            })
            .collect();
        if single {
            return Ok(PyArray1::from_slice(py, &throttles[0]).into_any());
        }
        let flat: Vec<f32> = throttles.concat();
        Ok(PyArray1::from_vec(py, flat)
            .reshape([throttles.len(), 2])?
            .into_any())
    } else {
        let indices: Vec<i64> = actions
            .map(|a| match a {
                Action::Discrete(a) => i64::from(a),
                Action::Continuous(_) => unreachable!("asked for discrete actions"),
            })
            .collect();
        if single {
            return Ok(indices[0].into_pyobject(py)?.into_any());
        }
        Ok(PyArray1::from_vec(py, indices).into_any())
    }
}

/// Observations given as shape (8,) or (N, 8), as float32 rows, and whether
/// a single one was given.
pub(crate) fn observations<'py>(
    py: Python<'py>,
    obs: &Bound<'py, PyAny>,
) -> PyResult<(Vec<Observation>, bool)> {
    let numpy = py.import("numpy")?;
    let array = numpy.call_method1("asarray", (obs, numpy.getattr("float32")?))?;
    let ndim: usize = array.getattr("ndim")?.extract()?;
    let single = ndim == 1;
    let array = if single {
        array.call_method1("reshape", ((1, -1),))?
    } else {
        array
    };
    let array = array.cast_into::<PyArray2<f32>>().map_err(|_| {
        errors::value_error(format!(
            "observations must have shape (8,) or (N, 8), got {ndim} dimensions"
        ))
    })?;
    let array: PyReadonlyArray2<f32> = array.readonly();
    let shape = array.shape();
    if shape[1] != 8 {
        return Err(errors::value_error(format!(
            "observations must have shape (8,) or (N, 8), got {}",
            if single {
                format!("({},)", shape[1])
            } else {
                format!("({}, {})", shape[0], shape[1])
            }
        )));
    }
    let rows = array
        .as_array()
        .rows()
        .into_iter()
        .map(|row| std::array::from_fn(|i| row[i]))
        .collect();
    Ok((rows, single))
}

/// Runs the `lunarlab` command line with `argv` (the program name first)
/// and returns its exit status, with the GIL released: what the `lunarlab`
/// console script that `pip install .` installs calls. `program` is the
/// command Slurm tasks run (the console script itself).
#[pyfunction]
#[pyo3(signature = (argv, program = None))]
fn cli_main(
    py: Python<'_>,
    argv: Vec<std::ffi::OsString>,
    program: Option<std::path::PathBuf>,
) -> u8 {
    py.detach(|| lunarlab_cli::main_with(argv, program))
}

/// The extension module.
#[pymodule]
fn _lunarlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::Lander>()?;
    m.add_class::<vector::VectorLander>()?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(heuristic_action, m)?)?;
    m.add_function(wrap_pyfunction!(cli_main, m)?)?;
    m.add_function(wrap_pyfunction!(policy::load_policy, m)?)?;
    m.add_function(wrap_pyfunction!(training::create_run, m)?)?;
    m.add_function(wrap_pyfunction!(training::training_seeds, m)?)?;
    m.add_function(wrap_pyfunction!(training::train_run, m)?)?;
    m.add_function(wrap_pyfunction!(training::evaluate_run, m)?)?;
    m.add_function(wrap_pyfunction!(training::run_info, m)?)?;
    m.add_function(wrap_pyfunction!(training::run_table, m)?)?;
    m.add_function(wrap_pyfunction!(reproduction::reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(scoring::evaluation_of_episodes, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
