//! The insulator heat-kernel solver (`docs/method.md` §3): ten levels of heat released at the goals,
//! conducted with K = 1 in free cells and K = 0 in insulators, smoothed by a 3 x 3 Gaussian.
//!
//! The revised explicit scheme with dt = 1/4 is `u <- A u` with `A = I - L/4`, L the graph
//! Laplacian of the free cells (using V, the number of free neighbours, makes insulators
//! reflecting, so heat is conserved). Level i is `A^(2 n_i^2) u0`. Instead of 14 450 explicit
//! sweeps, [`solve`] expands the matrix power in Chebyshev polynomials of A (spectrum in
//! [-1, 1]; [`chebyshev`]), and one three-term recurrence serves all ten levels: about 680
//! sweeps in all ([`recurrence`], on the blocked SIMD sweeps of [`stencil`], in bands on several
//! cores for large maps). On large maps the widest levels continue on a grid of 2 x 2 blocks
//! ([`coarse`]). [`reference`] is the plain explicit loop for tests and benchmarks, and
//! The benchmarks' maps are built by `evaluation::bench_maps`.
//!
//! The heat is all this module makes: its score is [`crate::method::score`]'s, and the fields a run plans
//! on are assembled in [`crate::learned::fields`].

use crate::method::map::{Grid, Map, Scene};

mod chebyshev;
mod coarse;
mod isa;
mod recurrence;
pub mod reference;
mod smooth;
mod stencil;

pub use chebyshev::{power_coefficients, power_coefficients_tol, CHEB_TOL, CHEB_TOL_WIDE};
pub use coarse::{COARSE_MIN_SIDE, COARSE_SIGMA_PX};
pub(crate) use isa::Isa;
pub use isa::Simd;
pub use recurrence::{workers, THREADED_CELLS};
pub use smooth::smooth3;

use chebyshev::{coefficients_f32, level_coefficients, level_tol};
use recurrence::recurrence;
use stencil::Plan;

/// The heat of all ten levels, before and after the 3 x 3 smoothing.
#[derive(Clone, Debug)]
pub struct HeatLevels {
    raw: Vec<Vec<f32>>,
    smoothed: Vec<Vec<f32>>,
}

impl HeatLevels {
    /// Build from the raw (unsmoothed) levels of a map of this grid; smooths each.
    pub fn from_raw(grid: Grid, raw: Vec<Vec<f32>>) -> HeatLevels {
        let smoothed = smooth::smooth_levels(grid, &raw);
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

/// How [`levels_with`] runs (the defaults are [`SolverOptions::default`]); the other settings
/// exist for the measurements of `heatplan bench --ablation` and the tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions {
    /// Relative tolerance of the Chebyshev coefficients ([`power_coefficients_tol`]) of the
    /// levels narrower than half the map.
    pub tol: f64,
    /// The same for the levels whose std is at least half the longer side.
    pub wide_tol: f64,
    /// Sweeps per pass over the rows (temporal blocking: a wavefront of `block` sweeps runs
    /// down the map, so the rows it touches stay in cache); 1 = one sweep per pass.
    pub block: usize,
    /// Add two even terms per accumulation (T_{k-2} and T_k, every fourth sweep) instead of one
    /// every second sweep.
    pub pair: bool,
    /// Skip the rows the heat cannot have reached yet (T_k u0 is zero beyond k rows of a goal).
    pub band: bool,
    /// Use the widest SIMD the CPU has (AVX-512 or AVX2 on x86_64, chosen at run time);
    /// false = the target's baseline (SSE2 on x86_64, simd128 on wasm when built with it).
    pub simd: Simd,
    /// Cells per chunk of the wavefront (0 = about 2048, or the whole of a small map).
    pub chunk: usize,
    /// Runs of at least this many insulator cells are not swept (0 = sweep every cell).
    pub gap: usize,
    /// Workers (bands of the map with overlapping halos, run as tasks on rayon's pool, so at
    /// most `RAYON_NUM_THREADS` at once; [`recurrence`]): n, or 0 (the
    /// default) = the machine's parallelism for maps of at least [`THREADED_CELLS`] cells, one
    /// below. Always 1 on wasm. Any grid works with any count, and gives the one-worker levels
    /// bit for bit; a map too small for n bands of at least two halos and 64 rows each gets fewer
    /// workers ([`workers`] says how many). On the quiet 2-core machine two workers took 256 x 256
    /// from 53.1 to 39.8 ms and 512 x 512 from 472 to 328 ms, and 128 x 128 from 6.2 to 7.1 ms
    /// (`heatplan bench`); with builds beside them they won one round of three (README, "Speed").
    pub threads: usize,
    /// On maps whose longer side has at least [`COARSE_MIN_SIDE`] cells, the levels with a
    /// free-space std of at least this many px are solved on a grid of 2 x 2 blocks
    /// ([`coarse`], `docs/method.md` §3.2); 0 = every level on the map's own grid.
    pub coarse_px: usize,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            tol: CHEB_TOL,
            wide_tol: CHEB_TOL_WIDE,
            block: 16,
            pair: true,
            band: true,
            simd: Simd::Best,
            chunk: 0,
            gap: 16,
            threads: 0,
            coarse_px: COARSE_SIGMA_PX,
        }
    }
}

/// All ten raw levels of the revised explicit scheme from the source `u0`, by the Chebyshev
/// expansion of `A^(2 n_i^2)` (n_i scaled with the map, [`crate::params::Scale`]).
pub fn levels_chebyshev(map: &Map, u0: &[f32]) -> Vec<Vec<f32>> {
    levels_with(map, u0, &SolverOptions::default())
}

/// [`levels_chebyshev`] with the given options.
pub fn levels_with(map: &Map, u0: &[f32], opts: &SolverOptions) -> Vec<Vec<f32>> {
    let plan = Plan::new(map, opts.gap);
    let coeffs = level_coefficients(map, opts);
    let Some(coarse) = coarse::Coarse::new(map, u0, opts) else {
        return recurrence(&plan, u0, &coeffs, opts);
    };
    // The narrow levels on the map's grid, the wide ones on the coarse grid from the last
    // narrow level's heat.
    let mut levels = recurrence(&plan, u0, &coeffs[..coarse.first_level], opts);
    let wide = coarse.levels(map, &plan, &levels[coarse.first_level - 1], opts);
    levels.extend(wide);
    levels
}

/// [`solve`] with the given solver options.
pub fn solve_with(map: &Map, goals: &[[f32; 2]], opts: &SolverOptions) -> HeatLevels {
    HeatLevels::from_raw(map.grid(), levels_with(map, &source(map, goals), opts))
}

/// Heat of all ten levels for a map and its goals (raw and smoothed).
pub fn solve(map: &Map, goals: &[[f32; 2]]) -> HeatLevels {
    HeatLevels::from_raw(map.grid(), levels_chebyshev(map, &source(map, goals)))
}

/// Sweeps of the solve of `scene` with `opts`: (on the map's own grid, on the coarse grid of the
/// wide levels; 0 where the map has none).
pub fn sweep_counts(scene: &Scene, opts: &SolverOptions) -> (usize, usize) {
    let map = &scene.map;
    let count = |c: &[Vec<f32>]| c.iter().map(|c| 2 * (c.len() - 1)).max().unwrap_or(0);
    let coeffs = level_coefficients(map, opts);
    match coarse::Coarse::new(map, &source(map, &scene.goals), opts) {
        None => (count(&coeffs), 0),
        Some(c) => (count(&coeffs[..c.first_level]), count(&c.coefficients(map, opts))),
    }
}
