//! Planning metrics (`docs/method.md` §8): success, collisions, stranded particles, the paper's KL
//! estimator and the share of each goal among the successful particles.

use serde::Serialize;

use crate::method::map::{dist, Grid, Scene};
use crate::method::sampler::Sampler;
use crate::params::KL_STD;

/// What a particle is doing, during a run or at its end: the one classification of the crate,
/// shared by the evaluation below and by the interactive [`crate::app::session::Session`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParticleState {
    /// Not (yet) within the success radius (5 px on the paper's map) of a goal reachable from its start; at the end of a run, a failure.
    Moving,
    /// Within the success radius of goal k, reachable from its start and in sight of it.
    Reached(usize),
    /// Frozen by the `stop` rule after it tried to enter an obstacle, away from every goal.
    Collided,
    /// Its start has no reachable goal (reported, not scored).
    Stranded,
}

/// The discriminant of a [`ParticleState`], as one byte per particle for drawing (`state as u8`).
#[cfg_attr(target_arch = "wasm32", wasm_bindgen::prelude::wasm_bindgen)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParticleKind {
    Moving = 0,
    Reached = 1,
    Collided = 2,
    Stranded = 3,
}

impl ParticleState {
    /// Classify a particle at `position` whose start reaches the goals `reachable`; `stopped`:
    /// frozen by a collision.
    pub fn classify(scene: &Scene, reachable: &[usize], position: [f32; 2], stopped: bool) -> ParticleState {
        if reachable.is_empty() {
            ParticleState::Stranded
        } else if let Some(g) = reached_goal(scene, reachable, position) {
            ParticleState::Reached(g)
        } else if stopped {
            ParticleState::Collided
        } else {
            ParticleState::Moving
        }
    }
    /// The state without its goal.
    pub fn kind(self) -> ParticleKind {
        match self {
            ParticleState::Moving => ParticleKind::Moving,
            ParticleState::Reached(_) => ParticleKind::Reached,
            ParticleState::Collided => ParticleKind::Collided,
            ParticleState::Stranded => ParticleKind::Stranded,
        }
    }
    /// The goal reached, if any.
    pub fn goal(self) -> Option<usize> {
        match self {
            ParticleState::Reached(g) => Some(g),
            _ => None,
        }
    }
    /// The end-of-run view: moving and collided particles both failed.
    pub fn outcome(self) -> Outcome {
        match self {
            ParticleState::Reached(g) => Outcome::Reached(g),
            ParticleState::Stranded => Outcome::Stranded,
            ParticleState::Moving | ParticleState::Collided => Outcome::Failed,
        }
    }
}

/// What became of one particle at the end of a run (the coarse view of [`ParticleState`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Outcome {
    /// Ended within the success radius of goal k, reachable from its start.
    Reached(usize),
    /// Its start has no reachable goal (reported, not scored).
    Stranded,
    /// Has a reachable goal but did not end near one (for example frozen by `stop`).
    Failed,
}

/// Classify a particle from its start and end positions.
pub fn classify(scene: &Scene, start: [f32; 2], end: [f32; 2]) -> Outcome {
    ParticleState::classify(scene, &scene.reachable_goals(start), end, false).outcome()
}

/// The nearest goal among `candidates` within the success radius of `p` (5 px on the paper's
/// map, scaled with the map: [`crate::params::Scale::success_radius_px`]) and in sight of it
/// (the straight segment to the goal touches no blocked cell, so that a particle behind a wall
/// near the goal has not reached it), if any.
pub fn reached_goal(scene: &Scene, candidates: &[usize], p: [f32; 2]) -> Option<usize> {
    let radius = scene.map.scale().success_radius_px();
    candidates
        .iter()
        .map(|&g| (g, dist(scene.goals[g], p)))
        .filter(|&(g, d)| d <= radius && !scene.map.segment_hits_obstacle(p, scene.goals[g]))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(g, _)| g)
}

/// The paper's KL estimator over final positions (signed):
/// `mean_i(-ln(N p(x_i) + 1e-10))`, p the sum over goals of 2-D normals of std 0.1563
/// (normalised units). Floor about -6.48 at N = 100.
pub fn kl(grid: Grid, goals: &[[f32; 2]], positions: &[[f32; 2]]) -> f64 {
    let n = positions.len() as f64;
    if n == 0.0 {
        return f64::NAN;
    }
    let s2 = (KL_STD as f64).powi(2);
    let norm = 1.0 / (2.0 * std::f64::consts::PI * s2);
    let goals: Vec<[f32; 2]> = goals.iter().map(|&g| grid.to_unit(g)).collect();
    let total: f64 = positions
        .iter()
        .map(|&p| {
            let pu = grid.to_unit(p);
            let density: f64 = goals
                .iter()
                .map(|gu| {
                    let (dx, dy) = (pu[0] as f64 - gu[0] as f64, pu[1] as f64 - gu[1] as f64);
                    norm * (-(dx * dx + dy * dy) / (2.0 * s2)).exp()
                })
                .sum();
            -(n * density + 1e-10).ln()
        })
        .sum();
    total / n
}

/// The metrics of one planning run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunMetrics {
    pub particles: usize,
    /// successes / particles with a reachable goal; None when no particle has one.
    pub success_rate: Option<f64>,
    /// particles that tried at least once to enter an obstacle / all particles.
    pub collision_rate: f64,
    /// Total refused moves (`reject`).
    pub refused_moves: u64,
    /// Particles whose start has no reachable goal.
    pub stranded: usize,
    /// The paper's KL over the final positions of the scored (non-stranded) particles: a
    /// particle shut in a pocket with no goal says nothing about the planner.
    pub kl: f64,
    /// The same estimator over all particles, stranded ones included.
    pub kl_all: f64,
    /// Share of the successful particles at each goal, in the scene's order (0 for a goal no
    /// particle reached, e.g. an unreachable one).
    pub mode_shares: Vec<f64>,
    /// Goals in an insulator: unreachable from anywhere.
    pub unreachable_goals: Vec<usize>,
}

/// Evaluate a finished (or running) sampler on its scene.
pub fn evaluate(scene: &Scene, sampler: &Sampler) -> RunMetrics {
    let refused = sampler.refused().iter().map(|&r| r as u64).sum();
    let states = states_of(scene, sampler.starts(), sampler.positions(), sampler.stopped());
    evaluate_states(scene, &states, sampler.positions(), sampler.collided(), refused)
}

/// Evaluate any planner from its particles' starts, final positions and collision flags (a
/// particle that collided and ended away from the goals counts as [`ParticleState::Collided`]).
pub fn evaluate_positions(scene: &Scene, starts: &[[f32; 2]], ends: &[[f32; 2]], collided: &[bool], refused_moves: u64) -> RunMetrics {
    let states = states_of(scene, starts, ends, collided);
    evaluate_states(scene, &states, ends, collided, refused_moves)
}

/// The state of each particle from its start, position and stop flag.
pub fn states_of(scene: &Scene, starts: &[[f32; 2]], ends: &[[f32; 2]], stopped: &[bool]) -> Vec<ParticleState> {
    let goal_comps = scene.goal_components();
    let reach = |s: [f32; 2]| -> Vec<usize> {
        let c = scene.map.component_at(s);
        (0..scene.goals.len()).filter(|&g| c.is_some() && goal_comps[g] == c).collect()
    };
    starts
        .iter()
        .zip(ends)
        .enumerate()
        .map(|(k, (&s, &e))| ParticleState::classify(scene, &reach(s), e, stopped.get(k).copied().unwrap_or(false)))
        .collect()
}

/// The metrics of particles already classified.
pub fn evaluate_states(scene: &Scene, states: &[ParticleState], ends: &[[f32; 2]], collided: &[bool], refused_moves: u64) -> RunMetrics {
    let outcomes: Vec<Outcome> = states.iter().map(|s| s.outcome()).collect();
    let n = outcomes.len();
    let stranded = outcomes.iter().filter(|o| **o == Outcome::Stranded).count();
    let mut per_goal = vec![0usize; scene.goals.len()];
    for o in &outcomes {
        if let Outcome::Reached(g) = o {
            per_goal[*g] += 1;
        }
    }
    let successes: usize = per_goal.iter().sum();
    let scored_positions: Vec<[f32; 2]> = outcomes.iter().zip(ends).filter(|(o, _)| **o != Outcome::Stranded).map(|(_, &p)| p).collect();
    let scored = n - stranded;
    RunMetrics {
        particles: n,
        success_rate: (scored > 0).then(|| successes as f64 / scored as f64),
        collision_rate: collided.iter().filter(|&&c| c).count() as f64 / n.max(1) as f64,
        refused_moves,
        stranded,
        kl: kl(scene.map.grid(), &scene.goals, &scored_positions),
        kl_all: kl(scene.map.grid(), &scene.goals, ends),
        mode_shares: per_goal.iter().map(|&c| if successes > 0 { c as f64 / successes as f64 } else { 0.0 }).collect(),
        unreachable_goals: scene.unreachable_goals(),
    }
}
