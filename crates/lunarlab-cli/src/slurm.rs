//! `--backend slurm` for `train` and `reproduce`, `lunarlab status`, and the
//! hidden `lunarlab slurm-task` every array task runs: thin layers over
//! `lunarlab-slurm`, with run folders from `lunarlab-train`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use lunarlab_slurm::{Plan, SlurmOptions, Status, TaskEntry, TaskState, INTERRUPTED};
use lunarlab_train::{train_all, Run, Task, TrainOptions};

use crate::interrupt;
use crate::progress::NotesOnly;

/// Where the training runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// On this machine, `--jobs` seeds at a time.
    Local,
    /// As a Slurm job array, one task per seed, plus a finishing job.
    Slurm,
}

/// The flags of `--backend slurm`, shared by `train` and `reproduce`.
#[derive(Debug, Args)]
pub struct SlurmArgs {
    /// Where the training runs: here, or as Slurm jobs.
    #[arg(long, value_enum, default_value_t = Backend::Local)]
    pub backend: Backend,
    /// Slurm partition [default: the cluster's default].
    #[arg(long, help_heading = "Slurm")]
    pub partition: Option<String>,
    /// Time limit per task, in Slurm's formats (e.g. 2:00:00). Tasks that
    /// reach it checkpoint, requeue and resume.
    #[arg(long, help_heading = "Slurm")]
    pub time: Option<String>,
    /// CPUs per task.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1024), help_heading = "Slurm")]
    pub cpus_per_task: u32,
    /// Memory per task (e.g. 2G) [default: the cluster's].
    #[arg(long, help_heading = "Slurm")]
    pub mem: Option<String>,
    /// Tasks running at once (sbatch --array=...%N) [default: no limit].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), help_heading = "Slurm")]
    pub max_parallel: Option<u32>,
    /// Seconds before the time limit at which a task is told to checkpoint.
    #[arg(long, default_value_t = 120, help_heading = "Slurm")]
    pub signal_seconds: u32,
    /// One more sbatch argument, passed as given (repeatable).
    #[arg(
        long = "sbatch-arg",
        value_name = "ARG",
        allow_hyphen_values = true,
        help_heading = "Slurm"
    )]
    pub sbatch_args: Vec<String>,
    /// Wait. With --backend slurm: follow the jobs until they leave the
    /// queue, and exit non-zero if a task or the finishing job failed. Here
    /// (`train`): wait for a seed that another process is training, instead
    /// of refusing, and go on from where it left it (`reproduce` and Slurm
    /// tasks always wait).
    #[arg(long)]
    pub wait: bool,
}

impl SlurmArgs {
    /// The sbatch options, with the job named `name`.
    fn options(&self, name: &str) -> SlurmOptions {
        SlurmOptions {
            job_name: name.to_string(),
            partition: self.partition.clone(),
            time: self.time.clone(),
            cpus_per_task: self.cpus_per_task,
            mem: self.mem.clone(),
            max_parallel: self.max_parallel,
            signal_seconds: self.signal_seconds,
            sbatch_args: self.sbatch_args.clone(),
        }
    }
}

/// The sweep's folder inside a run or report folder.
pub fn sweep_dir(out: &Path) -> PathBuf {
    out.join("slurm")
}

/// Whether a task's seed has finished (its `result.json` exists).
fn is_done(task: &TaskEntry) -> bool {
    task.run
        .join(format!("seed-{}", task.seed))
        .join("result.json")
        .is_file()
}

/// What a sweep is made of, before it is written.
pub struct Sweep {
    /// The folder whose `slurm/` holds it.
    pub out: PathBuf,
    /// One task per seed.
    pub tasks: Vec<TaskEntry>,
    /// Episodes between checkpoints.
    pub checkpoint_every: u64,
    /// Held-out episodes per finished seed.
    pub eval_episodes: usize,
    /// The finishing job's arguments (after the binary).
    pub finish: Vec<String>,
    /// The job name.
    pub name: String,
}

/// Writes the sweep, submits it and, with `--wait`, follows it.
pub fn submit(sweep: Sweep, args: &SlurmArgs) -> Result<()> {
    let started = Instant::now();
    let dir = sweep_dir(&sweep.out);
    let binary = crate::program().context("cannot find the lunarlab binary to hand to Slurm")?;
    let workdir = std::env::current_dir().context("cannot read the current folder")?;
    let plan = Plan {
        binary,
        workdir,
        checkpoint_every: sweep.checkpoint_every,
        eval_episodes: sweep.eval_episodes,
        tasks: sweep.tasks,
        finish: sweep.finish,
        options: args.options(&sweep.name),
    };
    plan.write(&dir)?;
    let submission = lunarlab_slurm::submit(&dir, &plan, is_done)?;
    let done = plan.tasks.len() - submission.submitted.len();
    match &submission.array_job {
        Some(job) => eprintln!(
            "submitted {} tasks as job array {job} ({done} already done), then job {} to finish, in {:.2} s",
            submission.submitted.len(),
            submission.finish_job,
            started.elapsed().as_secs_f64()
        ),
        None => eprintln!(
            "all {} tasks are done; submitted job {} to finish",
            plan.tasks.len(),
            submission.finish_job
        ),
    }
    eprintln!(
        "follow with `lunarlab status {}`; logs in {}",
        sweep.out.display(),
        dir.join("logs").display()
    );
    if args.wait {
        follow(&sweep.out)?;
    }
    Ok(())
}

/// Polls the sweep of `out` until it leaves the queue, with one progress
/// line; fails if anything failed.
fn follow(out: &Path) -> Result<()> {
    let dir = sweep_dir(out);
    let mut last = String::new();
    let status = lunarlab_slurm::wait(&dir, Duration::from_secs(2), is_done, |s| {
        let line = s.line();
        if line != last {
            eprintln!("{line}");
            last = line;
        }
    })?;
    report_failures(&status)
}

fn report_failures(status: &Status) -> Result<()> {
    if status.succeeded() {
        return Ok(());
    }
    for task in status.tasks.iter().filter(|t| t.state == TaskState::Failed) {
        eprintln!(
            "failed: task {} ({}), exit {}, log {}",
            task.index,
            task.label,
            task.exit_code
                .map_or("unknown (killed?)".to_string(), |c| c.to_string()),
            task.log.display()
        );
    }
    if status.finish_exit.is_some_and(|c| c != 0) {
        eprintln!(
            "failed: the finishing job, log {}",
            status.finish_log.display()
        );
    }
    bail!("{}", status.line())
}

/// Examples shown by `lunarlab status --help`.
pub const STATUS_EXAMPLES: &str = "Examples:
  lunarlab status report              # after lunarlab reproduce --backend slurm --out report
  lunarlab status runs/dqn --wait     # after lunarlab train --backend slurm --out runs/dqn";

/// Flags of `lunarlab status`.
#[derive(Debug, Args)]
pub struct StatusArgs {
    /// The run or report folder given to `--out` with `--backend slurm`.
    pub out: PathBuf,
    /// Follow it until nothing is left in the queue (as `--wait`).
    #[arg(long)]
    pub wait: bool,
}

/// `lunarlab status`: every task's state, failures with their logs.
pub fn status(args: &StatusArgs) -> Result<()> {
    if args.wait {
        return follow(&args.out);
    }
    let dir = sweep_dir(&args.out);
    if !dir.join(lunarlab_slurm::TASKS).is_file() {
        bail!(
            "no Slurm sweep in {}: {} is missing (make one with --backend slurm --out {})",
            args.out.display(),
            dir.join(lunarlab_slurm::TASKS).display(),
            args.out.display()
        );
    }
    let status = lunarlab_slurm::status(&dir, is_done)?;
    for task in &status.tasks {
        let detail = match task.state {
            TaskState::Failed => format!(
                "  exit {}  log {}",
                task.exit_code.map_or("?".into(), |c| c.to_string()),
                task.log.display()
            ),
            _ => String::new(),
        };
        println!(
            "{:>5}  {:<40} {}{detail}",
            task.index,
            task.label,
            task.state.name()
        );
    }
    println!("{}", status.line());
    Ok(())
}

/// Flags of the hidden `lunarlab slurm-task`.
#[derive(Debug, Args)]
pub struct TaskArgs {
    /// The sweep's folder (`<out>/slurm`).
    pub dir: PathBuf,
    /// The array index.
    pub index: usize,
}

/// One array task: trains (or resumes, or finds finished) one seed.
pub fn task(args: &TaskArgs) -> Result<()> {
    let started = Instant::now();
    let plan = Plan::read(&args.dir)?;
    let entry = plan.task(args.index, &args.dir)?;
    let run = Run::open(&entry.run)?;
    interrupt::install();
    let options = TrainOptions {
        checkpoint_every: plan.checkpoint_every,
        eval_episodes: plan.eval_episodes,
        interrupted: &interrupt::requested,
        // Its log tells if it waits for another process training the seed.
        progress: &NotesOnly,
        // The CPUs Slurm gave this task (`--cpus-per-task`).
        threads_per_seed: lunarlab_train::threads_per_seed(1, 1),
    };
    let task = Task {
        run: &run,
        seed: entry.seed,
        label: entry.label.clone(),
    };
    let trained = train_all(std::slice::from_ref(&task), 1, &options)?;
    let Some(results) = trained else {
        eprintln!(
            "lunarlab: {} stopped at a checkpoint after {:.1} s",
            entry.label,
            started.elapsed().as_secs_f64()
        );
        std::process::exit(INTERRUPTED);
    };
    let result = &results[0];
    eprintln!(
        "lunarlab: {} done: {} episodes, {} env steps, score {:.2} ({:.1} s)",
        entry.label,
        result.episodes,
        result.env_steps,
        result.evaluation.metrics.average_score.mean,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
