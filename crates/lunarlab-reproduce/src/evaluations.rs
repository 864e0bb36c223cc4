//! The evaluations a reproduction makes beyond each run's own held-out one:
//! gymnasium's heuristic controller, the epsilon table's evaluations of the
//! Q-learning agents, heuristic DQN's Q-surface, and how the agents of the
//! qualitative claims fly.

use lunarlab_env::seeds::EVAL_SEED_BASE;
use lunarlab_env::{BaselinePolicy, LunarLanderConfig};
use lunarlab_eval::{evaluate, EvalConfig, Evaluation, Flight};
use lunarlab_paper::{behaviour_of, Behaviour, Outcome, EPSILONS, EPSILON_OF, Q_SURFACE_OF};
use lunarlab_plot::QSurface;
use lunarlab_train::{in_parallel, Run};

use crate::ReproduceError;

/// Gymnasium's heuristic controller on `episodes` held-out episodes, of
/// the discrete lander or (`continuous`) the continuous one.
pub(crate) fn gym_heuristic(
    episodes: usize,
    continuous: bool,
) -> Result<Evaluation, ReproduceError> {
    let eval = EvalConfig {
        episodes,
        seed_base: EVAL_SEED_BASE,
        env: LunarLanderConfig {
            continuous,
            ..LunarLanderConfig::default()
        },
    };
    Ok(evaluate(&mut BaselinePolicy::heuristic(continuous), &eval)?)
}

/// The outcome of experiment `id` with its run, or an error naming it.
fn outcome_of<'a>(
    outcomes: &'a [(Outcome, Run)],
    id: &str,
) -> Result<&'a (Outcome, Run), ReproduceError> {
    outcomes
        .iter()
        .find(|(o, _)| o.experiment.id == id)
        .ok_or_else(|| ReproduceError::incomplete(format!("no runs of {id}")))
}

/// The epsilon table's evaluations of [`EPSILON_OF`] on `episodes`
/// held-out episodes, `jobs` seeds at once.
pub(crate) fn epsilon_table(
    outcomes: &[(Outcome, Run)],
    episodes: usize,
    jobs: usize,
) -> Result<Vec<(f64, Vec<Evaluation>)>, ReproduceError> {
    epsilon_evaluations(outcome_of(outcomes, EPSILON_OF)?, episodes, jobs)
}

/// The Q-surface of [`Q_SURFACE_OF`]'s seed 0 on the paper's grid.
pub(crate) fn q_surface(outcomes: &[(Outcome, Run)]) -> Result<QSurface, ReproduceError> {
    let (_, run) = outcome_of(outcomes, Q_SURFACE_OF)?;
    let agent = run.load_seed(0)?;
    let algorithm = run.config().agent.algorithm();
    let values = lunarlab_train::action_values_at(agent.as_ref(), algorithm)?;
    Ok(QSurface::paper_grid(values))
}

/// The epsilon table: the Q-learning agents evaluated acting with each of
/// [`EPSILONS`], cached in `seed-N/eval-epsilon-E.json` (epsilon 0 is their
/// greedy evaluation).
fn epsilon_evaluations(
    (q_learning, run): &(Outcome, Run),
    episodes: usize,
    jobs: usize,
) -> Result<Vec<(f64, Vec<Evaluation>)>, ReproduceError> {
    let mut table = Vec::new();
    for epsilon in EPSILONS {
        if epsilon == 0.0 {
            let greedy = q_learning.results.iter().map(|r| r.evaluation.clone());
            table.push((epsilon, greedy.collect()));
            continue;
        }
        let evaluations = in_parallel(jobs, &q_learning.results, |result| {
            let name = format!("seed-{}/eval-epsilon-{epsilon:.2}.json", result.seed);
            if let Ok(done) = run.dir().read_json::<Evaluation>(&name) {
                if done.episodes.len() == episodes {
                    return Ok(done);
                }
            }
            let evaluation = run.evaluate_seed(result.seed, episodes, EVAL_SEED_BASE, epsilon)?;
            run.dir().write_json(&name, &evaluation)?;
            Ok(evaluation)
        });
        let evaluations = evaluations
            .into_iter()
            .collect::<Result<_, lunarlab_train::TrainError>>()?;
        table.push((epsilon, evaluations));
    }
    Ok(table)
}

/// How every experiment of [`behaviour_of`] flies: each seed's greedy flights over
/// `episodes` held-out episodes (the ones its evaluation played), cached in
/// `seed-N/eval-flights.json`, `jobs` seeds at once.
pub(crate) fn behaviour(
    outcomes: &[(Outcome, Run)],
    episodes: usize,
    jobs: usize,
) -> Result<Vec<Behaviour>, ReproduceError> {
    behaviour_of()
        .into_iter()
        .map(|id| {
            let (outcome, run) = outcome_of(outcomes, id)?;
            let per_seed = in_parallel(jobs, &outcome.results, |result| {
                let name = format!("seed-{}/eval-flights.json", result.seed);
                if let Ok(done) = run.dir().read_json::<Vec<Flight>>(&name) {
                    if done.len() == episodes {
                        return Ok(done);
                    }
                }
                let flights = run.fly_seed(result.seed, episodes, EVAL_SEED_BASE)?;
                run.dir().write_json(&name, &flights)?;
                Ok(flights)
            });
            let per_seed = per_seed
                .into_iter()
                .collect::<Result<_, lunarlab_train::TrainError>>()?;
            Ok(Behaviour { id, per_seed })
        })
        .collect()
}
