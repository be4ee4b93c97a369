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

use std::io::{Cursor, Read as _};
use std::path::Path;

use image::{DynamicImage, ImageFormat, ImageReader};

use crate::scenario::Scenario;
use yaml_rust2::{Yaml, YamlLoader};

/// Largest side, in px or characters, of a file that is imported at all.
pub const MAX_SIDE: usize = 8192;
/// Largest number of pixels of an image that is decoded (64 M).
pub const MAX_PIXELS: u64 = 64 << 20;
/// Sides of a resampled map, in cells: the planner's map sizes.
pub const OUT_SIDES: std::ops::RangeInclusive<usize> = 16..=512;
/// Largest map file (image or `.map`) read, in bytes.
pub const MAX_FILE_BYTES: u64 = 256 << 20;
/// Largest ROS map YAML read, in bytes (the real ones are a few hundred bytes).
pub const MAX_YAML_BYTES: u64 = 64 << 10;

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

// ---------------------------------------------------------------------------------------------
// Moving AI `.map`

/// Parse a Moving AI benchmark `.map` (`name` is used in the messages only).
pub fn parse_movingai(name: &str, bytes: &[u8]) -> Result<Occupancy, ImportError> {
    // A final line end ends the last line; it does not start an empty one.
    let body = bytes.strip_suffix(b"\n").unwrap_or(bytes);
    let mut lines = body.split(|&b| b == b'\n').map(|l| l.strip_suffix(b"\r").unwrap_or(l)).enumerate().map(|(i, l)| (i + 1, l));
    let (mut height, mut width, mut typ) = (None, None, None);
    let mut last = 0;
    loop {
        let Some((n, raw)) = lines.next() else {
            return Err(line_err(name, last + 1, "the file ends before the header's \"map\" line (type octile, height H, width W, map)"));
        };
        last = n;
        let text = String::from_utf8_lossy(raw);
        let words: Vec<&str> = text.split_whitespace().collect();
        match words.as_slice() {
            [] => continue,
            ["type", t] => typ = Some(t.to_string()),
            ["height", h] => height = Some(side(name, n, "height", h)?),
            ["width", w] => width = Some(side(name, n, "width", w)?),
            ["map"] => break,
            _ => {
                let shown: String = text.chars().take(40).collect();
                return Err(line_err(
                    name,
                    n,
                    format!("expected a header line (type octile, height H, width W, then map), got \"{shown}\""),
                ));
            }
        }
    }
    for (what, missing) in [("type", typ.is_none()), ("height", height.is_none()), ("width", width.is_none())] {
        if missing {
            return Err(line_err(name, last, format!("the header has no \"{what}\" line before \"map\"")));
        }
    }
    let (width, height) = (width.unwrap_or(0), height.unwrap_or(0));
    let mut obstacle = Vec::with_capacity(width * height);
    for row in 0..height {
        let Some((n, raw)) = lines.next() else {
            return Err(line_err(name, last + 1, format!("the file ends after {row} rows, the header says height {height}")));
        };
        last = n;
        if raw.len() != width {
            return Err(line_err(name, n, format!("row has {} characters, the header says width {width}", raw.len())));
        }
        for (col, &c) in raw.iter().enumerate() {
            obstacle.push(match c {
                b'.' | b'G' | b'S' => false,
                b'@' | b'O' | b'T' | b'W' => true,
                _ => {
                    return Err(line_err(
                        name,
                        n,
                        format!("column {}: unknown character {:?} (passable: . G S; blocked: @ O T W)", col + 1, char::from(c)),
                    ))
                }
            });
        }
    }
    if let Some((n, _)) = lines.find(|(_, l)| !l.iter().all(u8::is_ascii_whitespace)) {
        return Err(line_err(name, n, format!("more rows than the header's height {height}")));
    }
    Ok(Occupancy { width, height, obstacle, cell_m: None })
}

/// A `.map` header side: a whole number in 1..=MAX_SIDE.
fn side(name: &str, line: usize, what: &str, text: &str) -> Result<usize, ImportError> {
    match text.parse::<u64>() {
        Ok(v) if v > MAX_SIDE as u64 => Err(line_err(name, line, format!("{what} {v} is larger than {MAX_SIDE}"))),
        Ok(v) if v >= 1 => Ok(v as usize),
        _ => Err(line_err(name, line, format!("{what} must be a whole number in 1..={MAX_SIDE}, got \"{text}\""))),
    }
}

// ---------------------------------------------------------------------------------------------
// Images

/// A decoded picture reduced to one 8-bit level per pixel, with its alpha if it had one.
struct Gray {
    width: usize,
    height: usize,
    level: Vec<u8>,
    alpha: Option<Vec<u8>>,
}

/// How colour pixels become one level.
#[derive(Clone, Copy)]
enum Mix {
    /// The plain mean of the colour channels (ROS map_server's rule).
    Mean,
    /// sRGB luminance, 0.2126 R + 0.7152 G + 0.0722 B (the `image` crate's rule).
    Luminance,
}

/// The image format named by a file's extension, if any.
fn format_of_extension(name: &str) -> Option<ImageFormat> {
    let ext = Path::new(name).extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "png" => Some(ImageFormat::Png),
        "jpg" | "jpeg" => Some(ImageFormat::Jpeg),
        "pgm" | "pnm" | "ppm" | "pbm" | "pam" => Some(ImageFormat::Pnm),
        _ => None,
    }
}

/// A reader over `bytes`, its format told by the content, else by `name`'s extension.
fn reader<'a>(name: &str, bytes: &'a [u8]) -> Result<ImageReader<Cursor<&'a [u8]>>, ImportError> {
    let not_image = |message: String| ImportError::NotImage { file: name.to_string(), message };
    let mut reader = ImageReader::new(Cursor::new(bytes)).with_guessed_format().map_err(|e| not_image(e.to_string()))?;
    match reader.format() {
        Some(ImageFormat::Png | ImageFormat::Jpeg | ImageFormat::Pnm) => {}
        Some(other) => return Err(not_image(format!("{other:?} images are not supported"))),
        None => match format_of_extension(name) {
            Some(f) => reader.set_format(f),
            None => return Err(not_image("no PNG, JPEG or PNM signature".to_string())),
        },
    }
    Ok(reader)
}

/// The pixel size an image's header claims, read without decoding the pixels.
pub fn image_dimensions(name: &str, bytes: &[u8]) -> Result<(u32, u32), ImportError> {
    reader(name, bytes)?.into_dimensions().map_err(|e| ImportError::NotImage { file: name.to_string(), message: e.to_string() })
}

/// The size in a PNG's IHDR chunk, read by hand: the `png` decoder reads on to the first IDAT
/// chunk before it tells the size, and a cut file that claims a huge picture should be refused
/// as huge, not as cut.
fn png_ihdr_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let ihdr = bytes.strip_prefix(b"\x89PNG\r\n\x1a\n")?.get(..16)?;
    if &ihdr[4..8] != b"IHDR" {
        return None;
    }
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    Some((be(&ihdr[8..12]), be(&ihdr[12..16])))
}

/// Decode an image, refusing one whose header claims more than the limits before decoding.
fn decode(name: &str, bytes: &[u8], mix: Mix) -> Result<Gray, ImportError> {
    if let Some((w, h)) = png_ihdr_size(bytes) {
        check_dimensions(name, w.into(), h.into())?;
    }
    let (w, h) = image_dimensions(name, bytes)?;
    check_dimensions(name, w.into(), h.into())?;
    let mut reader = reader(name, bytes)?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIDE as u32);
    limits.max_image_height = Some(MAX_SIDE as u32);
    reader.limits(limits);
    let img = reader.decode().map_err(|e| ImportError::NotImage { file: name.to_string(), message: e.to_string() })?;
    // The decoder's own size wins over the header's (they agree for every decoder we know).
    if img.width() != w || img.height() != h {
        check_dimensions(name, img.width().into(), img.height().into())?;
    }
    Ok(gray(img, mix))
}

fn gray(img: DynamicImage, mix: Mix) -> Gray {
    let (width, height) = (img.width() as usize, img.height() as usize);
    let colour = img.color().has_color();
    let has_alpha = img.color().has_alpha();
    let one = |r: u8, g: u8, b: u8| -> u8 {
        match mix {
            Mix::Mean => ((r as u32 + g as u32 + b as u32) / 3) as u8,
            Mix::Luminance => ((2126 * r as u32 + 7152 * g as u32 + 722 * b as u32 + 5000) / 10000) as u8,
        }
    };
    let (level, alpha) = match (colour, has_alpha) {
        (false, false) => (img.into_luma8().into_raw(), None),
        (false, true) => {
            let raw = img.into_luma_alpha8().into_raw();
            (raw.iter().step_by(2).copied().collect(), Some(raw.iter().skip(1).step_by(2).copied().collect()))
        }
        (true, false) => (img.into_rgb8().into_raw().chunks_exact(3).map(|p| one(p[0], p[1], p[2])).collect(), None),
        (true, true) => {
            let raw = img.into_rgba8().into_raw();
            (raw.chunks_exact(4).map(|p| one(p[0], p[1], p[2])).collect(), Some(raw.chunks_exact(4).map(|p| p[3]).collect()))
        }
    };
    Gray { width, height, level, alpha }
}

/// Parse a plain picture: an obstacle wherever the luminance (0..1, the picture composited over
/// white if it has alpha; 1 - luminance with `negate`) is below `threshold`.
pub fn parse_image(name: &str, bytes: &[u8], threshold: f32, negate: bool) -> Result<Occupancy, ImportError> {
    if !(0.0..=1.0).contains(&threshold) {
        return Err(option("--threshold", format!("must be in 0..=1, got {threshold}")));
    }
    let g = decode(name, bytes, Mix::Luminance)?;
    let obstacle = g
        .level
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let a = g.alpha.as_ref().map_or(255, |a| a[i]) as f32 / 255.0;
            let lum = v as f32 / 255.0 * a + (1.0 - a);
            let lum = if negate { 1.0 - lum } else { lum };
            lum < threshold
        })
        .collect();
    Ok(Occupancy { width: g.width, height: g.height, obstacle, cell_m: None })
}

// ---------------------------------------------------------------------------------------------
// ROS map_server

/// How map_server reads the pixel values (`mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RosMode {
    /// Occupied, free or unknown by the two thresholds (the default).
    Trinary,
    /// As trinary for us: the values between the thresholds, map_server's probabilities, are
    /// unknown to a binary grid.
    Scale,
    /// v is the occupancy in percent (0..=100); larger values are unknown.
    Raw,
}

/// The fields of a ROS map_server YAML.
#[derive(Clone, Debug, PartialEq)]
pub struct RosYaml {
    /// The image path as written (relative to the YAML's folder unless absolute).
    pub image: String,
    /// Metres per pixel.
    pub resolution: f64,
    /// The pose of the lower-left pixel (x, y, yaw); [0, 0, 0] when absent.
    pub origin: [f64; 3],
    pub negate: bool,
    pub occupied_thresh: f64,
    pub free_thresh: f64,
    pub mode: RosMode,
}

/// Parse a ROS map_server YAML. `image` and `resolution` are required; `origin`, `negate`,
/// `occupied_thresh` (0.65) and `free_thresh` (0.196) take map_server's customary values when
/// absent; other keys are ignored.
pub fn parse_ros_yaml(name: &str, bytes: &[u8]) -> Result<RosYaml, ImportError> {
    let not_yaml = |message: String| ImportError::Yaml { file: name.to_string(), message };
    if bytes.len() as u64 > MAX_YAML_BYTES {
        return Err(not_yaml(format!("{} bytes is more than a map YAML has (at most {MAX_YAML_BYTES})", bytes.len())));
    }
    let text = std::str::from_utf8(bytes).map_err(|e| not_yaml(format!("not UTF-8 text ({e})")))?;
    let docs = YamlLoader::load_from_str(text).map_err(|e| {
        let m = e.marker();
        not_yaml(format!("line {} column {}: {}", m.line(), m.col() + 1, e.info()))
    })?;
    let Some(Yaml::Hash(map)) = docs.first() else {
        return Err(not_yaml("expected a map of fields (image: ..., resolution: ...)".to_string()));
    };
    let get = |key: &str| map.get(&Yaml::String(key.to_string()));
    let number = |key: &'static str, value: &Yaml| -> Result<f64, ImportError> {
        match value {
            Yaml::Integer(i) => Ok(*i as f64),
            Yaml::Real(_) => value.as_f64().filter(|v| v.is_finite()).ok_or_else(|| field(name, key, "expected a finite number")),
            other => Err(field(name, key, format!("expected a number, got {}", describe(other)))),
        }
    };
    let image = match get("image") {
        None => return Err(field(name, "image", "missing (the map's PGM/PNG file)")),
        Some(Yaml::String(s)) if !s.trim().is_empty() => s.trim().to_string(),
        Some(other) => return Err(field(name, "image", format!("expected a file name, got {}", describe(other)))),
    };
    let resolution = match get("resolution") {
        None => return Err(field(name, "resolution", "missing (metres per pixel)")),
        Some(v) => number("resolution", v)?,
    };
    if resolution <= 0.0 {
        return Err(field(name, "resolution", format!("must be positive (metres per pixel), got {resolution}")));
    }
    let origin = match get("origin") {
        None => [0.0; 3],
        Some(Yaml::Array(a)) if a.len() == 2 || a.len() == 3 => {
            let mut o = [0.0; 3];
            for (slot, v) in o.iter_mut().zip(a) {
                *slot = number("origin", v)?;
            }
            o
        }
        Some(other) => return Err(field(name, "origin", format!("expected [x, y, yaw], got {}", describe(other)))),
    };
    let negate = match get("negate") {
        None => false,
        Some(Yaml::Integer(0)) | Some(Yaml::Boolean(false)) => false,
        Some(Yaml::Integer(1)) | Some(Yaml::Boolean(true)) => true,
        Some(other) => return Err(field(name, "negate", format!("expected 0 or 1, got {}", describe(other)))),
    };
    let thresh = |key: &'static str, default: f64| -> Result<f64, ImportError> {
        let v = match get(key) {
            None => default,
            Some(v) => number(key, v)?,
        };
        if (0.0..=1.0).contains(&v) {
            Ok(v)
        } else {
            Err(field(name, key, format!("must be in 0..=1, got {v}")))
        }
    };
    let occupied_thresh = thresh("occupied_thresh", 0.65)?;
    let free_thresh = thresh("free_thresh", 0.196)?;
    if free_thresh > occupied_thresh {
        return Err(field(name, "free_thresh", format!("{free_thresh} is above occupied_thresh {occupied_thresh}")));
    }
    let mode = match get("mode") {
        None => RosMode::Trinary,
        Some(Yaml::String(s)) => match s.as_str() {
            "trinary" => RosMode::Trinary,
            "scale" => RosMode::Scale,
            "raw" => RosMode::Raw,
            other => return Err(field(name, "mode", format!("expected trinary, scale or raw, got \"{other}\""))),
        },
        Some(other) => return Err(field(name, "mode", format!("expected trinary, scale or raw, got {}", describe(other)))),
    };
    Ok(RosYaml { image, resolution, origin, negate, occupied_thresh, free_thresh, mode })
}

/// A short description of a YAML value for messages.
fn describe(v: &Yaml) -> String {
    match v {
        Yaml::Real(s) => s.clone(),
        Yaml::Integer(i) => i.to_string(),
        Yaml::String(s) => format!("\"{}\"", s.chars().take(40).collect::<String>()),
        Yaml::Boolean(b) => b.to_string(),
        Yaml::Array(_) => "a list".to_string(),
        Yaml::Hash(_) => "a map".to_string(),
        Yaml::Alias(_) => "an alias".to_string(),
        Yaml::Null => "nothing".to_string(),
        Yaml::BadValue => "a bad value".to_string(),
    }
}

/// What one pixel value means in a ROS map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cell {
    Free,
    Occupied,
    Unknown,
}

/// The class of each of the 256 values under the YAML's rule.
fn ros_classes(y: &RosYaml) -> [Cell; 256] {
    let mut classes = [Cell::Unknown; 256];
    for (v, class) in classes.iter_mut().enumerate() {
        let v = if y.negate { 255 - v } else { v } as f64;
        let p = match y.mode {
            RosMode::Trinary | RosMode::Scale => (255.0 - v) / 255.0,
            RosMode::Raw if v <= 100.0 => v / 100.0,
            RosMode::Raw => continue,
        };
        *class = if p > y.occupied_thresh {
            Cell::Occupied
        } else if p < y.free_thresh {
            Cell::Free
        } else {
            Cell::Unknown
        };
    }
    classes
}

/// A map with how it was read.
#[derive(Clone, Debug, PartialEq)]
pub struct Imported {
    pub occupancy: Occupancy,
    /// The format it was read as (never `Auto`).
    pub format: Format,
    /// ROS maps: pixels between the thresholds (counted as `ImportOptions::unknown` says).
    pub unknown: usize,
    /// ROS maps: the YAML's origin.
    pub origin: Option<[f64; 3]>,
    /// ROS maps: the name of the image file read (as given).
    pub image: Option<String>,
}

/// The occupancy of a ROS map from its YAML fields and the bytes of its image (`image_name` is
/// used in messages only).
pub fn ros_occupancy(yaml: &RosYaml, image_name: &str, image_bytes: &[u8], unknown: Unknown) -> Result<Imported, ImportError> {
    let g = decode(image_name, image_bytes, Mix::Mean)?;
    let classes = ros_classes(yaml);
    let mut n_unknown = 0;
    let obstacle = g
        .level
        .iter()
        .map(|&v| match classes[v as usize] {
            Cell::Occupied => true,
            Cell::Free => false,
            Cell::Unknown => {
                n_unknown += 1;
                unknown == Unknown::Obstacle
            }
        })
        .collect();
    let occupancy = Occupancy { width: g.width, height: g.height, obstacle, cell_m: Some(yaml.resolution as f32) };
    Ok(Imported { occupancy, format: Format::Ros, unknown: n_unknown, origin: Some(yaml.origin), image: None })
}

// ---------------------------------------------------------------------------------------------
// Formats and files

/// How to read a file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportOptions {
    pub format: Format,
    /// ROS maps: what unknown pixels become.
    pub unknown: Unknown,
    /// Plain images: obstacle below this luminance (0..=1).
    pub threshold: f32,
    /// Plain images: dark is free, light is an obstacle.
    pub negate: bool,
}

impl Default for ImportOptions {
    fn default() -> ImportOptions {
        ImportOptions { format: Format::Auto, unknown: Unknown::Obstacle, threshold: 0.5, negate: false }
    }
}

/// The format of a file from its content (image signatures, a `.map` header), then its
/// extension, then a YAML-looking `image:` key.
pub fn detect_format(name: &str, bytes: &[u8]) -> Result<Format, ImportError> {
    let pnm = bytes.len() >= 3 && bytes[0] == b'P' && (b'1'..=b'7').contains(&bytes[1]) && bytes[2].is_ascii_whitespace();
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") || bytes.starts_with(&[0xFF, 0xD8, 0xFF]) || pnm {
        return Ok(Format::Image);
    }
    if bytes.starts_with(b"type ") {
        return Ok(Format::MovingAi);
    }
    let ext = Path::new(name).extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("yaml" | "yml") => return Ok(Format::Ros),
        Some("map") => return Ok(Format::MovingAi),
        _ if format_of_extension(name).is_some() => return Ok(Format::Image),
        _ => {}
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    if head.lines().any(|l| l.trim_start().starts_with("image:")) {
        return Ok(Format::Ros);
    }
    Err(ImportError::File {
        file: name.to_string(),
        message: "cannot tell the format (not a PNG/JPEG/PGM image, a Moving AI .map or a ROS map YAML); give --format".to_string(),
    })
}

/// Read a whole file of at most `cap` bytes.
fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>, ImportError> {
    let file = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| ImportError::Io { file: file.clone(), message: e.to_string() })?;
    let mut bytes = Vec::new();
    f.take(cap + 1).read_to_end(&mut bytes).map_err(|e| ImportError::Io { file: file.clone(), message: e.to_string() })?;
    if bytes.len() as u64 > cap {
        return Err(ImportError::File { file, message: format!("larger than {} MiB, too large to import", cap >> 20) });
    }
    Ok(bytes)
}

/// Read a map file: the bytes of the file (and, for a ROS YAML, of the image it names,
/// relative to the YAML's folder) through [`read_map`], the path of the page's dropped files.
pub fn load_path(path: &Path, opts: &ImportOptions) -> Result<Imported, ImportError> {
    let name = path.display().to_string();
    let format = match opts.format {
        Format::Auto => {
            // Sniff the first bytes only; a YAML is read in full below with its own cap.
            let mut head = Vec::new();
            std::fs::File::open(path)
                .and_then(|f| f.take(4096).read_to_end(&mut head))
                .map_err(|e| ImportError::Io { file: name.clone(), message: e.to_string() })?;
            detect_format(&name, &head)?
        }
        f => f,
    };
    let opts = ImportOptions { format, ..*opts };
    if format != Format::Ros {
        return read_map(&[(name, read_capped(path, MAX_FILE_BYTES)?)], &opts);
    }
    let yaml_bytes = read_capped(path, MAX_YAML_BYTES)?;
    let yaml = parse_ros_yaml(&name, &yaml_bytes)?;
    let image_path = path.parent().unwrap_or(Path::new("")).join(&yaml.image);
    if !image_path.is_file() {
        let what = if image_path.exists() { "which is not a file" } else { "which does not exist" };
        return Err(field(&name, "image", format!("points to \"{}\", {what}", yaml.image)));
    }
    let image_bytes = read_capped(&image_path, MAX_FILE_BYTES)?;
    read_map(&[(name, yaml_bytes), (image_path.display().to_string(), image_bytes)], &opts)
}

/// The last part of a file name or path (`maps/a.pgm` and `C:\maps\a.pgm` are both `a.pgm`).
pub fn base_name(name: &str) -> &str {
    name.rsplit(['/', '\\']).next().unwrap_or(name)
}

/// The file of a set that holds the map: a ROS YAML if one is among them (its image is looked
/// up among the others), else the only file.
fn main_file<N: AsRef<str>, B: AsRef<[u8]>>(files: &[(N, B)], format: Format) -> Result<(usize, Format), ImportError> {
    let names = || files.iter().map(|(n, _)| format!("\"{}\"", n.as_ref())).collect::<Vec<_>>().join(", ");
    match files {
        [] => return Err(option("files", "no file given (a map file, or a ROS YAML with its image)")),
        [(n, b)] => {
            let f = if format == Format::Auto { detect_format(n.as_ref(), b.as_ref())? } else { format };
            return Ok((0, f));
        }
        _ => {}
    }
    if matches!(format, Format::Auto | Format::Ros) {
        let is_yaml = |(n, b): &(N, B)| detect_format(n.as_ref(), b.as_ref()).is_ok_and(|f| f == Format::Ros);
        if let Some(i) = files.iter().position(is_yaml) {
            return Ok((i, Format::Ros));
        }
    }
    Err(option(
        "files",
        format!("{} files given ({}) and none is a ROS map YAML; give one map file, or a ROS YAML with its image", files.len(), names()),
    ))
}

/// Read a map from the bytes of its files, `(name, bytes)`: one map file, or a ROS YAML and
/// the image its `image:` names, looked up among the files by base name (the page's dropped
/// files; [`load_path`] reads the files from disk and comes here too). Files beyond those are
/// ignored ([`import_files`] warns about them).
pub fn read_map<N: AsRef<str>, B: AsRef<[u8]>>(files: &[(N, B)], opts: &ImportOptions) -> Result<Imported, ImportError> {
    let (main, format) = main_file(files, opts.format)?;
    let (name, bytes) = (files[main].0.as_ref(), files[main].1.as_ref());
    let plain = |occupancy| Imported { occupancy, format, unknown: 0, origin: None, image: None };
    match format {
        Format::Ros => {
            let yaml = parse_ros_yaml(name, bytes)?;
            let wanted = base_name(&yaml.image);
            let Some((image_name, image_bytes)) =
                files.iter().enumerate().find(|(i, (n, _))| *i != main && base_name(n.as_ref()) == wanted).map(|(_, f)| f)
            else {
                let others: Vec<&str> = files.iter().enumerate().filter(|(i, _)| *i != main).map(|(_, (n, _))| n.as_ref()).collect();
                let given = if others.is_empty() { "no other file".to_string() } else { format!("only {}", others.join(", ")) };
                return Err(field(
                    name,
                    "image",
                    format!("points to \"{}\", which is not among the files given ({given}); give the image with the YAML", yaml.image),
                ));
            };
            let mut imported = ros_occupancy(&yaml, image_name.as_ref(), image_bytes.as_ref(), opts.unknown)?;
            imported.image = Some(image_name.as_ref().to_string());
            Ok(imported)
        }
        Format::MovingAi => Ok(plain(parse_movingai(name, bytes)?)),
        Format::Image | Format::Auto => Ok(plain(parse_image(name, bytes, opts.threshold, opts.negate)?)),
    }
}

// ---------------------------------------------------------------------------------------------
// Crop and resample

/// The part of `occ` at (x, y) of w x h cells.
pub fn crop(occ: &Occupancy, x: usize, y: usize, w: usize, h: usize) -> Result<Occupancy, ImportError> {
    if w == 0 || h == 0 {
        return Err(option("--crop", format!("the crop is {w} x {h}, it must not be empty")));
    }
    if x.checked_add(w).is_none_or(|r| r > occ.width) || y.checked_add(h).is_none_or(|b| b > occ.height) {
        return Err(option("--crop", format!("{x},{y},{w},{h} reaches past the map, which is {} x {}", occ.width, occ.height)));
    }
    if !occ.is_consistent() {
        return Err(option("--crop", "the map's mask does not match its size".to_string()));
    }
    let obstacle = (y..y + h).flat_map(|r| occ.obstacle[r * occ.width + x..r * occ.width + x + w].iter().copied()).collect();
    Ok(Occupancy { width: w, height: h, obstacle, cell_m: occ.cell_m })
}

/// The size a resampled map should have.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Exactly W x H cells (`--size WxH`).
    Cells(usize, usize),
    /// The longer side N cells, the aspect ratio kept (`--size N`).
    Longest(usize),
    /// Cells of this many metres (`--cell-m`); needs the source's cell size.
    CellM(f32),
}

/// The output size for a target; each side must be in [`OUT_SIDES`].
pub fn target_size(occ: &Occupancy, target: Target) -> Result<(usize, usize), ImportError> {
    let (w, h) = (occ.width.max(1) as f64, occ.height.max(1) as f64);
    let (opt, size) = match target {
        Target::Cells(a, b) => ("--size", (a, b)),
        Target::Longest(n) => {
            let short = |s: f64, l: f64| ((s * n as f64 / l).round() as usize).max(1);
            ("--size", if w >= h { (n, short(h, w)) } else { (short(w, h), n) })
        }
        Target::CellM(c) => {
            let Some(src) = occ.cell_m else {
                return Err(option("--cell-m", "the map has no cell size in metres (only ROS maps have one); use --size"));
            };
            if !(c.is_finite() && c > 0.0) {
                return Err(option("--cell-m", format!("must be a positive number of metres, got {c}")));
            }
            let f = src as f64 / c as f64;
            let side = |s: f64| ((s * f).round().min(1e9) as usize).max(1);
            ("--cell-m", (side(w), side(h)))
        }
    };
    if !OUT_SIDES.contains(&size.0) || !OUT_SIDES.contains(&size.1) {
        return Err(option(
            opt,
            format!("the map would be {} x {} cells; each side must be in {}..={}", size.0, size.1, OUT_SIDES.start(), OUT_SIDES.end()),
        ));
    }
    Ok(size)
}

/// Source pixels [lo, hi) under output cell `i` of `n` along a side of `len` pixels: every
/// pixel the cell overlaps.
#[inline]
fn span(i: usize, n: usize, len: usize) -> (usize, usize) {
    (i * len / n, ((i + 1) * len).div_ceil(n).min(len))
}

/// The output cell whose area holds the centre of source pixel `x` (of `len`, `n` cells).
#[inline]
fn home(x: usize, len: usize, n: usize) -> usize {
    ((2 * x + 1) * n / (2 * len)).min(n - 1)
}

/// Resample `occ` to `out_w` x `out_h` cells with the pooling rule. A cell's sources are the
/// pixels its area overlaps; [`Pool::Any`] therefore never loses an obstacle, and the same size
/// is the identity under every rule. The cell size in metres scales with the mean of the two
/// scale factors.
pub fn resample(occ: &Occupancy, out_w: usize, out_h: usize, pool: Pool) -> Occupancy {
    let cell_m = occ.cell_m.map(|c| c * ((occ.width as f32 / out_w.max(1) as f32) + (occ.height as f32 / out_h.max(1) as f32)) / 2.0);
    if !occ.is_consistent() || out_w == 0 || out_h == 0 {
        return Occupancy { width: out_w, height: out_h, obstacle: vec![false; out_w * out_h], cell_m };
    }
    let (w, h) = (occ.width, occ.height);
    let mut obstacle = Vec::with_capacity(out_w * out_h);
    for j in 0..out_h {
        let (y0, y1) = span(j, out_h, h);
        for i in 0..out_w {
            let (x0, x1) = span(i, out_w, w);
            let rows = || (y0..y1).map(|y| &occ.obstacle[y * w + x0..y * w + x1]);
            obstacle.push(match pool {
                Pool::Any => rows().any(|r| r.contains(&true)),
                Pool::Majority => {
                    let hits: usize = rows().map(|r| r.iter().filter(|&&b| b).count()).sum();
                    2 * hits >= (x1 - x0) * (y1 - y0)
                }
                Pool::Nearest => occ.obstacle[((2 * j + 1) * h / (2 * out_h)) * w + (2 * i + 1) * w / (2 * out_w)],
            });
        }
    }
    Occupancy { width: out_w, height: out_h, obstacle, cell_m }
}

/// How a resampling changed the map: the source's free pixels whose centre lies in an obstacle
/// cell of `out` (closed), and its obstacle pixels whose centre lies in a free cell (opened;
/// `out` covers the same area as `src`). [`Pool::Any`] opens nothing; majority and nearest
/// pooling erase walls thinner than a cell, which can join what the source keeps apart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resampled {
    /// Free pixels of the source.
    pub source_free: usize,
    /// Of those, the ones now under obstacle cells.
    pub closed: usize,
    /// closed / source_free (0 when the source has no free pixel).
    pub fraction: f64,
    /// Obstacle pixels of the source.
    pub source_obstacles: usize,
    /// Of those, the ones now under free cells.
    pub opened: usize,
    /// opened / source_obstacles (0 when the source has no obstacle pixel).
    pub opened_fraction: f64,
}

/// What resampling `src` to `out` closed and opened ([`Resampled`]).
pub fn compare_resampled(src: &Occupancy, out: &Occupancy) -> Resampled {
    let (mut source_free, mut closed, mut source_obstacles, mut opened) = (0, 0, 0, 0);
    if src.is_consistent() && out.is_consistent() {
        let cols: Vec<usize> = (0..src.width).map(|x| home(x, src.width, out.width)).collect();
        for y in 0..src.height {
            let row = home(y, src.height, out.height) * out.width;
            for (x, &col) in cols.iter().enumerate() {
                let now = out.obstacle[row + col] as usize;
                if src.obstacle[y * src.width + x] {
                    source_obstacles += 1;
                    opened += 1 - now;
                } else {
                    source_free += 1;
                    closed += now;
                }
            }
        }
    }
    let share = |part: usize, whole: usize| if whole == 0 { 0.0 } else { part as f64 / whole as f64 };
    Resampled {
        source_free,
        closed,
        fraction: share(closed, source_free),
        source_obstacles,
        opened,
        opened_fraction: share(opened, source_obstacles),
    }
}

/// Above this share of the source's obstacle pixels erased by the resampling, the import warns
/// that walls may have vanished. Measured on the sample maps: majority pooling by 4 erases all
/// of a maze's 1 px walls and 99% of 16room_000's; majority and nearest pooling of the game maps
/// and the warehouse at 128 and 256 erase at most 2% (their walls are thick, only corners go).
pub const OPENED_WARNING: f64 = 0.05;

// ---------------------------------------------------------------------------------------------
// Scenarios

/// Most start points an imported scenario gets (the particles are dealt to them in turn).
pub const IMPORT_STARTS: usize = 64;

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

/// Everything an import does, from the file to the scenario: how to read the file, what part
/// of it to keep and at what size, the robot and the planning problem. `Default` is what
/// `heatplan import FILE --out OUT.json` does without options.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioOptions {
    /// The scenario's name (default: the file's base name without its extension, or
    /// `imported` for a grid that has no file).
    pub name: Option<String>,
    /// The file's kind (default: told by the content).
    pub format: Format,
    /// ROS maps: what unknown pixels become (default obstacle; ignored with a warning for
    /// other maps, which have no unknown pixels).
    pub unknown: Option<Unknown>,
    /// Plain images: obstacle below this luminance (default 0.5; refused for ROS maps and
    /// `.map` files, whose files say what is blocked).
    pub threshold: Option<f32>,
    /// Plain images: dark is free (refused for ROS maps and `.map` files).
    pub negate: Option<bool>,
    /// The part of the source kept, `[x, y, w, h]` in source pixels (default: all).
    pub crop: Option<[usize; 4]>,
    /// The output size (default [`default_target`]).
    pub size: Option<Target>,
    /// How an output cell is decided from the source pixels under it.
    pub pool: Pool,
    /// Robot radius, cells (default 1, the paper's).
    pub radius: usize,
    /// Goals in output cells (px of the output map); none: one is chosen ([`to_scenario`]).
    pub goals: Vec<[f32; 2]>,
    /// Particles of the scenario (default 100).
    pub particles: usize,
    /// The scenario's seed, which also picks the automatic goal and the starts (default 0).
    pub seed: u64,
}

impl Default for ScenarioOptions {
    fn default() -> ScenarioOptions {
        ScenarioOptions {
            name: None,
            format: Format::Auto,
            unknown: None,
            threshold: None,
            negate: None,
            crop: None,
            size: None,
            pool: Pool::Any,
            radius: crate::params::DILATION,
            goals: Vec::new(),
            particles: crate::scenario::DEFAULT_PARTICLES,
            seed: 0,
        }
    }
}

impl ScenarioOptions {
    /// The reading part of the options.
    pub fn import_options(&self) -> ImportOptions {
        let d = ImportOptions::default();
        ImportOptions {
            format: self.format,
            unknown: self.unknown.unwrap_or(d.unknown),
            threshold: self.threshold.unwrap_or(d.threshold),
            negate: self.negate.unwrap_or(d.negate),
        }
    }

    /// Refuse the options that do not apply to a file of `format`; warnings for those that are
    /// merely ignored.
    fn check_for(&self, file: &str, format: Format) -> Result<Vec<String>, ImportError> {
        let kind = match format {
            Format::Ros => Some("a ROS map, whose YAML sets occupied_thresh, free_thresh and negate"),
            Format::MovingAi => Some("a Moving AI .map, whose characters say what is blocked"),
            Format::Image | Format::Auto => None,
        };
        if let Some(kind) = kind {
            for (flag, given) in [("--threshold", self.threshold.is_some()), ("--negate", self.negate.is_some())] {
                if given {
                    return Err(option(flag, format!("applies to plain images only; {file} is {kind}")));
                }
            }
        }
        let mut notes = Vec::new();
        if format != Format::Ros && self.unknown.is_some() {
            notes.push(format!("--unknown: ignored, {file} is not a ROS map (only ROS maps have unknown pixels)"));
        }
        Ok(notes)
    }
}

/// The output size when none is asked for: the source's own if each side is in
/// [`OUT_SIDES`], else the longer side 256 cells for a larger map (the size whose exact field
/// a page computes in seconds) or 64 cells for a smaller one, the aspect ratio kept.
pub fn default_target(occ: &Occupancy) -> Target {
    if OUT_SIDES.contains(&occ.width) && OUT_SIDES.contains(&occ.height) {
        Target::Cells(occ.width, occ.height)
    } else if occ.width.max(occ.height) > *OUT_SIDES.end() {
        Target::Longest(256)
    } else {
        Target::Longest(64)
    }
}

/// One goal of an imported scenario.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct GoalReport {
    /// Position in output cells (px of the output map).
    pub at: [f32; 2],
    /// Chosen by the import (no goal was given).
    pub automatic: bool,
    /// Its free-space component under the radius (None: in an obstacle or an insulator).
    pub component: Option<u32>,
    /// Can the particles reach it: is it in the starts' component?
    pub reachable: bool,
}

/// What an import did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Report {
    /// The scenario's name.
    pub name: String,
    /// The map file (a ROS map's YAML), as given.
    pub file: Option<String>,
    /// The format it was read as: ros, movingai or image.
    pub format: Option<&'static str>,
    /// ROS maps: the image file read.
    pub image: Option<String>,
    /// The source's size, W x H px (before the crop).
    pub source_size: [usize; 2],
    /// The part kept, [x, y, w, h] px.
    pub crop: Option<[usize; 4]>,
    /// The scenario's map, W x H cells.
    pub output_size: [usize; 2],
    /// The pooling rule of the resampling.
    pub pool: &'static str,
    /// Metres per source pixel, when the file says (ROS maps).
    pub source_cell_m: Option<f32>,
    /// Metres per output cell, when known.
    pub cell_m: Option<f32>,
    /// Share of the output cells that are obstacles.
    pub obstacle_fraction: f64,
    /// Share of the source's free pixels that the resampling turned into obstacle cells.
    pub free_closed: f64,
    /// Share of the source's obstacle pixels that the resampling turned into free cells.
    pub obstacles_opened: f64,
    /// ROS maps: pixels between the thresholds (unknown space).
    pub unknown_pixels: Option<usize>,
    /// Robot radius, cells.
    pub radius: usize,
    /// Free-space components under the radius (4-connected cells outside the insulators).
    pub components: u32,
    /// Cells of the largest component.
    pub largest_component: usize,
    /// The component the starts (and the automatic goal) are in, and its cells.
    pub start_component: u32,
    pub start_component_cells: usize,
    pub goals: Vec<GoalReport>,
    /// Number of start points.
    pub starts: usize,
    /// The least distance, px, from the automatic goal or a start to an obstacle cell the robot
    /// may not enter (capped at 3, the clearance asked for).
    pub clearance: f32,
    pub particles: usize,
    /// The seed as a decimal string (exact beyond 2^53 in JavaScript).
    pub seed: String,
    /// What the user should know: unreachable goals, narrow passages, ignored options.
    pub warnings: Vec<String>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [sw, sh] = self.source_size;
        let [w, h] = self.output_size;
        if let Some(file) = &self.file {
            let image = self.image.as_ref().map_or(String::new(), |i| format!(", image {i}"));
            writeln!(f, "file          {file} ({}{image})", self.format.unwrap_or("grid"))?;
        }
        let metres = |c: Option<f32>| c.map_or(String::new(), |c| format!(", {c:.3} m per cell"));
        writeln!(f, "source        {sw} x {sh} px{}", metres(self.source_cell_m))?;
        if let Some([x, y, cw, ch]) = self.crop {
            writeln!(f, "crop          {cw} x {ch} px at ({x}, {y})")?;
        }
        writeln!(f, "output        {w} x {h} cells, pool {}{}", self.pool, metres(self.cell_m))?;
        writeln!(f, "obstacles     {:.1}% of the cells", 100.0 * self.obstacle_fraction)?;
        writeln!(f, "closed        {:.2}% of the free space by resampling", 100.0 * self.free_closed)?;
        writeln!(f, "opened        {:.2}% of the obstacles by resampling", 100.0 * self.obstacles_opened)?;
        if let Some(u) = self.unknown_pixels {
            writeln!(f, "unknown       {u} px")?;
        }
        writeln!(
            f,
            "components    {} under radius {}; the largest {} cells, the starts' {} cells",
            self.components, self.radius, self.largest_component, self.start_component_cells
        )?;
        for (i, g) in self.goals.iter().enumerate() {
            let how = if g.automatic { "automatic" } else { "given" };
            let reach = if g.reachable { "reachable" } else { "NOT reachable from the starts" };
            writeln!(f, "goal {:<8} ({:.1}, {:.1}), {how}, {reach}", i + 1, g.at[0], g.at[1])?;
        }
        writeln!(f, "starts        {} points, clearance {:.1} px", self.starts, self.clearance)?;
        writeln!(f, "particles     {}  seed {}", self.particles, self.seed)?;
        for w in &self.warnings {
            writeln!(f, "warning       {w}")?;
        }
        Ok(())
    }
}

/// Build a version-2 scenario from an imported grid: crop, resample to the output size with
/// the pooling rule, the robot radius, goals, starts.
///
/// - The starts are in the free-space component (under the radius) with the most cells among
///   those that have a point at least [`crate::params::CLEARANCE_PX`] (3) px from every
///   obstacle cell the robot may not enter: up to [`IMPORT_STARTS`] cell centres with that
///   clearance, drawn without replacement with the seed. If no component has such a point (a
///   map of corridors narrower than 6 px), the largest component's points of greatest
///   clearance are used instead, with a warning.
/// - No goal given: one goal is chosen in that component, at a cell centre with the same
///   clearance near its geodesic centre (where the longest shortest route to the goal is
///   shortest, so that no start is needlessly far away). The centre is estimated with two
///   sweeps of [`crate::geodesic::shortest_paths`]: b the cell farthest from some
///   cell, c the cell farthest from b; the eccentricity of x is taken as max(d(x, b), d(x, c)),
///   and the goal is drawn with the seed among the clear cells whose eccentricity is within
///   1 px + 5% of d(b, c) of the least one. So every particle can reach it.
/// - Goals given (output cells): used as they are; the report says which ones the starts can
///   reach (a goal sealed off from the largest free component is not reachable).
pub fn to_scenario(occ: &Occupancy, opts: &ScenarioOptions) -> Result<(Scenario, Report), ImportError> {
    use crate::map::{Grid, Map};
    use crate::params::{SamplerParams, CLEARANCE_PX, MAX_GOALS, MAX_PARTICLES, MAX_RADIUS};
    use crate::sampler::within_bound;
    use crate::scenario::{mask_png, MaskSpec, SizeSpec, StartsSpec, MAX_SCENARIO_BYTES, VERSION};
    use rand::{Rng, SeedableRng};

    if opts.radius > MAX_RADIUS {
        return Err(option("--radius", format!("must be at most {MAX_RADIUS} cells, got {}", opts.radius)));
    }
    if !(1..=MAX_PARTICLES).contains(&opts.particles) {
        return Err(option("--particles", format!("must be in 1..={MAX_PARTICLES}, got {}", opts.particles)));
    }
    if opts.goals.len() > MAX_GOALS {
        return Err(option("--goal", format!("at most {MAX_GOALS} goals, got {}", opts.goals.len())));
    }
    if !occ.is_consistent() {
        return Err(ImportError::Map {
            message: format!(
                "the mask has {} cells; a {} x {} map has {}",
                occ.obstacle.len(),
                occ.width,
                occ.height,
                occ.width * occ.height
            ),
        });
    }
    let cropped;
    let src = match opts.crop {
        Some([x, y, w, h]) => {
            cropped = crop(occ, x, y, w, h)?;
            &cropped
        }
        None => occ,
    };
    let (w, h) = target_size(src, opts.size.unwrap_or_else(|| default_target(src)))?;
    let out = resample(src, w, h, opts.pool);
    let change = compare_resampled(src, &out);
    let grid = Grid::new(w, h).map_err(|m| option("--size", m))?;
    for g in &opts.goals {
        if !(g[0].is_finite() && g[1].is_finite()) || grid.cell_of(*g).is_none() {
            return Err(option(
                "--goal",
                format!("{},{} is outside the map, which is {grid} cells (goals are in output cells)", g[0], g[1]),
            ));
        }
    }
    let map = Map::with_grid(grid, out.obstacle.clone(), opts.radius).map_err(|m| option("--radius", m))?;
    let at = format!("at {grid} cells with radius {}", opts.radius);
    let hint = "import at a larger --size or with a smaller --radius";
    let n = map.n_components() as usize;
    if n == 0 {
        return Err(ImportError::Map {
            message: format!("{at} the map has no free cell (the obstacles dilated by the radius and the 2-cell frame cover it); {hint}"),
        });
    }
    let comp = map.components();
    let mut sizes = vec![0usize; n + 1];
    for &c in comp {
        sizes[c as usize] += 1;
    }
    let bound = SamplerParams::default().bound;
    // Clearance of each cell centre of free space inside the sampler's bound (-1 elsewhere).
    let clearance: Vec<f32> = (0..grid.cells())
        .map(|c| {
            let p = grid.centre(c);
            if comp[c] == 0 || !within_bound(grid, p, bound) {
                -1.0
            } else {
                map.obstacle_distance(p, CLEARANCE_PX)
            }
        })
        .collect();
    let mut clear = vec![0usize; n + 1];
    for c in 0..grid.cells() {
        if clearance[c] >= CLEARANCE_PX {
            clear[comp[c] as usize] += 1;
        }
    }
    let largest = (1..=n).max_by_key(|&k| (sizes[k], std::cmp::Reverse(k))).unwrap_or(1);
    let best = (1..=n).max_by_key(|&k| (clear[k] > 0, sizes[k], std::cmp::Reverse(k))).unwrap_or(1);
    let mut warnings = Vec::new();
    let need = if clear[best] > 0 {
        CLEARANCE_PX
    } else {
        (0..grid.cells()).filter(|&c| comp[c] as usize == best).map(|c| clearance[c]).fold(-1.0f32, f32::max)
    };
    let candidates: Vec<usize> = (0..grid.cells()).filter(|&c| comp[c] as usize == best && clearance[c] >= need && need > 0.0).collect();
    if candidates.is_empty() {
        return Err(ImportError::Map {
            message: format!("{at} the largest free component has no cell inside the sampler's bound; {hint}"),
        });
    }
    if need < CLEARANCE_PX {
        warnings.push(format!(
            "{at} no free point is {CLEARANCE_PX} px from the obstacles (every passage is narrower than {} px); the starts{} keep {need:.1} px; {hint}; mazes this narrow plan better with the exact-neumann field and the drift clipped per axis",
            2.0 * CLEARANCE_PX,
            if opts.goals.is_empty() { " and the goal" } else { "" }
        ));
    }
    if best != largest {
        warnings.push(format!(
            "the largest free component ({} cells) has no point {CLEARANCE_PX} px from the obstacles; the starts are in one of {} cells",
            sizes[largest], sizes[best]
        ));
    }
    let mut rng = rand::rngs::StdRng::seed_from_u64(crate::seed::mix_seed(opts.seed, 0x1_3907));
    let automatic = opts.goals.is_empty();
    let goals = if automatic { vec![grid.centre(central_cell(&map, best as u32, &candidates, &mut rng))] } else { opts.goals.clone() };
    let mut picks = candidates.clone();
    let k = picks.len().min(IMPORT_STARTS);
    for i in 0..k {
        let j = rng.random_range(i..picks.len());
        picks.swap(i, j);
    }
    picks.truncate(k);
    picks.sort_unstable();
    let starts: Vec<[f32; 2]> = picks.iter().map(|&c| grid.centre(c)).collect();
    let goal_reports: Vec<GoalReport> = goals
        .iter()
        .map(|&g| {
            let component = map.goal_component(g);
            GoalReport { at: g, automatic, component, reachable: component == Some(best as u32) }
        })
        .collect();
    let name = opts.name.clone().unwrap_or_else(|| "imported".to_string());
    let scenario = Scenario {
        version: Some(VERSION),
        name: name.clone(),
        size: SizeSpec::Dims([w, h]),
        radius: Some(opts.radius),
        obstacles: Vec::new(),
        mask: Some(MaskSpec::Png(mask_png(grid, map.obstacles()))),
        goals,
        starts: Some(StartsSpec::Points(starts)),
        particles: Some(opts.particles),
        seed: Some(opts.seed),
    };
    let (scene, _) =
        scenario.to_scene().map_err(|e| ImportError::Map { message: format!("{at} the scenario built does not validate: {e}") })?;
    // The scenario's warnings about its goals, and one line with counts for the starts that
    // reach no goal or are close to walls (in place of the scenario's lines per start point).
    warnings.extend(crate::scenario::goal_warnings(&scene));
    if let Some(w) = long_route_warning(&scene) {
        warnings.push(w);
    }
    let problems = crate::scenario::start_point_problems(&scene);
    let (near_walls, stranded) = (problems.near_walls.len(), problems.stranded.len());
    if near_walls > 0 {
        warnings.push(format!("starts: {near_walls} of the {k} starts are closer than {CLEARANCE_PX} px to an obstacle"));
    }
    if stranded > 0 {
        warnings.push(format!(
            "starts: {stranded} of the {k} starts (in the component of {} cells) cannot reach any goal: their particles will be stranded",
            sizes[best]
        ));
    }
    let free = map.free_cells();
    if 4 * sizes[best] < free {
        warnings.push(format!(
            "the free space falls apart: the starts' component has {} of the {free} free cells ({:.1}%), in {n} components; \
             the resampling ({:.1}% of the free space closed) or the radius closed the passages between them; \
             import at a larger --size, with a smaller --radius or with --pool nearest (which can erase thin walls: the report's opened line says how many)",
            sizes[best],
            100.0 * sizes[best] as f64 / free as f64,
            100.0 * change.fraction
        ));
    }
    if change.opened_fraction > OPENED_WARNING {
        warnings.push(format!(
            "the resampling (pool {}) erased {:.1}% of the source's obstacle pixels: walls thinner than a cell vanish and can \
             open passages the map does not have; --pool any keeps every wall",
            opts.pool.name(),
            100.0 * change.opened_fraction
        ));
    }
    let bytes = scenario.to_json().len();
    if bytes > MAX_SCENARIO_BYTES {
        return Err(ImportError::Map {
            message: format!(
                "{at} the scenario would have {bytes} bytes, more than a scenario file may ({MAX_SCENARIO_BYTES}); use a smaller --size"
            ),
        });
    }
    let chosen_clearance = picks
        .iter()
        .copied()
        .chain(automatic.then(|| grid.cell_of(scenario.goals[0]).map(|(x, y)| grid.idx(x, y))).flatten())
        .map(|c| clearance[c])
        .fold(CLEARANCE_PX, f32::min);
    let report = Report {
        name,
        file: None,
        format: None,
        image: None,
        source_size: [occ.width, occ.height],
        crop: opts.crop,
        output_size: [w, h],
        pool: opts.pool.name(),
        source_cell_m: occ.cell_m,
        cell_m: out.cell_m,
        obstacle_fraction: out.obstacle_fraction(),
        free_closed: change.fraction,
        obstacles_opened: change.opened_fraction,
        unknown_pixels: None,
        radius: opts.radius,
        components: n as u32,
        largest_component: sizes[largest],
        start_component: best as u32,
        start_component_cells: sizes[best],
        goals: goal_reports,
        starts: k,
        clearance: chosen_clearance,
        particles: opts.particles,
        seed: opts.seed.to_string(),
        warnings,
    };
    Ok((scenario, report))
}

/// Routes longer than this many times what one level's iterations carry at the robust recipe's
/// drift clip get a warning ([`long_route_warning`]).
pub const LONG_ROUTE_LEVELS: f32 = 2.0;

/// A warning when the longest route from a start point to its nearest goal (geodesic, px) is
/// more than [`LONG_ROUTE_LEVELS`] times the distance that one level's iterations can carry a
/// particle at the robust recipe's 1 px drift clip (`docs/method.md` §7, "Iterations": the 4 px
/// maze at 512, 3.5 times, planned 81% with the default iterations and 98-99% with four times
/// as many).
pub fn long_route_warning(scene: &crate::map::Scene) -> Option<String> {
    let crate::map::Starts::Points(points) = &scene.starts else { return None };
    let (map, grid) = (&scene.map, scene.map.grid());
    let d = crate::geodesic::distance(map, &scene.goals);
    let longest =
        points.iter().filter_map(|&p| grid.cell_of(p).map(|(x, y)| d[grid.idx(x, y)])).filter(|v| v.is_finite()).fold(0.0f32, f32::max);
    let paper = crate::params::SamplerParams::default();
    let iters = paper.for_scale(map.scale()).iters_per_level;
    let clip = crate::params::SamplerParams::robust(crate::params::OnCollision::Reject).drift_clip_px.unwrap_or(1.0);
    let carried = iters as f32 * clip;
    let ratio = longest / carried;
    (ratio > LONG_ROUTE_LEVELS).then(|| {
        format!(
            "routes from the starts to the goal are up to {longest:.0} px, {ratio:.1} times the {carried:.0} px that one level's {iters} iterations \
             carry a particle at the {clip} px drift clip; long routes may plan better with more iterations (--iters-per-level {})",
            paper.iters_per_level * ratio.ceil() as usize
        )
    })
}

/// A clear cell near the geodesic centre of component `label` (see [`to_scenario`]).
fn central_cell(map: &crate::map::Map, label: u32, candidates: &[usize], rng: &mut impl rand::Rng) -> usize {
    use crate::geodesic::shortest_paths;
    let (grid, comp) = (map.grid(), map.components());
    let farthest = |d: &[f32]| {
        (0..grid.cells())
            .filter(|&c| comp[c] == label && d[c].is_finite())
            .max_by(|&a, &b| d[a].total_cmp(&d[b]).then(b.cmp(&a)))
            .unwrap_or(candidates[0])
    };
    let d0 = shortest_paths(map, grid.centre(candidates[0]));
    let b = farthest(&d0);
    let db = shortest_paths(map, grid.centre(b));
    let c = farthest(&db);
    let dc = shortest_paths(map, grid.centre(c));
    let ecc = |x: usize| db[x].max(dc[x]);
    let least = candidates.iter().map(|&x| ecc(x)).fold(f32::INFINITY, f32::min);
    let slack = 1.0 + 0.05 * db[c];
    let near: Vec<usize> = candidates.iter().copied().filter(|&x| ecc(x) <= least + slack).collect();
    near[rng.random_range(0..near.len())]
}

/// The base name of a file without its extension (`maps/den101d.map` is `den101d`).
fn stem(file: &str) -> String {
    let base = base_name(file);
    match base.rsplit_once('.') {
        Some((s, _)) if !s.is_empty() => s.to_string(),
        _ => base.to_string(),
    }
}

/// The last steps of an import from a file: the options checked against the format, the
/// scenario, the report's file fields.
fn finish(file: &str, imported: Imported, opts: &ScenarioOptions, mut notes: Vec<String>) -> Result<(Scenario, Report), ImportError> {
    notes.extend(opts.check_for(file, imported.format)?);
    let named = ScenarioOptions { name: Some(opts.name.clone().unwrap_or_else(|| stem(file))), ..opts.clone() };
    let (scenario, mut report) = to_scenario(&imported.occupancy, &named).map_err(|e| match e {
        ImportError::Map { message } => ImportError::File { file: file.to_string(), message },
        e => e,
    })?;
    report.file = Some(file.to_string());
    report.format = Some(imported.format.name());
    report.image = imported.image;
    report.unknown_pixels = (imported.format == Format::Ros).then_some(imported.unknown);
    notes.append(&mut report.warnings);
    report.warnings = notes;
    Ok((scenario, report))
}

/// Import a map from the bytes of its files (the page's dropped files: one map file, or a ROS
/// YAML and its image, looked up by base name; [`read_map`]) and build its scenario
/// ([`to_scenario`]). Files that are not used are named in a warning.
pub fn import_files<N: AsRef<str>, B: AsRef<[u8]>>(files: &[(N, B)], opts: &ScenarioOptions) -> Result<(Scenario, Report), ImportError> {
    let (main, format) = main_file(files, opts.format)?;
    let file = files[main].0.as_ref();
    opts.check_for(file, format)?;
    let imported = read_map(files, &opts.import_options())?;
    let notes = files
        .iter()
        .enumerate()
        .filter(|(i, (n, _))| *i != main && imported.image.as_deref() != Some(n.as_ref()))
        .map(|(_, (n, _))| format!("{}: not used (the map is {file})", n.as_ref()))
        .collect();
    finish(file, imported, opts, notes)
}

/// Import a map file from disk ([`load_path`]) and build its scenario ([`to_scenario`]): what
/// `heatplan import` does.
pub fn import_path(path: &Path, opts: &ScenarioOptions) -> Result<(Scenario, Report), ImportError> {
    let imported = load_path(path, &opts.import_options())?;
    finish(&path.display().to_string(), imported, opts, Vec::new())
}
