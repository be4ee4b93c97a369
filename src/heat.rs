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
//! On large maps the widest levels continue on a grid of 2 x 2 blocks ([`coarse`]).
//! [`reference`] keeps the plain explicit loop for tests and benchmarks.
//!
//! The heat is all this module makes: its score is [`crate::score`]'s, and the fields a run plans
//! on are assembled in [`crate::fields`].

use crate::map::{Grid, Map, Scene};
use crate::params::LEVELS;

mod coarse;
pub use coarse::{COARSE_MIN_SIDE, COARSE_SIGMA_PX};

/// The heat of all ten levels, before and after the 3 x 3 smoothing.
#[derive(Clone, Debug)]
pub struct HeatLevels {
    raw: Vec<Vec<f32>>,
    smoothed: Vec<Vec<f32>>,
}

impl HeatLevels {
    /// Build from the raw (unsmoothed) levels of a map of this grid; smooths each.
    pub fn from_raw(grid: Grid, raw: Vec<Vec<f32>>) -> HeatLevels {
        let smoothed = match Isa::detect(Simd::Best) {
            // SAFETY: `detect` saw the features these functions are compiled for.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { smooth_avx512(grid, &raw) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { smooth_avx2(grid, &raw) },
            Isa::Baseline => raw.iter().map(|u| smooth3(grid, u)).collect(),
        };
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

/// Chebyshev coefficients below this fraction of a level's largest are dropped (levels narrower
/// than half the map: their heat has tails down to the log floor, and 1e-8 already moves the
/// score there by a percent).
pub const CHEB_TOL: f64 = 1e-10;
/// The same for the levels whose std is at least half the map's longer side. Their heat fills
/// its component, far above the log floor, and the f32 rounding of the recurrence (about 2e-5 of
/// the peak) is larger than what 1e-6 drops; it saves a fifth of the sweeps.
pub const CHEB_TOL_WIDE: f64 = 1e-6;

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
    /// Workers (bands of the map with overlapping halos, one thread each): n, or 0 (the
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

/// The instruction set of the stencil loops (x86_64 only; other targets use their baseline).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Simd {
    /// The widest the CPU has.
    Best,
    /// AVX2 + FMA if the CPU has them.
    Avx2,
    /// The compile target's baseline.
    Baseline,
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

/// Chebyshev coefficients of x^n for even n: entry j is the coefficient of T_{2j}, truncated
/// where they fall below [`CHEB_TOL`] of the largest.
pub fn power_coefficients(n: usize) -> Vec<f64> {
    power_coefficients_tol(n, CHEB_TOL)
}

/// Chebyshev coefficients of x^n for even n, `x^n = sum_j c_j T_{2j}(x)` with
/// `c_0 = binom(n, n/2) / 2^n` and `c_j = 2 binom(n, n/2 - j) / 2^n`, truncated where they
/// fall below `tol` times the largest.
pub fn power_coefficients_tol(n: usize, tol: f64) -> Vec<f64> {
    assert!(n.is_multiple_of(2), "only even powers are used");
    let half = n / 2;
    let mut b = (ln_factorial(n) - 2.0 * ln_factorial(half) - n as f64 * std::f64::consts::LN_2).exp();
    let mut coeffs = vec![b];
    let largest = 2.0 * b;
    // j = (n - k) / 2 runs down from n/2; binom(n, j-1) = binom(n, j) * j / (n - j + 1).
    let mut j = half;
    while j > 0 {
        b *= j as f64 / (n - j + 1) as f64;
        j -= 1;
        if 2.0 * b < tol * largest {
            break;
        }
        coeffs.push(2.0 * b);
    }
    coeffs
}

/// ln(n!): a plain sum up to 16, Stirling's series beyond (error below 1e-14).
fn ln_factorial(n: usize) -> f64 {
    if n <= 16 {
        return (2..=n).map(|i| (i as f64).ln()).sum();
    }
    let x = n as f64;
    let (x2, pi2) = (x * x, 2.0 * std::f64::consts::PI);
    x * x.ln() - x + 0.5 * (pi2 * x).ln() + (1.0 / 12.0 - (1.0 / 360.0 - (1.0 / 1260.0 - 1.0 / (1680.0 * x2)) / x2) / x2) / x
}

/// One explicit step in the form the sweeps use: `2 (A u)_c = d_c u_c + 1/2 (sum of the four
/// neighbours)` on a free cell with `d_c = 2 - V_c / 2` (V_c free neighbours), because insulators
/// hold no heat; `d_c = -1` marks an insulator, whose value stays 0. One coefficient stream
/// instead of five weights.
///
/// `spans` are the stretches of the flat grid the sweeps visit, aligned to [`LANES`] cells:
/// every free cell is in one, and a run of at least `gap` insulator cells (walls, obstacles)
/// between two free cells is left out; those cells stay 0 without being swept.
///
/// A plan may instead carry a weight per link ([`Links`]): the coarse grid of the wide levels
/// ([`coarse`]), whose links conduct unequally.
struct Plan {
    w: usize,
    h: usize,
    d: Aligned,
    links: Option<Links>,
    spans: Vec<(usize, usize)>,
}

/// The weights of a symmetric five-point step, `2 (A t)_c = d_c t_c + e_c t_{c+1} + e_{c-1}
/// t_{c-1} + s_c t_{c+w} + s_{c-w} t_{c-w}`: `e_c` is the weight of the link from c to its right
/// neighbour, `s_c` of the link to the cell below (both 0 at an insulator).
struct Links {
    e: Aligned,
    s: Aligned,
}

impl Plan {
    fn new(map: &Map, gap: usize) -> Plan {
        let ins = map.insulators();
        let grid = map.grid();
        let w = grid.width;
        let n = grid.cells();
        let mut d = vec![-1.0f32; n];
        // The frame guarantees that no free cell lies on the image edge (so the flat
        // neighbours of a free cell are its neighbours).
        let free: Vec<u8> = ins.iter().map(|&i| u8::from(!i)).collect();
        for c in w..n - w {
            if free[c] == 1 {
                let v = free[c - 1] + free[c + 1] + free[c - w] + free[c + w];
                d[c] = 2.0 - 0.5 * f32::from(v);
            }
        }
        Plan::from_weights(grid, d, None, gap)
    }

    /// The plan of a step with the diagonal `d` (-1 marks a cell that stays 0; every cell on
    /// the grid's edge must be one) and, if given, the link weights `(e, s)` ([`Links`]).
    fn from_weights(grid: Grid, d: Vec<f32>, links: Option<(Vec<f32>, Vec<f32>)>, gap: usize) -> Plan {
        let (w, h) = (grid.width, grid.height);
        let n = grid.cells();
        let gap = if gap == 0 { usize::MAX } else { gap };
        let mut runs: Vec<(usize, usize)> = Vec::new();
        for c in (0..n).filter(|&c| d[c] >= 0.0) {
            match runs.last_mut() {
                Some(last) if c - last.1 < gap => last.1 = c + 1,
                _ => runs.push((c, c + 1)),
            }
        }
        // Aligned outward, merged where they meet. The frame (two insulating rows and columns)
        // keeps them inside rows 1..h-1, where every neighbour exists.
        let mut spans: Vec<(usize, usize)> = Vec::new();
        for (a, b) in runs {
            let (a, b) = (a / LANES * LANES, b.div_ceil(LANES) * LANES);
            match spans.last_mut() {
                Some(last) if last.1 >= a => last.1 = b,
                _ => spans.push((a, b)),
            }
        }
        debug_assert!(spans.iter().all(|&(a, b)| a >= w && b <= n - w));
        let links = links.map(|(e, s)| Links { e: Aligned::from_slice(&e), s: Aligned::from_slice(&s) });
        Plan { w, h, d: Aligned::from_slice(&d), links, spans }
    }

    /// `A^n u`: n plain explicit steps of this plan's step (its cells off the spans stay 0).
    fn steps(&self, u: &[f32], n: usize) -> Vec<f32> {
        let (mut cur, mut next) = (u.to_vec(), vec![0.0f32; u.len()]);
        for _ in 0..n {
            match &self.links {
                None => first_sweep(Uniform { d: &self.d }, &cur, &mut next, self.w, &self.spans),
                Some(l) => first_sweep(Linked { d: &self.d, e: &l.e, s: &l.s }, &cur, &mut next, self.w, &self.spans),
            }
            std::mem::swap(&mut cur, &mut next);
        }
        cur
    }

    /// The spans' parts inside the cells `a..b` (multiples of [`LANES`]), appended to `out`.
    fn pieces(&self, a: usize, b: usize, out: &mut Vec<(usize, usize)>) {
        out.clear();
        let first = self.spans.partition_point(|s| s.1 <= a);
        out.extend(self.spans[first..].iter().take_while(|s| s.0 < b).map(|s| (s.0.max(a), s.1.min(b))));
    }
}

/// `a * b + c`, fused where the instruction set has it (the x86_64 AVX2 / AVX-512 paths) and
/// plain elsewhere (a fused multiply-add without the instruction is a slow library call).
trait Arith {
    fn madd(a: f32, b: f32, c: f32) -> f32;
}

#[cfg(target_arch = "x86_64")]
struct Fused;
#[cfg(target_arch = "x86_64")]
impl Arith for Fused {
    #[inline(always)]
    fn madd(a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
}

struct Plain;
impl Arith for Plain {
    #[inline(always)]
    fn madd(a: f32, b: f32, c: f32) -> f32 {
        a * b + c
    }
}

/// One cell of the recurrence: `2 (A t)_c - p` on a free cell (d >= 0), 0 in an insulator.
#[inline(always)]
fn cell<F: Arith>(d: f32, c: f32, l: f32, r: f32, u: f32, dn: f32, p: f32) -> f32 {
    let x = F::madd(d, c, 0.5 * ((l + r) + (u + dn))) - p;
    if d >= 0.0 {
        x
    } else {
        0.0
    }
}

/// Cells per block of the sweeps: a whole number of vectors of every instruction set.
const LANES: usize = 16;

/// Bytes of a cache line, and of an AVX-512 vector.
const LINE: usize = 64;

/// Cells whose first one starts a cache line ([`LINE`]): a `Vec` with one block's slack, used
/// from its first aligned element. The sweeps' blocks of [`LANES`] cells then fill whole cache
/// lines (a large `Vec<f32>` from glibc's allocator starts 16 bytes into a line, or wherever
/// its heap puts it, so every 64-byte load and store of a block could straddle two lines).
struct Aligned {
    raw: Vec<f32>,
    off: usize,
    len: usize,
}

impl Aligned {
    fn zeros(len: usize) -> Aligned {
        let raw = vec![0.0f32; len + LINE / 4];
        // An f32 is 4-byte aligned, so this is 0..=15 elements.
        let off = (LINE - raw.as_ptr() as usize % LINE) % LINE / 4;
        Aligned { raw, off, len }
    }

    /// The cells as a plain `Vec` (moved to the front of the allocation, no copy elsewhere).
    fn into_vec(self) -> Vec<f32> {
        let Aligned { mut raw, off, len } = self;
        raw.copy_within(off..off + len, 0);
        raw.truncate(len);
        raw
    }

    fn from_slice(v: &[f32]) -> Aligned {
        let mut a = Aligned::zeros(v.len());
        a.copy_from_slice(v);
        a
    }
}

impl std::ops::Deref for Aligned {
    type Target = [f32];
    fn deref(&self) -> &[f32] {
        &self.raw[self.off..self.off + self.len]
    }
}

impl std::ops::DerefMut for Aligned {
    fn deref_mut(&mut self) -> &mut [f32] {
        &mut self.raw[self.off..self.off + self.len]
    }
}

/// `o = 2 A t - o` over the `pieces` of the flat grid (multiples of [`LANES`], inside rows
/// 1..h-1): `o` holds T_{k-1} on entry and T_{k+1} on exit, `t` is T_k. The first and last cell
/// of a row are insulators (the frame), so the flat neighbours that wrap around are harmless.
/// With `N > 0` accumulators (whole levels) it also adds `ca_l T_{k-1} + cb_l T_{k+1}` to level
/// l in the same pass. The pair is summed before it is added: two neighbouring coefficients are
/// nearly equal and T_{k-1}, T_{k+1} nearly cancel, so this keeps the rounding of the sums small.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sweep<F: Arith, K: Stencil, const N: usize>(
    k: K,
    t: &[f32],
    o: &mut [f32],
    w: usize,
    pieces: &[(usize, usize)],
    accs: [&mut [f32]; N],
    off: usize,
    ca: [f32; N],
    cb: [f32; N],
) {
    let n = t.len();
    assert!(k.len() == n && o.len() == n);
    for &(a, b) in pieces {
        assert!(a >= w && b + w <= n && (b - a) % LANES == 0, "a piece inside rows 1..h-1, whole blocks");
        assert!(N == 0 || (a >= off && accs.iter().all(|acc| b - off <= acc.len())), "accumulators cover the piece");
        for i in (a..b).step_by(LANES) {
            // SAFETY: i - w >= 0 and i + w + LANES <= n (the assertion above), so every block
            // the stencil reads lies inside its buffer; `o` and the accumulators are other
            // buffers than the weights and `t`.
            let (p, x) = unsafe { k.block::<F>(lanes_mut(o, i), t, i, w) };
            for l in 0..N {
                // SAFETY: i - off + LANES <= b - off <= the accumulator's length (asserted).
                add_pair::<F>(unsafe { lanes_mut(accs[l], i - off) }, ca[l], &p, cb[l], &x);
            }
        }
    }
}

/// The block of [`LANES`] cells at `i`, unchecked.
///
/// # Safety
/// `i + LANES <= v.len()`.
#[inline(always)]
unsafe fn lanes(v: &[f32], i: usize) -> &[f32; LANES] {
    debug_assert!(i + LANES <= v.len());
    unsafe { &*(v.as_ptr().add(i) as *const [f32; LANES]) }
}

/// The block of [`LANES`] cells at `i`, unchecked and mutable.
///
/// # Safety
/// `i + LANES <= v.len()`.
#[inline(always)]
unsafe fn lanes_mut(v: &mut [f32], i: usize) -> &mut [f32; LANES] {
    debug_assert!(i + LANES <= v.len());
    unsafe { &mut *(v.as_mut_ptr().add(i) as *mut [f32; LANES]) }
}

/// The step of a [`Plan`] as the sweeps apply it: one diagonal per cell ([`Uniform`]) or a
/// weight per link ([`Linked`]).
trait Stencil: Copy {
    /// Cells of the grid.
    fn len(self) -> usize;
    /// `o = 2 (A t) - o` over the block of [`LANES`] cells at `i`; returns the old and the new
    /// values of `o`.
    ///
    /// # Safety
    /// `i >= w` and `i + w + LANES <= t.len()`, and the weights have `t.len()` cells.
    unsafe fn block<F: Arith>(self, o: &mut [f32; LANES], t: &[f32], i: usize, w: usize) -> ([f32; LANES], [f32; LANES]);
    /// `(A t)_c` at one cell `c` (not on the grid's edge).
    fn apply_at(self, t: &[f32], c: usize, w: usize) -> f32;
}

/// The fine grid's step: every link conducts alike, so one diagonal per cell ([`cell`]).
#[derive(Clone, Copy)]
struct Uniform<'a> {
    d: &'a [f32],
}

impl Stencil for Uniform<'_> {
    #[inline(always)]
    fn len(self) -> usize {
        self.d.len()
    }
    #[inline(always)]
    unsafe fn block<F: Arith>(self, o: &mut [f32; LANES], t: &[f32], i: usize, w: usize) -> ([f32; LANES], [f32; LANES]) {
        // SAFETY: the caller's bounds.
        unsafe { block::<F>(o, lanes(self.d, i), lanes(t, i), lanes(t, i - 1), lanes(t, i + 1), lanes(t, i - w), lanes(t, i + w)) }
    }
    #[inline(always)]
    fn apply_at(self, t: &[f32], c: usize, w: usize) -> f32 {
        0.5 * cell::<Plain>(self.d[c], t[c], t[c - 1], t[c + 1], t[c - w], t[c + w], 0.0)
    }
}

/// A step with a weight per link ([`Links`]).
#[derive(Clone, Copy)]
struct Linked<'a> {
    d: &'a [f32],
    e: &'a [f32],
    s: &'a [f32],
}

impl Stencil for Linked<'_> {
    #[inline(always)]
    fn len(self) -> usize {
        self.d.len().min(self.e.len()).min(self.s.len())
    }
    #[inline(always)]
    unsafe fn block<F: Arith>(self, o: &mut [f32; LANES], t: &[f32], i: usize, w: usize) -> ([f32; LANES], [f32; LANES]) {
        // SAFETY: the caller's bounds.
        unsafe {
            let (d, e, el, s, su) = (lanes(self.d, i), lanes(self.e, i), lanes(self.e, i - 1), lanes(self.s, i), lanes(self.s, i - w));
            let (c, l, r, u, dn) = (lanes(t, i), lanes(t, i - 1), lanes(t, i + 1), lanes(t, i - w), lanes(t, i + w));
            let p = *o;
            for j in 0..LANES {
                let x = F::madd(d[j], c[j], F::madd(e[j], r[j], F::madd(el[j], l[j], F::madd(s[j], dn[j], su[j] * u[j])))) - p[j];
                o[j] = if d[j] >= 0.0 { x } else { 0.0 };
            }
            (p, *o)
        }
    }
    #[inline(always)]
    fn apply_at(self, t: &[f32], c: usize, w: usize) -> f32 {
        if self.d[c] < 0.0 {
            return 0.0;
        }
        0.5 * (self.d[c] * t[c] + self.e[c] * t[c + 1] + self.e[c - 1] * t[c - 1] + self.s[c] * t[c + w] + self.s[c - w] * t[c - w])
    }
}

/// [`cell`] over one block, in place; returns the old and the new values. (Separate arguments
/// tell the compiler that the block does not alias its inputs, so the loop vectorises.)
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn block<F: Arith>(
    o: &mut [f32; LANES],
    d: &[f32; LANES],
    c: &[f32; LANES],
    l: &[f32; LANES],
    r: &[f32; LANES],
    u: &[f32; LANES],
    dn: &[f32; LANES],
) -> ([f32; LANES], [f32; LANES]) {
    let p = *o;
    for i in 0..LANES {
        o[i] = cell::<F>(d[i], c[i], l[i], r[i], u[i], dn[i], p[i]);
    }
    (p, *o)
}

/// `acc += a p + b x` over one block.
#[inline(always)]
fn add_pair<F: Arith>(acc: &mut [f32; LANES], a: f32, p: &[f32; LANES], b: f32, x: &[f32; LANES]) {
    for i in 0..LANES {
        acc[i] += F::madd(a, p[i], b * x[i]);
    }
}

/// [`sweep`] with the levels of `out` named in `terms` (level, ca, cb; in increasing order of
/// level) as accumulators (each covering the cells from `off`): a run-time count, 0..=10.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sweep_levels<F: Arith, K: Stencil>(
    k: K,
    t: &[f32],
    o: &mut [f32],
    w: usize,
    pieces: &[(usize, usize)],
    out: &mut [&mut [f32]],
    off: usize,
    terms: &[(usize, f32, f32)],
) {
    macro_rules! go {
        ($n:literal) => {{
            let mut it = out.iter_mut().enumerate();
            let accs: [&mut [f32]; $n] = std::array::from_fn(|i| loop {
                let (level, acc) = it.next().expect("levels in increasing order");
                if level == terms[i].0 {
                    break &mut acc[..];
                }
            });
            let ca: [f32; $n] = std::array::from_fn(|i| terms[i].1);
            let cb: [f32; $n] = std::array::from_fn(|i| terms[i].2);
            sweep::<F, K, $n>(k, t, o, w, pieces, accs, off, ca, cb)
        }};
    }
    match terms.len() {
        0 => sweep::<F, K, 0>(k, t, o, w, pieces, [], off, [], []),
        1 => go!(1),
        2 => go!(2),
        3 => go!(3),
        4 => go!(4),
        5 => go!(5),
        6 => go!(6),
        7 => go!(7),
        8 => go!(8),
        9 => go!(9),
        _ => go!(10),
    }
}

/// T_1 = A T_0 over the `pieces`.
#[inline(always)]
fn first_sweep<K: Stencil>(k: K, t: &[f32], o: &mut [f32], w: usize, pieces: &[(usize, usize)]) {
    for &(a, b) in pieces {
        for (i, o) in o.iter_mut().enumerate().take(b).skip(a) {
            *o = k.apply_at(t, i, w);
        }
    }
}

/// Cells per chunk of the wavefront: `opts.chunk` if set, else about 2048, or the whole map
/// when it has at most 8192 cells (its buffers and sums then stay in cache anyway); a multiple
/// of [`LANES`], and more than a row.
fn chunk_cells(w: usize, n: usize, opts: &SolverOptions) -> usize {
    let c = match opts.chunk {
        0 if n <= 8192 => n,
        0 => 2048,
        c => c,
    };
    c.max(w + 1).div_ceil(LANES) * LANES
}

/// One worker's share of the recurrence: it owns the cells `own` (a multiple of [`LANES`] at
/// both ends) and keeps private copies of T_k and T_{k-1} for the whole map, valid on its own
/// cells plus a halo of `(block + 1) (w + LANES)` cells, rounded up to whole blocks
/// ([`halo_cells`]), on each side that has a neighbour. A
/// block of sweeps shrinks the valid part by `w + LANES` cells per sweep (a stencil reaches `w`
/// cells in the flat grid, and the ends are rounded to whole blocks), so after a block its own
/// cells are still exact; then it swaps halos with its neighbours ([`Exchange`]).
struct Job<'a> {
    plan: &'a Plan,
    coeffs: &'a [Vec<f32>],
    opts: &'a SolverOptions,
    u0: &'a [f32],
    /// Rows of the first and last goal.
    goal_rows: (usize, usize),
    k_end: usize,
    own: (usize, usize),
    /// The own cells of each level, from `own.0`.
    accs: Vec<&'a mut [f32]>,
    /// This worker's number, and the exchange (None: one worker).
    part: usize,
    exchange: Option<&'a Exchange>,
}

/// The halos between neighbouring workers: after block b, worker t writes the first and last
/// halo's worth of its own cells (both buffers) into slot `b % 2` of its edges, everyone meets
/// at the barrier, and each copies its neighbours' edges into its halos. Two slots, because a
/// fast worker may write block b + 1's edges while a slow one still reads block b's.
#[cfg(not(target_arch = "wasm32"))]
struct Exchange {
    barrier: SpinBarrier,
    /// `edges[t][slot]`: (first cells of T_k, T_{k-1}; last cells of T_k, T_{k-1}).
    edges: Vec<[std::sync::Mutex<[Vec<f32>; 4]>; 2]>,
}

#[cfg(target_arch = "wasm32")]
struct Exchange;

impl Job<'_> {
    /// Heat may be nonzero at sweep k only in these cells (more than k rows from every goal,
    /// T_k u0 is zero), rounded out to whole blocks.
    fn band(&self, k: usize) -> (usize, usize) {
        let (w, h) = (self.plan.w, self.plan.h);
        if !self.opts.band {
            return (0, w * h);
        }
        let (g_lo, g_hi) = self.goal_rows;
        (g_lo.saturating_sub(k) * w / LANES * LANES, ((g_hi + k + 1).min(h) * w).div_ceil(LANES) * LANES)
    }

    fn halo(&self) -> usize {
        halo_cells(self.opts.block, self.plan.w)
    }

    /// Run the next block of sweeps (the first call also does the first sweep, T_1 = A T_0).
    #[inline(always)]
    fn advance<F: Arith>(&mut self, st: &mut Sweeps) {
        let plan = self.plan;
        match &plan.links {
            None => self.advance_with::<F, _>(Uniform { d: &plan.d }, st),
            Some(l) => self.advance_with::<F, _>(Linked { d: &plan.d, e: &l.e, s: &l.s }, st),
        }
    }

    /// The buffers of this worker before its first sweep: T_0 = u0, and zeros for T_1.
    fn sweeps(&self) -> Sweeps {
        let n = self.plan.w * self.plan.h;
        Sweeps {
            even: Aligned::from_slice(self.u0),
            odd: Aligned::zeros(n),
            pieces: Vec::new(),
            own_pieces: Vec::new(),
            terms: Vec::with_capacity(self.coeffs.len()),
            done: 0,
        }
    }

    #[inline(always)]
    fn advance_with<F: Arith, K: Stencil>(&mut self, d: K, st: &mut Sweeps) {
        let w = self.plan.w;
        if st.done == 0 {
            let (lo, hi) = self.band(1);
            self.plan.pieces(lo, hi, &mut st.pieces);
            first_sweep(d, &st.even, &mut st.odd, w, &st.pieces);
            st.done = 1;
        }
        if st.done < self.k_end {
            self.block::<F, K>(d, st);
        }
    }

    /// One block of `opts.block` sweeps (fewer at the end) as a wavefront over the chunks of
    /// this worker's valid cells.
    #[inline(always)]
    fn block<F: Arith, K: Stencil>(&mut self, d: K, st: &mut Sweeps) {
        let plan = self.plan;
        let (w, h) = (plan.w, plan.h);
        let n = w * h;
        let (halo, step) = (self.halo(), w + LANES);
        let (left, right) = (self.own.0 > 0, self.own.1 < n);
        let size = chunk_cells(w, n, self.opts);
        let done = st.done;
        let s = self.opts.block.max(1).min(self.k_end - done);
        // The valid cells at the start of the block, and the chunks of the wavefront.
        let v0 = if left { self.own.0 - halo } else { 0 };
        let v1 = if right { self.own.1 + halo } else { n };
        let chunks = (v1 - v0).div_ceil(size);
        for f in 0..chunks + s - 1 {
            for j in 0..s.min(f + 1) {
                let ch = f - j;
                if ch >= chunks {
                    continue;
                }
                let k = done + 1 + j;
                let (blo, bhi) = self.band(k);
                // Sweep j may update the valid cells shrunk by j + 1 steps.
                let lo = if left { (v0 + (j + 1) * step).div_ceil(LANES) * LANES } else { 0 };
                let hi = if right { (v1 - (j + 1) * step) / LANES * LANES } else { n };
                let a = (v0 + ch * size).max(blo).max(lo);
                let b = (v0 + (ch + 1) * size).min(bhi).min(hi);
                if a < b {
                    self.sweep_chunk::<F, K>(d, st, k, a, b);
                }
            }
        }
        st.done += s;
    }

    /// Sweep k over the cells `a..b`; the levels' terms are added on this worker's own cells.
    #[inline(always)]
    fn sweep_chunk<F: Arith, K: Stencil>(&mut self, d: K, st: &mut Sweeps, k: usize, a: usize, b: usize) {
        let (plan, w) = (self.plan, self.plan.w);
        // With `pair`, every fourth sweep adds terms k/2 - 1 (T_{k-2}) and k/2 (T_k); without,
        // every second sweep adds term k/2. Only in own cells.
        st.terms.clear();
        let q = k / 2;
        if (self.opts.pair && k % 4 == 0) || (!self.opts.pair && k % 2 == 0) {
            for (level, c) in self.coeffs.iter().enumerate().filter(|(_, c)| q < c.len()) {
                st.terms.push(if self.opts.pair { (level, c[q - 1], c[q]) } else { (level, 0.0, c[q]) });
            }
        }
        let (cur, prev) = if k % 2 == 0 { (&st.odd, &mut st.even) } else { (&st.even, &mut st.odd) };
        let (oa, ob) = (a.max(self.own.0), b.min(self.own.1));
        for (x, y) in [(a, b.min(oa)), (ob.max(a), b)] {
            if x < y {
                plan.pieces(x, y, &mut st.pieces);
                sweep_levels::<F, K>(d, cur, prev, w, &st.pieces, &mut [], 0, &[]);
            }
        }
        if oa < ob {
            plan.pieces(oa, ob, &mut st.own_pieces);
            sweep_levels::<F, K>(d, cur, prev, w, &st.own_pieces, &mut self.accs, self.own.0, &st.terms);
        }
    }

    /// The whole recurrence of this worker, meeting the others at the exchange's barrier
    /// after each block.
    fn run_pooled(&mut self, isa: Isa) {
        let mut st = self.sweeps();
        let mut block_no = 0;
        loop {
            isa.run(self, &mut st);
            if st.done >= self.k_end {
                break;
            }
            if let Some(ex) = self.exchange {
                ex.swap(self.part, block_no % 2, self.own, self.halo(), [&mut st.even[..], &mut st.odd[..]]);
            }
            block_no += 1;
        }
    }
}

/// A worker's two buffers of the recurrence (T_k and T_{k-1} over the whole map, valid on its
/// own cells and halos), its scratch lists, and the sweeps done.
struct Sweeps {
    even: Aligned,
    odd: Aligned,
    pieces: Vec<(usize, usize)>,
    own_pieces: Vec<(usize, usize)>,
    terms: Vec<(usize, f32, f32)>,
    done: usize,
}

/// Copy each worker's edge cells into its neighbours' halos (both buffers).
fn exchange_halos(bands: &mut [(Job, Sweeps)]) {
    for t in 1..bands.len() {
        let (before, after) = bands.split_at_mut(t);
        let ((lj, ls), (rj, rs)) = (&mut before[t - 1], &mut after[0]);
        let (edge, halo) = (rj.own.0, rj.halo());
        debug_assert_eq!(lj.own.1, edge);
        for (l, r) in [(&mut ls.even, &mut rs.even), (&mut ls.odd, &mut rs.odd)] {
            r[edge - halo..edge].copy_from_slice(&l[edge - halo..edge]);
            l[edge..edge + halo].copy_from_slice(&r[edge..edge + halo]);
        }
    }
}

/// The bands' recurrences run block by block: each block on all bands at once (rayon; one
/// after the other on wasm), then the halo exchange.
fn run_bands(bands: &mut [(Job, Sweeps)], isa: Isa) {
    let k_end = bands[0].0.k_end;
    loop {
        #[cfg(not(target_arch = "wasm32"))]
        {
            use rayon::prelude::*;
            bands.par_iter_mut().for_each(|(job, st)| isa.run(job, st));
        }
        #[cfg(target_arch = "wasm32")]
        bands.iter_mut().for_each(|(job, st)| isa.run(job, st));
        if bands[0].1.done >= k_end {
            return;
        }
        exchange_halos(bands);
    }
}

/// Which driver runs several workers: the pooled threads with the spin barrier (true) or
/// rayon's fork-join per block (false). For the comparison benchmark.
#[doc(hidden)]
pub static SPIN_POOL: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[cfg(not(target_arch = "wasm32"))]
impl Exchange {
    fn new(parts: usize) -> Exchange {
        let slot = || std::sync::Mutex::new([Vec::new(), Vec::new(), Vec::new(), Vec::new()]);
        Exchange { barrier: SpinBarrier::new(parts), edges: (0..parts).map(|_| [slot(), slot()]).collect() }
    }

    /// Publish this worker's edges, wait for everyone, fetch the neighbours' edges.
    fn swap(&self, part: usize, slot: usize, own: (usize, usize), halo: usize, bufs: [&mut [f32]; 2]) {
        let parts = self.edges.len();
        {
            let mut e = self.edges[part][slot].lock().unwrap_or_else(|p| p.into_inner());
            for (i, buf) in bufs.iter().enumerate() {
                e[i].clear();
                e[i].extend_from_slice(&buf[own.0..own.0 + halo]);
                e[2 + i].clear();
                e[2 + i].extend_from_slice(&buf[own.1 - halo..own.1]);
            }
        }
        self.barrier.wait();
        let [even, odd] = bufs;
        if part > 0 {
            let e = self.edges[part - 1][slot].lock().unwrap_or_else(|p| p.into_inner());
            even[own.0 - halo..own.0].copy_from_slice(&e[2]);
            odd[own.0 - halo..own.0].copy_from_slice(&e[3]);
        }
        if part + 1 < parts {
            let e = self.edges[part + 1][slot].lock().unwrap_or_else(|p| p.into_inner());
            even[own.1..own.1 + halo].copy_from_slice(&e[0]);
            odd[own.1..own.1 + halo].copy_from_slice(&e[1]);
        }
    }
}

/// A barrier that spins for a few microseconds before it sleeps: the workers meet every few
/// dozen sweeps, and when both have a core the other one is usually almost there; when they
/// share a core (a busy machine), sleeping hands it over.
///
/// A worker that panics breaks it ([`SpinBarrier::abort`], from [`AbortOnPanic`]): the others
/// then panic at their next wait instead of waiting forever for it, and the panic reaches the
/// caller of the solve.
#[cfg(not(target_arch = "wasm32"))]
struct SpinBarrier {
    parts: usize,
    arrived: std::sync::atomic::AtomicUsize,
    generation: std::sync::atomic::AtomicUsize,
    broken: std::sync::atomic::AtomicBool,
    lock: std::sync::Mutex<()>,
    wake: std::sync::Condvar,
}

#[cfg(not(target_arch = "wasm32"))]
impl SpinBarrier {
    fn new(parts: usize) -> SpinBarrier {
        SpinBarrier {
            parts,
            arrived: 0.into(),
            generation: 0.into(),
            broken: false.into(),
            lock: std::sync::Mutex::new(()),
            wake: std::sync::Condvar::new(),
        }
    }

    /// Wait until all `parts` have arrived; panics if the barrier is (or gets) broken.
    fn wait(&self) {
        use std::sync::atomic::Ordering::{AcqRel, Acquire, Release};
        const BROKEN: &str = "another worker of the heat solver panicked";
        let generation = self.generation.load(Acquire);
        assert!(!self.broken.load(Acquire), "{BROKEN}");
        if self.arrived.fetch_add(1, AcqRel) + 1 == self.parts {
            self.arrived.store(0, Release);
            let _guard = self.lock.lock().unwrap_or_else(|p| p.into_inner());
            self.generation.fetch_add(1, Release);
            self.wake.notify_all();
            return;
        }
        for _ in 0..2_000 {
            if self.generation.load(Acquire) != generation {
                return;
            }
            std::hint::spin_loop();
        }
        let mut guard = self.lock.lock().unwrap_or_else(|p| p.into_inner());
        while self.generation.load(Acquire) == generation {
            if self.broken.load(Acquire) {
                drop(guard);
                panic!("{BROKEN}");
            }
            guard = self.wake.wait(guard).unwrap_or_else(|p| p.into_inner());
        }
    }

    /// Break the barrier: wake everyone who waits, and make every later wait panic.
    fn abort(&self) {
        self.broken.store(true, std::sync::atomic::Ordering::Release);
        let _guard = self.lock.lock().unwrap_or_else(|p| p.into_inner());
        self.wake.notify_all();
    }
}

/// Breaks the barrier of the exchange if the worker holding it unwinds (a panic).
#[cfg(not(target_arch = "wasm32"))]
struct AbortOnPanic<'a>(&'a Exchange);

#[cfg(not(target_arch = "wasm32"))]
impl Drop for AbortOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.barrier.abort();
        }
    }
}

#[cfg(target_arch = "wasm32")]
impl Exchange {
    fn swap(&self, _: usize, _: usize, _: (usize, usize), _: usize, _: [&mut [f32]; 2]) {}
}

/// The instruction set the sweeps (and the score's loops, [`crate::score::score_fields`]) run with.
#[derive(Clone, Copy)]
pub(crate) enum Isa {
    #[cfg(target_arch = "x86_64")]
    Avx512,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    Baseline,
}

impl Isa {
    pub(crate) fn detect(simd: Simd) -> Isa {
        #[cfg(target_arch = "x86_64")]
        {
            if simd == Simd::Best && std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512vl") {
                return Isa::Avx512;
            }
            if simd != Simd::Baseline && std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return Isa::Avx2;
            }
        }
        let _ = simd;
        Isa::Baseline
    }

    /// The next block of `job`'s sweeps ([`Job::advance`]) with this instruction set.
    fn run(self, job: &mut Job, st: &mut Sweeps) {
        match self {
            // SAFETY: `detect` saw the features these functions are compiled for.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { run_avx512(job, st) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { run_avx2(job, st) },
            Isa::Baseline => job.advance::<Plain>(st),
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
fn run_avx512(job: &mut Job, st: &mut Sweeps) {
    job.advance::<Fused>(st)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2(job: &mut Job, st: &mut Sweeps) {
    job.advance::<Fused>(st)
}

/// The Chebyshev recurrence `T_k = 2 A T_{k-1} - T_{k-2}` for all levels at once, T_k written
/// over T_{k-2} (two buffers), in chunks of C > w cells and a wavefront of `block` sweeps: at
/// front f, sweep k0 + 1 + j updates chunk f - j, which needs sweep k0 + j on chunks
/// f - j - 1 ..= f - j + 1 (done) and sweep k0 + j - 1 on chunk f - j (still in the buffer it
/// overwrites), so the chunks in flight stay in cache. `coeffs[l][j]` is level l's coefficient
/// of T_{2j}; with `pair` each level's list has odd length. With `threads` > 1 the map is cut
/// into bands of cells, one worker each ([`Job`]).
fn recurrence(plan: &Plan, u0: &[f32], coeffs: &[Vec<f32>], opts: &SolverOptions) -> Vec<Vec<f32>> {
    let mut out: Vec<Aligned> = coeffs.iter().map(|_| Aligned::zeros(plan.w * plan.h)).collect();
    recurrence_into(plan, u0, coeffs, opts, &mut out);
    out.into_iter().map(Aligned::into_vec).collect()
}

/// [`recurrence`] into `out` (one zeroed buffer per level).
fn recurrence_into(plan: &Plan, u0: &[f32], coeffs: &[Vec<f32>], opts: &SolverOptions, out: &mut [Aligned]) {
    let (w, h) = (plan.w, plan.h);
    let n = w * h;
    for (c, &v) in u0.iter().enumerate().filter(|(_, &v)| v != 0.0) {
        for (level, cl) in out.iter_mut().zip(coeffs) {
            level[c] = cl[0] * v;
        }
    }
    let rows_of = |c: usize| c / w;
    let (Some(g_lo), Some(g_hi)) = (u0.iter().position(|&v| v != 0.0).map(rows_of), u0.iter().rposition(|&v| v != 0.0).map(rows_of)) else {
        return;
    };
    let k_end = coeffs.iter().map(|c| 2 * (c.len() - 1)).max().unwrap_or(0);
    if k_end == 0 {
        return;
    }
    let isa = Isa::detect(opts.simd);
    let parts = parts(opts, w, h);
    let bounds: Vec<usize> = (0..=parts).map(|t| if t == parts { n } else { t * n / parts / LANES * LANES }).collect();
    let job = |part: usize, accs: Vec<&mut [f32]>, exchange: Option<&Exchange>| {
        #[cfg(not(target_arch = "wasm32"))]
        let _abort = exchange.map(AbortOnPanic);
        let mut job =
            Job { plan, coeffs, opts, u0, goal_rows: (g_lo, g_hi), k_end, own: (bounds[part], bounds[part + 1]), accs, part, exchange };
        job.run_pooled(isa);
    };
    if parts == 1 {
        job(0, out.iter_mut().map(|l| &mut l[..]).collect(), None);
        return;
    }
    if !SPIN_POOL.load(std::sync::atomic::Ordering::Relaxed) {
        let mut shares: Vec<Vec<&mut [f32]>> = (0..parts).map(|_| Vec::new()).collect();
        for level in out.iter_mut() {
            let mut rest = &mut level[..];
            for (t, share) in shares.iter_mut().enumerate() {
                let (mine, tail) = rest.split_at_mut(bounds[t + 1] - bounds[t]);
                share.push(mine);
                rest = tail;
            }
        }
        let mut bands: Vec<(Job, Sweeps)> = shares
            .into_iter()
            .enumerate()
            .map(|(part, accs)| {
                let job = Job {
                    plan,
                    coeffs,
                    opts,
                    u0,
                    goal_rows: (g_lo, g_hi),
                    k_end,
                    own: (bounds[part], bounds[part + 1]),
                    accs,
                    part,
                    exchange: None,
                };
                let st = job.sweeps();
                (job, st)
            })
            .collect();
        run_bands(&mut bands, isa);
        return;
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        // Each level cut into the workers' own cells.
        let mut shares: Vec<Vec<&mut [f32]>> = (0..parts).map(|_| Vec::new()).collect();
        for level in out.iter_mut() {
            let mut rest = &mut level[..];
            for (t, share) in shares.iter_mut().enumerate() {
                let (mine, tail) = rest.split_at_mut(bounds[t + 1] - bounds[t]);
                share.push(mine);
                rest = tail;
            }
        }
        let exchange = Exchange::new(parts);
        let job = &job;
        std::thread::scope(|scope| {
            let mut shares = shares.into_iter().enumerate();
            let (_, first) = shares.next().expect("two parts or more");
            for (t, share) in shares {
                let exchange = &exchange;
                scope.spawn(move || job(t, share, Some(exchange)));
            }
            job(0, first, Some(&exchange));
        });
    }
}

/// The halo of a worker on a map `w` cells wide ([`Job`]): `(block + 1) (w + LANES)` cells,
/// rounded up to whole blocks of [`LANES`]. The rounding matters when `w` is not a multiple of
/// [`LANES`]: the valid cells of a worker start `halo` cells before its own (a multiple of
/// [`LANES`]), and the chunks of its wavefront start there, so an unaligned halo cut the sweeps
/// between blocks (a worker panicked on the sweep's assertion and the others waited for it at
/// the barrier: the deadlock of two workers on a 125 x 128 map).
fn halo_cells(block: usize, w: usize) -> usize {
    ((block.max(1) + 1) * (w + LANES)).div_ceil(LANES) * LANES
}

/// Workers of a `w` x `h` map: [`threads`], but no more than leave each band at least two
/// halos ([`halo_cells`]; so that a halo comes from the next band only, also after the bands'
/// ends are rounded down to whole blocks) and 64 rows. This is the rule by which small or short
/// maps fall back to fewer workers, down to one; any grid works with any thread count, and the
/// levels are the one-worker levels bit for bit.
fn parts(opts: &SolverOptions, w: usize, h: usize) -> usize {
    let halo = halo_cells(opts.block, w);
    threads(opts, w * h).min(w * h / (2 * halo).max(64 * w)).max(1)
}

/// Workers (threads) the solver uses on a map of this grid with these options: the thread
/// count of the options (or the machine's, [`SolverOptions::threads`]), but no more than leave
/// each band of the map at least two halos (`2 (block + 1) (width + 16)` cells, rounded up to
/// a multiple of 16) and 64 rows; at least one.
pub fn workers(opts: &SolverOptions, grid: Grid) -> usize {
    parts(opts, grid.width, grid.height)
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

/// Maps of at least this many cells are solved by several workers when
/// [`SolverOptions::threads`] is 0 (smaller ones: the halos and the meetings cost more than the
/// second core brings; 128 x 128 was slower with two).
pub const THREADED_CELLS: usize = 192 * 192;

/// Workers of the recurrence for a map of `cells` cells: `opts.threads`, or (0) the machine's
/// parallelism on large maps; 1 on wasm.
fn threads(opts: &SolverOptions, cells: usize) -> usize {
    if cfg!(target_arch = "wasm32") {
        return 1;
    }
    match opts.threads {
        0 if cells >= THREADED_CELLS => std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        0 => 1,
        t => t,
    }
}

/// The level coefficients of a map, as the recurrence uses them (f32; with `pair`, padded with
/// a zero to odd length so that terms come in pairs).
fn level_coefficients(map: &Map, opts: &SolverOptions) -> Vec<Vec<f32>> {
    (0..LEVELS).map(|i| coefficients_f32(map.scale().level_steps(i), level_tol(map, i, opts), opts.pair)).collect()
}

/// The coefficient tolerance of level `i`: `opts.wide_tol` if its std is at least half the
/// map's longer side, else `opts.tol`.
fn level_tol(map: &Map, i: usize, opts: &SolverOptions) -> f64 {
    let longer = map.grid().width.max(map.grid().height);
    if 2 * map.scale().level_n(i) >= longer {
        opts.wide_tol
    } else {
        opts.tol
    }
}

/// The coefficients of `A^steps` as the recurrence uses them: f32, and with `pair` padded with
/// a zero to odd length so that terms come in pairs.
fn coefficients_f32(steps: usize, tol: f64, pair: bool) -> Vec<f32> {
    let mut c: Vec<f32> = power_coefficients_tol(steps, tol).iter().map(|&c| c as f32).collect();
    if pair && c.len().is_multiple_of(2) {
        c.push(0.0);
    }
    c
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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
fn smooth_avx512(grid: Grid, raw: &[Vec<f32>]) -> Vec<Vec<f32>> {
    raw.iter().map(|u| smooth3_inline(grid, u)).collect()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn smooth_avx2(grid: Grid, raw: &[Vec<f32>]) -> Vec<Vec<f32>> {
    raw.iter().map(|u| smooth3_inline(grid, u)).collect()
}

/// The 3 x 3 Gaussian smoothing ([1 2 1] / 4 in x and in y, zero outside the image). It also
/// removes the checkerboard of the explicit walk. Branch-free over the interior (it
/// vectorises); the edge columns and rows are done apart.
pub fn smooth3(grid: Grid, u: &[f32]) -> Vec<f32> {
    smooth3_inline(grid, u)
}

#[inline(always)]
fn smooth3_inline(grid: Grid, u: &[f32]) -> Vec<f32> {
    let (w, h) = (grid.width, grid.height);
    let n = grid.cells();
    let mut tmp = vec![0.0f32; n];
    let mut out = vec![0.0f32; n];
    for y in 0..h {
        let (row, t) = (&u[y * w..(y + 1) * w], &mut tmp[y * w..(y + 1) * w]);
        let (l, c, r) = (&row[..w - 2], &row[1..w - 1], &row[2..]);
        let ti = &mut t[1..w - 1];
        for i in 0..w - 2 {
            ti[i] = 0.25 * l[i] + 0.5 * c[i] + 0.25 * r[i];
        }
        t[0] = 0.5 * row[0] + 0.25 * row[1];
        t[w - 1] = 0.25 * row[w - 2] + 0.5 * row[w - 1];
    }
    {
        let (t, c, b) = (&tmp[..n - 2 * w], &tmp[w..n - w], &tmp[2 * w..]);
        let o = &mut out[w..n - w];
        for i in 0..n - 2 * w {
            o[i] = 0.25 * t[i] + 0.5 * c[i] + 0.25 * b[i];
        }
    }
    for x in 0..w {
        out[x] = 0.5 * tmp[x] + 0.25 * tmp[w + x];
        out[n - w + x] = 0.25 * tmp[n - 2 * w + x] + 0.5 * tmp[n - w + x];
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
}

/// The benchmark's map of `side` x `side` cells: [`tiled_scene`] with seed 1000.
pub fn bench_scene(side: usize) -> Scene {
    tiled_scene(side, side, 1000)
}

/// A `width` x `height` map (16..=512 a side) of rich 64 x 64 maps (`generate::rich_episode`,
/// seeds `seed`, `seed + 1`, ... one per tile) tiled up at their own resolution and cut to size,
/// so a larger map has more walls, not thicker ones. The goals are those of the central tile
/// that fall inside the map (heat has to travel around the walls of every other tile), else
/// those of the first tile, else the first free cell. Deterministic.
pub fn tiled_scene(width: usize, height: usize, seed: u64) -> Scene {
    use crate::params::SIZE;
    let grid = Grid::new(width, height).expect("sides in 16..=512");
    let (tx_n, ty_n) = (width.div_ceil(SIZE), height.div_ceil(SIZE));
    let centre = ((width / 2) / SIZE, (height / 2) / SIZE);
    let mut obstacle = vec![false; grid.cells()];
    let (mut goals, mut first) = (Vec::new(), Vec::new());
    let inside = |g: &[f32; 2]| g[0] < width as f32 && g[1] < height as f32;
    for ty in 0..ty_n {
        for tx in 0..tx_n {
            let tile = crate::generate::rich_episode(seed + (ty * tx_n + tx) as u64);
            let (ox, oy) = (tx * SIZE, ty * SIZE);
            for y in 0..SIZE.min(height - oy) {
                for x in 0..SIZE.min(width - ox) {
                    obstacle[grid.idx(ox + x, oy + y)] = tile.map.obstacles()[y * SIZE + x];
                }
            }
            let shifted: Vec<[f32; 2]> = tile.goals.iter().map(|g| [g[0] + ox as f32, g[1] + oy as f32]).filter(inside).collect();
            if (tx, ty) == centre {
                goals = shifted;
            } else if (tx, ty) == (0, 0) {
                first = shifted;
            }
        }
    }
    let map = Map::with_grid(grid, obstacle, crate::params::DILATION).expect("a valid mask");
    if goals.is_empty() {
        goals = first;
    }
    if goals.is_empty() {
        if let Some(c) = map.insulators().iter().position(|&i| !i) {
            goals.push(grid.centre(c));
        }
    }
    Scene::new(map, goals)
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::{mpsc, Arc};
    use std::time::Duration;

    #[test]
    fn the_barrier_holds_every_worker_until_all_arrive() {
        // Three workers, many rounds: at each crossing every worker has finished the round.
        let (parts, rounds) = (3usize, 2_000usize);
        let ex = Arc::new(Exchange::new(parts));
        let count = Arc::new(AtomicUsize::new(0));
        let (tx, rx) = mpsc::channel();
        for _ in 0..parts {
            let (ex, count, tx) = (ex.clone(), count.clone(), tx.clone());
            std::thread::spawn(move || {
                let mut ok = true;
                for r in 0..rounds {
                    count.fetch_add(1, Ordering::SeqCst);
                    ex.barrier.wait();
                    ok &= count.load(Ordering::SeqCst) >= (r + 1) * parts;
                    ex.barrier.wait();
                }
                let _ = tx.send(ok);
            });
        }
        for _ in 0..parts {
            assert_eq!(rx.recv_timeout(Duration::from_secs(60)), Ok(true));
        }
    }

    #[test]
    fn a_worker_that_panics_breaks_the_barrier_instead_of_leaving_the_others_waiting() {
        for waits_first in [true, false] {
            let ex = Arc::new(Exchange::new(2));
            let (tx, rx) = mpsc::channel();
            let waiter = {
                let ex = ex.clone();
                move || {
                    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| ex.barrier.wait()));
                    let _ = tx.send(r.is_err());
                }
            };
            let panicker = {
                let ex = ex.clone();
                move || {
                    let _abort = AbortOnPanic(&ex);
                    panic!("a worker's bug");
                }
            };
            if waits_first {
                std::thread::spawn(waiter);
                std::thread::sleep(Duration::from_millis(50));
                assert!(std::thread::spawn(panicker).join().is_err());
            } else {
                assert!(std::thread::spawn(panicker).join().is_err());
                std::thread::spawn(waiter);
            }
            assert_eq!(rx.recv_timeout(Duration::from_secs(60)), Ok(true), "waits first: {waits_first}");
        }
    }
}
