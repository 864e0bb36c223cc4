//! `lunarlab reproduce`: every table and figure of the paper from one
//! command. [`lunarlab_reproduce::reproduce`] does the work (trains each
//! experiment on several seeds into run folders under `<out>/runs/` with
//! the same machinery as `lunarlab train`, so an interrupted reproduction
//! resumes and finished seeds are reused, then draws the figures and has
//! `lunarlab-paper` write the report and its data file); `--report-only`
//! has [`lunarlab_paper::render_again`] render the report again from that
//! file, without training. This module turns the flags into a request,
//! shows progress, handles Ctrl-C and the Slurm backend, and prints what
//! was done.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Result;
use clap::Args;
use lunarlab_reproduce::reproduce::{
    prepare, reproduce, seeds_to_train, Hooks, Reproduced, Request, Setup, StageTime,
    CHECKPOINT_EVERY,
};
use lunarlab_reproduce::schedule::longest_first;
use lunarlab_train::Origin;

use crate::interrupt;
use crate::progress::Progress;
use crate::slurm::{Backend, SlurmArgs, StatusArgs, Sweep};

/// Examples shown by `lunarlab reproduce --help`.
pub const EXAMPLES: &str = "Examples:
  lunarlab reproduce                      # the quick preset into report/
  lunarlab reproduce --preset full --out results/full
  lunarlab reproduce --preset full --protocol lunarlab --out results/full
  lunarlab reproduce --preset quick --seeds 3 --jobs 2
  lunarlab reproduce --preset sweep --out results/sweep
  lunarlab reproduce --preset full --sweep --out results/full   # everything

Presets: quick (about 6 minutes on 2 cores, both protocols in short form), full
(the paper's budgets, 5 seeds, both protocols; its swept rows use the
sweep's recorded choice), sweep (lunarlab's heuristic sweep alone; it
writes its choice to sweep-chosen.toml), tiny (a smoke test of all). Run the same command again to resume after
Ctrl-C or to rebuild the report: finished seeds are reused.

  lunarlab reproduce --report-only --out results/full

renders a report again from the data file its reproduction wrote beside it
(data/reproduction.json.gz), without training or runs/: its pages,
results.json, charts and CSVs. Its strips and GIFs, which need the trained
weights, are kept as they are.";

/// Flags of `lunarlab reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Budget preset: quick, full, tiny, or a study of its own: sweep, guide, efficient, continuous (configs/reproduce/).
    #[arg(long, default_value = "quick")]
    preset: String,
    /// Training seeds per experiment, 0..N [default: the preset's].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1000))]
    seeds: Option<u64>,
    /// Runs trained at once [default: the number of cores].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=256))]
    jobs: Option<u64>,
    /// The report folder (runs are kept in its runs/ subfolder).
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// Retrain experiments whose saved configuration differs from this
    /// preset's, instead of stopping with an error.
    #[arg(long)]
    force: bool,
    /// Train only the paper's protocol or only lunarlab's [default: every
    /// protocol the preset plans].
    #[arg(long, value_parser = ["paper", "lunarlab"])]
    protocol: Option<String>,
    /// Train the heuristic sweep too (the sweep preset's runs), instead of
    /// using its recorded choice: everything in one command with `--preset
    /// full`.
    #[arg(long)]
    sweep: bool,
    /// Where the `--backend slurm` sweep of `--out` stands (as `lunarlab
    /// status`), instead of reproducing.
    #[arg(long)]
    status: bool,
    /// Only build the report: every seed must have finished (the Slurm
    /// finishing job runs this).
    #[arg(long, hide = true)]
    finished_only: bool,
    /// Render the report in --out again from its data file
    /// (data/reproduction.json.gz), without training: its pages,
    /// results.json, charts and CSVs; its strips and GIFs are kept.
    #[arg(long, conflicts_with_all = ["preset", "seeds", "force", "protocol", "sweep", "status", "finished_only"])]
    report_only: bool,
    #[command(flatten)]
    slurm: SlurmArgs,
}

/// The command line as text; arguments that are not UTF-8 are shown lossily
/// and arguments with spaces are quoted, so it can be pasted back.
fn command_line() -> String {
    std::env::args_os()
        .map(|a| {
            let a = a.to_string_lossy().into_owned();
            if a.contains(char::is_whitespace) {
                format!("'{a}'")
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// `--backend slurm`: every (experiment, seed) as one array task, then the
/// report as a job that builds it from the finished runs.
fn submit_to_slurm(setup: &Setup, args: &ReproduceArgs) -> Result<()> {
    let out = std::path::absolute(&args.out)?;
    let (planned, runs): (Vec<_>, Vec<_>) = prepare(setup)?.into_iter().unzip();
    let seeds = seeds_to_train(&planned, &runs, setup.plan.eval_episodes);
    let jobs: Vec<_> = seeds.iter().map(|(job, _, _)| job.clone()).collect();
    // Array tasks start in index order: the longest first, as locally.
    let tasks = longest_first(&jobs)
        .into_iter()
        .map(|k| {
            let (job, run, seed) = &seeds[k];
            Ok(lunarlab_slurm::TaskEntry {
                run: std::path::absolute(runs[*run].path())?,
                seed: *seed,
                label: job.label.clone(),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let mut finish: Vec<String> = ["reproduce", "--preset", &args.preset, "--out"]
        .map(String::from)
        .to_vec();
    finish.push(out.display().to_string());
    finish.extend(["--jobs".to_string(), args.slurm.cpus_per_task.to_string()]);
    if let Some(seeds) = args.seeds {
        finish.extend(["--seeds".to_string(), seeds.to_string()]);
    }
    if let Some(protocol) = &args.protocol {
        finish.extend(["--protocol".to_string(), protocol.clone()]);
    }
    if args.sweep {
        finish.push("--sweep".to_string());
    }
    finish.push("--finished-only".to_string());
    let sweep = Sweep {
        out,
        tasks,
        checkpoint_every: CHECKPOINT_EVERY,
        eval_episodes: setup.plan.eval_episodes,
        finish,
        name: format!("lunarlab-{}", args.preset),
    };
    crate::slurm::submit(sweep, &args.slurm)
}

fn print_stage(t: &StageTime) {
    eprintln!(
        "stage done: {}: {} runs in {:.1} s",
        t.stage, t.runs, t.seconds
    );
}

/// `--report-only`: the report in `out` rendered again from its data file.
fn report_only(args: &ReproduceArgs) -> Result<()> {
    let built_by = lunarlab_paper::built_by(&crate::version());
    let written = lunarlab_paper::render_again(&args.out, &built_by)?;
    for path in written {
        println!("wrote {}", path.display());
    }
    eprintln!(
        "rendered from {}; strips, GIFs and timings.json kept as they were (the strips and GIFs need the trained weights: reproduce without --report-only to redraw them)",
        args.out.join(lunarlab_paper::DATA_FILE).display()
    );
    Ok(())
}

/// Runs `lunarlab reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<()> {
    if args.report_only {
        return report_only(args);
    }
    if args.status {
        return crate::slurm::status(&StatusArgs {
            out: args.out.clone(),
            wait: args.slurm.wait,
        });
    }
    let request = Request {
        preset: &args.preset,
        seeds: args.seeds,
        protocol: args.protocol.as_deref(),
        sweep: args.sweep,
        out: &args.out,
        jobs: args.jobs.map(|j| j as usize),
        force: args.force,
        train: !args.finished_only,
    };
    let planned = request.plan()?;
    eprintln!(
        "reproducing with preset {} ({} seeds to train in all, {} held-out episodes each) into {} ({} at a time)",
        args.preset,
        planned.runs(),
        planned.plan.eval_episodes,
        args.out.display(),
        planned.jobs
    );
    interrupt::install();
    let started = Instant::now();
    let progress = Progress::with_overall();
    let hooks = Hooks {
        origin: Origin {
            preset: None,
            command: std::env::args_os()
                .map(|a| a.to_string_lossy().into_owned())
                .collect(),
            version: crate::version(),
        },
        interrupted: &interrupt::requested,
        progress: &progress,
        on_stage: &print_stage,
        on_line: &|line| progress.overall(line),
        on_trained: &|| progress.finish_overall(),
    };
    let setup = request.setup(planned, hooks);
    if args.slurm.backend == Backend::Slurm {
        return submit_to_slurm(&setup, args);
    }
    match reproduce(&setup)? {
        Reproduced::Done { written, times } => {
            print_times(&times);
            for path in written {
                println!("wrote {}", path.display());
            }
            Ok(())
        }
        Reproduced::Interrupted => {
            eprintln!(
                "interrupted after {:.0?}: checkpoints are written; run the same command again to resume:\n  {}",
                started.elapsed(),
                command_line()
            );
            std::process::exit(130);
        }
    }
}

/// The stages' times, and the total (the last) as the closing line.
fn print_times(times: &[StageTime]) {
    eprintln!("stage times:");
    for t in times {
        eprintln!("  {:<28} {:>4} runs {:>9.1} s", t.stage, t.runs, t.seconds);
    }
    if let Some(total) = times.last() {
        eprintln!("done in {:.0?}", Duration::from_secs_f64(total.seconds));
    }
}
