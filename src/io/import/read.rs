//! Which format a file is, and reading a map from files on disk or from their bytes.

use std::io::Read as _;
use std::path::Path;

use super::image::format_of_extension;
use super::{
    field, option, parse_image, parse_movingai, parse_ros_yaml, ros_occupancy, Format, ImportError, Imported, Unknown, MAX_FILE_BYTES,
    MAX_YAML_BYTES,
};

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

/// Read a whole file of at most `cap` bytes (the constant `limit`): at most `cap + 1` bytes are
/// read, so a device that never ends is refused as too large.
fn read_capped(path: &Path, cap: u64, limit: &str) -> Result<Vec<u8>, ImportError> {
    let file = path.display().to_string();
    let bytes = crate::files::read_at_most(path, cap).map_err(|e| ImportError::Io { file: file.clone(), message: e.to_string() })?;
    if bytes.len() as u64 > cap {
        return Err(ImportError::File {
            file,
            message: format!("larger than {cap} bytes, too large to import (the limit is params::{limit})"),
        });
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
        return read_map(&[(name, read_capped(path, MAX_FILE_BYTES, "MAX_MAP_FILE_BYTES")?)], &opts);
    }
    let yaml_bytes = read_capped(path, MAX_YAML_BYTES, "MAX_MAP_YAML_BYTES")?;
    let yaml = parse_ros_yaml(&name, &yaml_bytes)?;
    let image_path = path.parent().unwrap_or(Path::new("")).join(&yaml.image);
    if !image_path.is_file() {
        let what = if image_path.exists() { "which is not a file" } else { "which does not exist" };
        return Err(field(&name, "image", format!("points to \"{}\", {what}", yaml.image)));
    }
    let image_bytes = read_capped(&image_path, MAX_FILE_BYTES, "MAX_MAP_FILE_BYTES")?;
    read_map(&[(name, yaml_bytes), (image_path.display().to_string(), image_bytes)], &opts)
}

/// The last part of a file name or path (`maps/a.pgm` and `C:\maps\a.pgm` are both `a.pgm`).
pub fn base_name(name: &str) -> &str {
    name.rsplit(['/', '\\']).next().unwrap_or(name)
}

/// The file of a set that holds the map: a ROS YAML if one is among them (its image is looked
/// up among the others), else the only file.
pub(super) fn main_file<N: AsRef<str>, B: AsRef<[u8]>>(files: &[(N, B)], format: Format) -> Result<(usize, Format), ImportError> {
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
