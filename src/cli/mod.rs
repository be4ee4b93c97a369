//! Shared pieces of the subcommands: loading scenarios, choosing fields, sampler flags.

pub mod bench;
pub mod draw;
pub mod eval;
pub mod plan;
pub mod render;
pub mod train;

use heatplan::fields::{analytic_field, FieldKind};
use heatplan::map::Scene;
use heatplan::params::{OnCollision, SamplerParams};
use heatplan::scenario::{self, Scenario};
use heatplan::score::ScoreGrid;

/// Sampler flags; every default is the paper's (SPEC section 7).
#[derive(clap::Args, Clone, Debug)]
pub struct SamplerArgs {
    /// Collision rule: `stop` (the paper's) or `reject`.
    #[arg(long, default_value = "stop")]
    pub on_collision: OnCollision,
    /// Robustness option: clip each iteration's drift to this many px (default: no clip).
    #[arg(long, value_name = "PX")]
    pub drift_clip: Option<f32>,
    /// Shorthand for the robust settings: `--drift-clip 1` (keeps --on-collision).
    #[arg(long)]
    pub robust: bool,
    /// Step size eps.
    #[arg(long, default_value_t = 0.0008)]
    pub eps: f32,
    /// Drift exponent k1.
    #[arg(long, default_value_t = 0.6)]
    pub k1: f32,
    /// Noise exponent k2.
    #[arg(long, default_value_t = 0.4)]
    pub k2: f32,
    /// Iterations per level.
    #[arg(long, default_value_t = 100)]
    pub iters_per_level: usize,
    /// Undo steps that leave |x| <= BOUND (normalised units).
    #[arg(long, default_value_t = 0.99)]
    pub bound: f32,
}

impl SamplerArgs {
    pub fn params(&self) -> SamplerParams {
        SamplerParams {
            iters_per_level: self.iters_per_level,
            eps: self.eps,
            k1: self.k1,
            k2: self.k2,
            on_collision: self.on_collision,
            drift_clip_px: self.drift_clip.or(if self.robust { Some(1.0) } else { None }),
            bound: self.bound,
        }
    }
}

/// Read and validate a scenario file; warnings go to stderr.
pub fn load_scenario(path: &str) -> Result<(Scenario, Scene), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: cannot read: {e}"))?;
    let sc = scenario::parse(&text).map_err(|e| format!("{path}: {e}"))?;
    let (scene, warnings) = sc.to_scene().map_err(|e| format!("{path}: {e}"))?;
    for w in warnings {
        eprintln!("warning: {path}: {w}");
    }
    Ok((sc, scene))
}

/// Computes the score fields of scenes for one field kind (the learned model is loaded once).
pub struct FieldSource {
    kind: FieldKind,
    learned: Option<heatplan::model::LearnedField>,
}

impl FieldSource {
    pub fn new(kind: FieldKind) -> Result<FieldSource, String> {
        let learned = match kind {
            FieldKind::Learned => Some(heatplan::model::LearnedField::pretrained().map_err(|e| format!("learned field: {e}"))?),
            _ => None,
        };
        Ok(FieldSource { kind, learned })
    }

    pub fn kind(&self) -> FieldKind {
        self.kind
    }

    /// The fields of a scene; the learned field sees only the image rendered with `seed`.
    pub fn fields(&self, scene: &Scene, seed: u64) -> ScoreGrid {
        match &self.learned {
            Some(model) => model.fields(&heatplan::render::render(scene, seed)),
            None => analytic_field(self.kind, scene).expect("analytic field"),
        }
    }
}

/// A progress bar on stderr (hidden when stderr is not a terminal-friendly target is fine).
pub fn progress(len: u64, msg: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} {elapsed_precise} eta {eta}")
            .expect("template")
            .progress_chars("=> "),
    );
    pb.set_message(msg.to_string());
    pb
}
