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

use serde::{Deserialize, Serialize};

use crate::method::map::{Grid, Map, Scene, Starts};
use crate::params::{DILATION, SIZE};

mod check;
mod escape;
mod mask;
mod parse;
mod serde_impls;
mod warnings;

pub use escape::escape_controls;
pub use mask::{decode_mask_png, mask_png, mask_rows, shape_contains, stamp_shape};
pub use parse::{parse, parse_bytes, path_at};
use warnings::start_checks;
pub use warnings::{goal_warnings, start_point_problems, StartPointProblems};

/// Default number of particles of an episode (the paper's 100).
pub const DEFAULT_PARTICLES: usize = 100;
pub use crate::params::{MAX_GOALS, MAX_PARTICLES, MAX_SCENARIO_BYTES, TRAINED_MAX_GOALS};
/// Largest number of obstacle shapes (a mask draws anything finer).
pub const MAX_OBSTACLES: usize = 4096;
/// Largest number of start points (each particle gets one in turn).
pub const MAX_START_POINTS: usize = MAX_PARTICLES;
/// JSON nested deeper than this is refused before it is read (the format nests 4 levels).
pub const MAX_DEPTH: usize = 16;

/// One obstacle shape, in pixel coordinates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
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
    #[error("the file has {bytes} bytes or more; a scenario has at most {MAX_SCENARIO_BYTES} (params::MAX_SCENARIO_BYTES)")]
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
}
