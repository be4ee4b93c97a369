//! Score fields: grad log u per level, stored on the 64 x 64 grid and looked up bilinearly.
//!
//! Every field source (exact heat kernel, learned U-net, Gaussian baseline) produces a
//! [`ScoreGrid`]; the sampler only sees the [`ScoreField`] trait. Scores are kept in
//! "per pixel" units (d log u / d px); the sampler converts to normalised units (x 32) and the
//! training target is the sigma-scaled field (x sigma_i, `docs/method.md` §4).

use crate::map::Map;
use crate::params::{sigma_px, CELLS, LEVELS, LOG_FLOOR, SIZE};

/// "The score at (level, position)": grad log p in per-pixel units at a pixel position.
pub trait ScoreField {
    fn score(&self, level: usize, p: [f32; 2]) -> [f32; 2];
}

/// Ten score fields (one per level), each 64 x 64 x 2, row-major, per-pixel units.
#[derive(Clone, Debug, PartialEq)]
pub struct ScoreGrid {
    data: Vec<[f32; 2]>,
}

impl ScoreGrid {
    /// All-zero fields.
    pub fn zeros() -> ScoreGrid {
        ScoreGrid { data: vec![[0.0; 2]; LEVELS * CELLS] }
    }

    /// From per-level fields (LEVELS x CELLS vectors).
    pub fn from_levels(levels: Vec<Vec<[f32; 2]>>) -> ScoreGrid {
        assert_eq!(levels.len(), LEVELS);
        let mut data = Vec::with_capacity(LEVELS * CELLS);
        for l in levels {
            assert_eq!(l.len(), CELLS);
            data.extend(l);
        }
        ScoreGrid { data }
    }

    /// The field of level `i` (0-based), row-major.
    pub fn level(&self, i: usize) -> &[[f32; 2]] {
        &self.data[i * CELLS..(i + 1) * CELLS]
    }

    /// Mutable field of level `i`.
    pub fn level_mut(&mut self, i: usize) -> &mut [[f32; 2]] {
        &mut self.data[i * CELLS..(i + 1) * CELLS]
    }

    /// The sigma-scaled target of `docs/method.md` §4 as planar channels: `2 * LEVELS` planes of
    /// 64 x 64, channel 2i = sigma_i * d/dx, 2i + 1 = sigma_i * d/dy (pixel units).
    pub fn to_sigma_scaled(&self) -> Vec<f32> {
        let mut out = vec![0.0; 2 * LEVELS * CELLS];
        for i in 0..LEVELS {
            let s = sigma_px(i);
            for (c, v) in self.level(i).iter().enumerate() {
                out[(2 * i) * CELLS + c] = s * v[0];
                out[(2 * i + 1) * CELLS + c] = s * v[1];
            }
        }
        out
    }

    /// Inverse of [`ScoreGrid::to_sigma_scaled`].
    pub fn from_sigma_scaled(planes: &[f32]) -> ScoreGrid {
        assert_eq!(planes.len(), 2 * LEVELS * CELLS);
        let mut g = ScoreGrid::zeros();
        for i in 0..LEVELS {
            let s = sigma_px(i);
            for (c, v) in g.level_mut(i).iter_mut().enumerate() {
                *v = [planes[(2 * i) * CELLS + c] / s, planes[(2 * i + 1) * CELLS + c] / s];
            }
        }
        g
    }

    /// Set the field to zero in the given cells (e.g. insulators).
    pub fn zero_where(&mut self, mask: &[bool]) {
        for i in 0..LEVELS {
            for (v, &m) in self.level_mut(i).iter_mut().zip(mask) {
                if m {
                    *v = [0.0; 2];
                }
            }
        }
    }
}

impl ScoreGrid {
    /// The wall treatment of [`crate::params::SamplerParams::wall_push`]: in every insulator
    /// cell that is not an obstacle, replace the score by `strength` times the unit vector
    /// pointing away from neighbouring obstacles and toward neighbouring free cells. Uses the
    /// map the sampler checks collisions against.
    pub fn with_wall_push(&self, map: &Map, strength: f32) -> ScoreGrid {
        let dirs = rim_directions(map);
        let mut out = self.clone();
        for i in 0..LEVELS {
            for (v, d) in out.level_mut(i).iter_mut().zip(&dirs) {
                if let Some(d) = d {
                    *v = [strength * d[0], strength * d[1]];
                }
            }
        }
        out
    }
}

/// Unit directions out of the insulating rim, per cell (None outside the rim or where the
/// neighbours cancel).
pub fn rim_directions(map: &Map) -> Vec<Option<[f32; 2]>> {
    let (ins, obs) = (map.insulators(), map.obstacles());
    (0..CELLS)
        .map(|c| {
            if !ins[c] || obs[c] {
                return None;
            }
            let (x, y) = ((c % SIZE) as i64, (c / SIZE) as i64);
            let mut v = [0.0f32; 2];
            for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= SIZE as i64 || ny >= SIZE as i64 {
                    continue;
                }
                let n = ny as usize * SIZE + nx as usize;
                let sign = if !ins[n] {
                    1.0
                } else if obs[n] {
                    -1.0
                } else {
                    0.0
                };
                v[0] += sign * dx as f32;
                v[1] += sign * dy as f32;
            }
            let len = (v[0] * v[0] + v[1] * v[1]).sqrt();
            (len > 0.0).then(|| [v[0] / len, v[1] / len])
        })
        .collect()
}

impl ScoreField for ScoreGrid {
    /// Bilinear interpolation between cell centres (cell (i, j) is centred at (i + .5, j + .5)),
    /// clamped at the map edge.
    fn score(&self, level: usize, p: [f32; 2]) -> [f32; 2] {
        bilinear(self.level(level), p)
    }
}

/// Bilinear lookup of a row-major 64 x 64 vector field at pixel position `p`.
pub fn bilinear(field: &[[f32; 2]], p: [f32; 2]) -> [f32; 2] {
    let max = (SIZE - 1) as f32;
    let fx = (p[0] - 0.5).clamp(0.0, max);
    let fy = (p[1] - 0.5).clamp(0.0, max);
    let (x0, y0) = (fx.floor() as usize, fy.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(SIZE - 1), (y0 + 1).min(SIZE - 1));
    let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
    let f = |x: usize, y: usize| field[y * SIZE + x];
    let (a, b, c, d) = (f(x0, y0), f(x1, y0), f(x0, y1), f(x1, y1));
    let mut out = [0.0; 2];
    for k in 0..2 {
        let top = a[k] + tx * (b[k] - a[k]);
        let bottom = c[k] + tx * (d[k] - c[k]);
        out[k] = top + ty * (bottom - top);
    }
    out
}

/// Score of one heat level (`docs/method.md` §4): normalise `u` to a probability, clamp at 1e-9,
/// take the log and differentiate with central differences; zero inside insulators.
pub fn score_from_heat(u: &[f32], insulator: &[bool]) -> Vec<[f32; 2]> {
    let total: f32 = u.iter().sum();
    let inv = if total > 0.0 { 1.0 / total } else { 0.0 };
    let logu: Vec<f32> = u.iter().map(|&v| (v * inv).max(LOG_FLOOR).ln()).collect();
    let mut out = vec![[0.0; 2]; CELLS];
    for y in 1..SIZE - 1 {
        for x in 1..SIZE - 1 {
            let c = y * SIZE + x;
            if insulator[c] {
                continue;
            }
            out[c] = [0.5 * (logu[c + 1] - logu[c - 1]), 0.5 * (logu[c + SIZE] - logu[c - SIZE])];
        }
    }
    out
}
