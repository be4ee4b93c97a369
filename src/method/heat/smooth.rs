//! The 3 x 3 Gaussian smoothing of the raw heat ([1 2 1] / 4 in x and in y, zero outside the
//! image), which the score is taken of.

use super::isa::{Isa, Simd};
use crate::method::map::Grid;

/// [`smooth3`] of every level, with the widest instruction set the CPU has.
pub(super) fn smooth_levels(grid: Grid, raw: &[Vec<f32>]) -> Vec<Vec<f32>> {
    match Isa::detect(Simd::Best) {
        // SAFETY: `detect` saw the features these functions are compiled for.
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => unsafe { smooth_avx512(grid, raw) },
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => unsafe { smooth_avx2(grid, raw) },
        Isa::Baseline => raw.iter().map(|u| smooth3(grid, u)).collect(),
    }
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
