//! Field sources: which score field a run plans on, and how it is computed for a scene.
//!
//! The exact insulator heat kernel's field is assembled here from its parts: the heat
//! ([`crate::method::heat`]), its score ([`crate::method::score`]) and the far field ([`crate::method::geodesic`]). The
//! plain Gaussian kernel is computed from the goals alone; the learned field reads the rendered
//! image alone (see [`crate::learned::model`]).

use crate::method::geodesic;
use crate::method::heat::{self, HeatLevels};
use crate::method::map::{Grid, Map, Scene};
use crate::method::score::{self, bilinear, ScoreGrid};
use crate::params::{LEVELS, SIZE};

/// The score fields a planner can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldKind {
    /// The insulator heat kernel solved from the map (the upper bound).
    Exact,
    /// The same heat kernel with the Neumann score, the zero normal gradient of the walls
    /// (`docs/method.md` §4b): for corridors two free cells wide, where the paper's score
    /// shuttles particles across the corridor instead of along it.
    #[serde(rename = "exact-neumann")]
    ExactNeumann,
    /// The U-net's prediction from the rendered image alone.
    Learned,
    /// The analytic Gaussian kernel at the goals, blind to obstacles (the baseline's kernel).
    Gaussian,
    /// The Gaussian-diffusion baseline's U-net: the plain Gaussian kernel learned from the
    /// image alone (`pretrained/gaussian.bpk`).
    #[serde(rename = "learned-gaussian")]
    LearnedGaussian,
}

crate::named_enum!(FieldKind, "field", {
    Exact => "exact",
    ExactNeumann => "exact-neumann",
    Learned => "learned",
    Gaussian => "gaussian",
    LearnedGaussian => "learned-gaussian",
});

impl FieldKind {
    /// Is the field taken from the exact heat kernel (which the session solves first and keeps
    /// for drawing)?
    pub fn uses_heat(self) -> bool {
        matches!(self, FieldKind::Exact | FieldKind::ExactNeumann)
    }

    /// The network behind a learned field.
    pub fn network(self) -> Option<crate::learned::model::Target> {
        match self {
            FieldKind::Learned => Some(crate::learned::model::Target::Heat),
            FieldKind::LearnedGaussian => Some(crate::learned::model::Target::Gaussian),
            FieldKind::Exact | FieldKind::ExactNeumann | FieldKind::Gaussian => None,
        }
    }
}

/// Fields that need only the scene (no network).
pub fn analytic_field(kind: FieldKind, scene: &Scene) -> Option<ScoreGrid> {
    match kind {
        FieldKind::Exact => Some(exact_field(scene)),
        FieldKind::ExactNeumann => Some(exact_neumann_field(scene)),
        FieldKind::Gaussian => Some(gaussian_field(scene)),
        FieldKind::Learned | FieldKind::LearnedGaussian => None,
    }
}

// ---------------------------------------------------------------------------------------------
// The fields of the scene alone: the heat kernel's (solve, score, far field) and the Gaussian

/// [`exact_field`] with the given solver options.
pub fn exact_field_with(scene: &Scene, opts: &heat::SolverOptions) -> ScoreGrid {
    field_of(&scene.map, &scene.goals, &heat::solve_with(&scene.map, &scene.goals, opts))
}

/// The exact field of solved heat: the score of each level ([`score::score_fields`]), completed by the
/// heat kernel's far-field limit where the heat is below the solver's resolution
/// ([`crate::method::geodesic`], `docs/method.md` §4a).
pub fn field_of(map: &Map, goals: &[[f32; 2]], heat: &HeatLevels) -> ScoreGrid {
    let mut field = score::score_fields(map, heat);
    geodesic::complete(map, goals, heat, &mut field);
    field
}

/// The `exact-neumann` field of solved heat (`docs/method.md` §4b): the Neumann score of every
/// level ([`score::neumann_score_from_heat`]; below
/// [`crate::params::FREE_BLUR_FROM_LEVEL`], of the paper's smoothed heat), completed by the far
/// field as [`field_of`].
pub fn neumann_field_of(map: &Map, goals: &[[f32; 2]], heat: &HeatLevels) -> ScoreGrid {
    let (grid, insulators) = (map.grid(), map.insulators());
    let weight = score::free_weight(grid, insulators);
    let levels = (0..LEVELS)
        .map(|i| {
            let u = heat.smoothed(i);
            if i < crate::params::FREE_BLUR_FROM_LEVEL {
                score::neumann_differences(grid, u, insulators)
            } else {
                score::neumann_differences(grid, &score::renormalised(u, &weight, insulators), insulators)
            }
        })
        .collect();
    let mut field = ScoreGrid::from_levels(grid, levels);
    geodesic::complete(map, goals, heat, &mut field);
    field
}

/// The `exact-neumann` field of a scene ([`neumann_field_of`]).
pub fn exact_neumann_field(scene: &Scene) -> ScoreGrid {
    neumann_field_of(&scene.map, &scene.goals, &heat::solve(&scene.map, &scene.goals))
}

/// The score of the solved heat alone, without the far field: the training target of the
/// shipped weights (`pretrained/MODEL_CARD.md`), kept so that their training reproduces.
pub fn solved_field(scene: &Scene) -> ScoreGrid {
    score::score_fields(&scene.map, &heat::solve(&scene.map, &scene.goals))
}

/// The exact heat-kernel field of a scene: solve, smooth, take the score, complete the far
/// field ([`field_of`]).
pub fn exact_field(scene: &Scene) -> ScoreGrid {
    exact_field_with(scene, &heat::SolverOptions::default())
}

/// The exact field with the heat of the plain explicit loop ([`heat::reference`]) and no far
/// field: the ground truth of the tests and the baseline of the benchmarks.
pub fn exact_field_by_plain_loop(scene: &Scene) -> ScoreGrid {
    score::score_fields(&scene.map, &heat::reference::solve(&scene.map, &scene.goals))
}

/// The plain Gaussian field (no insulators): the analytic score of an equal-weight mixture of
/// isotropic Gaussians of std sigma_i at the goals, evaluated at cell centres. This is the
/// baseline kernel of the paper's "Gaussian diffusion".
pub fn gaussian_field(scene: &Scene) -> ScoreGrid {
    let g = scene.map.grid();
    let scale = g.scale();
    let mut grid = ScoreGrid::zeros(g);
    if scene.goals.is_empty() {
        return grid;
    }
    for i in 0..LEVELS {
        let s2 = scale.sigma_px(i) * scale.sigma_px(i);
        for (c, v) in grid.level_mut(i).iter_mut().enumerate() {
            let p = g.centre(c);
            // Log-sum-exp weights for stability far from every goal.
            let logw: Vec<f32> = scene.goals.iter().map(|g| -((g[0] - p[0]).powi(2) + (g[1] - p[1]).powi(2)) / (2.0 * s2)).collect();
            let m = logw.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
            let (mut num, mut den) = ([0.0f32; 2], 0.0f32);
            for (g, lw) in scene.goals.iter().zip(&logw) {
                let w = (lw - m).exp();
                num[0] += w * (g[0] - p[0]) / s2;
                num[1] += w * (g[1] - p[1]) / s2;
                den += w;
            }
            *v = [num[0] / den, num[1] / den];
        }
    }
    grid
}

// ---------------------------------------------------------------------------------------------
// The learned field on maps of any size

/// How a map of another size was shown to the network, which was trained on 64 x 64 images:
/// the map is pooled to 64 cells on its longer side (a network cell is an obstacle when any map
/// cell under it is, so thin walls stay; a non-square map is padded with obstacle), rendered,
/// and the predicted field is interpolated back (`docs/method.md` §11).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Resampling {
    /// Map cells per network pixel (the longer side / 64).
    pub factor: f32,
    /// Share of the map's free cells that lie under obstacle pixels of the network's image:
    /// corridors the network cannot see.
    pub free_closed: f32,
}

/// A learned field on a scene of any size, and the resampling it took (None at 64 x 64).
#[derive(Clone, Debug)]
pub struct LearnedOnScene {
    pub field: ScoreGrid,
    pub resampling: Option<Resampling>,
}

/// The learned field of a scene from its rendered image alone (the render seed picks the
/// clutter background). Maps of other sizes than 64 x 64 go through [`paper_size_scene`].
pub fn learned(model: &crate::learned::model::LearnedField, scene: &Scene, seed: u64) -> LearnedOnScene {
    let grid = scene.map.grid();
    if grid == Grid::PAPER {
        return LearnedOnScene { field: model.fields(&model.input_image(scene, seed)), resampling: None };
    }
    let (small, resampling) = paper_size_scene(scene);
    let field = model.fields(&model.input_image(&small, seed));
    LearnedOnScene { field: upsample(&field, grid, resampling.factor), resampling: Some(resampling) }
}

/// The scene pooled to the paper's 64 x 64 grid (any-obstacle pooling, padded with obstacle,
/// goals scaled; the paper's radius), and how much free space the pooling closed.
pub fn paper_size_scene(scene: &Scene) -> (Scene, Resampling) {
    let grid = scene.map.grid();
    let f = grid.width.max(grid.height) as f32 / SIZE as f32;
    let obstacles = scene.map.obstacles();
    let span = |i: usize, len: usize| {
        let lo = (i as f32 * f).floor() as usize;
        let hi = (((i + 1) as f32 * f).ceil() as usize).min(len);
        lo..hi
    };
    let small: Vec<bool> = (0..Grid::PAPER.cells())
        .map(|c| {
            let (i, j) = Grid::PAPER.xy(c);
            let (xs, ys) = (span(i, grid.width), span(j, grid.height));
            xs.is_empty() || ys.is_empty() || ys.clone().any(|y| xs.clone().any(|x| obstacles[grid.idx(x, y)]))
        })
        .collect();
    let (mut free, mut closed) = (0usize, 0usize);
    for (c, &o) in obstacles.iter().enumerate() {
        if !o {
            free += 1;
            let p = grid.centre(c);
            let (i, j) = (((p[0] / f) as usize).min(SIZE - 1), ((p[1] / f) as usize).min(SIZE - 1));
            closed += small[Grid::PAPER.idx(i, j)] as usize;
        }
    }
    let goals = scene.goals.iter().map(|g| [g[0] / f, g[1] / f]).collect();
    let small = Scene::new(Map::new(small), goals);
    (small, Resampling { factor: f, free_closed: if free == 0 { 0.0 } else { closed as f32 / free as f32 } })
}

/// A 64 x 64 field brought to `grid` (`factor` map cells per field cell): bilinear in the field's
/// pixels, scores divided by the factor (d log u / d px of the larger map).
pub fn upsample(field: &ScoreGrid, grid: Grid, factor: f32) -> ScoreGrid {
    let small = field.grid();
    let levels = (0..LEVELS)
        .map(|i| {
            (0..grid.cells())
                .map(|c| {
                    let p = grid.centre(c);
                    let s = bilinear(small, field.level(i), [p[0] / factor, p[1] / factor]);
                    [s[0] / factor, s[1] / factor]
                })
                .collect()
        })
        .collect();
    ScoreGrid::from_levels(grid, levels)
}
