//! `lunarlab plot` (learning curves across runs) and `lunarlab qsurface`
//! (the paper's Q-value surfaces of a trained agent).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use lunarlab_plot::{learning_curves, q_surface_heatmaps, QSurface, Series, Smoothing};
use lunarlab_train::Run;

/// Examples shown by `lunarlab plot --help`.
pub const PLOT_EXAMPLES: &str = "Examples:
  lunarlab plot runs/dqn runs/dqn-h --out curves.png
  lunarlab plot runs/fig2-dqn runs/fig2-dqn-h --window 100 --title 'Batch 1024'";

/// Examples shown by `lunarlab qsurface --help`.
pub const QSURFACE_EXAMPLES: &str = "Examples:
  lunarlab qsurface runs/dqn-h --out q.png --csv q.csv";

/// Flags of `lunarlab plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Run folders; each becomes one line with a band across its seeds.
    #[arg(required = true)]
    runs: Vec<PathBuf>,
    /// The PNG to write.
    #[arg(long)]
    out: PathBuf,
    /// Episodes in the moving average.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    window: u64,
    /// Title of the chart.
    #[arg(long, default_value = "Training return per episode")]
    title: String,
}

/// Flags of `lunarlab qsurface`.
#[derive(Debug, Args)]
pub struct QSurfaceArgs {
    /// The run folder.
    run: PathBuf,
    /// Which of the run's seeds to draw.
    #[arg(long, default_value_t = 0)]
    run_seed: u64,
    /// The PNG to write (one heat map per action).
    #[arg(long)]
    out: PathBuf,
    /// Also write the values as CSV (x, y, q0..q3).
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// Runs `lunarlab plot`.
pub fn plot(args: &PlotArgs) -> Result<()> {
    let mut series = Vec::new();
    for path in &args.runs {
        let run = Run::open(path)?;
        let mut runs = Vec::new();
        for &seed in run.seeds() {
            let log = run.log(seed).with_context(|| {
                format!("{} seed {seed} has no training log yet", path.display())
            })?;
            runs.push(log.iter().map(|row| row.score).collect());
        }
        let label = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        series.push(Series { label, runs });
    }
    learning_curves(
        &args.out,
        &args.title,
        &series,
        Smoothing::Trailing(args.window as usize),
    )?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

/// Runs `lunarlab qsurface`.
pub fn qsurface(args: &QSurfaceArgs) -> Result<()> {
    let run = Run::open(&args.run)?;
    let agent = run.load_seed(args.run_seed)?;
    let algorithm = run.config().agent.algorithm();
    let surface =
        QSurface::paper_grid(lunarlab_train::action_values_at(agent.as_ref(), algorithm)?);
    let manifest = run.manifest();
    let title = format!(
        "Q(x, y, 0, 0, 0, 0, 0, 0; a): {} (heuristic {}), seed {}",
        manifest.algo, manifest.heuristic, args.run_seed
    );
    q_surface_heatmaps(&args.out, &title, &surface)?;
    eprintln!("wrote {}", args.out.display());
    if let Some(path) = &args.csv {
        lunarlab_io::write_atomic(path, surface.to_csv().as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
