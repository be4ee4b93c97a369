//! Cropping and resampling an occupancy grid to a size the planner takes.

use super::{option, ImportError, Occupancy, Pool, OUT_SIDES};

/// The part of `occ` at (x, y) of w x h cells.
pub fn crop(occ: &Occupancy, x: usize, y: usize, w: usize, h: usize) -> Result<Occupancy, ImportError> {
    if w == 0 || h == 0 {
        return Err(option("--crop", format!("the crop is {w} x {h}, it must not be empty")));
    }
    if x.checked_add(w).is_none_or(|r| r > occ.width) || y.checked_add(h).is_none_or(|b| b > occ.height) {
        return Err(option("--crop", format!("{x},{y},{w},{h} reaches past the map, which is {} x {}", occ.width, occ.height)));
    }
    if !occ.is_consistent() {
        return Err(option("--crop", "the map's mask does not match its size".to_string()));
    }
    let obstacle = (y..y + h).flat_map(|r| occ.obstacle[r * occ.width + x..r * occ.width + x + w].iter().copied()).collect();
    Ok(Occupancy { width: w, height: h, obstacle, cell_m: occ.cell_m })
}

/// The size a resampled map should have.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Exactly W x H cells (`--size WxH`).
    Cells(usize, usize),
    /// The longer side N cells, the aspect ratio kept (`--size N`).
    Longest(usize),
    /// Cells of this many metres (`--cell-m`); needs the source's cell size.
    CellM(f32),
}

/// The output size for a target; each side must be in [`OUT_SIDES`].
pub fn target_size(occ: &Occupancy, target: Target) -> Result<(usize, usize), ImportError> {
    let (w, h) = (occ.width.max(1) as f64, occ.height.max(1) as f64);
    let (opt, size) = match target {
        Target::Cells(a, b) => ("--size", (a, b)),
        Target::Longest(n) => {
            let short = |s: f64, l: f64| ((s * n as f64 / l).round() as usize).max(1);
            ("--size", if w >= h { (n, short(h, w)) } else { (short(w, h), n) })
        }
        Target::CellM(c) => {
            let Some(src) = occ.cell_m else {
                return Err(option("--cell-m", "the map has no cell size in metres (only ROS maps have one); use --size"));
            };
            if !(c.is_finite() && c > 0.0) {
                return Err(option("--cell-m", format!("must be a positive number of metres, got {c}")));
            }
            let f = src as f64 / c as f64;
            let side = |s: f64| ((s * f).round().min(1e9) as usize).max(1);
            ("--cell-m", (side(w), side(h)))
        }
    };
    if !OUT_SIDES.contains(&size.0) || !OUT_SIDES.contains(&size.1) {
        return Err(option(
            opt,
            format!("the map would be {} x {} cells; each side must be in {}..={}", size.0, size.1, OUT_SIDES.start(), OUT_SIDES.end()),
        ));
    }
    Ok(size)
}

/// Source pixels [lo, hi) under output cell `i` of `n` along a side of `len` pixels: every
/// pixel the cell overlaps.
#[inline]
fn span(i: usize, n: usize, len: usize) -> (usize, usize) {
    (i * len / n, ((i + 1) * len).div_ceil(n).min(len))
}

/// The output cell whose area holds the centre of source pixel `x` (of `len`, `n` cells).
#[inline]
fn home(x: usize, len: usize, n: usize) -> usize {
    ((2 * x + 1) * n / (2 * len)).min(n - 1)
}

/// Resample `occ` to `out_w` x `out_h` cells with the pooling rule. A cell's sources are the
/// pixels its area overlaps; [`Pool::Any`] therefore never loses an obstacle, and the same size
/// is the identity under every rule. The cell size in metres scales with the mean of the two
/// scale factors.
pub fn resample(occ: &Occupancy, out_w: usize, out_h: usize, pool: Pool) -> Occupancy {
    let cell_m = occ.cell_m.map(|c| c * ((occ.width as f32 / out_w.max(1) as f32) + (occ.height as f32 / out_h.max(1) as f32)) / 2.0);
    if !occ.is_consistent() || out_w == 0 || out_h == 0 {
        return Occupancy { width: out_w, height: out_h, obstacle: vec![false; out_w * out_h], cell_m };
    }
    let (w, h) = (occ.width, occ.height);
    let mut obstacle = Vec::with_capacity(out_w * out_h);
    for j in 0..out_h {
        let (y0, y1) = span(j, out_h, h);
        for i in 0..out_w {
            let (x0, x1) = span(i, out_w, w);
            let rows = || (y0..y1).map(|y| &occ.obstacle[y * w + x0..y * w + x1]);
            obstacle.push(match pool {
                Pool::Any => rows().any(|r| r.contains(&true)),
                Pool::Majority => {
                    let hits: usize = rows().map(|r| r.iter().filter(|&&b| b).count()).sum();
                    2 * hits >= (x1 - x0) * (y1 - y0)
                }
                Pool::Nearest => occ.obstacle[((2 * j + 1) * h / (2 * out_h)) * w + (2 * i + 1) * w / (2 * out_w)],
            });
        }
    }
    Occupancy { width: out_w, height: out_h, obstacle, cell_m }
}

/// How a resampling changed the map: the source's free pixels whose centre lies in an obstacle
/// cell of `out` (closed), and its obstacle pixels whose centre lies in a free cell (opened;
/// `out` covers the same area as `src`). [`Pool::Any`] opens nothing; majority and nearest
/// pooling erase walls thinner than a cell, which can join what the source keeps apart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resampled {
    /// Free pixels of the source.
    pub source_free: usize,
    /// Of those, the ones under obstacle cells of the output.
    pub closed: usize,
    /// closed / source_free (0 when the source has no free pixel).
    pub fraction: f64,
    /// Obstacle pixels of the source.
    pub source_obstacles: usize,
    /// Of those, the ones under free cells of the output.
    pub opened: usize,
    /// opened / source_obstacles (0 when the source has no obstacle pixel).
    pub opened_fraction: f64,
}

/// What resampling `src` to `out` closed and opened ([`Resampled`]).
pub fn compare_resampled(src: &Occupancy, out: &Occupancy) -> Resampled {
    let (mut source_free, mut closed, mut source_obstacles, mut opened) = (0, 0, 0, 0);
    if src.is_consistent() && out.is_consistent() {
        let cols: Vec<usize> = (0..src.width).map(|x| home(x, src.width, out.width)).collect();
        for y in 0..src.height {
            let row = home(y, src.height, out.height) * out.width;
            for (x, &col) in cols.iter().enumerate() {
                let now = out.obstacle[row + col] as usize;
                if src.obstacle[y * src.width + x] {
                    source_obstacles += 1;
                    opened += 1 - now;
                } else {
                    source_free += 1;
                    closed += now;
                }
            }
        }
    }
    let share = |part: usize, whole: usize| if whole == 0 { 0.0 } else { part as f64 / whole as f64 };
    Resampled {
        source_free,
        closed,
        fraction: share(closed, source_free),
        source_obstacles,
        opened,
        opened_fraction: share(opened, source_obstacles),
    }
}

/// Above this share of the source's obstacle pixels erased by the resampling, the import warns
/// that walls may have vanished. Measured on the sample maps: majority pooling by 4 erases all
/// of a maze's 1 px walls and 99% of 16room_000's; majority and nearest pooling of the game maps
/// and the warehouse at 128 and 256 erase at most 2% (their walls are thick, only corners go).
pub const OPENED_WARNING: f64 = 0.05;
