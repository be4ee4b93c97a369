//! The Chebyshev recurrence `T_k = 2 A T_{k-1} - T_{k-2}` for all levels at once, and its
//! parallel part: on large maps the flat grid is cut into bands of cells, one worker each
//! ([`Job`]), which run a block of sweeps each at the same time and then copy their edges into
//! their neighbours' halos ([`exchange_halos`]). The levels are the one-worker levels bit for
//! bit, on any grid and with any number of workers.
//!
//! The blocks of all bands run on rayon's pool (`par_iter_mut`, a fork and a join per block of
//! 16 sweeps, about 40 blocks a solve), and the halo copy runs between blocks on the caller's
//! thread, so the workers share no lock and no barrier, and a panic in one reaches the caller.
//! Against a pool of its own threads meeting at a spin barrier after each block (spinning 2,000
//! times before sleeping), in one binary, the two interleaved with one worker, 15 to 31 runs each
//! on the benchmark maps (`evaluation::bench_maps::bench_scene`) in four rounds on the 2-core machine beside other
//! jobs (load 2 to 3), the fork-join's time over the spin pool's is 0.95 / 1.22 / 1.05 / 0.86 at
//! 256 x 256 and 0.92 / 1.03 / 0.97 / 0.81 at 512 x 512 (two workers; 0.72 / 0.96 / 1.15 / 1.35
//! at 128 x 128 forced to two): a hand-written pool does not pay. The comparison is
//! `cargo run --release --example pool_compare -- 31` at commit fc8cf82, which also checks that
//! both give the one-worker levels bit for bit.

use super::isa::Isa;
#[cfg(target_arch = "x86_64")]
use super::stencil::Fused;
use super::stencil::{first_sweep, sweep_levels, Aligned, Arith, Linked, Plain, Plan, Stencil, Uniform, LANES};
use super::SolverOptions;
use crate::method::map::Grid;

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
/// both ends) and keeps private copies of T_k and T_{k-1} for the whole map ([`Sweeps`]), valid
/// on its own cells plus a halo of `(block + 1) (w + LANES)` cells, rounded up to whole blocks
/// ([`halo_cells`]), on each side that has a neighbour. A block of sweeps shrinks the valid part
/// by `w + LANES` cells per sweep (a stencil reaches `w` cells in the flat grid, and the ends are
/// rounded to whole blocks), so after a block its own cells are still exact; then the halos are
/// refreshed from the neighbours ([`exchange_halos`]).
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
}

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
        if (self.opts.pair && k.is_multiple_of(4)) || (!self.opts.pair && k.is_multiple_of(2)) {
            for (level, c) in self.coeffs.iter().enumerate().filter(|(_, c)| q < c.len()) {
                st.terms.push(if self.opts.pair { (level, c[q - 1], c[q]) } else { (level, 0.0, c[q]) });
            }
        }
        let (cur, prev) = if k.is_multiple_of(2) { (&st.odd, &mut st.even) } else { (&st.even, &mut st.odd) };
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

/// The bands' recurrences, block by block: the next block of every band ([`run_block`]), then
/// the halo exchange.
fn run_bands(bands: &mut [(Job, Sweeps)], isa: Isa) {
    let k_end = bands[0].0.k_end;
    loop {
        run_block(bands, isa);
        if bands[0].1.done >= k_end {
            return;
        }
        exchange_halos(bands);
    }
}

/// The next block of sweeps of every band: all at once on rayon's pool, or on the caller's
/// thread when there is one band (and always on wasm, which has one).
fn run_block(bands: &mut [(Job, Sweeps)], isa: Isa) {
    #[cfg(not(target_arch = "wasm32"))]
    if bands.len() > 1 {
        use rayon::prelude::*;
        bands.par_iter_mut().for_each(|(job, st)| isa.run(job, st));
        return;
    }
    bands.iter_mut().for_each(|(job, st)| isa.run(job, st));
}

impl Isa {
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

/// The Chebyshev recurrence for the levels whose coefficients are `coeffs`, T_k written over
/// T_{k-2} (two buffers), in chunks of C > w cells and a wavefront of `block` sweeps: at front f,
/// sweep k0 + 1 + j updates chunk f - j, which needs sweep k0 + j on chunks f - j - 1 ..= f - j + 1
/// (done) and sweep k0 + j - 1 on chunk f - j (still in the buffer it overwrites), so the chunks
/// in flight stay in cache. `coeffs[l][j]` is level l's coefficient of T_{2j}; with `pair` each
/// level's list has odd length. With `threads` > 1 the map is cut into bands, one worker each.
pub(super) fn recurrence(plan: &Plan, u0: &[f32], coeffs: &[Vec<f32>], opts: &SolverOptions) -> Vec<Vec<f32>> {
    let mut out: Vec<Aligned> = coeffs.iter().map(|_| Aligned::zeros(plan.w * plan.h)).collect();
    recurrence_into(plan, u0, coeffs, opts, &mut out);
    out.into_iter().map(Aligned::into_vec).collect()
}

/// [`recurrence`] into `out` (one zeroed buffer per level).
fn recurrence_into(plan: &Plan, u0: &[f32], coeffs: &[Vec<f32>], opts: &SolverOptions, out: &mut [Aligned]) {
    let (w, h) = (plan.w, plan.h);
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
    let bounds = band_bounds(parts(opts, w, h), w * h);
    let mut bands: Vec<(Job, Sweeps)> = split_levels(out, &bounds)
        .into_iter()
        .zip(bounds.windows(2))
        .map(|(accs, own)| {
            let job = Job { plan, coeffs, opts, u0, goal_rows: (g_lo, g_hi), k_end, own: (own[0], own[1]), accs };
            let st = job.sweeps();
            (job, st)
        })
        .collect();
    run_bands(&mut bands, Isa::detect(opts.simd));
}

/// The cells where the bands of `parts` workers on `n` cells start, and `n`: multiples of
/// [`LANES`] but the last.
fn band_bounds(parts: usize, n: usize) -> Vec<usize> {
    (0..=parts).map(|t| if t == parts { n } else { t * n / parts / LANES * LANES }).collect()
}

/// Each level of `out` cut at `bounds` into the workers' own cells: entry t holds worker t's
/// part of every level.
fn split_levels<'a>(out: &'a mut [Aligned], bounds: &[usize]) -> Vec<Vec<&'a mut [f32]>> {
    let mut shares: Vec<Vec<&mut [f32]>> = (1..bounds.len()).map(|_| Vec::new()).collect();
    for level in out.iter_mut() {
        let mut rest = &mut level[..];
        for (t, share) in shares.iter_mut().enumerate() {
            let (mine, tail) = rest.split_at_mut(bounds[t + 1] - bounds[t]);
            share.push(mine);
            rest = tail;
        }
    }
    shares
}

/// The halo of a worker on a map `w` cells wide ([`Job`]): `(block + 1) (w + LANES)` cells,
/// rounded up to whole blocks of [`LANES`]. The rounding matters when `w` is not a multiple of
/// [`LANES`]: the valid cells of a worker start `halo` cells before its own (a multiple of
/// [`LANES`]), and the chunks of its wavefront start there, so an unaligned halo would cut the
/// sweeps between blocks.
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

/// Maps of at least this many cells are solved by several workers when
/// [`SolverOptions::threads`] is 0 (smaller ones: the halos and the meetings cost more than the
/// second core brings; 128 x 128 is slower with two).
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
