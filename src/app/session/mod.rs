//! One interactive planning run, natively: the scene being edited, the score field chosen for it
//! (exact, Gaussian or learned, [`FieldKind`]), the heat kernel for drawing, the annealed
//! Langevin sampler with the state of each particle ([`ParticleState`], the classification of
//! [`crate::method::metrics`]), the goals each start can reach, and the forward process.
//!
//! The browser API ([`crate::web`]) only marshals this type; everything it answers is computed
//! here, so `cargo test` covers it (`tests/session.rs`). Errors are messages that name the
//! offending input (`"particles: must be in 1..=100000, got 0"`), never panics.

use std::rc::Rc;

use serde::Serialize;

use crate::io::scenario::{self, Scenario};
use crate::learned::fields::{FieldKind, Resampling};
use crate::learned::model::LearnedField;
use crate::method::forward::Forward;
use crate::method::heat::HeatLevels;
use crate::method::map::{Grid, Map, Scene, Starts};
use crate::method::sampler::check_particles;
use crate::method::score::ScoreGrid;
use crate::params::{
    OnCollision, SamplerParams, CELLS, LEVELS, MAX_GOALS, MAX_PARTICLES, MAX_RADIUS, MAX_SIDE, MIN_SIDE, SIZE, TRAINED_MAX_GOALS,
};

mod field;
mod inputs;
mod run;

pub use inputs::{import_options, parse_seed, points, starts_from};
use run::Run;

/// Seed of the clutter background of the network's image: fixed, so that the page shows exactly
/// what the learned field sees.
pub const RENDER_SEED: u64 = 0;
/// Floats of a whole score field of a paper-size map: levels x cells x (dx, dy) (see
/// [`Geometry::field_len`] for the current map).
pub const FIELD_LEN: usize = LEVELS * CELLS * 2;

/// The limits and sizes a front end needs, all from [`crate::params`].
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Limits {
    pub max_particles: usize,
    pub max_goals: usize,
    /// More goals than this only warn with the learned field.
    pub trained_max_goals: usize,
    /// Side of the paper's map (the default) in cells.
    pub size: usize,
    pub cells: usize,
    /// Map sides allowed, cells.
    pub min_side: usize,
    pub max_side: usize,
    /// Largest robot radius, cells.
    pub max_radius: usize,
    pub levels: usize,
    pub iters_per_level: usize,
    pub total_iterations: usize,
    /// Floats of [`Session::export_field`] on the paper's map.
    pub field_len: usize,
    /// Per level on the paper's map, 1-based order (index 0 = level 1): heat time, std and
    /// explicit steps.
    pub level_table: Vec<LevelInfo>,
}

/// The current map's size and what follows from it, for a front end.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Geometry {
    pub width: usize,
    pub height: usize,
    pub cells: usize,
    /// Robot radius, cells.
    pub radius: usize,
    /// The magnification s of [`crate::params::Scale`] (1 at 64 cells).
    pub scale: f32,
    /// Success radius around a goal, px.
    pub success_radius: f32,
    /// Floats of [`Session::export_field`].
    pub field_len: usize,
    /// Iterations per level and in all of a run on this map ([`SamplerParams::for_scale`]).
    pub iters_per_level: usize,
    pub total_iterations: usize,
    /// Per level, 1-based order: heat time, std and explicit steps on this map.
    pub level_table: Vec<LevelInfo>,
}

fn level_table(grid: Grid) -> Vec<LevelInfo> {
    let s = grid.scale();
    (0..LEVELS).map(|i| LevelInfo { heat_time: s.heat_time(i), sigma: s.sigma_px(i), explicit_steps: s.level_steps(i) }).collect()
}

/// The numbers of one level.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct LevelInfo {
    /// Heat time k = steps / 4.
    pub heat_time: f32,
    /// Free-space std, px.
    pub sigma: f32,
    /// Explicit steps 2 n^2.
    pub explicit_steps: usize,
}

impl Limits {
    /// The limits of the session's sampler recipe (the robust one).
    pub fn current() -> Limits {
        let p = SamplerParams::robust(OnCollision::Reject);
        Limits {
            max_particles: MAX_PARTICLES,
            max_goals: MAX_GOALS,
            trained_max_goals: TRAINED_MAX_GOALS,
            size: SIZE,
            cells: CELLS,
            min_side: MIN_SIDE,
            max_side: MAX_SIDE,
            max_radius: MAX_RADIUS,
            levels: LEVELS,
            iters_per_level: p.iters_per_level,
            total_iterations: p.total_iters(),
            field_len: FIELD_LEN,
            level_table: level_table(Grid::PAPER),
        }
    }
}

/// Why a goal can or cannot receive particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalState {
    /// In free space, and (if there is a run) some particle can reach it.
    Reachable,
    /// Releases heat, but no particle of the run can reach it: a wall seals it off.
    Sealed,
    /// Covered by an obstacle.
    InObstacle,
    /// In the insulating rim (within the robot radius of an obstacle, or in the frame): no heat.
    InRim,
}

/// The start region as a front end sees it: `"anywhere"`, `{"rect": [x, y, w, h]}` or
/// `{"points": [[x, y], ...]}`.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum StartRegion {
    Anywhere,
    Rect([f32; 4]),
    Points(Vec<[f32; 2]>),
}

/// The scene and the scenario settings of the last load, for a front end. The seed is a
/// decimal string: exact beyond 2^53.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ScenarioInfo {
    pub name: String,
    pub particles: usize,
    pub seed: String,
    pub goals: Vec<[f32; 2]>,
    pub starts: StartRegion,
}

/// Where a run is: level and iteration (1-based, as the paper counts), iterations done and in
/// all, finished or not.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Progress {
    pub level: usize,
    pub iteration: usize,
    pub iterations_done: usize,
    pub total_iterations: usize,
    pub done: bool,
}

/// How many particles are in each state (and more), for the status line.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Counts {
    pub particles: usize,
    pub moving: usize,
    pub reached: usize,
    pub collided: usize,
    pub stranded: usize,
    /// Particles sitting on an obstacle cell (0 unless something is wrong).
    pub in_obstacle: usize,
    /// Particles that tried at least once to enter an obstacle.
    pub touched: usize,
    /// Refused moves in all (`reject`).
    pub refused_moves: u64,
    /// Particles at each goal.
    pub reached_per_goal: Vec<usize>,
    /// Particles whose start reaches each goal (0 for a free goal: sealed off).
    pub reachable_per_goal: Vec<usize>,
}

/// One interactive planning session: a scene, its fields, a particle run, the forward process.
pub struct Session {
    scene: Scene,
    name: String,
    particles: usize,
    seed: u64,
    kind: FieldKind,
    rule: OnCollision,
    /// The robust recipe's drift clip per axis ([`SamplerParams::drift_clip_per_axis`]).
    clip_per_axis: bool,
    field: Option<Rc<ScoreGrid>>,
    heat: Option<HeatLevels>,
    run: Option<Run>,
    forward: Option<Forward>,
    learned: Option<LearnedField>,
    learned_gaussian: Option<LearnedField>,
    /// How the current learned field saw a map of another size (None: exact, or 64 x 64).
    resampling: Option<Resampling>,
}

impl Default for Session {
    fn default() -> Self {
        Session::new()
    }
}

/// A 1-based level (1..=10, as the paper counts) as a 0-based index.
pub fn level_index(level: usize) -> Result<usize, String> {
    if (1..=LEVELS).contains(&level) {
        Ok(level - 1)
    } else {
        Err(format!("level: must be 1..={LEVELS}, got {level}"))
    }
}

fn normalised(u: &[f32]) -> Vec<f32> {
    let total: f32 = u.iter().sum();
    if total > 0.0 {
        u.iter().map(|v| v / total).collect()
    } else {
        u.to_vec()
    }
}

impl Session {
    /// An empty map (only the frame insulates), no goals, exact field, `reject` rule.
    pub fn new() -> Session {
        Session {
            scene: Scene::new(Map::empty(), Vec::new()),
            name: "untitled".into(),
            particles: scenario::DEFAULT_PARTICLES,
            seed: 0,
            kind: FieldKind::Exact,
            rule: OnCollision::Reject,
            clip_per_axis: false,
            field: None,
            heat: None,
            run: None,
            forward: None,
            learned: None,
            learned_gaussian: None,
            resampling: None,
        }
    }

    // -- the scene ------------------------------------------------------------------------------

    /// The scene being edited (the run keeps the scene it started with).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The current map's size, radius and levels.
    pub fn geometry(&self) -> Geometry {
        let (grid, scale) = (self.scene.map.grid(), self.scene.map.scale());
        Geometry {
            width: grid.width,
            height: grid.height,
            cells: grid.cells(),
            radius: self.scene.map.radius(),
            scale: scale.s,
            success_radius: scale.success_radius_px(),
            field_len: LEVELS * grid.cells() * 2,
            iters_per_level: self.params().for_scale(scale).iters_per_level,
            total_iterations: self.params().for_scale(scale).total_iters(),
            level_table: level_table(grid),
        }
    }

    /// Set the map on the current grid with the current radius (`obstacles`: one per cell,
    /// row-major), the goals and the start region. Drops the computed fields; the current run
    /// goes on.
    pub fn set_map(&mut self, obstacles: Vec<bool>, goals: Vec<[f32; 2]>, starts: Starts) -> Result<(), String> {
        self.set_map_of(self.scene.map.grid(), self.scene.map.radius(), obstacles, goals, starts)
    }

    /// [`Session::set_map`] on any grid and robot radius.
    pub fn set_map_of(
        &mut self,
        grid: Grid,
        radius: usize,
        obstacles: Vec<bool>,
        goals: Vec<[f32; 2]>,
        starts: Starts,
    ) -> Result<(), String> {
        if obstacles.len() != grid.cells() {
            return Err(format!("mask: expected {} cells ({grid}), got {}", grid.cells(), obstacles.len()));
        }
        if goals.len() > MAX_GOALS {
            return Err(format!("goals: at most {MAX_GOALS} goals, got {}", goals.len()));
        }
        points(grid, "goals", &goals.iter().flatten().copied().collect::<Vec<_>>())?;
        if let Starts::Points(p) = &starts {
            points(grid, "starts", &p.iter().flatten().copied().collect::<Vec<_>>())?;
        }
        let map = Map::with_grid(grid, obstacles, radius).map_err(|e| format!("radius: {e}"))?;
        if map.free_cells() == 0 {
            return Err("mask: the map has no free cell".into());
        }
        self.scene = Scene { map, goals, starts };
        self.drop_fields();
        Ok(())
    }

    /// Load a scenario file's bytes (`docs/method.md` §10 JSON) through the same validation as
    /// the CLI ([`scenario::load`]: BOM, UTF-8, shape, limits, start region). On error the
    /// current scene is kept and the message names the field. Returns the warnings (e.g.
    /// unreachable goals, more goals than the network was trained with).
    pub fn load_scenario(&mut self, bytes: &[u8]) -> Result<Vec<String>, String> {
        let scenario::Loaded { scenario: sc, scene, warnings } = scenario::load(bytes).map_err(|e| e.to_string())?;
        self.scene = scene;
        self.name = sc.name.clone();
        self.particles = sc.particles();
        self.seed = sc.seed();
        self.drop_fields();
        Ok(warnings)
    }

    /// Import a real map from the bytes of its files, `(name, bytes)` (one map file, or a ROS
    /// YAML and the image it names, found by base name), build its scenario
    /// ([`crate::io::import::import_files`]) and load it through [`Session::load_scenario`]: on error
    /// the current map is kept. `options` is a JSON object of [`import_options`]. Returns the
    /// import's report; its `warnings` hold the load's warnings too.
    pub fn import_files(&mut self, files: &[(String, Vec<u8>)], options: &str) -> Result<crate::io::import::Report, String> {
        let opts = import_options(options)?;
        let (sc, mut report) = crate::io::import::import_files(files, &opts).map_err(|e| e.to_string())?;
        for w in self.load_scenario(sc.to_json().as_bytes())? {
            if !report.warnings.contains(&w) {
                report.warnings.push(w);
            }
        }
        Ok(report)
    }

    /// The same obstacles, goals and starts with another robot radius (0..=8 cells).
    pub fn set_radius(&mut self, radius: usize) -> Result<(), String> {
        if radius == self.scene.map.radius() {
            return Ok(());
        }
        self.scene.map = self.scene.map.with_radius(radius).map_err(|e| format!("radius: {e}"))?;
        self.drop_fields();
        Ok(())
    }

    /// How the current learned field saw a map of another size (None for 64 x 64 maps and for
    /// the analytic fields).
    pub fn resampling(&self) -> Option<Resampling> {
        self.resampling
    }

    fn drop_fields(&mut self) {
        self.resampling = None;
        self.field = None;
        self.heat = None;
        self.forward = None;
    }

    /// The current scene as a scenario (`docs/method.md` §10 JSON, obstacles as a mask): indented
    /// when `pretty`, compact otherwise.
    pub fn scenario_json(&self, name: &str, particles: usize, seed: u64, pretty: bool) -> Result<String, String> {
        check_particles(particles)?;
        let sc = Scenario::from_scene(name, &self.scene, particles, seed);
        if pretty {
            Ok(sc.to_json())
        } else {
            serde_json::to_string(&sc).map_err(|e| e.to_string())
        }
    }

    /// Warnings about the current scene (unreachable goals, goals close to walls, many goals).
    pub fn warnings(&self) -> Result<Vec<String>, String> {
        if self.scene.goals.is_empty() {
            return Ok(vec!["goals: no goal yet; add one with the goal tool".into()]);
        }
        Scenario::from_scene(&self.name, &self.scene, self.particles, self.seed).validate().map_err(|e| e.to_string())
    }

    /// Name, particle count and seed of the last loaded scenario.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Particle count of the last loaded scenario.
    pub fn scenario_particles(&self) -> usize {
        self.particles
    }
    /// Seed of the last loaded scenario.
    pub fn scenario_seed(&self) -> u64 {
        self.seed
    }

    /// The scene and the last loaded scenario's settings.
    pub fn scenario_info(&self) -> ScenarioInfo {
        let starts = match &self.scene.starts {
            Starts::Anywhere => StartRegion::Anywhere,
            Starts::Rect(r) => StartRegion::Rect(*r),
            Starts::Points(p) => StartRegion::Points(p.clone()),
        };
        ScenarioInfo {
            name: self.name.clone(),
            particles: self.particles,
            seed: self.seed.to_string(),
            goals: self.scene.goals.clone(),
            starts,
        }
    }

    /// Per goal of the current scene: in an obstacle, in the rim, sealed off from the run's
    /// particles (needs a run on this scene's goals), or reachable.
    pub fn goal_states(&self) -> Vec<GoalState> {
        let reach = self.run.as_ref().filter(|r| r.scene == self.scene).map(|_| self.reachable_counts());
        self.scene
            .goals
            .iter()
            .enumerate()
            .map(|(k, &g)| {
                if self.scene.map.is_obstacle_at(g) {
                    GoalState::InObstacle
                } else if self.scene.map.goal_component(g).is_none() {
                    GoalState::InRim
                } else if reach.as_ref().is_some_and(|c| c[k] == 0) {
                    GoalState::Sealed
                } else {
                    GoalState::Reachable
                }
            })
            .collect()
    }
}
