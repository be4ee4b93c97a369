//! Training of the score U-net (native only; `docs/method.md` §4, §5, §11).
//!
//! - Data: random maps generated on the fly in a background thread — half from
//!   [`generate::rich_random`] (rectangles, discs, strokes, L/U shapes, walls with gaps, sealed
//!   rooms, 1-4 goals), half from the paper's distribution ([`generate::paper`], a share of them
//!   with a sealed second goal) — rendered with [`render::render`], targets from the fast
//!   solver [`crate::fields::solved_field`] (the score of the solved heat, without the far field; sigma-scaled, 20 planes),
//!   or with `far_field_cap` the planner's exact field, the far field included ([`far_field_target`]).
//! - Loss: dense MSE over free (non-insulator) cells. The insulator mask is known at training
//!   time only for the loss; the network sees only the image.
//! - Adam, linear warm-up then cosine decay of the learning rate.
//! - Reproducible: the weights are initialised from `seed`, and batch `k` is generated from
//!   `(seed, k)` alone, so the same command and seed give the same weights, and a resumed run
//!   continues exactly where the checkpoint left it.
//! - Checkpoints every few minutes (`ckpt.bpk` weights, `optim.bin` Adam state, `state.json`)
//!   in the run directory, with `loss.csv`, `val.csv` and `loss.png` next to them.
//! - Validation: held-out maps from a seed stream the training never draws from; per-level
//!   cosine similarity between learned and exact score over free cells reachable from a goal.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Tensor, TensorData};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use crate::baselines::bc;
use crate::families::{self, Family};
use crate::generate;
use crate::heat;
use crate::map::{Grid, Map, Scene};
use crate::model::backend;
use crate::model::far;
use crate::model::mirror;
use crate::model::unet::{UNet, UNetConfig, OUT_CHANNELS};
use crate::model::weights::{self, Precision};
use crate::model::LearnedField;
pub use crate::model::Target;
use crate::params::{CELLS, LEVELS, SIZE};
use crate::render;
use crate::score::ScoreGrid;

/// Everything that defines a training run.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrainConfig {
    /// Total optimiser steps (the cosine schedule spans them).
    pub steps: usize,
    /// Maps per step.
    pub batch: usize,
    /// Seed of the weights and of the data stream.
    pub seed: u64,
    /// Peak learning rate.
    pub lr: f64,
    /// Linear warm-up steps.
    pub warmup: usize,
    /// Final learning rate as a fraction of the peak.
    pub lr_floor: f64,
    /// Share of maps from the richer distribution (the rest: the paper's).
    pub rich_share: f64,
    /// Architecture.
    pub unet: UNetConfig,
    /// Held-out validation maps.
    pub val_maps: usize,
    /// Validate every this many steps (0 = only at the end).
    pub val_every: usize,
    /// What the network predicts (older checkpoints without the field trained the heat kernel).
    #[serde(default)]
    pub target: Target,
    /// Share of maps from the new families ([`crate::families`]: mazes, rooms, serpentines,
    /// ...); the rest split by `rich_share` as before. 0 = the first model's data.
    #[serde(default)]
    pub family_share: f64,
    /// Warm start: initial weights from this file (a U-net's weights load into one with a
    /// far-field head, whose head starts from its initialisation); None = random initialisation.
    #[serde(default)]
    pub init: Option<PathBuf>,
    /// Keep the weights mirror-equivariant ([`crate::model::mirror`]): projected at the
    /// initialisation and after every optimiser step (needs `unet.down_kernel` 4).
    #[serde(default)]
    pub mirror_equivariant: bool,
    /// Train on the planner's exact field ([`far_field_target`]): where the heat is unresolved,
    /// the far-field limit ([`crate::geodesic`]) instead of the solved score's rounding noise,
    /// its size capped at this many times the level's output scale. None = the solved score
    /// alone, the earlier runs' target. Validation keeps the solved score either way.
    #[serde(default)]
    pub far_field_cap: Option<f32>,
    /// Share of the training maps shifted by a few px ([`shifted`]), so that goals reach the
    /// frame's vicinity, beyond the generators' goal range (a user's goal can be anywhere).
    #[serde(default)]
    pub shift_share: f64,
    /// The largest shift of [`shifted`], px (each axis uniform in -max..=max).
    #[serde(default = "default_shift_max")]
    pub shift_max: i32,
    /// Per-level weights of the training loss (scaled to a mean of 1, so the step size stays
    /// where it was); None = every level alike, the earlier runs' loss. Validation is
    /// unweighted either way.
    #[serde(default)]
    pub level_weights: Option<[f32; LEVELS]>,
    /// Weight of the direction loss of the narrowest levels ([`direction_loss`]) beside the
    /// MSE; None = the MSE alone, the earlier runs' loss.
    #[serde(default)]
    pub direction_weight: Option<f32>,
    /// The close-goal cells ([`close_goal_cells`]): the free cells within this many px of a
    /// goal that has another goal within it. The direction loss leaves them out, and
    /// [`TrainConfig::close_goal_weight`] weighs their squared error; None = no such cells, the
    /// earlier runs' loss.
    #[serde(default)]
    pub close_goals: Option<f32>,
    /// Weight of the close-goal loss ([`close_goal_loss`]) beside the MSE; None = none.
    #[serde(default)]
    pub close_goal_weight: Option<f32>,
    /// Train the far-field head alone ([`crate::model::far`], `unet.far_head`): no fields'
    /// loss, so the U-net's weights stay those of `init` bit for bit.
    #[serde(default)]
    pub freeze_fields: bool,
}

fn default_shift_max() -> i32 {
    SHIFT_MAX
}

impl TrainConfig {
    /// What the training loss weighs.
    pub fn loss_weights(&self) -> LossWeights {
        LossWeights {
            levels: self.level_weights,
            direction: self.direction_weight,
            close_goals: self.close_goal_weight,
            freeze_fields: self.freeze_fields,
        }
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            steps: 4800,
            batch: 8,
            seed: 0,
            lr: 2e-3,
            warmup: 100,
            lr_floor: 0.02,
            rich_share: 0.5,
            unet: UNetConfig::default(),
            val_maps: 32,
            val_every: 250,
            target: Target::Heat,
            family_share: 0.0,
            init: None,
            mirror_equivariant: false,
            far_field_cap: None,
            shift_share: 0.0,
            shift_max: SHIFT_MAX,
            level_weights: None,
            direction_weight: None,
            close_goals: None,
            close_goal_weight: None,
            freeze_fields: false,
        }
    }
}

impl TrainConfig {
    /// Learning rate at (0-based) step `k`: linear warm-up, then cosine decay to the floor.
    pub fn lr_at(&self, k: usize) -> f64 {
        if k < self.warmup {
            return self.lr * (k + 1) as f64 / self.warmup as f64;
        }
        let span = self.steps.saturating_sub(self.warmup).max(1);
        let t = ((k - self.warmup) as f64 / span as f64).min(1.0);
        let c = 0.5 * (1.0 + (std::f64::consts::PI * t).cos());
        self.lr * (self.lr_floor + (1.0 - self.lr_floor) * c)
    }
}

/// Where the run writes and how long this session may run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Run directory (checkpoints, logs, plot).
    pub dir: PathBuf,
    /// Final weights (half precision unless `f32_out`).
    pub out: PathBuf,
    /// Ship f32 weights instead of f16.
    pub f32_out: bool,
    /// Seconds between checkpoints.
    pub ckpt_secs: f64,
    /// Stop (after a checkpoint) when this session has run this long, in seconds.
    pub max_secs: Option<f64>,
    /// Resume from this run directory's checkpoint.
    pub resume: bool,
    /// Show a progress bar on stderr.
    pub progress: bool,
}

/// The persistent part of a checkpoint.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TrainState {
    /// Steps done.
    pub step: usize,
    /// Wall-clock training seconds over all sessions.
    pub elapsed_secs: f64,
    /// The run's configuration.
    pub config: TrainConfig,
    /// Fingerprint (FNV-1a) of the optimiser file written with this state (older checkpoints
    /// have none).
    #[serde(default)]
    pub optim_fnv: Option<u64>,
}

/// What a finished (or paused) session reports.
#[derive(Clone, Debug)]
pub struct TrainReport {
    pub steps_done: usize,
    pub finished: bool,
    /// Stopped early by SIGINT / SIGTERM (after writing a checkpoint).
    pub interrupted: bool,
    pub elapsed_secs: f64,
    pub secs_per_step: f64,
    pub last_loss: f32,
    pub validation: Option<Validation>,
}

// ---------------------------------------------------------------------------------------------
// Data

/// One training example: input planes, target planes, loss mask.
pub struct Example {
    /// 3 x 64 x 64 RGB in [0, 1].
    pub input: Vec<f32>,
    /// 20 x 64 x 64 sigma-scaled target.
    pub target: Vec<f32>,
    /// 64 x 64: 1 in free cells, 0 in insulators.
    pub mask: Vec<f32>,
}

/// A batch, ready to become tensors.
pub struct Batch {
    pub n: usize,
    pub input: Vec<f32>,
    pub target: Vec<f32>,
    pub mask: Vec<f32>,
    /// The close-goal cells ([`close_goal_cells`]; none unless [`TrainConfig::close_goals`] is
    /// set).
    pub close_mask: Vec<f32>,
    /// The goal cells ([`goal_cells`]), for the far-field head's goal loss.
    pub goal_mask: Vec<f32>,
}

/// The training stream's seed mixing (its own combination of `a` and `b`, kept so that runs
/// stay reproducible across versions), through the one splitmix64 finaliser.
fn mix(a: u64, b: u64) -> u64 {
    use crate::seed::{splitmix, GOLDEN};
    splitmix((a.wrapping_mul(GOLDEN) ^ b.wrapping_add(0xD1B5_4A32_D192_ED03)).wrapping_sub(GOLDEN))
}

/// Salt of the training stream; validation uses a different one, so they never share maps.
const TRAIN_SALT: u64 = 0x7472_6169_6e00_0001;
const VAL_SALT: u64 = 0x7661_6c69_6400_0002;

/// A random training scene: one of the new families (with probability `family_share`), else
/// the rich distribution (`rich_share` of the rest) or the paper's (uni / multi / unreachable).
/// With `family_share` 0 no extra random number is drawn: the first model's data stream.
pub fn random_scene(rng: &mut StdRng, rich_share: f64, family_share: f64) -> Scene {
    if family_share > 0.0 && rng.random_bool(family_share) {
        families::random_scene(rng)
    } else if rng.random_bool(rich_share) {
        generate::rich_random(rng)
    } else {
        let setting = match rng.random_range(0..10) {
            0..=3 => generate::Setting::Uni,
            4..=6 => generate::Setting::Multi,
            _ => generate::Setting::Unreachable,
        };
        generate::paper(rng, setting)
    }
}

/// The example of one scene: rendered image, the target of `kind`, the loss mask (free cells;
/// every cell for the obstacle-blind Gaussian). The behaviour-cloning expert's goal is picked
/// from `render_seed`.
pub fn example(scene: &Scene, render_seed: u64, kind: Target) -> Example {
    example_with(scene, render_seed, kind, None, render::GoalLayer::OnTop)
}

/// [`example`], with the heat target of [`far_field_target`] when `far_field_cap` is set, the
/// goal markers on `layer`.
pub fn example_with(scene: &Scene, render_seed: u64, kind: Target, far_field_cap: Option<f32>, layer: render::GoalLayer) -> Example {
    let img = render::render_with(scene, render_seed, layer);
    let input = render::input_planes(&img);
    let target = match kind {
        Target::Heat => match far_field_cap {
            None => crate::fields::solved_field(scene).to_sigma_scaled(),
            Some(cap) => far_field_target(scene, cap),
        },
        Target::Gaussian => crate::fields::gaussian_field(scene).to_sigma_scaled(),
        Target::Bc => bc::expert_target(scene, mix(render_seed, 0xbc)),
    };
    let mask = match kind {
        Target::Gaussian => vec![1.0; CELLS],
        Target::Heat | Target::Bc => scene.map.insulators().iter().map(|&i| if i { 0.0 } else { 1.0 }).collect(),
    };
    Example { input, target, mask }
}

/// The planner's exact field as a training target (sigma-scaled, 20 planes): the solved score
/// where the heat is resolved, and the heat kernel's far-field limit `-(d / sigma^2) grad d`
/// where it is not ([`crate::fields::field_of`], `docs/method.md` §4a). The far field grows with the
/// geodesic distance d (to d / sigma_i, sigma-scaled: 60 at the narrowest level across a
/// winding 64 x 64 map), so its cells are capped at `cap` times the level's output scale
/// ([`Target::output_scale`]); the direction is kept. The solved cells are left as they are.
pub fn far_field_target(scene: &Scene, cap: f32) -> Vec<f32> {
    let (map, goals) = (&scene.map, &scene.goals);
    let levels = heat::solve(map, goals);
    let solved = crate::score::score_fields(map, &levels);
    let mut field = solved.clone();
    crate::geodesic::complete(map, goals, &levels, &mut field); // = crate::fields::field_of
    for (i, scale) in Target::Heat.output_scale().into_iter().enumerate() {
        let limit = cap * scale / map.scale().sigma_px(i); // per px
        for (f, s) in field.level_mut(i).iter_mut().zip(solved.level(i)) {
            let n = (f[0] * f[0] + f[1] * f[1]).sqrt();
            if f != s && n > limit {
                *f = [f[0] * limit / n, f[1] * limit / n];
            }
        }
    }
    field.to_sigma_scaled()
}

/// Batch `k` of the run with `seed`: a pure function of (seed, k).
pub fn make_batch(seed: u64, k: usize, n: usize, mix_: DataMix, kind: Target) -> Batch {
    let mut rng = StdRng::seed_from_u64(mix(seed ^ TRAIN_SALT, k as u64));
    let mut b = Batch {
        n,
        input: Vec::with_capacity(n * 3 * CELLS),
        target: Vec::with_capacity(n * OUT_CHANNELS * CELLS),
        mask: Vec::with_capacity(n * CELLS),
        close_mask: Vec::with_capacity(n * CELLS),
        goal_mask: Vec::with_capacity(n * CELLS),
    };
    for _ in 0..n {
        let mut scene = random_scene(&mut rng, mix_.rich_share, mix_.family_share);
        if mix_.shift_share > 0.0 && rng.random_bool(mix_.shift_share) {
            let [dx, dy] = [(); 2].map(|_| rng.random_range(-mix_.shift_max..=mix_.shift_max));
            scene = shifted(&scene, dx, dy);
        }
        let ex = example_with(&scene, rng.random(), kind, mix_.far_field_cap, mix_.goal_layer);
        b.close_mask.extend(close_goal_cells(&scene, &ex.mask, mix_.close_goals));
        b.goal_mask.extend(goal_cells(&scene, &ex.mask));
        b.input.extend(ex.input);
        b.target.extend(ex.target);
        b.mask.extend(ex.mask);
    }
    b
}

/// The close-goal cells of `scene`: 1 in the cells of the loss mask `mask` within `close` px
/// of a goal that has another goal within `close` px, else 0 (all 0 when `close` is None).
/// Between such goals the narrowest levels' score has saddles where its direction turns within
/// a few px, and particles settle there, outside both goals' success radii: session 14's
/// direction loss, which counts every cell alike, lost rich-043 (three goals 11.7 px apart).
pub fn close_goal_cells(scene: &Scene, mask: &[f32], close: Option<f32>) -> Vec<f32> {
    let mut out = vec![0.0; mask.len()];
    let Some(r) = close else {
        return out;
    };
    let goals = &scene.goals;
    let crowded: Vec<[f32; 2]> = goals
        .iter()
        .enumerate()
        .filter(|(i, g)| goals.iter().enumerate().any(|(j, h)| *i != j && crate::map::dist(**g, *h) < r))
        .map(|(_, g)| *g)
        .collect();
    let grid = scene.map.grid();
    for (c, o) in out.iter_mut().enumerate() {
        let p = grid.centre(c);
        if mask[c] > 0.0 && crowded.iter().any(|g| crate::map::dist(p, *g) < r) {
            *o = 1.0;
        }
    }
    out
}

/// 1 in the cells of the loss mask `mask` whose distance to the nearest goal of `scene`
/// satisfies `keep`, else 0.
fn cells_by_goal_distance(scene: &Scene, mask: &[f32], keep: impl Fn(f32) -> bool) -> Vec<f32> {
    let grid = scene.map.grid();
    (0..mask.len())
        .map(|c| {
            let d = scene.goals.iter().map(|g| crate::map::dist(grid.centre(c), *g)).fold(f32::INFINITY, f32::min);
            if mask[c] > 0.0 && keep(d) {
                1.0
            } else {
                0.0
            }
        })
        .collect()
}

/// How near a goal's centre a free cell is a goal cell ([`goal_cells`]), px.
pub const REACH_GOAL_PX: f32 = 2.0;

/// The goal cells of `scene`: 1 in the cells of the loss mask `mask` within [`REACH_GOAL_PX`]
/// of a goal, else 0 (what the far-field head's goal plane reads, [`far_head_loss`]).
pub fn goal_cells(scene: &Scene, mask: &[f32]) -> Vec<f32> {
    cells_by_goal_distance(scene, mask, |d| d < REACH_GOAL_PX)
}

/// The default largest shift of [`shifted`] ([`TrainConfig::shift_max`]), px: the generators'
/// goals are at least 6.4 px from the map's edge, so shifted ones come to 2.4 px before
/// [`shifted`] limits them.
pub const SHIFT_MAX: i32 = 4;
/// [`shifted`] keeps the goals at least this far from the map's edge (px): 1.5 px clear of the
/// 2-cell frame.
pub const SHIFT_GOAL_MARGIN: f32 = 3.5;

/// The scene moved by (dx, dy) px, each shrunk towards 0 as far as needed to keep every goal
/// [`SHIFT_GOAL_MARGIN`] from the edge: obstacles moved off the map are dropped, the strip
/// that opens on the other side is free, and the frame insulates as always. The target is
/// solved on the shifted scene, so it is exact for it; the shift only widens where the goals
/// are (the paper's settings never put one within 6.4 px of the edge).
pub fn shifted(scene: &Scene, dx: i32, dy: i32) -> Scene {
    let grid = scene.map.grid();
    // The largest |m| <= |d| of d's sign that keeps every goal's coordinate on `axis` in range.
    let limit = |d: i32, axis: usize| {
        let (lo, hi) = (SHIFT_GOAL_MARGIN, [grid.width, grid.height][axis] as f32 - SHIFT_GOAL_MARGIN);
        let fits = |m: i32| scene.goals.iter().all(|g| (lo..=hi).contains(&(g[axis] + m as f32)));
        (0..=d.abs()).rev().map(|m| m * d.signum()).find(|&m| fits(m)).unwrap_or(0)
    };
    let (dx, dy) = (limit(dx, 0), limit(dy, 1));
    let obstacles = scene.map.obstacles();
    let moved = (0..grid.cells())
        .map(|c| {
            let (x, y) = grid.xy(c);
            let (sx, sy) = (x as i64 - dx as i64, y as i64 - dy as i64);
            (0..grid.width as i64).contains(&sx) && (0..grid.height as i64).contains(&sy) && obstacles[grid.idx(sx as usize, sy as usize)]
        })
        .collect();
    let map = Map::with_grid(grid, moved, scene.map.radius()).expect("a shift of a valid map");
    let goals = scene.goals.iter().map(|g| [g[0] + dx as f32, g[1] + dy as f32]).collect();
    Scene::new(map, goals)
}

/// What the training examples are: the shares of the training distributions, and the heat
/// target's far-field cap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataMix {
    pub rich_share: f64,
    pub family_share: f64,
    /// Share of shifted maps ([`TrainConfig::shift_share`]).
    pub shift_share: f64,
    /// Their largest shift ([`TrainConfig::shift_max`]).
    pub shift_max: i32,
    /// The heat target's far-field cap ([`TrainConfig::far_field_cap`]).
    pub far_field_cap: Option<f32>,
    /// The goal markers' layer in the images (the network's, [`UNetConfig::goal_layer`]).
    pub goal_layer: render::GoalLayer,
    /// The close-goal radius ([`TrainConfig::close_goals`]).
    pub close_goals: Option<f32>,
}

impl DataMix {
    /// The mix of a run's configuration.
    pub fn of(config: &TrainConfig) -> DataMix {
        DataMix {
            rich_share: config.rich_share,
            family_share: config.family_share,
            shift_share: config.shift_share,
            shift_max: config.shift_max,
            far_field_cap: config.far_field_cap,
            goal_layer: config.unet.goal_layer,
            close_goals: config.close_goals,
        }
    }
}

/// Background generator of batches `start..end` (bounded queue, runs ahead of the optimiser).
fn spawn_loader(seed: u64, start: usize, end: usize, n: usize, mix_: DataMix, kind: Target) -> mpsc::Receiver<(usize, Batch)> {
    let (tx, rx) = mpsc::sync_channel(4);
    std::thread::Builder::new()
        .name("heatplan-data".into())
        .spawn(move || {
            for k in start..end {
                if tx.send((k, make_batch(seed, k, n, mix_, kind))).is_err() {
                    break;
                }
            }
        })
        .expect("spawn data thread");
    rx
}

// ---------------------------------------------------------------------------------------------
// Validation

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
    /// Masked MSE in per-level normalised units, as in training.
    pub mse: f64,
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
    Validation { cosine: cos, mse: se / cnt.max(1.0) }
}

// ---------------------------------------------------------------------------------------------
// Training

/// What the training loss weighs ([`TrainConfig::level_weights`],
/// [`TrainConfig::direction_weight`]); the default is the plain MSE.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossWeights {
    /// Per-level weights of the squared error (scaled to a mean of 1; None = equal weights).
    pub levels: Option<[f32; LEVELS]>,
    /// Weight of [`direction_loss`] added to the MSE (None = none).
    pub direction: Option<f32>,
    /// Weight of [`close_goal_loss`] added to the MSE (None = none).
    pub close_goals: Option<f32>,
    /// No fields' loss at all (the far-field head alone learns).
    pub freeze_fields: bool,
}

/// The mean of `err` over the goal cells `goal` (a 0 / 1 mask) plus its mean over the other
/// cells: the two kinds of cells weigh alike, since goal cells are a few of a map's thousands
/// (the far-field head's goal loss).
fn goal_balanced_mean(err: Tensor<4>, goal: Tensor<4>) -> Tensor<1> {
    let mean_over = |w: Tensor<4>| (err.clone() * w.clone()).sum() / w.sum().clamp_min(1.0);
    mean_over(goal.clone()) + mean_over(-goal + 1.0)
}

/// The focusing exponent of the far-field head's insulator loss ([`far_head_loss`]; Lin et al.
/// 2017, "Focal loss for dense object detection"): a cell's cross-entropy is weighed by
/// `1 + |y - p|^FOCAL_GAMMA`, so the cells the head still gets wrong count up to twice. The
/// cells that decide a route, a door one cell wide under the rim, are a few of a map's 4,096;
/// with the plain cross-entropy the head closed such doors, with the focal term alone (no 1)
/// it read blobs of free space as walls (`pretrained/MODEL_CARD.md`, "Session 17").
pub const FOCAL_GAMMA: i32 = 2;

/// The far-field head's loss ([`crate::model::far`]) on its logits `[B, 2, 64, 64]`: the
/// binary cross-entropy of the insulator plane with a focal term ([`FOCAL_GAMMA`]) against the insulators
/// (`free` `[B, 1, 64, 64]` is 1 in free cells), plus the binary cross-entropy of the goal
/// plane against the goal cells `goal` `[B, 1, 64, 64]`, the goal cells' mean and the other
/// cells' mean weighed alike (goal cells are a few dozen of a map's 4,096).
pub fn far_head_loss(logits: Tensor<4>, free: Tensor<4>, goal: Tensor<4>) -> Tensor<1> {
    use burn::tensor::activation::{sigmoid, softplus};
    let [b, _, h, w] = logits.dims();
    let plane = |k: usize| logits.clone().slice([0..b, k..k + 1, 0..h, 0..w]);
    // BCE with logits: softplus(z) - y z.
    let bce = |z: Tensor<4>, y: Tensor<4>| softplus(z.clone(), 1.0) - z * y;
    let (z, ins) = (plane(far::INSULATOR), -free.clone() + 1.0);
    let focus = (ins.clone() - sigmoid(z.clone())).abs().powi_scalar(FOCAL_GAMMA) + 1.0;
    let insulator = (bce(z, ins) * focus).mean();
    insulator + goal_balanced_mean(bce(plane(far::GOAL), goal.clone()), goal)
}

/// The levels [`direction_loss`] covers: the three narrowest (std 5, 8 and 12 px on the paper's
/// map), whose direction session 13's diagnostic found the learned field's gap to be
/// (`heatplan eval --field learned --exact-levels 0,1,2 --exact-direction-only`).
pub const DIRECTION_LEVELS: usize = 3;

/// The training loss: `pred` is the head's normalised output, `target` the raw target, divided
/// here by [`Target::output_scale`]; the MSE over `mask` in those units, each level's squared
/// error weighted by `weights.levels`, plus `weights.direction` times [`direction_loss`] over
/// the mask less the close-goal cells `close`, plus `weights.close_goals` times
/// [`close_goal_loss`] over them.
fn training_loss(
    pred: Tensor<4>,
    target: Tensor<4>,
    [mask, close]: [Tensor<4>; 2],
    kind: Target,
    weights: &LossWeights,
) -> Tensor<1> {
    let device = target.device();
    let target = target * crate::model::target::channel_scale(kind, &device).recip();
    let diff = pred.clone() - target.clone();
    let denom = mask.clone().sum().into_scalar::<f32>() * OUT_CHANNELS as f32;
    let sq = diff.clone() * diff.clone() * mask.clone();
    let sq = match &weights.levels {
        Some(w) => sq * channel_weights(w, &device),
        None => sq,
    };
    let mut loss = sq.sum() / denom.max(1.0);
    if let Some(w) = weights.direction {
        loss = loss + direction_loss(pred, target, mask - close.clone()) * w;
    }
    if let Some(w) = weights.close_goals {
        loss = loss + close_goal_loss(diff, close) * w;
    }
    loss
}

/// The mean squared error of the [`DIRECTION_LEVELS`] narrowest levels over the close-goal
/// cells (`diff` = prediction - target `[n, 20, H, W]` in normalised units, `close`
/// `[n, 1, H, W]`; 0 without such cells). The plain MSE hardly sees them: the score is small
/// near goals, and they are a few dozen of a batch's cells, yet whether the field parts two close
/// goals or points between them decides where the particles settle.
pub fn close_goal_loss(diff: Tensor<4>, close: Tensor<4>) -> Tensor<1> {
    let narrow = diff.narrow(1, 0, 2 * DIRECTION_LEVELS);
    let count = close.clone().sum().into_scalar::<f32>() * (2 * DIRECTION_LEVELS) as f32;
    (narrow.clone() * narrow * close).sum() / count.max(1.0)
}

/// The mean of `1 - cos` between the predicted and the target vector of the
/// [`DIRECTION_LEVELS`] narrowest levels, over the masked cells where the target is not zero
/// (tensors `[n, 20, H, W]` in normalised units, mask `[n, 1, H, W]`): 0 where every direction
/// is right whatever the magnitude, 1 for directions at right angles, 2 for opposite ones. The
/// planner's robust recipe clips the drift to 1 px, so along a route the direction is what
/// moves a particle.
pub fn direction_loss(pred: Tensor<4>, target: Tensor<4>, mask: Tensor<4>) -> Tensor<1> {
    const EPS2: f32 = 1e-8;
    let [n, _, h, w] = pred.dims();
    let pairs = |t: Tensor<4>| t.narrow(1, 0, 2 * DIRECTION_LEVELS).reshape([n, DIRECTION_LEVELS, 2, h, w]);
    let (p, t) = (pairs(pred), pairs(target));
    let dot = (p.clone() * t.clone()).sum_dim(2);
    let (p2, t2) = ((p.clone() * p).sum_dim(2), (t.clone() * t).sum_dim(2));
    let valid = t2.clone().greater_elem(EPS2).float() * mask.reshape([n, 1, 1, h, w]);
    let cos = dot / (p2.add_scalar(EPS2) * t2.add_scalar(EPS2)).sqrt();
    let count = valid.clone().sum().into_scalar::<f32>();
    (cos.neg().add_scalar(1.0) * valid).sum() / count.max(1.0)
}

/// `[1, 20, 1, 1]`: each level's weight on its two channels, scaled to a mean of 1.
fn channel_weights(w: &[f32; LEVELS], device: &backend::Device) -> Tensor<4> {
    let mean = w.iter().sum::<f32>() / LEVELS as f32;
    let v: Vec<f32> = (0..OUT_CHANNELS).map(|c| w[c / 2] / mean).collect();
    Tensor::from_data(TensorData::new(v, [1, OUT_CHANNELS, 1, 1]), device)
}

/// [`training_loss`] of `model` on `x` (none with `weights.freeze_fields`), plus
/// [`far_head_loss`] when it has a
/// far-field head (whose input is detached, so its loss and the fields' reach different weights
/// and need no relative weight under Adam).
fn total_loss(
    model: &UNet,
    x: Tensor<4>,
    y: Tensor<4>,
    [free, close, goal]: [Tensor<4>; 3],
    kind: Target,
    weights: &LossWeights,
) -> Tensor<1> {
    let out = model.forward_all(x);
    let mut loss = if weights.freeze_fields {
        Tensor::zeros([1], &y.device())
    } else {
        training_loss(out.fields, y, [free.clone(), close], kind, weights)
    };
    if let Some(logits) = out.far_logits {
        loss = loss + far_head_loss(logits, free, goal);
    }
    loss
}

/// A batch's input, target and its three masks (loss, close-goal cells, goal cells) as tensors.
fn tensors(b: &Batch, device: &backend::Device) -> (Tensor<4>, Tensor<4>, [Tensor<4>; 3]) {
    let x = Tensor::from_data(TensorData::new(b.input.clone(), [b.n, 3, SIZE, SIZE]), device);
    let y = Tensor::from_data(TensorData::new(b.target.clone(), [b.n, OUT_CHANNELS, SIZE, SIZE]), device);
    let plane = |v: &[f32]| Tensor::from_data(TensorData::new(v.to_vec(), [b.n, 1, SIZE, SIZE]), device);
    (x, y, [plane(&b.mask), plane(&b.close_mask), plane(&b.goal_mask)])
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Keep only the rows of a CSV log whose first column (step) is <= `step` (after a resume).
fn truncate_log(path: &Path, step: usize) -> Result<(), String> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(());
    };
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let keep = i == 0 || line.split(',').next().and_then(|s| s.parse::<usize>().ok()).is_some_and(|s| s <= step);
        if keep {
            out.push_str(line);
            out.push('\n');
        }
    }
    write_atomic(path, out.as_bytes())
}

fn open_log(path: &Path, header: &str) -> Result<std::fs::File, String> {
    let exists = path.exists();
    let mut f = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if !exists {
        writeln!(f, "{header}").map_err(|e| e.to_string())?;
    }
    Ok(f)
}

/// A network with its Adam state on the autodiff device: one optimiser step at a time.
pub struct Trainer {
    /// The network being trained (autodiff device).
    pub model: UNet,
    /// Adam.
    pub optim: burn::optim::ModuleOptimizer,
    /// What it learns.
    pub target: Target,
    /// Project the weights after every step onto the mirror-equivariant ones
    /// ([`TrainConfig::mirror_equivariant`]).
    pub mirror: bool,
    /// What the loss weighs ([`TrainConfig::loss_weights`]).
    pub loss_weights: LossWeights,
    device: backend::Device,
}

impl Trainer {
    /// A fresh network initialised from `seed`, with a fresh Adam.
    pub fn new(config: &UNetConfig, seed: u64, target: Target) -> Trainer {
        let device = backend::train_device();
        device.seed(seed);
        Trainer {
            model: UNet::new(config, &device),
            optim: AdamConfig::new().init(),
            target,
            mirror: false,
            loss_weights: LossWeights::default(),
            device,
        }
    }

    /// Keep the weights mirror-equivariant from now on (projects them at once).
    pub fn mirror_equivariant(mut self) -> Result<Trainer, String> {
        if let Some(why) = mirror::unsupported(&self.model.config()) {
            return Err(format!("--mirror-equivariant: {why}"));
        }
        self.model = mirror::project(self.model);
        self.mirror = true;
        Ok(self)
    }

    /// One Adam step on `batch` at learning rate `lr`; returns the batch loss before the step.
    pub fn step(&mut self, batch: &Batch, lr: f64) -> f32 {
        let (x, y, m) = tensors(batch, &self.device);
        let loss = total_loss(&self.model, x, y, m, self.target, &self.loss_weights);
        let loss_v = loss.clone().into_scalar::<f32>();
        let grads = GradientsParams::from_grads(loss.backward(), &self.model);
        self.model = self.optim.step(lr, self.model.clone(), grads);
        if self.mirror {
            self.model = mirror::project(self.model.clone());
        }
        loss_v
    }

    /// The training loss on `batch` without a step.
    pub fn loss(&self, batch: &Batch) -> f32 {
        let device = backend::device();
        let (x, y, m) = tensors(batch, &device);
        total_loss(&self.model.valid(), x, y, m, self.target, &self.loss_weights).into_scalar::<f32>()
    }

    /// The current network as an inference field.
    pub fn field(&self) -> LearnedField {
        LearnedField::new_for(self.model.valid(), backend::device(), self.target)
    }
}

/// A run's files in its directory.
struct RunFiles {
    state: PathBuf,
    ckpt: PathBuf,
    optim: PathBuf,
    loss: PathBuf,
    val: PathBuf,
    plot: PathBuf,
}

impl RunFiles {
    fn in_dir(dir: &Path) -> RunFiles {
        RunFiles {
            state: dir.join("state.json"),
            ckpt: dir.join("ckpt.bpk"),
            optim: dir.join("optim.bin"),
            loss: dir.join("loss.csv"),
            val: dir.join("val.csv"),
            plot: dir.join("loss.png"),
        }
    }
}

/// 64-bit FNV-1a: a fingerprint of the optimiser file, so a resume notices a foreign one.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Stage 1, fresh run: a network initialised from the seed (or warm-started from
/// `config.init`), a fresh Adam, empty logs.
fn start_fresh(config: &TrainConfig, files: &RunFiles, device: &backend::Device) -> Result<(Trainer, TrainState), String> {
    for p in [&files.loss, &files.val] {
        let _ = std::fs::remove_file(p);
    }
    device.seed(config.seed);
    let mut model = UNet::new(&config.unet, device);
    if let Some(init) = &config.init {
        let bytes = std::fs::read(init).map_err(|e| format!("--init {}: {e}", init.display()))?;
        let of_file = weights::config_of(&bytes).map_err(|e| format!("--init {}: {e}", init.display()))?;
        let (file, run) = (of_file.down_kernel, config.unet.down_kernel);
        if file != run {
            let hint = if file == UNetConfig::mirror().down_kernel { "add --mirror-equivariant" } else { "drop --mirror-equivariant" };
            return Err(format!(
                "--init {}: its down-sampling is {file} x {file}, this run's network has {run} x {run} ({hint})",
                init.display()
            ));
        }
        // The GroupNorm groups leave every shape alone, so a mismatch would load and compute otherwise.
        let (file, run) = (of_file.groups, config.unet.groups);
        if file != run {
            return Err(format!("--init {}: its GroupNorms have {file} groups, this run's network has {run}", init.display()));
        }
        // A head the file has and this run's network lacks would be dropped without a word.
        let run = &config.unet;
        if of_file.far_head && !run.far_head {
            return Err(format!("--init {}: it has a far-field head, which this run's network lacks (give --far-head)", init.display()));
        }
        let fresh = weights::load_warm_start(&mut model, &bytes).map_err(|e| format!("--init {}: {e}", init.display()))?;
        eprintln!("warm start from {} ({} tensors kept their initialisation)", init.display(), fresh.len());
    }
    let mut trainer = Trainer {
        model,
        optim: AdamConfig::new().init(),
        target: config.target,
        mirror: false,
        loss_weights: config.loss_weights(),
        device: device.clone(),
    };
    if config.mirror_equivariant {
        trainer = trainer.mirror_equivariant()?;
    }
    Ok((trainer, TrainState { step: 0, elapsed_secs: 0.0, config: config.clone(), optim_fnv: None }))
}

/// Stage 1, resumed run: the checkpoint's network, Adam state and step, after checking that
/// they belong to this command (same configuration but for `steps`, a step count within
/// `steps`, weights of the configured shape, the optimiser file the checkpoint wrote).
fn resume(config: &TrainConfig, files: &RunFiles, device: &backend::Device) -> Result<(Trainer, TrainState), String> {
    let at = |p: &Path, e: &dyn std::fmt::Display| format!("--resume: {}: {e}", p.display());
    let text = std::fs::read_to_string(&files.state).map_err(|e| at(&files.state, &e))?;
    let state: TrainState = serde_json::from_str(&text).map_err(|e| at(&files.state, &e))?;
    let mut cfg = state.config.clone();
    // A resumed run may be extended or shortened (more or fewer steps); nothing else may change.
    cfg.steps = config.steps;
    if cfg != *config {
        return Err(format!(
            "--resume: the checkpoint's configuration differs from this command's:\n  checkpoint {:?}\n  command    {:?}",
            state.config, config
        ));
    }
    if state.step > config.steps {
        return Err(format!(
            "--resume: the checkpoint is at step {}, past --steps {}; pass --steps {} or more",
            state.step, config.steps, state.step
        ));
    }
    let ckpt = std::fs::read(&files.ckpt).map_err(|e| at(&files.ckpt, &e))?;
    let found = weights::config_of(&ckpt).map_err(|e| at(&files.ckpt, &e))?;
    let shape = |c: &UNetConfig| (c.width, c.far_head);
    if shape(&found) != shape(&config.unet) {
        let far = |c: &UNetConfig| if c.far_head { "a far-field head" } else { "no far-field head" };
        return Err(format!(
            "--resume: {} holds a network of width {} ({}), the run is configured for width {} ({})",
            files.ckpt.display(),
            found.width,
            far(&found),
            config.unet.width,
            far(&config.unet)
        ));
    }
    let model = weights::from_bytes(&ckpt, &config.unet, device).map_err(|e| at(&files.ckpt, &e))?;
    let ob = std::fs::read(&files.optim).map_err(|e| at(&files.optim, &e))?;
    if let Some(expected) = state.optim_fnv {
        if fnv1a(&ob) != expected {
            return Err(format!(
                "--resume: {} is not the optimiser state this checkpoint wrote (fingerprint differs)",
                files.optim.display()
            ));
        }
    }
    let optim =
        AdamConfig::new().init().from_bytes(burn::tensor::Bytes::from_bytes_vec(ob)).map_err(|e| at(&files.optim, &format!("{e:?}")))?;
    truncate_log(&files.loss, state.step)?;
    truncate_log(&files.val, state.step)?;
    // A resumed equivariant run's weights are equivariant already (projecting them again
    // changes nothing but rounding); they are projected after every step as before.
    let trainer = Trainer {
        model,
        optim,
        target: config.target,
        mirror: config.mirror_equivariant,
        loss_weights: config.loss_weights(),
        device: device.clone(),
    };
    Ok((trainer, TrainState { config: config.clone(), ..state }))
}

/// Stage 3: write the checkpoint (weights in f32, Adam state, state.json with the optimiser's
/// fingerprint) and redraw the loss plot. Each file is replaced atomically.
fn save_checkpoint(trainer: &Trainer, state: &mut TrainState, files: &RunFiles) -> Result<(), String> {
    weights::save_file(&trainer.model, &files.ckpt, Precision::F32)?;
    let ob = trainer.optim.into_bytes().map_err(|e| format!("optimizer state: {e:?}"))?;
    write_atomic(&files.optim, &ob)?;
    state.optim_fnv = Some(fnv1a(&ob));
    let json = serde_json::to_string_pretty(state).map_err(|e| e.to_string())?;
    write_atomic(&files.state, json.as_bytes())?;
    let _ = plot_loss(&files.loss, &files.val, &files.plot);
    Ok(())
}

/// Stage 2b: validate on the held-out maps, log the row and print a summary line.
fn validate_and_log(
    trainer: &Trainer,
    scenes: &[(Scene, u64)],
    state: &TrainState,
    log: &mut std::fs::File,
    bar: Option<&indicatif::ProgressBar>,
) -> Result<Validation, String> {
    let v = validate(&trainer.field(), scenes);
    let cos = |sep: &str, prec: usize| v.cosine.iter().map(|c| format!("{c:.prec$}")).collect::<Vec<_>>().join(sep);
    writeln!(log, "{},{:.1},{:.6},{:.5},{}", state.step, state.elapsed_secs, v.mse, v.mean_cosine(), cos(",", 5))
        .map_err(|e| e.to_string())?;
    let _ = log.flush();
    let msg = format!("step {} val mse {:.4} cosine {:.4} [{}]", state.step, v.mse, v.mean_cosine(), cos(" ", 3));
    match bar {
        Some(bar) if !bar.is_hidden() => bar.println(msg),
        _ => eprintln!("{msg}"),
    }
    Ok(v)
}

fn progress_bar(steps: usize, at: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(steps as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {per_sec} loss {msg} ETA {eta_precise}")
            .expect("template")
            .progress_chars("=> "),
    );
    bar.set_position(at as u64);
    bar.reset_eta();
    bar
}

/// Set when SIGINT or SIGTERM arrives: the loop checkpoints and stops after the current step.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Install the SIGINT / SIGTERM handler once per process.
fn catch_interrupts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // If another handler is already installed (an embedding program), keep it.
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst));
    });
}

/// Ask a running [`train`] to checkpoint and stop after its current step (what SIGINT does).
pub fn request_stop() {
    INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Train (or resume) a run; see the module documentation. The stages: open the run (fresh or
/// resumed, [`start_fresh`] / [`resume`]), then per step an Adam step on the next batch, the
/// loss log, validation every `val_every` steps, a checkpoint every `ckpt_secs`, at the end of
/// the session's time, on SIGINT / SIGTERM, and at the last step, when the weights are exported.
pub fn train(config: &TrainConfig, opts: &RunOptions) -> Result<TrainReport, String> {
    std::fs::create_dir_all(&opts.dir).map_err(|e| format!("{}: {e}", opts.dir.display()))?;
    catch_interrupts();
    INTERRUPTED.store(false, std::sync::atomic::Ordering::SeqCst);
    let device = backend::train_device();
    let files = RunFiles::in_dir(&opts.dir);
    let (mut trainer, mut state) = if opts.resume { resume(config, &files, &device)? } else { start_fresh(config, &files, &device)? };
    let mut loss_log = open_log(&files.loss, "step,loss,lr,elapsed_secs")?;
    let cos_cols = (0..LEVELS).map(|l| format!("cos{l}")).collect::<Vec<_>>().join(",");
    let mut val_log = open_log(&files.val, &format!("step,elapsed_secs,mse,mean_cosine,{cos_cols}"))?;
    let val_scenes = validation_scenes(config.seed, config.val_maps, config.family_share > 0.0);
    let rx = spawn_loader(config.seed, state.step, config.steps, config.batch, DataMix::of(config), config.target);
    let bar = opts.progress.then(|| progress_bar(config.steps, state.step));

    let session = Instant::now();
    let base_elapsed = state.elapsed_secs;
    let mut last_ckpt = Instant::now();
    let (mut ema, mut last_loss, mut last_val, mut session_steps) = (None::<f32>, f32::NAN, None, 0usize);
    let mut interrupted = false;
    while state.step < config.steps {
        let (k, batch) = rx.recv().map_err(|_| "data thread stopped".to_string())?;
        debug_assert_eq!(k, state.step);
        let lr = config.lr_at(k);
        let loss_v = trainer.step(&batch, lr);
        if !loss_v.is_finite() {
            return Err(format!("loss is not finite at step {k}"));
        }
        state.step += 1;
        session_steps += 1;
        last_loss = loss_v;
        ema = Some(ema.map_or(loss_v, |e| 0.98 * e + 0.02 * loss_v));
        state.elapsed_secs = base_elapsed + session.elapsed().as_secs_f64();
        writeln!(loss_log, "{},{:.6},{:.6e},{:.1}", state.step, loss_v, lr, state.elapsed_secs).map_err(|e| e.to_string())?;
        if let Some(bar) = &bar {
            bar.set_position(state.step as u64);
            bar.set_message(format!("{:.4} (ema {:.4}) lr {:.1e}", loss_v, ema.unwrap_or(loss_v), lr));
        }
        let is_last = state.step == config.steps;
        if (config.val_every > 0 && state.step % config.val_every == 0) || is_last {
            last_val = Some(validate_and_log(&trainer, &val_scenes, &state, &mut val_log, bar.as_ref())?);
        }
        let out_of_time = opts.max_secs.is_some_and(|t| session.elapsed().as_secs_f64() >= t);
        interrupted = INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst);
        if is_last || out_of_time || interrupted || last_ckpt.elapsed().as_secs_f64() >= opts.ckpt_secs {
            let _ = loss_log.flush();
            save_checkpoint(&trainer, &mut state, &files)?;
            last_ckpt = Instant::now();
        }
        if (out_of_time || interrupted) && !is_last {
            break;
        }
    }
    if let Some(bar) = &bar {
        bar.finish();
    }
    let finished = state.step >= config.steps;
    if finished {
        let precision = if opts.f32_out { Precision::F32 } else { Precision::F16 };
        weights::save_file(&trainer.model.valid(), &opts.out, precision)?;
    }
    Ok(TrainReport {
        steps_done: state.step,
        finished,
        interrupted: interrupted && !finished,
        elapsed_secs: state.elapsed_secs,
        secs_per_step: session.elapsed().as_secs_f64() / session_steps.max(1) as f64,
        last_loss,
        validation: last_val,
    })
}

/// Export the checkpoint of a run directory as shipped weights (and redraw its loss plot).
pub fn export(dir: &Path, out: &Path, precision: Precision) -> Result<(), String> {
    let state_path = dir.join("state.json");
    let text = std::fs::read_to_string(&state_path).map_err(|e| format!("{}: {e}", state_path.display()))?;
    let state: TrainState = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", state_path.display()))?;
    let model = weights::load_file(&dir.join("ckpt.bpk"), &state.config.unet, &backend::device())?;
    let _ = plot_loss(&dir.join("loss.csv"), &dir.join("val.csv"), &dir.join("loss.png"));
    weights::save_file(&model, out, precision)
}

// ---------------------------------------------------------------------------------------------
// Plot

fn read_csv(path: &Path) -> Vec<Vec<f64>> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Vec::new();
    };
    text.lines().skip(1).map(|l| l.split(',').filter_map(|v| v.parse().ok()).collect()).collect()
}

/// Loss curve (per step and smoothed, log scale) with the validation MSE, as a PNG.
pub fn plot_loss(loss_csv: &Path, val_csv: &Path, png: &Path) -> Result<(), String> {
    use plotters::prelude::*;
    let rows = read_csv(loss_csv);
    if rows.is_empty() {
        return Ok(());
    }
    let pts: Vec<(f64, f64)> = rows.iter().filter(|r| r.len() >= 2 && r[1] > 0.0).map(|r| (r[0], r[1])).collect();
    // Bias-corrected exponential moving average (like Adam's first moment).
    let mut smooth = Vec::with_capacity(pts.len());
    let (mut e, mut w) = (0.0, 0.0);
    for &(s, l) in &pts {
        e = 0.98 * e + 0.02 * l;
        w = 0.98 * w + 0.02;
        smooth.push((s, e / w));
    }
    let val: Vec<(f64, f64)> = read_csv(val_csv).iter().filter(|r| r.len() >= 3 && r[2] > 0.0).map(|r| (r[0], r[2])).collect();
    let xmax = pts.last().map_or(1.0, |p| p.0).max(1.0);
    let ymin = pts.iter().chain(&val).map(|p| p.1).fold(f64::INFINITY, f64::min).max(1e-6) * 0.8;
    let ymax = pts.iter().chain(&val).map(|p| p.1).fold(0.0, f64::max) * 1.2;
    let root = BitMapBackend::new(png, (900, 540)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption("heatplan U-net: masked MSE over free cells (per-level normalised score)", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..xmax, (ymin..ymax.max(ymin * 2.0)).log_scale())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("step")
        .y_desc("loss")
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.3}"))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new(pts.iter().copied(), RGBColor(180, 200, 235)))
        .map_err(|e| e.to_string())?
        .label("train (per step)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(180, 200, 235)));
    chart
        .draw_series(LineSeries::new(smooth, BLUE.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label("train (EMA 0.98)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if !val.is_empty() {
        chart
            .draw_series(LineSeries::new(val.iter().copied(), RED.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label("validation (held-out maps)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        chart.draw_series(val.iter().map(|&p| Circle::new(p, 3, RED.filled()))).map_err(|e| e.to_string())?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw().map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}
