//! The evaluation protocol (`docs/method.md` §8-§9): episodes of the paper's three settings (uni,
//! multi, unreachable) and of this project's richer distribution, each planned with its own
//! seeded particles and summarised with the paper's metrics.

use std::borrow::Cow;

use serde::Serialize;

use crate::learned::families::{self, Family};
use crate::learned::generate::{self, Setting};
use crate::method::map::Scene;
use crate::method::metrics::{evaluate, RunMetrics};
use crate::method::sampler::Sampler;
use crate::method::score::ScoreGrid;
use crate::params::SamplerParams;

/// Which random maps an evaluation draws its episodes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suite {
    /// The paper's distribution in one of its three settings.
    Paper(Setting),
    /// The richer distribution (discs, strokes, walls with gaps, sealed rooms, 1-4 goals).
    Rich,
    /// One of the map families beyond the paper's (mazes, rooms, serpentines, ...).
    Family(Family),
}

impl Suite {
    pub fn name(self) -> &'static str {
        match self {
            Suite::Paper(s) => s.name(),
            Suite::Rich => "rich",
            Suite::Family(f) => f.name(),
        }
    }
    /// Every family suite, in reporting order.
    pub fn families() -> Vec<Suite> {
        Family::all().map(Suite::Family).collect()
    }
    /// The four suites in reporting order.
    pub fn all() -> [Suite; 4] {
        [Suite::Paper(Setting::Uni), Suite::Paper(Setting::Multi), Suite::Paper(Setting::Unreachable), Suite::Rich]
    }
    /// Every suite: the four of [`Suite::all`], then the families. Its names are the table
    /// `FromStr` reads.
    pub fn every() -> impl Iterator<Item = Suite> {
        Suite::all().into_iter().chain(Suite::families())
    }
}

impl std::str::FromStr for Suite {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Suite::every().find(|suite| suite.name() == s).ok_or_else(|| {
            format!("unknown setting '{s}' (expected one of {})", Suite::every().map(Suite::name).collect::<Vec<_>>().join(", "))
        })
    }
}

pub use crate::seed::mix_seed;

/// One episode of a suite: its scene and the seed of its image and particles.
pub struct Episode {
    pub name: String,
    pub suite: Suite,
    pub scene: Scene,
    pub seed: u64,
}

/// Episode `e` of a suite for the base seed (deterministic; the same episodes for every field).
pub fn episode(suite: Suite, base_seed: u64, e: usize) -> Episode {
    let tag = match suite {
        Suite::Paper(Setting::Uni) => 1,
        Suite::Paper(Setting::Multi) => 2,
        Suite::Paper(Setting::Unreachable) => 3,
        Suite::Rich => 4,
        Suite::Family(f) => 100 + Family::all().position(|g| g == f).unwrap_or(0) as u64,
    };
    let seed = mix_seed(mix_seed(base_seed, tag), e as u64);
    let scene = match suite {
        Suite::Paper(s) => generate::episode(seed, s),
        Suite::Rich => generate::rich_episode(seed),
        Suite::Family(f) => families::episode(seed, f),
    };
    Episode { name: format!("{}-{e:03}", suite.name()), suite, scene, seed }
}

/// The field a run actually plans on: the given one (borrowed), or a copy with the wall
/// treatment if the parameters ask for it.
pub fn planning_field<'a>(field: &'a ScoreGrid, scene: &Scene, params: &SamplerParams) -> Cow<'a, ScoreGrid> {
    match params.wall_push {
        Some(w) => Cow::Owned(field.with_wall_push(&scene.map, w)),
        None => Cow::Borrowed(field),
    }
}

/// Plan one scene on a field (with the wall treatment of `params`) and measure it.
pub fn run_scene(scene: &Scene, field: &ScoreGrid, particles: usize, params: SamplerParams, seed: u64) -> Result<RunMetrics, String> {
    let field = planning_field(field, scene, &params);
    let mut sampler = Sampler::new(scene, particles, params, seed)?;
    sampler.run(field.as_ref(), &scene.map);
    Ok(evaluate(scene, &sampler))
}

/// Averages over runs (success over the runs where it is defined).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub episodes: usize,
    pub success_rate: Option<f64>,
    /// Half-width of the 95% confidence interval of the mean success rate (normal approx.).
    pub success_ci95: Option<f64>,
    pub min_success_rate: Option<f64>,
    pub collision_rate: f64,
    pub refused_moves: u64,
    pub stranded: usize,
    pub kl: f64,
    pub kl_ci95: f64,
}

fn mean_ci(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 { xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, 1.96 * (var / n).sqrt())
}

/// Summarise runs.
pub fn summarise(runs: &[RunMetrics]) -> Summary {
    let succ: Vec<f64> = runs.iter().filter_map(|r| r.success_rate).collect();
    let kls: Vec<f64> = runs.iter().map(|r| r.kl).filter(|k| k.is_finite()).collect();
    let (s_mean, s_ci) = mean_ci(&succ);
    let (kl, kl_ci) = mean_ci(&kls);
    Summary {
        episodes: runs.len(),
        success_rate: (!succ.is_empty()).then_some(s_mean),
        success_ci95: (!succ.is_empty()).then_some(s_ci),
        min_success_rate: succ.iter().cloned().reduce(f64::min),
        collision_rate: runs.iter().map(|r| r.collision_rate).sum::<f64>() / runs.len().max(1) as f64,
        refused_moves: runs.iter().map(|r| r.refused_moves).sum(),
        stranded: runs.iter().map(|r| r.stranded).sum(),
        kl,
        kl_ci95: kl_ci,
    }
}
