//! Shared pieces of the subcommands: loading scenarios, choosing fields, sampler flags.

pub mod bench;
pub mod charts;
pub mod draw;
pub mod eval;
pub mod import;
pub mod plan;
pub mod render;
pub mod table;
pub mod train;

use std::path::{Path, PathBuf};

use heatplan::io::scenario::{self, Scenario, MAX_SCENARIO_BYTES};
use heatplan::learned::fields::{analytic_field, FieldKind};
use heatplan::method::map::{Grid, Scene};
use heatplan::method::score::ScoreGrid;
use heatplan::params::{OnCollision, SamplerParams, Scale, MAX_ITERS_PER_LEVEL, MAX_PARTICLES, MAX_PARTICLE_ITERS};

/// Sampler flags; every default is the paper's (`docs/method.md` §7).
#[derive(clap::Args, Clone, Debug)]
pub struct SamplerArgs {
    /// Collision rule: `stop` (the paper's) or `reject`.
    #[arg(long, default_value = "stop")]
    pub on_collision: OnCollision,
    /// Robustness option: clip each iteration's drift to this many px (default: no clip).
    #[arg(long, value_name = "PX", allow_negative_numbers = true)]
    pub drift_clip: Option<f32>,
    /// Robustness option: clip each axis of the drift (x and y) to the drift clip instead of its
    /// length, for mazes and corridors along the axes (needs a drift clip, e.g. --robust).
    #[arg(long)]
    pub drift_clip_per_axis: bool,
    /// Robustness option: refuse moves that end closer than PX to an obstacle while closing in.
    #[arg(long, value_name = "PX", allow_negative_numbers = true)]
    pub wall_margin: Option<f32>,
    /// Robustness option: push of this strength out of the insulating rim (a wall and frame
    /// treatment; default: none, the score is zero there as in the paper).
    #[arg(long, value_name = "STRENGTH", allow_negative_numbers = true)]
    pub wall_push: Option<f32>,
    /// This project's robust recipe: --drift-clip 1 --wall-push 1 --k2 0.6 (explicit flags win).
    #[arg(long)]
    pub robust: bool,
    /// The Gaussian-diffusion baseline's plain Langevin update (Algorithm 2): eps 0.06, k1 1,
    /// k2 0, drift gain 1/2, final denoising step (explicit flags win).
    #[arg(long, conflicts_with = "robust")]
    pub langevin: bool,
    /// After the last iteration, move to Tweedie's denoised estimate x + sigma_1^2 s (on with
    /// --langevin; `--final-denoise false` turns it off).
    #[arg(long, value_name = "BOOL", num_args = 0..=1, default_missing_value = "true")]
    pub final_denoise: Option<bool>,
    /// Step size eps (default 0.0008, the paper's; 0.06 with --langevin).
    #[arg(long, allow_negative_numbers = true)]
    pub eps: Option<f32>,
    /// Drift exponent k1 (default 0.6, the paper's; 1 with --langevin).
    #[arg(long, allow_negative_numbers = true)]
    pub k1: Option<f32>,
    /// Noise exponent k2 (default 0.4, the paper's; 0.6 with --robust, 0 with --langevin).
    #[arg(long, allow_negative_numbers = true)]
    pub k2: Option<f32>,
    /// Iterations per level (default 100, the paper's; at most 10000, on a map larger than
    /// 64 x 64 after its size scale).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole::<usize>)]
    pub iters_per_level: Option<usize>,
    /// Undo steps that leave |x|, |y| <= BOUND (normalised units, in (0, 1]; default 0.99).
    #[arg(long, allow_negative_numbers = true)]
    pub bound: Option<f32>,
}

impl SamplerArgs {
    /// The flags given on the command line other than --on-collision (for the modes that use
    /// no sampler flag but the collision rule, which refuse them).
    pub fn given(&self) -> Vec<&'static str> {
        let flags = [
            ("--drift-clip", self.drift_clip.is_some()),
            ("--drift-clip-per-axis", self.drift_clip_per_axis),
            ("--wall-margin", self.wall_margin.is_some()),
            ("--wall-push", self.wall_push.is_some()),
            ("--robust", self.robust),
            ("--langevin", self.langevin),
            ("--final-denoise", self.final_denoise.is_some()),
            ("--eps", self.eps.is_some()),
            ("--k1", self.k1.is_some()),
            ("--k2", self.k2.is_some()),
            ("--iters-per-level", self.iters_per_level.is_some()),
            ("--bound", self.bound.is_some()),
        ];
        flags.into_iter().filter(|f| f.1).map(|f| f.0).collect()
    }

    /// The sampler parameters of the flags, checked: an out-of-range value is an error naming
    /// its flag.
    pub fn params(&self) -> Result<SamplerParams, String> {
        let base = if self.robust {
            SamplerParams::robust(self.on_collision)
        } else if self.langevin {
            SamplerParams::langevin(self.on_collision)
        } else {
            SamplerParams { on_collision: self.on_collision, ..SamplerParams::default() }
        };
        let params = SamplerParams {
            iters_per_level: self.iters_per_level.unwrap_or(base.iters_per_level),
            bound: self.bound.unwrap_or(base.bound),
            eps: self.eps.unwrap_or(base.eps),
            k1: self.k1.unwrap_or(base.k1),
            k2: self.k2.unwrap_or(base.k2),
            final_denoise: self.final_denoise.unwrap_or(base.final_denoise),
            drift_clip_px: self.drift_clip.or(base.drift_clip_px),
            drift_clip_per_axis: self.drift_clip_per_axis || base.drift_clip_per_axis,
            wall_margin_px: self.wall_margin.or(base.wall_margin_px),
            wall_push: self.wall_push.or(base.wall_push),
            ..base
        };
        heatplan::method::sampler::check_params(&params).map_err(|e| {
            let flag = match e.param {
                "iters_per_level" => "--iters-per-level",
                "drift_clip_px" => "--drift-clip",
                "drift_clip_per_axis" => "--drift-clip-per-axis",
                "wall_margin_px" => "--wall-margin",
                "wall_push" => "--wall-push",
                "drift_gain" => "--langevin",
                "eps" => "--eps",
                "k1" => "--k1",
                "k2" => "--k2",
                "bound" => "--bound",
                other => other,
            };
            format!("{flag}: {}", e.message)
        })?;
        Ok(params)
    }
}

/// A particle-count flag (`--particles`, `--samples`) must be in 1..=MAX_PARTICLES.
pub fn check_count(flag: &str, n: usize) -> Result<usize, String> {
    if (1..=MAX_PARTICLES).contains(&n) {
        Ok(n)
    } else {
        Err(format!("{flag}: must be in 1..={MAX_PARTICLES} (params::MAX_PARTICLES), got {n}"))
    }
}

/// The value parser of a whole-number flag: a negative, fractional or oversized value is
/// refused with a message that clap prints after the flag's name (`invalid value '-1' for
/// '--particles <N>': must not be negative ...`). Give the flag `allow_negative_numbers` too, so
/// that `-1` reaches this parser instead of being read as a flag.
pub fn whole<T: std::str::FromStr>(s: &str) -> Result<T, String> {
    let t = s.trim();
    if t.starts_with('-') {
        return Err("must not be negative (a whole number: 0, 1, 2, ...)".into());
    }
    t.parse::<T>().map_err(|_| {
        if !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) {
            "too large".to_string()
        } else {
            "not a whole number (0, 1, 2, ...)".to_string()
        }
    })
}

/// The work of one run, bounded before it starts: the iterations per level on a map of `grid`
/// (a map larger than the paper's runs more, [`SamplerParams::for_scale`]) at most
/// [`MAX_ITERS_PER_LEVEL`], and `particles` x its iterations at most [`MAX_PARTICLE_ITERS`].
/// `what` names the run (a file, a setting) and `flag` the particle count's flag.
pub fn check_run_size(what: &str, flag: &str, particles: usize, params: &SamplerParams, grid: Grid) -> Result<(), String> {
    let scale = Scale::of(grid.width, grid.height);
    let run = params.for_scale(scale);
    if run.iters_per_level > MAX_ITERS_PER_LEVEL {
        return Err(format!(
            "{what}: --iters-per-level {} runs {} iterations per level on this {grid} map ({:.2} x for its size); at most {MAX_ITERS_PER_LEVEL} (params::MAX_ITERS_PER_LEVEL)",
            params.iters_per_level, run.iters_per_level, scale.s
        ));
    }
    let work = particles.saturating_mul(run.total_iters());
    if work > MAX_PARTICLE_ITERS {
        return Err(format!(
            "{what}: {flag} {particles} x {} iterations = {work} particle-iterations; at most {MAX_PARTICLE_ITERS} (params::MAX_PARTICLE_ITERS): give fewer {flag} or --iters-per-level",
            run.total_iters()
        ));
    }
    Ok(())
}

/// Text from files printed with its control characters escaped (one rule for every front end).
pub use heatplan::io::scenario::escape_controls;

/// An output path of this run, checked before the run ([`heatplan::files::check_output`]: not
/// a link, a device, a directory or one of `inputs`); an error names the flag.
pub fn check_output(flag: &str, path: &Path, inputs: &[&Path]) -> Result<(), String> {
    heatplan::files::check_output(path, inputs).map_err(|e| format!("{flag}: {}", escape_controls(&e)))
}

/// The picture format of an output path (by its extension), checked before the run.
pub fn image_format(flag: &str, path: &Path) -> Result<image::ImageFormat, String> {
    match image::ImageFormat::from_path(path) {
        Ok(f) if f.writing_enabled() => Ok(f),
        _ => Err(format!("{flag} {}: not a picture file heatplan writes (give a .png)", escape_controls(&path.display().to_string()))),
    }
}

/// An output picture ([`check_output`] and [`image_format`]), checked before the run.
pub fn check_picture(flag: &str, path: &Path, inputs: &[&Path]) -> Result<image::ImageFormat, String> {
    let format = image_format(flag, path)?;
    check_output(flag, path, inputs)?;
    Ok(format)
}

/// Write a picture whole or not at all ([`heatplan::files::write_atomic`]).
pub fn write_picture(path: &Path, img: &image::RgbImage, format: image::ImageFormat) -> Result<(), String> {
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, format).map_err(|e| format!("{}: cannot encode the picture: {e}", path.display()))?;
    heatplan::files::write_atomic(path, bytes.get_ref())
}

/// Refuse flags that the chosen mode does not read: `given` lists (flag, was it given).
pub fn refuse_unused(mode: &str, given: &[(&str, bool)]) -> Result<(), String> {
    let unused: Vec<&str> = given.iter().filter(|g| g.1).map(|g| g.0).collect();
    match unused.as_slice() {
        [] => Ok(()),
        [one] => Err(format!("{one}: not used {mode}")),
        many => Err(format!("{}: not used {mode}", many.join(", "))),
    }
}

/// Read and validate a scenario file through the library's one validation path
/// ([`scenario::load`]); every error starts with the file name, warnings go to stderr.
pub fn load_scenario(path: &str) -> Result<(Scenario, Scene), String> {
    load_scenario_with(path, None)
}

/// [`load_scenario`] with the robot radius of `--radius` instead of the file's: the file is
/// validated with that radius (a version 1 file becomes version 2, which it is a subset of).
pub fn load_scenario_with(path: &str, radius: Option<usize>) -> Result<(Scenario, Scene), String> {
    if let Some(r) = radius {
        check_radius(r)?;
    }
    // Read at most one byte past the limit: a huge file (or /dev/zero) is refused, not read.
    let bytes =
        heatplan::files::read_at_most(Path::new(path), MAX_SCENARIO_BYTES as u64).map_err(|e| format!("{path}: cannot read: {e}"))?;
    let loaded = match radius {
        None => scenario::load(&bytes),
        Some(r) => scenario::parse_bytes(&bytes).and_then(|mut sc| {
            sc.version = Some(sc.version().max(2));
            sc.radius = Some(r);
            let (scene, warnings) = sc.to_scene()?;
            Ok(scenario::Loaded { scenario: sc, scene, warnings })
        }),
    }
    .map_err(|e| format!("{path}: {}", escape_controls(&e.to_string())))?;
    for w in &loaded.warnings {
        eprintln!("warning: {path}: {}", escape_controls(w));
    }
    Ok((loaded.scenario, loaded.scene))
}

/// `--radius` must be in 0..=MAX_RADIUS cells.
pub fn check_radius(r: usize) -> Result<usize, String> {
    if r <= heatplan::params::MAX_RADIUS {
        Ok(r)
    } else {
        Err(format!("--radius: must be at most {} cells, got {r}", heatplan::params::MAX_RADIUS))
    }
}

/// The network of a `--weights` file, trained on `target`: the file is read up to
/// [`heatplan::params::MAX_WEIGHTS_BYTES`] and checked against the network (its shapes, its
/// metadata and the field it was trained on) before use; an error names the file.
pub fn network_file(path: &Path, target: heatplan::learned::model::Target) -> Result<heatplan::learned::model::LearnedField, String> {
    let shown = format!("--weights {}", escape_controls(&path.display().to_string()));
    let bytes = heatplan::learned::model::weights::read_file(path).map_err(|e| format!("{shown}: {e}"))?;
    heatplan::learned::model::LearnedField::from_bytes_for(&bytes, target).map_err(|e| format!("{shown}: {e}"))
}

/// Which network a learned field runs (`plan` and `eval`).
#[derive(clap::Args)]
pub struct NetworkArgs {
    /// Weights of the learned field (default: the embedded `pretrained/` weights).
    #[arg(long, value_name = "FILE.bpk")]
    pub weights: Option<PathBuf>,
    /// Run the network without its far-field head (`model::far`): the U-net's own fields
    /// everywhere, far from the goals too.
    #[arg(long)]
    pub no_far_head: bool,
}

impl NetworkArgs {
    /// The field source of `kind` with these options.
    pub fn source(&self, kind: FieldKind) -> Result<FieldSource, String> {
        FieldSource::with_weights(kind, self.weights.as_deref())?.without_far_head(self.no_far_head)
    }

    /// The flags given (for a mode that reads none of them).
    pub fn given(&self) -> Vec<(&'static str, bool)> {
        vec![("--weights", self.weights.is_some()), ("--no-far-head", self.no_far_head)]
    }
}

/// Computes the score fields of scenes for one field kind (the learned model is loaded once).
pub struct FieldSource {
    kind: FieldKind,
    learned: Option<heatplan::learned::model::LearnedField>,
    /// The resampling note was printed.
    told: std::cell::Cell<bool>,
}

impl FieldSource {
    /// A learned field from a weight file instead of the embedded weights (an error for the
    /// analytic fields, which have none).
    pub fn with_weights(kind: FieldKind, weights: Option<&Path>) -> Result<FieldSource, String> {
        let learned = match (kind.network(), weights) {
            (None, Some(_)) => return Err(format!("--weights: the {} field has no weights (use a learned field)", kind.name())),
            (None, None) => None,
            (Some(t), None) => {
                Some(heatplan::learned::model::LearnedField::pretrained_for(t).map_err(|e| format!("{} field: {e}", kind.name()))?)
            }
            (Some(t), Some(path)) => Some(network_file(path, t)?),
        };
        Ok(FieldSource { kind, learned, told: std::cell::Cell::new(false) })
    }

    /// The network without its far-field head if `drop` (an error for a network without
    /// one).
    pub fn without_far_head(self, drop: bool) -> Result<FieldSource, String> {
        if !drop {
            return Ok(self);
        }
        match self.learned {
            Some(net) if net.model().config().far_head => Ok(FieldSource { learned: Some(net.without_far_head()), ..self }),
            Some(_) => Err("--no-far-head: this network has no far-field head".into()),
            None => Err(format!("--no-far-head: the {} field has no network", self.kind.name())),
        }
    }

    /// What a report says of the network behind a learned field (None for the analytic fields):
    /// its file (`weights`, None for the embedded one), the layer of its goal markers and its
    /// far-field head.
    pub fn network_report(&self, weights: Option<&Path>) -> Option<NetworkReport> {
        let config = self.learned.as_ref()?.model().config();
        Some(NetworkReport {
            weights: weights.map(|p| p.display().to_string()),
            goal_layer: config.goal_layer.name().into(),
            far_head: config.far_head,
        })
    }

    /// The fields of a scene; the learned field sees only the image rendered with `seed` (a map
    /// of another size than 64 x 64 pooled to 64, which is said on stderr once per source).
    pub fn fields(&self, scene: &Scene, seed: u64) -> ScoreGrid {
        match &self.learned {
            Some(model) => {
                let out = heatplan::learned::fields::learned(model, scene, seed);
                if let Some(r) = out.resampling {
                    if !self.told.replace(true) {
                        eprintln!("{}", resampling_note(self.kind, scene, &r));
                    }
                }
                out.field
            }
            None => analytic_field(self.kind, scene).expect("analytic field"),
        }
    }
}

/// The network of a learned field as a report records it (`FieldSource::network_report`).
#[derive(serde::Serialize)]
pub struct NetworkReport {
    /// The weight file (None: the embedded `pretrained/` weights).
    pub weights: Option<String>,
    /// Where the goal markers were drawn in its images.
    pub goal_layer: String,
    /// It takes its far field from its far-field head (`model::far`).
    pub far_head: bool,
}

impl NetworkReport {
    /// One line for the text report: `network WEIGHTS  goal layer L[  far-field head]`.
    pub fn describe(&self) -> String {
        let weights = self.weights.as_deref().map_or("(embedded)".to_string(), escape_controls);
        let mut line = format!("network {weights}  goal layer {}", self.goal_layer);
        if self.far_head {
            line += "  far-field head";
        }
        line
    }
}

/// What the learned field did with a map of another size.
pub fn resampling_note(kind: FieldKind, scene: &Scene, r: &heatplan::learned::fields::Resampling) -> String {
    format!(
        "note: the {} field was trained on 64 x 64 maps: this {} map was pooled to 64 cells on its longer side ({:.2} cells per network pixel); {:.1}% of its free cells lie under obstacle pixels there and are invisible to the network (the exact field uses the map as it is)",
        kind.name(),
        scene.map.grid(),
        r.factor,
        100.0 * r.free_closed
    )
}

/// A progress bar on stderr (indicatif hides it when stderr is not a terminal).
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
