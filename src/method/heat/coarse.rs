//! The wide levels of a large map on a grid twice as coarse (`docs/method.md` §3.2).
//!
//! A level whose free-space std is hundreds of px varies slowly, and the widest levels' sweeps
//! are most of a large map's solve (a level's sweeps grow with its std). So on maps whose longer
//! side has at least [`COARSE_MIN_SIDE`] cells the fine recurrence stops at the last level
//! narrower than [`SolverOptions::coarse_px`], and the wider levels go on from that level's heat
//! on a grid of 2 x 2 blocks: a quarter of the cells, and half the sweeps for the same time.
//!
//! The coarse scheme is the fine one summed over blocks (finite volumes), so it keeps the fine
//! map's topology and the conductance of its doors:
//!
//! - **Cells.** A block's free fine cells are one coarse cell of capacity m (1 to 4 fine cells).
//!   They are always 4-connected (a block is two cells wide), except two diagonal cells alone,
//!   which heat cannot pass between: such a block is left out, and its two cells read their heat
//!   from the blocks around.
//! - **Links.** Two neighbouring blocks are joined by g = 0, 1 or 2 fine links (the free fine
//!   pairs across their face), nothing else: no wall opens and no door widens.
//! - **Step.** Four fine steps move `g / 2 (u_n - u)` of density across a face, so a block's
//!   density changes by `1 / (2 m) sum_n g_n (u_n - u)`: on open ground (m = 4, g = 2) the
//!   fine explicit step on a grid of twice the spacing, `1/4 sum (u_n - u)`. Heat (`sum m u`) is
//!   conserved, and since `sum g <= 2 m` the spectrum is in [-1, 1], as the Chebyshev expansion
//!   needs. The recurrence runs on `v = sqrt(m) u`, for which the step is symmetric, so it fits
//!   the sweeps' five-point form with one weight per link ([`super::stencil::Links`]) and gets their
//!   SIMD, wavefront and paired terms.
//! - **Time.** The fine steps that remain of each wide level are a quarter as many coarse ones,
//!   from the block densities of the last fine level.
//! - **Back.** Each fine cell reads the block densities bilinearly from the block centres around
//!   it, of its own block and of the blocks linked to it (directly, or the diagonal one through
//!   either side), so that no heat is read across a wall; then [`POST_STEPS`] fine explicit
//!   steps (the last of the level's time) smooth the reading where the heat changes within a
//!   block, beside narrow doors.
//!
//! [`Coarse::new`] refuses (and the map is solved on the fine grid alone) where leaving out the
//! diagonal blocks would split or lose a component that holds heat.

use super::{coefficients_f32, level_tol, recurrence, Plan, SolverOptions};
use crate::method::map::{label_components, Grid, Map};
use crate::params::LEVELS;

/// The default of [`SolverOptions::coarse_px`]: levels with a free-space std of at least this
/// many px go to the coarse grid (on a 256-cell map levels 6-9, std 160-340 px).
pub const COARSE_SIGMA_PX: usize = 128;
/// ... on maps whose longer side has at least this many cells (on smaller maps no level is that
/// wide but the last of a 128-cell map, and their solve is fast already).
pub const COARSE_MIN_SIDE: usize = 192;

/// Fine explicit steps after the way back, of the time of each wide level: where the heat
/// changes within a block (beside a door of one or two cells, whose block has one density) the
/// bilinear reading is off by up to a third; 16 steps (a free-space std of 2.8 px) take it to
/// the fine scheme's shape there, at the cost of 16 plain sweeps per wide level.
pub const POST_STEPS: usize = 16;

/// The block grid of a map: its step, and how its cells meet the fine ones.
pub(super) struct Coarse {
    /// The first level solved on the coarse grid (at least 1: the fine grid solves the ones
    /// before).
    pub first_level: usize,
    /// The block grid: one block of padding on every side (left out), so that no active block
    /// lies on its edge, as the sweeps need.
    grid: Grid,
    fine: Grid,
    plan: Plan,
    /// The square root of each block's free fine cells in the scheme (0 for a block left out).
    root: Vec<f32>,
    /// Per fine cell: where it reads its heat ([`Blocks::taps_of`]).
    taps: Vec<Taps>,
}

/// What the way back needs to know of the block grid, while [`Coarse::new`] builds it.
struct Blocks<'a> {
    grid: Grid,
    fine: Grid,
    root: &'a [f32],
    /// Fine links from each block to its right and to its lower neighbour.
    gr: &'a [u8],
    gd: &'a [u8],
    /// Coarse component per block (0 = left out).
    comp: &'a [u32],
    /// Per fine cell: the coarse component its heat lives in (0 = none: an insulator, or a
    /// component without heat).
    link: &'a [u32],
}

/// How a fine cell reads its heat from the coarse cells: up to four (block, weight) pairs (unused
/// ones weigh 0).
type Taps = [(u32, f32); 4];

/// The block of fine cell (x, y) on the padded block grid.
fn block_of(x: usize, y: usize) -> (usize, usize) {
    (x / 2 + 1, y / 2 + 1)
}

impl Coarse {
    /// The block grid for `map` with the source `u0`, or None where the map is solved on the
    /// fine grid alone (a small map, no level that wide, or a topology the left-out blocks would
    /// change).
    pub fn new(map: &Map, u0: &[f32], opts: &SolverOptions) -> Option<Coarse> {
        let fine = map.grid();
        if opts.coarse_px == 0 || fine.width.max(fine.height) < COARSE_MIN_SIDE {
            return None;
        }
        let first_level = (1..LEVELS).find(|&i| map.scale().level_n(i) >= opts.coarse_px)?;
        let grid = Grid { width: fine.width.div_ceil(2) + 2, height: fine.height.div_ceil(2) + 2 };
        let ins = map.insulators();
        let free = |fx: usize, fy: usize| fx < fine.width && fy < fine.height && !ins[fine.idx(fx, fy)];
        let inner = |x: usize, y: usize| (1..grid.width - 1).contains(&x) && (1..grid.height - 1).contains(&y);
        // The fine cells of block (x, y) (padded coordinates).
        let cells = |x: usize, y: usize| {
            let (fx, fy) = (2 * (x - 1), 2 * (y - 1));
            [free(fx, fy), free(fx + 1, fy), free(fx, fy + 1), free(fx + 1, fy + 1)]
        };
        let count: Vec<u8> = (0..grid.cells())
            .map(|k| {
                let (x, y) = grid.xy(k);
                if !inner(x, y) {
                    return 0;
                }
                let [a, b, c, d] = cells(x, y);
                let diagonal = (a && d && !b && !c) || (b && c && !a && !d);
                if diagonal {
                    0
                } else {
                    [a, b, c, d].iter().filter(|&&f| f).count() as u8
                }
            })
            .collect();
        let active = |x: usize, y: usize| count[grid.idx(x, y)] > 0;
        // Fine links across the face between block (x, y) and its right / lower neighbour.
        let right = |x: usize, y: usize| -> u8 {
            if !active(x, y) || !active(x + 1, y) {
                return 0;
            }
            let (fx, fy) = (2 * (x - 1) + 1, 2 * (y - 1));
            (0..2).filter(|&dy| free(fx, fy + dy) && free(fx + 1, fy + dy)).count() as u8
        };
        let down = |x: usize, y: usize| -> u8 {
            if !active(x, y) || !active(x, y + 1) {
                return 0;
            }
            let (fx, fy) = (2 * (x - 1), 2 * (y - 1) + 1);
            (0..2).filter(|&dx| free(fx + dx, fy) && free(fx + dx, fy + 1)).count() as u8
        };
        let n = grid.cells();
        let (mut gr, mut gd) = (vec![0u8; n], vec![0u8; n]);
        for k in 0..n {
            let (x, y) = grid.xy(k);
            if inner(x, y) {
                gr[k] = right(x, y);
                gd[k] = down(x, y);
            }
        }
        let root: Vec<f32> = count.iter().map(|&m| f32::from(m).sqrt()).collect();
        // The step in the sweeps' form, 2 (A v): diagonal 2 - sum g / m, link g / sqrt(m m').
        let w = grid.width;
        let mut d = vec![-1.0f32; n];
        let (mut e, mut s) = (vec![0.0f32; n], vec![0.0f32; n]);
        for k in (0..n).filter(|&k| count[k] > 0) {
            let g = u32::from(gr[k]) + u32::from(gr[k - 1]) + u32::from(gd[k]) + u32::from(gd[k - w]);
            d[k] = 2.0 - g as f32 / f32::from(count[k]);
            if gr[k] > 0 {
                e[k] = f32::from(gr[k]) / (root[k] * root[k + 1]);
            }
            if gd[k] > 0 {
                s[k] = f32::from(gd[k]) / (root[k] * root[k + w]);
            }
        }
        // Components of the active blocks joined by links (active blocks never lie on the padded
        // grid's edge, so k +- 1 and k +- w exist).
        let linked = |k: usize| {
            [(k + 1, gr[k]), (k - 1, gr[k - 1]), (k + w, gd[k]), (k - w, gd[k - w])].into_iter().filter(|&(_, g)| g > 0).map(|(b, _)| b)
        };
        let (comp, _) = label_components(n, |k| count[k] > 0, linked);
        // Each fine component with heat must meet exactly one coarse component.
        let fine_comp = map.components();
        let mut holds = vec![false; map.n_components() as usize + 1];
        for (c, &v) in u0.iter().enumerate() {
            if v != 0.0 {
                holds[fine_comp[c] as usize] = true;
            }
        }
        let mut meets: Vec<u32> = vec![0; holds.len()];
        for (c, &f) in fine_comp.iter().enumerate() {
            let (x, y) = fine.xy(c);
            let (bx, by) = block_of(x, y);
            let k = comp[grid.idx(bx, by)];
            if f == 0 || !holds[f as usize] || k == 0 {
                continue;
            }
            match meets[f as usize] {
                0 => meets[f as usize] = k,
                m if m != k => return None,
                _ => {}
            }
        }
        if holds.iter().zip(&meets).any(|(&h, &m)| h && m == 0) {
            return None;
        }
        let link: Vec<u32> = fine_comp.iter().map(|&f| if holds[f as usize] { meets[f as usize] } else { 0 }).collect();
        let blocks = Blocks { grid, fine, root: &root, gr: &gr, gd: &gd, comp: &comp, link: &link };
        let taps = (0..fine.cells()).map(|c| blocks.taps_of(c)).collect();
        let plan = Plan::from_weights(grid, d, Some((e, s)), opts.gap);
        Some(Coarse { first_level, grid, fine, plan, root, taps })
    }

    /// The wide levels' raw heat on the fine grid, from the raw heat `last` of level
    /// `first_level - 1` (solved on the fine grid).
    /// (`fine` is the map's own plan, for the last [`POST_STEPS`].)
    pub fn levels(&self, map: &Map, fine: &Plan, last: &[f32], opts: &SolverOptions) -> Vec<Vec<f32>> {
        let v = self.pool(last);
        recurrence(&self.plan, &v, &self.coefficients(map, opts), opts).iter().map(|v| fine.steps(&self.upsample(v), POST_STEPS)).collect()
    }

    /// The wide levels' coefficients on the coarse grid: the fine steps that remain after level
    /// `first_level - 1`, as coarse steps.
    pub fn coefficients(&self, map: &Map, opts: &SolverOptions) -> Vec<Vec<f32>> {
        let scale = map.scale();
        let done = scale.level_steps(self.first_level - 1);
        (self.first_level..LEVELS)
            .map(|i| {
                coefficients_f32(coarse_steps(scale.level_steps(i).saturating_sub(done + POST_STEPS)), level_tol(map, i, opts), opts.pair)
            })
            .collect()
    }

    /// `v = sqrt(m) u` of the block densities u of fine heat: the sum over a block's free cells
    /// over sqrt(m) (0 for a block left out, whose two cells' heat, across a diagonal crack, is
    /// dropped).
    fn pool(&self, u: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0f32; self.grid.cells()];
        for (c, &v) in u.iter().enumerate() {
            let (x, y) = self.fine.xy(c);
            let (bx, by) = block_of(x, y);
            out[self.grid.idx(bx, by)] += v; // insulators hold no heat
        }
        for (o, &r) in out.iter_mut().zip(&self.root) {
            *o = if r > 0.0 { *o / r } else { 0.0 };
        }
        out
    }

    /// The fine heat of `v = sqrt(m) u`: each cell's [`Taps`].
    fn upsample(&self, v: &[f32]) -> Vec<f32> {
        self.taps.iter().map(|t| t.iter().map(|&(b, w)| w * v[b as usize]).sum()).collect()
    }

    /// The heat of the coarse cells, `sum m u`, of `v = sqrt(m) u` (for the tests of
    /// conservation).
    #[cfg(test)]
    fn total(&self, v: &[f32]) -> f64 {
        v.iter().zip(&self.root).map(|(&v, &r)| f64::from(v) * f64::from(r)).sum()
    }
}

impl Blocks<'_> {
    /// How fine cell `c` reads its heat from `v = sqrt(m) u` (see the module doc).
    fn taps_of(&self, c: usize) -> Taps {
        let mut taps: Taps = [(0, 0.0); 4];
        let k = self.link[c];
        if k == 0 {
            return taps;
        }
        let w = self.grid.width;
        let (x, y) = self.fine.xy(c);
        let (bx, by) = block_of(x, y);
        let own = self.grid.idx(bx, by);
        if self.root[own] > 0.0 {
            // A fine centre lies a quarter block from its block's centre, towards the side of
            // the block it is in (left, `west`, for even x; up, `north`, for even y): the other
            // blocks of its bilinear stencil lie that way, with the weights 3/4 x 1/4 etc.
            let (west, north) = (x % 2 == 0, y % 2 == 0);
            let h = if west { own - 1 } else { own + 1 };
            let v = if north { own - w } else { own + w };
            let diag = if north { h - w } else { h + w };
            let lh = if west { self.gr[own - 1] } else { self.gr[own] } > 0;
            let lv = if north { self.gd[own - w] } else { self.gd[own] } > 0;
            let lhd = if north { self.gd[h - w] } else { self.gd[h] } > 0;
            let lvd = if west { self.gr[v - 1] } else { self.gr[v] } > 0;
            let ld = (lh && lhd) || (lv && lvd);
            let all = [(true, own, 9.0 / 16.0), (lh, h, 3.0 / 16.0), (lv, v, 3.0 / 16.0), (ld, diag, 1.0 / 16.0)];
            let weight: f32 = all.iter().filter(|t| t.0).map(|t| t.2).sum();
            for (tap, &(linked, b, wt)) in taps.iter_mut().zip(&all) {
                if linked {
                    // The density u = v / sqrt(m).
                    *tap = (b as u32, wt / weight / self.root[b]);
                }
            }
            return taps;
        }
        // Its block left out (a diagonal crack): the nearest block of its component within two,
        // else none.
        let (cw, ch) = (self.grid.width as i64, self.grid.height as i64);
        let (px, py) = (bx as i64, by as i64);
        let near = (-2i64..=2).flat_map(|dy| (-2i64..=2).map(move |dx| (dx, dy)));
        let nearest = near
            .filter(|&(dx, dy)| (0..cw).contains(&(px + dx)) && (0..ch).contains(&(py + dy)))
            .map(|(dx, dy)| (dx * dx + dy * dy, ((py + dy) * cw + px + dx) as usize))
            .filter(|&(_, b)| self.comp[b] == k)
            .min_by_key(|&(d, _)| d);
        if let Some((_, b)) = nearest {
            taps[0] = (b as u32, 1.0 / self.root[b]);
        }
        taps
    }
}

/// Coarse steps for `fine_steps` fine ones: a quarter, rounded to the nearest even count (the
/// expansion is of even powers), at least 2.
fn coarse_steps(fine_steps: usize) -> usize {
    ((fine_steps as f64 / 8.0).round() as usize * 2).max(2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::heat::{levels_with, source};

    /// A 256 x 256 map for a point robot (radius 0): a wall at x = 128 with a door of one cell
    /// at y = 101 (odd, so that it opens into a block's lower half), a sealed room, and a
    /// diagonal crack (two obstacle cells touching at a corner, x = 90..92).
    fn map() -> Map {
        let g = Grid::new(256, 256).unwrap();
        let mut ob = vec![false; g.cells()];
        for y in 0..256 {
            if y != 101 {
                ob[g.idx(128, y)] = true;
            }
        }
        for y in 30..61 {
            for x in 30..61 {
                if x == 30 || x == 60 || y == 30 || y == 60 {
                    ob[g.idx(x, y)] = true;
                }
            }
        }
        ob[g.idx(90, 200)] = true;
        ob[g.idx(91, 201)] = true;
        Map::with_grid(g, ob, 0).unwrap()
    }

    fn opts() -> SolverOptions {
        SolverOptions { threads: 1, ..SolverOptions::default() }
    }

    #[test]
    fn the_coarse_step_conserves_heat() {
        let map = map();
        let c = Coarse::new(&map, &source(&map, &[[200.5, 100.5]]), &opts()).expect("a coarse grid");
        let mut v = vec![0.0f32; c.grid.cells()];
        v[c.grid.idx(100, 50)] = 2.0;
        v[c.grid.idx(40, 120)] = 1.0;
        let before = c.total(&v);
        let coeffs = vec![crate::method::heat::coefficients_f32(20_000, crate::method::heat::CHEB_TOL, true)];
        let after = c.total(&recurrence(&c.plan, &v, &coeffs, &opts())[0]);
        assert!((after - before).abs() < 1e-4 * before, "heat {before} -> {after}");
    }

    #[test]
    fn the_wide_levels_match_the_fine_solve_behind_a_door_and_none_enters_the_sealed_room() {
        let map = map();
        let g = map.grid();
        let u0 = source(&map, &[[200.5, 100.5]]);
        let coarse = levels_with(&map, &u0, &opts());
        let fine = levels_with(&map, &u0, &SolverOptions { coarse_px: 0, ..opts() });
        let first = Coarse::new(&map, &u0, &opts()).unwrap().first_level;
        assert_eq!(first, 6, "levels 6-9 (std 160-340 px) on the coarse grid");
        for i in first..LEVELS {
            let peak = fine[i].iter().cloned().fold(0.0f32, f32::max);
            let worst = coarse[i].iter().zip(&fine[i]).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
            assert!(worst < 0.05 * peak, "level {i}: off by {worst} of a peak {peak}");
            // Behind the door (x < 128) the mean heat within 3% of the fine solve's.
            let behind = |u: &[f32]| (0..g.cells()).filter(|&c| g.xy(c).0 < 128).map(|c| f64::from(u[c])).sum::<f64>();
            let (a, b) = (behind(&coarse[i]), behind(&fine[i]));
            assert!(b > 0.0 && (a - b).abs() < 0.03 * b, "level {i}: heat behind the door {a} against {b}");
            for y in 31..60 {
                for x in 31..60 {
                    assert_eq!(coarse[i][g.idx(x, y)], 0.0, "level {i}: heat in the sealed room at ({x}, {y})");
                }
            }
        }
        // The narrow levels are the fine solve's, bit for bit.
        assert!(coarse[..first] == fine[..first]);
    }

    #[test]
    fn small_maps_and_switched_off_coarse_grids_are_solved_on_the_fine_grid_alone() {
        let map = map();
        let u0 = source(&map, &[[200.5, 100.5]]);
        assert!(Coarse::new(&map, &u0, &SolverOptions { coarse_px: 0, ..opts() }).is_none());
        let small = Map::with_grid(Grid::new(128, 128).unwrap(), vec![false; 128 * 128], 1).unwrap();
        assert!(Coarse::new(&small, &source(&small, &[[64.5, 64.5]]), &opts()).is_none());
    }

    #[test]
    fn a_corridor_that_turns_through_a_diagonal_crack_is_solved_on_the_fine_grid() {
        // A one-cell corridor (radius 0) that turns at (100, 100), the free top-left cell of a
        // block whose other free cell (101, 101) only touches it at a corner: left out, the
        // block would cut the corridor's two arms apart on the coarse grid.
        let g = Grid::new(256, 256).unwrap();
        let mut ob = vec![true; g.cells()];
        for x in 60..=100 {
            ob[g.idx(x, 100)] = false;
        }
        for y in 60..=100 {
            ob[g.idx(100, y)] = false;
        }
        for x in 101..=140 {
            ob[g.idx(x, 101)] = false;
        }
        let map = Map::with_grid(g, ob, 0).unwrap();
        let u0 = source(&map, &[[70.5, 100.5]]);
        assert!(Coarse::new(&map, &u0, &opts()).is_none());
        assert!(levels_with(&map, &u0, &opts()) == levels_with(&map, &u0, &SolverOptions { coarse_px: 0, ..opts() }));
        // Heat in the other corridor only (it is a component of its own): the coarse grid.
        assert!(Coarse::new(&map, &source(&map, &[[120.5, 101.5]]), &opts()).is_some());
    }

    #[test]
    fn coarse_steps_are_a_quarter_and_even() {
        assert_eq!(coarse_steps(200_448), 50_112);
        assert_eq!(coarse_steps(10), 2);
        assert_eq!(coarse_steps(1), 2);
        assert!(coarse_steps(1_000_006).is_multiple_of(2));
    }
}
