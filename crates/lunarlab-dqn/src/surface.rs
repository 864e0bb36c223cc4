//! The Q-value surface of the paper's Visualization section:
//! `Q(x, y, 0, 0, 0, 0, 0, 0; a)` for `x, y` in `[-1, 1]` with step 0.1.

use std::path::Path;

use crate::mlp::{Mlp, Workspace};
use crate::DqnError;

/// Q-values on a square grid: `values[a][iy][ix]` at `(coords[ix], coords[iy])`.
#[derive(Debug, Clone, PartialEq)]
pub struct QSurface {
    /// Grid coordinates, shared by x and y.
    pub coords: Vec<f32>,
    /// One `coords.len() x coords.len()` grid per action, rows indexed by y.
    pub values: Vec<Vec<Vec<f32>>>,
}

impl QSurface {
    /// The paper's grid: 21 points from -1 to 1, the other six inputs zero.
    pub fn paper(net: &Mlp) -> QSurface {
        let coords: Vec<f32> = (-10..=10).map(|i| i as f32 / 10.0).collect();
        QSurface::on_grid(net, &coords)
    }

    /// The surface on any grid of coordinates.
    pub fn on_grid(net: &Mlp, coords: &[f32]) -> QSurface {
        let n = coords.len();
        let mut input = vec![0.0f32; n * n * net.inputs()];
        for (iy, &y) in coords.iter().enumerate() {
            for (ix, &x) in coords.iter().enumerate() {
                let row = &mut input[(iy * n + ix) * net.inputs()..];
                row[0] = x;
                row[1] = y;
            }
        }
        let mut ws = Workspace::new(net.sizes(), n * n);
        let out = net.forward(&input, n * n, &mut ws);
        let actions = net.outputs();
        let values = (0..actions)
            .map(|a| {
                (0..n)
                    .map(|iy| (0..n).map(|ix| out[(iy * n + ix) * actions + a]).collect())
                    .collect()
            })
            .collect();
        QSurface {
            coords: coords.to_vec(),
            values,
        }
    }

    /// CSV with header `x,y,q0,q1,q2,q3`, one row per grid point.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("x,y");
        for a in 0..self.values.len() {
            s.push_str(&format!(",q{a}"));
        }
        s.push('\n');
        for (iy, y) in self.coords.iter().enumerate() {
            for (ix, x) in self.coords.iter().enumerate() {
                s.push_str(&format!("{x},{y}"));
                for grid in &self.values {
                    s.push_str(&format!(",{}", grid[iy][ix]));
                }
                s.push('\n');
            }
        }
        s
    }

    /// One heat map per action on a shared colour scale, drawn by
    /// `lunarlab-plot` (the same picture `lunarlab qsurface` makes).
    pub fn write_png(&self, path: &Path, title: &str) -> Result<(), DqnError> {
        let coords: Vec<f64> = self.coords.iter().map(|&c| f64::from(c)).collect();
        let q = self
            .values
            .iter()
            .map(|grid| {
                grid.iter()
                    .map(|row| row.iter().map(|&v| f64::from(v)).collect())
                    .collect()
            })
            .collect();
        let surface = lunarlab_plot::QSurface::lander(coords, q);
        lunarlab_plot::q_surface_heatmaps(path, title, &surface).map_err(|e| DqnError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        })
    }

    /// Writes [`QSurface::to_csv`] to a file.
    pub fn write_csv(&self, path: &Path) -> Result<(), DqnError> {
        let io = |source| DqnError::Io {
            path: path.to_path_buf(),
            source,
        };
        lunarlab_io::write_atomic(path, self.to_csv().as_bytes()).map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lunarlab_rng::Generator;

    #[test]
    fn grid_matches_single_forward_passes() {
        let sizes = [8, 16, 4];
        let net = Mlp::new(&sizes, &mut Generator::from_seed(5)).unwrap();
        let surface = QSurface::paper(&net);
        assert_eq!(surface.coords.len(), 21);
        assert_eq!((surface.coords[0], surface.coords[20]), (-1.0, 1.0));
        let mut ws = Workspace::new(&sizes, 1);
        let q = net
            .forward(&[0.3, -0.7, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1, &mut ws)
            .to_vec();
        for (a, &qa) in q.iter().enumerate() {
            assert!((surface.values[a][3][13] - qa).abs() < 1e-5);
        }
        let csv = surface.to_csv();
        assert_eq!(csv.lines().count(), 1 + 21 * 21);
        assert!(csv.starts_with("x,y,q0,q1,q2,q3\n-1,-1,"));
    }
}
