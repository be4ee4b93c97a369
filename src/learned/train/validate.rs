//! Validation on held-out maps: per-level cosine similarity between the learned and the exact
//! score over the free cells a goal's heat reaches, and the masked MSE in training's units.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::data::{example_with, mix, Example, VAL_SALT};
use crate::learned::families::{self, Family};
use crate::learned::generate;
use crate::learned::model::unet::OUT_CHANNELS;
use crate::learned::model::LearnedField;
use crate::method::map::{Grid, Scene};
use crate::method::score::ScoreGrid;
use crate::params::{CELLS, LEVELS};

/// Held-out validation scenes: a fixed mix of the paper's settings and rich maps, from a seed
/// stream disjoint from training.
/// With `families`, as many maps again from the new families follow (cycling through them).
pub fn validation_scenes(seed: u64, n: usize, families: bool) -> Vec<(Scene, u64)> {
    let mut rng = StdRng::seed_from_u64(mix(seed ^ VAL_SALT, 0));
    let mut out: Vec<(Scene, u64)> = (0..n)
        .map(|i| {
            let scene = match i % 4 {
                0 => generate::paper(&mut rng, generate::Setting::Uni),
                1 => generate::paper(&mut rng, generate::Setting::Multi),
                2 => generate::paper(&mut rng, generate::Setting::Unreachable),
                _ => generate::rich_random(&mut rng),
            };
            (scene, rng.random())
        })
        .collect();
    if families {
        let all = Family::TRAINED;
        for i in 0..n {
            let scene = families::scene(&mut rng, all[i % all.len()]);
            out.push((scene, rng.random()));
        }
    }
    out
}

/// Validation metrics.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Validation {
    /// Mean over maps of the per-cell cosine similarity (learned vs exact), per level, over free
    /// cells in a component that holds a goal (cells where the exact score is ~0 are skipped).
    pub cosine: [f64; LEVELS],
    /// Masked MSE in per-level normalised units, as in training (NaN without a map).
    pub mse: f64,
    /// The maps validated on.
    pub maps: usize,
}

impl Validation {
    /// Mean cosine over the levels.
    pub fn mean_cosine(&self) -> f64 {
        self.cosine.iter().sum::<f64>() / LEVELS as f64
    }
}

/// Cells that count for the field accuracy: free cells of a component holding a goal.
pub fn reachable_free_cells(scene: &Scene) -> Vec<bool> {
    let comps: Vec<u32> = scene.reached_components();
    scene.map.components().iter().map(|c| *c != 0 && comps.contains(c)).collect()
}

/// Per-level mean cosine similarity between two fields over `cells`.
pub fn field_cosine(learned: &ScoreGrid, exact: &ScoreGrid, cells: &[bool]) -> [f64; LEVELS] {
    let mut out = [0.0; LEVELS];
    for (l, o) in out.iter_mut().enumerate() {
        let (a, b) = (learned.level(l), exact.level(l));
        let (mut sum, mut n) = (0.0f64, 0usize);
        for c in 0..CELLS {
            if !cells[c] {
                continue;
            }
            let (p, q) = (a[c], b[c]);
            let nq = (q[0] * q[0] + q[1] * q[1]).sqrt();
            if nq < 1e-6 {
                continue;
            }
            let np = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let cos = if np > 0.0 { (p[0] * q[0] + p[1] * q[1]) / (np * nq) } else { 0.0 };
            sum += cos as f64;
            n += 1;
        }
        *o = if n > 0 { sum / n as f64 } else { 1.0 };
    }
    out
}

/// Evaluate a learned field on scenes (rendered with their seeds).
pub fn validate(field: &LearnedField, scenes: &[(Scene, u64)]) -> Validation {
    let kind = field.target();
    let scale = kind.output_scale();
    let mut cos = [0.0; LEVELS];
    let (mut se, mut cnt) = (0.0f64, 0.0f64);
    let layer = field.model().config().goal_layer;
    for chunk in scenes.chunks(8) {
        let exs: Vec<Example> = chunk.iter().map(|(s, r)| example_with(s, *r, kind, None, layer)).collect();
        let planes: Vec<f32> = exs.iter().flat_map(|e| e.input.iter().copied()).collect();
        let raw = field.raw_from_planes(&planes, exs.len());
        for (j, ((scene, _), ex)) in chunk.iter().zip(&exs).enumerate() {
            let out = &raw[j * OUT_CHANNELS * CELLS..(j + 1) * OUT_CHANNELS * CELLS];
            for ch in 0..OUT_CHANNELS {
                for c in 0..CELLS {
                    let m = ex.mask[c] as f64;
                    let d = ((out[ch * CELLS + c] - ex.target[ch * CELLS + c]) / scale[ch / 2]) as f64;
                    se += m * d * d;
                    cnt += m;
                }
            }
            let learned = ScoreGrid::from_sigma_scaled(Grid::PAPER, out);
            let exact = ScoreGrid::from_sigma_scaled(Grid::PAPER, &ex.target);
            let c = field_cosine(&learned, &exact, &reachable_free_cells(scene));
            for l in 0..LEVELS {
                cos[l] += c[l];
            }
        }
    }
    let n = scenes.len().max(1) as f64;
    for c in cos.iter_mut() {
        *c /= n;
    }
    Validation { cosine: cos, mse: if cnt > 0.0 { se / cnt } else { f64::NAN }, maps: scenes.len() }
}
