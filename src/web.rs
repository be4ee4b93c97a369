//! The browser API (`wasm-pack build --target web`): marshalling only, over the native [`Session`], in
//! the style of the Rust and WebAssembly book's game of life. Fallible calls throw a JS `Error` naming the
//! problem; string parameters are checked `JsValue`s (a number or an object is an error naming the
//! parameter, not a trap); seeds are u64 end to end (decimal string, BigInt or safe integer in, decimal
//! string out); answers are plain objects with named fields; per-particle data are typed arrays or
//! zero-copy views (states as [`crate::metrics::ParticleKind`] bytes); the page reads every limit from
//! [`limits`]. Typical use: `new Planner()`, `load_scenario(json)`, `compute_field()`, `reset(n, "7")`.

use serde::Serialize;
use wasm_bindgen::prelude::*;

use crate::fields::FieldKind;
use crate::map::Grid;
use crate::session::{self, Limits, Session};

type R<T> = Result<T, JsError>;

fn e(msg: impl AsRef<str>) -> JsError {
    JsError::new(msg.as_ref())
}

/// A string parameter, or an error naming it.
fn text(v: &JsValue, name: &str) -> R<String> {
    v.as_string().ok_or_else(|| e(format!("{name}: expected a string, got {}", v.js_typeof().as_string().unwrap_or_default())))
}

/// A parameter parsed from one of its names (a field kind, a rule...).
fn named<T: std::str::FromStr<Err = String>>(v: &JsValue, name: &str) -> R<T> {
    text(v, name)?.parse().map_err(|m: String| e(format!("{name}: {m}")))
}

/// A u64 seed from a decimal string, a BigInt or a non-negative safe integer.
fn seed(v: &JsValue) -> R<u64> {
    match v.as_f64() {
        _ if v.is_bigint() => u64::try_from(v.clone()).map_err(|_| e("seed: the BigInt is outside 0..=18446744073709551615")),
        Some(f) if f >= 0.0 && f.fract() == 0.0 && f <= 9_007_199_254_740_991.0 => Ok(f as u64),
        Some(f) => Err(e(format!("seed: the number {f} is not an exact non-negative integer (pass large seeds as a string or BigInt)"))),
        None => session::parse_seed(&text(v, "seed")?).map_err(e),
    }
}

/// A serialisable value as a plain JS object.
fn obj<T: Serialize>(v: &T) -> R<JsValue> {
    let json = serde_json::to_string(v).map_err(|x| e(x.to_string()))?;
    js_sys::JSON::parse(&json).map_err(|_| e("internal: could not build the answer"))
}

#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

/// Limits and sizes: `{maxParticles, maxGoals, trainedMaxGoals, size, cells, levels,
/// itersPerLevel, totalIterations, fieldLen, levelTable: [{heatTime, sigma, explicitSteps}]}`.
#[wasm_bindgen]
pub fn limits() -> R<JsValue> {
    obj(&Limits::current())
}

/// One map, its fields and a particle run: a [`Session`].
#[wasm_bindgen]
#[derive(Default)]
pub struct Planner(Session);

#[wasm_bindgen]
impl Planner {
    /// An empty map, no goals, exact field, `reject` rule.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Planner {
        Planner(Session::new())
    }

    /// Set the map on the current grid and radius: `mask` one byte per cell (non-zero =
    /// obstacle), `goals` x0 y0 ..., `starts_kind` "anywhere" | "rect" ([x, y, w, h]) | "points"
    /// (x0 y0 ...).
    pub fn set_map(&mut self, mask: &[u8], goals: &[f32], starts_kind: JsValue, starts: &[f32]) -> R<()> {
        let (grid, radius) = (self.0.scene().map.grid(), self.0.scene().map.radius());
        self.set_map_sized(grid.width, grid.height, radius, mask, goals, starts_kind, starts)
    }
    /// [`Planner::set_map`] on a `width` x `height` grid (16..=512 a side) with a robot radius.
    #[allow(clippy::too_many_arguments)]
    pub fn set_map_sized(
        &mut self,
        width: usize,
        height: usize,
        radius: usize,
        mask: &[u8],
        goals: &[f32],
        starts_kind: JsValue,
        starts: &[f32],
    ) -> R<()> {
        let grid = Grid::new(width, height).map_err(|m| e(format!("size: {m}")))?;
        let starts = session::starts_from(grid, &text(&starts_kind, "starts_kind")?, starts).map_err(e)?;
        let goals = session::points(grid, "goals", goals).map_err(e)?;
        self.0.set_map_of(grid, radius, mask.iter().map(|&b| b != 0).collect(), goals, starts).map_err(e)
    }
    /// The same map with another robot radius (cells, 0..=`limits().maxRadius`).
    pub fn set_radius(&mut self, radius: usize) -> R<()> {
        self.0.set_radius(radius).map_err(e)
    }
    /// The current map's size and levels: `{width, height, cells, radius, scale, successRadius,
    /// fieldLen, levelTable}`.
    pub fn geometry(&self) -> R<JsValue> {
        obj(&self.0.geometry())
    }
    /// How the learned field saw a map of another size: `{factor, freeClosed}`, or null.
    pub fn resampling(&self) -> R<JsValue> {
        obj(&self.0.resampling())
    }
    /// Load a scenario (§10 JSON) from a string or a file's bytes (Uint8Array); warnings back.
    pub fn load_scenario(&mut self, json: JsValue) -> R<Vec<String>> {
        let bytes = match json.dyn_ref::<js_sys::Uint8Array>() {
            Some(a) => a.to_vec(),
            None => text(&json, "json")?.into_bytes(),
        };
        self.0.load_scenario(&bytes).map_err(e)
    }
    /// Import a real map and load it like `load_scenario` (on error the current map is kept).
    /// `files`: an array of `{name: string, bytes: Uint8Array}` (one map file, or a ROS YAML and
    /// the image its `image:` names, matched by base name); `options`: `{size?: number | [w, h],
    /// cellM?, pool?: "any" | "majority" | "nearest", unknown?: "obstacle" | "free", threshold?,
    /// negate?, radius?, crop?: [x, y, w, h], seed?: string}` (also `format?`, `goals?: [[x, y]]`,
    /// `particles?`, `name?`). Returns the report: `{name, file, format, sourceSize, outputSize,
    /// cellM, freeClosed, obstaclesOpened, components, goals: [{at, automatic, component, reachable}], starts,
    /// warnings, ...}`.
    pub fn import_map(&mut self, files: js_sys::Array, options: JsValue) -> R<JsValue> {
        let mut list = Vec::with_capacity(files.length() as usize);
        for (i, item) in files.iter().enumerate() {
            let field = |k: &str| js_sys::Reflect::get(&item, &JsValue::from_str(k)).unwrap_or(JsValue::UNDEFINED);
            let name = field("name").as_string().ok_or_else(|| e(format!("files[{i}].name: expected a string")))?;
            let bytes = field("bytes");
            let bytes = if let Some(a) = bytes.dyn_ref::<js_sys::Uint8Array>() {
                a.to_vec()
            } else if let Some(b) = bytes.dyn_ref::<js_sys::ArrayBuffer>() {
                js_sys::Uint8Array::new(b).to_vec()
            } else {
                return Err(e(format!("files[{i}].bytes: expected a Uint8Array")));
            };
            list.push((name, bytes));
        }
        let options = if options.is_undefined() || options.is_null() {
            String::new()
        } else {
            js_sys::JSON::stringify(&options)
                .ok()
                .and_then(|s| s.as_string())
                .ok_or_else(|| e("options: not a plain object (pass the seed as a string, not a BigInt)"))?
        };
        obj(&self.0.import_files(&list, &options).map_err(e)?)
    }
    /// The current map as scenario JSON (`pretty`: indented for export).
    pub fn scenario_json(&self, name: JsValue, particles: usize, seed_: JsValue, pretty: bool) -> R<String> {
        self.0.scenario_json(&text(&name, "name")?, particles, seed(&seed_)?, pretty).map_err(e)
    }
    /// Warnings about the current map.
    pub fn warnings(&self) -> R<Vec<String>> {
        self.0.warnings().map_err(e)
    }
    /// The scene and the last load's settings: `{name, particles, seed (string), goals:
    /// [[x, y]], starts: "anywhere" | {rect: [x, y, w, h]} | {points: [[x, y]]}}`.
    pub fn scenario(&self) -> R<JsValue> {
        obj(&self.0.scenario_info())
    }
    /// Obstacle cells (1 = obstacle).
    pub fn obstacles(&self) -> Vec<u8> {
        self.0.scene().map.obstacles().iter().map(|&b| b as u8).collect()
    }
    /// Insulator cells (dilated obstacles and the frame).
    pub fn insulators(&self) -> Vec<u8> {
        self.0.scene().map.insulators().iter().map(|&b| b as u8).collect()
    }
    /// Cells the robot's centre may not enter (obstacles dilated by radius - 1).
    pub fn blocked(&self) -> Vec<u8> {
        self.0.scene().map.blocked().iter().map(|&b| b as u8).collect()
    }
    /// Per goal: "reachable", "sealed", "in-obstacle" or "in-rim".
    pub fn goal_states(&self) -> R<JsValue> {
        obj(&self.0.goal_states())
    }

    /// Does field `kind` come from the exact heat kernel (`compute_heat` first, and the heat is
    /// kept for `export_heat`)?
    pub fn field_uses_heat(&self, kind: JsValue) -> R<bool> {
        Ok(named::<FieldKind>(&kind, "field")?.uses_heat())
    }

    /// Choose the field: "exact", "exact-neumann", "gaussian", "learned" or "learned-gaussian".
    pub fn set_field(&mut self, kind: JsValue) -> R<()> {
        self.0.set_field(named(&kind, "field")?);
        Ok(())
    }
    /// Hand over burnpack weights for "learned" or "learned-gaussian".
    pub fn load_weights(&mut self, kind: JsValue, bytes: &[u8]) -> R<()> {
        let k = named(&kind, "load_weights")?;
        self.0.load_weights(k, bytes).map_err(e)
    }
    /// Are weights loaded for the learned Gaussian baseline?
    pub fn has_learned_gaussian(&self) -> bool {
        self.0.has_learned_gaussian()
    }
    /// Does this build embed the learned heat-kernel U-net?
    pub fn has_learned(&self) -> bool {
        Session::has_learned()
    }
    /// The exact heat kernel alone (for the overlays).
    pub fn compute_heat(&mut self) {
        self.0.compute_heat()
    }
    /// The chosen score field alone.
    pub fn compute_field(&mut self) -> R<()> {
        self.0.compute_field().map_err(e)
    }
    /// Load the embedded U-net now, without running it (a worker kept ready for learned fields).
    pub fn load_learned(&mut self) -> R<()> {
        self.0.load_learned().map_err(e)
    }
    /// Run the U-net `passes` times (load and tier-up); returns the last pass in ms.
    pub fn warm_up(&mut self, passes: usize) -> R<f64> {
        let mut last = 0.0;
        for _ in 0..passes.max(1) {
            let t0 = js_sys::Date::now();
            self.0.learned_field().map_err(e)?;
            last = js_sys::Date::now() - t0;
        }
        Ok(last)
    }
    /// The score field, all levels (`limits().fieldLen` floats).
    pub fn export_field(&self) -> R<Vec<f32>> {
        self.0.export_field().map_err(e)
    }
    /// Install a field in the layout of `export_field`.
    pub fn import_field(&mut self, data: &[f32]) -> R<()> {
        self.0.import_field(data).map_err(e)
    }
    /// The score field of one level (1-based).
    pub fn score(&self, level: usize) -> R<Vec<f32>> {
        self.0.score(level).map_err(e)
    }
    /// The exact heat kernel of all levels, level-major, normalised per level.
    pub fn export_heat(&self) -> R<Vec<f32>> {
        self.0.export_heat().map_err(e)
    }
    /// The plain Gaussian kernel of all levels, normalised per level.
    pub fn export_gaussian_heat(&self) -> Vec<f32> {
        self.0.export_gaussian_heat()
    }
    /// The network's input image, RGBA.
    pub fn render_image(&self) -> Vec<u8> {
        self.0.render_image()
    }

    /// The collision rule of the next reset: "reject" or "stop".
    pub fn set_rule(&mut self, rule: JsValue) -> R<()> {
        self.0.set_rule(named(&rule, "rule")?);
        Ok(())
    }
    /// Clip the drift of the next resets per axis (true) or in length (false, the default): the
    /// robust recipe's `drift_clip_per_axis`, for mazes.
    pub fn set_drift_clip_per_axis(&mut self, on: bool) {
        self.0.set_drift_clip_per_axis(on);
    }
    /// Start a run of `n` particles with a u64 seed (string, BigInt or safe integer).
    pub fn reset(&mut self, n: usize, seed_: JsValue) -> R<()> {
        self.0.reset(n, seed(&seed_)?).map_err(e)
    }
    /// Drop the run.
    pub fn clear_run(&mut self) {
        self.0.clear_run()
    }
    /// Run up to `iterations` iterations; returns how many ran.
    pub fn step(&mut self, iterations: usize) -> R<usize> {
        self.0.step(iterations).map_err(e)
    }
    /// Particle positions, x0 y0 ... px.
    pub fn positions(&self) -> Vec<f32> {
        self.0.sampler().map_or_else(Vec::new, |s| s.positions().iter().flatten().copied().collect())
    }
    /// Particles of the run.
    pub fn particle_count(&self) -> usize {
        self.0.particle_count()
    }
    /// Address of the positions (2 n f32) in the module's memory; valid until the next call.
    pub fn positions_ptr(&self) -> *const f32 {
        self.0.sampler().map_or(std::ptr::null(), |s| s.positions().as_ptr() as *const f32)
    }
    /// Address of the state bytes (n), like `positions_ptr`.
    pub fn states_ptr(&self) -> *const u8 {
        self.0.state_kinds().as_ptr()
    }
    /// Address of the reached goals (n), like `positions_ptr`.
    pub fn reached_goals_ptr(&self) -> *const i8 {
        self.0.reached_goals().as_ptr()
    }
    /// Named counts: `{particles, moving, reached, collided, stranded, inObstacle, touched,
    /// refusedMoves, reachedPerGoal, reachablePerGoal}`.
    pub fn counts(&self) -> R<JsValue> {
        obj(&self.0.counts())
    }
    /// The paper's metrics of the run (null without a run).
    pub fn metrics(&self) -> R<JsValue> {
        obj(&self.0.metrics())
    }
    /// `{level, iteration, iterationsDone, totalIterations, done}`; level and iteration are
    /// those of the last iteration run, 1-based (10 and 0 before the first step).
    pub fn progress(&self) -> R<JsValue> {
        obj(&self.0.progress())
    }
    /// The counts after each `step` of the run: `[{iterations, reached, moving, collided,
    /// stranded, perGoal}]` (the live plots).
    pub fn history(&self) -> R<JsValue> {
        obj(&self.0.history())
    }
    /// Positions x0 y0 ... at the end of `level` (1-based), or undefined if the run has not
    /// got there (the level scrubber).
    pub fn snapshot(&self, level: usize) -> R<Option<Vec<f32>>> {
        Ok(self.0.snapshot(level).map_err(e)?.map(|p| p.iter().flatten().copied().collect()))
    }
    /// The heat of `level` along the line (ax, ay) -> (bx, by): `{distance, insulator,
    /// gaussian, obstacle}` at `samples` points (the cross-section view; needs compute()).
    pub fn cross_section(&self, level: usize, ax: f32, ay: f32, bx: f32, by: f32, samples: usize) -> R<JsValue> {
        obj(&self.0.cross_section(level, [ax, ay], [bx, by], samples).map_err(e)?)
    }
    /// The angle between fields `a` and `b` of `level` per cell (degrees, null where not
    /// compared) and its summary `{cells, mean, median, within30}`: `{error, summary}`.
    pub fn compare(&mut self, a: JsValue, b: JsValue, level: usize) -> R<JsValue> {
        let (fa, fb) = (named(&a, "a")?, named(&b, "b")?);
        let (error, summary) = self.0.compare(fa, fb, level).map_err(e)?;
        #[derive(Serialize)]
        struct Compared {
            error: Vec<f32>,
            summary: crate::inspect::AngleSummary,
        }
        obj(&Compared { error, summary })
    }
    /// Has the run finished?
    pub fn done(&self) -> bool {
        self.0.done()
    }

    /// Release `n` forward particles at the goals (`insulated`: walls reflect them).
    pub fn forward_reset(&mut self, n: usize, seed_: JsValue, insulated: bool) -> R<()> {
        self.0.forward_reset(n, seed(&seed_)?, insulated).map_err(e)
    }
    /// Advance the forward walk to `steps` explicit steps in all.
    pub fn forward_advance_to(&mut self, steps: usize) -> R<()> {
        self.0.forward_advance_to(steps).map_err(e)
    }
    /// Explicit steps walked so far.
    pub fn forward_steps(&self) -> usize {
        self.0.forward().map_or(0, |f| f.steps())
    }
    /// The goal each forward particle was released at.
    pub fn forward_sources(&self) -> Vec<i8> {
        self.0.forward().map_or_else(Vec::new, |f| f.sources().to_vec())
    }
    /// Positions of the forward particles, x0 y0 ... px.
    pub fn forward_positions(&self) -> Vec<f32> {
        self.0.forward().map_or_else(Vec::new, |f| f.positions())
    }
}
