//! Rust errors as the Python exceptions a gymnasium user catches, with the
//! Rust message unchanged.
//!
//! The exception classes live in `lunarlab/errors.py` (they subclass both
//! gymnasium's and Python's own, which a Rust-defined class cannot); they are
//! looked up only when an error is raised.

use std::sync::{Mutex, MutexGuard};

use lunarlab_env::EnvError;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyType;

/// A plain `ValueError`.
pub(crate) fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// `lunarlab.errors.<name>` (or gymnasium's `ResetNeeded`), raised with
/// `message`; a `ValueError` if the class cannot be found.
fn raise(py: Python<'_>, module: &str, name: &str, message: String) -> PyErr {
    let class = py
        .import(module)
        .and_then(|m| m.getattr(name))
        .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
    match class {
        Ok(class) => PyErr::from_type(class, message),
        Err(_) => value_error(message),
    }
}

/// An action the environment cannot take: `lunarlab.errors.InvalidAction`
/// (a `gymnasium.error.InvalidAction` and a `ValueError`).
pub(crate) fn invalid_action(py: Python<'_>, message: String) -> PyErr {
    raise(py, "lunarlab.errors", "InvalidAction", message)
}

/// A bad configuration, seed or value: `lunarlab.errors.InvalidConfig` (a
/// `ValueError`).
pub(crate) fn invalid_config(py: Python<'_>, message: String) -> PyErr {
    raise(py, "lunarlab.errors", "InvalidConfig", message)
}

/// `lunarlab.InvalidDemos`: a demonstrations file lunarlab refuses.
pub(crate) fn invalid_demos(py: Python<'_>, message: String) -> PyErr {
    raise(py, "lunarlab.errors", "InvalidDemos", message)
}

/// An error's message followed by its causes', joined by `: `, as the
/// command line prints it.
pub(crate) fn chain(err: &dyn std::error::Error) -> String {
    let mut message = err.to_string();
    let mut source = err.source();
    while let Some(cause) = source {
        message.push_str(": ");
        message.push_str(&cause.to_string());
        source = cause.source();
    }
    message
}

/// The environment's own error, as the matching Python exception.
pub(crate) fn env_error(py: Python<'_>, err: EnvError) -> PyErr {
    let message = err.to_string();
    match err {
        EnvError::Config(_) => invalid_config(py, message),
        EnvError::DiscreteActionOutOfRange(_)
        | EnvError::NonFiniteAction(..)
        | EnvError::WrongActionKind { .. } => invalid_action(py, message),
        EnvError::StepBeforeReset | EnvError::EpisodeOver | EnvError::CopyEpisodeOver { .. } => {
            raise(py, "gymnasium.error", "ResetNeeded", message)
        }
        EnvError::BatchSize { .. } | EnvError::MixedConfigs => value_error(message),
    }
}

/// A seed gymnasium would refuse: not an integer, negative, or (lunarlab's
/// limit) wider than 64 bits.
pub(crate) fn bad_seed(seed: &Bound<'_, PyAny>) -> PyErr {
    let shown = seed
        .repr()
        .map_or_else(|_| "?".to_string(), |r| r.to_string());
    value_error(format!(
        "invalid seed {shown}: seeds are integers from 0 to 2**64 - 1"
    ))
}

/// The object's state, or a `RuntimeError` if another Python thread is using
/// it (gymnasium environments are not thread-safe; waiting here while that
/// thread needs the GIL back would deadlock).
pub(crate) fn lock<'a, T>(state: &'a Mutex<T>) -> PyResult<MutexGuard<'a, T>> {
    state.try_lock().map_err(|_| {
        pyo3::exceptions::PyRuntimeError::new_err(
            "this object is in use by another thread; gymnasium environments are not thread-safe",
        )
    })
}
