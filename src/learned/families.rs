//! Map families the paper never trained on: the maps people draw when they test a
//! planner. Every family is a seeded generator like the paper's settings, so
//! `heatplan eval --settings maze,rooms,...` measures the learned and the exact field on the same
//! episodes, and training can mix them in.
//!
//! | family | what it draws |
//! |---|---|
//! | `maze` | a perfect maze (one route between any two cells), corridors 6-12 px, walls 1-4 px |
//! | `maze-loops` | the same with 10-30 % of the inner walls removed (several routes) |
//! | `rooms` | a grid of 2 x 2 to 4 x 4 rooms, walls 1-3 px, joined by doors of 3-6 px |
//! | `serpentine` | one corridor folding back and forth across the map |
//! | `spiral` | nested rings, each open on one side: the route winds to the centre |
//! | `corridor` | a single long S / U corridor carved out of solid obstacle |
//! | `strokes` | many freehand strokes (thin walls of any shape) |
//! | `clutter` | dozens of small discs and boxes |
//! | `sealed` | rooms with doors, one room without any: its goal is unreachable |
//! | `edge` | clutter whose first goal is 3.5-6.4 px from the map's edge, where no other setting puts one (evaluation only) |
//!
//! Every map has 1-4 goals; the first is in the largest free component, the others anywhere
//! free (so some fall in closed-off pockets), except in `sealed`, where one goal is always in
//! the doorless room. Training draws from the first nine ([`Family::TRAINED`]): `edge` measures
//! goals beyond the training range (`train --shift-share` is what reaches them).

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::learned::generate::{self, draw_stroke, int, largest_component, sample_goal, segment_dist2, shuffle, Mask, Stroke, Where};
use crate::method::map::{Grid as MapGrid, Scene, Starts};
use crate::params::SIZE;

/// One family of maps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Family {
    Maze,
    MazeLoops,
    Rooms,
    Serpentine,
    Spiral,
    Corridor,
    Strokes,
    Clutter,
    Sealed,
    Edge,
}

impl Family {
    /// Every family with its name, in reporting order (the one name table).
    pub const NAMED: [(Family, &'static str); 10] = [
        (Family::Maze, "maze"),
        (Family::MazeLoops, "maze-loops"),
        (Family::Rooms, "rooms"),
        (Family::Serpentine, "serpentine"),
        (Family::Spiral, "spiral"),
        (Family::Corridor, "corridor"),
        (Family::Strokes, "strokes"),
        (Family::Clutter, "clutter"),
        (Family::Sealed, "sealed"),
        (Family::Edge, "edge"),
    ];
    /// The families of the training mix and the validation maps (`edge` is not: it measures
    /// goals near the map's edge, which the training data's shifted maps stand for).
    pub const TRAINED: [Family; 9] = [
        Family::Maze,
        Family::MazeLoops,
        Family::Rooms,
        Family::Serpentine,
        Family::Spiral,
        Family::Corridor,
        Family::Strokes,
        Family::Clutter,
        Family::Sealed,
    ];

    /// All families, in reporting order.
    pub fn all() -> impl Iterator<Item = Family> {
        Self::NAMED.iter().map(|&(f, _)| f)
    }

    pub fn name(self) -> &'static str {
        Self::NAMED.iter().find(|(f, _)| *f == self).map(|(_, n)| *n).unwrap_or("?")
    }

    /// Parse a family name.
    pub fn parse(s: &str) -> Option<Family> {
        Self::NAMED.iter().find(|(_, n)| *n == s).map(|&(f, _)| f)
    }
}

/// A map of the family from a seed (deterministic on every platform).
pub fn episode(seed: u64, family: Family) -> Scene {
    scene(&mut StdRng::seed_from_u64(seed), family)
}

/// A map of the family from the caller's RNG.
pub fn scene(rng: &mut impl Rng, family: Family) -> Scene {
    for _ in 0..200 {
        if let Some(s) = try_scene(rng, family) {
            return s;
        }
    }
    // Not reached in practice (each family succeeds within a few tries); keeps this total.
    generate::paper(rng, generate::Setting::Uni)
}

/// A random family of [`Family::TRAINED`] (uniform), then a map of it: the training mix of the
/// new families.
pub fn random_scene(rng: &mut impl Rng) -> Scene {
    let f = Family::TRAINED[rng.random_range(0..Family::TRAINED.len() as u32) as usize];
    scene(rng, f)
}

fn try_scene(rng: &mut impl Rng, family: Family) -> Option<Scene> {
    let mut sealed_goal = None;
    let mask = match family {
        Family::Maze => maze(rng, 0.0),
        Family::MazeLoops => {
            let p = rng.random_range(0.1..0.3);
            maze(rng, p)
        }
        Family::Rooms => rooms(rng, false).0,
        Family::Sealed => {
            let (m, g) = rooms(rng, true);
            sealed_goal = g;
            m
        }
        Family::Serpentine => serpentine(rng),
        Family::Spiral => spiral(rng),
        Family::Corridor => corridor(rng),
        Family::Strokes => strokes(rng),
        Family::Clutter | Family::Edge => clutter(rng),
    };
    let map = mask.into_map();
    let (big, cells) = largest_component(&map)?;
    if cells < 150 {
        return None;
    }
    let n = int(rng, 1, 4) as usize;
    let mut goals: Vec<[f32; 2]> = Vec::new();
    if let Some(g) = sealed_goal {
        if !map.has_clearance(g) || map.goal_component(g).is_none_or(|c| c == big) {
            return None;
        }
        goals.push(g);
    }
    let first = if family == Family::Edge { edge_goal(rng, &map, big)? } else { sample_goal(rng, &map, Where::Component(big), &goals)? };
    goals.push(first);
    while goals.len() < n.max(if sealed_goal.is_some() { 2 } else { 1 }) {
        goals.push(sample_goal(rng, &map, Where::AnyFree, &goals)?);
    }
    shuffle(rng, &mut goals);
    Some(Scene { map, goals, starts: Starts::Anywhere })
}

/// A goal in the largest component `big` with clearance ([`generate::sample_goal_from`]),
/// 3.5-6.4 px from one of the map's four edges (so 1.5-4.4 px from the 2-cell frame), anywhere
/// along it.
fn edge_goal<R: Rng>(rng: &mut R, map: &crate::method::map::Map, big: u32) -> Option<[f32; 2]> {
    let side = SIZE as f32;
    generate::sample_goal_from(rng, map, Where::Component(big), &[], |rng| {
        let (along, off) = (rng.random_range(3.5..side - 3.5), rng.random_range(3.5f32..generate::GOAL_MIN));
        match rng.random_range(0..4u32) {
            0 => [along, off],
            1 => [along, side - off],
            2 => [off, along],
            _ => [side - off, along],
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Drawing helpers

/// Set the cells of the px box [x0, x1) x [y0, y1) (clipped to the map) to `v`.
fn fill_box(mask: &mut Mask, x0: i32, y0: i32, x1: i32, y1: i32, v: bool) {
    let s = SIZE as i32;
    for y in y0.max(0)..y1.min(s) {
        for x in x0.max(0)..x1.min(s) {
            mask.0[MapGrid::PAPER.idx(x as usize, y as usize)] = v;
        }
    }
}

/// Clear (make free) the cells whose centre is within `r` of the segment a -> b.
fn carve_capsule(mask: &mut Mask, a: [f32; 2], b: [f32; 2], r: f32) {
    for y in 0..SIZE {
        for x in 0..SIZE {
            let p = [x as f32 + 0.5, y as f32 + 0.5];
            if segment_dist2(p, a, b) <= r * r {
                mask.0[MapGrid::PAPER.idx(x, y)] = false;
            }
        }
    }
}

/// Transpose the mask (swap x and y), to draw a family in either orientation.
fn transpose(mask: &Mask) -> Mask {
    let mut t = Mask::default();
    for y in 0..SIZE {
        for x in 0..SIZE {
            t.0[MapGrid::PAPER.idx(y, x)] = mask.0[MapGrid::PAPER.idx(x, y)];
        }
    }
    t
}

/// Flip the mask left to right.
fn flip_x(mask: &Mask) -> Mask {
    let mut t = Mask::default();
    for y in 0..SIZE {
        for x in 0..SIZE {
            t.0[MapGrid::PAPER.idx(SIZE - 1 - x, y)] = mask.0[MapGrid::PAPER.idx(x, y)];
        }
    }
    t
}

/// Random orientation: one of the eight symmetries of the square.
fn orient(rng: &mut impl Rng, mut mask: Mask) -> Mask {
    if rng.random_bool(0.5) {
        mask = transpose(&mask);
    }
    if rng.random_bool(0.5) {
        mask = flip_x(&mask);
    }
    if rng.random_bool(0.5) {
        mask = transpose(&flip_x(&transpose(&mask)));
    }
    mask
}

/// A lattice of rooms or maze cells laid over the map: `n` x `m` cells of pitch `p` px (corridor
/// + one wall), walls `t` px thick, starting at `o`. Everything outside it is obstacle.
struct Lattice {
    n: i32,
    m: i32,
    p: i32,
    t: i32,
    ox: i32,
    oy: i32,
}

impl Lattice {
    fn random(rng: &mut impl Rng, corridor: (i32, i32), wall: (i32, i32)) -> Lattice {
        let c = int(rng, corridor.0, corridor.1);
        let t = int(rng, wall.0, wall.1);
        let p = c + t;
        let s = SIZE as i32;
        let (n, m) = ((s - t) / p, (s - t) / p);
        let (ox, oy) = ((s - (n * p + t)) / 2, (s - (m * p + t)) / 2);
        Lattice { n, m, p, t, ox, oy }
    }

    /// Every wall drawn (a closed cell per grid square), outside of the grid filled.
    fn walls(&self) -> Mask {
        let mut mask = Mask::default();
        fill_box(&mut mask, 0, 0, SIZE as i32, SIZE as i32, true);
        for j in 0..self.m {
            for i in 0..self.n {
                let (x, y) = self.cell_origin(i, j);
                fill_box(&mut mask, x, y, x + self.p - self.t, y + self.p - self.t, false);
            }
        }
        mask
    }

    /// Top-left px of the free interior of cell (i, j).
    fn cell_origin(&self, i: i32, j: i32) -> (i32, i32) {
        (self.ox + self.t + i * self.p, self.oy + self.t + j * self.p)
    }

    /// Open the wall between cell (i, j) and its right (`horizontal`) or lower neighbour over
    /// `[from, to)` px of its length (measured from the cell's interior origin).
    fn open(&self, mask: &mut Mask, i: i32, j: i32, horizontal: bool, from: i32, to: i32) {
        let (x, y) = self.cell_origin(i, j);
        let c = self.p - self.t;
        if horizontal {
            fill_box(mask, x + c, y + from, x + c + self.t, y + to, false);
        } else {
            fill_box(mask, x + from, y + c, x + to, y + c + self.t, false);
        }
    }
}

/// A random spanning tree of the `n` x `m` grid by randomised depth-first search (the recursive
/// backtracker) from `start`, never entering `blocked`: its edges (parent, child) in the order
/// the walk takes them. The one walk of the mazes and of the rooms' doors.
fn spanning_tree(rng: &mut impl Rng, n: i32, m: i32, start: (i32, i32), blocked: Option<(i32, i32)>) -> Vec<((i32, i32), (i32, i32))> {
    let cell = |i: i32, j: i32| (j * n + i) as usize;
    let mut seen = vec![false; (n * m) as usize];
    if let Some((i, j)) = blocked {
        seen[cell(i, j)] = true;
    }
    seen[cell(start.0, start.1)] = true;
    let mut stack = vec![start];
    let mut edges = Vec::new();
    while let Some(&(i, j)) = stack.last() {
        let mut next: Vec<(i32, i32)> = [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)]
            .into_iter()
            .filter(|&(a, b)| a >= 0 && b >= 0 && a < n && b < m && !seen[cell(a, b)])
            .collect();
        if next.is_empty() {
            stack.pop();
            continue;
        }
        shuffle(rng, &mut next);
        let nb = next[0];
        edges.push(((i, j), nb));
        seen[cell(nb.0, nb.1)] = true;
        stack.push(nb);
    }
    edges
}

/// A maze: recursive backtracker on a grid of cells, then each remaining inner wall removed
/// with probability `loops`.
fn maze(rng: &mut impl Rng, loops: f64) -> Mask {
    let g = Lattice::random(rng, (6, 12), (1, 4));
    let mut mask = g.walls();
    let (n, m) = (g.n, g.m);
    let c = g.p - g.t;
    let cell = |i: i32, j: i32| (j * n + i) as usize;
    // open[k]: (right wall open, lower wall open) of cell k.
    let mut open = vec![(false, false); (n * m) as usize];
    let start = (int(rng, 0, n - 1), int(rng, 0, m - 1));
    for ((i, j), (a, b)) in spanning_tree(rng, n, m, start, None) {
        match (a - i, b - j) {
            (1, 0) => open[cell(i, j)].0 = true,
            (-1, 0) => open[cell(a, b)].0 = true,
            (0, 1) => open[cell(i, j)].1 = true,
            _ => open[cell(a, b)].1 = true,
        }
    }
    for j in 0..m {
        for i in 0..n {
            let (r, d) = open[cell(i, j)];
            if i + 1 < n && (r || rng.random_bool(loops)) {
                g.open(&mut mask, i, j, true, 0, c);
            }
            if j + 1 < m && (d || rng.random_bool(loops)) {
                g.open(&mut mask, i, j, false, 0, c);
            }
        }
    }
    orient(rng, mask)
}

/// A grid of rooms joined by doors of 3-6 px: a random spanning tree of doors plus some extra.
/// With `seal`, one room gets no door at all; returns a goal point in its middle.
fn rooms(rng: &mut impl Rng, seal: bool) -> (Mask, Option<[f32; 2]>) {
    let (n, m) = (int(rng, 2, 4), int(rng, 2, 4));
    let t = int(rng, 1, 3);
    let s = SIZE as i32;
    // Room interiors split the map evenly; walls between them (the frame closes the outside).
    let xs: Vec<i32> = (0..=n).map(|k| k * s / n).collect();
    let ys: Vec<i32> = (0..=m).map(|k| k * s / m).collect();
    let mut mask = Mask::default();
    for &x in &xs[1..n as usize] {
        fill_box(&mut mask, x - t / 2, 0, x - t / 2 + t, s, true);
    }
    for &y in &ys[1..m as usize] {
        fill_box(&mut mask, 0, y - t / 2, s, y - t / 2 + t, true);
    }
    let sealed = seal.then(|| (int(rng, 0, n - 1), int(rng, 0, m - 1)));
    // Doors: walk a random spanning tree (randomised DFS), then add each other door with p 0.3.
    let first = (0..n * m).map(|k| (k % n, k / n)).find(|&r| Some(r) != sealed).unwrap_or((0, 0));
    let mut doors = spanning_tree(rng, n, m, first, sealed);
    for j in 0..m {
        for i in 0..n {
            for nb in [(i + 1, j), (i, j + 1)] {
                let inside = nb.0 < n && nb.1 < m;
                let touches_sealed = sealed.is_some_and(|r| r == (i, j) || r == nb);
                let have = doors.iter().any(|&(a, b)| (a, b) == ((i, j), nb) || (b, a) == ((i, j), nb));
                if inside && !touches_sealed && !have && rng.random_bool(0.3) {
                    doors.push(((i, j), nb));
                }
            }
        }
    }
    for ((i, j), (a, b)) in doors {
        let w = int(rng, 3, 6);
        if a != i {
            // Vertical wall at xs[max(i, a)], door somewhere along row j.
            let x = xs[i.max(a) as usize];
            let (y0, y1) = (ys[j as usize] + t + 1, ys[j as usize + 1] - t - 1 - w);
            let y = int(rng, y0.min(y1), y1.max(y0));
            fill_box(&mut mask, x - t / 2, y, x - t / 2 + t, y + w, false);
        } else {
            let y = ys[j.max(b) as usize];
            let (x0, x1) = (xs[i as usize] + t + 1, xs[i as usize + 1] - t - 1 - w);
            let x = int(rng, x0.min(x1), x1.max(x0));
            fill_box(&mut mask, x, y - t / 2, x + w, y - t / 2 + t, false);
        }
    }
    // A little furniture in some rooms (boxes away from the doors' lines).
    for _ in 0..int(rng, 0, 3) {
        let (w, h) = (rng.random_range(3.0f32..7.0), rng.random_range(3.0f32..7.0));
        let i = int(rng, 0, n - 1);
        let j = int(rng, 0, m - 1);
        let cx = (xs[i as usize] + xs[i as usize + 1]) as f32 / 2.0;
        let cy = (ys[j as usize] + ys[j as usize + 1]) as f32 / 2.0;
        if sealed != Some((i, j)) {
            mask.rect([cx - w / 2.0, cy - h / 2.0, w, h]);
        }
    }
    let goal = sealed.map(|(i, j)| {
        let cx = (xs[i as usize] + xs[i as usize + 1]) as f32 / 2.0 + rng.random_range(-2.0f32..2.0);
        let cy = (ys[j as usize] + ys[j as usize + 1]) as f32 / 2.0 + rng.random_range(-2.0f32..2.0);
        [cx, cy]
    });
    (mask, goal)
}

/// A serpentine: parallel walls across the map, each open at alternating ends, so one corridor
/// folds back and forth; the walls are 1-4 px, the corridors 6-12 px.
fn serpentine(rng: &mut impl Rng) -> Mask {
    let c = int(rng, 6, 12);
    let t = int(rng, 1, 4);
    let gap = int(rng, c.min(8), c + 2);
    let s = SIZE as i32;
    let mut mask = Mask::default();
    let folds = ((s - c) / (c + t)).max(2);
    let off = (s - (folds * (c + t) - t)) / 2;
    // Fill the slack above the first corridor and below the last one.
    fill_box(&mut mask, 0, 0, s, off, true);
    let mut y = off + c;
    let mut k = 0;
    while y + t + c <= s {
        if k % 2 == 0 {
            fill_box(&mut mask, 0, y, s - gap, y + t, true);
        } else {
            fill_box(&mut mask, gap, y, s, y + t, true);
        }
        y += t + c;
        k += 1;
    }
    fill_box(&mut mask, 0, y, s, s, true);
    orient(rng, mask)
}

/// A square spiral: nested rings (walls 1-3 px, corridors 6-11 px), each ring open on a side
/// that turns with the depth.
fn spiral(rng: &mut impl Rng) -> Mask {
    let c = int(rng, 6, 11);
    let t = int(rng, 1, 3);
    let s = SIZE as i32;
    let mut mask = Mask::default();
    let mut lo = c;
    let mut side = int(rng, 0, 3);
    let w = int(rng, 5, 8).min(c + 1);
    while s - 2 * lo - 2 * t >= c {
        let hi = s - 1 - lo;
        mask.ring(lo, lo, hi, hi, t);
        // Open this ring on one side, near a corner, turning a quarter per ring.
        let (a, b) = (lo + t + 1, lo + t + 1 + w);
        match side % 4 {
            0 => fill_box(&mut mask, a, lo, b, lo + t, false),
            1 => fill_box(&mut mask, hi - t + 1, a, hi + 1, b, false),
            2 => fill_box(&mut mask, s - b, hi - t + 1, s - a, hi + 1, false),
            _ => fill_box(&mut mask, lo, s - b, lo + t, s - a, false),
        }
        side += 1;
        lo += c + t;
    }
    orient(rng, mask)
}

/// A single long corridor (6-12 px wide) carved out of solid obstacle along an S or U: 2-5
/// runs across the map joined by turns, with jitter.
fn corridor(rng: &mut impl Rng) -> Mask {
    let c = int(rng, 6, 12) as f32;
    let s = SIZE as f32;
    let runs = int(rng, 2, 5);
    let mut mask = Mask::default();
    fill_box(&mut mask, 0, 0, SIZE as i32, SIZE as i32, true);
    let margin = c / 2.0 + 2.5;
    let step = (s - 2.0 * margin) / (runs - 1).max(1) as f32;
    let mut pts = Vec::new();
    for k in 0..runs {
        let y = margin + k as f32 * step + rng.random_range(-1.5f32..1.5);
        let (a, b) = (margin + rng.random_range(0.0f32..6.0), s - margin - rng.random_range(0.0f32..6.0));
        let (x0, x1) = if k % 2 == 0 { (a, b) } else { (b, a) };
        pts.push([x0, y.clamp(margin, s - margin)]);
        pts.push([x1, y.clamp(margin, s - margin)]);
    }
    // Only the first and last run may be shortened (a corridor, not a comb).
    for w in pts.windows(2) {
        carve_capsule(&mut mask, w[0], w[1], c / 2.0);
    }
    orient(rng, mask)
}

/// Freehand strokes: 6-14 thin (1.6-4 px) strokes of 3-8 segments each.
fn strokes(rng: &mut impl Rng) -> Mask {
    const THIN: Stroke = Stroke { radius: 0.8..2.0, start: 2.0..62.0, segments: (3, 8), length: 5.0..14.0, turn: 1.0 };
    let mut mask = Mask::default();
    for _ in 0..int(rng, 6, 14) {
        draw_stroke(rng, &mut mask, &THIN);
    }
    mask
}

/// Clutter: 20-60 small discs and boxes up to a coverage of 15-40 %.
fn clutter(rng: &mut impl Rng) -> Mask {
    let target = rng.random_range(0.15f32..0.40);
    let mut mask = Mask::default();
    for _ in 0..int(rng, 20, 60) {
        if mask.coverage() >= target {
            break;
        }
        let c = [rng.random_range(0.0f32..64.0), rng.random_range(0.0f32..64.0)];
        if rng.random_bool(0.5) {
            mask.disc(c, rng.random_range(1.5f32..5.0));
        } else {
            let (w, h) = (rng.random_range(2.0f32..8.0), rng.random_range(2.0f32..8.0));
            mask.rect([c[0] - w / 2.0, c[1] - h / 2.0, w, h]);
        }
    }
    mask
}
