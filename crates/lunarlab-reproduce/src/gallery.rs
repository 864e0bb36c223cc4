//! The report's gallery: every agent of [`lunarlab_paper::flights`] flown
//! on the first held-out episode for its strip and GIF, which need its
//! trained weights (the report's charts are `lunarlab-paper`'s).

use std::path::Path;

use lunarlab_env::seeds::EVAL_SEED_BASE;
use lunarlab_env::{BaselinePolicy, Episode, LunarLanderConfig, Pilot, Policy};
use lunarlab_paper::{draw_charts, flights, Flight, Reproduction, STRIP_COLUMNS, STRIP_EVERY};
use lunarlab_render::Targets;
use lunarlab_train::Run;

use crate::ReproduceError;

/// Every figure of the report into `out`: the charts
/// ([`lunarlab_paper::draw_charts`]) and a strip and GIF of one held-out
/// episode (the first, [`EVAL_SEED_BASE`]) of every
/// [`lunarlab_paper::flights`] agent, `jobs` flown at once.
pub fn draw_figures(r: &Reproduction, out: &Path, jobs: usize) -> Result<(), ReproduceError> {
    lunarlab_paper::create_dirs(out, &["figures", "strips", "gifs", "data"])?;
    draw_charts(r, out)?;
    let flown = lunarlab_train::in_parallel(jobs, &flights(r), |flight| fly(flight, out));
    flown.into_iter().collect()
}

/// Records one flight's episode: its run's seed 0 acting greedily in the
/// environment it was trained in, or gymnasium's heuristic in the default
/// one.
fn fly(flight: &Flight, out: &Path) -> Result<(), ReproduceError> {
    let targets = Targets {
        gif: Some(&out.join(&flight.gif)),
        strip: Some(&out.join(&flight.strip)),
        every: STRIP_EVERY,
        columns: STRIP_COLUMNS,
    };
    let run = match &flight.run {
        Some(folder) => Some(Run::open(&out.join(folder))?),
        None => None,
    };
    let trained = match &run {
        Some(run) => Some((run.load_seed(0)?, run.config().agent.env())),
        None => None,
    };
    let (policy, config): (Box<dyn Policy + '_>, _) = match &trained {
        Some((agent, config)) => (agent.policy(0.0), *config),
        None => (
            Box::new(BaselinePolicy::heuristic(false)),
            LunarLanderConfig::default(),
        ),
    };
    let episode = Episode {
        config,
        seed: EVAL_SEED_BASE,
        pilot: Pilot::Policy(policy),
    };
    lunarlab_render::record(episode, targets)?;
    Ok(())
}
