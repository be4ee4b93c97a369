//! The scenario file, JSON versions 1 and 2 (`docs/method.md` §10): parsing, validation with
//! messages that name the offending field, rasterisation into a [`Scene`], and the way back.
//!
//! Version 1 is the paper's 64 x 64 map (`"size": 64`, a mask of 64 strings). Version 2
//! (`"version": 2`) adds maps of any size (`"size": [W, H]`, 16..=512 a side), the robot radius
//! (`"radius"`, cells, default 1) and a compact mask, `{"png": "<base64 of a grayscale PNG>"}`
//! (dark pixels are obstacles), so that a 512 x 512 map stays small in a file and a URL.
//! Version 1 files load exactly as before.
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

use crate::map::{dist, Grid, Map, Scene, Starts};
use crate::params::{SamplerParams, CLEARANCE_PX, DILATION, MAX_RADIUS, SIZE};
use crate::sampler::{start_lattice, start_problem};

/// Default number of particles of an episode (the paper's 100).
pub const DEFAULT_PARTICLES: usize = 100;
pub use crate::params::{MAX_GOALS, MAX_PARTICLES, TRAINED_MAX_GOALS};
/// Largest scenario file in bytes (a file with a full 64 x 64 mask is about 5 KB, a 512 x 512
/// mask as rows about 270 KB).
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

/// The map's size: a side (`64`; any side of a square map in version 2) or `[W, H]` (version 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SizeSpec {
    Side(usize),
    Dims([usize; 2]),
}

/// A mask: rows of characters (`#` = obstacle), or a base64 grayscale PNG (version 2; a pixel
/// darker than 128 is an obstacle).
#[derive(Clone, Debug, PartialEq)]
pub enum MaskSpec {
    Rows(Vec<String>),
    Png(String),
}

/// The newest scenario format version.
pub const VERSION: u32 = 2;

/// A scenario file. Optional fields are `None` when absent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Absent or 1: the paper's 64 x 64 format; 2: any size, radius, PNG masks.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub version: Option<u32>,
    pub name: String,
    /// 64 in version 1; a side or `[W, H]` in version 2.
    pub size: SizeSpec,
    /// Robot radius in cells (version 2; default 1, the paper's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<usize>,
    #[serde(default)]
    pub obstacles: Vec<Shape>,
    /// H strings of W characters, `#` = obstacle, or a PNG; combined with the shapes.
    #[serde(default)]
    pub mask: Option<MaskSpec>,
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
        let grid = self.grid()?;
        let map = Map::with_grid(grid, self.rasterise()?, self.radius()).map_err(|e| ScenarioError::field("radius", e))?;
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

    /// The scenario of a scene; its obstacles are written as a mask. A paper-size map with the
    /// paper's radius is written as version 1 (64 rows); any other as version 2 with a PNG mask.
    pub fn from_scene(name: &str, scene: &Scene, particles: usize, seed: u64) -> Scenario {
        let (grid, obstacles) = (scene.map.grid(), scene.map.obstacles());
        let paper = grid == Grid::PAPER && scene.map.radius() == DILATION;
        let starts = match &scene.starts {
            Starts::Anywhere => None,
            Starts::Rect(r) => Some(StartsSpec::Rect(*r)),
            Starts::Points(p) => Some(StartsSpec::Points(p.clone())),
        };
        let (version, size, radius, mask) = if paper {
            (None, SizeSpec::Side(SIZE), None, MaskSpec::Rows(mask_rows(grid, obstacles)))
        } else {
            (Some(VERSION), SizeSpec::Dims([grid.width, grid.height]), Some(scene.map.radius()), MaskSpec::Png(mask_png(grid, obstacles)))
        };
        Scenario {
            version,
            name: name.to_string(),
            size,
            radius,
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

    /// The format version (1 when absent).
    pub fn version(&self) -> u32 {
        self.version.unwrap_or(1)
    }

    /// The robot radius in cells (default 1, the paper's).
    pub fn radius(&self) -> usize {
        self.radius.unwrap_or(DILATION)
    }

    /// The map's grid, checked against the version: 64 x 64 in version 1, 16..=512 a side in
    /// version 2.
    pub fn grid(&self) -> Result<Grid, ScenarioError> {
        match (self.version(), self.size) {
            (1, SizeSpec::Side(SIZE)) => Ok(Grid::PAPER),
            (1, SizeSpec::Side(n)) => {
                Err(ScenarioError::field("size", format!("must be {SIZE} in version 1, got {n} (other sizes need \"version\": 2)")))
            }
            (1, SizeSpec::Dims(_)) => Err(ScenarioError::field("size", "[W, H] needs \"version\": 2")),
            (_, SizeSpec::Side(n)) => Grid::new(n, n).map_err(|e| ScenarioError::field("size", e)),
            (_, SizeSpec::Dims([w, h])) => Grid::new(w, h).map_err(|e| ScenarioError::field("size", e)),
        }
    }

    /// Obstacle cells of the shapes and the mask, row-major.
    pub fn rasterise(&self) -> Result<Vec<bool>, ScenarioError> {
        let grid = self.grid()?;
        let mut cells = vec![false; grid.cells()];
        for shape in &self.obstacles {
            stamp_shape(grid, &mut cells, shape);
        }
        match &self.mask {
            None => {}
            Some(MaskSpec::Rows(rows)) => {
                for (y, row) in rows.iter().enumerate().take(grid.height) {
                    for (x, ch) in row.chars().enumerate().take(grid.width) {
                        cells[grid.idx(x, y)] |= ch == '#';
                    }
                }
            }
            Some(MaskSpec::Png(data)) => {
                for (c, o) in decode_mask_png(grid, data)?.into_iter().enumerate() {
                    cells[c] |= o;
                }
            }
        }
        Ok(cells)
    }

    /// Field checks that need no map: version, size, radius, shapes, mask shape, goals, starts,
    /// particles.
    fn check_fields(&self) -> Result<(), ScenarioError> {
        if !(1..=VERSION).contains(&self.version()) {
            return Err(ScenarioError::field("version", format!("must be 1 or {VERSION}, got {}", self.version())));
        }
        let grid = self.grid()?;
        if let Some(r) = self.radius {
            if self.version() < 2 {
                return Err(ScenarioError::field("radius", "needs \"version\": 2"));
            }
            if r > MAX_RADIUS {
                return Err(ScenarioError::field("radius", format!("must be at most {MAX_RADIUS} cells, got {r}")));
            }
        }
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
        for (i, shape) in self.obstacles.iter().enumerate() {
            match shape {
                Shape::Rect(r) => check_rect(grid, &format!("obstacles[{i}].rect"), r)?,
                Shape::Disc(d) => check_disc(grid, &format!("obstacles[{i}].disc"), d)?,
            }
        }
        match &self.mask {
            None => {}
            Some(MaskSpec::Rows(rows)) => check_mask(grid, rows)?,
            Some(MaskSpec::Png(_)) if self.version() < 2 => return Err(ScenarioError::field("mask.png", "needs \"version\": 2")),
            Some(MaskSpec::Png(data)) => {
                decode_mask_png(grid, data)?;
            }
        }
        if self.goals.is_empty() {
            return Err(ScenarioError::field("goals", "at least one goal is required"));
        }
        for (i, g) in self.goals.iter().enumerate() {
            check_point(grid, &format!("goals[{i}]"), g)?;
        }
        match &self.starts {
            None => {}
            Some(StartsSpec::Rect(r)) => check_rect(grid, "starts.rect", r)?,
            Some(StartsSpec::Points(p)) if p.is_empty() => return Err(ScenarioError::field("starts", "the list of start points is empty")),
            Some(StartsSpec::Points(p)) => {
                for (i, q) in p.iter().enumerate() {
                    check_point(grid, &format!("starts[{i}]"), q)?;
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

fn check_finite(field: &str, values: &[f32]) -> Result<(), ScenarioError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ScenarioError::field(field, "non-finite number"))
    }
}

/// `name = value` must lie in [0, side] (closed: shapes may touch the far edge).
fn check_on_map(field: &str, name: &str, value: f32, side: usize) -> Result<(), ScenarioError> {
    if (0.0..=side as f32).contains(&value) {
        Ok(())
    } else {
        Err(ScenarioError::field(field, format!("{name} = {value} is outside the map (0..{side})")))
    }
}

fn check_positive(field: &str, name: &str, value: f32) -> Result<(), ScenarioError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::field(field, format!("{name} must be positive, got {value}")))
    }
}

fn check_rect(grid: Grid, field: &str, r: &[f32; 4]) -> Result<(), ScenarioError> {
    check_finite(field, r)?;
    let [x, y, w, h] = *r;
    check_positive(field, "w", w)?;
    check_positive(field, "h", h)?;
    check_on_map(field, "x", x, grid.width)?;
    check_on_map(field, "y", y, grid.height)?;
    check_on_map(field, "x + w", x + w, grid.width)?;
    check_on_map(field, "y + h", y + h, grid.height)
}

fn check_disc(grid: Grid, field: &str, d: &[f32; 3]) -> Result<(), ScenarioError> {
    check_finite(field, d)?;
    check_positive(field, "r", d[2])?;
    check_on_map(field, "cx", d[0], grid.width)?;
    check_on_map(field, "cy", d[1], grid.height)
}

/// A point (goal or start) must lie on the map: x in [0, W), y in [0, H).
fn check_point(grid: Grid, field: &str, p: &[f32; 2]) -> Result<(), ScenarioError> {
    check_finite(field, p)?;
    for (name, v, side) in [("x", p[0], grid.width), ("y", p[1], grid.height)] {
        if !(0.0..side as f32).contains(&v) {
            return Err(ScenarioError::field(field, format!("{name} = {v} is outside the map (0..{side})")));
        }
    }
    Ok(())
}

fn check_mask(grid: Grid, rows: &[String]) -> Result<(), ScenarioError> {
    if rows.len() != grid.height {
        return Err(ScenarioError::field("mask", format!("expected {} rows, got {}", grid.height, rows.len())));
    }
    for (i, row) in rows.iter().enumerate() {
        let n = row.chars().count();
        if n != grid.width {
            return Err(ScenarioError::field(format!("mask[{i}]"), format!("expected {} characters, got {n}", grid.width)));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Mask encodings
// ---------------------------------------------------------------------------------------------

/// The mask as rows of `#` (obstacle) and `.`.
pub fn mask_rows(grid: Grid, obstacles: &[bool]) -> Vec<String> {
    obstacles.chunks(grid.width).map(|row| row.iter().map(|&o| if o { '#' } else { '.' }).collect()).collect()
}

/// The mask as a base64 grayscale PNG: black (0) obstacles, white (255) free cells.
pub fn mask_png(grid: Grid, obstacles: &[bool]) -> String {
    use base64::Engine;
    let pixels: Vec<u8> = obstacles.iter().map(|&o| if o { 0 } else { 255 }).collect();
    let img = image::GrayImage::from_raw(grid.width as u32, grid.height as u32, pixels).expect("one byte per cell");
    let mut png = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).expect("PNG encoding to memory");
    base64::engine::general_purpose::STANDARD.encode(png)
}

/// Decode a `{"png": ...}` mask: base64, a PNG of exactly the map's size; a pixel darker than 128
/// (luminance, alpha ignored) is an obstacle.
pub fn decode_mask_png(grid: Grid, data: &str) -> Result<Vec<bool>, ScenarioError> {
    use base64::Engine;
    let bad = |m: String| ScenarioError::field("mask.png", m);
    let bytes = base64::engine::general_purpose::STANDARD.decode(data.trim()).map_err(|e| bad(format!("not base64: {e}")))?;
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(&bytes), image::ImageFormat::Png);
    reader.limits(image::Limits::default());
    let (w, h) = reader.into_dimensions().map_err(|e| bad(format!("not a PNG image: {e}")))?;
    if (w as usize, h as usize) != (grid.width, grid.height) {
        return Err(bad(format!("the image is {w} x {h}; the map is {grid}")));
    }
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).map_err(|e| bad(format!("not a PNG image: {e}")))?;
    Ok(img.to_luma8().pixels().map(|p| p.0[0] < 128).collect())
}

// ---------------------------------------------------------------------------------------------
// Rasterisation
// ---------------------------------------------------------------------------------------------

/// Mark the cells whose centre lies in `shape`.
pub fn stamp_shape(grid: Grid, cells: &mut [bool], shape: &Shape) {
    for (c, cell) in cells.iter_mut().enumerate() {
        if shape_contains(shape, grid.centre(c)) {
            *cell = true;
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

/// Warnings about goals: unreachable ones, too close to obstacles, more than were trained
/// ([`Scenario::to_scene`]'s warnings are these and those about the starts).
pub fn goal_warnings(scene: &Scene) -> Vec<String> {
    let map = &scene.map;
    let mut out = Vec::new();
    for (i, &g) in scene.goals.iter().enumerate() {
        let at = format!("goals[{i}] at ({:.1}, {:.1})", g[0], g[1]);
        if map.is_obstacle_at(g) {
            out.push(format!("{at} lies inside an obstacle: it is unreachable"));
        } else if map.goal_component(g).is_none() {
            let r = map.radius();
            let within = if r == 1 { "one cell".to_string() } else { format!("{r} cells") };
            out.push(format!("{at} lies in an insulator (within {within} of an obstacle, or in the 2-cell frame): it is unreachable"));
        } else if !map.has_clearance(g) {
            out.push(format!("{at} is closer than {CLEARANCE_PX} px to an obstacle (training goals keep at least {CLEARANCE_PX} px)"));
        }
    }
    let merge = map.scale().goals_merge_px();
    for (i, &a) in scene.goals.iter().enumerate() {
        for (j, &b) in scene.goals.iter().enumerate().skip(i + 1) {
            let d = dist(a, b);
            let same = map.goal_component(a).is_some_and(|c| map.goal_component(b) == Some(c));
            if d < merge && same && !map.segment_hits_obstacle(a, b) {
                out.push(format!(
                    "goals[{i}] and goals[{j}] are {d:.1} px apart: at the narrowest heat level (std {:.0} px) their peaks all but merge, \
                     and particles may settle between them, outside both success radii ({:.0} px); keep goals {merge:.0} px apart",
                    map.scale().sigma_px(0),
                    map.scale().success_radius_px()
                ));
            }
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
    let mut out = Vec::new();
    match &scene.starts {
        Starts::Anywhere => {}
        Starts::Rect(r) => {
            let goal_comps: Vec<u32> = scene.reached_components();
            let [x, y, w, h] = *r;
            let clear = start_lattice(map, [x, y, x + w, y + h], SamplerParams::default().bound);
            let reaches = clear.iter().any(|&p| map.component_at(p).is_some_and(|c| goal_comps.contains(&c)));
            if !reaches && !goal_comps.is_empty() {
                out.push("starts: no goal is reachable from the start region".to_string());
            }
        }
        Starts::Points(points) => {
            let problems = start_point_problems(scene);
            let near = format!("closer than {CLEARANCE_PX} px to an obstacle");
            point_warnings(&mut out, points, &problems.near_walls, [&format!("is {near}"), &format!("are {near}")]);
            point_warnings(&mut out, points, &problems.stranded, ["cannot reach any goal"; 2]);
        }
    }
    Ok(out)
}

/// The given start points with a problem, by index (empty for a start region).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StartPointProblems {
    /// Closer than [`CLEARANCE_PX`] to an obstacle.
    pub near_walls: Vec<usize>,
    /// Clear of obstacles, but in no goal's component: their particles are stranded.
    pub stranded: Vec<usize>,
}

/// Which of the scene's start points are close to walls or reach no goal.
pub fn start_point_problems(scene: &Scene) -> StartPointProblems {
    let mut problems = StartPointProblems::default();
    let Starts::Points(points) = &scene.starts else { return problems };
    let goal_comps: Vec<u32> = scene.reached_components();
    for (i, &p) in points.iter().enumerate() {
        if !scene.map.has_clearance(p) {
            problems.near_walls.push(i);
        } else if !scene.map.component_at(p).is_some_and(|c| goal_comps.contains(&c)) {
            problems.stranded.push(i);
        }
    }
    problems
}

/// Points listed one per line up to this many; more are one line with the first few.
const LISTED_POINTS: usize = 3;

/// Warnings for the start points `which` that share a problem (`says`: its verb phrase for one
/// point and for several): one per point, or one in all when there are more than
/// [`LISTED_POINTS`] (an imported map has 64 starts).
fn point_warnings(out: &mut Vec<String>, points: &[[f32; 2]], which: &[usize], says: [&str; 2]) {
    let at = |i: usize| format!("starts[{i}] at ({:.1}, {:.1})", points[i][0], points[i][1]);
    if which.len() <= LISTED_POINTS {
        out.extend(which.iter().map(|&i| format!("{} {}", at(i), says[0])));
    } else {
        let first: Vec<String> = which[..LISTED_POINTS].iter().map(|&i| at(i)).collect();
        let (n, total, more) = (which.len(), points.len(), which.len() - LISTED_POINTS);
        out.push(format!("starts: {n} of the {total} start points {}: {}, and {more} more", says[1], first.join(", ")));
    }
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

// ---------------------------------------------------------------------------------------------
// serde for SizeSpec (a number or [W, H]) and MaskSpec (rows or {"png": ...})
// ---------------------------------------------------------------------------------------------

impl Serialize for SizeSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SizeSpec::Side(n) => n.serialize(s),
            SizeSpec::Dims(d) => d.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for SizeSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SizeVisitor)
    }
}

struct SizeVisitor;

impl<'de> Visitor<'de> for SizeVisitor {
    type Value = SizeSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a side in cells (64) or [width, height]")
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<SizeSpec, E> {
        Ok(SizeSpec::Side(usize::try_from(v).unwrap_or(usize::MAX)))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<SizeSpec, A::Error> {
        let w = seq.next_element::<usize>()?.ok_or_else(|| de::Error::invalid_length(0, &self))?;
        let h = seq.next_element::<usize>()?.ok_or_else(|| de::Error::invalid_length(1, &self))?;
        if seq.next_element::<de::IgnoredAny>()?.is_some() {
            return Err(de::Error::invalid_length(3, &self));
        }
        Ok(SizeSpec::Dims([w, h]))
    }
}

impl Serialize for MaskSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            MaskSpec::Rows(rows) => rows.serialize(s),
            MaskSpec::Png(data) => {
                let mut m = s.serialize_map(Some(1))?;
                m.serialize_entry("png", data)?;
                m.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for MaskSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(MaskVisitor)
    }
}

struct MaskVisitor;

impl<'de> Visitor<'de> for MaskVisitor {
    type Value = MaskSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of rows (\"#\" = obstacle) or {\"png\": \"<base64>\"}")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<MaskSpec, A::Error> {
        let mut rows = Vec::new();
        while let Some(r) = seq.next_element::<String>()? {
            rows.push(r);
        }
        Ok(MaskSpec::Rows(rows))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<MaskSpec, A::Error> {
        let mut png = None;
        while let Some(key) = map.next_key::<String>()? {
            if key != "png" {
                return Err(de::Error::unknown_field(&key, &["png"]));
            }
            if png.is_some() {
                return Err(de::Error::duplicate_field("png"));
            }
            png = Some(map.next_value::<String>()?);
        }
        png.map(MaskSpec::Png).ok_or_else(|| de::Error::missing_field("png"))
    }
}
