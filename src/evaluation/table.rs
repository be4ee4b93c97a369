//! The paper's Table 1 (`docs/method.md` §9): every method on the same episodes, with the same
//! particles, the same collision rule and the same metrics. [`run_table`] is the protocol's
//! loop, for the CLI's `eval --table` and for the tests.
//!
//! Methods: behaviour cloning, Gaussian diffusion, Gaussian diffusion + RRT* (each also on the
//! analytic Gaussian kernel of the true goals, to separate the kernel from the network's error),
//! and the heat kernel (learned from the image; exact from the map, the upper bound) with the
//! paper's sampler and with this project's robust one. Every method of an episode starts its
//! particles from the same positions (drawn from the episode's seed).

use std::time::Instant;

use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::Serialize;

use crate::evaluation::baselines::{bc, gaussian, rrt::RrtParams, Rollout};
use crate::evaluation::eval::{episode, mix_seed, planning_field, summarise, Episode, Suite, Summary};
use crate::learned::generate::Setting;
use crate::learned::model::LearnedField;
use crate::learned::render;
use crate::method::map::Scene;
use crate::method::metrics::RunMetrics;
use crate::method::sampler::{initial_positions, Sampler};
use crate::method::score::ScoreGrid;
use crate::params::{OnCollision, SamplerParams};

/// A row of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Behaviour cloning (Algorithm 1).
    Bc,
    /// Gaussian diffusion (Algorithm 2).
    Gaussian,
    /// Gaussian diffusion for the goal, RRT* for the motion (Algorithm 3).
    GaussianRrt,
    /// Gaussian diffusion on the analytic Gaussian kernel of the true goals (no network): what
    /// the kernel itself does, without the U-net's error.
    GaussianAnalytic,
    /// Gaussian + RRT* on the analytic kernel.
    GaussianRrtAnalytic,
    /// The heat kernel learned from the image, the paper's sampler.
    HeatLearned,
    /// The heat kernel learned from the image, this project's robust sampler.
    HeatLearnedRobust,
    /// The exact heat kernel solved from the map (upper bound), the paper's sampler.
    HeatExact,
    /// The exact heat kernel, the robust sampler.
    HeatExactRobust,
}

impl Method {
    /// Every method, in the table's order.
    pub const ALL: [Method; 9] = [
        Method::Bc,
        Method::Gaussian,
        Method::GaussianRrt,
        Method::GaussianAnalytic,
        Method::GaussianRrtAnalytic,
        Method::HeatLearned,
        Method::HeatLearnedRobust,
        Method::HeatExact,
        Method::HeatExactRobust,
    ];

    /// Label for tables and charts.
    pub fn label(self) -> &'static str {
        match self {
            Method::Bc => "BC",
            Method::Gaussian => "Gaussian diffusion",
            Method::GaussianRrt => "Gaussian diff + RRT*",
            Method::GaussianAnalytic => "Gaussian diffusion, analytic kernel",
            Method::GaussianRrtAnalytic => "Gaussian diff + RRT*, analytic kernel",
            Method::HeatLearned => "heat kernel, learned",
            Method::HeatLearnedRobust => "heat kernel, learned, robust",
            Method::HeatExact => "heat kernel, exact",
            Method::HeatExactRobust => "heat kernel, exact, robust",
        }
    }

    /// What the method reads at inference time.
    pub fn inputs(self) -> &'static str {
        match self {
            Method::Bc | Method::Gaussian | Method::HeatLearned => "image",
            Method::GaussianRrt => "image + obstacle map (RRT*)",
            Method::GaussianAnalytic => "goal positions",
            Method::GaussianRrtAnalytic => "goal positions + obstacle map",
            Method::HeatLearnedRobust => "image + obstacle map (wall push)",
            Method::HeatExact | Method::HeatExactRobust => "goal positions + obstacle map",
        }
    }

    /// Does it use the robust sampler (whose wall push reads the obstacle map)?
    pub fn robust(self) -> bool {
        matches!(self, Method::HeatLearnedRobust | Method::HeatExactRobust)
    }

    /// The paper's Table 1 row for this method: (success %, KL as printed) for uni, multi,
    /// unreachable. The paper's heat-kernel row is its learned model with its sampler.
    pub fn paper(self) -> Option<[(f64, f64); 3]> {
        match self {
            Method::Bc => Some([(100.0, 6.44), (0.0, 13.32), (0.0, 14.83)]),
            Method::Gaussian => Some([(34.23, 10.37), (57.52, 11.91), (30.23, 12.32)]),
            Method::GaussianRrt => Some([(98.81, 6.36), (97.31, 6.34), (50.31, 23.01)]),
            Method::HeatLearned => Some([(98.5, 6.05), (99.98, 6.45), (100.0, 6.46)]),
            _ => None,
        }
    }
}

crate::named_enum!(Method, "method", {
    Bc => "bc",
    Gaussian => "gaussian",
    GaussianRrt => "gaussian-rrt",
    GaussianAnalytic => "gaussian-analytic",
    GaussianRrtAnalytic => "gaussian-rrt-analytic",
    HeatLearned => "heat-learned",
    HeatLearnedRobust => "heat-learned-robust",
    HeatExact => "heat-exact",
    HeatExactRobust => "heat-exact-robust",
});

/// The paper prints its KL without the sign; on our signed scale (floor about -6.48 at
/// N = 100, ceiling +23.03) a printed value at or below the floor's magnitude is negative.
/// Every such value in Table 1 belongs to a row with at least 97% success, which only a
/// negative KL allows.
pub fn paper_kl_signed(printed: f64) -> f64 {
    if printed <= 6.5 {
        -printed
    } else {
        printed
    }
}

/// The three trained networks of the table (all the same U-net architecture).
pub struct Nets {
    /// Heat-kernel score.
    pub heat: LearnedField,
    /// Gaussian-kernel score.
    pub gaussian: LearnedField,
    /// Behaviour-cloning displacement.
    pub bc: LearnedField,
}

/// The table's protocol: particles, collision rule, planner parameters.
#[derive(Clone, Debug, Serialize)]
pub struct Protocol {
    pub particles: usize,
    pub on_collision: OnCollision,
    /// The heat kernel's sampler (the paper's recipe).
    pub heat: SamplerParams,
    /// The heat kernel's robust sampler.
    pub heat_robust: SamplerParams,
    /// The Gaussian baseline's Langevin update (Algorithm 2).
    pub langevin: SamplerParams,
    /// RRT* of the Gaussian + RRT* baseline.
    pub rrt: RrtParams,
}

impl Protocol {
    /// The paper's protocol with `particles` per episode and the given collision rule.
    pub fn new(particles: usize, on_collision: OnCollision) -> Protocol {
        Protocol {
            particles,
            on_collision,
            heat: SamplerParams { on_collision, ..SamplerParams::default() },
            heat_robust: SamplerParams::robust(on_collision),
            langevin: SamplerParams::langevin(on_collision),
            rrt: RrtParams::default(),
        }
    }
}

/// One method on one episode.
#[derive(Clone, Debug, Serialize)]
pub struct MethodRun {
    pub metrics: RunMetrics,
    /// Particles for which RRT* found no path (Gaussian + RRT* only).
    pub failed_plans: usize,
    /// Wall-clock seconds: field (network or solver) plus planning.
    pub secs: f64,
    /// Where the particles went, with their paths, when asked for.
    #[serde(skip)]
    pub trace: Option<Rollout>,
}

/// The starts every method of an episode shares.
pub fn episode_starts(scene: &Scene, protocol: &Protocol, seed: u64) -> Result<Vec<[f32; 2]>, String> {
    initial_positions(&scene.map, &scene.starts, protocol.particles, protocol.heat.bound, &mut StdRng::seed_from_u64(seed))
}

/// Run one method on one episode (recording every particle's path if `record`).
pub fn run_method(method: Method, ep: &Episode, nets: &Nets, protocol: &Protocol, record: bool) -> Result<MethodRun, String> {
    let t0 = Instant::now();
    let scene = &ep.scene;
    // Each network sees the image it was trained on.
    let image = |net: &crate::learned::model::LearnedField| net.input_image(scene, ep.seed);
    // The diffusion methods: the annealed sampler on a field. Sampler::new draws the same
    // starts as episode_starts (same seed, same bound).
    let sampled = |field: ScoreGrid, params: SamplerParams| -> Result<Rollout, String> {
        let field = planning_field(&field, scene, &params);
        let mut sampler = Sampler::new(scene, protocol.particles, params, ep.seed)?;
        if record {
            sampler = sampler.record_paths();
        }
        sampler.run(field.as_ref(), &scene.map);
        Ok(Rollout::of_sampler(&sampler))
    };
    // Gaussian + RRT*: goals from the Gaussian field, then RRT* to each.
    let goal_then_rrt = |field: ScoreGrid| -> Result<Rollout, String> {
        let starts = episode_starts(scene, protocol, ep.seed)?;
        let goals = gaussian::generate_goals(&field, &starts, mix_seed(ep.seed, 1))?;
        Ok(gaussian::plan_to_goals(&scene.map, &starts, &goals, &protocol.rrt, mix_seed(ep.seed, 2), record))
    };
    let rollout = match method {
        Method::HeatExact => sampled(crate::learned::fields::exact_field(scene), protocol.heat)?,
        Method::HeatExactRobust => sampled(crate::learned::fields::exact_field(scene), protocol.heat_robust)?,
        Method::HeatLearned => sampled(nets.heat.fields(&image(&nets.heat)), protocol.heat)?,
        Method::HeatLearnedRobust => sampled(nets.heat.fields(&image(&nets.heat)), protocol.heat_robust)?,
        Method::Gaussian => sampled(nets.gaussian.fields(&image(&nets.gaussian)), protocol.langevin)?,
        Method::GaussianAnalytic => sampled(crate::learned::fields::gaussian_field(scene), protocol.langevin)?,
        Method::GaussianRrt => goal_then_rrt(nets.gaussian.fields(&image(&nets.gaussian)))?,
        Method::GaussianRrtAnalytic => goal_then_rrt(crate::learned::fields::gaussian_field(scene))?,
        Method::Bc => {
            let raw = nets.bc.raw_from_planes(&render::input_planes(&image(&nets.bc)), 1);
            let starts = episode_starts(scene, protocol, ep.seed)?;
            bc::rollout(&scene.map, &bc::displacement_from_raw(&raw), &starts, protocol.on_collision, protocol.heat.bound, record)?
        }
    };
    Ok(MethodRun {
        metrics: rollout.metrics(scene),
        failed_plans: rollout.failed_plans,
        secs: t0.elapsed().as_secs_f64(),
        trace: record.then_some(rollout),
    })
}

/// One cell group of the table: a method on a setting, over all episodes.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    pub method: Method,
    pub setting: Setting,
    #[serde(flatten)]
    pub summary: Summary,
    /// Share of the particles RRT* could not plan for.
    pub failed_plan_rate: f64,
    /// Mean seconds per episode.
    pub secs_per_episode: f64,
    /// Multi-modality: among the episodes with two or more goals in a free component, the share
    /// in which every such goal got at least [`MODE_FLOOR`] of the successful particles.
    pub all_modes_reached: Option<f64>,
}

/// A goal counts as reached by a run when it gets at least this share of its successes.
pub const MODE_FLOOR: f64 = 0.1;

/// Did the run reach every goal that lies in a free component (at least [`MODE_FLOOR`] each)?
/// None when the scene has fewer than two such goals.
pub fn all_modes_reached(m: &RunMetrics) -> Option<bool> {
    let open: Vec<usize> = (0..m.mode_shares.len()).filter(|g| !m.unreachable_goals.contains(g)).collect();
    (open.len() >= 2).then(|| open.iter().all(|&g| m.mode_shares[g] >= MODE_FLOOR))
}

/// Summarise one method's runs on one setting.
pub fn cell(method: Method, setting: Setting, runs: &[MethodRun]) -> Cell {
    let metrics: Vec<RunMetrics> = runs.iter().map(|r| r.metrics.clone()).collect();
    let particles: usize = runs.iter().map(|r| r.metrics.particles).sum();
    Cell {
        method,
        setting,
        summary: summarise(&metrics),
        failed_plan_rate: runs.iter().map(|r| r.failed_plans).sum::<usize>() as f64 / particles.max(1) as f64,
        secs_per_episode: runs.iter().map(|r| r.secs).sum::<f64>() / runs.len().max(1) as f64,
        all_modes_reached: {
            let v: Vec<bool> = runs.iter().filter_map(|r| all_modes_reached(&r.metrics)).collect();
            (!v.is_empty()).then(|| v.iter().filter(|&&b| b).count() as f64 / v.len() as f64)
        },
    }
}

/// Which episodes of a table run keep every particle's path ([`MethodRun::trace`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Record {
    None,
    /// One episode (the CLI's pictured one).
    Episode(usize),
    All,
}

impl Record {
    fn includes(self, e: usize) -> bool {
        match self {
            Record::None => false,
            Record::Episode(k) => k == e,
            Record::All => true,
        }
    }
}

/// What a table run covers: episodes `0..episodes` of each setting for the base seed.
#[derive(Clone, Debug)]
pub struct TableSpec {
    pub settings: Vec<Setting>,
    pub methods: Vec<Method>,
    pub episodes: usize,
    pub seed: u64,
    pub record: Record,
}

/// One setting of a table run: each method's runs, one per episode in order.
pub struct SettingRuns {
    pub setting: Setting,
    /// In the order of [`TableSpec::methods`].
    pub runs: Vec<(Method, Vec<MethodRun>)>,
    /// The recorded episodes (index and episode), as [`TableSpec::record`] asked.
    pub recorded: Vec<(usize, Episode)>,
}

impl SettingRuns {
    /// The table's cells of this setting, one per method.
    pub fn cells(&self) -> Vec<Cell> {
        self.runs.iter().map(|(m, r)| cell(*m, self.setting, r)).collect()
    }
}

/// The Table 1 protocol: every method of the spec on the same episodes of each setting (the
/// same starting particles), `progress(setting, episode)` after each episode.
pub fn run_table(
    spec: &TableSpec,
    nets: &Nets,
    protocol: &Protocol,
    mut progress: impl FnMut(Setting, usize),
) -> Result<Vec<SettingRuns>, String> {
    if spec.episodes == 0 {
        return Err("episodes: must be at least 1".into());
    }
    if let Record::Episode(e) = spec.record {
        if e >= spec.episodes {
            return Err(format!("episode {e} is not among the {} episodes", spec.episodes));
        }
    }
    let mut out = Vec::with_capacity(spec.settings.len());
    for &setting in &spec.settings {
        let mut runs: Vec<Vec<MethodRun>> = vec![Vec::with_capacity(spec.episodes); spec.methods.len()];
        let mut recorded = Vec::new();
        for e in 0..spec.episodes {
            let ep = episode(Suite::Paper(setting), spec.seed, e);
            let record = spec.record.includes(e);
            for (m, &method) in spec.methods.iter().enumerate() {
                runs[m].push(run_method(method, &ep, nets, protocol, record)?);
            }
            if record {
                recorded.push((e, ep));
            }
            progress(setting, e);
        }
        out.push(SettingRuns { setting, runs: spec.methods.iter().copied().zip(runs).collect(), recorded });
    }
    Ok(out)
}
