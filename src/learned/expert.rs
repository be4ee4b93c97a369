//! The behaviour-cloning expert (the paper's Algorithm 1): from every free cell it moves
//! [`BC_STEP_PX`] along a collision-free shortest path (Dijkstra over the non-insulating cells
//! with 16 move directions, no corner cutting) toward one goal, picked per demonstration among
//! the goals its component can reach. Its demonstrations are the BC network's training target
//! ([`crate::learned::train`]); the baseline that rolls the learned policy out is
//! `evaluation::baselines::bc`.

use crate::method::geodesic::{moves, shortest_paths};
use crate::method::map::{Map, Scene};
use crate::params::{BC_STEP_PX, CELLS, LEVELS};

/// The expert's displacement (px) from every cell toward `goal`: [`BC_STEP_PX`] toward the next
/// cell of its shortest path, the rest of the way inside the goal's cell, zero where the goal
/// cannot be reached.
pub fn expert_displacement(map: &Map, goal: [f32; 2]) -> Vec<[f32; 2]> {
    let dist = shortest_paths(map, goal);
    let ins = map.insulators();
    let grid = map.grid();
    let mut out = vec![[0.0; 2]; grid.cells()];
    for c in 0..grid.cells() {
        if !dist[c].is_finite() {
            continue;
        }
        let centre = grid.centre(c);
        let target = if dist[c] == 0.0 {
            goal
        } else {
            let next = moves(grid, ins, c)
                .min_by(|a, b| (dist[a.0] + a.1).total_cmp(&(dist[b.0] + b.1)))
                .map(|(n, _)| n)
                .expect("a reachable cell has a move");
            grid.centre(next)
        };
        let d = [target[0] - centre[0], target[1] - centre[1]];
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if len > 0.0 {
            let s = len.min(BC_STEP_PX) / len;
            out[c] = [d[0] * s, d[1] * s];
        }
    }
    out
}

/// The goals an expert demonstration may head for: those in a component (not sealed in an
/// insulator).
pub fn demonstrable_goals(scene: &Scene) -> Vec<usize> {
    scene.goal_components().iter().enumerate().filter(|(_, c)| c.is_some()).map(|(i, _)| i).collect()
}

/// One demonstration: in each free component, the expert heads for goal number
/// `pick % (goals of that component)` (so from outside a sealed room it always heads for an
/// open goal); zero motion in components without a goal.
pub fn demonstration(scene: &Scene, pick: u64) -> Vec<[f32; 2]> {
    let comps = scene.map.components();
    let goal_comps = scene.goal_components();
    let mut out = vec![[0.0; 2]; scene.map.grid().cells()];
    let mut seen: Vec<u32> = Vec::new();
    for gc in goal_comps.iter().flatten() {
        if seen.contains(gc) {
            continue;
        }
        seen.push(*gc);
        let here: Vec<usize> = (0..scene.goals.len()).filter(|&g| goal_comps[g] == Some(*gc)).collect();
        let field = expert_displacement(&scene.map, scene.goals[here[(pick % here.len() as u64) as usize]]);
        for c in 0..out.len() {
            if comps[c] == *gc {
                out[c] = field[c];
            }
        }
    }
    out
}

/// A demonstration as a training target: the U-net's 20 planar channels, every level's pair
/// holding the same displacement field.
pub fn expert_target(scene: &Scene, pick: u64) -> Vec<f32> {
    let disp = demonstration(scene, pick);
    let mut out = vec![0.0; 2 * LEVELS * CELLS];
    for l in 0..LEVELS {
        for (c, d) in disp.iter().enumerate() {
            out[(2 * l) * CELLS + c] = d[0];
            out[(2 * l + 1) * CELLS + c] = d[1];
        }
    }
    out
}
