//! Plan pictures like the paper's Fig. 3: the map, every particle's path coloured by its
//! outcome, the starts, the final positions and the success radius around each goal.

use heatplan::method::map::Grid;
use heatplan::method::map::Scene;
use heatplan::method::metrics::{classify, Outcome};
use heatplan::method::sampler::Sampler;
use plotters::prelude::*;

/// Pixels per map cell in the picture of a 64 x 64 map; larger maps get fewer, so that the
/// picture's longer side stays about 512 px (at least 1 px per cell).
pub const SCALE: u32 = 8;

/// Pixels per cell for a map of `grid`.
pub fn scale_for(grid: Grid) -> u32 {
    (512 / grid.width.max(grid.height) as u32).clamp(1, SCALE)
}

/// Colour of goal k (also used for the paths that reach it).
pub fn goal_colour(k: usize) -> RGBColor {
    const P: [RGBColor; 4] = [RGBColor(31, 119, 180), RGBColor(44, 160, 44), RGBColor(148, 103, 189), RGBColor(255, 127, 14)];
    P[k % P.len()]
}

fn to_px(p: [f32; 2], scale: u32) -> (i32, i32) {
    ((p[0] * scale as f32) as i32, (p[1] * scale as f32) as i32)
}

/// Draw the plan of a finished sampler (paths if recorded) over the scene's input image.
pub fn plan_picture(scene: &Scene, seed: u64, sampler: &Sampler) -> Result<image::RgbImage, String> {
    trace_picture(scene, seed, sampler.starts(), sampler.positions(), sampler.paths().unwrap_or_default())
}

/// Draw any planner's particles: starts, paths (may be empty) and final positions.
pub fn trace_picture(
    scene: &Scene,
    seed: u64,
    starts: &[[f32; 2]],
    positions: &[[f32; 2]],
    paths: &[Vec<[f32; 2]>],
) -> Result<image::RgbImage, String> {
    let grid = scene.map.grid();
    let scale = scale_for(grid);
    let (w, h) = (grid.width as u32 * scale, grid.height as u32 * scale);
    // The network's image of a paper-size map (its clutter faded so the paths stand out), a
    // plain background for other sizes; obstacles black.
    let input = (grid == Grid::PAPER)
        .then(|| image::imageops::resize(&heatplan::learned::render::render(scene, seed), w, h, image::imageops::FilterType::Nearest));
    let mut buf: Vec<u8> = (0..w * h)
        .flat_map(|i| {
            let (x, y) = ((i % w) / scale, (i / w) / scale);
            let obstacle = scene.map.obstacles()[grid.idx(x as usize, y as usize)];
            let px = input.as_ref().map_or([235, 232, 224], |img| img.get_pixel(i % w, i / w).0);
            px.map(|c| if obstacle { 0 } else { ((c as u32 + 2 * 255) / 3) as u8 })
        })
        .collect();
    {
        let to_px = |p: [f32; 2]| to_px(p, scale);
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("drawing the plan: {e}");
        let outcomes: Vec<Outcome> = starts.iter().zip(positions).map(|(&s, &e)| classify(scene, s, e)).collect();
        let colour = |o: &Outcome| match o {
            Outcome::Reached(k) => goal_colour(*k),
            Outcome::Failed => RGBColor(214, 39, 40),
            Outcome::Stranded => RGBColor(120, 120, 120),
        };
        for (path, o) in paths.iter().zip(&outcomes) {
            // Keep every vertex of short (planner) paths; thin out the long sampler paths.
            let stride = if path.len() > 200 { 2 } else { 1 };
            let pts: Vec<(i32, i32)> = path.iter().step_by(stride).map(|&p| to_px(p)).collect();
            root.draw(&PathElement::new(pts, colour(o).mix(0.35).stroke_width(1))).map_err(err)?;
        }
        for (&s, o) in starts.iter().zip(&outcomes) {
            root.draw(&Circle::new(to_px(s), 3, colour(o).mix(0.8).stroke_width(1))).map_err(err)?;
        }
        for (k, &g) in scene.goals.iter().enumerate() {
            let r = (scene.map.scale().success_radius_px() * scale as f32) as i32;
            root.draw(&Circle::new(to_px(g), r, goal_colour(k).stroke_width(2))).map_err(err)?;
        }
        for (&p, o) in positions.iter().zip(&outcomes) {
            root.draw(&Circle::new(to_px(p), 3, colour(o).filled())).map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    image::RgbImage::from_raw(w, h, buf).ok_or_else(|| "picture buffer has the wrong size".to_string())
}
