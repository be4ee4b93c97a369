//! The training data: random maps drawn from `(seed, batch index)` alone, rendered, with the
//! targets and the loss masks the losses read ([`make_batch`]), and the background thread that
//! generates batches ahead of the optimiser.

use std::sync::mpsc;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::config::TrainConfig;
use crate::learned::expert;
use crate::learned::families;
use crate::learned::generate;
use crate::learned::model::unet::OUT_CHANNELS;
pub use crate::learned::model::Target;
use crate::learned::render;
use crate::method::heat;
use crate::method::map::{Map, Scene};
use crate::params::CELLS;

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
pub(super) fn mix(a: u64, b: u64) -> u64 {
    use crate::seed::{splitmix, GOLDEN};
    splitmix((a.wrapping_mul(GOLDEN) ^ b.wrapping_add(0xD1B5_4A32_D192_ED03)).wrapping_sub(GOLDEN))
}

/// Salt of the training stream; validation uses a different one, so they never share maps.
const TRAIN_SALT: u64 = 0x7472_6169_6e00_0001;
pub(super) const VAL_SALT: u64 = 0x7661_6c69_6400_0002;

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
            None => crate::learned::fields::solved_field(scene).to_sigma_scaled(),
            Some(cap) => far_field_target(scene, cap),
        },
        Target::Gaussian => crate::learned::fields::gaussian_field(scene).to_sigma_scaled(),
        Target::Bc => expert::expert_target(scene, mix(render_seed, 0xbc)),
    };
    let mask = match kind {
        Target::Gaussian => vec![1.0; CELLS],
        Target::Heat | Target::Bc => scene.map.insulators().iter().map(|&i| if i { 0.0 } else { 1.0 }).collect(),
    };
    Example { input, target, mask }
}

/// The planner's exact field as a training target (sigma-scaled, 20 planes): the solved score
/// where the heat is resolved, and the heat kernel's far-field limit `-(d / sigma^2) grad d`
/// where it is not ([`crate::learned::fields::field_of`], `docs/method.md` §4a). The far field grows with the
/// geodesic distance d (to d / sigma_i, sigma-scaled: 60 at the narrowest level across a
/// winding 64 x 64 map), so its cells are capped at `cap` times the level's output scale
/// ([`Target::output_scale`]); the direction is kept. The solved cells are left as they are.
pub fn far_field_target(scene: &Scene, cap: f32) -> Vec<f32> {
    let (map, goals) = (&scene.map, &scene.goals);
    let levels = heat::solve(map, goals);
    let solved = crate::method::score::score_fields(map, &levels);
    let mut field = solved.clone();
    crate::method::geodesic::complete(map, goals, &levels, &mut field); // = crate::learned::fields::field_of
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
/// a few px, and particles settle there, outside both goals' success radii: a direction loss
/// that counts every cell alike lost rich-043 (three goals 11.7 px apart).
pub fn close_goal_cells(scene: &Scene, mask: &[f32], close: Option<f32>) -> Vec<f32> {
    let mut out = vec![0.0; mask.len()];
    let Some(r) = close else {
        return out;
    };
    let goals = &scene.goals;
    let crowded: Vec<[f32; 2]> = goals
        .iter()
        .enumerate()
        .filter(|(i, g)| goals.iter().enumerate().any(|(j, h)| *i != j && crate::method::map::dist(**g, *h) < r))
        .map(|(_, g)| *g)
        .collect();
    let grid = scene.map.grid();
    for (c, o) in out.iter_mut().enumerate() {
        let p = grid.centre(c);
        if mask[c] > 0.0 && crowded.iter().any(|g| crate::method::map::dist(p, *g) < r) {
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
            let d = scene.goals.iter().map(|g| crate::method::map::dist(grid.centre(c), *g)).fold(f32::INFINITY, f32::min);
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
pub(super) fn spawn_loader(seed: u64, start: usize, end: usize, n: usize, mix_: DataMix, kind: Target) -> mpsc::Receiver<(usize, Batch)> {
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
