//! The forward process of the paper's Fig. 1: particles released at the goals take the random
//! walk whose expectation is the revised explicit scheme, so their histogram after `2 n_i^2`
//! steps estimates the heat of level i (before smoothing). Used by the page to show heat
//! spreading around the insulators, and tested against the solver.

use crate::method::map::{Grid, Map};
use crate::params::{Scale, LEVELS};

/// The forward process (the paper's Fig. 1): particles released at the goals take the random
/// walk of the revised explicit scheme, `u <- u + 1/4 (sum of free neighbours - V u)`: each
/// step a particle picks one of its four neighbours with probability 1/4 and moves there unless
/// it is an insulator (then it stays). Their histogram after `2 n_i^2` steps is the heat of
/// level i (before smoothing).
#[derive(Clone, Debug)]
pub struct Forward {
    cell: Vec<u32>,
    /// The goal each particle was released at.
    source: Vec<i8>,
    jitter: Vec<[f32; 2]>,
    insulator: Vec<bool>,
    grid: Grid,
    steps: usize,
    rng: u64,
}

impl Forward {
    /// `insulated = false` walks through obstacles (the plain Gaussian kernel's picture); the
    /// image border still reflects.
    pub fn new(map: &Map, goals: &[[f32; 2]], n: usize, seed: u64, insulated: bool) -> Result<Forward, String> {
        let grid = map.grid();
        let insulator: Vec<bool> = if insulated {
            map.insulators().to_vec()
        } else {
            // Only a one-cell border, so that a walk never leaves the map.
            (0..grid.cells())
                .map(|c| {
                    let (x, y) = grid.xy(c);
                    x == 0 || y == 0 || x == grid.width - 1 || y == grid.height - 1
                })
                .collect()
        };
        let sources: Vec<(u32, i8)> = goals
            .iter()
            .enumerate()
            .filter_map(|(k, &g)| grid.cell_of(g).map(|(x, y)| (grid.idx(x, y), k)))
            .filter(|&(c, _)| !insulator[c])
            .map(|(c, k)| (c as u32, k as i8))
            .collect();
        if sources.is_empty() {
            return Err("forward: no goal releases heat (every goal lies in an insulator)".into());
        }
        if n == 0 {
            return Err("particles: must be at least 1".into());
        }
        let mut f = Forward {
            cell: (0..n).map(|k| sources[k % sources.len()].0).collect(),
            source: (0..n).map(|k| sources[k % sources.len()].1).collect(),
            jitter: Vec::with_capacity(n),
            insulator,
            grid,
            steps: 0,
            rng: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
        };
        for _ in 0..n {
            let a = f.next() as f32 / u32::MAX as f32;
            let b = f.next() as f32 / u32::MAX as f32;
            f.jitter.push([0.15 + 0.7 * a, 0.15 + 0.7 * b]);
        }
        Ok(f)
    }

    #[inline]
    fn next(&mut self) -> u32 {
        // xorshift64*
        self.rng ^= self.rng >> 12;
        self.rng ^= self.rng << 25;
        self.rng ^= self.rng >> 27;
        (self.rng.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 32) as u32
    }

    /// Advance every particle by `steps` explicit steps.
    pub fn advance(&mut self, steps: usize) {
        let w = self.grid.width as i32;
        let off: [i32; 4] = [-1, 1, -w, w];
        for _ in 0..steps {
            let mut bits = 0u32;
            for k in 0..self.cell.len() {
                if k % 16 == 0 {
                    bits = self.next();
                }
                let d = off[(bits & 3) as usize];
                bits >>= 2;
                // Insulators include the 2-cell frame, so a free cell never walks off the map.
                let to = (self.cell[k] as i32 + d) as usize;
                if !self.insulator[to] {
                    self.cell[k] = to as u32;
                }
            }
        }
        self.steps += steps;
    }

    /// Positions x0 y0 x1 y1 ... in px (cell plus a fixed jitter, for drawing).
    pub fn positions(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(2 * self.cell.len());
        for (c, j) in self.cell.iter().zip(&self.jitter) {
            let (x, y) = self.grid.xy(*c as usize);
            out.push(x as f32 + j[0]);
            out.push(y as f32 + j[1]);
        }
        out
    }
}

impl Forward {
    /// Explicit steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// The goal each particle was released at.
    pub fn sources(&self) -> &[i8] {
        &self.source
    }
    /// Histogram of the particles over the cells, normalised to sum 1 (the heat estimate).
    pub fn histogram(&self) -> Vec<f32> {
        let mut h = vec![0.0f32; self.grid.cells()];
        let w = 1.0 / self.cell.len() as f32;
        for &c in &self.cell {
            h[c as usize] += w;
        }
        h
    }
}

/// Where a forward walk stands after some explicit steps on a map of a given scale: what the
/// page shows beside the particles ([`clock`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Clock {
    /// Explicit steps walked.
    pub steps: usize,
    /// Heat time k = steps dt, dt = 1/4 (the revised explicit scheme's step).
    pub heat_time: f64,
    /// Free-space std of the walk, sqrt(2 k) px.
    pub sigma: f64,
    /// The widest level (1-based, 1..=[`LEVELS`]) whose explicit steps the walk has taken;
    /// 1 before the narrowest level's.
    pub level: usize,
}

/// The forward walk's clock after `steps` explicit steps on a map of `scale`.
pub fn clock(scale: Scale, steps: usize) -> Clock {
    let heat_time = steps as f64 / 4.0;
    let level = (0..LEVELS).filter(|&i| steps >= scale.level_steps(i)).count().max(1);
    Clock { steps, heat_time, sigma: (2.0 * heat_time).sqrt(), level }
}

/// The explicit steps after which the walk's free-space std is `fraction` (clamped to 0..=1)
/// of the widest level's: round(2 (fraction sigma_T)^2), so that a walk shown over equal
/// frames widens at an even pace.
pub fn steps_at(scale: Scale, fraction: f64) -> usize {
    let sigma = scale.sigma_px(LEVELS - 1) as f64 * fraction.clamp(0.0, 1.0);
    (2.0 * sigma * sigma).round() as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_reaches_each_level_at_its_steps() {
        let s = Scale::PAPER;
        assert_eq!(clock(s, 0).level, 1);
        for i in 0..LEVELS {
            let at = clock(s, s.level_steps(i));
            assert_eq!(at.level, i + 1);
            assert_eq!(at.heat_time as f32, s.heat_time(i));
            assert_eq!(at.sigma as f32, s.sigma_px(i));
        }
        assert_eq!(clock(s, s.level_steps(3) - 1).level, 3);
    }

    #[test]
    fn steps_at_ends_at_the_widest_level() {
        for s in [Scale::PAPER, Scale::of(512, 512), Scale::of(16, 40)] {
            assert_eq!(steps_at(s, 0.0), 0);
            assert_eq!(steps_at(s, 1.0), s.level_steps(LEVELS - 1));
            assert_eq!(steps_at(s, 2.0), s.level_steps(LEVELS - 1));
            assert_eq!(steps_at(s, 0.5), (s.level_steps(LEVELS - 1) as f64 / 4.0).round() as usize);
        }
    }
}
