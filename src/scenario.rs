//! The scenario file, JSON version 1 (`docs/method.md` §10): parsing, validation with messages
//! that name the offending field, rasterisation into a [`Scene`], and the way back.
//!
//! One validation path for every front end: [`load`] (bytes in; the scenario, its scene and
//! its warnings out) is what the CLI calls on a file's bytes and what the page calls on the
//! bytes of a dropped file or a URL; [`parse_bytes`] is its first half (text and fields, no map).
//!
//! ```json
//! { "name": "demo", "size": 64,
//!   "obstacles": [ {"rect": [20, 8, 6, 40]}, {"disc": [44, 44, 5]} ],
//!   "mask": null, "goals": [[10.5, 10.5]], "starts": {"rect": [40, 4, 20, 20]},
//!   "particles": 100, "seed": 7 }
//! ```
//!
//! Rasterisation: cell (i, j) is an obstacle when its centre (i + .5, j + .5) lies inside a rect
//! `[x, x + w) x [y, y + h)`, within `r` of a disc's centre, or under a `#` of the mask.
//! No file I/O here: the CLI reads files, the browser page passes bytes.

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};

use crate::map::{idx, Map, Scene, Starts};
use crate::params::{SamplerParams, CELLS, CLEARANCE_PX, SIZE};
use crate::sampler::{start_lattice, start_problem};

/// Default number of particles of an episode (the paper's 100).
pub const DEFAULT_PARTICLES: usize = 100;
pub use crate::params::{MAX_GOALS, MAX_PARTICLES, TRAINED_MAX_GOALS};
/// Largest scenario file in bytes (a file with a full 64 x 64 mask is about 5 KB).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;
/// Largest number of obstacle shapes (a mask draws anything finer).
pub const MAX_OBSTACLES: usize = 4096;
/// Largest number of start points (each particle gets one in turn).
pub const MAX_START_POINTS: usize = MAX_PARTICLES;
/// JSON nested deeper than this is refused before it is read (the format nests 4 levels).
pub const MAX_DEPTH: usize = 16;

/// One obstacle shape, in pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// `{"rect": [x, y, w, h]}`, like a canvas `fillRect`.
    Rect([f32; 4]),
    /// `{"disc": [cx, cy, r]}`.
    Disc([f32; 3]),
}

/// Where the particles start: `{"rect": [x, y, w, h]}` or a list of `[x, y]` points.
#[derive(Clone, Debug, PartialEq)]
pub enum StartsSpec {
    Rect([f32; 4]),
    Points(Vec<[f32; 2]>),
}

/// A scenario file (version 1). Optional fields are `None` when absent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    /// Must be 64.
    pub size: usize,
    #[serde(default)]
    pub obstacles: Vec<Shape>,
    /// 64 strings of 64 characters, `#` = obstacle; combined with the shapes.
    #[serde(default)]
    pub mask: Option<Vec<String>>,
    pub goals: Vec<[f32; 2]>,
    /// Default: all free space.
    #[serde(default)]
    pub starts: Option<StartsSpec>,
    /// Default 100.
    #[serde(default)]
    pub particles: Option<usize>,
    /// Default 0.
    #[serde(default)]
    pub seed: Option<u64>,
}

/// What is wrong with a scenario. Every message names the field it is about, or the byte,
/// line and column where the text stops being UTF-8 or JSON.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// More than [`MAX_SCENARIO_BYTES`].
    #[error("the file has {bytes} bytes; a scenario has at most {MAX_SCENARIO_BYTES}")]
    TooLarge { bytes: usize },
    /// The bytes are not UTF-8 (`offset` counts from the start of the input, BOM included).
    #[error("not UTF-8: byte 0x{byte:02X} at offset {offset} (line {line}) is not valid UTF-8")]
    InvalidUtf8 { offset: usize, byte: u8, line: usize },
    /// The text is not JSON at all (syntax error, truncated input).
    #[error("not JSON: {0}")]
    NotJson(String),
    /// A key the format does not know (`field` is its path, e.g. `colour` or `starts.size`).
    #[error("unknown field \"{field}\" at line {line} column {column}")]
    UnknownField { field: String, line: usize, column: usize },
    /// A field is missing, of the wrong type or out of range.
    #[error("{field}: {message}")]
    Field { field: String, message: String },
    /// Obstacles, their dilation and the frame leave no free cell.
    #[error("the map has no free cell")]
    NoFreeCell,
}

impl ScenarioError {
    fn field(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        ScenarioError::Field { field: field.into(), message: message.into() }
    }

    /// The path of the field the error is about, if any (e.g. `goals[1]`).
    pub fn field_name(&self) -> Option<&str> {
        match self {
            ScenarioError::UnknownField { field, .. } | ScenarioError::Field { field, .. } => Some(field),
            _ => None,
        }
    }
}

/// A scenario checked through: the file, its rasterised scene and the warnings (unreachable
/// goals, more goals than the network was trained with...), which do not make it invalid.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub scenario: Scenario,
    pub scene: Scene,
    pub warnings: Vec<String>,
}

/// The one validation path of every front end: [`parse_bytes`], then [`Scenario::to_scene`].
/// A scenario that loads always plans: its start region has a valid start point for the
/// sampler's default bound.
pub fn load(bytes: &[u8]) -> Result<Loaded, ScenarioError> {
    let scenario = parse_bytes(bytes)?;
    let (scene, warnings) = scenario.to_scene()?;
    Ok(Loaded { scenario, scene, warnings })
}

/// Parse a scenario from the bytes of a file and check its fields (not yet the map: see
/// [`Scenario::to_scene`], or [`load`] for both).
///
/// - At most [`MAX_SCENARIO_BYTES`] bytes; a leading UTF-8 byte-order mark is skipped.
/// - Bytes that are not UTF-8: [`ScenarioError::InvalidUtf8`] with the byte offset.
/// - Text that is not JSON: [`ScenarioError::NotJson`] with line and column.
/// - JSON of the wrong shape (an array, a string where a number belongs, a missing or unknown
///   key): [`ScenarioError::Field`] or [`ScenarioError::UnknownField`], naming the path
///   (`goals[1]`, `starts.rect`).
/// - More than [`MAX_GOALS`] goals, [`MAX_OBSTACLES`] shapes, [`MAX_PARTICLES`] particles:
///   an error naming the field.
pub fn parse_bytes(bytes: &[u8]) -> Result<Scenario, ScenarioError> {
    if bytes.len() > MAX_SCENARIO_BYTES {
        return Err(ScenarioError::TooLarge { bytes: bytes.len() });
    }
    const BOM: &[u8] = b"\xEF\xBB\xBF";
    let (skipped, body) = match bytes.strip_prefix(BOM) {
        Some(rest) => (BOM.len(), rest),
        None => (0, bytes),
    };
    let text = std::str::from_utf8(body).map_err(|e| {
        let at = e.valid_up_to();
        let line = 1 + body[..at].iter().filter(|&&b| b == b'\n').count();
        ScenarioError::InvalidUtf8 { offset: skipped + at, byte: body[at], line }
    })?;
    parse_text(text)
}

/// [`parse_bytes`] of a string.
pub fn parse(json: &str) -> Result<Scenario, ScenarioError> {
    parse_bytes(json.as_bytes())
}

/// JSON text to a scenario with checked fields. The text is first read as any JSON value, so
/// that "not JSON" is told apart from "JSON of the wrong shape".
fn parse_text(json: &str) -> Result<Scenario, ScenarioError> {
    if let Some(offset) = too_deep(json) {
        let path = path_at(json, offset, true);
        return Err(ScenarioError::field(or_top(&path), format!("nested deeper than {MAX_DEPTH} levels (a scenario nests 4)")));
    }
    let value: serde_json::Value = serde_json::from_str(json).map_err(|e| json_error(json, &e, false))?;
    if !value.is_object() {
        // serde would accept a struct written as an array; the format is an object.
        let got = match value {
            serde_json::Value::Array(_) => "an array",
            serde_json::Value::String(_) => "a string",
            serde_json::Value::Number(_) => "a number",
            serde_json::Value::Bool(_) => "a boolean",
            _ => "null",
        };
        return Err(ScenarioError::field("scenario", format!("expected a JSON object {{\"name\": ..., \"size\": 64, ...}}, got {got}")));
    }
    let scenario: Scenario = serde_json::from_str(json).map_err(|e| json_error(json, &e, true))?;
    scenario.check_fields()?;
    Ok(scenario)
}

/// The byte offset where brackets outside strings first nest deeper than [`MAX_DEPTH`].
fn too_deep(json: &str) -> Option<usize> {
    let bytes = json.as_bytes();
    let (mut depth, mut i) = (0usize, 0usize);
    while i < bytes.len() {
        match bytes[i] {
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
            }
            b'{' | b'[' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Some(i);
                }
            }
            b'}' | b']' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

impl Scenario {
    /// Check everything, including the rasterised map; returns the warnings (e.g. unreachable
    /// goals), which do not make the scenario invalid.
    pub fn validate(&self) -> Result<Vec<String>, ScenarioError> {
        self.to_scene().map(|(_, warnings)| warnings)
    }

    /// Rasterise into a [`Scene`], checking everything; also returns the warnings.
    pub fn to_scene(&self) -> Result<(Scene, Vec<String>), ScenarioError> {
        self.check_fields()?;
        let map = Map::new(self.rasterise());
        if map.free_cells() == 0 {
            return Err(ScenarioError::NoFreeCell);
        }
        let starts = match &self.starts {
            None => Starts::Anywhere,
            Some(StartsSpec::Rect(r)) => Starts::Rect(*r),
            Some(StartsSpec::Points(p)) => Starts::Points(p.clone()),
        };
        let scene = Scene { map, goals: self.goals.clone(), starts };
        let mut warnings = goal_warnings(&scene);
        warnings.extend(start_checks(&scene)?);
        Ok((scene, warnings))
    }

    /// The scenario of a scene; its obstacles are written as a mask.
    pub fn from_scene(name: &str, scene: &Scene, particles: usize, seed: u64) -> Scenario {
        let obstacles = scene.map.obstacles();
        let mask = (0..SIZE).map(|y| (0..SIZE).map(|x| if obstacles[idx(x, y)] { '#' } else { '.' }).collect()).collect();
        let starts = match &scene.starts {
            Starts::Anywhere => None,
            Starts::Rect(r) => Some(StartsSpec::Rect(*r)),
            Starts::Points(p) => Some(StartsSpec::Points(p.clone())),
        };
        Scenario {
            name: name.to_string(),
            size: SIZE,
            obstacles: Vec::new(),
            mask: Some(mask),
            goals: scene.goals.clone(),
            starts,
            particles: Some(particles),
            seed: Some(seed),
        }
    }

    /// Pretty-printed JSON (parses back to an equal scenario).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serialises")
    }

    /// Number of particles (default 100).
    pub fn particles(&self) -> usize {
        self.particles.unwrap_or(DEFAULT_PARTICLES)
    }

    /// Seed (default 0).
    pub fn seed(&self) -> u64 {
        self.seed.unwrap_or(0)
    }

    /// Obstacle cells of the shapes and the mask, row-major.
    pub fn rasterise(&self) -> Vec<bool> {
        let mut cells = vec![false; CELLS];
        for shape in &self.obstacles {
            stamp_shape(&mut cells, shape);
        }
        if let Some(rows) = &self.mask {
            for (y, row) in rows.iter().enumerate().take(SIZE) {
                for (x, ch) in row.chars().enumerate().take(SIZE) {
                    cells[idx(x, y)] |= ch == '#';
                }
            }
        }
        cells
    }

    /// Field checks that need no map: size, shapes, mask shape, goals, starts, particles.
    fn check_fields(&self) -> Result<(), ScenarioError> {
        if self.goals.len() > MAX_GOALS {
            return Err(ScenarioError::field("goals", format!("at most {MAX_GOALS} goals, got {}", self.goals.len())));
        }
        if self.obstacles.len() > MAX_OBSTACLES {
            return Err(ScenarioError::field(
                "obstacles",
                format!("at most {MAX_OBSTACLES} shapes, got {} (draw finer obstacles with a mask)", self.obstacles.len()),
            ));
        }
        if let Some(StartsSpec::Points(p)) = &self.starts {
            if p.len() > MAX_START_POINTS {
                return Err(ScenarioError::field("starts", format!("at most {MAX_START_POINTS} start points, got {}", p.len())));
            }
        }
        if self.size != SIZE {
            return Err(ScenarioError::field("size", format!("must be {SIZE}, got {}", self.size)));
        }
        for (i, shape) in self.obstacles.iter().enumerate() {
            match shape {
                Shape::Rect(r) => check_rect(&format!("obstacles[{i}].rect"), r)?,
                Shape::Disc(d) => check_disc(&format!("obstacles[{i}].disc"), d)?,
            }
        }
        if let Some(rows) = &self.mask {
            check_mask(rows)?;
        }
        if self.goals.is_empty() {
            return Err(ScenarioError::field("goals", "at least one goal is required"));
        }
        for (i, g) in self.goals.iter().enumerate() {
            check_point(&format!("goals[{i}]"), g)?;
        }
        match &self.starts {
            None => {}
            Some(StartsSpec::Rect(r)) => check_rect("starts.rect", r)?,
            Some(StartsSpec::Points(p)) if p.is_empty() => return Err(ScenarioError::field("starts", "the list of start points is empty")),
            Some(StartsSpec::Points(p)) => {
                for (i, q) in p.iter().enumerate() {
                    check_point(&format!("starts[{i}]"), q)?;
                }
            }
        }
        match self.particles {
            Some(0) => Err(ScenarioError::field("particles", "must be at least 1")),
            Some(n) if n > MAX_PARTICLES => {
                Err(ScenarioError::field("particles", format!("must be at most {MAX_PARTICLES} (params::MAX_PARTICLES), got {n}")))
            }
            _ => Ok(()),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Field checks
// ---------------------------------------------------------------------------------------------

const M: f32 = SIZE as f32;

fn check_finite(field: &str, values: &[f32]) -> Result<(), ScenarioError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ScenarioError::field(field, "non-finite number"))
    }
}

/// `name = value` must lie in [0, 64] (closed: shapes may touch the far edge).
fn check_on_map(field: &str, name: &str, value: f32) -> Result<(), ScenarioError> {
    if (0.0..=M).contains(&value) {
        Ok(())
    } else {
        Err(ScenarioError::field(field, format!("{name} = {value} is outside the map (0..{SIZE})")))
    }
}

fn check_positive(field: &str, name: &str, value: f32) -> Result<(), ScenarioError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::field(field, format!("{name} must be positive, got {value}")))
    }
}

fn check_rect(field: &str, r: &[f32; 4]) -> Result<(), ScenarioError> {
    check_finite(field, r)?;
    let [x, y, w, h] = *r;
    check_positive(field, "w", w)?;
    check_positive(field, "h", h)?;
    check_on_map(field, "x", x)?;
    check_on_map(field, "y", y)?;
    check_on_map(field, "x + w", x + w)?;
    check_on_map(field, "y + h", y + h)
}

fn check_disc(field: &str, d: &[f32; 3]) -> Result<(), ScenarioError> {
    check_finite(field, d)?;
    check_positive(field, "r", d[2])?;
    check_on_map(field, "cx", d[0])?;
    check_on_map(field, "cy", d[1])
}

/// A point (goal or start) must lie on the map: x, y in [0, 64).
fn check_point(field: &str, p: &[f32; 2]) -> Result<(), ScenarioError> {
    check_finite(field, p)?;
    for (name, v) in [("x", p[0]), ("y", p[1])] {
        if !(0.0..M).contains(&v) {
            return Err(ScenarioError::field(field, format!("{name} = {v} is outside the map (0..{SIZE})")));
        }
    }
    Ok(())
}

fn check_mask(rows: &[String]) -> Result<(), ScenarioError> {
    if rows.len() != SIZE {
        return Err(ScenarioError::field("mask", format!("expected {SIZE} rows, got {}", rows.len())));
    }
    for (i, row) in rows.iter().enumerate() {
        let n = row.chars().count();
        if n != SIZE {
            return Err(ScenarioError::field(format!("mask[{i}]"), format!("expected {SIZE} characters, got {n}")));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Rasterisation
// ---------------------------------------------------------------------------------------------

/// Mark the cells whose centre lies in `shape`.
pub fn stamp_shape(cells: &mut [bool], shape: &Shape) {
    for y in 0..SIZE {
        for x in 0..SIZE {
            let c = [x as f32 + 0.5, y as f32 + 0.5];
            if shape_contains(shape, c) {
                cells[idx(x, y)] = true;
            }
        }
    }
}

/// Is the point inside the shape? Rects are half-open `[x, x + w) x [y, y + h)`, discs closed.
pub fn shape_contains(shape: &Shape, p: [f32; 2]) -> bool {
    match *shape {
        Shape::Rect([x, y, w, h]) => p[0] >= x && p[0] < x + w && p[1] >= y && p[1] < y + h,
        Shape::Disc([cx, cy, r]) => (p[0] - cx) * (p[0] - cx) + (p[1] - cy) * (p[1] - cy) <= r * r,
    }
}

// ---------------------------------------------------------------------------------------------
// Map-dependent checks
// ---------------------------------------------------------------------------------------------

/// Warnings about goals: unreachable ones, too close to obstacles, more than were trained.
fn goal_warnings(scene: &Scene) -> Vec<String> {
    let map = &scene.map;
    let mut out = Vec::new();
    for (i, &g) in scene.goals.iter().enumerate() {
        let at = format!("goals[{i}] at ({:.1}, {:.1})", g[0], g[1]);
        if map.is_obstacle_at(g) {
            out.push(format!("{at} lies inside an obstacle: it is unreachable"));
        } else if map.goal_component(g).is_none() {
            out.push(format!("{at} lies in an insulator (within one cell of an obstacle, or in the 2-cell frame): it is unreachable"));
        } else if !map.has_clearance(g) {
            out.push(format!("{at} is closer than {CLEARANCE_PX} px to an obstacle (training goals keep at least {CLEARANCE_PX} px)"));
        }
    }
    if scene.goals.len() > TRAINED_MAX_GOALS {
        out.push(format!("goals: {} goals; the network was trained with at most {TRAINED_MAX_GOALS}", scene.goals.len()));
    }
    if scene.goal_components().iter().all(Option::is_none) {
        out.push("goals: no goal is reachable; every particle will be stranded".to_string());
    }
    out
}

/// Errors and warnings about the start region. The errors are the sampler's own
/// ([`start_problem`] with the default bound), so a scenario that validates always samples.
fn start_checks(scene: &Scene) -> Result<Vec<String>, ScenarioError> {
    let map = &scene.map;
    if let Some((field, message)) = start_problem(map, &scene.starts, SamplerParams::default().bound) {
        return Err(ScenarioError::Field { field, message });
    }
    let goal_comps: Vec<u32> = scene.goal_components().into_iter().flatten().collect();
    let mut out = Vec::new();
    match &scene.starts {
        Starts::Anywhere => {}
        Starts::Rect(r) => {
            let [x, y, w, h] = *r;
            let clear = start_lattice(map, [x, y, x + w, y + h], SamplerParams::default().bound);
            let reaches = clear.iter().any(|&p| map.component_at(p).is_some_and(|c| goal_comps.contains(&c)));
            if !reaches && !goal_comps.is_empty() {
                out.push("starts: no goal is reachable from the start region".to_string());
            }
        }
        Starts::Points(points) => {
            for (i, &p) in points.iter().enumerate() {
                let at = format!("starts[{i}] at ({:.1}, {:.1})", p[0], p[1]);
                if !map.has_clearance(p) {
                    out.push(format!("{at} is closer than {CLEARANCE_PX} px to an obstacle"));
                } else if !map.component_at(p).is_some_and(|c| goal_comps.contains(&c)) {
                    out.push(format!("{at} cannot reach any goal"));
                }
            }
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// serde_json errors -> field paths
// ---------------------------------------------------------------------------------------------

/// Turn a serde_json error into a [`ScenarioError`] naming the field at the error's position.
/// `is_json`: the text is known to be JSON, so the error is about its shape.
fn json_error(json: &str, e: &serde_json::Error, is_json: bool) -> ScenarioError {
    let full = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let msg = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
    let offset = byte_offset(json, e.line(), e.column());
    let path = path_at(json, offset, true);
    if msg.starts_with("number out of range") {
        return ScenarioError::field(or_top(&path), format!("non-finite number ({msg}{suffix})"));
    }
    if !is_json && (e.is_syntax() || e.is_eof() || e.is_io()) {
        // The offending character itself is not part of the path.
        let path = path_at(json, offset.saturating_sub(1), true);
        let within = if path.is_empty() { String::new() } else { format!(" (in {path})") };
        return ScenarioError::NotJson(format!("{full}{within}"));
    }
    if msg == "trailing characters" {
        // serde_json's word for a fixed-size array with more elements than it takes.
        return ScenarioError::field(or_top(&path), format!("too many values in this array ({msg}{suffix})"));
    }
    if let Some(name) = quoted_name(&msg, "unknown field `") {
        // The object's own path: its last key is the unknown one (which may contain `.` or
        // `[`, so it is not cut off the joined path).
        let parent = path_at(json, offset, false);
        let field = if parent.is_empty() { name } else { format!("{parent}.{name}") };
        return ScenarioError::UnknownField { field, line: e.line(), column: e.column() };
    }
    if let Some(name) = quoted_name(&msg, "missing field `") {
        // The error is at the end of the object that lacks the field: its path, not its last
        // key. Once its closing brace is read, the object's path is the parent's last key.
        let closed = json.as_bytes()[..offset.min(json.len())].trim_ascii_end().ends_with(b"}");
        let object = path_at(json, offset, closed);
        let field = if object.is_empty() { name } else { format!("{object}.{name}") };
        return ScenarioError::field(field, "missing (this field is required)");
    }
    ScenarioError::field(or_top(&path), format!("{msg}{suffix}"))
}

/// The path, or `scenario` for the top level (`scenario[0]` if the top level is an array).
fn or_top(path: &str) -> String {
    if path.is_empty() || path.starts_with('[') {
        format!("scenario{path}")
    } else {
        path.to_string()
    }
}

/// The name between `prefix` and the next backquote of a serde message.
fn quoted_name(msg: &str, prefix: &str) -> Option<String> {
    let rest = msg.strip_prefix(prefix)?;
    Some(rest[..rest.find('`')?].to_string())
}

/// Byte offset of serde_json's (1-based line, byte column) position.
fn byte_offset(json: &str, line: usize, column: usize) -> usize {
    let line_start: usize = json.split_inclusive('\n').take(line.saturating_sub(1)).map(str::len).sum();
    (line_start + column).min(json.len())
}

/// One open container while scanning JSON text.
enum Frame {
    Object { key: Option<String>, expect_key: bool },
    Array { index: usize },
}

/// The path (`goals[1]`, `obstacles[0].rect`) of the value being read at byte `offset`. With
/// `last_key` false, the key of the innermost open object is left out (the object's own path).
pub fn path_at(json: &str, offset: usize, last_key: bool) -> String {
    let bytes = json.as_bytes();
    let mut stack: Vec<Frame> = Vec::new();
    let mut i = 0;
    while i < offset.min(bytes.len()) {
        match bytes[i] {
            b'"' => {
                let (s, end) = read_string(bytes, i);
                if let Some(Frame::Object { key, expect_key: expect @ true }) = stack.last_mut() {
                    *key = Some(s);
                    *expect = false;
                }
                i = end;
                continue;
            }
            b'{' => stack.push(Frame::Object { key: None, expect_key: true }),
            b'[' => stack.push(Frame::Array { index: 0 }),
            b'}' | b']' => {
                stack.pop();
            }
            b',' => match stack.last_mut() {
                Some(Frame::Array { index }) => *index += 1,
                Some(Frame::Object { expect_key, .. }) => *expect_key = true,
                None => {}
            },
            _ => {}
        }
        i += 1;
    }
    if !last_key {
        if let Some(Frame::Object { key, .. }) = stack.last_mut() {
            *key = None;
        }
    }
    let mut path = String::new();
    for frame in &stack {
        match frame {
            Frame::Object { key: Some(k), .. } => {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(k);
            }
            Frame::Object { key: None, .. } => {}
            Frame::Array { index } => path.push_str(&format!("[{index}]")),
        }
    }
    path
}

/// Read the JSON string starting at the quote at `start`; returns its text (escapes decoded
/// where the string is complete) and the index after the closing quote (or the end of input).
fn read_string(bytes: &[u8], start: usize) -> (String, usize) {
    let mut i = start + 1;
    while i < bytes.len() && bytes[i] != b'"' {
        i += if bytes[i] == b'\\' { 2 } else { 1 };
    }
    let end = i.min(bytes.len());
    let decoded = (end < bytes.len())
        .then(|| std::str::from_utf8(&bytes[start..=end]).ok().and_then(|s| serde_json::from_str::<String>(s).ok()))
        .flatten();
    let text = decoded.unwrap_or_else(|| String::from_utf8_lossy(&bytes[start + 1..end]).into_owned());
    (text, end + 1)
}

// ---------------------------------------------------------------------------------------------
// serde for StartsSpec: a rect object or a list of points
// ---------------------------------------------------------------------------------------------

impl Serialize for StartsSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            StartsSpec::Rect(r) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("rect", r)?;
                m.end()
            }
            StartsSpec::Points(p) => p.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for StartsSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StartsVisitor)
    }
}

struct StartsVisitor;

impl<'de> Visitor<'de> for StartsVisitor {
    type Value = StartsSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("{\"rect\": [x, y, w, h]} or a list of [x, y] points")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<StartsSpec, A::Error> {
        let mut points = Vec::new();
        while let Some(p) = seq.next_element::<[f32; 2]>()? {
            points.push(p);
        }
        Ok(StartsSpec::Points(points))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<StartsSpec, A::Error> {
        let mut rect = None;
        while let Some(key) = map.next_key::<String>()? {
            if key != "rect" {
                return Err(de::Error::unknown_field(&key, &["rect"]));
            }
            if rect.is_some() {
                return Err(de::Error::duplicate_field("rect"));
            }
            rect = Some(map.next_value::<[f32; 4]>()?);
        }
        rect.map(StartsSpec::Rect).ok_or_else(|| de::Error::missing_field("rect"))
    }
}
