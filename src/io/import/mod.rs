//! Map import: real map files turned into an occupancy grid ([`Occupancy`]), then cropped and
//! resampled to a size the planner takes.
//!
//! Three kinds of file:
//! - a ROS map_server map: a YAML file (`image`, `resolution`, `origin`, `negate`,
//!   `occupied_thresh`, `free_thresh`, optional `mode`) and the PGM/PNG image it names, relative
//!   to the YAML's folder. A pixel of value v has occupancy p = (255 - v) / 255 (v / 255 with
//!   `negate`); p > occupied_thresh is an obstacle, p < free_thresh is free, anything between is
//!   unknown and counts as [`Unknown::Obstacle`] unless told otherwise;
//! - a Moving AI benchmark `.map` (Sturtevant 2012): the header `type octile`, `height H`,
//!   `width W`, `map`, then H rows of W characters, `.` `G` `S` passable, `@` `O` `T` `W` blocked;
//! - a plain PNG, JPEG or PGM picture: an obstacle wherever the luminance is below a threshold.
//!
//! The parsers take bytes and give a grid (no file I/O, so the page can call them from wasm);
//! [`load_path`] is the thin layer that reads files. Nothing here panics on any input: every
//! problem is an [`ImportError`] naming the file, the line or field, and what is wrong. Images
//! whose header claims more than [`MAX_SIDE`] px a side or [`MAX_PIXELS`] pixels are refused
//! before they are decoded.

mod build;
mod image;
mod movingai;
mod options;
mod read;
mod report;
mod resample;
mod ros;

pub use build::{import_files, import_path, long_route_warning, to_scenario, LONG_ROUTE_LEVELS};
pub use image::{image_dimensions, parse_image};
pub use movingai::parse_movingai;
pub use options::{default_target, ScenarioOptions, IMPORT_STARTS};
pub use read::{base_name, detect_format, load_path, read_map, ImportOptions};
pub use report::{GoalReport, Report};
pub use resample::{compare_resampled, crop, resample, target_size, Resampled, Target, OPENED_WARNING};
pub use ros::{parse_ros_yaml, ros_occupancy, Imported, RosMode, RosYaml};

pub use crate::params::{
    IMPORT_MAX_PIXELS as MAX_PIXELS, IMPORT_MAX_SIDE as MAX_SIDE, IMPORT_OUT_SIDES as OUT_SIDES, MAX_MAP_FILE_BYTES as MAX_FILE_BYTES,
    MAX_MAP_YAML_BYTES as MAX_YAML_BYTES,
};

/// An occupancy grid: `obstacle[y * width + x]`, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Occupancy {
    pub width: usize,
    pub height: usize,
    /// Row-major, y down.
    pub obstacle: Vec<bool>,
    /// Metres per cell, when the file says (ROS maps).
    pub cell_m: Option<f32>,
}

impl Occupancy {
    /// Is (x, y) an obstacle? Off the grid, or on a grid whose mask is short, counts as not.
    pub fn at(&self, x: usize, y: usize) -> bool {
        x < self.width && self.obstacle.get(y * self.width + x).copied().unwrap_or(false)
    }
    /// Number of obstacle cells.
    pub fn obstacles(&self) -> usize {
        self.obstacle.iter().filter(|&&b| b).count()
    }
    /// Share of the cells that are obstacles (0 for an empty grid).
    pub fn obstacle_fraction(&self) -> f64 {
        if self.obstacle.is_empty() {
            0.0
        } else {
            self.obstacles() as f64 / self.obstacle.len() as f64
        }
    }
    /// Do the sides and the mask agree?
    fn is_consistent(&self) -> bool {
        self.width > 0 && self.height > 0 && self.width.checked_mul(self.height) == Some(self.obstacle.len())
    }
}

/// What a ROS map's unknown pixels (between the two thresholds) become.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Unknown {
    /// Unknown space is not safe to plan through (the default).
    #[default]
    Obstacle,
    Free,
}

/// How a resampled cell is decided from the source pixels under it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Pool {
    /// An obstacle if any source pixel under it is one: thin walls survive (the default).
    #[default]
    Any,
    /// An obstacle if at least half of the source pixels under it are.
    Majority,
    /// The source pixel under the cell's centre.
    Nearest,
}

/// The kind of a map file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Format {
    /// Tell by the content (image signatures, the `.map` header), then by the extension.
    #[default]
    Auto,
    /// ROS map_server YAML plus its image.
    Ros,
    /// Moving AI benchmark `.map`.
    MovingAi,
    /// A plain PNG/JPEG/PGM picture, thresholded.
    Image,
}

impl Format {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Format::Auto => "auto",
            Format::Ros => "ros",
            Format::MovingAi => "movingai",
            Format::Image => "image",
        }
    }
}

impl std::str::FromStr for Format {
    type Err = String;
    fn from_str(s: &str) -> Result<Format, String> {
        match s {
            "auto" => Ok(Format::Auto),
            "ros" => Ok(Format::Ros),
            "movingai" => Ok(Format::MovingAi),
            "image" => Ok(Format::Image),
            _ => Err(format!("expected auto, ros, movingai or image, got \"{s}\"")),
        }
    }
}

impl std::str::FromStr for Pool {
    type Err = String;
    fn from_str(s: &str) -> Result<Pool, String> {
        match s {
            "any" => Ok(Pool::Any),
            "majority" => Ok(Pool::Majority),
            "nearest" => Ok(Pool::Nearest),
            _ => Err(format!("expected any, majority or nearest, got \"{s}\"")),
        }
    }
}

impl std::str::FromStr for Unknown {
    type Err = String;
    fn from_str(s: &str) -> Result<Unknown, String> {
        match s {
            "obstacle" => Ok(Unknown::Obstacle),
            "free" => Ok(Unknown::Free),
            _ => Err(format!("expected obstacle or free, got \"{s}\"")),
        }
    }
}

/// Everything wrong with an import. Each message names the file (as given), then the line or
/// field, then the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    #[error("{file}: cannot read: {message}")]
    Io { file: String, message: String },
    #[error("{file}: {message}")]
    File { file: String, message: String },
    #[error("{file}: {width} x {height} px is too large to import (at most {MAX_SIDE} px a side and 64 M pixels)")]
    TooLarge { file: String, width: u64, height: u64 },
    #[error("{file}: not a PGM/PNG/JPEG image: {message}")]
    NotImage { file: String, message: String },
    #[error("{file}: not a YAML file: {message}")]
    Yaml { file: String, message: String },
    #[error("{file}: field \"{field}\": {message}")]
    Field { file: String, field: &'static str, message: String },
    #[error("{file} line {line}: {message}")]
    Line { file: String, line: usize, message: String },
    #[error("{option}: {message}")]
    Option { option: &'static str, message: String },
    /// The map does not make a scenario (no free space under the radius...); the file is
    /// named once it is known.
    #[error("{message}")]
    Map { message: String },
}

fn field(file: &str, field: &'static str, message: impl Into<String>) -> ImportError {
    ImportError::Field { file: file.to_string(), field, message: message.into() }
}

fn line_err(file: &str, line: usize, message: impl Into<String>) -> ImportError {
    ImportError::Line { file: file.to_string(), line, message: message.into() }
}

fn option(option: &'static str, message: impl Into<String>) -> ImportError {
    ImportError::Option { option, message: message.into() }
}

/// Refuse sizes past [`MAX_SIDE`] a side or [`MAX_PIXELS`] in all.
fn check_dimensions(file: &str, width: u64, height: u64) -> Result<(), ImportError> {
    if width > MAX_SIDE as u64 || height > MAX_SIDE as u64 || width.saturating_mul(height) > MAX_PIXELS {
        return Err(ImportError::TooLarge { file: file.to_string(), width, height });
    }
    if width == 0 || height == 0 {
        return Err(ImportError::File { file: file.to_string(), message: format!("{width} x {height} px: the map is empty") });
    }
    Ok(())
}

impl Pool {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Pool::Any => "any",
            Pool::Majority => "majority",
            Pool::Nearest => "nearest",
        }
    }
}
