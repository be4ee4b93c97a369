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
    Ok(Imported { occupancy, format: Format::Ros, unknown: n_unknown, origin: Some(yaml.origin) })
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

/// Read a map file: the parsers above behind file reading (a ROS YAML's `image` is relative to
/// the YAML's folder).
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
    let plain = |occupancy| Imported { occupancy, format, unknown: 0, origin: None };
    match format {
        Format::Ros => {
            let yaml = parse_ros_yaml(&name, &read_capped(path, MAX_YAML_BYTES)?)?;
            let image_path = path.parent().unwrap_or(Path::new("")).join(&yaml.image);
            if !image_path.is_file() {
                let what = if image_path.exists() { "which is not a file" } else { "which does not exist" };
                return Err(field(&name, "image", format!("points to \"{}\", {what}", yaml.image)));
            }
            let bytes = read_capped(&image_path, MAX_FILE_BYTES)?;
            ros_occupancy(&yaml, &image_path.display().to_string(), &bytes, opts.unknown)
        }
        Format::MovingAi => Ok(plain(parse_movingai(&name, &read_capped(path, MAX_FILE_BYTES)?)?)),
        Format::Image | Format::Auto => Ok(plain(parse_image(&name, &read_capped(path, MAX_FILE_BYTES)?, opts.threshold, opts.negate)?)),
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

/// How much free space a resampling closed: the source's free pixels whose centre lies in an
/// obstacle cell of `out` (`out` covers the same area as `src`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closed {
    /// Free pixels of the source.
    pub source_free: usize,
    /// Of those, the ones now under obstacle cells.
    pub closed: usize,
    /// closed / source_free (0 when the source has no free pixel).
    pub fraction: f64,
}

/// Free space of `src` that is an obstacle in its resampled `out`.
pub fn fraction_closed(src: &Occupancy, out: &Occupancy) -> Closed {
    let (mut source_free, mut closed) = (0, 0);
    if src.is_consistent() && out.is_consistent() {
        let cols: Vec<usize> = (0..src.width).map(|x| home(x, src.width, out.width)).collect();
        for y in 0..src.height {
            let row = home(y, src.height, out.height) * out.width;
            for (x, &col) in cols.iter().enumerate() {
                if !src.obstacle[y * src.width + x] {
                    source_free += 1;
                    closed += out.obstacle[row + col] as usize;
                }
            }
        }
    }
    let fraction = if source_free == 0 { 0.0 } else { closed as f64 / source_free as f64 };
    Closed { source_free, closed, fraction }
}
