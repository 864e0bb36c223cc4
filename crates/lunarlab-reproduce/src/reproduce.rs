//! The whole reproduction, for every caller (`lunarlab reproduce`, Python's
//! `lunarlab.reproduce`): a [`Request`] names the preset and its options and
//! becomes a [`Setup`]; [`reproduce`] then trains every experiment on every
//! seed through `lunarlab-train` (the same run folders, checkpoints and loop
//! as `lunarlab train`, so an interrupted reproduction resumes and finished
//! seeds are reused), runs the evaluations only the report needs (the
//! epsilon table, gymnasium's controller and the Q-surface), draws the
//! figures and hands the [`Reproduction`] to `lunarlab-paper`, which writes
//! the report and its data file; then `timings.json`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use lunarlab_runs::SeedResult;
use lunarlab_train::{
    leading_comment, threads_per_seed, train_all, Existing, Origin, Progress, Protocol, Run, Task,
    TrainOptions,
};
use serde::{Deserialize, Serialize};

use lunarlab_paper::{
    named_plan, Experiment, Outcome, PaperError, Plan, Reproduction, Stage, EXPERIMENTS,
};

use crate::evaluations::{behaviour, epsilon_table, gym_heuristic, q_surface};
use crate::schedule::{longest_first, Job, Tracker};
use crate::ReproduceError;

/// Episodes between checkpoints of every reproduction run.
pub const CHECKPOINT_EVERY: u64 = 50;

/// How often the overall progress line is told.
pub const PROGRESS_EVERY: Duration = Duration::from_secs(1);

/// How long a stage took, for the closing lines and `timings.json`.
#[derive(Debug, Clone, Serialize)]
pub struct StageTime {
    /// The stage.
    pub stage: String,
    /// Seeds trained or evaluated in it (0 for drawing stages).
    pub runs: usize,
    /// Wall time, in seconds. The training stages train together, longest
    /// seeds first, so theirs is from the start of training until their
    /// last seed finished.
    pub seconds: f64,
}

/// Everything a reproduction is run with.
pub struct Setup<'a> {
    /// The `reproduce` preset's name.
    pub preset: &'a str,
    /// Its plan, with `--seeds` applied.
    pub plan: Plan,
    /// Its TOML text.
    pub plan_text: &'static str,
    /// `--seeds`, if given.
    pub seeds_override: Option<u64>,
    /// The protocols to train (`--protocol`, or every one the plan has).
    pub protocols: Vec<Protocol>,
    /// The report folder; runs go to its `runs/`.
    pub out: &'a Path,
    /// Seeds trained at once.
    pub jobs: usize,
    /// Retrain experiments whose folder holds another configuration.
    pub force: bool,
    /// The machine, for the report.
    pub machine: String,
    /// The program, for the report ("lunarlab 0.1.0, commit abc").
    pub built_by: String,
    /// Train unfinished seeds (`false`: every seed must be finished
    /// already, as when the Slurm finishing job builds the report).
    pub train: bool,
    /// Who asks and who is told how it goes.
    pub hooks: Hooks<'a>,
}

/// A reproduction as asked for, in the words of `lunarlab reproduce`'s
/// flags (its errors name them), whoever asks.
#[derive(Debug, Clone, Copy)]
pub struct Request<'a> {
    /// The `reproduce` preset's name (`--preset`).
    pub preset: &'a str,
    /// Training seeds per experiment, 0..N, instead of the preset's
    /// (`--seeds`).
    pub seeds: Option<u64>,
    /// Train only this protocol, `paper` or `lunarlab` (`--protocol`), not
    /// every one the preset plans.
    pub protocol: Option<&'a str>,
    /// Train the heuristic sweep too (the sweep preset's runs) instead of
    /// using its recorded choice (`--sweep`).
    pub sweep: bool,
    /// The report folder; runs go to its `runs/`.
    pub out: &'a Path,
    /// Seeds trained at once (`--jobs`); `None`: one per core.
    pub jobs: Option<usize>,
    /// Retrain experiments whose folder holds another configuration
    /// (`--force`), instead of stopping with an error.
    pub force: bool,
    /// Train unfinished seeds (`false`, `--finished-only`: every seed must
    /// be finished already).
    pub train: bool,
}

/// What a [`Request`] plans, known before anything runs (so a caller can
/// say what is about to happen).
pub struct Planned {
    /// The preset's plan, with the seeds override and the sweep applied.
    pub plan: Plan,
    /// The preset's TOML text.
    pub plan_text: &'static str,
    /// The protocols to train.
    pub protocols: Vec<Protocol>,
    /// Seeds trained at once.
    pub jobs: usize,
}

impl Planned {
    /// How many seeds it trains in all, over every experiment of its
    /// protocols.
    pub fn runs(&self) -> usize {
        EXPERIMENTS
            .iter()
            .filter(|e| self.protocols.contains(&e.stage.part()))
            .map(|e| self.plan.seeds_of(e).len())
            .sum()
    }
}

/// Who asks for a reproduction and who is told how it goes: what a
/// [`Setup`] holds beyond the [`Request`].
pub struct Hooks<'a> {
    /// Who asks, for the run manifests (the preset is set per experiment);
    /// its version also names the program in the report.
    pub origin: Origin,
    /// Asked between episodes; `true` checkpoints and stops.
    pub interrupted: &'a (dyn Fn() -> bool + Sync),
    /// Where training progress goes.
    pub progress: &'a dyn Progress,
    /// Told when each stage ends (training stages overlap: see
    /// [`crate::schedule`]).
    pub on_stage: &'a (dyn Fn(&StageTime) + Sync),
    /// Told the overall progress line every [`PROGRESS_EVERY`] while seeds
    /// train.
    pub on_line: &'a (dyn Fn(&str) + Sync),
    /// Told once training ends, finished or interrupted, before anything
    /// else is reported (where a display closes its progress lines).
    pub on_trained: &'a (dyn Fn() + Sync),
}

impl<'a> Request<'a> {
    /// The preset's plan, merged with the sweep preset's sweep if
    /// [`Request::sweep`], and the protocols to train; fails for an unknown
    /// preset or protocol, or one the preset does not plan.
    pub fn plan(&self) -> Result<Planned, ReproduceError> {
        let (mut plan, plan_text) = named_plan(self.preset, self.seeds)?;
        if self.sweep {
            let (sweep, _) = named_plan("sweep", None)?;
            let (Some(ours), Some(swept)) = (plan.lunarlab.as_mut(), sweep.lunarlab) else {
                return Err(ReproduceError::Paper(PaperError::Plan {
                    origin: "--sweep".into(),
                    message: format!(
                        "preset {} plans no lunarlab protocol (its [lunarlab] table is missing)",
                        self.preset
                    ),
                }));
            };
            ours.sweep_seeds = swept.sweep_seeds;
            ours.sweep_sets = swept.sweep_sets;
        }
        let protocols = match self.protocol {
            None => plan.protocols(),
            Some(name) => {
                let protocol = Protocol::from_name(name).map_err(PaperError::Train)?;
                if !plan.protocols().contains(&protocol) {
                    return Err(ReproduceError::Paper(PaperError::Plan {
                        origin: format!("--protocol {name}"),
                        message: format!(
                            "preset {} plans no {name} experiments (its [lunarlab] table is missing)",
                            self.preset
                        ),
                    }));
                }
                vec![protocol]
            }
        };
        let jobs = self.jobs.unwrap_or_else(|| {
            std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
        });
        Ok(Planned {
            plan,
            plan_text,
            protocols,
            jobs,
        })
    }

    /// The setup that runs what `planned` (this request's [`Request::plan`])
    /// says, told to `hooks`.
    pub fn setup(&self, planned: Planned, hooks: Hooks<'a>) -> Setup<'a> {
        Setup {
            preset: self.preset,
            plan: planned.plan,
            plan_text: planned.plan_text,
            seeds_override: self.seeds,
            protocols: planned.protocols,
            out: self.out,
            jobs: planned.jobs,
            force: self.force,
            built_by: lunarlab_paper::built_by(&hooks.origin.version),
            machine: machine(),
            train: self.train,
            hooks,
        }
    }
}

/// How a reproduction ended.
pub enum Reproduced {
    /// The report is written.
    Done {
        /// The report's files, as [`lunarlab_paper::write()`] lists them.
        written: Vec<PathBuf>,
        /// Every stage's time, ending with the total (as in `timings.json`).
        times: Vec<StageTime>,
    },
    /// Interrupted while training: every unfinished seed wrote a
    /// checkpoint, and the same request resumes.
    Interrupted,
}

/// Where the stages' times are written, relative to the report.
pub const TIMINGS_JSON: &str = "timings.json";

/// The file under `<out>/runs/` that keeps the wall time of every sitting
/// that trained (an invocation, until it finished or was interrupted), so
/// that `timings.json` totals a reproduction done in several.
pub const SITTINGS_JSON: &str = "sittings.json";

/// One sitting's wall time, in [`SITTINGS_JSON`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sitting {
    /// Wall time, in seconds.
    pub seconds: f64,
    /// Whether it finished the reproduction (else it was interrupted).
    pub finished: bool,
}

/// Adds `sitting` to `out`'s record of sittings and returns them all. A
/// record that cannot be read is started again.
fn record_sitting(out: &Path, sitting: Sitting) -> Result<Vec<Sitting>, ReproduceError> {
    let runs = out.join("runs");
    let mut sittings: Vec<Sitting> = std::fs::read(runs.join(SITTINGS_JSON))
        .ok()
        .and_then(|bytes| serde_json::from_slice(&bytes).ok())
        .unwrap_or_default();
    sittings.push(sitting);
    let json = serde_json::to_string_pretty(&sittings).expect("sittings serialise");
    lunarlab_paper::write_file(&runs, SITTINGS_JSON, json.as_bytes())?;
    Ok(sittings)
}

/// Runs the whole reproduction `setup` describes: trains and evaluates
/// ([`train`]), draws the figures ([`crate::draw_figures`]), writes the
/// report and its data file ([`lunarlab_paper::write()`]) and the stages'
/// times to [`TIMINGS_JSON`].
pub fn reproduce(setup: &Setup) -> Result<Reproduced, ReproduceError> {
    let started = Instant::now();
    let mut times = Vec::new();
    let trained = train(setup, &mut times);
    (setup.hooks.on_trained)();
    let (reproduction, trained_any) = match trained? {
        Trained::Done {
            reproduction,
            trained_any,
        } => (reproduction, trained_any),
        Trained::Interrupted => {
            let seconds = started.elapsed().as_secs_f64();
            let finished = false;
            record_sitting(setup.out, Sitting { seconds, finished })?;
            return Ok(Reproduced::Interrupted);
        }
    };
    let out = setup.out;
    let stage = ("figures, strips and GIFs", 0);
    timed(&mut times, stage, setup.hooks.on_stage, || {
        crate::draw_figures(&reproduction, out, setup.jobs)
    })?;
    let written = timed(&mut times, ("report", 0), setup.hooks.on_stage, || {
        lunarlab_paper::write(&reproduction, out)
    })?;
    times.push(StageTime {
        stage: "total".into(),
        runs: times.iter().map(|t| t.runs).sum(),
        seconds: started.elapsed().as_secs_f64(),
    });
    // A rebuild of the report keeps the times of the run that trained it.
    let path = out.join(TIMINGS_JSON);
    if !trained_any && path.exists() {
        return Ok(Reproduced::Done { written, times });
    }
    if trained_any {
        let seconds = started.elapsed().as_secs_f64();
        let sittings = record_sitting(
            out,
            Sitting {
                seconds,
                finished: true,
            },
        )?;
        times.push(StageTime {
            stage: format!("every sitting ({}), this one included", sittings.len()),
            runs: times.last().map_or(0, |t| t.runs),
            seconds: sittings.iter().map(|s| s.seconds).sum(),
        });
    }
    let json = serde_json::to_string_pretty(&times).expect("stage times serialise");
    lunarlab_paper::write_file(out, TIMINGS_JSON, json.as_bytes())?;
    Ok(Reproduced::Done { written, times })
}

/// How a reproduction's training ended.
pub enum Trained {
    /// Everything trained and evaluated; `trained_any` is false when every
    /// seed was already finished (the report is only rebuilt).
    Done {
        /// What the report is made of.
        reproduction: Box<Reproduction>,
        /// Whether any seed trained in this run.
        trained_any: bool,
    },
    /// Interrupted: every unfinished seed wrote a checkpoint.
    Interrupted,
}

/// Runs `work` as the stage `stage` of `runs` seeds, tells `on_stage` its
/// time, and appends it to `times`.
pub fn timed<T, E>(
    times: &mut Vec<StageTime>,
    (stage, runs): (&str, usize),
    on_stage: &dyn Fn(&StageTime),
    work: impl FnOnce() -> Result<T, E>,
) -> Result<T, E> {
    let started = Instant::now();
    let value = work()?;
    let time = StageTime {
        stage: stage.to_string(),
        runs,
        seconds: started.elapsed().as_secs_f64(),
    };
    on_stage(&time);
    times.push(time);
    Ok(value)
}

/// A short description of this machine, for the report.
pub fn machine() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find_map(|l| l.strip_prefix("model name"))
                .map(|l| l.trim_start_matches([' ', '\t', ':']).trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let kernels = lunarlab_nn::KernelPath::selected();
    format!("{cpu}, {cores} cores available, DQN kernels {kernels}")
}

/// The plan's experiments for the setup's protocols, each with its run
/// folder under `<out>/runs/`, made or checked against its configuration
/// before anything trains (what both backends start from).
pub fn prepare(setup: &Setup) -> Result<Vec<(&'static Experiment, Run)>, ReproduceError> {
    let root = setup.out.join("runs");
    lunarlab_paper::create_dirs(setup.out, &["runs"])?;
    let plan = &setup.plan;
    if plan.lunarlab.is_some() {
        let recorded = lunarlab_paper::sweep::SweepChoice::recorded()?;
        lunarlab_paper::sweep::check_rows(plan, &recorded, lunarlab_paper::sweep::RECORDED_PATH)?;
    }
    EXPERIMENTS
        .iter()
        .filter(|e| setup.protocols.contains(&e.stage.part()))
        .filter(|e| !plan.seeds_of(e).is_empty())
        .map(|e| {
            let in_experiment = |source| ReproduceError::Experiment { id: e.id, source };
            let config = lunarlab_paper::config_of(plan, e).map_err(in_experiment)?;
            let origin = Origin {
                preset: Some(e.preset.to_string()),
                ..setup.hooks.origin.clone()
            };
            let existing = Existing::KeepSame {
                replace_other: setup.force,
            };
            let run = Run::create(
                &root.join(e.id),
                &config,
                &plan.seeds_of(e),
                &origin,
                existing,
            )
            .map_err(in_experiment)?;
            Ok((e, run))
        })
        .collect()
}

/// Every seed of the prepared experiments (`planned[i]` trains in
/// `runs[i]`) in the plan's order: its job for the schedule (label, stage,
/// expected cost, whether it is finished), its run's index and the seed.
/// Both backends queue them [`longest_first`].
pub fn seeds_to_train(
    planned: &[&Experiment],
    runs: &[Run],
    eval_episodes: usize,
) -> Vec<(Job, usize, u64)> {
    planned
        .iter()
        .zip(runs)
        .enumerate()
        .flat_map(|(i, (e, run))| {
            let cost = lunarlab_train::expected_cost(run.config(), eval_episodes);
            run.seeds().iter().map(move |&seed| {
                let job = Job {
                    label: format!("{} s{seed}", e.id),
                    stage: e.stage,
                    cost,
                    done: run
                        .result(seed)
                        .is_some_and(|r| r.evaluation.episodes.len() == eval_episodes),
                };
                (job, i, seed)
            })
        })
        .collect()
}

/// Trains and evaluates every experiment of the plan and gathers what the
/// report is made of; the stages' times are appended to `times`. Every run
/// folder is checked (or made) before any training starts.
pub fn train(setup: &Setup, times: &mut Vec<StageTime>) -> Result<Trained, ReproduceError> {
    let prepared = prepare(setup)?;
    let (planned, runs): (Vec<&Experiment>, Vec<Run>) = prepared.into_iter().unzip();
    let plan = &setup.plan;
    if !setup.train {
        refuse_unfinished(&planned, &runs)?;
    }
    let seeds = seeds_to_train(&planned, &runs, plan.eval_episodes);
    let jobs: Vec<Job> = seeds.iter().map(|(job, _, _)| job.clone()).collect();
    let order = longest_first(&jobs);
    let tasks: Vec<Task> = order
        .iter()
        .map(|&k| Task {
            run: &runs[seeds[k].1],
            seed: seeds[k].2,
            label: jobs[k].label.clone(),
        })
        .collect();
    let tracker = Tracker::new(
        order.iter().map(|&k| jobs[k].clone()).collect(),
        setup.hooks.progress,
    );
    let options = TrainOptions {
        checkpoint_every: CHECKPOINT_EVERY,
        eval_episodes: plan.eval_episodes,
        interrupted: setup.hooks.interrupted,
        progress: &tracker,
        threads_per_seed: threads_per_seed(1, 1),
    };
    let stage_done = |stage: Stage, seconds: f64| {
        let runs = jobs.iter().filter(|j| j.stage == stage).count();
        (setup.hooks.on_stage)(&StageTime {
            stage: stage.name().to_string(),
            runs,
            seconds,
        });
    };
    let trained = tracker.run(
        setup.jobs,
        PROGRESS_EVERY,
        setup.hooks.on_line,
        &stage_done,
        || train_all(&tasks, setup.jobs, &options),
    )?;
    let Some(trained) = trained else {
        return Ok(Trained::Interrupted);
    };
    times.extend(stage_times(&jobs, &tracker));
    // Back from queue order to the plan's.
    let mut results: Vec<Option<SeedResult>> = vec![None; jobs.len()];
    for (&k, result) in order.iter().zip(trained) {
        results[k] = Some(result);
    }
    let results = results.into_iter().map(|r| r.expect("every seed trained"));
    let outcomes = outcomes(setup.out, &planned, &runs, results)?;
    let reproduction = evaluated(setup, outcomes, times)?;
    Ok(Trained::Done {
        reproduction: Box::new(reproduction),
        trained_any: jobs.iter().any(|j| !j.done),
    })
}

/// The reproduction of the trained `outcomes` (each with its run), with
/// the evaluations only the report needs, each timed as a stage appended
/// to `times`.
fn evaluated(
    setup: &Setup,
    outcomes: Vec<(Outcome, Run)>,
    times: &mut Vec<StageTime>,
) -> Result<Reproduction, ReproduceError> {
    let (episodes, on_stage) = (setup.plan.eval_episodes, setup.hooks.on_stage);
    let gym = timed(times, ("gymnasium heuristic", 1), on_stage, || {
        gym_heuristic(episodes, false)
    })?;
    let continuous = EXPERIMENTS
        .iter()
        .any(|e| e.stage == Stage::Continuous && !setup.plan.seeds_of(e).is_empty());
    let gym_continuous = match continuous {
        true => Some(timed(times, ("continuous heuristic", 1), on_stage, || {
            gym_heuristic(episodes, true)
        })?),
        false => None,
    };
    let (epsilon, q_surface, behaviour) = if setup.protocols.contains(&Protocol::Paper) {
        let runs = setup.plan.seeds as usize * 2;
        let epsilon = timed(times, ("epsilon table", runs), on_stage, || {
            epsilon_table(&outcomes, episodes, setup.jobs)
        })?;
        let flown = setup.plan.seeds as usize * lunarlab_paper::behaviour_of().len();
        let behaviour = timed(times, ("flights", flown), on_stage, || {
            behaviour(&outcomes, episodes, setup.jobs)
        })?;
        (epsilon, Some(q_surface(&outcomes)?), behaviour)
    } else {
        (Vec::new(), None, Vec::new())
    };
    let reproduction = Reproduction {
        preset: setup.preset.to_string(),
        plan_text: setup.plan_text.to_string(),
        description: leading_comment(setup.plan_text),
        plan: setup.plan.clone(),
        seeds_override: setup.seeds_override,
        protocols: setup.protocols.clone(),
        machine: setup.machine.clone(),
        built_by: setup.built_by.clone(),
        outcomes: outcomes.into_iter().map(|(outcome, _)| outcome).collect(),
        epsilon,
        gym,
        gym_continuous,
        q_surface,
        behaviour,
        recorded_sweep: match setup.plan.lunarlab {
            Some(_) => Some(lunarlab_paper::sweep::SweepChoice::recorded()?),
            None => None,
        },
    };
    reproduction.check()?;
    Ok(reproduction)
}

/// How long each stage that trained any seed took, in training order.
fn stage_times(jobs: &[Job], tracker: &Tracker) -> Vec<StageTime> {
    Stage::ALL
        .into_iter()
        .filter_map(|stage| {
            let runs = jobs.iter().filter(|j| j.stage == stage).count();
            let seconds = tracker.stage_seconds(stage).filter(|_| runs > 0)?;
            Some(StageTime {
                stage: stage.name().to_string(),
                runs,
                seconds,
            })
        })
        .collect()
}

/// Refuses to build the report from runs with seeds left to train (without
/// `--train`), naming every one of them.
fn refuse_unfinished(planned: &[&Experiment], runs: &[Run]) -> Result<(), ReproduceError> {
    let unfinished: Vec<String> = planned
        .iter()
        .zip(runs)
        .flat_map(|(e, run)| {
            run.seeds()
                .iter()
                .filter(|&&seed| run.result(seed).is_none())
                .map(move |seed| format!("{} s{seed}", e.id))
        })
        .collect();
    if unfinished.is_empty() {
        return Ok(());
    }
    Err(ReproduceError::incomplete(format!(
        "{} seeds are not trained: {}",
        unfinished.len(),
        unfinished.join(", ")
    )))
}

/// Every planned experiment's outcome with its run, from its seeds'
/// `results` in plan order and its run folder's logs, sorted as
/// [`EXPERIMENTS`]; each names its run folder relative to the report `out`.
fn outcomes(
    out: &Path,
    planned: &[&Experiment],
    runs: &[Run],
    mut results: impl Iterator<Item = SeedResult>,
) -> Result<Vec<(Outcome, Run)>, ReproduceError> {
    let mut outcomes = Vec::new();
    for (e, run) in planned.iter().zip(runs) {
        let results = results.by_ref().take(run.seeds().len()).collect();
        let logs = run
            .seeds()
            .iter()
            .map(|&s| run.log(s))
            .collect::<Result<_, _>>()?;
        let validation = run
            .seeds()
            .iter()
            .map(|&s| run.validation(s))
            .collect::<Result<_, _>>()?;
        let folder = run.path().strip_prefix(out).unwrap_or(run.path());
        let outcome = Outcome {
            experiment: **e,
            validation,
            config: run.config().clone(),
            run: folder.to_path_buf(),
            results,
            logs,
        };
        outcomes.push((outcome, run.clone()));
    }
    outcomes.sort_by_key(|(o, _)| EXPERIMENTS.iter().position(|e| e.id == o.experiment.id));
    Ok(outcomes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sittings_add_up_and_an_unreadable_record_starts_again() {
        let out = tempfile::tempdir().unwrap();
        std::fs::create_dir(out.path().join("runs")).unwrap();
        let first = Sitting {
            seconds: 10.0,
            finished: false,
        };
        assert_eq!(record_sitting(out.path(), first).unwrap().len(), 1);
        let second = Sitting {
            seconds: 2.5,
            finished: true,
        };
        let all = record_sitting(out.path(), second).unwrap();
        assert_eq!(all.iter().map(|s| s.seconds).sum::<f64>(), 12.5);
        assert!(!all[0].finished && all[1].finished);

        std::fs::write(out.path().join("runs").join(SITTINGS_JSON), "not json").unwrap();
        let again = Sitting {
            seconds: 1.0,
            finished: true,
        };
        assert_eq!(record_sitting(out.path(), again).unwrap().len(), 1);
    }
}
