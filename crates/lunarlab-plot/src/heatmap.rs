//! The paper's Q-value surfaces seen from above: one heat map per action on
//! a shared colour scale, with a colour bar.

use std::ops::Range;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::{render_png, PlotError};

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
    let scale = Scale {
        lo,
        hi,
        span: (hi - lo).max(1e-9),
    };
    let cells = Cells::of(surface);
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
            draw_panel(panel, &name, grid, surface, &cells, &scale)?;
        }
        draw_colour_bar(&bar, &scale)
    })
}

/// The shared colour scale: every panel and the bar colour a value alike.
struct Scale {
    lo: f64,
    hi: f64,
    /// `hi - lo`, kept above zero so a flat surface still has a colour.
    span: f64,
}

impl Scale {
    fn colour_of(&self, v: f64) -> RGBColor {
        let c = ViridisRGB::get_color((v - self.lo) / self.span);
        RGBColor(c.0, c.1, c.2)
    }
}

/// Where the cells sit: each grid point is the centre of a cell half a step
/// wide either side, so the axes run half a step past the outer points.
struct Cells {
    dx: f64,
    dy: f64,
    x_range: Range<f64>,
    y_range: Range<f64>,
}

impl Cells {
    fn of(surface: &QSurface) -> Cells {
        let dx = (surface.xs[1] - surface.xs[0]) / 2.0;
        let dy = (surface.ys[1] - surface.ys[0]) / 2.0;
        Cells {
            dx,
            dy,
            x_range: (surface.xs[0] - dx)..(surface.xs[surface.xs.len() - 1] + dx),
            y_range: (surface.ys[0] - dy)..(surface.ys[surface.ys.len() - 1] + dy),
        }
    }
}

/// One action's heat map: its axes, then a filled cell per grid point.
fn draw_panel(
    panel: &DrawingArea<BitMapBackend, Shift>,
    name: &str,
    grid: &[Vec<f64>],
    surface: &QSurface,
    cells: &Cells,
    scale: &Scale,
) -> Result<(), String> {
    let (dx, dy) = (cells.dx, cells.dy);
    let mut chart = ChartBuilder::on(panel)
        .caption(name, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(cells.x_range.clone(), cells.y_range.clone())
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
    let points = grid
        .iter()
        .enumerate()
        .flat_map(|(iy, row)| row.iter().enumerate().map(move |(ix, &v)| (ix, iy, v)));
    chart
        .draw_series(points.map(|(ix, iy, v)| {
            let (x, y) = (surface.xs[ix], surface.ys[iy]);
            Rectangle::new(
                [(x - dx, y - dy), (x + dx, y + dy)],
                scale.colour_of(v).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// The colour bar: the scale from `lo` to `hi` in 100 bands, labelled on
/// its right.
fn draw_colour_bar(bar: &DrawingArea<BitMapBackend, Shift>, scale: &Scale) -> Result<(), String> {
    let (lo, hi, span) = (scale.lo, scale.hi, scale.span);
    let mut legend = ChartBuilder::on(bar)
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
            Rectangle::new(
                [(0.0, v0), (1.0, v1)],
                scale.colour_of((v0 + v1) / 2.0).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}
