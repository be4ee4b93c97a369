//! The map: obstacle cells, the insulators derived from them, free-space components and goal
//! reachability (`docs/method.md` §2). Pure data, no I/O.

use crate::params::{CELLS, CLEARANCE_PX, DILATION, FRAME, SIZE};

/// Index of cell (x, y) in a row-major 64 x 64 grid.
#[inline]
pub fn idx(x: usize, y: usize) -> usize {
    y * SIZE + x
}

/// Cell containing the continuous pixel position `p`, or None off the map.
#[inline]
pub fn cell_of(p: [f32; 2]) -> Option<(usize, usize)> {
    if !(p[0] >= 0.0 && p[1] >= 0.0 && p[0] < SIZE as f32 && p[1] < SIZE as f32) {
        return None;
    }
    Some((p[0] as usize, p[1] as usize))
}

/// A 64 x 64 occupancy map with its insulators and free-space components.
#[derive(Clone, Debug, PartialEq)]
pub struct Map {
    obstacle: Vec<bool>,
    insulator: Vec<bool>,
    /// 0 in insulators, 1..=n for the free-space components (4-connected).
    component: Vec<u32>,
    n_components: u32,
}

impl Map {
    /// Build a map from its obstacle cells (row-major, `CELLS` long).
    pub fn new(obstacle: Vec<bool>) -> Map {
        assert_eq!(obstacle.len(), CELLS, "obstacle mask must have {CELLS} cells");
        let insulator = insulators(&obstacle);
        let (component, n_components) = components(&insulator);
        Map { obstacle, insulator, component, n_components }
    }

    /// A map with no obstacles (the frame still insulates).
    pub fn empty() -> Map {
        Map::new(vec![false; CELLS])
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

    /// Is the continuous position inside an obstacle cell? Off the map counts as not (the
    /// sampler bounds positions separately).
    pub fn is_obstacle_at(&self, p: [f32; 2]) -> bool {
        cell_of(p).is_some_and(|(x, y)| self.obstacle[idx(x, y)])
    }

    /// Does the straight segment a -> b touch an obstacle cell? Sampled at 1/4 px.
    pub fn segment_hits_obstacle(&self, a: [f32; 2], b: [f32; 2]) -> bool {
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = (len * 4.0).ceil().max(1.0) as usize;
        (1..=n).any(|k| {
            let t = k as f32 / n as f32;
            self.is_obstacle_at([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
        })
    }

    /// Euclidean distance in px from `p` to the nearest obstacle cell, capped at `cap`.
    pub fn obstacle_distance(&self, p: [f32; 2], cap: f32) -> f32 {
        let r = cap.ceil() as i64 + 1;
        let (cx, cy) = (p[0].floor() as i64, p[1].floor() as i64);
        let mut best = cap;
        for y in (cy - r).max(0)..=(cy + r).min(SIZE as i64 - 1) {
            for x in (cx - r).max(0)..=(cx + r).min(SIZE as i64 - 1) {
                if !self.obstacle[idx(x as usize, y as usize)] {
                    continue;
                }
                let dx = (x as f32 - p[0]).max(0.0).max(p[0] - (x + 1) as f32);
                let dy = (y as f32 - p[1]).max(0.0).max(p[1] - (y + 1) as f32);
                best = best.min((dx * dx + dy * dy).sqrt());
            }
        }
        best
    }

    /// Is `p` on the map and at least `CLEARANCE_PX` from every obstacle?
    pub fn has_clearance(&self, p: [f32; 2]) -> bool {
        cell_of(p).is_some() && self.obstacle_distance(p, CLEARANCE_PX) >= CLEARANCE_PX
    }

    /// The free-space component a position belongs to. A point in a free cell gets that cell's
    /// component; a point in an insulator that is not an obstacle (the dilation rim or the
    /// frame) gets the component of the nearest free cell reachable without crossing an
    /// obstacle; a point in an obstacle, or with no such cell, gets None.
    pub fn component_at(&self, p: [f32; 2]) -> Option<u32> {
        let (x, y) = cell_of(p)?;
        let i = idx(x, y);
        if self.obstacle[i] {
            return None;
        }
        if self.component[i] != 0 {
            return Some(self.component[i]);
        }
        // Breadth-first search through non-obstacle cells to the nearest free cell.
        let mut seen = vec![false; CELLS];
        let mut queue = std::collections::VecDeque::from([i]);
        seen[i] = true;
        while let Some(c) = queue.pop_front() {
            if self.component[c] != 0 {
                return Some(self.component[c]);
            }
            for n in neighbours(c) {
                if !seen[n] && !self.obstacle[n] {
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
        let (x, y) = cell_of(g)?;
        match self.component[idx(x, y)] {
            0 => None,
            c => Some(c),
        }
    }
}

/// 4-neighbours of cell index `c` on the map.
pub fn neighbours(c: usize) -> impl Iterator<Item = usize> {
    let (x, y) = (c % SIZE, c / SIZE);
    let mut out = [usize::MAX; 4];
    if x > 0 {
        out[0] = c - 1;
    }
    if x + 1 < SIZE {
        out[1] = c + 1;
    }
    if y > 0 {
        out[2] = c - SIZE;
    }
    if y + 1 < SIZE {
        out[3] = c + SIZE;
    }
    out.into_iter().filter(|&n| n != usize::MAX)
}

/// Insulators: obstacles dilated by one cell (3 x 3) plus the 2-cell frame.
pub fn insulators(obstacle: &[bool]) -> Vec<bool> {
    let d = DILATION as i64;
    let mut ins = vec![false; CELLS];
    for y in 0..SIZE {
        for x in 0..SIZE {
            let frame = x < FRAME || y < FRAME || x >= SIZE - FRAME || y >= SIZE - FRAME;
            let near = (-d..=d).any(|dy| {
                (-d..=d).any(|dx| {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    (0..SIZE as i64).contains(&nx) && (0..SIZE as i64).contains(&ny) && obstacle[idx(nx as usize, ny as usize)]
                })
            });
            ins[idx(x, y)] = frame || near;
        }
    }
    ins
}

/// Label the 4-connected components of the non-insulating cells, 1..=n; 0 in insulators.
pub fn components(insulator: &[bool]) -> (Vec<u32>, u32) {
    let mut label = vec![0u32; CELLS];
    let mut n = 0;
    let mut stack = Vec::new();
    for start in 0..CELLS {
        if insulator[start] || label[start] != 0 {
            continue;
        }
        n += 1;
        label[start] = n;
        stack.push(start);
        while let Some(c) = stack.pop() {
            for nb in neighbours(c) {
                if !insulator[nb] && label[nb] == 0 {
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
