//! Pictures of what happened in training: learning curves with a band across
//! seeds, and the paper's Q-value surfaces as heat maps, written as PNG.
//!
//! Drawing is done by `plotters` into a memory buffer, then encoded with
//! `png` and written atomically through `lunarlab-io`, so a crash never
//! leaves half a picture. Text needs a TrueType font: the first found of
//! `$LUNARLAB_FONT` and the usual DejaVu / Liberation paths (Debian's
//! `fonts-dejavu-core`, which `tools/setup.sh` installs when missing).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use thiserror::Error;

/// Why a picture could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// No usable TrueType font.
    #[error("no TrueType font found (tried $LUNARLAB_FONT and {tried}); install fonts-dejavu-core or set LUNARLAB_FONT to a .ttf file")]
    NoFont {
        /// The paths that were tried.
        tried: String,
    },
    /// Nothing to draw.
    #[error("cannot plot {path}: {reason}")]
    Empty {
        /// The picture that was asked for.
        path: PathBuf,
        /// What was missing.
        reason: String,
    },
    /// Drawing failed inside plotters.
    #[error("cannot draw {path}: {message}")]
    Draw {
        /// The picture being drawn.
        path: PathBuf,
        /// plotters' message.
        message: String,
    },
    /// Encoding or writing the PNG failed.
    #[error("cannot write {path}")]
    Write {
        /// The destination.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

const FONT_CANDIDATES: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers a font with plotters once per process.
fn ensure_font() -> Result<(), PlotError> {
    static FONT: OnceLock<bool> = OnceLock::new();
    let ok = *FONT.get_or_init(|| {
        let env = std::env::var("LUNARLAB_FONT").ok();
        let candidates = env.iter().map(String::as_str).chain(FONT_CANDIDATES);
        for path in candidates {
            if let Ok(bytes) = std::fs::read(path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::NoFont {
            tried: FONT_CANDIDATES.join(", "),
        })
    }
}

/// Distinct line colours (Okabe-Ito, readable by colour-blind people).
const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(240, 228, 66),
];

/// One labelled configuration: the per-episode returns of each of its runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// `runs[seed][episode]`: training return of each episode of each run.
    pub runs: Vec<Vec<f64>>,
}

/// Trailing moving average over `window` values (fewer at the start).
pub fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    let window = window.max(1);
    let mut out = Vec::with_capacity(values.len());
    let mut sum = 0.0;
    for (i, v) in values.iter().enumerate() {
        sum += v;
        if i >= window {
            sum -= values[i - window];
        }
        out.push(sum / (i + 1).min(window) as f64);
    }
    out
}

/// How training returns are smoothed before they are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Smoothing {
    /// A trailing moving average over this many episodes, one point per
    /// episode (Figure 1's style).
    Trailing(usize),
    /// The mean of each consecutive block of this many episodes, one point
    /// per block at the block's last episode (Figure 2: "the average score
    /// for every 100 episode").
    Blocks(usize),
    /// No smoothing: greedy validation scores on a grid of this many
    /// training env steps (point `i` at `(i + 1) * steps`).
    EnvSteps(u64),
}

impl Smoothing {
    fn apply(self, values: &[f64]) -> Vec<f64> {
        match self {
            Smoothing::Trailing(window) => moving_average(values, window),
            Smoothing::Blocks(size) => block_means(values, size),
            Smoothing::EnvSteps(_) => values.to_vec(),
        }
    }

    /// The training episode (1-based) at which point `i` of a smoothed curve sits.
    fn episode_of(self, i: usize) -> f64 {
        match self {
            Smoothing::Trailing(_) => (i + 1) as f64,
            Smoothing::Blocks(size) => ((i + 1) * size.max(1)) as f64,
            Smoothing::EnvSteps(steps) => (i as u64 + 1) as f64 * steps as f64,
        }
    }

    fn describe(self) -> String {
        match self {
            Smoothing::Trailing(window) => format!("return, mean of last {window} episodes"),
            Smoothing::Blocks(size) => format!("mean return of each {size} episodes"),
            Smoothing::EnvSteps(_) => "greedy validation score".into(),
        }
    }

    fn x_desc(self) -> &'static str {
        match self {
            Smoothing::EnvSteps(_) => "training env steps",
            _ => "training episode",
        }
    }
}

/// Means of consecutive blocks of `size` values; a last, partial block is
/// dropped, so every point averages the same number of episodes.
pub fn block_means(values: &[f64], size: usize) -> Vec<f64> {
    let size = size.max(1);
    values
        .chunks_exact(size)
        .map(|block| block.iter().sum::<f64>() / size as f64)
        .collect()
}

/// Mean, min and max across runs at each point that at least one run
/// reached, of the runs' smoothed curves.
pub fn band(runs: &[Vec<f64>], smoothing: Smoothing) -> Vec<(f64, f64, f64)> {
    let smoothed: Vec<Vec<f64>> = runs.iter().map(|r| smoothing.apply(r)).collect();
    let longest = smoothed.iter().map(Vec::len).max().unwrap_or(0);
    (0..longest)
        .map(|e| {
            let at: Vec<f64> = smoothed.iter().filter_map(|r| r.get(e).copied()).collect();
            let mean = at.iter().sum::<f64>() / at.len() as f64;
            let lo = at.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = at.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (mean, lo, hi)
        })
        .collect()
}

fn draw_error(path: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    }
}

/// Renders into an RGB buffer with `draw`, then writes it as a PNG atomically.
fn render_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(), PlotError> {
    ensure_font()?;
    let mut rgb = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(|e| e.to_string())
            .map_err(draw_error(path))?;
        draw(&root).map_err(draw_error(path))?;
        root.present()
            .map_err(|e| e.to_string())
            .map_err(draw_error(path))?;
    }
    let write_error = |source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, size.0, size.1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // Flat-coloured charts and frames shrink to about a third this way.
        encoder.set_compression(png::Compression::Best);
        encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
        let mut writer = encoder
            .write_header()
            .map_err(|e| write_error(std::io::Error::other(e)))?;
        writer
            .write_image_data(&rgb)
            .map_err(|e| write_error(std::io::Error::other(e)))?;
    }
    lunarlab_io::write_atomic(path, &bytes).map_err(write_error)
}

/// Draws training returns per episode, smoothed as `smoothing` says, one
/// line per series (mean across its runs) with a shaded band from the
/// lowest to the highest run, and a dashed line at 200 ("solved").
pub fn learning_curves(
    path: impl AsRef<Path>,
    title: &str,
    series: &[Series],
    smoothing: Smoothing,
) -> Result<(), PlotError> {
    let path = path.as_ref();
    let bands: Vec<Vec<(f64, f64, f64)>> =
        series.iter().map(|s| band(&s.runs, smoothing)).collect();
    let longest = bands.iter().map(Vec::len).max().unwrap_or(0);
    if longest == 0 {
        return Err(PlotError::Empty {
            path: path.to_path_buf(),
            reason: "no episodes in any run".into(),
        });
    }
    let (mut y_lo, mut y_hi) = (200.0f64, 200.0f64);
    for b in bands.iter().flatten() {
        y_lo = y_lo.min(b.1);
        y_hi = y_hi.max(b.2);
    }
    let pad = ((y_hi - y_lo) * 0.05).max(1.0);
    let (y_lo, y_hi) = (y_lo - pad, y_hi + pad);
    let x_hi = smoothing.episode_of(longest.saturating_sub(1));
    let x = |i: usize| smoothing.episode_of(i);
    render_png(path, (960, 560), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 24))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0f64..x_hi, y_lo..y_hi)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(smoothing.x_desc())
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .y_desc(smoothing.describe())
            .axis_desc_style(("sans-serif", 16))
            .label_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, 200.0), (x_hi, 200.0)],
                6,
                4,
                RGBColor(90, 90, 90).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
        for (i, (s, b)) in series.iter().zip(&bands).enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            let upper = b.iter().enumerate().map(|(e, v)| (x(e), v.2));
            let lower = b.iter().enumerate().rev().map(|(e, v)| (x(e), v.1));
            let outline: Vec<(f64, f64)> = upper.chain(lower).collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    outline,
                    colour.mix(0.18).filled(),
                )))
                .map_err(|e| e.to_string())?;
            let label = format!(
                "{} ({} run{})",
                s.label,
                s.runs.len(),
                if s.runs.len() == 1 { "" } else { "s" }
            );
            chart
                .draw_series(
                    LineSeries::new(
                        b.iter().enumerate().map(|(e, v)| (x(e), v.0)),
                        colour.stroke_width(2),
                    )
                    .point_size(if matches!(smoothing, Smoothing::Blocks(_)) {
                        3
                    } else {
                        0
                    }),
                )
                .map_err(|e| e.to_string())?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .draw()
            .map_err(|e| e.to_string())
    })
}

/// A tick label with one decimal and no "-0.0".
fn tick(v: f64) -> String {
    let v = (v * 10.0).round() / 10.0;
    format!("{:.1}", if v == 0.0 { 0.0 } else { v })
}

/// Q-values of one state slice: `q[action][iy][ix]` at `xs[ix]`, `ys[iy]`.
#[derive(Debug, Clone, PartialEq)]
pub struct QSurface {
    /// Horizontal positions, increasing.
    pub xs: Vec<f64>,
    /// Vertical positions, increasing.
    pub ys: Vec<f64>,
    /// One grid per action.
    pub q: Vec<Vec<Vec<f64>>>,
    /// Label of each action, e.g. "0 noop".
    pub action_names: Vec<String>,
}

/// Lunar Lander's four discrete actions, as the heat maps label them.
pub const LANDER_ACTIONS: [&str; 4] = [
    "action 0: noop",
    "action 1: left engine",
    "action 2: main engine",
    "action 3: right engine",
];

impl QSurface {
    /// A surface of Lunar Lander's four actions on the square grid `coords`
    /// (`q[action][iy][ix]`).
    pub fn lander(coords: Vec<f64>, q: Vec<Vec<Vec<f64>>>) -> QSurface {
        QSurface {
            xs: coords.clone(),
            ys: coords,
            q,
            action_names: LANDER_ACTIONS.map(String::from).to_vec(),
        }
    }

    /// The paper's picture of any agent: its four action values at every
    /// point of the grid `x, y` in -1, -0.9, ..., 1, as `values(x, y)`
    /// gives them (the paper fixes the other six state variables at 0).
    pub fn paper_grid(mut values: impl FnMut(f64, f64) -> [f64; 4]) -> QSurface {
        let coords: Vec<f64> = (-10..=10).map(|i| f64::from(i) / 10.0).collect();
        let n = coords.len();
        let mut q = vec![vec![vec![0.0; n]; n]; 4];
        for (iy, &y) in coords.iter().enumerate() {
            for (ix, &x) in coords.iter().enumerate() {
                for (a, v) in values(x, y).into_iter().enumerate() {
                    q[a][iy][ix] = v;
                }
            }
        }
        QSurface::lander(coords, q)
    }

    /// The values as CSV: `x,y,q0,...`, one row per point, y outer.
    pub fn to_csv(&self) -> String {
        let mut csv = String::from("x,y");
        for a in 0..self.q.len() {
            csv.push_str(&format!(",q{a}"));
        }
        csv.push('\n');
        for (iy, y) in self.ys.iter().enumerate() {
            for (ix, x) in self.xs.iter().enumerate() {
                csv.push_str(&format!("{x},{y}"));
                for grid in &self.q {
                    csv.push_str(&format!(",{}", grid[iy][ix]));
                }
                csv.push('\n');
            }
        }
        csv
    }
}

/// Draws one heat map per action on a shared colour scale, with a colour bar:
/// the paper's Q-value surfaces seen from above.
pub fn q_surface_heatmaps(
    path: impl AsRef<Path>,
    title: &str,
    surface: &QSurface,
) -> Result<(), PlotError> {
    let path = path.as_ref();
    let values = surface.q.iter().flatten().flatten().copied();
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if surface.q.is_empty()
        || surface.xs.len() < 2
        || surface.ys.len() < 2
        || !lo.is_finite()
        || !hi.is_finite()
    {
        return Err(PlotError::Empty {
            path: path.to_path_buf(),
            reason: "the surface needs at least a 2 x 2 grid of finite values".into(),
        });
    }
    let span = (hi - lo).max(1e-9);
    let colour_of = |v: f64| {
        let c = ViridisRGB::get_color((v - lo) / span);
        RGBColor(c.0, c.1, c.2)
    };
    let dx = (surface.xs[1] - surface.xs[0]) / 2.0;
    let dy = (surface.ys[1] - surface.ys[0]) / 2.0;
    let x_range = (surface.xs[0] - dx)..(surface.xs[surface.xs.len() - 1] + dx);
    let y_range = (surface.ys[0] - dy)..(surface.ys[surface.ys.len() - 1] + dy);
    render_png(path, (980, 900), |root| {
        let root = root
            .titled(title, ("sans-serif", 24))
            .map_err(|e| e.to_string())?;
        let (maps, bar) = root.split_horizontally(860);
        let panels = maps.split_evenly((2, surface.q.len().div_ceil(2)));
        for (a, (grid, panel)) in surface.q.iter().zip(panels.iter()).enumerate() {
            let name = surface
                .action_names
                .get(a)
                .cloned()
                .unwrap_or_else(|| format!("action {a}"));
            let mut chart = ChartBuilder::on(panel)
                .caption(name, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(44)
                .build_cartesian_2d(x_range.clone(), y_range.clone())
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("x")
                .y_desc("y")
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| e.to_string())?;
            let cells = grid
                .iter()
                .enumerate()
                .flat_map(|(iy, row)| row.iter().enumerate().map(move |(ix, &v)| (ix, iy, v)));
            chart
                .draw_series(cells.map(|(ix, iy, v)| {
                    let (x, y) = (surface.xs[ix], surface.ys[iy]);
                    Rectangle::new([(x - dx, y - dy), (x + dx, y + dy)], colour_of(v).filled())
                }))
                .map_err(|e| e.to_string())?;
        }
        let mut legend = ChartBuilder::on(&bar)
            .margin_top(60)
            .margin_bottom(60)
            .margin_right(50)
            .y_label_area_size(0)
            .right_y_label_area_size(50)
            .caption("Q", ("sans-serif", 18))
            .build_cartesian_2d(0f64..1f64, lo..hi)
            .map_err(|e| e.to_string())?
            .set_secondary_coord(0f64..1f64, lo..hi);
        legend
            .configure_secondary_axes()
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| e.to_string())?;
        let steps = 100;
        legend
            .draw_series((0..steps).map(|i| {
                let v0 = lo + span * i as f64 / steps as f64;
                let v1 = lo + span * (i + 1) as f64 / steps as f64;
                Rectangle::new([(0.0, v0), (1.0, v1)], colour_of((v0 + v1) / 2.0).filled())
            }))
            .map_err(|e| e.to_string())?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_grid_samples_every_point_once_in_csv_order() {
        let surface = QSurface::paper_grid(|x, y| [x, y, x + y, 0.0]);
        assert_eq!(
            (surface.xs.len(), surface.xs[0], surface.xs[20]),
            (21, -1.0, 1.0)
        );
        assert_eq!(surface.q[0][3][13], surface.xs[13]);
        assert_eq!(surface.q[1][3][13], surface.ys[3]);
        let csv = surface.to_csv();
        assert_eq!(csv.lines().count(), 1 + 21 * 21);
        assert!(
            csv.starts_with("x,y,q0,q1,q2,q3\n-1,-1,-1,-1,-2,0\n-0.9,-1,"),
            "{csv}"
        );
    }

    #[test]
    fn block_means_average_whole_blocks_only() {
        assert_eq!(block_means(&[1.0, 3.0, 5.0, 7.0, 9.0], 2), vec![2.0, 6.0]);
        assert!(block_means(&[1.0], 2).is_empty());
    }

    #[test]
    fn moving_average_is_trailing_and_uses_what_is_there_at_the_start() {
        assert_eq!(
            moving_average(&[2.0, 4.0, 6.0, 8.0], 2),
            vec![2.0, 3.0, 5.0, 7.0]
        );
        assert_eq!(moving_average(&[1.0, 2.0, 3.0], 100), vec![1.0, 1.5, 2.0]);
    }

    #[test]
    fn band_covers_runs_of_different_lengths() {
        let b = band(
            &[vec![0.0, 10.0, 20.0], vec![4.0, 6.0]],
            Smoothing::Trailing(1),
        );
        assert_eq!(
            b,
            vec![(2.0, 0.0, 4.0), (8.0, 6.0, 10.0), (20.0, 20.0, 20.0)]
        );
    }

    fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        (info.width, info.height, buf)
    }

    #[test]
    fn learning_curves_are_written_and_not_blank() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("curves.png");
        let runs = |shift: f64| {
            (0..300)
                .map(|e| -200.0 + e as f64 + shift)
                .collect::<Vec<_>>()
        };
        let series = [
            Series {
                label: "DQN".into(),
                runs: vec![runs(0.0), runs(30.0)],
            },
            Series {
                label: "DQN+H".into(),
                runs: vec![runs(60.0)],
            },
        ];
        learning_curves(&path, "test", &series, Smoothing::Trailing(100)).unwrap();
        learning_curves(
            dir.path().join("b.png"),
            "test",
            &series,
            Smoothing::Blocks(100),
        )
        .unwrap();
        let (w, h, rgb) = decode(&path);
        assert_eq!((w, h), (960, 560));
        let coloured = rgb
            .chunks(3)
            .filter(|p| p[0] != p[1] || p[1] != p[2])
            .count();
        assert!(coloured > 2000, "only {coloured} coloured pixels");
        let empty = learning_curves(dir.path().join("e.png"), "t", &[], Smoothing::Trailing(100))
            .unwrap_err();
        assert!(empty.to_string().contains("no episodes"));
    }

    #[test]
    fn q_surfaces_are_written_and_missing_dirs_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let xs: Vec<f64> = (0..21).map(|i| -1.0 + 0.1 * i as f64).collect();
        let grid: Vec<Vec<f64>> = xs
            .iter()
            .map(|y| xs.iter().map(|x| -(x * x + y * y)).collect())
            .collect();
        let surface = QSurface {
            xs: xs.clone(),
            ys: xs,
            q: vec![grid.clone(), grid.clone(), grid.clone(), grid],
            action_names: ["0 noop", "1 left", "2 main", "3 right"]
                .map(String::from)
                .to_vec(),
        };
        let path = dir.path().join("q.png");
        q_surface_heatmaps(&path, "Q", &surface).unwrap();
        assert_eq!(decode(&path).0, 980);
        let err = q_surface_heatmaps("/nonexistent-lunarlab/q.png", "Q", &surface).unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent-lunarlab/q.png"),
            "{err}"
        );
    }
}
