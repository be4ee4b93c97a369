//! The Chebyshev expansion of the matrix power `A^n` (`docs/method.md` §3): `x^n = 2^(1-n)
//! sum_k binom(n, (n-k)/2) T_k(x)` exactly, for even n only the even T_k, and the binomial
//! coefficients fall off like a Gaussian of std sqrt(n), so about 5.6 sqrt(n) terms give the power
//! to 1e-9. Here are the coefficients and their truncation per level.

use super::SolverOptions;
use crate::method::map::Map;
use crate::params::LEVELS;

/// Chebyshev coefficients below this fraction of a level's largest are dropped (levels narrower
/// than half the map: their heat has tails down to the log floor, and 1e-8 already moves the
/// score there by a percent).
pub const CHEB_TOL: f64 = 1e-10;
/// The same for the levels whose std is at least half the map's longer side. Their heat fills
/// its component, far above the log floor, and the f32 rounding of the recurrence (about 2e-5 of
/// the peak) is larger than what 1e-6 drops; it saves a fifth of the sweeps.
pub const CHEB_TOL_WIDE: f64 = 1e-6;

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

/// The level coefficients of a map, as the recurrence uses them (f32; with `pair`, padded with
/// a zero to odd length so that terms come in pairs).
pub(super) fn level_coefficients(map: &Map, opts: &SolverOptions) -> Vec<Vec<f32>> {
    (0..LEVELS).map(|i| coefficients_f32(map.scale().level_steps(i), level_tol(map, i, opts), opts.pair)).collect()
}

/// The coefficient tolerance of level `i`: `opts.wide_tol` if its std is at least half the
/// map's longer side, else `opts.tol`.
pub(super) fn level_tol(map: &Map, i: usize, opts: &SolverOptions) -> f64 {
    let longer = map.grid().width.max(map.grid().height);
    if 2 * map.scale().level_n(i) >= longer {
        opts.wide_tol
    } else {
        opts.tol
    }
}

/// The coefficients of `A^steps` as the recurrence uses them: f32, and with `pair` padded with
/// a zero to odd length so that terms come in pairs.
pub(super) fn coefficients_f32(steps: usize, tol: f64, pair: bool) -> Vec<f32> {
    let mut c: Vec<f32> = power_coefficients_tol(steps, tol).iter().map(|&c| c as f32).collect();
    if pair && c.len().is_multiple_of(2) {
        c.push(0.0);
    }
    c
}
