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
use crate::method::map::Map;
use crate::method::sampler::Sampler;
use crate::method::score::bilinear;
use crate::params::{OnCollision, SamplerParams, BC_STEPS, CELLS};

pub use crate::learned::expert::{demonstrable_goals, demonstration, expert_displacement, expert_target};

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
