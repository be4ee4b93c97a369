//! Behaviour cloning (the paper's first baseline, Algorithm 1).
//!
//! - The expert: from every free cell it moves [`BC_STEP_PX`] along a collision-free shortest
//!   path (Dijkstra over the non-insulating cells with 16 move directions, no corner cutting)
//!   toward **one**
//!   goal, picked at random per demonstration among the goals its component can reach
//!   ([`demonstration`]).
//! - The learner: the same U-net as the heat kernel's, trained with MSE on that displacement
//!   field (every output pair gets the same target; sampling reads pair 0, the "stationary t"
//!   of Algorithm 1). Since the image does not say which goal the expert picked, MSE averages
//!   the modes: between two goals the learned displacement points to neither.
//! - The rollout: `x <- x + BC(y, x)` for [`BC_STEPS`] steps, no noise, with the same collision
//!   rules and box bound as the diffusion sampler.

use super::Rollout;
use crate::method::geodesic::{moves, shortest_paths};
use crate::method::map::{Map, Scene};
use crate::method::sampler::Sampler;
use crate::method::score::bilinear;
use crate::params::{OnCollision, SamplerParams, BC_STEPS, BC_STEP_PX, CELLS, LEVELS};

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

/// The learned displacement field from the network's raw 20-channel output: pair 0.
pub fn displacement_from_raw(raw: &[f32]) -> Vec<[f32; 2]> {
    assert!(raw.len() >= 2 * CELLS, "expected at least 2 x 64 x 64 channels");
    (0..CELLS).map(|c| [raw[c], raw[CELLS + c]]).collect()
}

/// Roll particles out along `field` for [`BC_STEPS`] steps, under the diffusion sampler's
/// rules ([`Sampler::step_by`]): a move whose segment touches an obstacle is a collision (`stop`
/// freezes the particle, `reject` refuses that move); a move out of the box |x| <= `bound` is
/// undone.
pub fn rollout(
    map: &Map,
    field: &[[f32; 2]],
    starts: &[[f32; 2]],
    on_collision: OnCollision,
    bound: f32,
    record_paths: bool,
) -> Result<Rollout, String> {
    let params = SamplerParams { on_collision, bound, ..SamplerParams::default() };
    let mut sampler = Sampler::with_starts(starts.to_vec(), params, 0)?;
    if record_paths {
        sampler = sampler.record_paths();
    }
    for _ in 0..BC_STEPS {
        sampler.step_by(|p| bilinear(map.grid(), field, p), map);
    }
    Ok(Rollout::of_sampler(&sampler))
}
