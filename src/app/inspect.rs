//! What the teaching views show (`docs/method.md` §12): the heat along a line for the insulator
//! kernel beside the plain Gaussian kernel, the angle between two score fields in every cell,
//! and the history of a run. Pure functions of maps, heats and fields; the page draws them.

use serde::Serialize;

use crate::method::map::{dist, Grid, Map};
use crate::method::score::ScoreGrid;
use crate::params::Scale;

/// The plain Gaussian kernel of one level (0-based) on `grid`: the equal-weight mixture of
/// normals of std sigma_i at the goals, at cell centres, normalised to sum 1 (all zero without
/// goals). The insulator kernel's counterpart is [`crate::method::heat::HeatLevels::smoothed`].
pub fn gaussian_kernel(grid: Grid, scale: Scale, goals: &[[f32; 2]], level: usize) -> Vec<f32> {
    let s2 = scale.sigma_px(level) * scale.sigma_px(level);
    let mut out: Vec<f32> = (0..grid.cells())
        .map(|c| {
            let p = grid.centre(c);
            goals.iter().map(|g| (-((g[0] - p[0]).powi(2) + (g[1] - p[1]).powi(2)) / (2.0 * s2)).exp()).sum()
        })
        .collect();
    normalise(&mut out);
    out
}

/// Scale to sum 1 (unchanged if the sum is zero).
pub fn normalise(u: &mut [f32]) {
    let total: f32 = u.iter().sum();
    if total > 0.0 {
        u.iter_mut().for_each(|v| *v /= total);
    }
}

/// The heat of two kernels along a straight line, sampled in the cells the line passes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Profile {
    /// Distance from the line's start, px.
    pub distance: Vec<f32>,
    /// The insulator heat kernel there (normalised over the map).
    pub insulator: Vec<f32>,
    /// The plain Gaussian kernel there (normalised over the map).
    pub gaussian: Vec<f32>,
    /// Is the sample in an obstacle (a wall the line crosses)?
    pub obstacle: Vec<bool>,
}

/// Sample `insulator` and `gaussian` (per-cell values on the map's grid) at `samples` evenly
/// spaced points from `a` to `b` (px), each in the cell containing it; points off the map are
/// dropped. At least 2 samples.
pub fn profile(map: &Map, insulator: &[f32], gaussian: &[f32], a: [f32; 2], b: [f32; 2], samples: usize) -> Profile {
    let grid = map.grid();
    let n = samples.max(2);
    let len = dist(a, b);
    let mut out = Profile { distance: Vec::new(), insulator: Vec::new(), gaussian: Vec::new(), obstacle: Vec::new() };
    for k in 0..n {
        let t = k as f32 / (n - 1) as f32;
        let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        let Some((x, y)) = grid.cell_of(p) else { continue };
        let c = grid.idx(x, y);
        out.distance.push(t * len);
        out.insulator.push(insulator[c]);
        out.gaussian.push(gaussian[c]);
        out.obstacle.push(map.obstacles()[c]);
    }
    out
}

/// The angle between two score fields of one level (0-based) in every cell, degrees in
/// [0, 180]; NaN where either vector is (near) zero or the cell is masked out (`skip`, e.g.
/// insulators, where the exact field is zero by definition).
pub fn angle_error(a: &ScoreGrid, b: &ScoreGrid, level: usize, skip: &[bool]) -> Vec<f32> {
    a.level(level)
        .iter()
        .zip(b.level(level))
        .zip(skip)
        .map(|((u, v), &skip)| {
            let (nu, nv) = (u[0].hypot(u[1]), v[0].hypot(v[1]));
            if skip || nu < 1e-12 || nv < 1e-12 {
                return f32::NAN;
            }
            // atan2 of the cross and dot products: exact near 0 and 180 degrees, unlike acos.
            (u[0] * v[1] - u[1] * v[0]).abs().atan2(u[0] * v[0] + u[1] * v[1]).to_degrees()
        })
        .collect()
}

/// Summary of an angle-error map: the cells compared, their mean and median (degrees) and the
/// share within 30 degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct AngleSummary {
    pub cells: usize,
    pub mean: f32,
    pub median: f32,
    pub within_30: f32,
}

/// [`AngleSummary`] of the finite entries (all zero when there are none).
pub fn summarise_angles(err: &[f32]) -> AngleSummary {
    let mut v: Vec<f32> = err.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return AngleSummary { cells: 0, mean: 0.0, median: 0.0, within_30: 0.0 };
    }
    v.sort_by(f32::total_cmp);
    let n = v.len();
    AngleSummary {
        cells: n,
        mean: v.iter().sum::<f32>() / n as f32,
        median: v[n / 2],
        within_30: v.iter().filter(|&&x| x <= 30.0).count() as f32 / n as f32,
    }
}

/// One point of a run's history: after `iterations` iterations, how many particles are in
/// each state and at each goal.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct HistoryPoint {
    pub iterations: usize,
    pub reached: usize,
    pub moving: usize,
    pub collided: usize,
    pub stranded: usize,
    /// Particles at each goal.
    pub per_goal: Vec<usize>,
}
