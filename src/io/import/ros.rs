//! ROS map_server maps: the YAML's fields and the occupancy of its image.

use yaml_rust2::parser::{Event, Parser};
use yaml_rust2::{Yaml, YamlLoader};

use super::image::{decode, Mix};
use super::{field, Format, ImportError, Occupancy, Unknown, MAX_YAML_BYTES};
use crate::params::{MAX_YAML_DEPTH, MAX_YAML_EVENTS};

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
    check_yaml_events(text).map_err(not_yaml)?;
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

/// Read the YAML's events before its tree is built: an alias (map_server files never use one,
/// and nested aliases expand to a tree exponentially larger than the text), more than
/// [`MAX_YAML_EVENTS`] events or nesting deeper than [`MAX_YAML_DEPTH`] is refused, so the tree
/// built is never larger than the text.
fn check_yaml_events(text: &str) -> Result<(), String> {
    let mut parser = Parser::new_from_str(text);
    let (mut events, mut depth) = (0usize, 0usize);
    loop {
        let (event, at) = match parser.next_token() {
            Ok(e) => e,
            Err(e) => return Err(format!("line {} column {}: {}", e.marker().line(), e.marker().col() + 1, e.info())),
        };
        let place = || format!("line {} column {}", at.line(), at.col() + 1);
        events += 1;
        if events > MAX_YAML_EVENTS {
            return Err(format!("{}: more than {MAX_YAML_EVENTS} values (params::MAX_YAML_EVENTS); a map YAML has a few", place()));
        }
        match event {
            Event::StreamEnd => return Ok(()),
            Event::Alias(_) => {
                return Err(format!("{}: an alias (*name); a map YAML does not use aliases, and they are not read", place()))
            }
            Event::SequenceStart(..) | Event::MappingStart(..) => {
                depth += 1;
                if depth > MAX_YAML_DEPTH {
                    return Err(format!("{}: nested deeper than {MAX_YAML_DEPTH} levels (params::MAX_YAML_DEPTH)", place()));
                }
            }
            Event::SequenceEnd | Event::MappingEnd => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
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
