//! The scenario file, JSON version 1 (SPEC section 10): parsing, validation with messages that
//! name the offending field, rasterisation into a [`Scene`], and the way back.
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
//! No file I/O here: the CLI reads files, the browser page passes strings.

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};

use crate::map::{cell_of, idx, Map, Scene, Starts};
use crate::params::{CELLS, CLEARANCE_PX, SIZE};

/// Default number of particles of an episode (the paper's 100).
pub const DEFAULT_PARTICLES: usize = 100;
pub use crate::params::{MAX_GOALS, MAX_PARTICLES, TRAINED_MAX_GOALS};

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

/// What is wrong with a scenario. Every message names the field it is about.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ScenarioError {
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

/// Parse a scenario from JSON text and check its fields (not yet the map: see
/// [`Scenario::to_scene`]).
pub fn parse(json: &str) -> Result<Scenario, ScenarioError> {
    if !json.trim_start().starts_with('{') {
        // serde would accept a struct written as an array; the format is an object.
        return Err(match serde_json::from_str::<de::IgnoredAny>(json) {
            Err(e) => ScenarioError::NotJson(e.to_string()),
            Ok(_) => ScenarioError::field("scenario", "expected a JSON object {\"name\": ..., \"size\": 64, ...}"),
        });
    }
    let scenario: Scenario = serde_json::from_str(json).map_err(|e| json_error(json, &e))?;
    scenario.check_fields()?;
    Ok(scenario)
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
        let mask = (0..SIZE)
            .map(|y| (0..SIZE).map(|x| if obstacles[idx(x, y)] { '#' } else { '.' }).collect())
            .collect();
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
            Some(StartsSpec::Points(p)) if p.is_empty() => {
                return Err(ScenarioError::field("starts", "the list of start points is empty"))
            }
            Some(StartsSpec::Points(p)) => {
                for (i, q) in p.iter().enumerate() {
                    check_point(&format!("starts[{i}]"), q)?;
                }
            }
        }
        match self.particles {
            Some(0) => Err(ScenarioError::field("particles", "must be at least 1")),
            Some(n) if n > MAX_PARTICLES => {
                Err(ScenarioError::field("particles", format!("must be at most {MAX_PARTICLES}, got {n}")))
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
            out.push(format!(
                "{at} lies in an insulator (within one cell of an obstacle, or in the 2-cell frame): it is unreachable"
            ));
        } else if !map.has_clearance(g) {
            out.push(format!(
                "{at} is closer than {CLEARANCE_PX} px to an obstacle (training goals keep at least {CLEARANCE_PX} px)"
            ));
        }
    }
    if scene.goals.len() > TRAINED_MAX_GOALS {
        out.push(format!(
            "goals: {} goals; the network was trained with at most {TRAINED_MAX_GOALS}",
            scene.goals.len()
        ));
    }
    if scene.goal_components().iter().all(Option::is_none) {
        out.push("goals: no goal is reachable; every particle will be stranded".to_string());
    }
    out
}

/// Errors and warnings about the start region.
fn start_checks(scene: &Scene) -> Result<Vec<String>, ScenarioError> {
    let map = &scene.map;
    let goal_comps: Vec<u32> = scene.goal_components().into_iter().flatten().collect();
    let mut out = Vec::new();
    match &scene.starts {
        Starts::Anywhere => {}
        Starts::Rect(r) => {
            let clear: Vec<[f32; 2]> = rect_probe_points(r).filter(|&p| map.has_clearance(p)).collect();
            if clear.is_empty() {
                return Err(ScenarioError::field(
                    "starts",
                    format!("no free point at least {CLEARANCE_PX} px from obstacles in the start region"),
                ));
            }
            let reaches = clear.iter().any(|&p| map.component_at(p).is_some_and(|c| goal_comps.contains(&c)));
            if !reaches && !goal_comps.is_empty() {
                out.push("starts: no goal is reachable from the start region".to_string());
            }
        }
        Starts::Points(points) => {
            for (i, &p) in points.iter().enumerate() {
                let at = format!("starts[{i}] at ({:.1}, {:.1})", p[0], p[1]);
                if map.is_obstacle_at(p) {
                    return Err(ScenarioError::field(format!("starts[{i}]"), format!("{at} lies inside an obstacle")));
                }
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

/// A grid of probe points inside a start rect (about every half pixel, at least its centre).
fn rect_probe_points(r: &[f32; 4]) -> impl Iterator<Item = [f32; 2]> {
    let [x, y, w, h] = *r;
    let nx = ((w * 2.0).ceil() as usize).clamp(1, 2 * SIZE);
    let ny = ((h * 2.0).ceil() as usize).clamp(1, 2 * SIZE);
    (0..ny).flat_map(move |j| {
        (0..nx).map(move |i| [x + (i as f32 + 0.5) * w / nx as f32, y + (j as f32 + 0.5) * h / ny as f32])
    })
    .filter(|&p| cell_of(p).is_some())
}

// ---------------------------------------------------------------------------------------------
// serde_json errors -> field paths
// ---------------------------------------------------------------------------------------------

/// Turn a serde_json error into a [`ScenarioError`] naming the field at the error's position.
fn json_error(json: &str, e: &serde_json::Error) -> ScenarioError {
    let full = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let msg = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
    let offset = byte_offset(json, e.line(), e.column());
    let path = path_at(json, offset, true);
    if msg.starts_with("number out of range") {
        return ScenarioError::field(or_top(&path), format!("non-finite number ({msg}{suffix})"));
    }
    if e.is_syntax() || e.is_eof() || e.is_io() {
        // The offending character itself is not part of the path.
        let path = path_at(json, offset.saturating_sub(1), true);
        let within = if path.is_empty() { String::new() } else { format!(" (in {path})") };
        return ScenarioError::NotJson(format!("{full}{within}"));
    }
    if let Some(name) = quoted_name(&msg, "unknown field `") {
        let parent = parent_path(&path);
        let field = if parent.is_empty() { name } else { format!("{parent}.{name}") };
        return ScenarioError::UnknownField { field, line: e.line(), column: e.column() };
    }
    if let Some(name) = quoted_name(&msg, "missing field `") {
        // The error is at the end of the object that lacks the field: its path, not its last
        // key. Once its closing brace is read, the object's path is the parent's last key.
        let closed = json[..offset.min(json.len())].trim_end().ends_with('}');
        let object = path_at(json, offset, closed);
        let field = if object.is_empty() { name } else { format!("{object}.{name}") };
        return ScenarioError::field(field, "missing (this field is required)");
    }
    ScenarioError::field(or_top(&path), format!("{msg}{suffix}"))
}

/// The path, or `scenario` for the top level (`scenario[0]` if the top level is an array).
fn or_top(path: &str) -> String {
    if path.is_empty() || path.starts_with('[') { format!("scenario{path}") } else { path.to_string() }
}

/// The name between `prefix` and the next backquote of a serde message.
fn quoted_name(msg: &str, prefix: &str) -> Option<String> {
    let rest = msg.strip_prefix(prefix)?;
    Some(rest[..rest.find('`')?].to_string())
}

/// `a.b[2]` -> `a.b`; `a.b` -> `a`; `a` -> ``.
fn parent_path(path: &str) -> String {
    match path.rfind(['.', '[']) {
        Some(i) => path[..i].to_string(),
        None => String::new(),
    }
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

/// Read the JSON string starting at the quote at `start`; returns its raw text and the index
/// after the closing quote (or the end of input).
fn read_string(bytes: &[u8], start: usize) -> (String, usize) {
    let mut i = start + 1;
    while i < bytes.len() && bytes[i] != b'"' {
        i += if bytes[i] == b'\\' { 2 } else { 1 };
    }
    let end = i.min(bytes.len());
    (String::from_utf8_lossy(&bytes[start + 1..end]).into_owned(), end + 1)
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
