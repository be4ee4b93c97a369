//! Every number of the method in one place (`docs/method.md` §2-§4, §7, §8).
//!
//! Pixel coordinates: x to the right, y down, origin at the top-left corner;
//! cell (i, j) covers [i, i+1) x [j, j+1). Normalised units: 1 unit = 32 px,
//! centred on the map, so px = 32 * (u + 1).

/// Side of the paper's square map in cells: the network's input and the generated maps'
/// size. Maps of other sizes ([`MIN_SIDE`]..=[`MAX_SIDE`]) use the same method through a
/// [`Scale`].
pub const SIZE: usize = 64;
/// Number of cells of one paper-size map.
pub const CELLS: usize = SIZE * SIZE;
/// Pixels per normalised unit on the paper's map.
pub const PX_PER_UNIT: f32 = 32.0;
/// Smallest side of a map, in cells.
pub const MIN_SIDE: usize = 16;
/// Largest side of a map, in cells.
pub const MAX_SIDE: usize = 512;
/// Width of the insulating frame around the map, in cells.
pub const FRAME: usize = 2;
/// The paper's robot radius in cells: obstacles are dilated by one cell (a 3 x 3 dilation) to
/// form insulators (`docs/method.md` §2).
pub const DILATION: usize = 1;
/// Largest robot radius, in cells.
pub const MAX_RADIUS: usize = 8;
/// Minimum distance of a goal or an initial particle from an obstacle, in px.
pub const CLEARANCE_PX: f32 = 3.0;

/// Number of noise levels T.
pub const LEVELS: usize = 10;
/// Level i runs `2 n_i^2` explicit steps of dt = 1/4; its free-space std is n_i px.
pub const LEVEL_N: [usize; LEVELS] = [5, 8, 12, 17, 23, 31, 40, 52, 67, 85];
/// The weight std is clamped at half the image.
pub const SIGMA_CLAMP: f32 = 32.0;
/// Probability floor before the log (`docs/method.md` §4).
pub const LOG_FLOOR: f32 = 1e-9;
/// The learned field's far-field head (`docs/method.md` §11, [`crate::learned::model::far`]): a level's
/// score becomes the far-field limit along the route the head's insulators allow wherever that
/// route to the nearest goal it reads is longer than this many times the level's std. In free
/// space a Gaussian falls to 1e-4 of its peak ([`crate::method::geodesic::RESOLVED`]) at 4.3 std; along
/// a maze's corridors the heat falls sooner (dead ends take their share), and with the exact
/// insulators and goals the mazes with loops planned 99.40% from 2.5 to 3.5 and 98.62% (the
/// network alone) at 4.3 (`docs/experiments.md`, the far-field head).
pub const FAR_ROUTE_SIGMAS: f32 = 3.0;
/// The `exact-neumann` field (`docs/method.md` §4b) differentiates every level with the
/// zero normal gradient of the walls ([`crate::method::score::neumann_differences`]); the levels from
/// this one (0-based) up are smoothed over free cells only ([`crate::method::score::free_blur`]), the
/// ones below it with the paper's blur. The narrowest level keeps the paper's blur, whose dip
/// beside walls keeps its peak at a goal near a wall: the Neumann heat kernel of a goal a few
/// px from a wall peaks at the wall (the wall mirrors the source, and with sigma_0 = 5 px the
/// two peaks merge), in a corner up to 6 px from the goal, outside the success radius.
pub const FREE_BLUR_FROM_LEVEL: usize = 1;

/// The method's lengths on a map of any size (`docs/method.md` §2a). A map whose longer side
/// is L cells is read as the paper's 64 x 64 map magnified by s = L / 64: level i's std is
/// round(s n_i) px (so its heat time grows as s^2 and sigma keeps its ratio to the map), one
/// normalised unit is 32 s px, and the success radius is 5 s px. The sampler works in normalised
/// units, so its step sizes scale with the map and a run crosses any map in the same number of
/// iterations, except that the robust recipe's drift clip is a length in cells, so a map of
/// scale s > 1 runs s times as many iterations per level ([`SamplerParams::for_scale`]). What
/// does not scale is what is measured in cells: the robot radius, the frame, the 3 px start
/// clearance and the drift clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// The magnification s = L / 64.
    pub s: f32,
    n: [usize; LEVELS],
}

impl Scale {
    /// The paper's 64 x 64 map: s = 1.
    pub const PAPER: Scale = Scale { s: 1.0, n: LEVEL_N };

    /// The scale of a `width` x `height` map.
    pub fn of(width: usize, height: usize) -> Scale {
        let longer = width.max(height);
        if longer == SIZE {
            return Scale::PAPER;
        }
        let s = longer as f32 / SIZE as f32;
        Scale { s, n: LEVEL_N.map(|n| ((n as f32 * s).round() as usize).max(1)) }
    }
    /// Level i's free-space std in whole px, round(s n_i).
    pub fn level_n(&self, i: usize) -> usize {
        self.n[i]
    }
    /// Explicit steps of level `i` (0-based): 2 n_i^2.
    pub fn level_steps(&self, i: usize) -> usize {
        2 * self.n[i] * self.n[i]
    }
    /// Heat time k_i = steps / 4.
    pub fn heat_time(&self, i: usize) -> f32 {
        self.level_steps(i) as f32 / 4.0
    }
    /// Free-space Gaussian std sqrt(2 k_i) = n_i, in px.
    pub fn sigma_px(&self, i: usize) -> f32 {
        self.n[i] as f32
    }
    /// Clamped weight std sigma'_i = min(sigma_i, 32 s), in px; lambda = sigma'^2.
    pub fn weight_sigma_px(&self, i: usize) -> f32 {
        self.sigma_px(i).min(SIGMA_CLAMP * self.s)
    }
    /// lambda(t_i) = sigma'_i^2, px^2.
    pub fn lambda(&self, i: usize) -> f32 {
        let w = self.weight_sigma_px(i);
        w * w
    }
    /// Pixels per normalised unit, 32 s.
    pub fn px_per_unit(&self) -> f32 {
        PX_PER_UNIT * self.s
    }
    /// Success radius around a goal, 5 s px.
    pub fn success_radius_px(&self) -> f32 {
        SUCCESS_RADIUS_PX * self.s
    }
    /// Goals closer than this may merge into one peak ([`GOALS_MERGE_PX`] s px).
    pub fn goals_merge_px(&self) -> f32 {
        GOALS_MERGE_PX * self.s
    }
}

/// Explicit steps of level `i` on the paper's map.
pub fn level_steps(i: usize) -> usize {
    Scale::PAPER.level_steps(i)
}
/// Heat time k_i on the paper's map.
pub fn heat_time(i: usize) -> f32 {
    Scale::PAPER.heat_time(i)
}
/// Free-space std of level i on the paper's map, n_i px.
pub fn sigma_px(i: usize) -> f32 {
    Scale::PAPER.sigma_px(i)
}
/// Clamped weight std on the paper's map, min(n_i, 32) px.
pub fn weight_sigma_px(i: usize) -> f32 {
    Scale::PAPER.weight_sigma_px(i)
}
/// lambda(t_i) on the paper's map.
pub fn lambda(i: usize) -> f32 {
    Scale::PAPER.lambda(i)
}

// Limits of one run: the same for the CLI, the scenario files and the page (the page reads
// them from the wasm API).

/// Largest particle count of one run. 100,000 particles x 1,000 iterations plan in seconds
/// natively and keep the page's memory in the tens of MB; more is refused, not truncated.
pub const MAX_PARTICLES: usize = 100_000;
/// Largest number of iterations per level (100 in the paper): 10 levels x 10,000 iterations
/// bound the length of a run.
pub const MAX_ITERS_PER_LEVEL: usize = 10_000;
/// Largest number of goals of one scene (the exact field takes any; see [`TRAINED_MAX_GOALS`]).
pub const MAX_GOALS: usize = 16;
/// The network was trained on maps with at most this many goals: more only warn.
pub const TRAINED_MAX_GOALS: usize = 4;

/// Success radius around a goal, px (0.1563 normalised).
pub const SUCCESS_RADIUS_PX: f32 = 5.0;

/// Two goals in sight of each other and closer than this (px on the paper's map, scaled with
/// the map: [`Scale::goals_merge_px`]) are warned about: at the narrowest level (std 5 px) their
/// peaks all but merge, and particles may settle between them, outside both success radii. Measured
/// on the map families (README, "What the worst episodes are made of"): every episode in which
/// the exact field plans under 95% has two goals 10 to 14 px apart.
pub const GOALS_MERGE_PX: f32 = 14.0;
/// Std of the goal normals of the KL estimator, normalised units.
pub const KL_STD: f32 = 0.1563;

/// Convert a pixel coordinate on the paper's map to normalised units (see
/// [`crate::method::map::Grid::to_unit`] for any size).
pub fn px_to_unit(px: f32) -> f32 {
    px / PX_PER_UNIT - 1.0
}
/// Convert a normalised coordinate on the paper's map to pixels.
pub fn unit_to_px(u: f32) -> f32 {
    (u + 1.0) * PX_PER_UNIT
}

/// What happens when a particle's move would enter an obstacle (`docs/method.md` §7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OnCollision {
    /// The paper's table: the particle stays where it is for the rest of the run.
    Stop,
    /// The move is refused; the particle stays for that iteration and goes on.
    Reject,
}

crate::named_enum!(OnCollision, "collision rule", { Stop => "stop", Reject => "reject" });

/// Annealed Langevin sampler parameters (`docs/method.md` §7). `Default` is the paper's recipe.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SamplerParams {
    /// Iterations per level (100 in the paper) on a map of the paper's size; a map of scale
    /// s > 1 runs s times as many ([`SamplerParams::for_scale`]).
    pub iters_per_level: usize,
    /// Step size eps (0.0008).
    pub eps: f32,
    /// Drift exponent k1 (0.6).
    pub k1: f32,
    /// Noise exponent k2 (0.4); the noise scale is alpha^((k1 + k2) / 2).
    pub k2: f32,
    /// Factor on the drift, `gain * alpha^k1 * s` (1 in the heat-kernel recipe; 1/2 in the
    /// plain Langevin update of the Gaussian baseline, [`SamplerParams::langevin`]).
    #[serde(default = "one")]
    pub drift_gain: f32,
    /// Collision rule.
    pub on_collision: OnCollision,
    /// Robustness option: clip the drift of one iteration to this length in px (cells; the
    /// same on every map size; None = paper).
    pub drift_clip_px: Option<f32>,
    /// Robustness option: clip each axis of the drift to `drift_clip_px` instead of its length
    /// (a step then moves at most one clip length along x and along y). In a corridor along an
    /// axis, the score across it (the walls' repulsion, the rim's push) does not shorten the
    /// step along it: `docs/method.md` §7 (false = the clip of the length).
    #[serde(default)]
    pub drift_clip_per_axis: bool,
    /// Robustness option: refuse (without counting a collision) a move that would end closer
    /// than this many px to an obstacle, unless it moves away from it (None = paper).
    pub wall_margin_px: Option<f32>,
    /// Robustness option (a treatment of walls and the frame): in the insulating rim (insulator
    /// cells that are not obstacles: the dilation and the frame's inner ring) the score is
    /// replaced by a push of this strength (grad log u per px) pointing into free space
    /// (None = paper: the score is zero there).
    pub wall_push: Option<f32>,
    /// After the last iteration, move each particle to Tweedie's denoised estimate
    /// `x + sigma_1^2 s_1(x)` (the usual last step of score-based samplers; on by default in
    /// [`SamplerParams::langevin`], whose plain update otherwise ends with the particles spread
    /// as N(goal, sigma_1 = 5 px), most of them outside the 5 px success radius).
    #[serde(default)]
    pub final_denoise: bool,
    /// Robustness option: the |x| bound (normalised) beyond which a step is undone (0.99 in the
    /// reference).
    pub bound: f32,
}

fn one() -> f32 {
    1.0
}

impl Default for SamplerParams {
    fn default() -> Self {
        SamplerParams {
            iters_per_level: 100,
            eps: 0.0008,
            k1: 0.6,
            k2: 0.4,
            drift_gain: 1.0,
            on_collision: OnCollision::Stop,
            drift_clip_px: None,
            drift_clip_per_axis: false,
            wall_margin_px: None,
            wall_push: None,
            final_denoise: false,
            bound: 0.99,
        }
    }
}

impl SamplerParams {
    /// This project's robust recipe: the paper's, plus a 1 px drift clip, a unit push out of
    /// the insulating rim and less noise (k2 = 0.6, noise alpha^0.6 instead of alpha^0.5).
    /// The README's ablation shows what each part does.
    pub fn robust(on_collision: OnCollision) -> Self {
        SamplerParams { on_collision, drift_clip_px: Some(1.0), wall_push: Some(1.0), k2: 0.6, ..Default::default() }
    }
    /// The plain Langevin update of the paper's Gaussian-diffusion baseline (Algorithm 2):
    /// `x <- x + eps_i/2 s + sqrt(eps_i) z` (k1 = 1, k2 = 0, gain 1/2) with [`LANGEVIN_EPS`]
    /// annealed as in the heat recipe, on the same ten levels and 100 iterations each, then the
    /// final denoising step.
    pub fn langevin(on_collision: OnCollision) -> Self {
        SamplerParams { eps: LANGEVIN_EPS, k1: 1.0, k2: 0.0, drift_gain: 0.5, final_denoise: true, on_collision, ..Default::default() }
    }
    /// Step size of level `i` (0-based): alpha_i = eps * lambda_i / lambda_T, in normalised units
    /// (the ratio is the same on every map size, [`Scale`]).
    pub fn alpha(&self, i: usize) -> f32 {
        self.eps * lambda(i) / lambda(LEVELS - 1)
    }
    /// The parameters of a run on a map of scale `scale` ([`Scale`], `docs/method.md` §2a):
    /// `iters_per_level` times max(1, s), rounded. Steps are in normalised units, but the drift
    /// clip is a length in cells, so on a larger map the particles need more iterations to
    /// cover the same route.
    pub fn for_scale(&self, scale: Scale) -> SamplerParams {
        let k = scale.s.max(1.0);
        SamplerParams { iters_per_level: (self.iters_per_level as f32 * k).round() as usize, ..*self }
    }
    /// Total iterations of a run.
    pub fn total_iters(&self) -> usize {
        self.iters_per_level * LEVELS
    }
}

// ---------------------------------------------------------------------------------------------
// Baselines (`docs/method.md` §9, paper appendix B)

/// Behaviour cloning: the expert's step along its shortest path, px.
pub const BC_STEP_PX: f32 = 1.0;
/// Behaviour cloning: steps of a rollout (Algorithm 1's N): long enough for the longest
/// shortest path of a 64 x 64 map at one px per step.
pub const BC_STEPS: usize = 200;
/// Gaussian diffusion (Algorithm 2): the step size eps of `x <- x + eps_i/2 s + sqrt(eps_i) z`,
/// annealed as in the heat recipe (`eps_i = eps * lambda_i / lambda_T`). The update samples its
/// kernel only if each level mixes within its 100 iterations: at the last level the pull toward
/// a goal contracts by `eps_1 / (2 sigma_1^2)` per iteration (normalised units), 3% with 0.06,
/// e^-3 over the level. With the heat recipe's 0.0008 it is 0.04% and the particles barely
/// move (`tests/baselines.rs` checks that 0.06 samples N(goal, sigma_1^2)).
pub const LANGEVIN_EPS: f32 = 0.06;

// ---------------------------------------------------------------------------------------------
// Bounds of the command line's counts and files: a value past one is refused before any work,
// with a message that names the limit.

/// Largest work of one run: particles x iterations (the ten levels' iterations after the map's
/// size scale, [`SamplerParams::for_scale`]). 100,000 particles x the paper's 1,000 iterations;
/// a plan that keeps every path holds 8 bytes per particle-iteration, so this bounds its memory
/// to under 1 GB.
pub const MAX_PARTICLE_ITERS: usize = 100_000_000;
/// Largest number of random episodes per setting of one evaluation (the paper's protocol runs
/// 100; every episode's metrics are kept for the report).
pub const MAX_EPISODES: usize = 100_000;
/// Largest weight file read (the shipped files are about 1.1 MB, a full-precision checkpoint
/// of the same network twice that): a larger file, or a device such as `/dev/zero`, is refused
/// after reading one byte past this.
pub const MAX_WEIGHTS_BYTES: usize = 64 * 1024 * 1024;
/// Widest network (base width, the stem's channels) a weight file may hold: four times the
/// shipped width of 16, sixteen times its parameters (about 8 M, 32 MB in f32).
pub const MAX_NETWORK_WIDTH: usize = 64;

// ---------------------------------------------------------------------------------------------
// Training bounds (`heatplan train`; [`crate::learned::train::TrainConfig::check`])

/// The most optimiser steps of a run (the shipped recipe's longest run takes 5,000).
pub const TRAIN_STEPS_MAX: usize = 1_000_000;
/// The widest U-net training builds (the shipped network: 16).
pub const TRAIN_WIDTH_MAX: usize = 64;
/// The most maps per step (the shipped recipe: 8).
pub const TRAIN_BATCH_MAX: usize = 64;
/// The largest width x batch of a step, whose activations grow with both (the shipped recipe:
/// 16 x 8 = 128).
pub const TRAIN_WIDTH_X_BATCH_MAX: usize = 1024;
/// The most held-out validation maps (the default: 32).
pub const TRAIN_VAL_MAPS_MAX: usize = 1024;

// Limits of the files a run reads: map files, ROS YAML, scenario files. Each is checked before
// the work starts, and a refused file's message names the limit.

/// Largest side, in px or characters, of a map file that is imported at all.
pub const IMPORT_MAX_SIDE: usize = 8192;
/// Largest number of pixels of a map image that is decoded (64 M).
pub const IMPORT_MAX_PIXELS: u64 = 64 << 20;
/// Sides of an imported map after resampling, in cells: the planner's map sizes.
pub const IMPORT_OUT_SIDES: std::ops::RangeInclusive<usize> = MIN_SIDE..=MAX_SIDE;
/// Largest map file (image or `.map`) read, in bytes (256 MiB).
pub const MAX_MAP_FILE_BYTES: u64 = 256 << 20;
/// Largest ROS map YAML read, in bytes (the real ones are a few hundred bytes).
pub const MAX_MAP_YAML_BYTES: u64 = 64 << 10;
/// Largest number of YAML events (scalars, starts and ends of lists and maps) of a ROS map
/// YAML: a map_server file has about 30. Aliases are refused outright (map_server files never
/// use them), so the tree built is never larger than the text.
pub const MAX_YAML_EVENTS: usize = 4096;
/// Deepest nesting of lists and maps in a ROS map YAML (map_server files nest 2 levels).
pub const MAX_YAML_DEPTH: usize = 16;
/// Largest scenario file, in bytes (a file with a full 64 x 64 mask is about 5 KB, a 512 x 512
/// mask as rows about 270 KB).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;
