//! The plain scalar explicit loop, literally the revised scheme of the paper's appendix, in
//! f64: `u[n+1] = u[n] + K/4 (sum of valid neighbours - V u)`, run step by step and sampled at
//! each level: the ground truth of the tests and the benchmark's baseline.

use super::{source, HeatLevels};
use crate::method::map::Map;
use crate::params::LEVELS;

/// Raw levels by the plain loop.
pub fn levels(map: &Map, u0: &[f32]) -> Vec<Vec<f32>> {
    let scale = map.scale();
    let mut u: Vec<f64> = u0.iter().map(|&v| v as f64).collect();
    let mut next = u.clone();
    let mut out = Vec::with_capacity(LEVELS);
    let mut done = 0;
    for i in 0..LEVELS {
        while done < scale.level_steps(i) {
            step(map, &u, &mut next);
            std::mem::swap(&mut u, &mut next);
            done += 1;
        }
        out.push(u.iter().map(|&v| v as f32).collect());
    }
    out
}

/// One explicit step of the whole map from `u` into `next`.
fn step(map: &Map, u: &[f64], next: &mut [f64]) {
    let (ins, grid) = (map.insulators(), map.grid());
    let (w, h) = (grid.width as i64, grid.height as i64);
    for y in 0..grid.height {
        for x in 0..grid.width {
            let c = grid.idx(x, y);
            if ins[c] {
                next[c] = 0.0;
                continue;
            }
            let (mut sum, mut v) = (0.0, 0.0);
            for (nx, ny) in [(x as i64 - 1, y as i64), (x as i64 + 1, y as i64), (x as i64, y as i64 - 1), (x as i64, y as i64 + 1)] {
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let n = grid.idx(nx as usize, ny as usize);
                if !ins[n] {
                    sum += u[n];
                    v += 1.0;
                }
            }
            next[c] = u[c] + 0.25 * (sum - v * u[c]);
        }
    }
}

/// Heat of all ten levels by the plain loop (raw and smoothed).
pub fn solve(map: &Map, goals: &[[f32; 2]]) -> HeatLevels {
    HeatLevels::from_raw(map.grid(), levels(map, &source(map, goals)))
}
