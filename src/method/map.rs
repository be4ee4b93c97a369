//! The map: obstacle cells, the insulators derived from them, free-space components and goal
//! reachability (`docs/method.md` §2). Pure data, no I/O.

use crate::params::{Scale, CLEARANCE_PX, DILATION, FRAME, MAX_RADIUS, MAX_SIDE, MIN_SIDE, SIZE};

/// The shape of a map: `width` x `height` cells, row-major, y down. Cell (x, y) covers
/// [x, x + 1) x [y, y + 1) in pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Grid {
    pub width: usize,
    pub height: usize,
}

impl Grid {
    /// The paper's 64 x 64 map.
    pub const PAPER: Grid = Grid { width: SIZE, height: SIZE };

    /// A grid of `width` x `height` cells, each side in [`MIN_SIDE`]..=[`MAX_SIDE`].
    pub fn new(width: usize, height: usize) -> Result<Grid, String> {
        for (name, v) in [("width", width), ("height", height)] {
            if !(MIN_SIDE..=MAX_SIDE).contains(&v) {
                return Err(format!("{name} {v} is outside {MIN_SIDE}..={MAX_SIDE} cells"));
            }
        }
        Ok(Grid { width, height })
    }
    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.width * self.height
    }
    /// Index of cell (x, y).
    #[inline]
    pub fn idx(&self, x: usize, y: usize) -> usize {
        y * self.width + x
    }
    /// Column and row of cell index `c`.
    #[inline]
    pub fn xy(&self, c: usize) -> (usize, usize) {
        (c % self.width, c / self.width)
    }
    /// Is cell (x, y) in the insulating frame, the [`FRAME`] cells along every edge?
    #[inline]
    pub fn in_frame(&self, x: usize, y: usize) -> bool {
        x < FRAME || y < FRAME || x >= self.width - FRAME || y >= self.height - FRAME
    }
    /// Centre of cell index `c`, px.
    #[inline]
    pub fn centre(&self, c: usize) -> [f32; 2] {
        let (x, y) = self.xy(c);
        [x as f32 + 0.5, y as f32 + 0.5]
    }
    /// Cell containing the continuous pixel position `p`, or None off the map.
    #[inline]
    pub fn cell_of(&self, p: [f32; 2]) -> Option<(usize, usize)> {
        if !(p[0] >= 0.0 && p[1] >= 0.0 && p[0] < self.width as f32 && p[1] < self.height as f32) {
            return None;
        }
        Some((p[0] as usize, p[1] as usize))
    }
    /// 4-neighbours of cell index `c`.
    pub fn neighbours(&self, c: usize) -> impl Iterator<Item = usize> {
        let (x, y) = self.xy(c);
        let w = self.width;
        let mut out = [usize::MAX; 4];
        if x > 0 {
            out[0] = c - 1;
        }
        if x + 1 < w {
            out[1] = c + 1;
        }
        if y > 0 {
            out[2] = c - w;
        }
        if y + 1 < self.height {
            out[3] = c + w;
        }
        out.into_iter().filter(|&n| n != usize::MAX)
    }
    /// The method's lengths on this grid (`docs/method.md` §2a).
    pub fn scale(&self) -> Scale {
        Scale::of(self.width, self.height)
    }
    /// Pixel coordinate to normalised units: centred on the map, one unit = 32 s px, so the
    /// longer side spans [-1, 1] (the paper's `px / 32 - 1` on 64 x 64).
    pub fn to_unit(&self, p: [f32; 2]) -> [f32; 2] {
        let k = self.scale().px_per_unit();
        [(p[0] - 0.5 * self.width as f32) / k, (p[1] - 0.5 * self.height as f32) / k]
    }
    /// Normalised units back to pixels.
    pub fn to_px(&self, u: [f32; 2]) -> [f32; 2] {
        let k = self.scale().px_per_unit();
        [u[0] * k + 0.5 * self.width as f32, u[1] * k + 0.5 * self.height as f32]
    }
}

impl std::fmt::Display for Grid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} x {}", self.width, self.height)
    }
}

/// An occupancy map of any size with its insulators and free-space components.
///
/// The robot radius r (cells; the paper's is 1) sets two masks derived from the obstacles:
/// the insulators, the obstacles dilated by r plus the frame (heat does not enter them, so
/// they decide reachability and the field), and the blocked cells a particle's centre may not
/// enter, the obstacles dilated by r - 1 (the collision check) plus the rim cells through which
/// a centre could pass from one component to another ([`close_rim_passages`]). With r = 1 these
/// are the paper's: a 3 x 3 insulating rim and collisions with the obstacles themselves (and with
/// the doors and cracks of one or two cells that the rim closes). Dilation by r
/// takes every cell whose centre lies within r + 1/2 of an obstacle cell's centre (a 3 x 3
/// square for r = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Map {
    grid: Grid,
    radius: usize,
    obstacle: Vec<bool>,
    blocked: Vec<bool>,
    insulator: Vec<bool>,
    /// 0 in insulators, 1..=n for the free-space components (4-connected).
    component: Vec<u32>,
    n_components: u32,
}

impl Map {
    /// The paper's map: 64 x 64 obstacle cells (row-major, `CELLS` long), radius 1.
    pub fn new(obstacle: Vec<bool>) -> Map {
        Map::with_grid(Grid::PAPER, obstacle, DILATION).expect("a 64 x 64 mask with the paper's radius")
    }

    /// A map of any grid with robot radius `radius` (0..=[`MAX_RADIUS`] cells).
    pub fn with_grid(grid: Grid, obstacle: Vec<bool>, radius: usize) -> Result<Map, String> {
        if obstacle.len() != grid.cells() {
            return Err(format!("the obstacle mask has {} cells; a {grid} map has {}", obstacle.len(), grid.cells()));
        }
        if radius > MAX_RADIUS {
            return Err(format!("radius {radius} is more than {MAX_RADIUS} cells"));
        }
        let insulator = insulators(grid, &obstacle, radius);
        let (component, n_components) = components(grid, &insulator);
        let mut blocked = if radius <= 1 { obstacle.clone() } else { dilate(grid, &obstacle, radius - 1) };
        close_rim_passages(grid, &insulator, &component, &mut blocked);
        Ok(Map { grid, radius, obstacle, blocked, insulator, component, n_components })
    }

    /// A map with no obstacles (the frame still insulates).
    pub fn empty() -> Map {
        Map::new(vec![false; Grid::PAPER.cells()])
    }

    /// The same obstacles with another robot radius.
    pub fn with_radius(&self, radius: usize) -> Result<Map, String> {
        Map::with_grid(self.grid, self.obstacle.clone(), radius)
    }

    /// The map's grid.
    pub fn grid(&self) -> Grid {
        self.grid
    }
    /// The robot radius, cells.
    pub fn radius(&self) -> usize {
        self.radius
    }
    /// The method's lengths on this map.
    pub fn scale(&self) -> Scale {
        self.grid.scale()
    }
    /// Cells a particle's centre may not enter: obstacles dilated by radius - 1.
    pub fn blocked(&self) -> &[bool] {
        &self.blocked
    }
    /// Obstacle cells, row-major.
    pub fn obstacles(&self) -> &[bool] {
        &self.obstacle
    }
    /// Insulator cells (dilated obstacles plus the frame), row-major.
    pub fn insulators(&self) -> &[bool] {
        &self.insulator
    }
    /// Component label per cell (0 = insulator).
    pub fn components(&self) -> &[u32] {
        &self.component
    }
    /// Number of free-space components.
    pub fn n_components(&self) -> u32 {
        self.n_components
    }
    /// Number of non-insulating cells.
    pub fn free_cells(&self) -> usize {
        self.insulator.iter().filter(|&&b| !b).count()
    }

    /// Is the continuous position inside a blocked cell (an obstacle, for the paper's radius)?
    /// Off the map counts as not (the sampler bounds positions separately).
    pub fn is_obstacle_at(&self, p: [f32; 2]) -> bool {
        self.grid.cell_of(p).is_some_and(|(x, y)| self.blocked[self.grid.idx(x, y)])
    }

    /// Does the straight segment a -> b touch a blocked cell? Sampled at 1/4 px.
    pub fn segment_hits_obstacle(&self, a: [f32; 2], b: [f32; 2]) -> bool {
        let len = dist(a, b);
        let n = (len * 4.0).ceil().max(1.0) as usize;
        (1..=n).any(|k| {
            let t = k as f32 / n as f32;
            self.is_obstacle_at([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
        })
    }

    /// Euclidean distance in px from `p` to the nearest blocked cell, capped at `cap`.
    pub fn obstacle_distance(&self, p: [f32; 2], cap: f32) -> f32 {
        let r = cap.ceil() as i64 + 1;
        let (cx, cy) = (p[0].floor() as i64, p[1].floor() as i64);
        let (w, h) = (self.grid.width as i64, self.grid.height as i64);
        let mut best = cap;
        for y in (cy - r).max(0)..=(cy + r).min(h - 1) {
            for x in (cx - r).max(0)..=(cx + r).min(w - 1) {
                if !self.blocked[self.grid.idx(x as usize, y as usize)] {
                    continue;
                }
                let dx = (x as f32 - p[0]).max(0.0).max(p[0] - (x + 1) as f32);
                let dy = (y as f32 - p[1]).max(0.0).max(p[1] - (y + 1) as f32);
                best = best.min((dx * dx + dy * dy).sqrt());
            }
        }
        best
    }

    /// Is `p` on the map and at least `CLEARANCE_PX` from every blocked cell?
    pub fn has_clearance(&self, p: [f32; 2]) -> bool {
        self.grid.cell_of(p).is_some() && self.obstacle_distance(p, CLEARANCE_PX) >= CLEARANCE_PX
    }

    /// The free-space component a position belongs to. A point in a free cell gets that cell's
    /// component; a point in an insulator that is not an obstacle (the dilation rim or the
    /// frame) gets the component of the nearest free cell reachable without crossing a
    /// blocked cell; a point in a blocked cell, or with no such cell, gets None.
    pub fn component_at(&self, p: [f32; 2]) -> Option<u32> {
        let (x, y) = self.grid.cell_of(p)?;
        let i = self.grid.idx(x, y);
        if self.blocked[i] {
            return None;
        }
        if self.component[i] != 0 {
            return Some(self.component[i]);
        }
        // Breadth-first search through non-obstacle cells to the nearest free cell.
        let mut seen = vec![false; self.grid.cells()];
        let mut queue = std::collections::VecDeque::from([i]);
        seen[i] = true;
        while let Some(c) = queue.pop_front() {
            if self.component[c] != 0 {
                return Some(self.component[c]);
            }
            for n in self.grid.neighbours(c) {
                if !seen[n] && !self.blocked[n] {
                    seen[n] = true;
                    queue.push_back(n);
                }
            }
        }
        None
    }

    /// The component of a goal: None when the goal lies in an insulator (it releases no heat
    /// and is unreachable by definition) or off the map.
    pub fn goal_component(&self, g: [f32; 2]) -> Option<u32> {
        let (x, y) = self.grid.cell_of(g)?;
        match self.component[self.grid.idx(x, y)] {
            0 => None,
            c => Some(c),
        }
    }
}

/// The squared Euclidean distance between two points (px^2).
pub fn dist2(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1])
}

/// The Euclidean distance between two points (px).
pub fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    dist2(a, b).sqrt()
}

/// Obstacles dilated by `r` cells: every cell whose centre lies within r + 1/2 of an obstacle
/// cell's centre (dx^2 + dy^2 <= r^2 + r; a 3 x 3 square for r = 1).
pub fn dilate(grid: Grid, obstacle: &[bool], r: usize) -> Vec<bool> {
    let r = r as i64;
    let offsets: Vec<(i64, i64)> =
        (-r..=r).flat_map(|dy| (-r..=r).map(move |dx| (dx, dy))).filter(|(dx, dy)| dx * dx + dy * dy <= r * r + r).collect();
    let (w, h) = (grid.width as i64, grid.height as i64);
    let mut out = obstacle.to_vec();
    for (c, _) in obstacle.iter().enumerate().filter(|(_, &o)| o) {
        let (x, y) = grid.xy(c);
        for &(dx, dy) in &offsets {
            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
            if (0..w).contains(&nx) && (0..h).contains(&ny) {
                out[grid.idx(nx as usize, ny as usize)] = true;
            }
        }
    }
    out
}

/// Block the rim cells that would let a particle's centre pass where the heat does not: a rim
/// cell (insulating, not blocked, not in the frame) whose 8 neighbours touch free cells of two
/// components (a door the dilation closed) or of none (a crack between obstacles, one cell wide).
/// What stays enterable is the rim along the walls of one component, so a particle can never
/// move from one component to another, and sealed means sealed for the particles too.
pub fn close_rim_passages(grid: Grid, insulator: &[bool], component: &[u32], blocked: &mut [bool]) {
    let closed: Vec<usize> = (0..grid.cells())
        .filter(|&c| {
            let (x, y) = grid.xy(c);
            if !insulator[c] || blocked[c] || grid.in_frame(x, y) {
                return false;
            }
            let mut seen = 0u32;
            for (dx, dy) in [(-1i64, -1i64), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let k = grid.idx((x as i64 + dx) as usize, (y as i64 + dy) as usize);
                match (component[k], seen) {
                    (0, _) => {}
                    (n, 0) => seen = n,
                    (n, s) if n != s => return true,
                    _ => {}
                }
            }
            seen == 0
        })
        .collect();
    for c in closed {
        blocked[c] = true;
    }
}

/// Insulators: obstacles dilated by the robot radius plus the 2-cell frame.
pub fn insulators(grid: Grid, obstacle: &[bool], radius: usize) -> Vec<bool> {
    let mut ins = dilate(grid, obstacle, radius);
    for (c, v) in ins.iter_mut().enumerate() {
        let (x, y) = grid.xy(c);
        *v |= grid.in_frame(x, y);
    }
    ins
}

/// Label the 4-connected components of the non-insulating cells, 1..=n; 0 in insulators.
pub fn components(grid: Grid, insulator: &[bool]) -> (Vec<u32>, u32) {
    label_components(grid.cells(), |c| !insulator[c], |c| grid.neighbours(c))
}

/// Label the components of a graph of `cells` cells, 1..=n (0 for the cells that are not
/// `member`s): a flood fill over the `member` cells that `joined(c)` lists for each cell c.
pub fn label_components<I: IntoIterator<Item = usize>>(
    cells: usize,
    member: impl Fn(usize) -> bool,
    joined: impl Fn(usize) -> I,
) -> (Vec<u32>, u32) {
    let mut label = vec![0u32; cells];
    let mut n = 0;
    let mut stack = Vec::new();
    for start in 0..cells {
        if !member(start) || label[start] != 0 {
            continue;
        }
        n += 1;
        label[start] = n;
        stack.push(start);
        while let Some(c) = stack.pop() {
            for nb in joined(c) {
                if member(nb) && label[nb] == 0 {
                    label[nb] = n;
                    stack.push(nb);
                }
            }
        }
    }
    (label, n)
}

/// Where the initial particles come from.
#[derive(Clone, Debug, PartialEq)]
pub enum Starts {
    /// Uniform over free space at least 3 px from obstacles.
    Anywhere,
    /// Uniform over a rectangle [x, y, w, h] in px (still at least 3 px from obstacles).
    Rect([f32; 4]),
    /// These points, cycled through.
    Points(Vec<[f32; 2]>),
}

/// A planning problem: the map, its goals (pixel coordinates) and the start region.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub map: Map,
    pub goals: Vec<[f32; 2]>,
    pub starts: Starts,
}

impl Scene {
    pub fn new(map: Map, goals: Vec<[f32; 2]>) -> Scene {
        Scene { map, goals, starts: Starts::Anywhere }
    }

    /// Component of each goal (None = unreachable from anywhere).
    pub fn goal_components(&self) -> Vec<Option<u32>> {
        self.goals.iter().map(|&g| self.map.goal_component(g)).collect()
    }

    /// The components that hold a goal (one entry per reachable goal).
    pub fn reached_components(&self) -> Vec<u32> {
        self.goal_components().into_iter().flatten().collect()
    }

    /// Indices of the goals reachable from position `p`.
    pub fn reachable_goals(&self, p: [f32; 2]) -> Vec<usize> {
        let Some(c) = self.map.component_at(p) else { return Vec::new() };
        self.goal_components().iter().enumerate().filter(|(_, gc)| **gc == Some(c)).map(|(i, _)| i).collect()
    }

    /// Indices of goals no particle can reach.
    pub fn unreachable_goals(&self) -> Vec<usize> {
        self.goal_components().iter().enumerate().filter(|(_, c)| c.is_none()).map(|(i, _)| i).collect()
    }
}
