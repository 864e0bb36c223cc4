//! Handing lunarlab's training to Slurm, as it is: no scheduler of our own.
//!
//! A sweep is a [`Plan`]: one task per (run folder, seed), written to
//! `<dir>/tasks.json` beside two `sbatch` scripts. [`submit`] sends the
//! unfinished tasks as one job array and a finishing job (the report, or a
//! run's summary) that depends on it. Each array task runs the same
//! `lunarlab` binary on one seed into the same run folder a local run uses,
//! so a sweep can be inspected, finished or resumed locally. Tasks are
//! requeueable: on the signal Slurm sends before a time limit, the task
//! stops at a checkpoint (exit 130) and its script puts it back in the
//! queue, where it resumes bit for bit. [`status`] and [`wait`] read the
//! queue (`squeue`) and the tasks' own exit records back.
//!
//! The crate knows nothing of agents or the paper: what a task is done means
//! is the caller's (a closure over the run folder).

#![forbid(unsafe_code)]

mod script;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The exit code of a task that stopped at a checkpoint when asked to
/// (SIGTERM or Ctrl-C): its script requeues it.
pub const INTERRUPTED: i32 = 130;

/// The file of the task table inside a sweep's folder.
pub const TASKS: &str = "tasks.json";
/// The file of the last submission's job ids.
pub const SUBMISSION: &str = "submission.json";

/// Everything that can go wrong handing work to Slurm.
#[derive(Debug, Error)]
pub enum SlurmError {
    /// A file of the sweep could not be written.
    #[error("cannot write {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A file of the sweep could not be read or parsed.
    #[error("cannot read {path}: {reason}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// A Slurm command could not be started (Slurm is not installed, or
    /// not on PATH).
    #[error("cannot run {command}: {source} (is Slurm installed? `bash tools/slurm-local.sh start` starts a local cluster)")]
    Spawn {
        /// The command.
        command: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A Slurm command failed.
    #[error("{command} failed: {stderr}")]
    Failed {
        /// The command line.
        command: String,
        /// What it printed on stderr.
        stderr: String,
    },
    /// The index of an array task is not in the table.
    #[error("task {index} is not in {path}, which has {count} tasks")]
    NoTask {
        /// The index asked for.
        index: usize,
        /// The table.
        path: PathBuf,
        /// How many tasks it has.
        count: usize,
    },
    /// A submission of this sweep is still in the queue.
    #[error("{dir} was submitted as job {job}, which is still queued or running: follow it with `lunarlab status {dir}`, or scancel it first")]
    StillQueued {
        /// The sweep's folder.
        dir: PathBuf,
        /// The array job.
        job: String,
    },
}

/// What `--backend slurm` passes on to `sbatch`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SlurmOptions {
    /// The job name (`--job-name`); the finishing job adds `-finish`.
    pub job_name: String,
    /// `--partition`, if any.
    pub partition: Option<String>,
    /// `--time` of each task, if any (Slurm's formats, e.g. `2:00:00`).
    pub time: Option<String>,
    /// `--cpus-per-task`.
    pub cpus_per_task: u32,
    /// `--mem` of each task, if any (e.g. `2G`).
    pub mem: Option<String>,
    /// Tasks running at once (`--array=...%M`), if limited.
    pub max_parallel: Option<u32>,
    /// Seconds before the time limit at which Slurm asks a task to stop
    /// (`--signal=B:TERM@N`): enough for one episode and a checkpoint.
    pub signal_seconds: u32,
    /// Anything else, passed to both `sbatch` calls as given.
    pub sbatch_args: Vec<String>,
}

/// One task: one seed of one run folder.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TaskEntry {
    /// The run folder (absolute).
    pub run: PathBuf,
    /// The training seed.
    pub seed: u64,
    /// A label for logs and status lines (`dqn s3`).
    pub label: String,
}

/// A sweep as Slurm runs it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Plan {
    /// The `lunarlab` binary every task runs (absolute; on a cluster it must
    /// be on the shared filesystem).
    pub binary: PathBuf,
    /// The folder tasks run in (absolute).
    pub workdir: PathBuf,
    /// Write a checkpoint every this many episodes.
    pub checkpoint_every: u64,
    /// Held-out episodes each finished seed is evaluated on.
    pub eval_episodes: usize,
    /// The tasks, by array index.
    pub tasks: Vec<TaskEntry>,
    /// The finishing job's command line (without the binary), run in
    /// `workdir` once every task has left the queue.
    pub finish: Vec<String>,
    /// The `sbatch` options.
    pub options: SlurmOptions,
}

/// Job ids of one submission.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Submission {
    /// The array job, if any task was unfinished.
    pub array_job: Option<String>,
    /// The indices submitted in it.
    pub submitted: Vec<usize>,
    /// The finishing job.
    pub finish_job: String,
}

impl Plan {
    /// Writes `tasks.json` and the two scripts into `dir` (and its `logs/`
    /// and `state/` folders).
    pub fn write(&self, dir: &Path) -> Result<(), SlurmError> {
        for sub in ["logs", "state"] {
            let path = dir.join(sub);
            std::fs::create_dir_all(&path).map_err(|source| SlurmError::Write { path, source })?;
        }
        let json = serde_json::to_string_pretty(self).expect("a plan serialises");
        write(&dir.join(TASKS), json.as_bytes())?;
        write(
            &dir.join(script::ARRAY),
            script::array(self, dir).as_bytes(),
        )?;
        write(
            &dir.join(script::FINISH),
            script::finish(self, dir).as_bytes(),
        )?;
        Ok(())
    }

    /// Reads the plan in `dir`.
    pub fn read(dir: &Path) -> Result<Plan, SlurmError> {
        read_json(&dir.join(TASKS))
    }

    /// Task `index`, as an array task asks for it.
    pub fn task(&self, index: usize, dir: &Path) -> Result<&TaskEntry, SlurmError> {
        self.tasks.get(index).ok_or_else(|| SlurmError::NoTask {
            index,
            path: dir.join(TASKS),
            count: self.tasks.len(),
        })
    }
}

/// Submits the plan written in `dir`: the tasks `is_done` says are not
/// finished as one array, then the finishing job after it
/// (`--dependency=afterany`). Refuses while an earlier submission of the
/// same folder is still in the queue.
pub fn submit(
    dir: &Path,
    plan: &Plan,
    is_done: impl Fn(&TaskEntry) -> bool,
) -> Result<Submission, SlurmError> {
    if let Ok(previous) = read_json::<Submission>(&dir.join(SUBMISSION)) {
        let queued = queue(&previous)?;
        if !queued.is_empty() {
            return Err(SlurmError::StillQueued {
                dir: dir.to_path_buf(),
                job: previous.array_job.unwrap_or(previous.finish_job),
            });
        }
    }
    // Exit records of an earlier submission no longer say anything.
    for index in 0..plan.tasks.len() {
        let _ = std::fs::remove_file(exit_record(dir, index));
    }
    let _ = std::fs::remove_file(dir.join("state").join("finish.exit"));
    let submitted: Vec<usize> = (0..plan.tasks.len())
        .filter(|&i| !is_done(&plan.tasks[i]))
        .collect();
    let common = common_args(&plan.options);
    let array_job = if submitted.is_empty() {
        None
    } else {
        let mut array = format!("--array={}", index_ranges(&submitted));
        if let Some(m) = plan.options.max_parallel {
            array.push_str(&format!("%{m}"));
        }
        let mut args = common.clone();
        args.push(array);
        args.push(dir.join(script::ARRAY).display().to_string());
        Some(sbatch(&args)?)
    };
    let mut args = common;
    if let Some(job) = &array_job {
        args.push(format!("--dependency=afterany:{job}"));
    }
    args.push(dir.join(script::FINISH).display().to_string());
    let finish_job = sbatch(&args)?;
    let submission = Submission {
        array_job,
        submitted,
        finish_job,
    };
    let json = serde_json::to_string_pretty(&submission).expect("a submission serialises");
    write(&dir.join(SUBMISSION), json.as_bytes())?;
    Ok(submission)
}

/// Where a task stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskState {
    /// Its seed has a result.
    Done,
    /// Running in Slurm.
    Running,
    /// Waiting in Slurm's queue (also after a requeue).
    Pending,
    /// Out of the queue without a result: it failed, was cancelled or was
    /// killed (see its log).
    Failed,
    /// Not finished and never submitted.
    NotSubmitted,
}

impl TaskState {
    /// Its name in status lines.
    pub fn name(self) -> &'static str {
        match self {
            TaskState::Done => "done",
            TaskState::Running => "running",
            TaskState::Pending => "pending",
            TaskState::Failed => "failed",
            TaskState::NotSubmitted => "not submitted",
        }
    }
}

/// One task's state, with its log.
#[derive(Debug, Clone)]
pub struct TaskStatus {
    /// Its array index.
    pub index: usize,
    /// Its label.
    pub label: String,
    /// Where it stands.
    pub state: TaskState,
    /// Its exit code, when it has left the queue.
    pub exit_code: Option<i32>,
    /// Its log (appended to by every attempt).
    pub log: PathBuf,
}

/// A sweep's state.
#[derive(Debug, Clone)]
pub struct Status {
    /// Every task.
    pub tasks: Vec<TaskStatus>,
    /// Whether the finishing job is still queued or running.
    pub finish_queued: bool,
    /// Its exit code once it has run.
    pub finish_exit: Option<i32>,
    /// Its log.
    pub finish_log: PathBuf,
}

impl Status {
    /// How many tasks are in `state`.
    pub fn count(&self, state: TaskState) -> usize {
        self.tasks.iter().filter(|t| t.state == state).count()
    }

    /// Nothing of the sweep is left in the queue.
    pub fn settled(&self) -> bool {
        !self.finish_queued
            && self
                .tasks
                .iter()
                .all(|t| !matches!(t.state, TaskState::Running | TaskState::Pending))
    }

    /// Settled with every task done and the finishing job successful.
    pub fn succeeded(&self) -> bool {
        self.settled()
            && self.count(TaskState::Done) == self.tasks.len()
            && self.finish_exit == Some(0)
    }

    /// One line: counts by state and the finishing job.
    pub fn line(&self) -> String {
        let finish = if self.finish_queued {
            "queued".to_string()
        } else {
            match self.finish_exit {
                Some(0) => "done".to_string(),
                Some(code) => format!("failed (exit {code})"),
                None => "not run".to_string(),
            }
        };
        format!(
            "{} tasks: {} done, {} running, {} pending, {} failed; finishing job {finish}",
            self.tasks.len(),
            self.count(TaskState::Done),
            self.count(TaskState::Running),
            self.count(TaskState::Pending),
            self.count(TaskState::Failed),
        )
    }
}

/// The state of every task of the sweep in `dir`: done if `is_done` says
/// so, else what the queue says, else failed if it was submitted.
pub fn status(dir: &Path, is_done: impl Fn(&TaskEntry) -> bool) -> Result<Status, SlurmError> {
    let plan = Plan::read(dir)?;
    let submission = read_json::<Submission>(&dir.join(SUBMISSION)).ok();
    let queued = match &submission {
        Some(s) => queue(s)?,
        None => Vec::new(),
    };
    let tasks = plan
        .tasks
        .iter()
        .enumerate()
        .map(|(index, task)| {
            let in_queue = submission.as_ref().and_then(|s| {
                let array = s.array_job.as_deref()?;
                queued.iter().find_map(|q| {
                    (q.job == array && q.index == Some(index)).then_some(q.state.as_str())
                })
            });
            let exit_code = read_exit(&exit_record(dir, index));
            let state = if is_done(task) {
                TaskState::Done
            } else if let Some(state) = in_queue {
                if state == "RUNNING" || state == "COMPLETING" {
                    TaskState::Running
                } else {
                    TaskState::Pending
                }
            } else if submission
                .as_ref()
                .is_some_and(|s| s.submitted.contains(&index))
            {
                TaskState::Failed
            } else {
                TaskState::NotSubmitted
            };
            TaskStatus {
                index,
                label: task.label.clone(),
                state,
                exit_code,
                log: script::task_log(dir, index),
            }
        })
        .collect();
    let finish_queued = submission
        .as_ref()
        .is_some_and(|s| queued.iter().any(|q| q.job == s.finish_job));
    Ok(Status {
        tasks,
        finish_queued,
        finish_exit: read_exit(&dir.join("state").join("finish.exit")),
        finish_log: dir.join("logs").join("finish.log"),
    })
}

/// Follows the sweep in `dir` until nothing of it is left in the queue,
/// telling `on_poll` its state every `every`; returns the final state.
pub fn wait(
    dir: &Path,
    every: Duration,
    is_done: impl Fn(&TaskEntry) -> bool,
    mut on_poll: impl FnMut(&Status),
) -> Result<Status, SlurmError> {
    loop {
        let now = status(dir, &is_done)?;
        on_poll(&now);
        if now.settled() {
            return Ok(now);
        }
        std::thread::sleep(every);
    }
}

/// One line of `squeue` for a job of the submission.
struct Queued {
    job: String,
    index: Option<usize>,
    state: String,
}

/// What the queue holds of a submission (array tasks one by one).
fn queue(submission: &Submission) -> Result<Vec<Queued>, SlurmError> {
    let jobs: Vec<&str> = submission
        .array_job
        .iter()
        .map(String::as_str)
        .chain([submission.finish_job.as_str()])
        .collect();
    let args = [
        "--noheader".to_string(),
        "--array".to_string(),
        format!("--jobs={}", jobs.join(",")),
        "--format=%F|%K|%T".to_string(),
    ];
    let output = match run("squeue", &args) {
        Ok(out) => out,
        // Jobs Slurm has forgotten (finished long ago) are simply gone.
        Err(SlurmError::Failed { stderr, .. }) if stderr.contains("Invalid job id") => {
            return Ok(Vec::new())
        }
        Err(err) => return Err(err),
    };
    Ok(output
        .lines()
        .filter_map(|line| {
            let mut fields = line.trim().split('|');
            let job = fields.next()?.to_string();
            let index = fields.next()?.parse().ok();
            let state = fields.next()?.to_string();
            Some(Queued { job, index, state })
        })
        .collect())
}

/// The `sbatch` arguments both jobs share.
fn common_args(options: &SlurmOptions) -> Vec<String> {
    let mut args = vec!["--parsable".to_string()];
    if let Some(p) = &options.partition {
        args.push(format!("--partition={p}"));
    }
    args.extend(options.sbatch_args.iter().cloned());
    args
}

/// Runs `sbatch` and returns the job id it prints (`--parsable`: `id` or
/// `id;cluster`).
fn sbatch(args: &[String]) -> Result<String, SlurmError> {
    let out = run("sbatch", args)?;
    Ok(out.trim().split(';').next().unwrap_or_default().to_string())
}

fn run(program: &str, args: &[String]) -> Result<String, SlurmError> {
    let command = format!("{program} {}", args.join(" "));
    let output = Command::new(program)
        .args(args)
        .output()
        .map_err(|source| SlurmError::Spawn {
            command: program.to_string(),
            source,
        })?;
    if !output.status.success() {
        let mut stderr = String::from_utf8_lossy(&output.stderr).trim().to_string();
        if stderr.contains("configuration source") {
            stderr.push_str(
                " (Slurm found no slurm.conf: set SLURM_CONF; `bash tools/slurm-local.sh start` prints it for the local cluster)",
            );
        }
        return Err(SlurmError::Failed { command, stderr });
    }
    Ok(String::from_utf8_lossy(&output.stdout).into_owned())
}

/// `0-3,5,7-9`: the indices as Slurm's array ranges.
pub fn index_ranges(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            end += 1;
            i += 1;
        }
        parts.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    parts.join(",")
}

/// Where a task's script records its exit code.
fn exit_record(dir: &Path, index: usize) -> PathBuf {
    dir.join("state").join(format!("task-{index}.exit"))
}

fn read_exit(path: &Path) -> Option<i32> {
    std::fs::read_to_string(path).ok()?.trim().parse().ok()
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), SlurmError> {
    lunarlab_io::write_atomic(path, bytes).map_err(|source| SlurmError::Write {
        path: path.to_path_buf(),
        source,
    })
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, SlurmError> {
    let text = std::fs::read_to_string(path).map_err(|e| SlurmError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| SlurmError::Read {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> Plan {
        Plan {
            binary: PathBuf::from("/opt/it's here/lunarlab"),
            workdir: PathBuf::from("/work"),
            checkpoint_every: 50,
            eval_episodes: 100,
            tasks: vec![TaskEntry {
                run: PathBuf::from("/work/runs/dqn"),
                seed: 3,
                label: "dqn s3".into(),
            }],
            finish: vec!["reproduce".into(), "--out".into(), "/work/out dir".into()],
            options: SlurmOptions {
                job_name: "lunarlab-x".into(),
                partition: Some("cpu".into()),
                time: Some("1:00:00".into()),
                cpus_per_task: 2,
                mem: None,
                max_parallel: Some(4),
                signal_seconds: 90,
                sbatch_args: vec![],
            },
        }
    }

    #[test]
    fn a_plan_is_written_and_read_back_with_its_scripts() {
        let dir = tempfile::tempdir().unwrap();
        let plan = plan();
        plan.write(dir.path()).unwrap();
        assert_eq!(Plan::read(dir.path()).unwrap(), plan);
        let array = std::fs::read_to_string(dir.path().join(script::ARRAY)).unwrap();
        for line in [
            "#SBATCH --requeue",
            "#SBATCH --signal=B:TERM@90",
            "#SBATCH --time=1:00:00",
            "#SBATCH --cpus-per-task=2",
        ] {
            assert!(array.contains(line), "{line} missing:\n{array}");
        }
        assert!(
            array.contains(r"'/opt/it'\''s here/lunarlab' slurm-task"),
            "{array}"
        );
        let finish = std::fs::read_to_string(dir.path().join(script::FINISH)).unwrap();
        assert!(
            finish.contains("'reproduce' '--out' '/work/out dir'"),
            "{finish}"
        );
        assert!(!finish.contains("--requeue"), "{finish}");
        let err = plan.task(1, dir.path()).unwrap_err().to_string();
        assert!(
            err.contains("task 1") && err.contains("has 1 tasks"),
            "{err}"
        );
    }

    #[test]
    fn indices_become_slurm_ranges() {
        assert_eq!(index_ranges(&[0, 1, 2, 3]), "0-3");
        assert_eq!(index_ranges(&[0, 2, 3, 4, 7]), "0,2-4,7");
        assert_eq!(index_ranges(&[5]), "5");
    }
}
