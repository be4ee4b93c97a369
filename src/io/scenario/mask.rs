//! The mask's encodings (rows of `#`, a base64 PNG) and the rasterisation of shapes.

use crate::method::map::Grid;

use super::{ScenarioError, Shape};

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

/// Decode a `{"png": ...}` mask: base64 (ASCII whitespace, such as line breaks, ignored), a PNG of exactly the map's size; a pixel darker than 128
/// (luminance, alpha ignored) is an obstacle.
pub fn decode_mask_png(grid: Grid, data: &str) -> Result<Vec<bool>, ScenarioError> {
    use base64::Engine;
    let bad = |m: String| ScenarioError::field("mask.png", m);
    // Base64 wrapped in lines (as `base64` writes it) is the same data: ASCII whitespace is
    // dropped before decoding.
    let compact: Vec<u8> = data.bytes().filter(|b| !b.is_ascii_whitespace()).collect();
    let bytes = base64::engine::general_purpose::STANDARD.decode(&compact).map_err(|e| bad(format!("not base64: {e}")))?;
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(&bytes), image::ImageFormat::Png);
    reader.limits(image::Limits::default());
    let (w, h) = reader.into_dimensions().map_err(|e| bad(format!("not a PNG image: {e}")))?;
    if (w as usize, h as usize) != (grid.width, grid.height) {
        return Err(bad(format!("the image is {w} x {h}; the map is {grid}")));
    }
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).map_err(|e| bad(format!("not a PNG image: {e}")))?;
    Ok(img.to_luma8().pixels().map(|p| p.0[0] < 128).collect())
}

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
