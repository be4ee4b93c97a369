//! RRT* (Karaman & Frazzoli, 2011), written by hand: the planner of the paper's "Gaussian
//! diffusion + RRT*" baseline, which, unlike the heat-kernel method, is given the obstacle map
//! at inference time. Every edge is checked with [`Map::segment_hits_obstacle`], so a returned
//! path is collision-free against the obstacle cells (not the dilated insulators).

use crate::method::map::{dist, dist2, Map};
use rand::Rng;

/// RRT* parameters (all lengths in px).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RrtParams {
    /// Samples drawn; the planner is anytime and always draws all of them (1500).
    pub max_iters: usize,
    /// Steer length: a new node is at most this far from its nearest node (4).
    pub step_px: f32,
    /// Probability of sampling the goal instead of a uniform point of the map (0.1).
    pub goal_bias: f32,
    /// Upper bound of the rewiring radius. The radius shrinks like gamma sqrt(ln n / n) but
    /// never below `step_px` (12).
    pub radius_px: f32,
    /// A node this close to the goal, with a collision-free segment to it, connects to the
    /// goal (4). The goal itself is always the last point of a path.
    pub goal_tolerance_px: f32,
}

impl Default for RrtParams {
    fn default() -> Self {
        RrtParams { max_iters: 1500, step_px: 4.0, goal_bias: 0.1, radius_px: 12.0, goal_tolerance_px: 4.0 }
    }
}

/// A planned path from the start to the goal.
#[derive(Clone, Debug, PartialEq)]
pub struct RrtPath {
    /// Polyline from the start to the goal (both included).
    pub points: Vec<[f32; 2]>,
    /// Length of the polyline, px.
    pub cost: f32,
    /// Samples drawn (0 when the straight segment was free).
    pub iterations: usize,
    /// Nodes of the tree, the root included.
    pub nodes: usize,
}

/// Why no path was returned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("the start {start:?} lies in an obstacle cell")]
    StartInObstacle { start: [f32; 2] },
    #[error("the goal {goal:?} lies in an obstacle cell")]
    GoalInObstacle { goal: [f32; 2] },
    #[error("the {what} {point:?} lies outside the map [0, {width}) x [0, {height})")]
    OutOfMap { what: &'static str, point: [f32; 2], width: usize, height: usize },
    #[error("no path to the goal found in {iterations} iterations")]
    NoPath { iterations: usize },
}

/// Plan a collision-free path from `start` to `goal` with RRT*, returning the cheapest path
/// found after `params.max_iters` samples (or the straight segment at once when it is free).
/// Deterministic for a given state of `rng`.
///
/// # Panics
/// If `params.step_px` is not positive.
pub fn plan(map: &Map, start: [f32; 2], goal: [f32; 2], params: &RrtParams, rng: &mut impl Rng) -> Result<RrtPath, PlanError> {
    assert!(params.step_px > 0.0, "RRT* step must be positive, got {}", params.step_px);
    let grid = map.grid();
    for (what, point) in [("start", start), ("goal", goal)] {
        if grid.cell_of(point).is_none() {
            return Err(PlanError::OutOfMap { what, point, width: grid.width, height: grid.height });
        }
    }
    if map.is_obstacle_at(start) {
        return Err(PlanError::StartInObstacle { start });
    }
    if map.is_obstacle_at(goal) {
        return Err(PlanError::GoalInObstacle { goal });
    }
    if !map.segment_hits_obstacle(start, goal) {
        return Ok(RrtPath { points: vec![start, goal], cost: dist(start, goal), iterations: 0, nodes: 1 });
    }

    // gamma_RRT* = 2 (1 + 1/d)^(1/d) (mu(X_free) / zeta_d)^(1/d) with d = 2 (Karaman & Frazzoli).
    let free_area = map.obstacles().iter().filter(|&&o| !o).count() as f32;
    let gamma = 2.0 * (1.5 * free_area / std::f32::consts::PI).sqrt();
    let step = params.step_px;
    let (w, h) = (grid.width as f32, grid.height as f32);
    let mut tree = Tree::new(start, grid.width, grid.height);
    let mut near = Vec::new();
    let mut at_goal = Vec::new();

    for _ in 0..params.max_iters {
        let sample = if rng.random::<f32>() < params.goal_bias { goal } else { [rng.random::<f32>() * w, rng.random::<f32>() * h] };
        let nearest = tree.nearest(sample);
        let from = tree.pos[nearest];
        let d = dist(from, sample);
        if d == 0.0 {
            continue;
        }
        let new = if d <= step { sample } else { lerp(from, sample, step / d) };
        if grid.cell_of(new).is_none() || map.is_obstacle_at(new) || map.segment_hits_obstacle(from, new) {
            continue;
        }

        // Choose the cheapest collision-free parent among the near nodes (the nearest is one).
        let n = tree.len() as f32 + 1.0;
        let radius = (gamma * (n.ln() / n).sqrt()).min(params.radius_px).max(step);
        tree.near(new, radius, &mut near);
        let (mut parent, mut best) = (nearest, tree.cost[nearest] + dist(from, new));
        for &c in &near {
            let via = tree.cost[c] + dist(tree.pos[c], new);
            if via < best && !map.segment_hits_obstacle(tree.pos[c], new) {
                (parent, best) = (c, via);
            }
        }
        let id = tree.add(new, parent);

        // Rewire the near nodes through the new one where that is cheaper.
        for &c in &near {
            let via = tree.cost[id] + dist(new, tree.pos[c]);
            if via < tree.cost[c] && !map.segment_hits_obstacle(new, tree.pos[c]) {
                tree.reparent(c, id);
            }
        }

        if dist(new, goal) <= params.goal_tolerance_px && !map.segment_hits_obstacle(new, goal) {
            at_goal.push(id);
        }
    }

    // Costs change while rewiring, so the best connection to the goal is chosen at the end.
    let total = |i: &usize| tree.cost[*i] + dist(tree.pos[*i], goal);
    let best = at_goal.iter().min_by(|a, b| total(a).total_cmp(&total(b)));
    let Some(&best) = best else {
        return Err(PlanError::NoPath { iterations: params.max_iters });
    };
    let mut points = tree.path_to(best);
    if points.last() != Some(&goal) {
        points.push(goal);
    }
    let cost = points.windows(2).map(|w| dist(w[0], w[1])).sum();
    Ok(RrtPath { points, cost, iterations: params.max_iters, nodes: tree.len() })
}

/// Side of a bucket of the neighbour grid, px.
const BUCKET_PX: f32 = 4.0;

/// The search tree: nodes with parents, costs from the root and children, indexed by a uniform
/// grid of buckets for nearest and near-neighbour queries.
struct Tree {
    pos: Vec<[f32; 2]>,
    parent: Vec<usize>,
    cost: Vec<f32>,
    children: Vec<Vec<usize>>,
    buckets: Vec<Vec<usize>>,
    /// Buckets per row and per column.
    nx: usize,
    ny: usize,
    /// Scratch stack of [`Tree::reparent`].
    stack: Vec<usize>,
}

impl Tree {
    fn new(root: [f32; 2], width: usize, height: usize) -> Tree {
        let (nx, ny) = (width.div_ceil(BUCKET_PX as usize), height.div_ceil(BUCKET_PX as usize));
        let buckets = vec![Vec::new(); nx * ny];
        let mut t =
            Tree { pos: vec![root], parent: vec![0], cost: vec![0.0], children: vec![Vec::new()], buckets, nx, ny, stack: Vec::new() };
        let b = t.bucket_index(root);
        t.buckets[b].push(0);
        t
    }

    fn len(&self) -> usize {
        self.pos.len()
    }

    /// Add a node at `p` under `parent`; returns its index.
    fn add(&mut self, p: [f32; 2], parent: usize) -> usize {
        let id = self.len();
        self.pos.push(p);
        self.parent.push(parent);
        self.cost.push(self.cost[parent] + dist(self.pos[parent], p));
        self.children.push(Vec::new());
        self.children[parent].push(id);
        let b = self.bucket_index(p);
        self.buckets[b].push(id);
        id
    }

    /// Move `node` under `new_parent` and recompute the costs of its subtree.
    fn reparent(&mut self, node: usize, new_parent: usize) {
        let old = &mut self.children[self.parent[node]];
        old.swap_remove(old.iter().position(|&c| c == node).expect("child of its parent"));
        self.children[new_parent].push(node);
        self.parent[node] = new_parent;
        let mut stack = std::mem::take(&mut self.stack);
        stack.push(node);
        while let Some(n) = stack.pop() {
            let p = self.parent[n];
            self.cost[n] = self.cost[p] + dist(self.pos[p], self.pos[n]);
            stack.extend_from_slice(&self.children[n]);
        }
        self.stack = stack;
    }

    /// The node nearest to `p`: rings of buckets around p's bucket, until no closer node can
    /// lie further out.
    fn nearest(&self, p: [f32; 2]) -> usize {
        let (bx, by) = self.bucket_of(p);
        let (bx, by) = (bx as i64, by as i64);
        let mut best = (f32::INFINITY, 0);
        for ring in 0..self.nx.max(self.ny) as i64 {
            for d in -ring..=ring {
                self.scan(bx + d, by - ring, p, &mut best);
                if ring > 0 {
                    self.scan(bx + d, by + ring, p, &mut best);
                }
            }
            for d in 1 - ring..ring {
                self.scan(bx - ring, by + d, p, &mut best);
                self.scan(bx + ring, by + d, p, &mut best);
            }
            // Nodes in further rings are at least `ring` buckets away.
            let reach = ring as f32 * BUCKET_PX;
            if best.0 <= reach * reach {
                break;
            }
        }
        best.1
    }

    /// Update `best` (squared distance, node) with the nodes of bucket (x, y), if on the grid.
    fn scan(&self, x: i64, y: i64, p: [f32; 2], best: &mut (f32, usize)) {
        if !(0..self.nx as i64).contains(&x) || !(0..self.ny as i64).contains(&y) {
            return;
        }
        for &i in &self.buckets[y as usize * self.nx + x as usize] {
            let d2 = dist2(self.pos[i], p);
            if d2 < best.0 {
                *best = (d2, i);
            }
        }
    }

    /// The nodes within `r` of `p`, into `out`.
    fn near(&self, p: [f32; 2], r: f32, out: &mut Vec<usize>) {
        out.clear();
        let (x0, y0) = self.bucket_of([p[0] - r, p[1] - r]);
        let (x1, y1) = self.bucket_of([p[0] + r, p[1] + r]);
        for y in y0..=y1 {
            for x in x0..=x1 {
                out.extend(self.buckets[y * self.nx + x].iter().filter(|&&i| dist2(self.pos[i], p) <= r * r));
            }
        }
    }

    /// Points from the root to `node`.
    fn path_to(&self, mut node: usize) -> Vec<[f32; 2]> {
        let mut points = vec![self.pos[node]];
        while node != 0 {
            node = self.parent[node];
            points.push(self.pos[node]);
        }
        points.reverse();
        points
    }

    /// Bucket coordinates of `p`, clamped to the grid.
    fn bucket_of(&self, p: [f32; 2]) -> (usize, usize) {
        let b = |v: f32, n: usize| ((v / BUCKET_PX).max(0.0) as usize).min(n - 1);
        (b(p[0], self.nx), b(p[1], self.ny))
    }

    fn bucket_index(&self, p: [f32; 2]) -> usize {
        let (x, y) = self.bucket_of(p);
        y * self.nx + x
    }
}

fn lerp(a: [f32; 2], b: [f32; 2], t: f32) -> [f32; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}
