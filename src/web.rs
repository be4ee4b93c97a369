//! The browser API (`wasm-pack build --target web`): one [`Planner`] per map, typed arrays
//! across the boundary, no per-particle calls. Every fallible call returns a JS exception with a
//! message (`Result<_, JsError>`); inputs are checked before they reach code that could panic,
//! and the panic hook prints any remaining panic to the console.
//!
//! The page never re-implements the method: the heat kernel, the score fields (exact, Gaussian,
//! learned), the sampler, the classification of particles and the forward process all run here.
//!
//! Typical use from JavaScript:
//! ```js
//! const p = new Planner();
//! p.load_scenario(json);          // or p.set_map(mask, goals, starts)
//! p.set_field("exact");           // "exact" | "gaussian" | "learned" | "learned-gaussian"
//! // (the Gaussian baseline's U-net is not embedded: p.load_weights("learned-gaussian", bytes))
//! p.compute();                    // heat kernel + score field of the chosen kind
//! p.reset(10000, 7);              // particles from the start region
//! p.step(5);                      // five Langevin iterations
//! const xy = p.positions();       // Float32Array, x0 y0 x1 y1 ...
//! const st = p.statuses();        // Uint8Array, see STATUS_*
//! ```

use std::borrow::Cow;
use std::rc::Rc;

use wasm_bindgen::prelude::*;

use crate::eval::planning_field;
use crate::fields::FieldKind;
use crate::forward::Forward;
use crate::heat::{self, HeatLevels};
use crate::map::{Map, Scene, Starts};
use crate::metrics;
use crate::model::LearnedField;
use crate::params::{heat_time, level_steps, sigma_px, OnCollision, SamplerParams, CELLS, LEVELS, SIZE};
use crate::sampler::Sampler;
use crate::scenario::{self, Scenario};
use crate::score::ScoreGrid;

/// Particle status codes of [`Planner::statuses`].
pub const STATUS_MOVING: u8 = 0;
/// Within 5 px of a goal reachable from its start.
pub const STATUS_REACHED: u8 = 1;
/// Frozen by the `stop` rule after it tried to enter an obstacle.
pub const STATUS_COLLIDED: u8 = 2;
/// Its start has no reachable goal.
pub const STATUS_STRANDED: u8 = 3;

/// Largest particle count of one run.
pub const MAX_RUN_PARTICLES: usize = 100_000;
/// Largest number of goals the page may place.
pub const MAX_GOALS: usize = 16;

const FIELD_LEN: usize = LEVELS * CELLS * 2;

#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

/// The crate version (for the page's footer and cache busting).
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// Number of levels (10).
#[wasm_bindgen]
pub fn levels() -> usize {
    LEVELS
}

/// Map side in cells (64).
#[wasm_bindgen]
pub fn map_size() -> usize {
    SIZE
}

/// Heat time k of level `level` (1-based, 1..=10, as the paper counts).
#[wasm_bindgen]
pub fn level_heat_time(level: usize) -> Result<f32, JsError> {
    Ok(heat_time(level_index(level)?))
}

/// Free-space std sigma of level `level` (1-based), px.
#[wasm_bindgen]
pub fn level_sigma(level: usize) -> Result<f32, JsError> {
    Ok(sigma_px(level_index(level)?))
}

/// Explicit steps of level `level` (1-based): 2 n^2.
#[wasm_bindgen]
pub fn level_explicit_steps(level: usize) -> Result<usize, JsError> {
    Ok(level_steps(level_index(level)?))
}

fn level_index(level: usize) -> Result<usize, JsError> {
    if (1..=LEVELS).contains(&level) {
        Ok(level - 1)
    } else {
        Err(JsError::new(&format!("level: must be 1..={LEVELS}, got {level}")))
    }
}

fn err(msg: impl AsRef<str>) -> JsError {
    JsError::new(msg.as_ref())
}

/// One planning run: the sampler, the scene and field it started with, and the goals each
/// particle can reach.
struct Run {
    sampler: Sampler,
    scene: Scene,
    field: Rc<ScoreGrid>,
    /// Reachable goals per particle (by start component).
    reachable: Vec<Rc<Vec<usize>>>,
    /// Per-particle status and reached goal, refreshed after each step.
    status: Vec<u8>,
    goal: Vec<i8>,
}

impl Run {
    fn new(scene: Scene, field: Rc<ScoreGrid>, n: usize, params: SamplerParams, seed: u64) -> Result<Run, JsError> {
        let sampler = Sampler::new(&scene, n, params, seed).map_err(err)?;
        // The wall treatment of the robust recipe, exactly as the CLI applies it.
        let field = match planning_field(&field, &scene, &params) {
            Cow::Owned(pushed) => Rc::new(pushed),
            Cow::Borrowed(_) => field.clone(),
        };
        // Reachable goals depend only on the start component: look each component up once.
        let mut by_component: std::collections::HashMap<Option<u32>, Rc<Vec<usize>>> = Default::default();
        let goal_comps = scene.goal_components();
        let reachable = sampler
            .starts()
            .iter()
            .map(|&s| {
                let c = scene.map.component_at(s);
                by_component
                    .entry(c)
                    .or_insert_with(|| {
                        Rc::new(match c {
                            None => Vec::new(),
                            Some(c) => (0..scene.goals.len()).filter(|&g| goal_comps[g] == Some(c)).collect(),
                        })
                    })
                    .clone()
            })
            .collect();
        let mut run = Run { sampler, scene, field, reachable, status: vec![0; n], goal: vec![-1; n] };
        run.classify();
        Ok(run)
    }

    fn classify(&mut self) {
        let stopped = self.sampler.stopped();
        for (k, &p) in self.sampler.positions().iter().enumerate() {
            let reach = &self.reachable[k];
            let (s, g) = if reach.is_empty() {
                (STATUS_STRANDED, -1)
            } else if let Some(g) = metrics::reached_goal(&self.scene, reach, p) {
                (STATUS_REACHED, g as i8)
            } else if stopped[k] {
                (STATUS_COLLIDED, -1)
            } else {
                (STATUS_MOVING, -1)
            };
            self.status[k] = s;
            self.goal[k] = g;
        }
    }
}

/// A map, its goals and start region, the fields computed for it, and a particle run.
#[wasm_bindgen]
pub struct Planner {
    scene: Scene,
    name: String,
    particles: usize,
    seed: u64,
    kind: FieldKind,
    rule: OnCollision,
    field: Option<Rc<ScoreGrid>>,
    heat: Option<HeatLevels>,
    run: Option<Run>,
    forward: Option<Forward>,
    learned: Option<LearnedField>,
    learned_gaussian: Option<LearnedField>,
}

impl Default for Planner {
    fn default() -> Self {
        Planner::new()
    }
}

#[wasm_bindgen]
impl Planner {
    /// An empty map (only the frame insulates), no goals, exact field, `reject` rule.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Planner {
        Planner {
            scene: Scene::new(Map::empty(), Vec::new()),
            name: "untitled".into(),
            particles: scenario::DEFAULT_PARTICLES,
            seed: 0,
            kind: FieldKind::Exact,
            rule: OnCollision::Reject,
            field: None,
            heat: None,
            run: None,
            forward: None,
            learned: None,
            learned_gaussian: None,
        }
    }

    // -- the map ---------------------------------------------------------------------------

    /// Set the map: `mask` has 4096 bytes (row-major, non-zero = obstacle); `goals` holds
    /// x0 y0 x1 y1 ... in pixels; `starts_kind` is "anywhere" (all free space, `starts` ignored),
    /// "rect" (`starts` = [x, y, w, h]) or "points" (`starts` = x0 y0 x1 y1 ...).
    /// Drops the computed fields (call [`Planner::compute`] again); the current run goes on.
    pub fn set_map(&mut self, mask: &[u8], goals: &[f32], starts_kind: &str, starts: &[f32]) -> Result<(), JsError> {
        if mask.len() != CELLS {
            return Err(err(format!("mask: expected {CELLS} cells (64 x 64), got {}", mask.len())));
        }
        let goals = parse_goals(goals)?;
        let starts = match (starts_kind, starts.len()) {
            ("anywhere", _) => Starts::Anywhere,
            ("points", n) => {
                if n == 0 || !n.is_multiple_of(2) {
                    return Err(err(format!("starts: expected x, y pairs of points, got {n} numbers")));
                }
                let pts = parse_points("starts", starts)?;
                Starts::Points(pts)
            }
            ("rect", 4) => {
                let r = [starts[0], starts[1], starts[2], starts[3]];
                if r.iter().any(|v| !v.is_finite()) {
                    return Err(err("starts: non-finite number"));
                }
                if !(r[2] > 0.0 && r[3] > 0.0) {
                    return Err(err(format!("starts: w and h must be positive, got {} x {}", r[2], r[3])));
                }
                if r[0] < 0.0 || r[1] < 0.0 || r[0] + r[2] > SIZE as f32 || r[1] + r[3] > SIZE as f32 {
                    return Err(err("starts: the rect must lie on the map (0..64)"));
                }
                Starts::Rect(r)
            }
            ("rect", n) => return Err(err(format!("starts: a rect needs 4 numbers (x, y, w, h), got {n}"))),
            (other, _) => return Err(err(format!("starts: unknown kind '{other}' (expected 'anywhere', 'rect' or 'points')"))),
        };
        let map = Map::new(mask.iter().map(|&b| b != 0).collect());
        if map.free_cells() == 0 {
            return Err(err("mask: the map has no free cell"));
        }
        self.scene = Scene { map, goals, starts };
        self.field = None;
        self.heat = None;
        self.forward = None;
        Ok(())
    }

    /// Load a scenario (SPEC section 10 JSON). On error the current map is kept and the message
    /// names the field. Returns the warnings (e.g. unreachable goals) as an array of strings.
    pub fn load_scenario(&mut self, json: &str) -> Result<Vec<String>, JsError> {
        let sc = scenario::parse(json).map_err(|e| err(e.to_string()))?;
        let (scene, warnings) = sc.to_scene().map_err(|e| err(e.to_string()))?;
        if scene.goals.len() > MAX_GOALS {
            return Err(err(format!("goals: at most {MAX_GOALS} goals, got {}", scene.goals.len())));
        }
        self.scene = scene;
        self.name = sc.name.clone();
        self.particles = sc.particles();
        self.seed = sc.seed();
        self.field = None;
        self.heat = None;
        self.forward = None;
        Ok(warnings)
    }

    /// The current map as a scenario (SPEC section 10 JSON; obstacles as a mask). `pretty`
    /// gives the indented form for export; the compact form suits the URL.
    pub fn scenario_json(&self, name: &str, particles: usize, seed: u64, pretty: bool) -> Result<String, JsError> {
        let sc = Scenario::from_scene(name, &self.scene, particles, seed);
        if pretty {
            Ok(sc.to_json())
        } else {
            serde_json::to_string(&sc).map_err(|e| err(e.to_string()))
        }
    }

    /// Warnings about the current map (unreachable goals, goals too close to walls...).
    pub fn warnings(&self) -> Result<Vec<String>, JsError> {
        if self.scene.goals.is_empty() {
            return Ok(vec!["goals: no goal yet; add one with the goal tool".into()]);
        }
        let sc = Scenario::from_scene(&self.name, &self.scene, self.particles, self.seed);
        sc.validate().map_err(|e| err(e.to_string()))
    }

    /// Scenario name (from the last load).
    pub fn name(&self) -> String {
        self.name.clone()
    }
    /// Particle count of the last loaded scenario.
    pub fn scenario_particles(&self) -> usize {
        self.particles
    }
    /// Seed of the last loaded scenario.
    pub fn scenario_seed(&self) -> u64 {
        self.seed
    }

    /// Obstacle cells, 4096 bytes (1 = obstacle).
    pub fn obstacles(&self) -> Vec<u8> {
        self.scene.map.obstacles().iter().map(|&b| b as u8).collect()
    }
    /// Insulator cells (dilated obstacles plus the frame), 4096 bytes.
    pub fn insulators(&self) -> Vec<u8> {
        self.scene.map.insulators().iter().map(|&b| b as u8).collect()
    }
    /// Goals, x0 y0 x1 y1 ... px.
    pub fn goals(&self) -> Vec<f32> {
        self.scene.goals.iter().flat_map(|g| [g[0], g[1]]).collect()
    }
    /// "anywhere", "rect" or "points".
    pub fn starts_kind(&self) -> String {
        match self.scene.starts {
            Starts::Anywhere => "anywhere",
            Starts::Rect(_) => "rect",
            Starts::Points(_) => "points",
        }
        .into()
    }
    /// The start region: [] (anywhere), [x, y, w, h] (rect) or x0 y0 x1 y1 ... (points).
    pub fn starts(&self) -> Vec<f32> {
        match &self.scene.starts {
            Starts::Anywhere => Vec::new(),
            Starts::Rect(r) => r.to_vec(),
            Starts::Points(p) => p.iter().flat_map(|q| [q[0], q[1]]).collect(),
        }
    }

    /// Per goal: 0 = reachable (in free space), 1 = covered by an obstacle, 2 = in the
    /// insulating rim (within one cell of an obstacle, or in the frame): releases no heat.
    pub fn goal_states(&self) -> Vec<u8> {
        self.scene
            .goals
            .iter()
            .map(|&g| {
                if self.scene.map.is_obstacle_at(g) {
                    1
                } else if self.scene.map.goal_component(g).is_none() {
                    2
                } else {
                    0
                }
            })
            .collect()
    }

    // -- fields ----------------------------------------------------------------------------

    /// Choose the field: "exact", "gaussian" (analytic, no insulators), "learned" (the heat
    /// kernel's U-net) or "learned-gaussian" (the Gaussian-diffusion baseline's U-net, after
    /// [`Planner::load_weights`]). Drops the computed field.
    pub fn set_field(&mut self, kind: &str) -> Result<(), JsError> {
        let k: FieldKind = kind.parse().map_err(|e: String| err(format!("field: {e}")))?;
        if k != self.kind {
            self.kind = k;
            self.field = None;
        }
        Ok(())
    }
    /// The chosen field's name.
    pub fn field(&self) -> String {
        self.kind.name().into()
    }
    /// Hand over burnpack weights for a learned field: "learned-gaussian" (the page fetches
    /// `gaussian.bpk`) or "learned" (replaces the embedded heat-kernel weights). Drops the
    /// computed field if it is of that kind.
    pub fn load_weights(&mut self, kind: &str, bytes: &[u8]) -> Result<(), JsError> {
        let k: FieldKind = kind.parse().map_err(|e: String| err(format!("load_weights: {e}")))?;
        let Some(target) = k.network() else {
            return Err(err(format!("load_weights: '{kind}' is not a learned field (expected learned or learned-gaussian)")));
        };
        let model = Some(LearnedField::from_bytes_for(bytes, target).map_err(|e| err(format!("load_weights({kind}): {e}")))?);
        if k == FieldKind::Learned {
            self.learned = model;
        } else {
            self.learned_gaussian = model;
        }
        if self.kind == k {
            self.field = None;
        }
        Ok(())
    }
    /// Are weights loaded for the learned Gaussian baseline?
    pub fn has_learned_gaussian(&self) -> bool {
        self.learned_gaussian.is_some()
    }
    /// Does this build embed trained weights for the learned U-net field?
    pub fn has_learned(&self) -> bool {
        !crate::model::PRETRAINED_BPK.is_empty()
    }

    /// Compute the exact heat kernel (for drawing) and the chosen score field for the map.
    pub fn compute(&mut self) -> Result<(), JsError> {
        self.compute_heat();
        self.compute_field()
    }

    /// The exact insulator heat kernel of all ten levels (for the overlays).
    pub fn compute_heat(&mut self) {
        self.heat = Some(heat::solve(&self.scene.map, &self.scene.goals));
    }

    /// The chosen score field (the exact one reuses the heat of [`Planner::compute_heat`]).
    pub fn compute_field(&mut self) -> Result<(), JsError> {
        let grid = match self.kind {
            FieldKind::Exact => {
                if self.heat.is_none() {
                    self.compute_heat();
                }
                heat::score_fields(&self.scene.map, self.heat.as_ref().expect("just computed"))
            }
            FieldKind::Gaussian => heat::gaussian_field(&self.scene),
            FieldKind::Learned => self.learned_field()?,
            FieldKind::LearnedGaussian => {
                let model = self.learned_gaussian.as_ref().ok_or_else(|| err("learned-gaussian: no weights loaded (call load_weights(\"learned-gaussian\", bytes) with pretrained/gaussian.bpk)"))?;
                model.fields(&self.network_image()?)
            }
        };
        self.field = Some(Rc::new(grid));
        Ok(())
    }

    /// Load the U-net and run it `passes` times on the current map, so that the first real
    /// re-plan with the learned field does not pay for loading and for the engine's tier-up.
    /// Returns the last pass's duration in ms. Keeps the current field.
    pub fn warm_up(&mut self, passes: usize) -> Result<f64, JsError> {
        let mut last = 0.0;
        for _ in 0..passes.max(1) {
            let t0 = js_sys::Date::now();
            self.learned_field()?;
            last = js_sys::Date::now() - t0;
        }
        Ok(last)
    }

    /// Has a field been computed (or imported) for the current map?
    pub fn has_field(&self) -> bool {
        self.field.is_some()
    }

    /// The score field, all levels: level-major, then row-major cells, then (dx, dy) in
    /// d log u / d px. 81 920 floats.
    pub fn export_field(&self) -> Result<Vec<f32>, JsError> {
        let f = self.field.as_ref().ok_or_else(|| err("field: nothing computed yet (call compute() first)"))?;
        let mut out = Vec::with_capacity(FIELD_LEN);
        for i in 0..LEVELS {
            for v in f.level(i) {
                out.push(v[0]);
                out.push(v[1]);
            }
        }
        Ok(out)
    }

    /// Install a field computed elsewhere (e.g. in a worker) in the layout of
    /// [`Planner::export_field`].
    pub fn import_field(&mut self, data: &[f32]) -> Result<(), JsError> {
        if data.len() != FIELD_LEN {
            return Err(err(format!("field: expected {FIELD_LEN} floats (10 levels x 64 x 64 x 2), got {}", data.len())));
        }
        if let Some(i) = data.iter().position(|v| !v.is_finite()) {
            return Err(err(format!("field: non-finite value at index {i}")));
        }
        let levels = (0..LEVELS)
            .map(|i| data[i * CELLS * 2..(i + 1) * CELLS * 2].chunks_exact(2).map(|c| [c[0], c[1]]).collect())
            .collect();
        self.field = Some(Rc::new(ScoreGrid::from_levels(levels)));
        Ok(())
    }

    /// The score field of one level (1-based) for drawing: 8192 floats (dx, dy per cell).
    pub fn score(&self, level: usize) -> Result<Vec<f32>, JsError> {
        let i = level_index(level)?;
        let f = self.field.as_ref().ok_or_else(|| err("field: nothing computed yet (call compute() first)"))?;
        Ok(f.level(i).iter().flat_map(|v| [v[0], v[1]]).collect())
    }

    /// The exact heat kernel of one level (1-based) after smoothing, normalised to sum 1
    /// (4096 floats; zero in insulators up to the smoothing).
    pub fn heat(&self, level: usize) -> Result<Vec<f32>, JsError> {
        let i = level_index(level)?;
        let h = self.heat.as_ref().ok_or_else(|| err("heat: nothing computed yet (call compute() or compute_heat() first)"))?;
        Ok(normalised(h.smoothed(i)))
    }

    /// All ten levels of [`Planner::heat`], level-major (40 960 floats).
    pub fn export_heat(&self) -> Result<Vec<f32>, JsError> {
        let h = self.heat.as_ref().ok_or_else(|| err("heat: nothing computed yet (call compute() or compute_heat() first)"))?;
        Ok((0..LEVELS).flat_map(|i| normalised(h.smoothed(i))).collect())
    }

    /// The plain Gaussian kernel (no insulators) of all ten levels for the side-by-side view:
    /// the equal-weight mixture of normals of std sigma_i at the goals, at cell centres,
    /// normalised per level (40 960 floats).
    pub fn export_gaussian_heat(&self) -> Vec<f32> {
        let goals = &self.scene.goals;
        let mut out = vec![0.0f32; LEVELS * CELLS];
        if goals.is_empty() {
            return out;
        }
        for i in 0..LEVELS {
            let s2 = sigma_px(i) * sigma_px(i);
            let level = &mut out[i * CELLS..(i + 1) * CELLS];
            for (c, v) in level.iter_mut().enumerate() {
                let p = [(c % SIZE) as f32 + 0.5, (c / SIZE) as f32 + 0.5];
                *v = goals.iter().map(|g| (-((g[0] - p[0]).powi(2) + (g[1] - p[1]).powi(2)) / (2.0 * s2)).exp()).sum();
            }
            let total: f32 = level.iter().sum();
            if total > 0.0 {
                level.iter_mut().for_each(|v| *v /= total);
            }
        }
        out
    }

    /// The network's input image (clutter background, black obstacles, goal markers) as RGBA,
    /// 64 x 64 x 4 bytes: exactly what the learned field sees.
    pub fn render_image(&self) -> Result<Vec<u8>, JsError> {
        let img = self.network_image()?;
        let mut out = Vec::with_capacity(CELLS * 4);
        for px in img.pixels() {
            out.extend_from_slice(&[px[0], px[1], px[2], 255]);
        }
        Ok(out)
    }

    // -- the run ---------------------------------------------------------------------------

    /// The collision rule: "reject" (default here) or "stop" (the paper's). Applies from the
    /// next [`Planner::reset`].
    pub fn set_rule(&mut self, rule: &str) -> Result<(), JsError> {
        self.rule = rule.parse().map_err(|e: String| err(e))?;
        Ok(())
    }
    /// The collision rule's name.
    pub fn rule(&self) -> String {
        self.rule.name().into()
    }

    /// Start a run: `n` particles from the start region, seeded, on the computed field, with
    /// the robust recipe of `SamplerParams::robust` (the paper's sampler plus a 1 px drift clip, the
    /// wall push and k2 = 0.6), with the page's collision rule.
    pub fn reset(&mut self, n: usize, seed: u64) -> Result<(), JsError> {
        if n == 0 || n > MAX_RUN_PARTICLES {
            return Err(err(format!("particles: must be 1..={MAX_RUN_PARTICLES}, got {n}")));
        }
        if self.scene.goals.is_empty() {
            return Err(err("goals: add at least one goal before starting a run"));
        }
        let field = self.field.clone().ok_or_else(|| err("field: nothing computed yet (call compute() first)"))?;
        self.run = Some(Run::new(self.scene.clone(), field, n, SamplerParams::robust(self.rule), seed)?);
        Ok(())
    }

    /// Drop the run (e.g. when the last goal was removed).
    pub fn clear_run(&mut self) {
        self.run = None;
    }

    /// Is there a run?
    pub fn has_run(&self) -> bool {
        self.run.is_some()
    }

    /// Run up to `iterations` Langevin iterations; returns how many ran (fewer at the end).
    pub fn step(&mut self, iterations: usize) -> Result<usize, JsError> {
        let run = self.run.as_mut().ok_or_else(|| err("run: no run yet (call reset() first)"))?;
        let before = run.sampler.iterations_done();
        for _ in 0..iterations {
            if run.sampler.done() {
                break;
            }
            run.sampler.step(run.field.as_ref(), &run.scene.map);
        }
        run.classify();
        Ok(run.sampler.iterations_done() - before)
    }

    /// Particle positions, x0 y0 x1 y1 ... px.
    pub fn positions(&self) -> Vec<f32> {
        self.run.as_ref().map_or_else(Vec::new, |r| r.sampler.positions().iter().flat_map(|p| [p[0], p[1]]).collect())
    }
    /// Start positions of the run, x0 y0 x1 y1 ... px.
    pub fn start_positions(&self) -> Vec<f32> {
        self.run.as_ref().map_or_else(Vec::new, |r| r.sampler.starts().iter().flat_map(|p| [p[0], p[1]]).collect())
    }
    /// Per-particle status: 0 moving, 1 reached, 2 collided (frozen by `stop`), 3 stranded.
    pub fn statuses(&self) -> Vec<u8> {
        self.run.as_ref().map_or_else(Vec::new, |r| r.status.clone())
    }
    /// Per-particle goal index reached (-1 = none).
    pub fn reached_goals(&self) -> Vec<i8> {
        self.run.as_ref().map_or_else(Vec::new, |r| r.goal.clone())
    }
    /// Number of particles of the run (0 without a run).
    pub fn particle_count(&self) -> usize {
        self.run.as_ref().map_or(0, |r| r.status.len())
    }
    /// Zero-copy access for drawing: the address of the positions (2 n f32, x0 y0 ...) in the
    /// module's memory. Valid until the next call into this planner; make a fresh view each frame
    /// (`new Float32Array(memory.buffer, ptr, 2 * n)`).
    pub fn positions_ptr(&self) -> *const f32 {
        self.run.as_ref().map_or(std::ptr::null(), |r| r.sampler.positions().as_ptr() as *const f32)
    }
    /// Zero-copy access to [`Planner::statuses`] (n bytes), like [`Planner::positions_ptr`].
    pub fn statuses_ptr(&self) -> *const u8 {
        self.run.as_ref().map_or(std::ptr::null(), |r| r.status.as_ptr())
    }
    /// Zero-copy access to [`Planner::reached_goals`] (n bytes), like [`Planner::positions_ptr`].
    pub fn reached_goals_ptr(&self) -> *const i8 {
        self.run.as_ref().map_or(std::ptr::null(), |r| r.goal.as_ptr())
    }
    /// Per-particle refused moves (`reject`).
    pub fn refused(&self) -> Vec<u32> {
        self.run.as_ref().map_or_else(Vec::new, |r| r.sampler.refused().to_vec())
    }

    /// Counts: [particles, moving, reached, collided, stranded, in_obstacle, touched,
    /// refused_moves, reached at goal 0, reached at goal 1, ...]. `touched` = particles that
    /// tried at least once to enter an obstacle.
    pub fn counts(&self) -> Vec<u32> {
        let Some(r) = &self.run else { return vec![0; 8] };
        let mut c = vec![0u32; 8 + r.scene.goals.len()];
        c[0] = r.status.len() as u32;
        for (k, &s) in r.status.iter().enumerate() {
            c[1 + s as usize] += 1;
            if r.goal[k] >= 0 {
                c[8 + r.goal[k] as usize] += 1;
            }
        }
        c[5] = r.sampler.positions().iter().filter(|&&p| r.scene.map.is_obstacle_at(p)).count() as u32;
        c[6] = r.sampler.collided().iter().filter(|&&b| b).count() as u32;
        c[7] = r.sampler.refused().iter().map(|&x| x as u64).sum::<u64>().min(u32::MAX as u64) as u32;
        c
    }

    /// Per goal of the run: how many particles can reach it (their start shares its
    /// component). A goal in free space with 0 here is sealed off from the start region.
    pub fn reachable_counts(&self) -> Vec<u32> {
        let Some(r) = &self.run else { return Vec::new() };
        let mut c = vec![0u32; r.scene.goals.len()];
        for reach in &r.reachable {
            for &g in reach.iter() {
                c[g] += 1;
            }
        }
        c
    }

    /// The level of the last iteration run, 1-based as the paper counts (10 = the widest, run
    /// first; 1 = the last); 10 before the first step.
    pub fn level(&self) -> usize {
        match &self.run {
            Some(r) if r.sampler.iterations_done() > 0 => {
                let last = r.sampler.iterations_done() - 1;
                LEVELS - (last / r.sampler.params().iters_per_level).min(LEVELS - 1)
            }
            _ => LEVELS,
        }
    }
    /// The index of the last iteration run within its level, 1..=100 (0 before the first step).
    pub fn iteration(&self) -> usize {
        match &self.run {
            Some(r) if r.sampler.iterations_done() > 0 => (r.sampler.iterations_done() - 1) % r.sampler.params().iters_per_level + 1,
            _ => 0,
        }
    }
    /// Iterations done in the whole run.
    pub fn iterations_done(&self) -> usize {
        self.run.as_ref().map_or(0, |r| r.sampler.iterations_done())
    }
    /// Iterations of a whole run (1000).
    pub fn total_iterations(&self) -> usize {
        SamplerParams::robust(self.rule).total_iters()
    }
    /// Has the run finished?
    pub fn done(&self) -> bool {
        self.run.as_ref().is_some_and(|r| r.sampler.done())
    }

    // -- the forward process ---------------------------------------------------------------

    /// Release `n` particles at the goals (shared equally) for the forward process view.
    /// `insulated`: walls reflect (the heat kernel with insulators); false: the particles walk
    /// through obstacles (the plain Gaussian kernel).
    pub fn forward_reset(&mut self, n: usize, seed: u64, insulated: bool) -> Result<(), JsError> {
        if n == 0 || n > MAX_RUN_PARTICLES {
            return Err(err(format!("particles: must be 1..={MAX_RUN_PARTICLES}, got {n}")));
        }
        self.forward = Some(Forward::new(&self.scene.map, &self.scene.goals, n, seed, insulated).map_err(err)?);
        Ok(())
    }
    /// Advance the forward walk to `steps` explicit steps in all (never backwards); the heat
    /// time is steps / 4.
    pub fn forward_advance_to(&mut self, steps: usize) -> Result<(), JsError> {
        let f = self.forward.as_mut().ok_or_else(|| err("forward: call forward_reset() first"))?;
        let todo = steps.saturating_sub(f.steps()).min(level_steps(LEVELS - 1) * 2);
        f.advance(todo);
        Ok(())
    }
    /// Explicit steps walked so far.
    pub fn forward_steps(&self) -> usize {
        self.forward.as_ref().map_or(0, |f| f.steps())
    }
    /// The goal each forward particle was released at.
    pub fn forward_sources(&self) -> Vec<i8> {
        self.forward.as_ref().map_or_else(Vec::new, |f| f.sources().to_vec())
    }
    /// Positions of the forward particles, x0 y0 ... px.
    pub fn forward_positions(&self) -> Vec<f32> {
        self.forward.as_ref().map_or_else(Vec::new, |f| f.positions())
    }
}

impl Planner {
    fn learned_field(&mut self) -> Result<ScoreGrid, JsError> {
        if self.learned.is_none() {
            self.learned = Some(LearnedField::pretrained().map_err(|e| err(format!("learned: {e}")))?);
        }
        let img = self.network_image()?;
        let model = self.learned.as_ref().expect("just loaded");
        Ok(model.fields(&img))
    }

    /// The image the network sees for the current scene.
    fn network_image(&self) -> Result<image::RgbImage, JsError> {
        render_scene(&self.scene)
    }
}

/// Seed of the clutter background: fixed, so the page shows exactly what the network sees.
pub const RENDER_SEED: u64 = 0;

fn render_scene(scene: &Scene) -> Result<image::RgbImage, JsError> {
    Ok(crate::render::render(scene, RENDER_SEED))
}

fn parse_goals(goals: &[f32]) -> Result<Vec<[f32; 2]>, JsError> {
    if goals.len() / 2 > MAX_GOALS {
        return Err(err(format!("goals: at most {MAX_GOALS} goals, got {}", goals.len() / 2)));
    }
    parse_points("goals", goals)
}

fn parse_points(field: &str, xy: &[f32]) -> Result<Vec<[f32; 2]>, JsError> {
    if !xy.len().is_multiple_of(2) {
        return Err(err(format!("{field}: expected x, y pairs, got {} numbers", xy.len())));
    }
    let mut out = Vec::with_capacity(xy.len() / 2);
    for (i, c) in xy.chunks_exact(2).enumerate() {
        if !c[0].is_finite() || !c[1].is_finite() {
            return Err(err(format!("{field}[{i}]: non-finite number")));
        }
        if !(0.0..SIZE as f32).contains(&c[0]) || !(0.0..SIZE as f32).contains(&c[1]) {
            return Err(err(format!("{field}[{i}]: ({}, {}) is outside the map (0..{SIZE})", c[0], c[1])));
        }
        out.push([c[0], c[1]]);
    }
    Ok(out)
}

fn normalised(u: &[f32]) -> Vec<f32> {
    let total: f32 = u.iter().sum();
    if total > 0.0 {
        u.iter().map(|v| v / total).collect()
    } else {
        u.to_vec()
    }
}
