//! `lunarlab reproduce`: every table and figure of the paper from one
//! command. It trains each experiment on several seeds into run folders
//! under `<out>/runs/` with the same machinery as `lunarlab train` (so an
//! interrupted reproduction resumes, and finished seeds are reused when the
//! report is rebuilt), evaluates them on held-out episodes, draws the
//! figures, and hands the results to `lunarlab_paper`, which holds the
//! paper's tables, claims and report.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use lunarlab_env::LunarLanderConfig;
use lunarlab_eval::EVAL_SEED_BASE;
use lunarlab_paper::reproduce::{
    prepare, seeds_to_train, timed, train, Setup, StageTime, Trained, CHECKPOINT_EVERY,
};
use lunarlab_paper::schedule::longest_first;
use lunarlab_paper::{named_plan, Reproduction};
use lunarlab_train::{in_parallel, Origin, Protocol};

use lunarlab_render::Targets;

use crate::episode::EpisodeArgs;
use crate::interrupt;
use crate::progress::Progress;
use crate::render::record;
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
Ctrl-C or to rebuild the report: finished seeds are reused.";

/// Flags of `lunarlab reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Budget preset: quick, full, sweep or tiny (configs/reproduce/).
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

/// The figures: the paper's charts, and a strip and GIF of one held-out
/// episode of every agent.
fn draw_figures(r: &Reproduction, out: &Path, jobs: usize) -> Result<()> {
    lunarlab_paper::draw_charts(r, out)?;
    let flights = lunarlab_paper::flights(r);
    let rendered = in_parallel(jobs, &flights, |flight| -> Result<()> {
        let episode = EpisodeArgs {
            seed: Some(EVAL_SEED_BASE),
            policy: "heuristic".into(),
            policy_seed: None,
            actions: None,
            continuous: false,
            gravity: LunarLanderConfig::default().gravity,
            wind: None,
            turbulence: None,
            max_steps: LunarLanderConfig::default().max_episode_steps,
        };
        let targets = Targets {
            gif: Some(&out.join(&flight.gif)),
            strip: Some(&out.join(&flight.strip)),
            every: lunarlab_paper::STRIP_EVERY,
            columns: lunarlab_paper::STRIP_COLUMNS,
        };
        match &flight.run {
            Some(run) => {
                let agent = run.load_seed(0)?;
                let mut policy = agent.policy(0.0);
                record(
                    &episode,
                    Some((policy.as_mut(), run.config().agent.env())),
                    targets,
                )?;
            }
            None => {
                record(&episode, None, targets)?;
            }
        }
        Ok(())
    });
    rendered.into_iter().collect::<Result<Vec<()>>>()?;
    Ok(())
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

/// Runs `lunarlab reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<()> {
    if args.status {
        return crate::slurm::status(&StatusArgs {
            out: args.out.clone(),
            wait: args.slurm.wait,
        });
    }
    let (mut plan, plan_text) = named_plan(&args.preset, args.seeds)?;
    if args.sweep {
        let (sweep, _) = named_plan("sweep", None)?;
        let (Some(ours), Some(swept)) = (plan.lunarlab.as_mut(), sweep.lunarlab) else {
            anyhow::bail!(
                "--sweep: preset {} plans no lunarlab protocol (its [lunarlab] table is missing)",
                args.preset
            );
        };
        ours.sweep_seeds = swept.sweep_seeds;
        ours.sweep_sets = swept.sweep_sets;
    }
    let protocols = match &args.protocol {
        None => plan.protocols(),
        Some(name) => {
            let protocol = Protocol::from_name(name)?;
            if !plan.protocols().contains(&protocol) {
                anyhow::bail!(
                    "--protocol {name}: preset {} plans no {name} experiments (its [lunarlab] table is missing)",
                    args.preset
                );
            }
            vec![protocol]
        }
    };
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let out = &args.out;
    eprintln!(
        "reproducing the paper with preset {} ({} seeds, {} held-out episodes each) into {} ({jobs} at a time)",
        args.preset,
        plan.seeds,
        plan.eval_episodes,
        out.display()
    );
    interrupt::install();
    let started = Instant::now();
    let progress = Progress::with_overall();
    let (version, commit) = crate::version();
    let setup = Setup {
        preset: &args.preset,
        plan,
        plan_text,
        seeds_override: args.seeds,
        protocols,
        out,
        jobs,
        force: args.force,
        origin: Origin {
            preset: None,
            command: std::env::args_os()
                .map(|a| a.to_string_lossy().into_owned())
                .collect(),
            version: (version.clone(), commit.clone()),
        },
        machine: lunarlab_paper::reproduce::machine(),
        built_by: format!("lunarlab {version}, commit {commit}"),
        train: !args.finished_only,
        interrupted: &interrupt::requested,
        progress: &progress,
        on_stage: &print_stage,
        on_line: &|line| progress.overall(line),
    };
    if args.slurm.backend == Backend::Slurm {
        return submit_to_slurm(&setup, args);
    }
    let mut times = Vec::new();
    let trained = train(&setup, &mut times);
    progress.finish_overall();
    let reproduction = match trained? {
        Trained::Done(reproduction) => reproduction,
        Trained::Interrupted => {
            eprintln!(
                "interrupted after {:.0?}: checkpoints are written; run the same command again to resume:\n  {}",
                started.elapsed(),
                command_line()
            );
            std::process::exit(130);
        }
    };
    let stage = ("figures, strips and GIFs", 0);
    timed(&mut times, stage, &print_stage, || -> Result<()> {
        for dir in ["figures", "strips", "gifs", "data"] {
            std::fs::create_dir_all(out.join(dir))
                .with_context(|| format!("cannot create {}", out.join(dir).display()))?;
        }
        draw_figures(&reproduction, out, jobs)
    })?;
    let written = timed(&mut times, ("report", 0), &print_stage, || {
        lunarlab_paper::write(&reproduction, out)
    })?;
    let total = started.elapsed();
    times.push(StageTime {
        stage: "total".into(),
        runs: times.iter().map(|t| t.runs).sum(),
        seconds: total.as_secs_f64(),
    });
    lunarlab_io::write_atomic(
        out.join("timings.json"),
        serde_json::to_string_pretty(&times)?.as_bytes(),
    )
    .with_context(|| format!("cannot write {}", out.join("timings.json").display()))?;
    print_times(&times, total);
    for path in written {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn print_times(times: &[StageTime], total: Duration) {
    eprintln!("stage times:");
    for t in times {
        eprintln!("  {:<28} {:>4} runs {:>9.1} s", t.stage, t.runs, t.seconds);
    }
    eprintln!("done in {total:.0?}");
}
