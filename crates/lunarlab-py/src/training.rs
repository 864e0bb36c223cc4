//! Training, evaluation and run folders from Python: the library calls
//! `lunarlab train` and `lunarlab eval` make, so a run folder made from
//! Python is the one the command line makes (apart from the command it
//! records). `python/lunarlab/runs.py` wraps these into `lunarlab.train`,
//! `lunarlab.evaluate`, `lunarlab.open_run` and the `Run` class.
//!
//! Training runs on its own threads with the GIL released; the calling
//! thread wakes every [`POLL`] to hand the seeds' progress to a Python
//! callback and to ask Python whether Ctrl-C was pressed. Ctrl-C asks the
//! trainers to stop at the end of their episode, as it does on the command
//! line: each writes a checkpoint, and then `KeyboardInterrupt` is raised.

use lunarlab_env::seeds::EVAL_SEED_BASE;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use lunarlab_train::{
    check_seeds, jobs_for, parse_seeds, resolve, Budget, Busy, Existing, Origin, Overrides,
    Protocol, Run, SeedProgress, Snapshot, TrainError, TrainOptions,
};
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors;

/// How often the calling thread shows progress and looks for Ctrl-C.
const POLL: Duration = Duration::from_millis(100);

/// The seeds of a run, as Python gives them: `"0..5"`, or integers.
#[derive(FromPyObject)]
pub(crate) enum Seeds {
    /// `"0..5"`, `"1,3,7"` or `"4"`, as `lunarlab train --seeds` reads it.
    Text(String),
    /// A list of run seeds.
    List(Vec<u64>),
}

/// Creates a run folder as `lunarlab train` does before training: the
/// configuration resolved from `preset`, `config_file` and `sets` (`key=value`
/// strings, as `--set` takes them) and `tensorboard` (`--tensorboard`),
/// checked, with nothing written if any of it is invalid. Returns the
/// folder's path.
#[pyfunction]
#[pyo3(signature = (*, preset, algo, heuristic, protocol, config_file, sets, seeds, out, force, command, tensorboard=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn create_run(
    py: Python<'_>,
    preset: Option<String>,
    algo: Option<String>,
    heuristic: Option<String>,
    protocol: &str,
    config_file: Option<PathBuf>,
    sets: Vec<String>,
    seeds: Seeds,
    out: Option<PathBuf>,
    force: bool,
    command: Vec<String>,
    tensorboard: Option<PathBuf>,
) -> PyResult<PathBuf> {
    let created = (|| {
        let config = resolve(&Overrides {
            preset: preset.as_deref(),
            file: config_file.as_deref(),
            algo: algo.as_deref(),
            heuristic: heuristic.as_deref(),
            protocol: Protocol::from_name(protocol)?,
            tensorboard: tensorboard.as_deref(),
            sets: &sets,
        })?;
        let seeds = match seeds {
            Seeds::Text(text) => parse_seeds(&text)?,
            Seeds::List(seeds) => {
                check_seeds(&seeds)?;
                seeds
            }
        };
        let out = out.unwrap_or_else(|| lunarlab_train::default_out(&config, preset.as_deref()));
        let origin = Origin {
            preset,
            command,
            version: lunarlab_version::version(),
        };
        let existing = if force {
            Existing::Replace
        } else {
            Existing::Refuse
        };
        Run::create(&out, &config, &seeds, &origin, existing)
    })();
    created
        .map(|run| run.path().to_path_buf())
        .map_err(|err| train_error(py, err))
}

/// Trains every unfinished seed of the run folder at `path` (all of a new
/// one), `jobs` at a time, and writes its summary. `on_progress`, if given,
/// is called about every [`POLL`] with a list of one dict per seed
/// started. Ctrl-C checkpoints every seed and raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (path, *, jobs, checkpoint_every, eval_episodes, wait, on_progress))]
pub(crate) fn train_run(
    py: Python<'_>,
    path: PathBuf,
    jobs: Option<usize>,
    checkpoint_every: u64,
    eval_episodes: usize,
    wait: bool,
    on_progress: Option<Py<PyAny>>,
) -> PyResult<()> {
    if checkpoint_every == 0 {
        return Err(errors::invalid_config(
            py,
            "checkpoint_every = 0 is out of range; allowed: at least 1".into(),
        ));
    }
    if eval_episodes == 0 {
        return Err(errors::invalid_config(
            py,
            "eval_episodes = 0 is out of range; allowed: at least 1".into(),
        ));
    }
    let run = Run::open(&path)
        .map_err(|err| train_error(py, err))?
        .when_busy(if wait { Busy::Wait } else { Busy::Refuse });
    let jobs = jobs_for(jobs, run.seeds().len());
    let progress = Shown::default();
    let stop = AtomicBool::new(false);
    let interrupted = || stop.load(Ordering::SeqCst);
    let options = TrainOptions {
        checkpoint_every,
        eval_episodes,
        interrupted: &interrupted,
        progress: &progress,
        threads_per_seed: lunarlab_train::threads_per_seed(1, 1),
    };
    let (trained, failure) = watched(py, &progress, on_progress.as_ref(), &stop, || {
        run.train(jobs, &options)
    });
    let trained = trained.map_err(|err| train_error(py, err))?;
    match failure {
        Some(err) if err.is_instance_of::<PyKeyboardInterrupt>(py) => {
            Err(PyKeyboardInterrupt::new_err(format!(
                "training interrupted: checkpoints are in {path}; resume with lunarlab.open_run({path:?}).resume()",
                path = run.path().display().to_string()
            )))
        }
        Some(err) => Err(err),
        None if trained.is_none() => Err(pyo3::exceptions::PyRuntimeError::new_err(
            "training stopped before every seed finished",
        )),
        None => Ok(()),
    }
}

/// Runs `work` on a thread of its own with the GIL released, while this
/// thread, every [`POLL`], hands `progress` to `on_progress` and asks
/// Python whether a signal came (Ctrl-C). The first Python error (the
/// `KeyboardInterrupt`, or one the callback raised) sets `stop`, which the
/// work polls between episodes to checkpoint and return; it is returned
/// beside the work's result once the work has stopped. A panic in the work
/// is raised here (pyo3 turns it into a `PanicException`).
pub(crate) fn watched<R: Send>(
    py: Python<'_>,
    progress: &Shown,
    on_progress: Option<&Py<PyAny>>,
    stop: &AtomicBool,
    work: impl FnOnce() -> R + Send,
) -> (R, Option<PyErr>) {
    let mut failure: Option<PyErr> = None;
    let outcome = std::thread::scope(|scope| {
        let worker = scope.spawn(work);
        let show = |failure: &mut Option<PyErr>| {
            let shown = on_progress.map_or(Ok(()), |callback| {
                callback.call1(py, (progress.to_python(py)?,)).map(drop)
            });
            if let Err(err) = py.check_signals().and(shown) {
                stop.store(true, Ordering::SeqCst);
                failure.get_or_insert(err);
            }
        };
        while !worker.is_finished() {
            py.detach(|| std::thread::park_timeout(POLL));
            show(&mut failure);
        }
        let outcome = py.detach(|| worker.join());
        show(&mut failure);
        outcome
    });
    match outcome {
        Ok(result) => (result, failure),
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

/// Evaluates every seed of the run at `path` on `episodes` held-out
/// episodes from reset seed 2^40 + `seed_offset`, as `lunarlab eval` does,
/// records it in the run's `eval.json` and returns that file's JSON.
#[pyfunction]
#[pyo3(signature = (path, *, episodes, seed_offset, epsilon))]
pub(crate) fn evaluate_run(
    py: Python<'_>,
    path: PathBuf,
    episodes: usize,
    seed_offset: u64,
    epsilon: f64,
) -> PyResult<String> {
    if episodes == 0 {
        return Err(errors::invalid_config(
            py,
            "episodes = 0 is out of range; allowed: at least 1".into(),
        ));
    }
    if !(0.0..=1.0).contains(&epsilon) {
        return Err(errors::invalid_config(
            py,
            format!("epsilon = {epsilon} is out of range; allowed: 0 to 1"),
        ));
    }
    let Some(seed_base) = EVAL_SEED_BASE.checked_add(seed_offset) else {
        return Err(errors::invalid_config(
            py,
            format!("seed_offset = {seed_offset} is out of range; allowed: below 2^64 - 2^40"),
        ));
    };
    let report = py
        .detach(|| {
            let run = Run::open(&path)?;
            run.evaluate_and_record(episodes, seed_base, epsilon)
        })
        .map_err(|err| train_error(py, err))?;
    Ok(serde_json::to_string(&report).expect("an evaluation serialises"))
}

/// What a run folder holds, as JSON: its manifest, configuration (TOML
/// text), each seed's result (`null` until it finishes) and the summary.
#[pyfunction]
pub(crate) fn run_info(py: Python<'_>, path: PathBuf) -> PyResult<String> {
    let run = Run::open(&path).map_err(|err| train_error(py, err))?;
    let results: serde_json::Map<String, serde_json::Value> = run
        .seeds()
        .iter()
        .map(|&seed| {
            let result = run
                .result(seed)
                .map(|r| serde_json::to_value(r).expect("a result serialises"));
            (seed.to_string(), result.unwrap_or_default())
        })
        .collect();
    let info = serde_json::json!({
        "path": run.path(),
        "manifest": run.manifest(),
        "config": run.config().to_toml(),
        "family": run.config().agent.family().name(),
        "results": results,
    });
    Ok(info.to_string())
}

/// One seed's table as JSON rows: `"episodes"` (one row per training
/// episode) or `"validation"` (one per validation check).
#[pyfunction]
pub(crate) fn run_table(py: Python<'_>, path: PathBuf, seed: u64, table: &str) -> PyResult<String> {
    let run = Run::open(&path).map_err(|err| train_error(py, err))?;
    let rows = match table {
        "episodes" => run
            .log(seed)
            .map(|rows| serde_json::to_string(&rows).expect("a log serialises")),
        "validation" => run
            .validation(seed)
            .map(|rows| serde_json::to_string(&rows).expect("checks serialise")),
        other => {
            return Err(errors::value_error(format!(
                "unknown table {other:?}; allowed: episodes, validation"
            )))
        }
    };
    rows.map_err(|err| train_error(py, err))
}

/// The seeds' progress as the trainers last told it, the notes not yet
/// shown and (for a reproduction) the overall line.
#[derive(Default)]
pub(crate) struct Shown {
    seeds: Arc<Mutex<Vec<SeedLine>>>,
    notes: Arc<Mutex<Vec<(String, String)>>>,
    overall: Mutex<Option<String>>,
}

/// One seed's latest numbers.
struct SeedLine {
    label: String,
    budget: Budget,
    snapshot: Snapshot,
    finished: Option<String>,
}

/// A seed's handle on its line.
struct SeedHandle {
    seeds: Arc<Mutex<Vec<SeedLine>>>,
    index: usize,
}

impl lunarlab_train::Progress for Shown {
    fn seed(&self, label: &str, budget: Budget) -> Box<dyn SeedProgress> {
        let mut seeds = self.seeds.lock().unwrap_or_else(|e| e.into_inner());
        seeds.push(SeedLine {
            label: label.to_string(),
            budget,
            snapshot: Snapshot::default(),
            finished: None,
        });
        Box::new(SeedHandle {
            seeds: Arc::clone(&self.seeds),
            index: seeds.len() - 1,
        })
    }

    fn note(&self, label: &str, message: &str) {
        let mut notes = self.notes.lock().unwrap_or_else(|e| e.into_inner());
        notes.push((label.to_string(), message.to_string()));
    }
}

impl SeedProgress for SeedHandle {
    fn update(&mut self, snapshot: &Snapshot) {
        let mut seeds = self.seeds.lock().unwrap_or_else(|e| e.into_inner());
        seeds[self.index].snapshot = *snapshot;
    }

    fn finish(&mut self, message: &str) {
        let mut seeds = self.seeds.lock().unwrap_or_else(|e| e.into_inner());
        seeds[self.index].finished = Some(message.to_string());
    }
}

impl Shown {
    /// Tells a note about `label` (a stage that ended).
    pub(crate) fn note(&self, label: &str, message: &str) {
        lunarlab_train::Progress::note(self, label, message);
    }

    /// Replaces the overall line.
    pub(crate) fn overall(&self, line: &str) {
        *self.overall.lock().unwrap_or_else(|e| e.into_inner()) = Some(line.to_string());
    }

    /// The lines as Python dicts (`label`, `total`, `unit`, `episode`,
    /// `env_steps`, `mean_100`, `epsilon`, `validation`, `finished`), and
    /// the notes not yet handed over, each as a dict with `label` and
    /// `note`, and the overall line, if there is one, as a dict with
    /// `overall`.
    fn to_python<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let lines = PyList::empty(py);
        let seeds = self.seeds.lock().unwrap_or_else(|e| e.into_inner());
        for line in seeds.iter() {
            let (total, unit) = match line.budget {
                Budget::Episodes(n) => (n, "episodes"),
                Budget::EnvSteps(n) => (n, "steps"),
            };
            let s = &line.snapshot;
            let dict = PyDict::new(py);
            dict.set_item("label", &line.label)?;
            dict.set_item("total", total)?;
            dict.set_item("unit", unit)?;
            dict.set_item("episode", s.episode)?;
            dict.set_item("env_steps", s.env_steps)?;
            dict.set_item("mean_100", s.mean_100)?;
            dict.set_item("epsilon", s.epsilon)?;
            dict.set_item("validation", s.validation)?;
            dict.set_item("finished", &line.finished)?;
            lines.append(dict)?;
        }
        let mut notes = self.notes.lock().unwrap_or_else(|e| e.into_inner());
        for (label, note) in notes.drain(..) {
            let dict = PyDict::new(py);
            dict.set_item("label", label)?;
            dict.set_item("note", note)?;
            lines.append(dict)?;
        }
        if let Some(line) = self
            .overall
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
        {
            let dict = PyDict::new(py);
            dict.set_item("overall", line)?;
            lines.append(dict)?;
        }
        Ok(lines)
    }
}

/// A training error as the Python exception a user catches: a bad
/// configuration, seed or value as `lunarlab.InvalidConfig`; a run folder
/// that exists or is missing as `FileExistsError` / `FileNotFoundError`;
/// a seed another process trains as `BlockingIOError`; a file that cannot
/// be read or written as `OSError`; anything else as `ValueError` (a
/// damaged or foreign file). The message is each layer's, joined by `: `,
/// as the command line prints it.
/// The reset seeds of the first `episodes` training episodes of run seed
/// `run_seed`, as every lunarlab trainer draws them: a file of episodes
/// recorded with them stands where the controller's demonstrations would.
#[pyfunction]
pub(crate) fn training_seeds(py: Python<'_>, run_seed: u64, episodes: usize) -> PyResult<Vec<u64>> {
    if run_seed >= lunarlab_env::seeds::MAX_RUN_SEED {
        return Err(errors::invalid_config(
            py,
            format!("run_seed = {run_seed} is out of range; allowed: below 2^32"),
        ));
    }
    let (_, mut seeds) = lunarlab_episode::EpisodeSeeds::for_run(run_seed);
    Ok((0..episodes).map(|_| seeds.next_seed()).collect())
}

pub(crate) fn train_error(py: Python<'_>, err: TrainError) -> PyErr {
    use lunarlab_runs::RunError;
    use pyo3::exceptions::{PyBlockingIOError, PyFileExistsError, PyFileNotFoundError, PyOSError};
    let message = errors::chain(&err);
    match &err {
        TrainError::UnknownPreset(_)
        | TrainError::UnknownAlgorithm { .. }
        | TrainError::NoAlgorithm(_)
        | TrainError::PresetFamily { .. }
        | TrainError::Toml { .. }
        | TrainError::Set { .. }
        | TrainError::Invalid { .. }
        | TrainError::Range(_)
        | TrainError::Protocol(_)
        | TrainError::Seeds(_)
        | TrainError::SeedTwice(_)
        | TrainError::GreedyOnly(_)
        | TrainError::SeedRange(_)
        | TrainError::NoSeed { .. } => errors::invalid_config(py, message),
        TrainError::Demos { .. }
        | TrainError::FewDemos { .. }
        | TrainError::DemosChanged { .. } => errors::invalid_demos(py, message),
        TrainError::Run(RunError::Exists { .. }) | TrainError::OtherConfig(_) => {
            PyFileExistsError::new_err(message)
        }
        TrainError::Run(RunError::Missing { .. }) => PyFileNotFoundError::new_err(message),
        TrainError::SeedBusy { .. } | TrainError::ReplaceBusy { .. } => {
            PyBlockingIOError::new_err(message)
        }
        TrainError::Read { .. }
        | TrainError::Write { .. }
        | TrainError::Run(RunError::Io { .. }) => PyOSError::new_err(message),
        _ => errors::value_error(message),
    }
}
