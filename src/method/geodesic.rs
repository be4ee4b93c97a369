//! Geodesic distances through the free space, and the far field: where a level's heat is below
//! what the solver resolves, the score of the heat kernel's own far-field limit, taken along the
//! geodesic distance to the goals.
//!
//! Two distances: [`shortest_paths`] (Dijkstra with 16 move directions, one goal: the
//! behaviour-cloning expert's paths, whose directions must be good to 14 degrees) and
//! [`distance`] (8 directions with Dial's bucket queue, any number of goals, linear time: the far
//! field, which every exact field and every re-plan of the page computes; [`distance_from`] is
//! the same from source cells through a given insulator mask, which the learned field's
//! far-field head reads from the image).
//!
//! The solver's f32 heat carries rounding of about 2e-5 of a level's peak, and the score takes
//! the log of the heat floored at [`crate::params::LOG_FLOOR`] of its mass. Along a route a few
//! sigma longer than a level's std (a maze at 256 x 256 and larger, `docs/method.md` §4a) the heat
//! is rounding noise and the floor: its log-gradient is zero or points anywhere, and particles
//! there wander. The heat kernel itself still has a direction there: by Varadhan's formula its log
//! tends to `-d^2 / (2 sigma^2)` far from the source, `d` the geodesic distance through the free
//! space, so its score tends to `-(d / sigma^2) grad d`, along the shortest route to the nearest
//! goal. [`far_field`] puts that limit in the cells where the heat is unresolved and leaves the
//! solved score everywhere else; [`far_field_by_route`], for a field without heat (the learned
//! one), where the route is longer than a few of the level's std.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::method::map::{Grid, Map};
use crate::params::{LEVELS, LOG_FLOOR};

/// A cell's heat is resolved when it is at least this fraction of its level's peak (five times
/// the solver's rounding) and above the score's log floor.
pub const RESOLVED: f32 = 1e-4;

/// Shortest-path lengths (px) from every non-insulating cell to one `goal` over the 16-direction
/// moves of [`moves`], without corner cutting (the behaviour-cloning expert's paths and the
/// import's goal placement; slower than [`distance`], within 2.8% of the Euclidean length);
/// `f32::INFINITY` where the goal cannot be reached (and in insulators).
pub fn shortest_paths(map: &Map, goal: [f32; 2]) -> Vec<f32> {
    let ins = map.insulators();
    let grid = map.grid();
    let mut dist = vec![f32::INFINITY; grid.cells()];
    let Some((gx, gy)) = grid.cell_of(goal) else { return dist };
    let g = grid.idx(gx, gy);
    if ins[g] {
        return dist;
    }
    #[derive(PartialEq)]
    struct Item(f32, usize);
    impl Eq for Item {}
    impl PartialOrd for Item {
        fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Item {
        fn cmp(&self, o: &Self) -> Ordering {
            o.0.total_cmp(&self.0) // min-heap
        }
    }
    dist[g] = 0.0;
    let mut heap = BinaryHeap::from([Item(0.0, g)]);
    while let Some(Item(d, c)) = heap.pop() {
        if d > dist[c] {
            continue;
        }
        for (n, w) in moves(grid, ins, c) {
            let nd = d + w;
            if nd < dist[n] {
                dist[n] = nd;
                heap.push(Item(nd, n));
            }
        }
    }
    dist
}

/// The moves out of cell `c` between non-insulating cells, with their lengths: the 8
/// neighbours and the 8 knight moves (16 directions, so that shortest paths leave a cell within
/// 14 degrees of the straight line and ties between equally short paths are rare). A move needs
/// the cells it brushes free: both orthogonal cells of a diagonal, both cells beside the middle
/// of a knight move (no corner cutting).
pub fn moves(grid: Grid, ins: &[bool], c: usize) -> impl Iterator<Item = (usize, f32)> + '_ {
    let (x, y) = (grid.xy(c).0 as i64, grid.xy(c).1 as i64);
    let free = move |dx: i64, dy: i64| {
        let (nx, ny) = (x + dx, y + dy);
        (0..grid.width as i64).contains(&nx) && (0..grid.height as i64).contains(&ny) && !ins[grid.idx(nx as usize, ny as usize)]
    };
    const MOVES: [(i64, i64); 16] = [
        (-1, 0),
        (1, 0),
        (0, -1),
        (0, 1),
        (-1, -1),
        (1, -1),
        (-1, 1),
        (1, 1),
        (1, 2),
        (2, 1),
        (-1, 2),
        (-2, 1),
        (1, -2),
        (2, -1),
        (-1, -2),
        (-2, -1),
    ];
    MOVES.into_iter().filter_map(move |(dx, dy)| {
        let brushed = match (dx.abs(), dy.abs()) {
            (1, 1) => free(dx, 0) && free(0, dy),
            (1, 2) => free(0, dy / 2) && free(dx, dy / 2),
            (2, 1) => free(dx / 2, 0) && free(dx / 2, dy),
            _ => true,
        };
        (free(dx, dy) && brushed).then(|| (grid.idx((x + dx) as usize, (y + dy) as usize), ((dx * dx + dy * dy) as f32).sqrt()))
    })
}

/// Geodesic distance (px) from the goals to every free cell, through the non-insulating cells:
/// the 8-neighbour grid with chamfer weights 5 and 7 (steps of 1 px and 1.4 px; in open space
/// within 8% of the Euclidean length, and what the far field needs, the direction along a
/// route, is exact in a corridor), diagonal steps only between two free orthogonal neighbours,
/// so never across an insulator's corner. Dial's bucket queue makes it linear in
/// the cells. `f32::INFINITY` where no goal is reached and in insulators; a goal in an
/// insulator is not a source.
pub fn distance(map: &Map, goals: &[[f32; 2]]) -> Vec<f32> {
    let grid = map.grid();
    let sources: Vec<usize> = goals.iter().filter_map(|&g| grid.cell_of(g)).map(|(x, y)| grid.idx(x, y)).collect();
    distance_from(grid, map.insulators(), &sources)
}

/// [`distance`] from the source cells `sources` through the cells that `ins` does not mark:
/// the same moves and chamfer steps. `ins` must mark the grid's outermost ring (a map's
/// insulators always hold its two-cell frame); a source in an insulator is none.
pub fn distance_from(grid: Grid, ins: &[bool], sources: &[usize]) -> Vec<f32> {
    let (w, n) = (grid.width, grid.cells());
    assert_eq!(ins.len(), n, "distance_from: one insulator flag per cell");
    const UNSEEN: u32 = u32::MAX;
    let mut d = vec![UNSEEN; n];
    // Dial's algorithm: bucket b % 8 holds the cells at distance b (steps are at most 7).
    let mut buckets: [Vec<u32>; 8] = Default::default();
    for &c in sources {
        if !ins[c] && d[c] != 0 {
            d[c] = 0;
            buckets[0].push(c as u32);
        }
    }
    let mut pending = buckets[0].len();
    let mut b = 0u32;
    while pending > 0 {
        let slot = (b % 8) as usize;
        while let Some(c) = buckets[slot].pop() {
            pending -= 1;
            let c = c as usize;
            if d[c] != b {
                continue; // a stale entry: reached sooner by another route
            }
            // The outermost ring is insulating, so a free cell's eight neighbours exist.
            let free = |k: usize| !ins[k];
            let steps = [
                (c + 1, 5, c, c),
                (c - 1, 5, c, c),
                (c + w, 5, c, c),
                (c - w, 5, c, c),
                (c + w + 1, 7, c + 1, c + w),
                (c + w - 1, 7, c - 1, c + w),
                (c - w + 1, 7, c + 1, c - w),
                (c - w - 1, 7, c - 1, c - w),
            ];
            for (k, step, a, e) in steps {
                if !free(k) || !free(a) || !free(e) {
                    continue;
                }
                let nd = b + step;
                if nd < d[k] {
                    d[k] = nd;
                    buckets[(nd % 8) as usize].push(k as u32);
                    pending += 1;
                }
            }
        }
        b += 1;
    }
    d.iter().map(|&v| if v == UNSEEN { f32::INFINITY } else { v as f32 / 5.0 }).collect()
}

const NEIGHBOURS: [(isize, isize); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)];

/// The unit direction of steepest descent of `d` at a free cell: central differences where both
/// neighbours along an axis are reached, one-sided where one is, and, where the differences
/// cancel (a ridge between two routes), the step to the nearest of the eight neighbours.
pub fn descent(grid: Grid, d: &[f32], c: usize) -> [f32; 2] {
    let w = grid.width;
    let (x, y) = grid.xy(c);
    let at = |x: usize, y: usize| d[grid.idx(x, y)];
    let axis = |lo: f32, hi: f32, mid: f32| match (lo.is_finite(), hi.is_finite()) {
        (true, true) => 0.5 * (hi - lo),
        (true, false) => mid - lo,
        (false, true) => hi - mid,
        (false, false) => 0.0,
    };
    let inside = x > 0 && y > 0 && x + 1 < w && y + 1 < grid.height;
    if !inside {
        return [0.0, 0.0];
    }
    let g = [axis(at(x - 1, y), at(x + 1, y), d[c]), axis(at(x, y - 1), at(x, y + 1), d[c])];
    let len = (g[0] * g[0] + g[1] * g[1]).sqrt();
    if len > 1e-3 {
        return [-g[0] / len, -g[1] / len];
    }
    let mut best = (d[c], [0.0, 0.0]);
    for (dx, dy) in NEIGHBOURS {
        let v = at((x as isize + dx) as usize, (y as isize + dy) as usize);
        if v < best.0 {
            let l = ((dx * dx + dy * dy) as f32).sqrt();
            best = (v, [dx as f32 / l, dy as f32 / l]);
        }
    }
    best.1
}

/// Replace the score of level `level` by the far-field limit `(d / sigma^2)` times the descent
/// direction wherever that level's (smoothed) heat `u` is unresolved ([`RESOLVED`] of its peak,
/// or under ten times the log floor of its mass) and a goal is reached. `reach` is `d` times the
/// descent direction, per cell, and `reached` says where `d` is finite ([`complete`]).
/// Returns how many cells it set.
pub fn far_field(map: &Map, reach: &[[f32; 2]], reached: &[bool], level: usize, u: &[f32], score: &mut [[f32; 2]]) -> usize {
    let sigma = map.scale().sigma_px(level);
    let floor = unresolved_below(u);
    let inv = 1.0 / (sigma * sigma);
    let mut set = 0;
    for (((s, &r), &v), &ok) in score.iter_mut().zip(reach).zip(u).zip(reached) {
        if ok && v < floor {
            *s = [inv * r[0], inv * r[1]];
            set += 1;
        }
    }
    set
}

/// The heat below which a level's cells are unresolved: [`RESOLVED`] of its peak, or ten times
/// the log floor of its mass, whichever is larger.
pub fn unresolved_below(u: &[f32]) -> f32 {
    let (peak, total) = peak_and_total(u);
    (RESOLVED * peak).max(10.0 * LOG_FLOOR * total)
}

/// The largest value and the sum (eight lanes, so that the loop vectorises).
fn peak_and_total(u: &[f32]) -> (f32, f32) {
    let (mut p, mut t) = ([0.0f32; 8], [0.0f32; 8]);
    let chunks = u.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            p[k] = p[k].max(c[k]);
            t[k] += c[k];
        }
    }
    let peak = rest.iter().fold(p.iter().fold(0.0f32, |a, &b| a.max(b)), |a, &b| a.max(b));
    (peak, t.iter().sum::<f32>() + rest.iter().sum::<f32>())
}

/// [`far_field`] on every level of a score grid, for the scene's goals.
pub fn complete(map: &Map, goals: &[[f32; 2]], heat: &crate::method::heat::HeatLevels, fields: &mut crate::method::score::ScoreGrid) {
    let d = distance(map, goals);
    let (reach, reached) = reach_of(map.grid(), &d);
    for i in 0..LEVELS {
        far_field(map, &reach, &reached, i, heat.smoothed(i), fields.level_mut(i));
    }
}

/// `d` times its descent direction per cell ([`descent`]; zero where `d` is infinite), and
/// where `d` is finite.
fn reach_of(grid: Grid, d: &[f32]) -> (Vec<[f32; 2]>, Vec<bool>) {
    let reached: Vec<bool> = d.iter().map(|v| v.is_finite()).collect();
    let reach = (0..grid.cells())
        .map(|c| {
            if !reached[c] {
                return [0.0, 0.0];
            }
            let g = descent(grid, d, c);
            [d[c] * g[0], d[c] * g[1]]
        })
        .collect();
    (reach, reached)
}

/// The far field without the heat: on every level i, wherever the route to the nearest source
/// cell is longer than `route_sigmas` times the level's std, the score becomes the far-field
/// limit `(d / sigma_i^2)` times the descent direction (as [`far_field`]); elsewhere, and
/// where no source is reached, `fields` keeps its own. The learned field's far-field head
/// ([`crate::learned::model::far`]) runs it on the insulators and goals it reads from the image, with
/// [`crate::params::FAR_ROUTE_SIGMAS`]. Returns how many cells it set, over all levels.
pub fn far_field_by_route(ins: &[bool], sources: &[usize], route_sigmas: f32, fields: &mut crate::method::score::ScoreGrid) -> usize {
    let grid = fields.grid();
    let d = distance_from(grid, ins, sources);
    let (reach, _) = reach_of(grid, &d);
    let mut set = 0;
    for i in 0..LEVELS {
        let sigma = grid.scale().sigma_px(i);
        let (beyond, inv) = (route_sigmas * sigma, 1.0 / (sigma * sigma));
        for ((s, r), &dc) in fields.level_mut(i).iter_mut().zip(&reach).zip(&d) {
            if dc.is_finite() && dc > beyond {
                *s = [inv * r[0], inv * r[1]];
                set += 1;
            }
        }
    }
    set
}
