//! The network's visual input (`docs/method.md` §5): one renderer for training, the CLI and the
//! browser page, so that what a user draws is what the network was trained on.
//!
//! An image is 64 x 64 RGB: a procedural clutter background (soft and crisp coloured
//! ellipses, smooth value noise and grain; never dark: every background pixel has a channel sum
//! of at least [`MIN_BACKGROUND_SUM`]), obstacle cells in solid black (0, 0, 0) exactly on
//! `scene.map.obstacles()`, and an antialiased apple about 12 px wide (red body, green leaf,
//! brown stem) centred on each goal, drawn on top of everything (also over obstacles: the
//! network must learn that such a goal is sealed). Deterministic for a seed, and free of
//! trigonometry so that it matches between native and wasm builds.

use image::{Rgb, RgbImage};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::method::map::Scene;
use crate::params::{CELLS, SIZE};

/// Every background pixel has R + G + B at least this (obstacles are 0).
pub const MIN_BACKGROUND_SUM: f32 = 180.0;
/// Largest chroma (max - min channel) of a background pixel...
const MAX_CHROMA: f32 = 100.0;
/// ...and of a red-dominant one, so that nothing in the background looks like the apple.
const MAX_RED_CHROMA: f32 = 60.0;
/// Half the side of the square a marker is drawn in, px.
pub const MARKER_RADIUS: f32 = 7.5;
/// Supersampling per axis for the marker's antialiasing.
const SUPERSAMPLE: usize = 4;

/// Which is drawn last where a goal's marker and an obstacle meet. A network is trained on one
/// and its weight file records it (`model::weights`), so that it always sees what it learned.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GoalLayer {
    /// The marker over everything, obstacles included, as the paper pastes its apple: a covered
    /// goal shows as an apple on black, and a wall or a door within the marker's 7.5 px is hidden.
    #[default]
    OnTop,
    /// Obstacles over the marker (this project's): a wall or a door beside a goal stays visible,
    /// and a goal inside an obstacle is hidden (it releases no heat).
    UnderWalls,
}

crate::named_enum!(GoalLayer, "goal layer", { OnTop => "on-top", UnderWalls => "under-walls" });

/// Render a scene: background of `seed`, black obstacles, an apple on every goal, drawn on top
/// ([`GoalLayer::OnTop`]).
pub fn render(scene: &Scene, seed: u64) -> RgbImage {
    render_with(scene, seed, GoalLayer::OnTop)
}

/// [`render`] with the goal markers on the given layer.
pub fn render_with(scene: &Scene, seed: u64, layer: GoalLayer) -> RgbImage {
    let mut px = background_pixels(seed);
    let blacken = |px: &mut [[f32; 3]]| {
        for (p, &o) in px.iter_mut().zip(scene.map.obstacles()) {
            if o {
                *p = [0.0; 3];
            }
        }
    };
    blacken(&mut px);
    for &g in &scene.goals {
        draw_apple(&mut px, g);
    }
    if layer == GoalLayer::UnderWalls {
        blacken(&mut px);
    }
    to_image(&px)
}

/// The clutter background of a seed alone.
pub fn background(seed: u64) -> RgbImage {
    to_image(&background_pixels(seed))
}

/// 3 x 64 x 64 planar floats in [0, 1]: the R plane, then G, then B.
pub fn input_planes(img: &RgbImage) -> Vec<f32> {
    assert_eq!((img.width() as usize, img.height() as usize), (SIZE, SIZE), "image must be 64 x 64");
    let mut out = vec![0.0; 3 * CELLS];
    for (i, p) in img.pixels().enumerate() {
        for c in 0..3 {
            out[c * CELLS + i] = p[c] as f32 / 255.0;
        }
    }
    out
}

/// Render a scene straight to input planes.
pub fn render_planes(scene: &Scene, seed: u64) -> Vec<f32> {
    input_planes(&render(scene, seed))
}

fn to_image(px: &[[f32; 3]]) -> RgbImage {
    let mut img = RgbImage::new(SIZE as u32, SIZE as u32);
    for (out, p) in img.pixels_mut().zip(px) {
        *out = Rgb(p.map(|v| v.round().clamp(0.0, 255.0) as u8));
    }
    img
}

// ---------------------------------------------------------------------------------------------
// Background
// ---------------------------------------------------------------------------------------------

/// A random mid-tone colour (each channel 60..240).
fn random_colour(rng: &mut impl Rng) -> [f32; 3] {
    [rng.random_range(60.0..240.0), rng.random_range(60.0..240.0), rng.random_range(60.0..240.0)]
}

fn lerp3(a: [f32; 3], b: [f32; 3], t: f32) -> [f32; 3] {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]
}

/// A rotated ellipse with a soft edge.
struct Blob {
    centre: [f32; 2],
    /// Unit vector of the major axis.
    axis: [f32; 2],
    /// Inverse squared semi-axes.
    inv_a2: f32,
    inv_b2: f32,
    reach: f32,
    colour: [f32; 3],
    opacity: f32,
    /// Width of the soft edge in units of the normalised radius^2 (small = crisp).
    soft: f32,
}

impl Blob {
    fn random(rng: &mut impl Rng) -> Blob {
        let (a, b) = (rng.random_range(3.0f32..22.0), rng.random_range(2.0f32..14.0));
        let axis = loop {
            let (x, y) = (rng.random_range(-1.0f32..1.0), rng.random_range(-1.0f32..1.0));
            let n2 = x * x + y * y;
            if n2 > 0.01 && n2 <= 1.0 {
                let n = n2.sqrt();
                break [x / n, y / n];
            }
        };
        Blob {
            centre: [rng.random_range(-8.0..72.0), rng.random_range(-8.0..72.0)],
            axis,
            inv_a2: 1.0 / (a * a),
            inv_b2: 1.0 / (b * b),
            reach: a.max(b),
            colour: random_colour(rng),
            opacity: rng.random_range(0.35..0.95),
            soft: if rng.random_bool(0.3) { rng.random_range(0.05..0.2) } else { rng.random_range(0.5..1.0) },
        }
    }

    fn paint(&self, px: &mut [[f32; 3]]) {
        let lo = |v: f32| (v.floor().max(0.0) as usize).min(SIZE);
        let hi = |v: f32| (v.ceil().max(0.0) as usize).min(SIZE);
        let [cx, cy] = self.centre;
        for y in lo(cy - self.reach)..hi(cy + self.reach) {
            for x in lo(cx - self.reach)..hi(cx + self.reach) {
                let (dx, dy) = (x as f32 + 0.5 - cx, y as f32 + 0.5 - cy);
                let u = dx * self.axis[0] + dy * self.axis[1];
                let v = -dx * self.axis[1] + dy * self.axis[0];
                let q = u * u * self.inv_a2 + v * v * self.inv_b2;
                if q < 1.0 {
                    let w = self.opacity * ((1.0 - q) / self.soft).min(1.0);
                    let p = &mut px[y * SIZE + x];
                    *p = lerp3(*p, self.colour, w);
                }
            }
        }
    }
}

/// A smooth random field in [-1, 1] on a lattice of the given spacing (px), bilinear with a
/// smoothstep.
fn value_noise(rng: &mut impl Rng, spacing: usize) -> Vec<f32> {
    let n = SIZE / spacing + 2;
    let lattice: Vec<f32> = (0..n * n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
    let mut out = vec![0.0; CELLS];
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (fx, fy) = ((x as f32 + 0.5) / spacing as f32, (y as f32 + 0.5) / spacing as f32);
            let (ix, iy) = (fx as usize, fy as usize);
            let s = |t: f32| t * t * (3.0 - 2.0 * t);
            let (tx, ty) = (s(fx - ix as f32), s(fy - iy as f32));
            let l = |i: usize, j: usize| lattice[j * n + i];
            let top = l(ix, iy) + (l(ix + 1, iy) - l(ix, iy)) * tx;
            let bottom = l(ix, iy + 1) + (l(ix + 1, iy + 1) - l(ix, iy + 1)) * tx;
            out[y * SIZE + x] = top + (bottom - top) * ty;
        }
    }
    out
}

/// splitmix64: per-pixel grain without a sequential RNG.
fn hash(z: u64) -> u64 {
    crate::seed::splitmix(z)
}

/// Keep a background pixel light enough and away from the marker's saturated red.
fn tame(p: [f32; 3]) -> [f32; 3] {
    let mut p = p.map(|v| v.clamp(0.0, 255.0));
    let (max, min) = (p[0].max(p[1]).max(p[2]), p[0].min(p[1]).min(p[2]));
    let cap = if p[0] >= max { MAX_RED_CHROMA } else { MAX_CHROMA };
    if max - min > cap {
        let mean = (p[0] + p[1] + p[2]) / 3.0;
        let k = cap / (max - min);
        p = p.map(|v| mean + (v - mean) * k);
    }
    let sum = p[0] + p[1] + p[2];
    if sum < MIN_BACKGROUND_SUM {
        let lift = (MIN_BACKGROUND_SUM - sum) / 3.0;
        p = p.map(|v| v + lift);
    }
    p.map(|v| v.clamp(0.0, 255.0))
}

/// The background as float pixels (row-major, RGB in 0..255).
fn background_pixels(seed: u64) -> Vec<[f32; 3]> {
    let mut rng = StdRng::seed_from_u64(seed ^ 0x5EED_BAC6_0000_0001);
    let base = random_colour(&mut rng);
    let mut px = vec![base; CELLS];
    let tint = random_colour(&mut rng);
    let coarse = value_noise(&mut rng, 16);
    for (p, &n) in px.iter_mut().zip(&coarse) {
        *p = lerp3(*p, tint, 0.5 + 0.5 * n);
    }
    for _ in 0..rng.random_range(8..18u32) {
        Blob::random(&mut rng).paint(&mut px);
    }
    let fine = value_noise(&mut rng, 4);
    let amp = rng.random_range(6.0f32..20.0);
    let grain_amp = rng.random_range(2.0f32..8.0);
    let salt = rng.random::<u64>();
    for (i, p) in px.iter_mut().enumerate() {
        let h = hash(salt ^ i as u64);
        let grain = ((h >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 2.0 * grain_amp;
        let d = fine[i] * amp + grain;
        *p = tame(p.map(|v| v + d));
    }
    px
}

// ---------------------------------------------------------------------------------------------
// The apple marker
// ---------------------------------------------------------------------------------------------

const STEM: [f32; 3] = [105.0, 62.0, 25.0];
const LEAF: [f32; 3] = [60.0, 168.0, 45.0];
const LEAF_DARK: [f32; 3] = [35.0, 115.0, 30.0];
const RED_LIGHT: [f32; 3] = [238.0, 58.0, 50.0];
const RED_DARK: [f32; 3] = [150.0, 12.0, 22.0];
const SHINE: [f32; 3] = [255.0, 205.0, 195.0];

fn d2(u: f32, v: f32, cu: f32, cv: f32) -> f32 {
    (u - cu) * (u - cu) + (v - cv) * (v - cv)
}

/// Colour of the apple at local position (u, v) px from the goal (y down), or None outside.
fn apple_at(u: f32, v: f32) -> Option<[f32; 3]> {
    // Stem: a short slanted capsule from the top dimple.
    let (a, b) = ([0.0f32, -3.0f32], [0.8f32, -6.3f32]);
    let (du, dv) = (b[0] - a[0], b[1] - a[1]);
    let t = (((u - a[0]) * du + (v - a[1]) * dv) / (du * du + dv * dv)).clamp(0.0, 1.0);
    if d2(u, v, a[0] + t * du, a[1] + t * dv) <= 0.6 * 0.6 {
        return Some(STEM);
    }
    // Leaf: an ellipse tilted 25 degrees up to the right, with a darker midrib.
    let (lu, lv) = (u - 2.6, v + 5.1);
    let (cs, sn) = (0.906f32, -0.423f32);
    let (pu, pv) = (lu * cs + lv * sn, -lu * sn + lv * cs);
    let q = pu * pu / (2.4 * 2.4) + pv * pv / (1.1 * 1.1);
    if q <= 1.0 {
        return Some(if pv.abs() < 0.22 && pu.abs() < 1.9 { LEAF_DARK } else { LEAF });
    }
    // Body: two lobes and a rounder bottom, minus a dimple at the top.
    let in_body = d2(u, v, -1.9, 0.4) <= 4.3 * 4.3 || d2(u, v, 1.9, 0.4) <= 4.3 * 4.3 || d2(u, v, 0.0, 1.0) <= 3.6 * 3.6;
    if !in_body || d2(u, v, 0.0, -4.7) <= 1.4 * 1.4 {
        return None;
    }
    if d2(u, v, -2.4, -1.5) <= 0.95 * 0.95 {
        return Some(SHINE);
    }
    // Lit from the top left.
    let shade = (d2(u, v, -2.2, -1.4).sqrt() / 7.5).clamp(0.0, 1.0);
    Some(lerp3(RED_LIGHT, RED_DARK, shade))
}

/// Composite an antialiased apple centred at `g` (px) over the pixels.
fn draw_apple(px: &mut [[f32; 3]], g: [f32; 2]) {
    let lo = |v: f32| (v.floor().max(0.0) as usize).min(SIZE);
    let hi = |v: f32| (v.ceil().max(0.0) as usize).min(SIZE);
    let r = MARKER_RADIUS;
    let n = SUPERSAMPLE;
    let inv = 1.0 / n as f32;
    for y in lo(g[1] - r)..hi(g[1] + r) {
        for x in lo(g[0] - r)..hi(g[0] + r) {
            let mut sum = [0.0f32; 3];
            let mut hits = 0usize;
            for sy in 0..n {
                for sx in 0..n {
                    let u = x as f32 + (sx as f32 + 0.5) * inv - g[0];
                    let v = y as f32 + (sy as f32 + 0.5) * inv - g[1];
                    if let Some(c) = apple_at(u, v) {
                        sum = [sum[0] + c[0], sum[1] + c[1], sum[2] + c[2]];
                        hits += 1;
                    }
                }
            }
            if hits > 0 {
                let alpha = hits as f32 / (n * n) as f32;
                let mean = sum.map(|s| s / hits as f32);
                let p = &mut px[y * SIZE + x];
                *p = lerp3(*p, mean, alpha);
            }
        }
    }
}
