//! Gaussian diffusion (the paper's second and third baselines, Algorithms 2 and 3).
//!
//! - Algorithm 2: the U-net trained on the plain Gaussian kernel (no insulators) moves the
//!   particles with the plain Langevin update [`SamplerParams::langevin`], obstacles and all;
//!   it runs on the ordinary [`Sampler`], so collisions are counted the same way.
//! - Algorithm 3: the same update only *generates a goal* per particle (in state space, no
//!   collision checks), then [`rrt::plan`] plans the motion from the particle's start to it
//!   against the obstacle map. A failed plan leaves the particle at its start (the paper's
//!   rule). This baseline is given the obstacle map at inference time; the heat kernel is not.

use rand::rngs::StdRng;
use rand::SeedableRng;

use super::rrt::{self, RrtParams};
use super::Rollout;
use crate::method::map::Map;
use crate::method::sampler::Sampler;
use crate::method::score::ScoreField;
use crate::params::{OnCollision, SamplerParams};

/// Algorithm 3, first half: one goal per start, drawn by the Langevin update on `field` in
/// free state space (no obstacle checks).
pub fn generate_goals(field: &(impl ScoreField + ?Sized), starts: &[[f32; 2]], seed: u64) -> Result<Vec<[f32; 2]>, String> {
    let mut sampler = Sampler::with_starts(starts.to_vec(), SamplerParams::langevin(OnCollision::Reject), seed)?;
    sampler.run(field, &Map::empty());
    Ok(sampler.positions().to_vec())
}

/// Algorithm 3, second half: plan from each start to its goal with RRT*; the particle ends at
/// its goal along the planned (collision-free) path, or stays at its start if planning fails.
pub fn plan_to_goals(map: &Map, starts: &[[f32; 2]], goals: &[[f32; 2]], params: &RrtParams, seed: u64, record_paths: bool) -> Rollout {
    let mut out = Rollout::at_starts(starts, record_paths);
    let mut rng = StdRng::seed_from_u64(seed);
    for (k, (&s, &g)) in starts.iter().zip(goals).enumerate() {
        match rrt::plan(map, s, g, params, &mut rng) {
            Ok(path) => {
                out.positions[k] = g;
                if record_paths {
                    out.paths[k] = path.points;
                }
            }
            Err(_) => {
                out.failed_plans += 1;
                if record_paths {
                    out.paths[k] = vec![s];
                }
            }
        }
    }
    out
}
