//! `lunarlab.reproduce` from Python: the library call `lunarlab reproduce`
//! makes (`lunarlab_reproduce::reproduce`), watched as training is (progress,
//! Ctrl-C that checkpoints and raises `KeyboardInterrupt`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use lunarlab_paper::PaperError;
use lunarlab_reproduce::{
    reproduce as reproduce_paper, Hooks, ReproduceError, Reproduced, Request,
};
use lunarlab_train::Origin;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;

use crate::errors;
use crate::training::{train_error, watched, Shown};

/// Reproduces the paper's tables and figures into `out` with the preset
/// `preset`, as `lunarlab reproduce` does, and returns the report's files
/// and the stages' times as JSON (`{"written": [...], "times": [...]}`).
/// `on_progress` is called as in `train_run`, with the stages' ends as
/// notes and the overall line.
#[pyfunction]
#[pyo3(signature = (*, preset, out, seeds, protocol, sweep, jobs, force, command, on_progress))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn reproduce(
    py: Python<'_>,
    preset: &str,
    out: PathBuf,
    seeds: Option<u64>,
    protocol: Option<&str>,
    sweep: bool,
    jobs: Option<usize>,
    force: bool,
    command: Vec<String>,
    on_progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    let request = Request {
        preset,
        seeds,
        protocol,
        sweep,
        out: &out,
        jobs,
        force,
        train: true,
    };
    let planned = request.plan().map_err(|err| paper_error(py, err))?;
    let progress = Shown::default();
    let stop = AtomicBool::new(false);
    let interrupted = || stop.load(Ordering::SeqCst);
    let on_stage = |t: &lunarlab_reproduce::StageTime| {
        progress.note(
            "stage done",
            &format!("{}: {} runs in {:.1} s", t.stage, t.runs, t.seconds),
        );
    };
    let on_line = |line: &str| progress.overall(line);
    let hooks = Hooks {
        origin: Origin {
            preset: None,
            command,
            version: lunarlab_version::version(),
        },
        interrupted: &interrupted,
        progress: &progress,
        on_stage: &on_stage,
        on_line: &on_line,
        on_trained: &|| {},
    };
    let setup = request.setup(planned, hooks);
    let (reproduced, failure) = watched(py, &progress, on_progress.as_ref(), &stop, || {
        reproduce_paper(&setup)
    });
    let reproduced = reproduced.map_err(|err| paper_error(py, err))?;
    match (failure, reproduced) {
        (Some(err), _) if err.is_instance_of::<PyKeyboardInterrupt>(py) => {
            Err(PyKeyboardInterrupt::new_err(format!(
                "reproduction interrupted: checkpoints are written; call lunarlab.reproduce again with the same arguments to resume (out={:?})",
                out.display().to_string()
            )))
        }
        (Some(err), _) => Err(err),
        (None, Reproduced::Interrupted) => Err(pyo3::exceptions::PyRuntimeError::new_err(
            "the reproduction stopped before it finished",
        )),
        (None, Reproduced::Done { written, times }) => Ok(serde_json::json!({
            "written": written,
            "times": times,
        })
        .to_string()),
    }
}

/// A reproduction's error as the Python exception a user catches: a bad
/// preset, seed count or protocol as `lunarlab.InvalidConfig`, a training
/// error as `train_run` raises it, anything else as `RuntimeError`.
fn paper_error(py: Python<'_>, err: ReproduceError) -> PyErr {
    match err {
        ReproduceError::Paper(PaperError::Plan { .. }) => {
            errors::invalid_config(py, errors::chain(&err))
        }
        ReproduceError::Paper(PaperError::Train(err)) | ReproduceError::Train(err) => {
            train_error(py, err)
        }
        err => pyo3::exceptions::PyRuntimeError::new_err(errors::chain(&err)),
    }
}
