//! The Q-value surface of the paper's Visualization section:
//! `Q(x, y, 0, 0, 0, 0, 0, 0; a)` for `x, y` in `[-1, 1]` with step 0.1.

use std::io::Write;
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

    /// One heat map per action, side by side, as a PNG: `cell` pixels per
    /// grid point, y up, one shared colour scale (dark blue = lowest Q,
    /// yellow = highest), a 4-pixel gap between actions.
    pub fn write_png(&self, path: &Path, cell: u32) -> Result<(), DqnError> {
        let n = self.coords.len() as u32;
        let gap = 4;
        let panels = self.values.len() as u32;
        let (w, h) = (panels * n * cell + (panels - 1) * gap, n * cell);
        let all = self.values.iter().flatten().flatten();
        let lo = all.clone().copied().fold(f32::INFINITY, f32::min);
        let hi = all.copied().fold(f32::NEG_INFINITY, f32::max);
        let mut pixels = vec![255u8; (w * h * 3) as usize];
        for (a, grid) in self.values.iter().enumerate() {
            for py in 0..h {
                let iy = (n - 1 - py / cell) as usize;
                for px in 0..n * cell {
                    let ix = (px / cell) as usize;
                    let t = if hi > lo {
                        (grid[iy][ix] - lo) / (hi - lo)
                    } else {
                        0.5
                    };
                    let x = a as u32 * (n * cell + gap) + px;
                    let i = ((py * w + x) * 3) as usize;
                    pixels[i..i + 3].copy_from_slice(&colour(t));
                }
            }
        }
        let io = |source| DqnError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let png_err = |e: png::EncodingError| DqnError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other(e),
        };
        let mut writer = encoder.write_header().map_err(png_err)?;
        writer.write_image_data(&pixels).map_err(png_err)?;
        writer.finish().map_err(png_err)?;
        Ok(())
    }

    /// Writes [`QSurface::to_csv`] to a file.
    pub fn write_csv(&self, path: &Path) -> Result<(), DqnError> {
        let io = |source| DqnError::Io {
            path: path.to_path_buf(),
            source,
        };
        std::fs::File::create(path)
            .and_then(|mut f| f.write_all(self.to_csv().as_bytes()))
            .map_err(io)
    }
}

/// A blue-to-yellow ramp through teal and green, `t` in [0, 1].
fn colour(t: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 4] = [
        [68.0, 1.0, 84.0],
        [49.0, 104.0, 142.0],
        [53.0, 183.0, 121.0],
        [253.0, 231.0, 37.0],
    ];
    let t = t.clamp(0.0, 1.0) * 3.0;
    let k = (t as usize).min(2);
    let f = t - k as f32;
    let mix = |c: usize| (STOPS[k][c] + f * (STOPS[k + 1][c] - STOPS[k][c])).round() as u8;
    [mix(0), mix(1), mix(2)]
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
