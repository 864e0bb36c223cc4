//! `lunarlab reproduce`: every table and figure of the paper from one
//! command. It trains each experiment on several seeds into run folders
//! under `<out>/runs/` with the same machinery as `lunarlab train` (so an
//! interrupted reproduction resumes, and finished seeds are reused when the
//! report is rebuilt), evaluates them on held-out episodes, draws the
//! figures, and hands the results to `lunarlab_paper`, which holds the
//! paper's tables, claims and report.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::Args;
use lunarlab_env::{heuristic_action, Action, LunarLanderConfig, Observation};
use lunarlab_eval::{evaluate, EvalConfig, Evaluation, Policy, EVAL_SEED_BASE};
use lunarlab_paper::{Experiment, Outcome, Plan, Reproduction, Stage, EXPERIMENTS};
use lunarlab_plot::{learning_curves, q_surface_heatmaps, Series};
use lunarlab_runs::{Manifest, RunDir, SeedResult, CONFIG, MANIFEST};
use serde::Serialize;

use crate::agents::{family_of_run, load_seed, Log};
use crate::config::{resolve, Overrides, REPRODUCE_PRESETS};
use crate::episode::EpisodeArgs;
use crate::interrupt;
use crate::progress::Progress;
use crate::render::{record, Targets};
use crate::train::{in_parallel, train_seed, Ended};

/// Examples shown by `lunarlab reproduce --help`.
pub const EXAMPLES: &str = "Examples:
  lunarlab reproduce                      # the quick preset into report/
  lunarlab reproduce --preset full --out results/full
  lunarlab reproduce --preset quick --seeds 3 --jobs 2

Presets: quick (under 10 minutes on 2 cores), full (the paper's budgets,
5 seeds), tiny (a smoke test). Run the same command again to resume after
Ctrl-C or to rebuild the report: finished seeds are reused.";

/// Flags of `lunarlab reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Budget preset: quick, full or tiny (configs/reproduce/).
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
}

/// The named `reproduce` preset, with `--seeds` applied, and its text.
pub fn named_plan(name: &str, seeds: Option<u64>) -> Result<(Plan, &'static str)> {
    let (_, text) = REPRODUCE_PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .with_context(|| {
            let names: Vec<&str> = REPRODUCE_PRESETS.iter().map(|p| p.0).collect();
            format!(
                "unknown reproduce preset {name:?}; choose one of {}",
                names.join(", ")
            )
        })?;
    let plan = Plan::from_toml(text, &format!("configs/reproduce/{name}.toml"), seeds)?;
    Ok((plan, text))
}

/// How long a stage took, for the closing lines and `timings.json`.
#[derive(Debug, Clone, Serialize)]
pub struct StageTime {
    /// The stage.
    pub stage: String,
    /// Seeds trained or evaluated in it (0 for drawing stages).
    pub runs: usize,
    /// Wall time, in seconds.
    pub seconds: f64,
}

/// Gymnasium's heuristic controller as a [`Policy`]: the reference row.
struct GymHeuristic;

impl Policy for GymHeuristic {
    fn act(&mut self, obs: &Observation) -> Action {
        heuristic_action(obs, false)
    }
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

/// An experiment's run folder, ready to train.
struct Prepared {
    experiment: &'static Experiment,
    run: RunDir,
    config: String,
    seeds: Vec<u64>,
}

/// Opens `<out>/runs/<id>` if it holds this configuration, creates it
/// otherwise. A folder trained with another configuration is an error
/// unless `force` says to retrain it; a folder left half-made by a crash
/// (no manifest yet) is made again.
fn prepare_run(root: &Path, e: &'static Experiment, plan: &Plan, force: bool) -> Result<Prepared> {
    let resolved = resolve(&Overrides {
        preset: Some(e.preset),
        heuristic: e.heuristic,
        sets: plan.sets(e.stage),
        ..Overrides::default()
    })
    .with_context(|| format!("experiment {}", e.id))?;
    let seeds = plan.seeds_of(e.stage);
    let path = root.join(e.id);
    if path.join(MANIFEST).exists() {
        let saved = std::fs::read_to_string(path.join(CONFIG)).unwrap_or_default();
        if saved == resolved.toml {
            let run = RunDir::open(&path)?;
            let mut manifest = run.manifest()?;
            if manifest.seeds != seeds {
                manifest.seeds = seeds.clone();
                run.write_toml(MANIFEST, &manifest)?;
            }
            return Ok(Prepared {
                experiment: e,
                run,
                config: resolved.toml,
                seeds,
            });
        }
        if !force {
            bail!(
                "{} holds a run of another configuration (made with another preset?); \
                 give another --out, or --force to retrain it",
                path.display()
            );
        }
    }
    let half_made = path.exists() && !path.join(MANIFEST).exists();
    let run = RunDir::create(&path, force || half_made)?;
    lunarlab_io::write_atomic(run.path().join(CONFIG), resolved.toml.as_bytes())
        .with_context(|| format!("cannot write {}", run.path().join(CONFIG).display()))?;
    let manifest = Manifest {
        algo: resolved.algo.clone(),
        heuristic: resolved.heuristic.clone(),
        preset: Some(e.preset.to_string()),
        seeds: seeds.clone(),
        lunarlab_version: env!("CARGO_PKG_VERSION").to_string(),
        git_commit: env!("LUNARLAB_GIT_COMMIT").to_string(),
        command: std::env::args_os()
            .map(|a| a.to_string_lossy().into_owned())
            .collect(),
    };
    run.write_toml(MANIFEST, &manifest)?;
    Ok(Prepared {
        experiment: e,
        run,
        config: resolved.toml,
        seeds,
    })
}

/// Trains every seed of the `prepared` experiments, `jobs` at a time.
/// Returns `None` if Ctrl-C stopped it (checkpoints are written).
fn train_stage(
    prepared: &[&Prepared],
    plan: &Plan,
    jobs: usize,
    progress: &Progress,
) -> Result<Option<Vec<Outcome>>> {
    let tasks: Vec<(usize, u64)> = prepared
        .iter()
        .enumerate()
        .flat_map(|(i, p)| p.seeds.iter().map(move |&s| (i, s)))
        .collect();
    let ended = in_parallel(jobs, &tasks, |&(i, seed)| {
        let p = prepared[i];
        let family = family_of_run(&p.run.manifest()?)?;
        train_seed(
            family,
            &p.config,
            (&p.run, seed, format!("{} s{seed}", p.experiment.id)),
            progress,
            (50, plan.eval_episodes),
        )
    });
    let mut results: Vec<Vec<SeedResult>> = vec![Vec::new(); prepared.len()];
    let mut interrupted = false;
    for (&(i, _), outcome) in tasks.iter().zip(ended) {
        match outcome? {
            Ended::Done(result) => results[i].push(*result),
            Ended::Interrupted => interrupted = true,
        }
    }
    if interrupted {
        return Ok(None);
    }
    let mut outcomes = Vec::new();
    for (p, results) in prepared.iter().zip(results) {
        let family = family_of_run(&p.run.manifest()?)?;
        let logs = p
            .seeds
            .iter()
            .map(|&s| Log::read(family, &p.run, s).map(|l| l.rows()))
            .collect::<Result<_>>()?;
        outcomes.push(Outcome {
            experiment: *p.experiment,
            run: p.run.clone(),
            config: p.config.clone(),
            budget: family.episode_budget(&p.config)?,
            results,
            logs,
        });
    }
    Ok(Some(outcomes))
}

/// The epsilon table: Q-learning's agents evaluated with each epsilon,
/// cached in `seed-N/eval-epsilon-E.json`.
fn epsilon_evaluations(
    q_learning: &Outcome,
    plan: &Plan,
    jobs: usize,
) -> Result<Vec<(f64, Vec<Evaluation>)>> {
    let mut table = Vec::new();
    for epsilon in lunarlab_paper::EPSILONS {
        if epsilon == 0.0 {
            let greedy = q_learning.results.iter().map(|r| r.evaluation.clone());
            table.push((epsilon, greedy.collect()));
            continue;
        }
        let evaluations = in_parallel(jobs, &q_learning.results, |result| {
            let name = format!("seed-{}/eval-epsilon-{epsilon:.2}.json", result.seed);
            if let Ok(done) = q_learning.run.read_json::<Evaluation>(&name) {
                if done.episodes.len() == plan.eval_episodes {
                    return Ok(done);
                }
            }
            let agent = load_seed(&q_learning.run, result.seed)?;
            let config = EvalConfig {
                episodes: plan.eval_episodes,
                seed_base: EVAL_SEED_BASE,
                env: agent.env_config(),
            };
            let evaluation = agent.evaluate(&config, epsilon)?;
            q_learning.run.write_json(&name, &evaluation)?;
            Ok(evaluation)
        });
        table.push((epsilon, evaluations.into_iter().collect::<Result<_>>()?));
    }
    Ok(table)
}

/// The figures: learning curves, Figure 2, the Q-surface, and a strip and
/// GIF of one held-out episode of every agent.
fn draw_figures(r: &Reproduction, out: &Path, jobs: usize) -> Result<()> {
    let series = |ids: &[&str]| -> Vec<Series> {
        ids.iter()
            .map(|id| {
                let o = r.outcome(id);
                Series {
                    label: o.experiment.label.to_string(),
                    runs: o.scores(),
                }
            })
            .collect()
    };
    for figure in lunarlab_paper::curve_figures(r) {
        let path = out.join(&figure.file);
        learning_curves(&path, &figure.title, &series(&figure.ids), figure.smoothing)?;
    }
    let (surface, csv) = &r.q_surface;
    q_surface_heatmaps(
        out.join(lunarlab_paper::Q_SURFACE_PNG),
        "Heuristic DQN: Q(x, y, 0, 0, 0, 0, 0, 0; a), seed 0",
        surface,
    )?;
    lunarlab_io::write_atomic(out.join(lunarlab_paper::Q_SURFACE_CSV), csv.as_bytes())
        .with_context(|| format!("cannot write {}", lunarlab_paper::Q_SURFACE_CSV))?;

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
            every: 40,
            columns: 4,
        };
        match &flight.run {
            Some(run) => {
                let agent = load_seed(run, 0)?;
                let mut policy = agent.policy(0.0);
                record(
                    &episode,
                    Some((policy.as_mut(), agent.env_config())),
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

/// A short description of the machine, for the report.
fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find_map(|l| l.strip_prefix("model name"))
                .map(|l| l.trim_start_matches([' ', '\t', ':']).trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    format!("{cpu}, {cores} cores available")
}

fn timed<T>(
    times: &mut Vec<StageTime>,
    stage: &str,
    runs: usize,
    work: impl FnOnce() -> Result<T>,
) -> Result<T> {
    let started = Instant::now();
    let value = work()?;
    let seconds = started.elapsed().as_secs_f64();
    eprintln!("stage done: {stage}: {runs} runs in {seconds:.1} s");
    times.push(StageTime {
        stage: stage.to_string(),
        runs,
        seconds,
    });
    Ok(value)
}

/// Runs `lunarlab reproduce`.
pub fn run(args: &ReproduceArgs) -> Result<()> {
    let (plan, plan_text) = named_plan(&args.preset, args.seeds)?;
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let out = &args.out;
    std::fs::create_dir_all(out.join("runs"))
        .with_context(|| format!("cannot create {}", out.join("runs").display()))?;
    eprintln!(
        "reproducing the paper with preset {} ({} seeds, {} held-out episodes each) into {} ({jobs} at a time)",
        args.preset,
        plan.seeds,
        plan.eval_episodes,
        out.display()
    );
    interrupt::install();
    let started = Instant::now();
    let progress = Progress::new();
    let mut times = Vec::new();
    let prepared = EXPERIMENTS
        .iter()
        .map(|e| prepare_run(&out.join("runs"), e, &plan, args.force))
        .collect::<Result<Vec<Prepared>>>()?;
    let mut outcomes = Vec::new();
    for stage in [Stage::Tabular, Stage::Deep, Stage::Figure2] {
        let in_stage: Vec<&Prepared> = prepared
            .iter()
            .filter(|p| p.experiment.stage == stage)
            .collect();
        let runs = in_stage.iter().map(|p| p.seeds.len()).sum();
        let trained = timed(&mut times, stage.name(), runs, || {
            train_stage(&in_stage, &plan, jobs, &progress)
        })?;
        match trained {
            Some(done) => outcomes.extend(done),
            None => {
                eprintln!(
                    "interrupted after {:.0?}: checkpoints are written; run the same command again to resume:\n  {}",
                    started.elapsed(),
                    command_line()
                );
                std::process::exit(130);
            }
        }
    }
    let q_learning = outcomes
        .iter()
        .find(|o| o.experiment.id == "table1-q-learning")
        .context("the Q-learning runs are missing")?;
    let epsilon = timed(&mut times, "epsilon table", plan.seeds as usize * 2, || {
        epsilon_evaluations(q_learning, &plan, jobs)
    })?;
    let gym = timed(&mut times, "gymnasium heuristic", 1, || {
        Ok(evaluate(
            &mut GymHeuristic,
            &EvalConfig {
                episodes: plan.eval_episodes,
                seed_base: EVAL_SEED_BASE,
                env: LunarLanderConfig::default(),
            },
        )?)
    })?;
    let q_surface = {
        let o = outcomes
            .iter()
            .find(|o| o.experiment.id == "dqn-heuristic")
            .context("the heuristic DQN runs are missing")?;
        crate::plot::q_surface(&load_seed(&o.run, 0)?)
    };
    let reproduction = Reproduction {
        preset: args.preset.clone(),
        plan_text: plan_text.to_string(),
        description: crate::config::leading_comment(plan_text),
        plan: plan.clone(),
        seeds_override: args.seeds,
        machine: machine(),
        built_by: format!(
            "lunarlab {}, commit {}",
            env!("CARGO_PKG_VERSION"),
            env!("LUNARLAB_GIT_COMMIT")
        ),
        outcomes,
        epsilon,
        gym,
        q_surface,
    };
    reproduction.check()?;
    timed(&mut times, "figures, strips and GIFs", 0, || {
        for dir in ["figures", "strips", "gifs", "data"] {
            std::fs::create_dir_all(out.join(dir))
                .with_context(|| format!("cannot create {}", out.join(dir).display()))?;
        }
        draw_figures(&reproduction, out, jobs)
    })?;
    let written = timed(&mut times, "report", 0, || {
        Ok(lunarlab_paper::write(&reproduction, out)?)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_reproduce_preset_is_a_valid_plan_of_valid_configs() {
        assert!(REPRODUCE_PRESETS.len() >= 3);
        for (name, _) in REPRODUCE_PRESETS {
            let (plan, _) = named_plan(name, None).unwrap();
            for e in &EXPERIMENTS {
                resolve(&Overrides {
                    preset: Some(e.preset),
                    heuristic: e.heuristic,
                    sets: plan.sets(e.stage),
                    ..Overrides::default()
                })
                .unwrap_or_else(|err| panic!("{name}: {}: {err:#}", e.id));
            }
        }
        let (plan, _) = named_plan("full", Some(3)).unwrap();
        assert_eq!((plan.seeds, plan.figure2_seeds), (3, 3));
        assert!(named_plan("nope", None).is_err());
    }
}
