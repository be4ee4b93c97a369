//! One interactive planning run, natively: the scene being edited, the score field chosen for it
//! (exact, Gaussian or learned, [`FieldKind`]), the heat kernel for drawing, the annealed
//! Langevin sampler with the state of each particle ([`ParticleState`], the classification of
//! [`crate::metrics`]), the goals each start can reach, and the forward process.
//!
//! The browser API ([`crate::web`]) only marshals this type; everything it answers is computed
//! here, so `cargo test` covers it (`tests/session.rs`). Errors are messages that name the
//! offending input (`"particles: must be in 1..=100000, got 0"`), never panics.

use std::collections::HashMap;
use std::rc::Rc;

use serde::Serialize;

use crate::eval::planning_field;
use crate::fields::{self, FieldKind, Resampling};
use crate::forward::Forward;
use crate::heat::{self, HeatLevels};
use crate::inspect::{self, AngleSummary, HistoryPoint, Profile};
use crate::map::{Grid, Map, Scene, Starts};
use crate::metrics::{self, ParticleState, RunMetrics};
use crate::model::LearnedField;
use crate::params::{
    OnCollision, SamplerParams, CELLS, LEVELS, MAX_GOALS, MAX_PARTICLES, MAX_RADIUS, MAX_SIDE, MIN_SIDE, SIZE, TRAINED_MAX_GOALS,
};
use crate::sampler::{check_particles, Sampler};
use crate::scenario::{self, Scenario};
use crate::score::ScoreGrid;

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

/// A run: the sampler, the scene and field it started with, the state of every particle.
struct Run {
    sampler: Sampler,
    scene: Scene,
    field: Rc<ScoreGrid>,
    /// Reachable goals per particle, shared by the particles of one start component.
    reachable: Vec<Rc<Vec<usize>>>,
    states: Vec<ParticleState>,
    /// Flat views of `states` for drawing: the kind byte and the goal (-1 = none).
    kinds: Vec<u8>,
    goals: Vec<i8>,
    /// Counts after each call of [`Session::step`] (and at the start).
    history: Vec<HistoryPoint>,
    /// Positions at the end of each finished level, in run order (the widest level first).
    snapshots: Vec<Vec<[f32; 2]>>,
}

impl Run {
    fn classify(&mut self) {
        let stopped = self.sampler.stopped();
        for (k, &p) in self.sampler.positions().iter().enumerate() {
            let s = ParticleState::classify(&self.scene, &self.reachable[k], p, stopped[k]);
            self.states[k] = s;
            self.kinds[k] = s.kind() as u8;
            self.goals[k] = s.goal().map_or(-1, |g| g as i8);
        }
    }

    /// How many particles are in each state, and at each goal.
    fn tally(&self) -> HistoryPoint {
        let mut p = HistoryPoint {
            iterations: self.sampler.iterations_done(),
            reached: 0,
            moving: 0,
            collided: 0,
            stranded: 0,
            per_goal: vec![0; self.scene.goals.len()],
        };
        for s in &self.states {
            match s {
                ParticleState::Moving => p.moving += 1,
                ParticleState::Reached(g) => {
                    p.reached += 1;
                    p.per_goal[*g] += 1;
                }
                ParticleState::Collided => p.collided += 1,
                ParticleState::Stranded => p.stranded += 1,
            }
        }
        p
    }

    fn record(&mut self) {
        let p = self.tally();
        self.history.push(p);
    }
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

/// Flat x, y numbers as points on a map of `grid`; `name` is the input's name in messages.
pub fn points(grid: Grid, name: &str, xy: &[f32]) -> Result<Vec<[f32; 2]>, String> {
    if !xy.len().is_multiple_of(2) {
        return Err(format!("{name}: expected x, y pairs, got {} numbers", xy.len()));
    }
    xy.chunks_exact(2)
        .enumerate()
        .map(|(i, c)| {
            if !c[0].is_finite() || !c[1].is_finite() {
                return Err(format!("{name}[{i}]: non-finite number"));
            }
            if grid.cell_of([c[0], c[1]]).is_none() {
                return Err(format!("{name}[{i}]: ({}, {}) is outside the map ({grid})", c[0], c[1]));
            }
            Ok([c[0], c[1]])
        })
        .collect()
}

/// A start region from its kind ("anywhere", "rect" = [x, y, w, h], "points" = x0 y0 ...) and
/// numbers.
pub fn starts_from(grid: Grid, kind: &str, v: &[f32]) -> Result<Starts, String> {
    match (kind, v.len()) {
        ("anywhere", _) => Ok(Starts::Anywhere),
        ("points", 0) => Err("starts: expected x, y pairs of points, got 0 numbers".into()),
        ("points", _) => Ok(Starts::Points(points(grid, "starts", v)?)),
        ("rect", 4) => {
            let r = [v[0], v[1], v[2], v[3]];
            if r.iter().any(|x| !x.is_finite()) {
                return Err("starts: non-finite number".into());
            }
            if !(r[2] > 0.0 && r[3] > 0.0) {
                return Err(format!("starts: w and h must be positive, got {} x {}", r[2], r[3]));
            }
            if r[0] < 0.0 || r[1] < 0.0 || r[0] + r[2] > grid.width as f32 || r[1] + r[3] > grid.height as f32 {
                return Err(format!("starts: the rect must lie on the map ({grid})"));
            }
            Ok(Starts::Rect(r))
        }
        ("rect", n) => Err(format!("starts: a rect needs 4 numbers (x, y, w, h), got {n}")),
        (other, _) => Err(format!("starts: unknown kind '{other}' (expected 'anywhere', 'rect' or 'points')")),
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
    /// ([`crate::import::import_files`]) and load it through [`Session::load_scenario`]: on error
    /// the current map is kept. `options` is a JSON object of [`import_options`]. Returns the
    /// import's report; its `warnings` hold the load's warnings too.
    pub fn import_files(&mut self, files: &[(String, Vec<u8>)], options: &str) -> Result<crate::import::Report, String> {
        let opts = import_options(options)?;
        let (sc, mut report) = crate::import::import_files(files, &opts).map_err(|e| e.to_string())?;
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

    // -- fields ---------------------------------------------------------------------------------

    /// Choose the field; drops the computed one if the kind changes.
    pub fn set_field(&mut self, kind: FieldKind) {
        if kind != self.kind {
            self.kind = kind;
            self.field = None;
        }
    }
    /// The chosen field.
    pub fn field_kind(&self) -> FieldKind {
        self.kind
    }

    /// Hand over burnpack weights for a learned field ("learned" replaces the embedded ones).
    pub fn load_weights(&mut self, kind: FieldKind, bytes: &[u8]) -> Result<(), String> {
        let target = kind
            .network()
            .ok_or_else(|| format!("load_weights: '{}' is not a learned field (expected learned or learned-gaussian)", kind.name()))?;
        let model = LearnedField::from_bytes_for(bytes, target).map_err(|e| format!("load_weights({}): {e}", kind.name()))?;
        match kind {
            FieldKind::Learned => self.learned = Some(model),
            _ => self.learned_gaussian = Some(model),
        }
        if self.kind == kind {
            self.field = None;
        }
        Ok(())
    }
    /// Are weights loaded for the learned Gaussian baseline?
    pub fn has_learned_gaussian(&self) -> bool {
        self.learned_gaussian.is_some()
    }
    /// Does this build embed trained weights for the learned heat-kernel field?
    pub fn has_learned() -> bool {
        !crate::model::PRETRAINED_BPK.is_empty()
    }

    /// The exact heat kernel (for drawing) and the chosen score field.
    pub fn compute(&mut self) -> Result<(), String> {
        self.compute_heat();
        self.compute_field()
    }

    /// The exact insulator heat kernel of all levels.
    pub fn compute_heat(&mut self) {
        self.heat = Some(heat::solve(&self.scene.map, &self.scene.goals));
    }

    /// The chosen score field (the exact one reuses the heat of [`Session::compute_heat`]).
    pub fn compute_field(&mut self) -> Result<(), String> {
        let (grid, resampling) = self.field_for(self.kind)?;
        self.resampling = resampling;
        self.field = Some(Rc::new(grid));
        Ok(())
    }

    /// A field of the current scene and how a learned one resampled the map (the exact field
    /// reuses the heat of [`Session::compute_heat`] and keeps it).
    fn field_for(&mut self, kind: FieldKind) -> Result<(ScoreGrid, Option<Resampling>), String> {
        Ok(match kind {
            FieldKind::Exact | FieldKind::ExactNeumann => {
                let h = match self.heat.take() {
                    Some(h) => h,
                    None => heat::solve(&self.scene.map, &self.scene.goals),
                };
                let (map, goals) = (&self.scene.map, &self.scene.goals);
                let g = if kind == FieldKind::Exact {
                    crate::fields::field_of(map, goals, &h)
                } else {
                    crate::fields::neumann_field_of(map, goals, &h)
                };
                self.heat = Some(h);
                (g, None)
            }
            FieldKind::Gaussian => (crate::fields::gaussian_field(&self.scene), None),
            FieldKind::Learned => {
                self.load_learned()?;
                let model = self.learned.as_ref().ok_or("learned: no model")?;
                let out = fields::learned(model, &self.scene, RENDER_SEED);
                (out.field, out.resampling)
            }
            FieldKind::LearnedGaussian => {
                let model = self.learned_gaussian.as_ref().ok_or(
                    "learned-gaussian: no weights loaded (call load_weights(\"learned-gaussian\", bytes) with pretrained/gaussian.bpk)",
                )?;
                let out = fields::learned(model, &self.scene, RENDER_SEED);
                (out.field, out.resampling)
            }
        })
    }

    /// Load the embedded learned heat-kernel U-net once (unless other weights were handed over):
    /// a front end may load it ahead of the first learned field (the page's spare worker).
    pub fn load_learned(&mut self) -> Result<(), String> {
        if self.learned.is_none() {
            self.learned = Some(LearnedField::pretrained().map_err(|e| format!("learned: {e}"))?);
        }
        Ok(())
    }

    /// The learned heat-kernel field of the current scene; also the warm-up pass of the page.
    pub fn learned_field(&mut self) -> Result<ScoreGrid, String> {
        self.load_learned()?;
        let model = self.learned.as_ref().ok_or("learned: no model")?;
        let out = fields::learned(model, &self.scene, RENDER_SEED);
        self.resampling = out.resampling;
        Ok(out.field)
    }

    /// Has a field been computed (or imported) for the current scene?
    pub fn has_field(&self) -> bool {
        self.field.is_some()
    }

    fn field_ref(&self) -> Result<&ScoreGrid, String> {
        self.field.as_deref().ok_or_else(|| "field: nothing computed yet (call compute() first)".into())
    }
    fn heat_ref(&self) -> Result<&HeatLevels, String> {
        self.heat.as_ref().ok_or_else(|| "heat: nothing computed yet (call compute() or compute_heat() first)".into())
    }

    /// The score field, all levels: level-major, row-major cells, (dx, dy) in d log u / d px.
    pub fn export_field(&self) -> Result<Vec<f32>, String> {
        let f = self.field_ref()?;
        let mut out = Vec::with_capacity(LEVELS * 2 * f.grid().cells());
        for i in 0..LEVELS {
            out.extend_from_slice(f.level(i).as_flattened());
        }
        Ok(out)
    }

    /// Install a field computed elsewhere (a worker), in the layout of [`Session::export_field`].
    pub fn import_field(&mut self, data: &[f32]) -> Result<(), String> {
        let grid = self.scene.map.grid();
        let len = LEVELS * grid.cells() * 2;
        if data.len() != len {
            return Err(format!("field: expected {len} floats ({LEVELS} levels x {grid} x 2), got {}", data.len()));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(format!("field: non-finite value at index {i}"));
        }
        let mut field = ScoreGrid::zeros(grid);
        for (i, level) in data.chunks_exact(grid.cells() * 2).enumerate() {
            field.level_mut(i).as_flattened_mut().copy_from_slice(level);
        }
        self.field = Some(Rc::new(field));
        Ok(())
    }

    /// The score field of one level (1-based): dx, dy per cell.
    pub fn score(&self, level: usize) -> Result<Vec<f32>, String> {
        let i = level_index(level)?;
        Ok(self.field_ref()?.level(i).iter().flat_map(|v| [v[0], v[1]]).collect())
    }

    /// The exact heat kernel of one level (1-based) after smoothing, normalised to sum 1.
    pub fn heat(&self, level: usize) -> Result<Vec<f32>, String> {
        let i = level_index(level)?;
        Ok(normalised(self.heat_ref()?.smoothed(i)))
    }

    /// All levels of [`Session::heat`], level-major.
    pub fn export_heat(&self) -> Result<Vec<f32>, String> {
        let h = self.heat_ref()?;
        let mut out = Vec::with_capacity(LEVELS * self.scene.map.grid().cells());
        for i in 0..LEVELS {
            out.extend(normalised(h.smoothed(i)));
        }
        Ok(out)
    }

    /// The plain Gaussian kernel (no insulators) of all levels for the side-by-side view: the
    /// equal-weight mixture of normals of std sigma_i at the goals, at cell centres, normalised
    /// per level.
    pub fn export_gaussian_heat(&self) -> Vec<f32> {
        let (grid, scale) = (self.scene.map.grid(), self.scene.map.scale());
        (0..LEVELS).flat_map(|i| inspect::gaussian_kernel(grid, scale, &self.scene.goals, i)).collect()
    }

    /// The network's input image as RGBA, 64 x 64 (exactly what the learned field sees: for a
    /// map of another size, the map pooled to 64, [`fields::paper_size_scene`]; the goal markers
    /// on the layer of the loaded network, [`crate::render::GoalLayer`]).
    pub fn render_image(&self) -> Vec<u8> {
        let small;
        let scene = if self.scene.map.grid() == Grid::PAPER {
            &self.scene
        } else {
            small = fields::paper_size_scene(&self.scene).0;
            &small
        };
        let layer = self.learned.as_ref().map_or(crate::render::GoalLayer::OnTop, |m| m.model().config().goal_layer);
        crate::render::render_with(scene, RENDER_SEED, layer).pixels().flat_map(|p| [p[0], p[1], p[2], 255]).collect()
    }

    // -- the run --------------------------------------------------------------------------------

    /// The collision rule of the next [`Session::reset`].
    pub fn set_rule(&mut self, rule: OnCollision) {
        self.rule = rule;
    }
    /// The collision rule.
    pub fn rule(&self) -> OnCollision {
        self.rule
    }
    /// Clip the drift per axis in the next resets (mazes and corridors along the axes).
    pub fn set_drift_clip_per_axis(&mut self, on: bool) {
        self.clip_per_axis = on;
    }
    /// The sampler parameters of a run: the robust recipe with the session's collision rule and
    /// drift clip.
    pub fn params(&self) -> SamplerParams {
        SamplerParams { drift_clip_per_axis: self.clip_per_axis, ..SamplerParams::robust(self.rule) }
    }

    /// Start a run: `n` particles from the start region, seeded, on the computed field (with the
    /// wall treatment of the robust recipe, as the CLI and `eval::run_scene` apply it).
    pub fn reset(&mut self, n: usize, seed: u64) -> Result<(), String> {
        check_particles(n)?;
        if self.scene.goals.is_empty() {
            return Err("goals: add at least one goal before starting a run".into());
        }
        let base = self.field.clone().ok_or("field: nothing computed yet (call compute() first)")?;
        let params = self.params();
        let sampler = Sampler::new(&self.scene, n, params, seed)?;
        let field = match planning_field(&base, &self.scene, &params) {
            std::borrow::Cow::Owned(pushed) => Rc::new(pushed),
            std::borrow::Cow::Borrowed(_) => base.clone(),
        };
        // Reachable goals depend only on the start component: look each component up once.
        let mut cache: HashMap<Option<u32>, Rc<Vec<usize>>> = HashMap::new();
        let goal_comps = self.scene.goal_components();
        let reachable = sampler
            .starts()
            .iter()
            .map(|&s| {
                let c = self.scene.map.component_at(s);
                cache
                    .entry(c)
                    .or_insert_with(|| Rc::new((0..goal_comps.len()).filter(|&g| c.is_some() && goal_comps[g] == c).collect()))
                    .clone()
            })
            .collect();
        let mut run = Run {
            sampler,
            scene: self.scene.clone(),
            field,
            reachable,
            states: vec![ParticleState::Moving; n],
            kinds: vec![0; n],
            goals: vec![-1; n],
            history: Vec::new(),
            snapshots: Vec::new(),
        };
        run.classify();
        run.record();
        self.run = Some(run);
        Ok(())
    }

    /// Drop the run.
    pub fn clear_run(&mut self) {
        self.run = None;
    }
    /// Is there a run?
    pub fn has_run(&self) -> bool {
        self.run.is_some()
    }

    /// Run up to `iterations` Langevin iterations; returns how many ran (fewer at the end).
    pub fn step(&mut self, iterations: usize) -> Result<usize, String> {
        let run = self.run.as_mut().ok_or("run: no run yet (call reset() first)")?;
        let before = run.sampler.iterations_done();
        let per_level = run.sampler.params().iters_per_level;
        let mut todo = iterations.min(run.sampler.params().total_iters() - before);
        // In chunks that end at level boundaries, so the positions at the end of each level
        // are kept for the level scrubber.
        while todo > 0 {
            let chunk = todo.min(per_level - run.sampler.iterations_done() % per_level);
            run.sampler.steps(chunk, run.field.as_ref(), &run.scene.map);
            todo -= chunk;
            if run.sampler.iterations_done().is_multiple_of(per_level) {
                run.snapshots.push(run.sampler.positions().to_vec());
            }
        }
        run.classify();
        if run.sampler.iterations_done() > before {
            run.record();
        }
        Ok(run.sampler.iterations_done() - before)
    }

    /// The counts after each [`Session::step`] of the run, from its start (empty without a run).
    pub fn history(&self) -> &[HistoryPoint] {
        self.run.as_ref().map_or(&[], |r| &r.history)
    }

    /// The particles' positions at the end of `level` (1-based; level 10 runs first), if the
    /// run got that far.
    pub fn snapshot(&self, level: usize) -> Result<Option<&[[f32; 2]]>, String> {
        let i = level_index(level)?;
        Ok(self.run.as_ref().and_then(|r| r.snapshots.get(LEVELS - 1 - i)).map(Vec::as_slice))
    }

    /// The heat of `level` (1-based) along the line a -> b, for the insulator kernel (needs
    /// [`Session::compute_heat`]) and the plain Gaussian kernel, `samples` points.
    pub fn cross_section(&self, level: usize, a: [f32; 2], b: [f32; 2], samples: usize) -> Result<Profile, String> {
        let i = level_index(level)?;
        if !(2..=4096).contains(&samples) {
            return Err(format!("samples: must be in 2..=4096, got {samples}"));
        }
        for (name, p) in [("a", a), ("b", b)] {
            if !p[0].is_finite() || !p[1].is_finite() {
                return Err(format!("{name}: non-finite number"));
            }
        }
        let map = &self.scene.map;
        let insulator = normalised(self.heat_ref()?.smoothed(i));
        let gaussian = inspect::gaussian_kernel(map.grid(), map.scale(), &self.scene.goals, i);
        Ok(inspect::profile(map, &insulator, &gaussian, a, b, samples))
    }

    /// The angle between the score fields `a` and `b` of `level` (1-based) in every free cell
    /// (degrees; NaN in insulators and where either field is zero), and its summary. Computes
    /// both fields for the current scene (learned ones need their weights).
    pub fn compare(&mut self, a: FieldKind, b: FieldKind, level: usize) -> Result<(Vec<f32>, AngleSummary), String> {
        let i = level_index(level)?;
        let fa = self.field_for(a)?.0;
        let fb = self.field_for(b)?.0;
        let err = inspect::angle_error(&fa, &fb, i, self.scene.map.insulators());
        let summary = inspect::summarise_angles(&err);
        Ok((err, summary))
    }

    /// The run's sampler (positions, starts, collision flags...).
    pub fn sampler(&self) -> Option<&Sampler> {
        self.run.as_ref().map(|r| &r.sampler)
    }
    /// Per-particle states of the run (empty without a run).
    pub fn states(&self) -> &[ParticleState] {
        self.run.as_ref().map_or(&[], |r| &r.states)
    }
    /// [`Session::states`] as [`ParticleKind`] bytes, for drawing.
    pub fn state_kinds(&self) -> &[u8] {
        self.run.as_ref().map_or(&[], |r| &r.kinds)
    }
    /// The goal each particle reached (-1 = none), for drawing.
    pub fn reached_goals(&self) -> &[i8] {
        self.run.as_ref().map_or(&[], |r| &r.goals)
    }
    /// Number of particles of the run (0 without a run).
    pub fn particle_count(&self) -> usize {
        self.states().len()
    }

    /// The counts of the run (all zero without a run).
    pub fn counts(&self) -> Counts {
        let Some(r) = &self.run else { return Counts::default() };
        let t = r.tally();
        let mut c = Counts {
            particles: r.states.len(),
            moving: t.moving,
            reached: t.reached,
            collided: t.collided,
            stranded: t.stranded,
            reached_per_goal: t.per_goal,
            reachable_per_goal: self.reachable_counts(),
            ..Counts::default()
        };
        c.in_obstacle = r.sampler.positions().iter().filter(|&&p| r.scene.map.is_obstacle_at(p)).count();
        c.touched = r.sampler.collided().iter().filter(|&&b| b).count();
        c.refused_moves = r.sampler.refused().iter().map(|&x| x as u64).sum();
        c
    }

    /// Per goal of the run: how many particles can reach it.
    pub fn reachable_counts(&self) -> Vec<usize> {
        let Some(r) = &self.run else { return Vec::new() };
        let mut c = vec![0; r.scene.goals.len()];
        for g in r.reachable.iter().flat_map(|v| v.iter()) {
            c[*g] += 1;
        }
        c
    }

    /// The paper's metrics of the run so far ([`metrics::evaluate`]).
    pub fn metrics(&self) -> Option<RunMetrics> {
        self.run.as_ref().map(|r| metrics::evaluate(&r.scene, &r.sampler))
    }

    /// The level of the last iteration run, 1-based (10 = the widest, run first); 10 before the
    /// first step.
    pub fn level(&self) -> usize {
        match self.sampler() {
            Some(s) if s.iterations_done() > 0 => LEVELS - ((s.iterations_done() - 1) / s.params().iters_per_level).min(LEVELS - 1),
            _ => LEVELS,
        }
    }
    /// The index of the last iteration run within its level, 1..=100 (0 before the first step).
    pub fn iteration(&self) -> usize {
        match self.sampler() {
            Some(s) if s.iterations_done() > 0 => (s.iterations_done() - 1) % s.params().iters_per_level + 1,
            _ => 0,
        }
    }
    /// Iterations done in the run.
    pub fn iterations_done(&self) -> usize {
        self.sampler().map_or(0, |s| s.iterations_done())
    }
    /// Iterations of a whole run (of the current run, or of one on the current map).
    pub fn total_iterations(&self) -> usize {
        self.sampler().map_or_else(|| self.params().for_scale(self.scene.map.scale()).total_iters(), |s| s.params().total_iters())
    }
    /// Has the run finished?
    pub fn done(&self) -> bool {
        self.sampler().is_some_and(|s| s.done())
    }
    /// Level, iteration, iterations done and in all, done.
    pub fn progress(&self) -> Progress {
        Progress {
            level: self.level(),
            iteration: self.iteration(),
            iterations_done: self.iterations_done(),
            total_iterations: self.total_iterations(),
            done: self.done(),
        }
    }

    // -- the forward process --------------------------------------------------------------------

    /// Release `n` particles at the goals; `insulated`: walls reflect them (the heat kernel),
    /// otherwise they walk through obstacles (the plain Gaussian kernel).
    pub fn forward_reset(&mut self, n: usize, seed: u64, insulated: bool) -> Result<(), String> {
        check_particles(n)?;
        self.forward = Some(Forward::new(&self.scene.map, &self.scene.goals, n, seed, insulated)?);
        Ok(())
    }
    /// Advance the forward walk to `steps` explicit steps in all (never backwards; at most twice
    /// the widest level's steps per call).
    pub fn forward_advance_to(&mut self, steps: usize) -> Result<(), String> {
        let f = self.forward.as_mut().ok_or("forward: call forward_reset() first")?;
        let widest = self.scene.map.scale().level_steps(LEVELS - 1);
        f.advance(steps.saturating_sub(f.steps()).min(widest * 2));
        Ok(())
    }
    /// The forward process, if released.
    pub fn forward(&self) -> Option<&Forward> {
        self.forward.as_ref()
    }
}

/// A seed from its decimal digits (the exact u64; JS numbers lose digits beyond 2^53).
pub fn parse_seed(s: &str) -> Result<u64, String> {
    s.trim().parse().map_err(|_| format!("seed: expected an integer 0..={}, got '{s}'", u64::MAX))
}

/// The import options of a front end, a JSON object (every field optional; `null` is absent):
/// `size` (N, the longer side, or [W, H]), `cellM`, `pool` ("any" | "majority" | "nearest"),
/// `unknown` ("obstacle" | "free"), `threshold`, `negate`, `radius`, `crop` ([x, y, w, h]),
/// `seed` (decimal string or safe integer), and also `format` ("auto" | "ros" | "movingai" |
/// "image"), `goals` ([[x, y], ...] in output cells), `particles` and `name`. An unknown or
/// ill-typed field is an error naming it (`options.size: ...`).
pub fn import_options(json: &str) -> Result<crate::import::ScenarioOptions, String> {
    use crate::import::{ScenarioOptions, Target};
    use serde_json::Value;
    let text = if json.trim().is_empty() { "{}" } else { json };
    let value: Value = serde_json::from_str(text).map_err(|e| format!("options: not JSON: {e}"))?;
    let obj = match value {
        Value::Object(o) => o,
        Value::Null => Default::default(),
        other => return Err(format!("options: expected an object {{size, pool, radius, ...}}, got {other}")),
    };
    const KNOWN: [&str; 13] =
        ["size", "cellM", "pool", "unknown", "threshold", "negate", "radius", "crop", "seed", "format", "goals", "particles", "name"];
    if let Some(k) = obj.keys().find(|k| !KNOWN.contains(&k.as_str())) {
        return Err(format!("options.{k}: unknown option (expected one of {})", KNOWN.join(", ")));
    }
    let get = |k: &str| obj.get(k).filter(|v| !v.is_null());
    let bad = |k: &str, what: &str, v: &Value| format!("options.{k}: expected {what}, got {v}");
    let whole = |k: &str, v: &Value| v.as_u64().map(|n| n as usize).ok_or_else(|| bad(k, "a whole number", v));
    let number = |k: &str, v: &Value| v.as_f64().map(|n| n as f32).ok_or_else(|| bad(k, "a number", v));
    let name = |k: &str, v: &Value| v.as_str().map(str::to_string).ok_or_else(|| bad(k, "a string", v));
    let mut o = ScenarioOptions::default();
    let size = match get("size") {
        None => None,
        Some(v) if v.is_u64() => Some(Target::Longest(whole("size", v)?)),
        Some(Value::Array(a)) if a.len() == 2 => Some(Target::Cells(whole("size", &a[0])?, whole("size", &a[1])?)),
        Some(v) => return Err(bad("size", "a number of cells or [width, height]", v)),
    };
    let cell_m = get("cellM").map(|v| number("cellM", v)).transpose()?;
    o.size = match (size, cell_m) {
        (Some(_), Some(_)) => return Err("options.cellM: give size or cellM, not both".into()),
        (Some(t), None) => Some(t),
        (None, Some(m)) => Some(Target::CellM(m)),
        (None, None) => None,
    };
    if let Some(v) = get("pool") {
        o.pool = name("pool", v)?.parse().map_err(|m| format!("options.pool: {m}"))?;
    }
    if let Some(v) = get("unknown") {
        o.unknown = Some(name("unknown", v)?.parse().map_err(|m| format!("options.unknown: {m}"))?);
    }
    if let Some(v) = get("format") {
        o.format = name("format", v)?.parse().map_err(|m| format!("options.format: {m}"))?;
    }
    o.threshold = get("threshold").map(|v| number("threshold", v)).transpose()?;
    o.negate = get("negate").map(|v| v.as_bool().ok_or_else(|| bad("negate", "true or false", v))).transpose()?;
    if let Some(v) = get("radius") {
        o.radius = whole("radius", v)?;
    }
    if let Some(v) = get("particles") {
        o.particles = whole("particles", v)?;
    }
    o.crop = match get("crop") {
        None => None,
        Some(Value::Array(a)) if a.len() == 4 => {
            let c: Vec<usize> = a.iter().map(|x| whole("crop", x)).collect::<Result<_, _>>()?;
            Some([c[0], c[1], c[2], c[3]])
        }
        Some(v) => return Err(bad("crop", "[x, y, w, h]", v)),
    };
    if let Some(v) = get("goals") {
        let list = v.as_array().ok_or_else(|| bad("goals", "a list of [x, y]", v))?;
        o.goals = list
            .iter()
            .map(|g| match g.as_array().map(Vec::as_slice) {
                Some([x, y]) => Ok([number("goals", x)?, number("goals", y)?]),
                _ => Err(bad("goals", "[x, y]", g)),
            })
            .collect::<Result<_, _>>()?;
    }
    o.seed = match get("seed") {
        None => 0,
        Some(Value::String(s)) => parse_seed(s).map_err(|m| format!("options.{m}"))?,
        Some(v) => {
            v.as_u64().filter(|&n| n <= 9_007_199_254_740_991).ok_or_else(|| bad("seed", "a decimal string or a safe integer", v))?
        }
    };
    o.name = get("name").map(|v| name("name", v)).transpose()?;
    Ok(o)
}
