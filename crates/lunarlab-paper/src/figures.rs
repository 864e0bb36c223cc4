//! The report's figures: the learning-curve charts and their captions, the
//! Q-surface, and which agents the gallery's strips and GIFs show (flying
//! them needs their weights: `lunarlab-reproduce` does).

use std::path::{Path, PathBuf};

use lunarlab_plot::{learning_curves, q_surface_heatmaps, Smoothing};
use lunarlab_train::Protocol;

use crate::files::{create_dirs, write_file};
use crate::groups::{ids_of, FIGURE_2, POTENTIAL, TABLE_1};
use crate::model::{labelled_series, Outcome, Reproduction};
use crate::ours;
use crate::plan::experiment_by_id;
use crate::tables::seed_list;
use crate::PaperError;

/// Where the Q-surface picture goes, relative to the report.
pub const Q_SURFACE_PNG: &str = "figures/qsurface-heuristic-dqn.png";
/// Where the Q-surface values go.
pub const Q_SURFACE_CSV: &str = "data/qsurface-heuristic-dqn.csv";
/// The title drawn on the Q-surface picture.
const Q_SURFACE_TITLE: &str = "Heuristic DQN: Q(x, y, 0, 0, 0, 0, 0, 0; a), seed 0";
/// Steps between two frames of an agent's strip.
pub const STRIP_EVERY: u32 = 40;
/// Frames per row of an agent's strip.
pub const STRIP_COLUMNS: usize = 4;

/// A learning-curve figure: which experiments, how smoothed.
pub struct CurveFigure {
    /// File, relative to the report.
    pub file: String,
    /// Title drawn on the chart.
    pub title: String,
    /// Caption in the report.
    pub caption: String,
    /// The experiments drawn, one line each.
    pub ids: Vec<&'static str>,
    /// The smoothing.
    pub smoothing: Smoothing,
}

/// Episodes per point of Figure 2: the paper's 100 when the longest run is
/// long enough for two points (shorter runs then give fewer points), fewer
/// for smoke-test runs.
fn figure_2_block(r: &Reproduction) -> usize {
    let longest = FIGURE_2
        .iter()
        .flat_map(|id| r.outcome(id).logs.iter().map(Vec::len))
        .max()
        .unwrap_or(0);
    if longest >= 200 {
        100
    } else {
        (longest / 4).max(1)
    }
}

/// Every learning-curve figure of the report.
pub fn curve_figures(r: &Reproduction) -> Vec<CurveFigure> {
    let seeds = |id: &str| seed_list(r.outcome(id).seeds());
    let mut figures = vec![CurveFigure {
        file: "figures/figure1.png".into(),
        title: "Figure 1: training return at batch 64".into(),
        caption: format!(
            "Figure 1: training return of DQN, Double DQN and Clipped DQN at batch 64, {}; \
             line = mean across seeds of the 20-episode moving average, band = lowest to highest seed. \
             Runs stop when their 100-episode mean reaches 200; after a seed stops, line and band are \
             those of the seeds still training.",
            seeds("dqn")
        ),
        ids: vec!["dqn", "double-dqn", "clipped-dqn"],
        smoothing: Smoothing::Trailing(20),
    }];
    for (rule, label) in [
        ("dqn", "DQN"),
        ("double-dqn", "Double DQN"),
        ("clipped-dqn", "Clipped DQN"),
    ] {
        figures.push(CurveFigure {
            file: format!("figures/heuristics-{rule}.png"),
            title: format!("{label}: no heuristic, vanishing bias, potential-based"),
            caption: format!(
                "{label} without a heuristic, with the paper's vanishing-bias heuristic and with its \
                 potential-based form (not in the paper), {}; 100-episode moving average, band across seeds \
                 (of the seeds still training, once some have stopped).",
                seeds(rule)
            ),
            ids: ["", "-heuristic", "-potential"]
                .iter()
                .map(|suffix| experiment_by_id(&format!("{rule}{suffix}")).id)
                .collect(),
            smoothing: Smoothing::Trailing(100),
        });
    }
    let block = figure_2_block(r);
    figures.push(CurveFigure {
        file: "figures/figure2.png".into(),
        title: "Figure 2: DQN against heuristic DQN at batch 1024".into(),
        caption: format!(
            "Figure 2: DQN against heuristic DQN at batch 1024, {}; each point is the mean training \
             return of a block of {block} episodes (the paper averages every 100), band = lowest to highest seed.",
            seeds(FIGURE_2[0])
        ),
        ids: FIGURE_2.to_vec(),
        smoothing: Smoothing::Blocks(block),
    });
    figures
}

/// Draws the report's charts into `out`: every learning-curve figure and
/// the Q-surface (with its values as CSV). The strips and GIFs of
/// [`flights`] need trained weights: `lunarlab-reproduce` flies them.
pub fn draw_charts(r: &Reproduction, out: &Path) -> Result<(), PaperError> {
    create_dirs(out, &["figures", "data"])?;
    if r.has(Protocol::Paper) {
        for figure in curve_figures(r) {
            draw_curves(
                r,
                out,
                &figure.file,
                &figure.title,
                &figure.ids,
                figure.smoothing,
            )?;
        }
    }
    if let Some(surface) = &r.q_surface {
        q_surface_heatmaps(out.join(Q_SURFACE_PNG), Q_SURFACE_TITLE, surface)?;
        write_file(out, Q_SURFACE_CSV, surface.to_csv().as_bytes())?;
    }
    ours::draw_charts(r, out)
}

/// Draws learning curves of `ids` into `out/file`.
fn draw_curves(
    r: &Reproduction,
    out: &Path,
    file: &str,
    title: &str,
    ids: &[&str],
    smoothing: Smoothing,
) -> Result<(), PaperError> {
    let series = labelled_series(r, ids, Outcome::scores);
    learning_curves(out.join(file), title, &series, smoothing)?;
    Ok(())
}

/// One agent flown on the first held-out episode (`EVAL_SEED_BASE`) for
/// its strip and GIF.
pub struct Flight {
    /// The agent's label.
    pub label: String,
    /// Its run folder, relative to the report (seed 0 flies), or none for
    /// gymnasium's heuristic.
    pub run: Option<PathBuf>,
    /// Which policy flew, for the caption.
    pub pilot: String,
    /// The GIF, relative to the report.
    pub gif: String,
    /// The strip, relative to the report.
    pub strip: String,
}

/// The agents whose episodes the report shows: Table 1's, the potential
/// rows and gymnasium's heuristic.
pub fn flights(r: &Reproduction) -> Vec<Flight> {
    let mut ids = Vec::new();
    if r.has(Protocol::Paper) {
        ids.extend(ids_of(&[&TABLE_1, &POTENTIAL]));
    }
    if r.has(Protocol::Lunarlab) {
        // A preset may train only some of lunarlab's rows (`only`).
        ids.extend(
            ours::FLOWN
                .into_iter()
                .filter(|id| r.outcomes.iter().any(|o| o.experiment.id == *id)),
        );
    }
    let mut flights: Vec<Flight> = ids
        .into_iter()
        .map(|id| {
            let o = r.outcome(id);
            Flight {
                label: o.experiment.label.to_string(),
                run: Some(o.run.clone()),
                pilot: "training seed 0".into(),
                gif: format!("gifs/{id}.gif"),
                strip: format!("strips/{id}.png"),
            }
        })
        .collect();
    flights.push(Flight {
        label: "Gymnasium's heuristic controller".into(),
        run: None,
        pilot: "a fixed controller, no training".into(),
        gif: "gifs/gym-heuristic.gif".into(),
        strip: "strips/gym-heuristic.png".into(),
    });
    flights
}
