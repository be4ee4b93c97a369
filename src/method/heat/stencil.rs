//! One explicit step of the scheme as the sweeps apply it: the [`Plan`] of a map (one
//! coefficient per cell, or a weight per link on the coarse grid), the aligned buffers, and the
//! blocked, vectorised sweeps of the Chebyshev recurrence `o = 2 A t - o` with the levels'
//! accumulations in the same pass.

use crate::method::map::{Grid, Map};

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
/// ([`super::coarse`]), whose links conduct unequally.
pub(super) struct Plan {
    pub(super) w: usize,
    pub(super) h: usize,
    pub(super) d: Aligned,
    pub(super) links: Option<Links>,
    spans: Vec<(usize, usize)>,
}

/// The weights of a symmetric five-point step, `2 (A t)_c = d_c t_c + e_c t_{c+1} + e_{c-1}
/// t_{c-1} + s_c t_{c+w} + s_{c-w} t_{c-w}`: `e_c` is the weight of the link from c to its right
/// neighbour, `s_c` of the link to the cell below (both 0 at an insulator).
pub(super) struct Links {
    pub(super) e: Aligned,
    pub(super) s: Aligned,
}

impl Plan {
    pub(super) fn new(map: &Map, gap: usize) -> Plan {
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
    pub(super) fn from_weights(grid: Grid, d: Vec<f32>, links: Option<(Vec<f32>, Vec<f32>)>, gap: usize) -> Plan {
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
    pub(super) fn steps(&self, u: &[f32], n: usize) -> Vec<f32> {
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
    pub(super) fn pieces(&self, a: usize, b: usize, out: &mut Vec<(usize, usize)>) {
        out.clear();
        let first = self.spans.partition_point(|s| s.1 <= a);
        out.extend(self.spans[first..].iter().take_while(|s| s.0 < b).map(|s| (s.0.max(a), s.1.min(b))));
    }
}

/// `a * b + c`, fused where the instruction set has it (the x86_64 AVX2 / AVX-512 paths) and
/// plain elsewhere (a fused multiply-add without the instruction is a slow library call).
pub(super) trait Arith {
    fn madd(a: f32, b: f32, c: f32) -> f32;
}

#[cfg(target_arch = "x86_64")]
pub(super) struct Fused;
#[cfg(target_arch = "x86_64")]
impl Arith for Fused {
    #[inline(always)]
    fn madd(a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
}

pub(super) struct Plain;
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
pub(super) const LANES: usize = 16;

/// Bytes of a cache line, and of an AVX-512 vector.
const LINE: usize = 64;

/// Cells whose first one starts a cache line ([`LINE`]): a `Vec` with one block's slack, used
/// from its first aligned element. The sweeps' blocks of [`LANES`] cells then fill whole cache
/// lines (a large `Vec<f32>` from glibc's allocator starts 16 bytes into a line, or wherever
/// its heap puts it, so every 64-byte load and store of a block could straddle two lines).
pub(super) struct Aligned {
    raw: Vec<f32>,
    off: usize,
    len: usize,
}

impl Aligned {
    pub(super) fn zeros(len: usize) -> Aligned {
        let raw = vec![0.0f32; len + LINE / 4];
        // An f32 is 4-byte aligned, so this is 0..=15 elements.
        let off = (LINE - raw.as_ptr() as usize % LINE) % LINE / 4;
        Aligned { raw, off, len }
    }

    /// The cells as a plain `Vec` (moved to the front of the allocation, no copy elsewhere).
    pub(super) fn into_vec(self) -> Vec<f32> {
        let Aligned { mut raw, off, len } = self;
        raw.copy_within(off..off + len, 0);
        raw.truncate(len);
        raw
    }

    pub(super) fn from_slice(v: &[f32]) -> Aligned {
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
pub(super) trait Stencil: Copy {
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
pub(super) struct Uniform<'a> {
    pub(super) d: &'a [f32],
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
pub(super) struct Linked<'a> {
    pub(super) d: &'a [f32],
    pub(super) e: &'a [f32],
    pub(super) s: &'a [f32],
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
pub(super) fn sweep_levels<F: Arith, K: Stencil>(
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
pub(super) fn first_sweep<K: Stencil>(k: K, t: &[f32], o: &mut [f32], w: usize, pieces: &[(usize, usize)]) {
    for &(a, b) in pieces {
        for (i, o) in o.iter_mut().enumerate().take(b).skip(a) {
            *o = k.apply_at(t, i, w);
        }
    }
}
