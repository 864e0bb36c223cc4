//! The two `sbatch` scripts of a sweep.

use std::path::{Path, PathBuf};

use crate::{Plan, INTERRUPTED};

/// The array job's script.
pub(crate) const ARRAY: &str = "array.sh";
/// The finishing job's script.
pub(crate) const FINISH: &str = "finish.sh";

/// Task `index`'s log: every attempt (requeues included) appends to it.
pub(crate) fn task_log(dir: &Path, index: usize) -> PathBuf {
    dir.join("logs").join(format!("task-{index}.log"))
}

/// `'text'`, safe for the shell.
fn quote(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

fn quote_path(path: &Path) -> String {
    quote(&path.display().to_string())
}

/// `#SBATCH` lines both jobs share.
fn directives(plan: &Plan, name: &str) -> String {
    let o = &plan.options;
    let mut lines = vec![
        format!("#SBATCH --job-name={name}"),
        format!("#SBATCH --cpus-per-task={}", o.cpus_per_task),
    ];
    if let Some(time) = &o.time {
        lines.push(format!("#SBATCH --time={time}"));
    }
    if let Some(mem) = &o.mem {
        lines.push(format!("#SBATCH --mem={mem}"));
    }
    lines.join("\n")
}

/// One array task: trains one seed (`lunarlab slurm-task DIR INDEX`), in
/// the background so that the script can pass Slurm's warning signal on;
/// when the task stopped at a checkpoint because of it, and the job is still
/// running (not cancelled), the script puts the task back in the queue.
pub(crate) fn array(plan: &Plan, dir: &Path) -> String {
    let log = dir.join("logs").join("task-%a.log");
    format!(
        r#"#!/bin/bash
# lunarlab: one training task (one seed of one run folder) per array index;
# the table is {tasks}. Written by lunarlab; submit with `lunarlab` itself.
{directives}
#SBATCH --output={log}
#SBATCH --open-mode=append
#SBATCH --requeue
#SBATCH --signal=B:TERM@{signal}
set -u
cd {workdir} || exit 1
task="$SLURM_ARRAY_TASK_ID"
echo "lunarlab: task $task, job ${{SLURM_ARRAY_JOB_ID}}_$task on $(hostname), attempt $((${{SLURM_RESTART_COUNT:-0}} + 1)), $(date -u +%Y-%m-%dT%H:%M:%SZ)"
{binary} slurm-task {dir} "$task" &
child=$!
# Slurm's warning (time limit, preemption) or scancel --signal=TERM: ask the
# task to checkpoint; it ignores repeats.
trap 'kill -TERM "$child" 2>/dev/null' TERM
while :; do
  wait "$child"
  code=$?
  kill -0 "$child" 2>/dev/null || break
done
printf '%s\n' "$code" > {state}/task-"$task".exit
if [ "$code" = {interrupted} ]; then
  state=$(squeue --noheader --jobs="${{SLURM_ARRAY_JOB_ID}}_$task" --format=%T 2>/dev/null)
  if [ "$state" = RUNNING ]; then
    echo "lunarlab: task $task stopped at a checkpoint; requeueing it to resume"
    scontrol requeue "${{SLURM_ARRAY_JOB_ID}}_$task"
  fi
  exit 0
fi
exit "$code"
"#,
        tasks = dir.join(crate::TASKS).display(),
        directives = directives(plan, &plan.options.job_name),
        log = log.display(),
        signal = plan.options.signal_seconds,
        workdir = quote_path(&plan.workdir),
        binary = quote_path(&plan.binary),
        dir = quote_path(dir),
        state = quote_path(&dir.join("state")),
        interrupted = INTERRUPTED,
    )
}

/// The finishing job: the report or summary from the finished runs.
pub(crate) fn finish(plan: &Plan, dir: &Path) -> String {
    let command: Vec<String> = std::iter::once(quote_path(&plan.binary))
        .chain(plan.finish.iter().map(|a| quote(a)))
        .collect();
    format!(
        r#"#!/bin/bash
# lunarlab: builds the result once every task of {array} has left the queue.
{directives}
#SBATCH --output={log}
#SBATCH --open-mode=append
set -u
cd {workdir} || exit 1
{command}
code=$?
printf '%s\n' "$code" > {state}/finish.exit
exit "$code"
"#,
        array = dir.join(ARRAY).display(),
        directives = directives(plan, &format!("{}-finish", plan.options.job_name)),
        log = dir.join("logs").join("finish.log").display(),
        workdir = quote_path(&plan.workdir),
        command = command.join(" "),
        state = quote_path(&dir.join("state")),
    )
}
