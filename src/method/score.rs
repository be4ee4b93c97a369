//! Score fields: grad log u per level, stored on the map's grid and looked up bilinearly.
//!
//! Every field source (exact heat kernel, learned U-net, Gaussian baseline) produces a
//! [`ScoreGrid`]; the sampler only sees the [`ScoreField`] trait. Scores are kept in
//! "per pixel" units (d log u / d px); the sampler converts to normalised units (x 32) and the
//! training target is the sigma-scaled field (x sigma_i, `docs/method.md` §4).

use crate::method::heat::{HeatLevels, Isa, Simd};
use crate::method::map::{Grid, Map};
use crate::params::{LEVELS, LOG_FLOOR};

/// "The score at (level, position)": grad log p in per-pixel units at a pixel position.
pub trait ScoreField {
    fn score(&self, level: usize, p: [f32; 2]) -> [f32; 2];
}

/// Ten score fields (one per level), each `width x height x 2`, row-major, per-pixel units.
#[derive(Clone, Debug, PartialEq)]
pub struct ScoreGrid {
    grid: Grid,
    data: Vec<[f32; 2]>,
}

impl ScoreGrid {
    /// All-zero fields on `grid`.
    pub fn zeros(grid: Grid) -> ScoreGrid {
        ScoreGrid { grid, data: vec![[0.0; 2]; LEVELS * grid.cells()] }
    }

    /// From per-level fields (LEVELS vectors of `grid.cells()`).
    pub fn from_levels(grid: Grid, levels: Vec<Vec<[f32; 2]>>) -> ScoreGrid {
        assert_eq!(levels.len(), LEVELS);
        let mut data = Vec::with_capacity(LEVELS * grid.cells());
        for l in levels {
            assert_eq!(l.len(), grid.cells());
            data.extend(l);
        }
        ScoreGrid { grid, data }
    }

    /// The grid the fields live on.
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// The field of level `i` (0-based), row-major.
    pub fn level(&self, i: usize) -> &[[f32; 2]] {
        let n = self.grid.cells();
        &self.data[i * n..(i + 1) * n]
    }

    /// Mutable field of level `i`.
    pub fn level_mut(&mut self, i: usize) -> &mut [[f32; 2]] {
        let n = self.grid.cells();
        &mut self.data[i * n..(i + 1) * n]
    }

    /// The sigma-scaled target of `docs/method.md` §4 as planar channels: `2 * LEVELS` planes of
    /// the grid, channel 2i = sigma_i * d/dx, 2i + 1 = sigma_i * d/dy (pixel units, sigma of
    /// the grid's [`crate::params::Scale`]).
    pub fn to_sigma_scaled(&self) -> Vec<f32> {
        let n = self.grid.cells();
        let scale = self.grid.scale();
        let mut out = vec![0.0; 2 * LEVELS * n];
        for i in 0..LEVELS {
            let s = scale.sigma_px(i);
            for (c, v) in self.level(i).iter().enumerate() {
                out[(2 * i) * n + c] = s * v[0];
                out[(2 * i + 1) * n + c] = s * v[1];
            }
        }
        out
    }

    /// Inverse of [`ScoreGrid::to_sigma_scaled`].
    pub fn from_sigma_scaled(grid: Grid, planes: &[f32]) -> ScoreGrid {
        let n = grid.cells();
        assert_eq!(planes.len(), 2 * LEVELS * n);
        let scale = grid.scale();
        let mut g = ScoreGrid::zeros(grid);
        for i in 0..LEVELS {
            let s = scale.sigma_px(i);
            for (c, v) in g.level_mut(i).iter_mut().enumerate() {
                *v = [planes[(2 * i) * n + c] / s, planes[(2 * i + 1) * n + c] / s];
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
    let (ins, obs) = (map.insulators(), map.blocked());
    let grid = map.grid();
    let (w, h) = (grid.width as i64, grid.height as i64);
    (0..grid.cells())
        .map(|c| {
            if !ins[c] || obs[c] {
                return None;
            }
            let (x, y) = (grid.xy(c).0 as i64, grid.xy(c).1 as i64);
            let mut v = [0.0f32; 2];
            for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let n = grid.idx(nx as usize, ny as usize);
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
        bilinear(self.grid, self.level(level), p)
    }
}

/// Bilinear lookup of a row-major vector field on `grid` at pixel position `p`.
pub fn bilinear(grid: Grid, field: &[[f32; 2]], p: [f32; 2]) -> [f32; 2] {
    let (w, h) = (grid.width, grid.height);
    let fx = (p[0] - 0.5).clamp(0.0, (w - 1) as f32);
    let fy = (p[1] - 0.5).clamp(0.0, (h - 1) as f32);
    let (x0, y0) = (fx.floor() as usize, fy.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
    let f = |x: usize, y: usize| field[y * w + x];
    let (a, b, c, d) = (f(x0, y0), f(x1, y0), f(x0, y1), f(x1, y1));
    let mut out = [0.0; 2];
    for k in 0..2 {
        let top = a[k] + tx * (b[k] - a[k]);
        let bottom = c[k] + tx * (d[k] - c[k]);
        out[k] = top + ty * (bottom - top);
    }
    out
}

/// log of `u` normalised to a probability, floored at [`LOG_FLOOR`] (all at the floor when `u`
/// holds no heat): what both scores differentiate.
fn log_probability(u: &[f32]) -> Vec<f32> {
    let total: f32 = u.iter().sum();
    let inv = if total > 0.0 { 1.0 / total } else { 0.0 };
    u.iter().map(|&v| (v * inv).max(LOG_FLOOR).ln()).collect()
}

/// Score of one heat level (`docs/method.md` §4): normalise `u` to a probability, clamp at 1e-9,
/// take the log and differentiate with central differences; zero inside insulators.
pub fn score_from_heat(grid: Grid, u: &[f32], insulator: &[bool]) -> Vec<[f32; 2]> {
    let logu = log_probability(u);
    let w = grid.width;
    let mut out = vec![[0.0; 2]; grid.cells()];
    for y in 1..grid.height - 1 {
        for x in 1..w - 1 {
            let c = grid.idx(x, y);
            if insulator[c] {
                continue;
            }
            out[c] = [0.5 * (logu[c + 1] - logu[c - 1]), 0.5 * (logu[c + w] - logu[c - w])];
        }
    }
    out
}

/// Score fields of the exact insulator heat kernel (`docs/method.md` §4), all ten levels.
pub fn score_fields(map: &Map, heat: &HeatLevels) -> ScoreGrid {
    let grid = map.grid();
    let mut out = ScoreGrid::zeros(grid);
    let args = (grid, heat, map.insulators(), &mut out);
    match Isa::detect(Simd::Best) {
        // SAFETY: `detect` saw the features these functions are compiled for.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { score_avx512(args) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { score_avx2(args) },
        Isa::Baseline => score_all(args),
    }
    out
}

type ScoreArgs<'a> = (Grid, &'a HeatLevels, &'a [bool], &'a mut ScoreGrid);

#[inline(always)]
fn score_all((grid, heat, insulators, out): ScoreArgs) {
    let mut logu = vec![0.0f32; grid.cells()];
    for i in 0..LEVELS {
        score_of_level(grid, heat.smoothed(i), insulators, &mut logu, out.level_mut(i));
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
fn score_avx512(args: ScoreArgs) {
    score_all(args)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn score_avx2(args: ScoreArgs) {
    score_all(args)
}

/// ln x for positive normal f32 (Cephes' logf: the exponent, and a degree-9 polynomial of the
/// mantissa in [sqrt(1/2), sqrt(2)); within 2 ulp of `f32::ln`). Branch-free, so a loop of it
/// vectorises, unlike the library call.
#[inline(always)]
fn ln_fast(x: f32) -> f32 {
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 126;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f00_0000); // in [0.5, 1)
    let small = m < std::f32::consts::FRAC_1_SQRT_2;
    e -= small as i32;
    m = if small { m + m - 1.0 } else { m - 1.0 };
    let z = m * m;
    let mut y = 7.037_683_6e-2f32;
    for c in
        [-1.151_461e-1f32, 1.167_699_9e-1, -1.242_014_1e-1, 1.424_932_3e-1, -1.666_805_8e-1, 2.000_071_4e-1, -2.499_999_4e-1, 3.333_333e-1]
    {
        y = y * m + c;
    }
    let ef = e as f32;
    y = y * m * z + ef * -2.121_944_4e-4 - 0.5 * z;
    m + y + ef * 0.693_359_4
}

/// Score of one smoothed level into `out`, as [`score_from_heat`] (normalise,
/// floor at 1e-9, log, central differences, zero in insulators) with a vectorising logarithm;
/// `logu` is scratch space of the grid's size.
#[inline(always)]
fn score_of_level(grid: Grid, u: &[f32], insulator: &[bool], logu: &mut [f32], out: &mut [[f32; 2]]) {
    let n = grid.cells();
    let w = grid.width;
    let total: f32 = u.iter().sum();
    let inv = if total > 0.0 { 1.0 / total } else { 0.0 };
    for (l, &v) in logu.iter_mut().zip(u) {
        *l = ln_fast((v * inv).max(LOG_FLOOR));
    }
    // The first and last column of each row are insulators (the frame): the flat loop's
    // neighbours that wrap around are never used.
    let (l, r, t, b, ins) = (&logu[w - 1..n - w - 1], &logu[w + 1..n - w + 1], &logu[..n - 2 * w], &logu[2 * w..], &insulator[w..n - w]);
    for (i, o) in out[w..n - w].iter_mut().enumerate() {
        *o = if ins[i] { [0.0, 0.0] } else { [0.5 * (r[i] - l[i]), 0.5 * (b[i] - t[i])] };
    }
}

/// The Neumann score of one level (`docs/method.md` §4b), an alternative discretisation of
/// grad log u for narrow passages: the raw heat `u` smoothed by [`free_blur`] and differentiated
/// by [`neumann_differences`]. Zero inside insulators.
///
/// The paper's form ([`score_from_heat`]) blurs the zeros of the insulators into the heat beside
/// them and differences across them, so log u falls at walls and the score repels particles
/// from them. In a corridor two free cells wide that repulsion is about twenty times the score
/// along the corridor, and where a side passage opens the wall is missing, so log u has a
/// spurious maximum at the mouth of every dead end. This form has neither. The
/// `exact-neumann` field takes it on the levels from [`crate::params::FREE_BLUR_FROM_LEVEL`] up
/// ([`crate::learned::fields::neumann_field_of`]).
pub fn neumann_score_from_heat(grid: Grid, u: &[f32], insulator: &[bool]) -> Vec<[f32; 2]> {
    neumann_differences(grid, &free_blur(grid, u, insulator), insulator)
}

/// The 3 x 3 smoothing of [`crate::method::heat::smooth3`] over free cells only, its weights
/// renormalised, so that a wall does not pull the heat down beside it; zero in insulators.
/// `u` must be zero in insulators (the solver's raw heat is).
pub fn free_blur(grid: Grid, u: &[f32], insulator: &[bool]) -> Vec<f32> {
    renormalised(&crate::method::heat::smooth3(grid, u), &free_weight(grid, insulator), insulator)
}

/// The share of the 3 x 3 smoothing's weight that falls on free cells, per cell:
/// [`crate::method::heat::smooth3`] of the free cells' indicator.
pub fn free_weight(grid: Grid, insulator: &[bool]) -> Vec<f32> {
    let free: Vec<f32> = insulator.iter().map(|&i| if i { 0.0 } else { 1.0 }).collect();
    crate::method::heat::smooth3(grid, &free)
}

/// [`free_blur`] from the paper's smoothing of the same heat: since the heat is zero in
/// insulators, the paper's blur is the sum over free cells, and dividing by [`free_weight`]
/// renormalises it (zero in insulators).
pub fn renormalised(smoothed: &[f32], free_weight: &[f32], insulator: &[bool]) -> Vec<f32> {
    smoothed.iter().zip(free_weight).zip(insulator).map(|((&u, &w), &i)| if i { 0.0 } else { u / w }).collect()
}

/// grad log of smoothed heat with the zero normal gradient of an insulating wall: normalise,
/// floor and log as [`score_from_heat`], then central differences where both neighbours are
/// free, one-sided differences where one is an insulator, and zero where both are. Zero inside
/// insulators.
pub fn neumann_differences(grid: Grid, smoothed: &[f32], insulator: &[bool]) -> Vec<[f32; 2]> {
    let logu = log_probability(smoothed);
    let diff = |c: usize, before: usize, after: usize| match (insulator[before], insulator[after]) {
        (false, false) => 0.5 * (logu[after] - logu[before]),
        (true, false) => logu[after] - logu[c],
        (false, true) => logu[c] - logu[before],
        (true, true) => 0.0,
    };
    let w = grid.width;
    let mut out = vec![[0.0; 2]; grid.cells()];
    for y in 1..grid.height - 1 {
        for x in 1..w - 1 {
            let c = grid.idx(x, y);
            if !insulator[c] {
                out[c] = [diff(c, c - 1, c + 1), diff(c, c - w, c + w)];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 32 x 32 grid with its 2-cell frame and, if `corridor`, walls leaving the rows 14 and 15
    /// free between x = 2 and 29: a corridor two free cells wide (everything else insulates).
    fn insulators(grid: Grid, corridor: bool) -> Vec<bool> {
        (0..grid.cells())
            .map(|c| {
                let (x, y) = grid.xy(c);
                let frame = x < 2 || y < 2 || x >= grid.width - 2 || y >= grid.height - 2;
                frame || (corridor && !(14..16).contains(&y))
            })
            .collect()
    }

    /// Heat falling along x only: exp(-x / 8) in free cells, zero in insulators.
    fn heat_along_x(grid: Grid, ins: &[bool]) -> Vec<f32> {
        (0..grid.cells()).map(|c| if ins[c] { 0.0 } else { (-(grid.xy(c).0 as f32) / 8.0).exp() }).collect()
    }

    #[test]
    fn the_free_blur_is_the_3x3_blur_renormalised_over_free_cells() {
        // Its definition, cell by cell, on a map with walls, a corridor and a one-cell door.
        let grid = Grid::new(24, 20).unwrap();
        let ins: Vec<bool> = (0..grid.cells())
            .map(|c| {
                let (x, y) = grid.xy(c);
                x < 2 || y < 2 || x >= 22 || y >= 18 || (x == 9 && y != 7) || (y == 12 && x > 14)
            })
            .collect();
        let u: Vec<f32> = (0..grid.cells()).map(|c| if ins[c] { 0.0 } else { 1.0 + ((c * 7919) % 13) as f32 }).collect();
        let got = free_blur(grid, &u, &ins);
        let tap = [1.0f32, 2.0, 1.0];
        for c in 0..grid.cells() {
            let (x, y) = grid.xy(c);
            if ins[c] {
                assert_eq!(got[c], 0.0);
                continue;
            }
            let (mut heat, mut weight) = (0.0f32, 0.0f32);
            for (j, ny) in (y - 1..=y + 1).enumerate() {
                for (i, nx) in (x - 1..=x + 1).enumerate() {
                    if !ins[grid.idx(nx, ny)] {
                        heat += tap[i] * tap[j] * u[grid.idx(nx, ny)];
                        weight += tap[i] * tap[j];
                    }
                }
            }
            assert!((got[c] - heat / weight).abs() <= 1e-5 * got[c], "({x}, {y}): {} against {}", got[c], heat / weight);
        }
    }

    #[test]
    fn away_from_insulators_the_neumann_score_is_the_papers() {
        let grid = Grid::new(32, 32).unwrap();
        let ins = insulators(grid, false);
        let u = heat_along_x(grid, &ins);
        let smoothed = crate::method::heat::smooth3(grid, &u);
        let (paper, neumann) = (score_from_heat(grid, &smoothed, &ins), neumann_score_from_heat(grid, &u, &ins));
        for c in 0..grid.cells() {
            let (x, y) = grid.xy(c);
            if (5..27).contains(&x) && (5..27).contains(&y) {
                for k in 0..2 {
                    assert!((paper[c][k] - neumann[c][k]).abs() < 1e-4, "cell ({x}, {y}): {:?} against {:?}", paper[c], neumann[c]);
                }
            }
        }
    }

    #[test]
    fn in_a_corridor_two_cells_wide_the_neumann_score_points_along_it() {
        let grid = Grid::new(32, 32).unwrap();
        let ins = insulators(grid, true);
        let u = heat_along_x(grid, &ins);
        let neumann = neumann_score_from_heat(grid, &u, &ins);
        let paper = score_from_heat(grid, &crate::method::heat::smooth3(grid, &u), &ins);
        for x in 4..27 {
            for y in [14, 15] {
                let c = grid.idx(x, y);
                // d log u / dx = -1/8 exactly (the blur of an exponential is a multiple of it);
                // nothing across, where the walls insulate.
                assert!((neumann[c][0] + 0.125).abs() < 1e-4 && neumann[c][1].abs() < 1e-5, "({x}, {y}): {:?}", neumann[c]);
                // The paper's form: the walls' zeros blurred in make the score across the
                // corridor several times the score along it.
                assert!(paper[c][1].abs() > 4.0 * paper[c][0].abs(), "({x}, {y}): {:?}", paper[c]);
            }
        }
        assert!(ins.iter().zip(&neumann).all(|(&i, s)| !i || *s == [0.0, 0.0]), "a score inside an insulator");
    }

    #[test]
    fn at_a_dead_end_one_cell_wide_both_sides_insulate() {
        // A free cell whose neighbours along y are both insulators has no y score at all.
        let grid = Grid::new(16, 16).unwrap();
        let mut ins = vec![true; grid.cells()];
        for x in 2..14 {
            ins[grid.idx(x, 8)] = false;
        }
        let u: Vec<f32> = (0..grid.cells()).map(|c| if ins[c] { 0.0 } else { 1.0 + grid.xy(c).0 as f32 }).collect();
        let s = neumann_score_from_heat(grid, &u, &ins);
        for x in 2..14 {
            let c = grid.idx(x, 8);
            assert!(s[c][1] == 0.0 && s[c][0].is_finite(), "({x}, 8): {:?}", s[c]);
            assert!(s[c][0] > 0.0, "({x}, 8): the heat grows with x, the score must point to +x: {:?}", s[c]);
        }
    }
}
