//! The browser API (`wasm-pack build --target web`): marshalling only, over the native [`Session`],
//! in the style of the Rust and WebAssembly book's game of life. Fallible calls throw a JS `Error`
//! naming the problem. Every parameter is a `JsValue` checked here, as strictly as the scenario
//! file takes its fields: a string where a number belongs, a fraction, a count out of its range,
//! a number where a boolean belongs or an array of the wrong kind is an error naming the
//! parameter, never a coercion, and a refused call leaves the Planner as it was. A map
//! [`Planner::set_map`] accepts is one the CLI and the page load back (the scenario format's start
//! rules). Seeds are u64 end to end (decimal string, BigInt or safe integer in, decimal string
//! out); answers are plain objects with named fields; per-particle data are typed arrays or
//! zero-copy views (states as [`crate::method::metrics::ParticleKind`] bytes); the page reads every limit
//! from [`limits`]. Typical use: `new Planner()`, `load_scenario(json)`, `compute_field()`,
//! `reset(n, "7")`.

use std::ops::RangeInclusive;

use serde::Serialize;
use wasm_bindgen::prelude::*;

use crate::app::session::{self, Limits, Session};
use crate::io::scenario::MAX_START_POINTS;
use crate::learned::fields::FieldKind;
use crate::method::forward;
use crate::method::map::{Grid, Scene, Starts};
use crate::params::{SamplerParams, LEVELS, MAX_ITERS_PER_LEVEL, MAX_PARTICLES, MAX_RADIUS};

type R<T> = Result<T, JsError>;

fn e(msg: impl AsRef<str>) -> JsError {
    JsError::new(msg.as_ref())
}

/// A string parameter, or an error naming it.
fn text(v: &JsValue, name: &str) -> R<String> {
    v.as_string().ok_or_else(|| e(format!("{name}: expected a string, got {}", v.js_typeof().as_string().unwrap_or_default())))
}

/// What a JS value is, for messages: its `typeof`, or "null" / "array" / the typed array's name.
fn kind(v: &JsValue) -> String {
    if v.is_null() {
        return "null".into();
    }
    if js_sys::Array::is_array(v) {
        return "array".into();
    }
    if v.is_object() {
        let ctor = js_sys::Reflect::get(v, &JsValue::from_str("constructor")).ok();
        let name = ctor.and_then(|c| js_sys::Reflect::get(&c, &JsValue::from_str("name")).ok()).and_then(|n| n.as_string());
        if let Some(n) = name.filter(|n| n.ends_with("Array")) {
            return n;
        }
    }
    v.js_typeof().as_string().unwrap_or_default()
}

/// A number as JavaScript writes it (Infinity, not inf).
fn js_num(f: f64) -> String {
    match f {
        f64::INFINITY => "Infinity".into(),
        f64::NEG_INFINITY => "-Infinity".into(),
        _ => f.to_string(),
    }
}

/// An integer parameter in `range`: a JS number with no fraction (a string, a boolean,
/// undefined or a BigInt is an error naming the parameter, not a coercion).
fn int_in(v: &JsValue, name: &str, range: RangeInclusive<usize>) -> R<usize> {
    let (lo, hi) = (*range.start(), *range.end());
    let f = v.as_f64().ok_or_else(|| e(format!("{name}: expected an integer {lo}..={hi}, got {}", kind(v))))?;
    if !f.is_finite() || f.fract() != 0.0 {
        return Err(e(format!("{name}: expected an integer {lo}..={hi}, got {}", js_num(f))));
    }
    if f < lo as f64 || f > hi as f64 {
        return Err(e(format!("{name}: must be in {lo}..={hi}, got {}", js_num(f))));
    }
    Ok(f as usize)
}

/// A non-negative integer parameter whose range the library checks (levels, samples).
fn whole(v: &JsValue, name: &str) -> R<usize> {
    int_in(v, name, 0..=u32::MAX as usize)
}

/// A finite number parameter (a coordinate).
fn number(v: &JsValue, name: &str) -> R<f32> {
    match v.as_f64() {
        Some(f) if f.is_finite() && f.abs() <= f32::MAX as f64 => Ok(f as f32),
        Some(f) => Err(e(format!("{name}: expected a finite number, got {}", js_num(f)))),
        None => Err(e(format!("{name}: expected a number, got {}", kind(v)))),
    }
}

/// A boolean parameter: `true` or `false` (not a string, a number or undefined).
fn flag(v: &JsValue, name: &str) -> R<bool> {
    v.as_bool().ok_or_else(|| e(format!("{name}: expected true or false, got {}", kind(v))))
}

/// A byte array parameter: a Uint8Array (a mask, a weights file).
fn bytes(v: &JsValue, name: &str) -> R<Vec<u8>> {
    match v.dyn_ref::<js_sys::Uint8Array>() {
        Some(a) => Ok(a.to_vec()),
        None => Err(e(format!("{name}: expected a Uint8Array, got {}", kind(v)))),
    }
}

/// A number array parameter: a Float32Array, a Float64Array or an array of numbers (goals,
/// starts, a field).
fn floats(v: &JsValue, name: &str) -> R<Vec<f32>> {
    if let Some(a) = v.dyn_ref::<js_sys::Float32Array>() {
        return Ok(a.to_vec());
    }
    if let Some(a) = v.dyn_ref::<js_sys::Float64Array>() {
        return Ok(a.to_vec().into_iter().map(|f| f as f32).collect());
    }
    if let Some(a) = v.dyn_ref::<js_sys::Array>() {
        return a
            .iter()
            .enumerate()
            .map(|(i, x)| x.as_f64().map(|f| f as f32).ok_or_else(|| e(format!("{name}[{i}]: expected a number, got {}", kind(&x)))))
            .collect();
    }
    Err(e(format!("{name}: expected a Float32Array or an array of numbers, got {}", kind(v))))
}

/// The files of [`Planner::import_map`]: an array of `{name: string, bytes: Uint8Array |
/// ArrayBuffer}`, as (name, bytes) pairs.
fn import_files(files: &JsValue) -> R<Vec<(String, Vec<u8>)>> {
    let files =
        files.dyn_ref::<js_sys::Array>().ok_or_else(|| e(format!("files: expected an array of {{name, bytes}}, got {}", kind(files))))?;
    let mut list = Vec::with_capacity(files.length() as usize);
    for (i, item) in files.iter().enumerate() {
        let field = |k: &str| js_sys::Reflect::get(&item, &JsValue::from_str(k)).unwrap_or(JsValue::UNDEFINED);
        let name = text(&field("name"), &format!("files[{i}].name"))?;
        let bytes = field("bytes");
        let bytes = if let Some(a) = bytes.dyn_ref::<js_sys::Uint8Array>() {
            a.to_vec()
        } else if let Some(b) = bytes.dyn_ref::<js_sys::ArrayBuffer>() {
            js_sys::Uint8Array::new(b).to_vec()
        } else {
            return Err(e(format!("files[{i}].bytes: expected a Uint8Array, got {}", kind(&bytes))));
        };
        list.push((name, bytes));
    }
    Ok(list)
}

/// Refuse a scene the scenario format would refuse when the page or the CLI loads it back: more
/// start points than [`MAX_START_POINTS`], or a start region the sampler cannot start from (a
/// start point inside an obstacle or outside the sampler's bound, a region with no clear point):
/// [`crate::method::sampler::start_problem`] with the default bound, the check behind
/// [`crate::io::scenario::load`]'s start errors. A scene without goals is accepted (the page edits
/// it; a run and [`Planner::scenario_json`]'s file need a goal).
fn loadable(scene: &Scene) -> Result<(), String> {
    if let Starts::Points(p) = &scene.starts {
        if p.len() > MAX_START_POINTS {
            return Err(format!("starts: at most {MAX_START_POINTS} start points, got {}", p.len()));
        }
    }
    match crate::method::sampler::start_problem(&scene.map, &scene.starts, SamplerParams::default().bound) {
        Some((field, message)) => Err(format!("{field}: {message}")),
        None => Ok(()),
    }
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
        Some(f) => {
            Err(e(format!("seed: the number {} is not an exact non-negative integer (pass large seeds as a string or BigInt)", js_num(f))))
        }
        None => session::parse_seed(&text(v, "seed")?).map_err(e),
    }
}

/// A serialisable value as a plain JS object.
fn obj<T: Serialize>(v: &T) -> R<JsValue> {
    let json = serde_json::to_string(v).map_err(|x| e(x.to_string()))?;
    js_sys::JSON::parse(&json).map_err(|_| e("internal: could not build the answer"))
}

/// Most passes of [`Planner::warm_up`] (the page asks for 3).
pub const MAX_WARM_UP_PASSES: usize = 10;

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

    /// Set the map on the current grid and radius: `mask` a Uint8Array, one byte per cell
    /// (non-zero = obstacle), `goals` x0 y0 ..., `starts_kind` "anywhere" | "rect" ([x, y, w, h])
    /// | "points" (x0 y0 ...); numbers as a Float32Array or an array. A map the scenario format
    /// refuses (too many start points, a start inside an obstacle) is refused here too.
    pub fn set_map(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "Uint8Array")] mask: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] goals: JsValue,
        #[wasm_bindgen(unchecked_param_type = "string")] starts_kind: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] starts: JsValue,
    ) -> R<()> {
        let (grid, radius) = (self.0.scene().map.grid(), self.0.scene().map.radius());
        self.set_grid_map(grid, radius, &mask, &goals, &starts_kind, &starts)
    }
    /// [`Planner::set_map`] on a `width` x `height` grid (`limits().minSide..=maxSide` a side)
    /// with a robot radius (`0..=limits().maxRadius` cells).
    #[allow(clippy::too_many_arguments)]
    pub fn set_map_sized(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "number")] width: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] height: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] radius: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Uint8Array")] mask: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] goals: JsValue,
        #[wasm_bindgen(unchecked_param_type = "string")] starts_kind: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] starts: JsValue,
    ) -> R<()> {
        let (w, h) = (whole(&width, "width")?, whole(&height, "height")?);
        let grid = Grid::new(w, h).map_err(|m| e(format!("size: {m}")))?;
        let radius = int_in(&radius, "radius", 0..=MAX_RADIUS)?;
        self.set_grid_map(grid, radius, &mask, &goals, &starts_kind, &starts)
    }
    /// The same map with another robot radius (cells, 0..=`limits().maxRadius`).
    pub fn set_radius(&mut self, #[wasm_bindgen(unchecked_param_type = "number")] radius: JsValue) -> R<()> {
        self.0.set_radius(int_in(&radius, "radius", 0..=MAX_RADIUS)?).map_err(e)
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
    pub fn load_scenario(&mut self, #[wasm_bindgen(unchecked_param_type = "string | Uint8Array")] json: JsValue) -> R<Vec<String>> {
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
    pub fn import_map(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "{ name: string, bytes: Uint8Array | ArrayBuffer }[]")] files: JsValue,
        #[wasm_bindgen(unchecked_param_type = "object | null | undefined")] options: JsValue,
    ) -> R<JsValue> {
        let list = import_files(&files)?;
        let options = if options.is_undefined() || options.is_null() {
            String::new()
        } else if !options.is_object() || js_sys::Array::is_array(&options) {
            return Err(e(format!("options: expected an object, got {}", kind(&options))));
        } else {
            js_sys::JSON::stringify(&options)
                .ok()
                .and_then(|s| s.as_string())
                .ok_or_else(|| e("options: not a plain object (pass the seed as a string, not a BigInt)"))?
        };
        obj(&self.0.import_files(&list, &options).map_err(e)?)
    }
    /// The current map as scenario JSON (`pretty`: indented for export).
    pub fn scenario_json(
        &self,
        #[wasm_bindgen(unchecked_param_type = "string")] name: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] particles: JsValue,
        #[wasm_bindgen(unchecked_param_type = "string | bigint | number")] seed_: JsValue,
        #[wasm_bindgen(unchecked_param_type = "boolean")] pretty: JsValue,
    ) -> R<String> {
        let (name, particles) = (text(&name, "name")?, int_in(&particles, "particles", 1..=MAX_PARTICLES)?);
        self.0.scenario_json(&name, particles, seed(&seed_)?, flag(&pretty, "pretty")?).map_err(e)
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
    pub fn field_uses_heat(&self, #[wasm_bindgen(unchecked_param_type = "string")] kind: JsValue) -> R<bool> {
        Ok(named::<FieldKind>(&kind, "field")?.uses_heat())
    }

    /// Choose the field: "exact", "exact-neumann", "gaussian", "learned" or "learned-gaussian".
    pub fn set_field(&mut self, #[wasm_bindgen(unchecked_param_type = "string")] kind: JsValue) -> R<()> {
        self.0.set_field(named(&kind, "field")?);
        Ok(())
    }
    /// Hand over burnpack weights for "learned" or "learned-gaussian".
    pub fn load_weights(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "string")] kind: JsValue,
        #[wasm_bindgen(unchecked_param_type = "Uint8Array")] weights: JsValue,
    ) -> R<()> {
        let k = named(&kind, "load_weights")?;
        self.0.load_weights(k, &bytes(&weights, "bytes")?).map_err(e)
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
    /// Run the U-net `passes` times (1..=[`MAX_WARM_UP_PASSES`]: load and tier-up); returns the
    /// last pass in ms.
    pub fn warm_up(&mut self, #[wasm_bindgen(unchecked_param_type = "number")] passes: JsValue) -> R<f64> {
        let passes = int_in(&passes, "passes", 1..=MAX_WARM_UP_PASSES)?;
        let mut last = 0.0;
        for _ in 0..passes {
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
    pub fn import_field(&mut self, #[wasm_bindgen(unchecked_param_type = "Float32Array | number[]")] data: JsValue) -> R<()> {
        self.0.import_field(&floats(&data, "field")?).map_err(e)
    }
    /// The score field of one level (1-based).
    pub fn score(&self, #[wasm_bindgen(unchecked_param_type = "number")] level: JsValue) -> R<Vec<f32>> {
        self.0.score(whole(&level, "level")?).map_err(e)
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
    pub fn set_rule(&mut self, #[wasm_bindgen(unchecked_param_type = "string")] rule: JsValue) -> R<()> {
        self.0.set_rule(named(&rule, "rule")?);
        Ok(())
    }
    /// Clip the drift of the next resets per axis (true) or in length (false, the default): the
    /// robust recipe's `drift_clip_per_axis`, for mazes.
    pub fn set_drift_clip_per_axis(&mut self, #[wasm_bindgen(unchecked_param_type = "boolean")] on: JsValue) -> R<()> {
        self.0.set_drift_clip_per_axis(flag(&on, "on")?);
        Ok(())
    }
    /// Start a run of `n` particles with a u64 seed (string, BigInt or safe integer).
    pub fn reset(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "number")] n: JsValue,
        #[wasm_bindgen(unchecked_param_type = "string | bigint | number")] seed_: JsValue,
    ) -> R<()> {
        let n = int_in(&n, "particles", 1..=MAX_PARTICLES)?;
        self.0.reset(n, seed(&seed_)?).map_err(e)
    }
    /// Drop the run.
    pub fn clear_run(&mut self) {
        self.0.clear_run()
    }
    /// Run up to `iterations` iterations (at most the longest run's, levels x the largest
    /// iterations per level); returns how many ran.
    pub fn step(&mut self, #[wasm_bindgen(unchecked_param_type = "number")] iterations: JsValue) -> R<usize> {
        let n = int_in(&iterations, "iterations", 0..=LEVELS * MAX_ITERS_PER_LEVEL)?;
        self.0.step(n).map_err(e)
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
    pub fn snapshot(&self, #[wasm_bindgen(unchecked_param_type = "number")] level: JsValue) -> R<Option<Vec<f32>>> {
        Ok(self.0.snapshot(whole(&level, "level")?).map_err(e)?.map(|p| p.iter().flatten().copied().collect()))
    }
    /// The heat of `level` along the line (ax, ay) -> (bx, by): `{distance, insulator,
    /// gaussian, obstacle}` at `samples` points (the cross-section view; needs compute()).
    pub fn cross_section(
        &self,
        #[wasm_bindgen(unchecked_param_type = "number")] level: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] ax: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] ay: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] bx: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] by: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] samples: JsValue,
    ) -> R<JsValue> {
        let level = whole(&level, "level")?;
        let a = [number(&ax, "ax")?, number(&ay, "ay")?];
        let b = [number(&bx, "bx")?, number(&by, "by")?];
        obj(&self.0.cross_section(level, a, b, whole(&samples, "samples")?).map_err(e)?)
    }
    /// The angle between fields `a` and `b` of `level` per cell (degrees, null where not
    /// compared) and its summary `{cells, mean, median, within30}`: `{error, summary}`.
    pub fn compare(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "string")] a: JsValue,
        #[wasm_bindgen(unchecked_param_type = "string")] b: JsValue,
        #[wasm_bindgen(unchecked_param_type = "number")] level: JsValue,
    ) -> R<JsValue> {
        let (fa, fb, level) = (named(&a, "a")?, named(&b, "b")?, whole(&level, "level")?);
        let (error, summary) = self.0.compare(fa, fb, level).map_err(e)?;
        #[derive(Serialize)]
        struct Compared {
            error: Vec<f32>,
            summary: crate::app::inspect::AngleSummary,
        }
        obj(&Compared { error, summary })
    }
    /// Has the run finished?
    pub fn done(&self) -> bool {
        self.0.done()
    }

    /// Release `n` forward particles at the goals (`insulated`: walls reflect them).
    pub fn forward_reset(
        &mut self,
        #[wasm_bindgen(unchecked_param_type = "number")] n: JsValue,
        #[wasm_bindgen(unchecked_param_type = "string | bigint | number")] seed_: JsValue,
        #[wasm_bindgen(unchecked_param_type = "boolean")] insulated: JsValue,
    ) -> R<()> {
        let n = int_in(&n, "particles", 1..=MAX_PARTICLES)?;
        self.0.forward_reset(n, seed(&seed_)?, flag(&insulated, "insulated")?).map_err(e)
    }
    /// Advance the forward walk to `steps` explicit steps in all.
    pub fn forward_advance_to(&mut self, #[wasm_bindgen(unchecked_param_type = "number")] steps: JsValue) -> R<()> {
        self.0.forward_advance_to(whole(&steps, "steps")?).map_err(e)
    }
    /// The explicit steps after which the forward walk's std is `fraction` (0..=1) of the
    /// widest level's on this map ([`forward::steps_at`]: equal fractions widen it evenly).
    pub fn forward_steps_at(&self, #[wasm_bindgen(unchecked_param_type = "number")] fraction: JsValue) -> R<usize> {
        let f = number(&fraction, "fraction")?;
        if !(0.0..=1.0).contains(&f) {
            return Err(e(format!("fraction: must be in 0..=1, got {f}")));
        }
        Ok(forward::steps_at(self.0.scene().map.scale(), fraction.as_f64().unwrap_or_default()))
    }
    /// Where the forward walk stands: `{steps, heatTime, sigma, level}` ([`forward::clock`]; 0
    /// steps before `forward_reset`).
    pub fn forward_clock(&self) -> R<JsValue> {
        let steps = self.0.forward().map_or(0, |f| f.steps());
        obj(&forward::clock(self.0.scene().map.scale(), steps))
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

impl Planner {
    /// [`Planner::set_map_sized`] with a checked grid and radius: the arguments, then the scene
    /// against the scenario format's start rules ([`loadable`]), then the session's own checks.
    fn set_grid_map(&mut self, grid: Grid, radius: usize, mask: &JsValue, goals: &JsValue, kind: &JsValue, starts: &JsValue) -> R<()> {
        let mask = bytes(mask, "mask")?;
        let starts = session::starts_from(grid, &text(kind, "starts_kind")?, &floats(starts, "starts")?).map_err(e)?;
        let goals = session::points(grid, "goals", &floats(goals, "goals")?).map_err(e)?;
        let obstacles: Vec<bool> = mask.iter().map(|&b| b != 0).collect();
        if obstacles.len() == grid.cells() && goals.len() <= crate::params::MAX_GOALS {
            if let Ok(map) = crate::method::map::Map::with_grid(grid, obstacles.clone(), radius) {
                if map.free_cells() > 0 {
                    loadable(&Scene { map, goals: goals.clone(), starts: starts.clone() }).map_err(e)?;
                }
            }
        }
        self.0.set_map_of(grid, radius, obstacles, goals, starts).map_err(e)
    }
}
