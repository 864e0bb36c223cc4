//! `lunarlab`: the command line. A thin layer over the library crates: it
//! parses flags, builds library objects and prints what they return.
//!
//! A library with one entry point, [`main_with`], so that the same command
//! runs as the `lunarlab` binary (`src/main.rs`) and as the `lunarlab`
//! command that `pip install .` puts on PATH (the Python extension calls
//! it), with no second copy of either.

#![forbid(unsafe_code)]

mod actions_file;
mod episode;
mod evaluate;
mod interrupt;
mod plot;
mod progress;
mod render;
mod reproduce;
mod rollout;
mod slurm;
mod train;

use std::ffi::OsString;
use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Reinforcement learning on gymnasium's Lunar Lander, in Rust.
#[derive(Debug, Parser)]
#[command(name = "lunarlab", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Play one episode and print it as JSON lines (one object per step).
    #[command(after_help = rollout::EXAMPLES)]
    Rollout(rollout::RolloutArgs),
    /// Play one episode and write it as an animated GIF and/or a PNG frame strip.
    #[command(after_help = render::EXAMPLES)]
    Render(render::RenderArgs),
    /// Train an agent on one or more seeds into a run folder.
    #[command(after_help = train::EXAMPLES)]
    Train(train::TrainArgs),
    /// Evaluate a trained run with the paper's four metrics.
    #[command(after_help = evaluate::EXAMPLES)]
    Eval(evaluate::EvalArgs),
    /// Draw learning curves of one or more runs, with a band across seeds.
    #[command(after_help = plot::PLOT_EXAMPLES)]
    Plot(plot::PlotArgs),
    /// Draw a trained agent's Q-values over x and y, one heat map per action.
    #[command(after_help = plot::QSURFACE_EXAMPLES)]
    Qsurface(plot::QSurfaceArgs),
    /// Reproduce every table and figure of the paper into an HTML report,
    /// or render one again from its data (--report-only).
    #[command(after_help = reproduce::EXAMPLES)]
    Reproduce(reproduce::ReproduceArgs),
    /// Show where a Slurm sweep (`--backend slurm`) stands: each task done,
    /// running, pending or failed, with the logs of failures.
    #[command(after_help = crate::slurm::STATUS_EXAMPLES)]
    Status(slurm::StatusArgs),
    /// List the presets: every configuration the paper reports.
    Presets,
    /// One task of a Slurm job array (what the array's script runs).
    #[command(hide = true)]
    SlurmTask(slurm::TaskArgs),
}

/// The program Slurm tasks run, when it is not this process's executable
/// (the Python console script, whose executable is the interpreter).
static PROGRAM: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// The `lunarlab` command to hand to Slurm: [`main_with`]'s `program`, or
/// this executable.
fn program() -> std::io::Result<PathBuf> {
    match PROGRAM.get() {
        Some(program) => Ok(program.clone()),
        None => std::env::current_exe(),
    }
}

/// Runs the command line `args` (the program name first, as
/// `std::env::args_os` gives it) and returns its exit status: 0 on success,
/// 1 on an error (printed on stderr), 2 for bad flags (printed by clap).
/// `program` is the command that runs `lunarlab` again (Slurm tasks), when
/// not this executable.
pub fn main_with(args: impl IntoIterator<Item = OsString>, program: Option<PathBuf>) -> u8 {
    if let Some(program) = program {
        // Set once per process: a second call keeps the first program.
        let _ = PROGRAM.set(program);
    }
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(err) => {
            // --help and --version print and succeed; bad flags fail.
            let _ = err.print();
            return if err.use_stderr() { 2 } else { 0 };
        }
    };
    // A bad `LUNARLAB_KERNELS` is refused before any work starts, not
    // silently replaced by the fastest path.
    if let Err(err) = lunarlab_nn::KernelPath::requested() {
        eprintln!("error: {err}");
        return 1;
    }
    let result = match cli.command {
        Command::Rollout(args) => rollout::run(&args),
        Command::Render(args) => render::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Eval(args) => evaluate::run(&args),
        Command::Plot(args) => plot::plot(&args),
        Command::Qsurface(args) => plot::qsurface(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Status(args) => slurm::status(&args),
        Command::SlurmTask(args) => slurm::task(&args),
        Command::Presets => list_presets(),
    };
    match result {
        Ok(()) => 0,
        Err(err) => {
            // Each layer's message, then its cause's, joined by `: `.
            eprintln!("error: {err:#}");
            1
        }
    }
}

/// `lunarlab presets`: one line per preset. A reader that stops early
/// (`lunarlab presets | head`) ends the listing quietly.
fn list_presets() -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let listed = (|| -> std::io::Result<()> {
        for (family, name, text) in lunarlab_train::PRESETS {
            writeln!(out, "{name:<28} {family:<8} {}", describe(text))?;
        }
        for (name, text) in lunarlab_paper::plan::REPRODUCE_PRESETS {
            writeln!(out, "{name:<28} {:<8} {}", "reproduce", describe(text))?;
        }
        out.flush()
    })();
    match listed {
        Err(err) if err.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        listed => Ok(listed?),
    }
}

/// A preset's leading comment, cut to at most 100 characters, as its
/// one-line description in `lunarlab presets`.
fn describe(text: &str) -> String {
    let line = lunarlab_train::leading_comment(text);
    match line.char_indices().nth(100) {
        Some((cut, _)) => format!("{}...", &line[..cut]),
        None => line,
    }
}

/// The lunarlab version and the git commit this binary was built from.
fn version() -> (String, String) {
    lunarlab_version::version()
}
