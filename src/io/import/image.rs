//! Pictures (PNG, JPEG, PNM): decoded within the size limits and reduced to one level per pixel.

use std::io::Cursor;
use std::path::Path;

use image::{DynamicImage, ImageFormat, ImageReader};

use super::{check_dimensions, option, ImportError, Occupancy, MAX_SIDE};

/// A decoded picture reduced to one 8-bit level per pixel, with its alpha if it had one.
pub(super) struct Gray {
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) level: Vec<u8>,
    pub(super) alpha: Option<Vec<u8>>,
}

/// How colour pixels become one level.
#[derive(Clone, Copy)]
pub(super) enum Mix {
    /// The plain mean of the colour channels (ROS map_server's rule).
    Mean,
    /// sRGB luminance, 0.2126 R + 0.7152 G + 0.0722 B (the `image` crate's rule).
    Luminance,
}

/// The image format named by a file's extension, if any.
pub(super) fn format_of_extension(name: &str) -> Option<ImageFormat> {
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
pub(super) fn decode(name: &str, bytes: &[u8], mix: Mix) -> Result<Gray, ImportError> {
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
