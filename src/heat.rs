//! The insulator heat-kernel solver (`docs/method.md` §3): ten levels of heat released at the goals,
//! conducted with K = 1 in free cells and K = 0 in insulators, smoothed by a 3 x 3 Gaussian.
//!
//! The revised explicit scheme with dt = 1/4 is `u <- A u` with `A = I - L/4`, L the graph
//! Laplacian of the free cells (using V, the number of free neighbours, makes insulators
//! reflecting, so heat is conserved). Level i is `A^(2 n_i^2) u0`. Instead of 14 450 explicit
//! sweeps, [`solve`] expands the matrix power in Chebyshev polynomials of A (spectrum in
//! [-1, 1]): `x^n = 2^(1-n) sum_k binom(n, (n-k)/2) T_k(x)` exactly, and the binomial
//! coefficients fall off like a Gaussian of std sqrt(n), so about 5.6 sqrt(n) terms give the
//! power to 1e-9. One three-term recurrence serves all ten levels: about 680 sweeps in all.
//! [`reference`] keeps the plain explicit loop for tests and benchmarks.

use crate::map::{Grid, Map, Scene};
use crate::params::LEVELS;
use crate::score::{score_from_heat, ScoreGrid};

/// Chebyshev coefficients below this are dropped (relative to a unit source).
const CHEB_TOL: f64 = 1e-10;

/// The heat of all ten levels, before and after the 3 x 3 smoothing.
#[derive(Clone, Debug)]
pub struct HeatLevels {
    raw: Vec<Vec<f32>>,
    smoothed: Vec<Vec<f32>>,
}

impl HeatLevels {
    /// Build from the raw (unsmoothed) levels of a map of this grid; smooths each.
    pub fn from_raw(grid: Grid, raw: Vec<Vec<f32>>) -> HeatLevels {
        let smoothed = raw.iter().map(|u| smooth3(grid, u)).collect();
        HeatLevels { raw, smoothed }
    }
    /// Heat of level `i` straight from the scheme (zero in insulators).
    pub fn raw(&self, i: usize) -> &[f32] {
        &self.raw[i]
    }
    /// Heat of level `i` after the 3 x 3 Gaussian smoothing (what the score is taken of).
    pub fn smoothed(&self, i: usize) -> &[f32] {
        &self.smoothed[i]
    }
}

/// The unit source: heat 1/n_goals at each goal cell; a goal in an insulator releases none.
pub fn source(map: &Map, goals: &[[f32; 2]]) -> Vec<f32> {
    let grid = map.grid();
    let mut u0 = vec![0.0f32; grid.cells()];
    let w = 1.0 / goals.len().max(1) as f32;
    for &g in goals {
        if let Some((x, y)) = grid.cell_of(g) {
            if !map.insulators()[grid.idx(x, y)] {
                u0[grid.idx(x, y)] += w;
            }
        }
    }
    u0
}

/// Per-cell weights of one explicit step, branch-free: `(A u)_c = diag_c u_c + sum_d w_d,c u_{c+d}`.
/// Insulator cells and links to insulators carry weight 0.
struct Stencil {
    width: usize,
    diag: Vec<f32>,
    left: Vec<f32>,
    right: Vec<f32>,
    up: Vec<f32>,
    down: Vec<f32>,
}

impl Stencil {
    fn new(map: &Map) -> Stencil {
        let ins = map.insulators();
        let free = |c: usize| !ins[c];
        let grid = map.grid();
        let (w, n) = (grid.width, grid.cells());
        let mut s = Stencil { width: w, diag: vec![0.0; n], left: vec![0.0; n], right: vec![0.0; n], up: vec![0.0; n], down: vec![0.0; n] };
        // The frame guarantees that no free cell lies on the image edge.
        for y in 1..grid.height - 1 {
            for x in 1..w - 1 {
                let c = grid.idx(x, y);
                if !free(c) {
                    continue;
                }
                let links = [(c - 1, &mut s.left), (c + 1, &mut s.right), (c - w, &mut s.up), (c + w, &mut s.down)];
                let mut v = 0.0;
                for (n, w) in links {
                    if free(n) {
                        w[c] = 0.25;
                        v += 1.0;
                    }
                }
                s.diag[c] = 1.0 - 0.25 * v;
            }
        }
        s
    }

    /// `out = a * (A t) + b * prev` over the interior rows (the edge rows are insulators).
    #[inline(never)]
    fn apply(&self, t: &[f32], prev: &[f32], a: f32, b: f32, out: &mut [f32]) {
        let stride = self.width;
        let (lo, hi) = (stride, self.diag.len() - stride);
        let (d, l, r, u, w) = (&self.diag[lo..hi], &self.left[lo..hi], &self.right[lo..hi], &self.up[lo..hi], &self.down[lo..hi]);
        let tc = &t[lo..hi];
        let tl = &t[lo - 1..hi - 1];
        let tr = &t[lo + 1..hi + 1];
        let tu = &t[lo - stride..hi - stride];
        let td = &t[lo + stride..hi + stride];
        let p = &prev[lo..hi];
        let o = &mut out[lo..hi];
        for i in 0..o.len() {
            let at = d[i] * tc[i] + l[i] * tl[i] + r[i] * tr[i] + u[i] * tu[i] + w[i] * td[i];
            o[i] = a * at + b * p[i];
        }
    }
}

/// Chebyshev coefficients of x^n for even n: entry m is the coefficient of T_{2m}, truncated
/// where they fall below [`CHEB_TOL`].
pub fn power_coefficients(n: usize) -> Vec<f64> {
    assert!(n.is_multiple_of(2), "only even powers are used");
    let half = n / 2;
    // ln(binom(n, n/2) / 2^n)
    let mut ln_b = -(n as f64) * std::f64::consts::LN_2;
    for i in 1..=half {
        ln_b += ((half + i) as f64 / i as f64).ln();
    }
    let mut b = ln_b.exp();
    let mut coeffs = vec![b];
    // j = (n - k) / 2 runs down from n/2; binom(n, j-1) = binom(n, j) * j / (n - j + 1).
    let mut j = half;
    while j > 0 {
        b *= j as f64 / (n - j + 1) as f64;
        j -= 1;
        if 2.0 * b < CHEB_TOL {
            break;
        }
        coeffs.push(2.0 * b);
    }
    coeffs
}

/// All ten raw levels of the revised explicit scheme from the source `u0`, by the Chebyshev
/// expansion of `A^(2 n_i^2)` (n_i scaled with the map, [`crate::params::Scale`]).
pub fn levels_chebyshev(map: &Map, u0: &[f32]) -> Vec<Vec<f32>> {
    let st = Stencil::new(map);
    let scale = map.scale();
    let cells = map.grid().cells();
    let w = map.grid().width;
    let coeffs: Vec<Vec<f64>> = (0..LEVELS).map(|i| power_coefficients(scale.level_steps(i))).collect();
    let max_k = coeffs.iter().map(|c| 2 * (c.len() - 1)).max().unwrap_or(0);
    let mut out: Vec<Vec<f32>> = coeffs.iter().map(|c| u0.iter().map(|&v| c[0] as f32 * v).collect()).collect();
    let zeros = vec![0.0f32; cells];
    let mut prev = u0.to_vec(); // T_0 v
    let mut cur = vec![0.0f32; cells]; // T_1 v
    st.apply(&prev, &zeros, 1.0, 0.0, &mut cur);
    let mut next = vec![0.0f32; cells];
    for k in 2..=max_k {
        st.apply(&cur, &prev, 2.0, -1.0, &mut next);
        std::mem::swap(&mut prev, &mut cur);
        std::mem::swap(&mut cur, &mut next);
        // `cur` now holds T_k v.
        if k % 2 == 0 {
            let m = k / 2;
            for (level, c) in out.iter_mut().zip(&coeffs) {
                if let Some(&ck) = c.get(m) {
                    let ck = ck as f32;
                    for (o, &t) in level[w..cells - w].iter_mut().zip(&cur[w..cells - w]) {
                        *o += ck * t;
                    }
                }
            }
        }
    }
    out
}

/// Heat of all ten levels for a map and its goals (raw and smoothed).
pub fn solve(map: &Map, goals: &[[f32; 2]]) -> HeatLevels {
    HeatLevels::from_raw(map.grid(), levels_chebyshev(map, &source(map, goals)))
}

/// Score fields of the exact insulator heat kernel (`docs/method.md` §4), all ten levels.
pub fn score_fields(map: &Map, heat: &HeatLevels) -> ScoreGrid {
    ScoreGrid::from_levels(map.grid(), (0..LEVELS).map(|i| score_from_heat(map.grid(), heat.smoothed(i), map.insulators())).collect())
}

/// The exact heat-kernel field of a scene: solve, smooth, take the score.
pub fn exact_field(scene: &Scene) -> ScoreGrid {
    score_fields(&scene.map, &solve(&scene.map, &scene.goals))
}

/// The plain Gaussian field (no insulators): the analytic score of an equal-weight mixture of
/// isotropic Gaussians of std sigma_i at the goals, evaluated at cell centres. This is the
/// baseline kernel of the paper's "Gaussian diffusion".
pub fn gaussian_field(scene: &Scene) -> ScoreGrid {
    let g = scene.map.grid();
    let scale = g.scale();
    let mut grid = ScoreGrid::zeros(g);
    if scene.goals.is_empty() {
        return grid;
    }
    for i in 0..LEVELS {
        let s2 = scale.sigma_px(i) * scale.sigma_px(i);
        for (c, v) in grid.level_mut(i).iter_mut().enumerate() {
            let p = g.centre(c);
            // Log-sum-exp weights for stability far from every goal.
            let logw: Vec<f32> = scene.goals.iter().map(|g| -((g[0] - p[0]).powi(2) + (g[1] - p[1]).powi(2)) / (2.0 * s2)).collect();
            let m = logw.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
            let (mut num, mut den) = ([0.0f32; 2], 0.0f32);
            for (g, lw) in scene.goals.iter().zip(&logw) {
                let w = (lw - m).exp();
                num[0] += w * (g[0] - p[0]) / s2;
                num[1] += w * (g[1] - p[1]) / s2;
                den += w;
            }
            *v = [num[0] / den, num[1] / den];
        }
    }
    grid
}

/// The 3 x 3 Gaussian smoothing ([1 2 1] / 4 in x and in y, zero outside the image). It also
/// removes the checkerboard of the explicit walk.
pub fn smooth3(grid: Grid, u: &[f32]) -> Vec<f32> {
    let (w, h) = (grid.width, grid.height);
    let mut tmp = vec![0.0f32; grid.cells()];
    let mut out = vec![0.0f32; grid.cells()];
    for y in 0..h {
        for x in 0..w {
            let c = grid.idx(x, y);
            let l = if x > 0 { u[c - 1] } else { 0.0 };
            let r = if x + 1 < w { u[c + 1] } else { 0.0 };
            tmp[c] = 0.25 * l + 0.5 * u[c] + 0.25 * r;
        }
    }
    for y in 0..h {
        for x in 0..w {
            let c = grid.idx(x, y);
            let t = if y > 0 { tmp[c - w] } else { 0.0 };
            let b = if y + 1 < h { tmp[c + w] } else { 0.0 };
            out[c] = 0.25 * t + 0.5 * tmp[c] + 0.25 * b;
        }
    }
    out
}

/// The plain scalar explicit loop, literally the revised scheme of the paper's appendix, in
/// f64: `u[n+1] = u[n] + K/4 (sum of valid neighbours - V u)`, run step by step and sampled at
/// each level. Kept as the ground truth for tests and as the benchmark's baseline.
pub mod reference {
    use super::*;

    /// Raw levels by the plain loop.
    pub fn levels(map: &Map, u0: &[f32]) -> Vec<Vec<f32>> {
        let ins = map.insulators();
        let grid = map.grid();
        let scale = map.scale();
        let (w, h) = (grid.width as i64, grid.height as i64);
        let mut u: Vec<f64> = u0.iter().map(|&v| v as f64).collect();
        let mut next = u.clone();
        let mut out = Vec::with_capacity(LEVELS);
        let mut done = 0;
        for i in 0..LEVELS {
            while done < scale.level_steps(i) {
                for y in 0..grid.height {
                    for x in 0..grid.width {
                        let c = grid.idx(x, y);
                        if ins[c] {
                            next[c] = 0.0;
                            continue;
                        }
                        let mut sum = 0.0;
                        let mut v = 0.0;
                        for (nx, ny) in
                            [(x as i64 - 1, y as i64), (x as i64 + 1, y as i64), (x as i64, y as i64 - 1), (x as i64, y as i64 + 1)]
                        {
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
                std::mem::swap(&mut u, &mut next);
                done += 1;
            }
            out.push(u.iter().map(|&v| v as f32).collect());
        }
        out
    }

    /// Heat of all ten levels by the plain loop (raw and smoothed).
    pub fn solve(map: &Map, goals: &[[f32; 2]]) -> HeatLevels {
        HeatLevels::from_raw(map.grid(), levels(map, &source(map, goals)))
    }

    /// Exact field by the plain loop.
    pub fn exact_field(scene: &Scene) -> ScoreGrid {
        score_fields(&scene.map, &solve(&scene.map, &scene.goals))
    }
}
