//! The paper's baselines (`docs/method.md` §9, §paper appendix B):
//!
//! - [`bc`]: behaviour cloning — the same U-net regresses the expert's displacement toward one
//!   goal picked at random, so MSE averages the modes; sampled as Algorithm 1;
//! - [`gaussian`]: Gaussian diffusion — the same U-net trained on the plain Gaussian kernel (no
//!   insulators), sampled as Algorithm 2 (`x <- x + eps/2 s + sqrt(eps) z`), and the goal
//!   generator of Gaussian diffusion + RRT* (Algorithm 3);
//! - [`rrt`]: the RRT* planner of that last baseline, which is given the obstacle map at
//!   inference time (the heat-kernel planner needs only the image).

pub mod bc;
pub mod gaussian;
pub mod rrt;

use crate::method::map::Scene;
use crate::method::metrics::{evaluate_positions, RunMetrics};
use crate::method::sampler::Sampler;

/// Where a baseline's particles went: the counterpart of a finished [`crate::method::sampler::Sampler`].
#[derive(Clone, Debug, Default)]
pub struct Rollout {
    pub starts: Vec<[f32; 2]>,
    pub positions: Vec<[f32; 2]>,
    /// Tried at least once to enter an obstacle.
    pub collided: Vec<bool>,
    /// Refused moves (the `reject` rule), per particle.
    pub refused: Vec<u32>,
    /// Particles for which a planner found no path (Gaussian + RRT*: they stay at their start).
    pub failed_plans: usize,
    /// Executed paths (empty unless recorded).
    pub paths: Vec<Vec<[f32; 2]>>,
}

impl Rollout {
    /// Every particle at its start, nothing done yet.
    pub fn at_starts(starts: &[[f32; 2]], record_paths: bool) -> Rollout {
        let n = starts.len();
        Rollout {
            starts: starts.to_vec(),
            positions: starts.to_vec(),
            collided: vec![false; n],
            refused: vec![0; n],
            failed_plans: 0,
            paths: vec![Vec::new(); if record_paths { n } else { 0 }],
        }
    }

    /// Where a sampler's particles are now (paths if it recorded them).
    pub fn of_sampler(s: &Sampler) -> Rollout {
        Rollout {
            starts: s.starts().to_vec(),
            positions: s.positions().to_vec(),
            collided: s.collided().to_vec(),
            refused: s.refused().to_vec(),
            failed_plans: 0,
            paths: s.paths().unwrap_or_default().to_vec(),
        }
    }

    /// The paper's metrics of this rollout on its scene.
    pub fn metrics(&self, scene: &Scene) -> RunMetrics {
        evaluate_positions(scene, &self.starts, &self.positions, &self.collided, self.refused.iter().map(|&r| r as u64).sum())
    }
}
