//! `heatplan train`: train the score U-net (`docs/method.md` §4, §5, §11).
//!
//! ```text
//! heatplan train [--steps N] [--batch B] [--seed S] [--out pretrained/heat.bpk]
//!                [--run-dir runs/heat] [--resume RUN_DIR] [--lr LR] [--minutes M]
//! ```
//! The checkpoint (weights, Adam state, and the manifest `state.json` written last),
//! `loss.csv`, `val.csv` and `loss.png` go to the run directory; `--resume` continues a run
//! from its last checkpoint with the same data stream, so an interrupted run ends with the same
//! weights as an uninterrupted one. `scripts/train-heat.sh` is the shipped network's recipe.

use std::path::PathBuf;

use heatplan::learned::model::unet::UNetConfig;
use heatplan::learned::model::weights::Precision;
use heatplan::learned::train::{self, RunOptions, TrainConfig};

/// Arguments of `heatplan train`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "The shipped network's recipe is scripts/train-heat.sh (make train): eight runs, each warm-started \
from the one before, every one with --mirror-equivariant --batch 8. Run it again after an interruption: a finished run is \
skipped, an unfinished one resumes. One run by hand:\n  heatplan train --mirror-equivariant --steps 5000 --family-share 0.4 \
--run-dir runs/mine --out runs/mine/final.bpk\n  (interrupted: the same command with --resume runs/mine)")]
pub struct TrainArgs {
    /// Total optimiser steps (the learning-rate schedule spans them; 1 to 1,000,000).
    #[arg(long, default_value_t = 4800)]
    pub steps: usize,
    /// Maps per step (1 to 64; width x batch at most 1024).
    #[arg(long, default_value_t = 8)]
    pub batch: usize,
    /// Seed of the initial weights and of the training data stream.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where the final weights go (burnpack, half precision unless --f32).
    #[arg(long, default_value = "pretrained/heat.bpk")]
    pub out: PathBuf,
    /// Run directory for checkpoints and logs (default: runs/heat, or the --resume directory).
    /// A directory that holds a run is refused unless --resume continues it.
    #[arg(long)]
    pub run_dir: Option<PathBuf>,
    /// Resume from the checkpoint in this run directory (or its state.json), with the same
    /// options (--steps may change).
    #[arg(long, value_name = "CHECKPOINT")]
    pub resume: Option<PathBuf>,
    /// Peak learning rate (Adam; linear warm-up then cosine decay).
    #[arg(long, default_value_t = 2e-3)]
    pub lr: f64,
    /// Warm-up steps.
    #[arg(long, default_value_t = 100)]
    pub warmup: usize,
    /// Stop this session after M minutes (checkpointed; continue with --resume).
    #[arg(long)]
    pub minutes: Option<f64>,
    /// Minutes between checkpoints.
    #[arg(long, default_value_t = 5.0)]
    pub ckpt_minutes: f64,
    /// Validate on the held-out maps every this many steps.
    #[arg(long, default_value_t = 250)]
    pub val_every: usize,
    /// Number of held-out validation maps (1 to 1024).
    #[arg(long, default_value_t = 32)]
    pub val_maps: usize,
    /// Share of maps from the richer distribution (the rest: the paper's three settings).
    #[arg(long, default_value_t = 0.5)]
    pub rich_share: f64,
    /// What the network learns: heat (the insulator heat kernel), gaussian (the plain Gaussian
    /// kernel: the Gaussian-diffusion baseline) or bc (the expert's displacement: behaviour
    /// cloning). The same architecture in all three cases.
    #[arg(long, default_value = "heat")]
    pub target: heatplan::learned::train::Target,
    /// Share of maps from the map families (mazes, rooms, serpentines, spirals, corridors,
    /// strokes, clutter, sealed rooms); the rest split by --rich-share.
    #[arg(long, default_value_t = 0.0)]
    pub family_share: f64,
    /// Share of the training maps shifted by up to --shift-max px (obstacles and goals), so
    /// that goals come as close as 3.5 px to the map's edge (the generators keep them 6.4 px
    /// away).
    #[arg(long, default_value_t = 0.0)]
    pub shift_share: f64,
    /// The largest shift of --shift-share, px (1..=16).
    #[arg(long, default_value_t = heatplan::learned::train::SHIFT_MAX)]
    pub shift_max: i32,
    /// Mirror-equivariant weights: 4 x 4 down-sampling, weights projected after every step, so
    /// that the fields of a left-right mirrored image are the mirrored fields exactly
    /// (`pretrained/MODEL_CARD.md`; the shipped recipe trains every run so).
    #[arg(long)]
    pub mirror_equivariant: bool,
    /// Train on the planner's exact field: where the heat is unresolved, the far-field limit
    /// (the geodesic descent, `docs/method.md` §4a) in place of the solved score's rounding
    /// noise, capped at CAP times the level's output scale. Default: the solved score alone.
    #[arg(long, value_name = "CAP")]
    pub far_field_cap: Option<f32>,
    /// Weights of the ten levels in the training loss, level 0 (the narrowest) first (scaled to
    /// a mean of 1; validation stays unweighted). Default: all levels alike.
    #[arg(long, value_delimiter = ',', value_name = "W0,...,W9", allow_hyphen_values = true)]
    pub level_weights: Option<Vec<f32>>,
    /// Add W times the direction loss of the three narrowest levels (the mean of 1 - cos between
    /// the predicted and the target score, `train::direction_loss`) to the MSE. Default: the
    /// MSE alone.
    #[arg(long, value_name = "W", allow_hyphen_values = true)]
    pub direction_weight: Option<f32>,
    /// The close-goal cells: the free cells within PX of a goal that has another goal within
    /// PX. The direction loss leaves them out (the MSE shapes the field between close goals),
    /// and --close-goal-weight weighs their squared error. Default: none.
    #[arg(long, value_name = "PX")]
    pub close_goals: Option<f32>,
    /// Add W times the mean squared error of the three narrowest levels over the close-goal
    /// cells (`train::close_goal_loss`) to the MSE. Needs --close-goals.
    #[arg(long, value_name = "W", requires = "close_goals", allow_hyphen_values = true)]
    pub close_goal_weight: Option<f32>,
    /// Where the goal markers go in the training images: on-top (over everything, as the
    /// paper pastes its apple) or under-walls (obstacles drawn over them, so that a wall or a
    /// door beside a goal stays visible). The weight file records it. Default: the --init
    /// network's layer (a fine-tune keeps the images it was trained on), else on-top.
    #[arg(long)]
    pub goal_layer: Option<heatplan::learned::render::GoalLayer>,
    /// U-net base width: a multiple of 8 (the GroupNorm groups) up to 64; with
    /// --mirror-equivariant a multiple of 16.
    #[arg(long, default_value_t = 16)]
    pub width: usize,
    /// Add the far-field head (`model::far`): it reads the insulators and the goals from the
    /// image, and the learned field takes its far field along the routes they leave.
    #[arg(long)]
    pub far_head: bool,
    /// Train the far-field head alone: no fields' loss, so the --init network's fields stay as
    /// they were, bit for bit. Needs --far-head and --init.
    #[arg(long, requires_all = ["far_head", "init"])]
    pub freeze_fields: bool,
    /// Warm start from these weights (e.g. pretrained/heat.bpk; a U-net's weights load into one
    /// with --far-head, whose head starts from its initialisation).
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Write f32 weights instead of f16.
    #[arg(long)]
    pub f32: bool,
    /// Only export the run directory's checkpoint to --out (no training).
    #[arg(long)]
    pub export: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Run `heatplan train`.
pub fn run(args: &TrainArgs) -> Result<(), String> {
    let (dir, resume) = run_dir(args)?;
    let precision = if args.f32 { Precision::F32 } else { Precision::F16 };
    if args.export {
        train::export(&dir, &args.out, precision)?;
        eprintln!("exported {} -> {}", dir.display(), args.out.display());
        return Ok(());
    }
    check_flags(args)?;
    let config = train_config(args)?;
    let opts = RunOptions {
        dir: dir.clone(),
        out: args.out.clone(),
        f32_out: args.f32,
        ckpt_secs: args.ckpt_minutes * 60.0,
        max_secs: args.minutes.map(|m| m * 60.0),
        resume,
        progress: !args.quiet,
        writer: train::Writer::atomic(),
    };
    config.check()?;
    // The backend in the log: a build with another backend trains at another speed (ndarray:
    // about 20x slower than Flex on this machine), and a run's log should say which it was.
    eprintln!(
        "training on the {} backend ({} steps, batch {})",
        heatplan::learned::model::backend::BACKEND_NAME,
        config.steps,
        config.batch
    );
    let report = train::train(&config, &opts)?;
    print_report(&report, &config, args, &dir);
    if report.interrupted {
        std::process::exit(130);
    }
    Ok(())
}

/// The run directory and whether the run resumes: `--run-dir`, else the `--resume` directory
/// (given as the directory or its state.json), else runs/heat.
fn run_dir(args: &TrainArgs) -> Result<(PathBuf, bool), String> {
    let resume_dir = args.resume.as_ref().map(|p| {
        if p.file_name().is_some_and(|n| n == "state.json") {
            p.parent().map(PathBuf::from).unwrap_or_default()
        } else {
            p.clone()
        }
    });
    if let (Some(run), Some(resume)) = (&args.run_dir, &resume_dir) {
        if run != resume {
            return Err(format!("--run-dir {} and --resume {} name different run directories", run.display(), resume.display()));
        }
    }
    let dir = args.run_dir.clone().or(resume_dir.clone()).unwrap_or_else(|| PathBuf::from("runs/heat"));
    Ok((dir, resume_dir.is_some()))
}

/// A finite weight above 0, if given.
fn check_weight(flag: &str, w: Option<f32>) -> Result<(), String> {
    match w {
        Some(w) if !(w.is_finite() && w > 0.0) => Err(format!("{flag} {w}: expected a finite weight above 0")),
        _ => Ok(()),
    }
}

/// The flags' values that [`TrainConfig::check`] does not see: the times, shares, shift, loss
/// weights and the far-field cap.
fn check_flags(args: &TrainArgs) -> Result<(), String> {
    for (flag, m) in [("--ckpt-minutes", Some(args.ckpt_minutes)), ("--minutes", args.minutes)] {
        if let Some(m) = m.filter(|m| !(m.is_finite() && *m > 0.0)) {
            return Err(format!("{flag} {m}: expected a positive number of minutes"));
        }
    }
    if let Some(c) = args.far_field_cap.filter(|c| !(c.is_finite() && *c > 0.0)) {
        return Err(format!("--far-field-cap {c}: expected a positive number"));
    }
    if args.far_field_cap.is_some() && args.target != heatplan::learned::train::Target::Heat {
        return Err("--far-field-cap: only the heat target has a far field".into());
    }
    for (flag, v) in [("--rich-share", args.rich_share), ("--family-share", args.family_share), ("--shift-share", args.shift_share)] {
        if !(0.0..=1.0).contains(&v) {
            return Err(format!("{flag} {v}: a share is between 0 and 1"));
        }
    }
    if !(1..=16).contains(&args.shift_max) {
        return Err(format!("--shift-max {}: expected 1 to 16 px", args.shift_max));
    }
    check_weight("--direction-weight", args.direction_weight)?;
    if let Some(r) = args.close_goals.filter(|r| !(r.is_finite() && *r > 0.0 && *r <= 64.0)) {
        return Err(format!("--close-goals {r}: expected a radius above 0 and at most 64 px"));
    }
    check_weight("--close-goal-weight", args.close_goal_weight)?;
    if args.close_goals.is_some() && args.direction_weight.is_none() && args.close_goal_weight.is_none() {
        return Err("--close-goals: the close-goal cells change the loss only with --direction-weight or --close-goal-weight".into());
    }
    Ok(())
}

/// `--level-weights` as ten finite weights, at least 0 and not all 0.
fn level_weights(args: &TrainArgs) -> Result<Option<[f32; heatplan::params::LEVELS]>, String> {
    match args.level_weights.as_deref() {
        None => Ok(None),
        Some(w) if w.iter().all(|v| v.is_finite() && *v >= 0.0) && w.iter().any(|v| *v > 0.0) => {
            <[f32; heatplan::params::LEVELS]>::try_from(w)
                .map(Some)
                .map_err(|_| format!("--level-weights: expected 10 weights, got {}", w.len()))
        }
        Some(w) => Err(format!("--level-weights {w:?}: weights must be finite, at least 0, and not all 0")),
    }
}

/// The goal markers' layer: `--goal-layer`, else the `--init` network's, else on top.
fn goal_layer(args: &TrainArgs) -> Result<heatplan::learned::render::GoalLayer, String> {
    match (args.goal_layer, &args.init) {
        (Some(layer), _) => Ok(layer),
        (None, Some(init)) => {
            let at = |e: String| format!("--init {}: {e}", init.display());
            Ok(heatplan::learned::model::weights::config_of(&std::fs::read(init).map_err(|e| at(e.to_string()))?).map_err(at)?.goal_layer)
        }
        (None, None) => Ok(heatplan::learned::render::GoalLayer::OnTop),
    }
}

/// The run's configuration from the flags.
fn train_config(args: &TrainArgs) -> Result<TrainConfig, String> {
    Ok(TrainConfig {
        steps: args.steps,
        batch: args.batch,
        seed: args.seed,
        lr: args.lr,
        warmup: args.warmup,
        rich_share: args.rich_share,
        unet: UNetConfig {
            width: args.width,
            far_head: args.far_head,
            goal_layer: goal_layer(args)?,
            ..if args.mirror_equivariant { UNetConfig::mirror() } else { UNetConfig::default() }
        },
        mirror_equivariant: args.mirror_equivariant,
        far_field_cap: args.far_field_cap,
        family_share: args.family_share,
        shift_share: args.shift_share,
        shift_max: args.shift_max,
        level_weights: level_weights(args)?,
        direction_weight: args.direction_weight,
        close_goals: args.close_goals,
        close_goal_weight: args.close_goal_weight,
        freeze_fields: args.freeze_fields,
        init: args.init.clone(),
        val_maps: args.val_maps,
        val_every: args.val_every,
        target: args.target,
        ..TrainConfig::default()
    })
}

/// What the session did, on stderr, with the command that continues an unfinished run.
fn print_report(report: &train::TrainReport, config: &TrainConfig, args: &TrainArgs, dir: &std::path::Path) {
    // A resumed run that had nothing left to do took no step, so it has no loss of its own.
    let session = if report.last_loss.is_finite() {
        format!("{:.2} s/step this session, last loss {:.5}", report.secs_per_step, report.last_loss)
    } else {
        "no step this session".into()
    };
    let done = if report.finished { "finished" } else { "paused at" };
    eprintln!("{done} {} / {} steps, {:.1} min in all, {session}", report.steps_done, config.steps, report.elapsed_secs / 60.0);
    if let Some(v) = &report.validation {
        let cos: Vec<String> = v.cosine.iter().map(|c| format!("{c:.3}")).collect();
        eprintln!("validation: mse {:.5} on {} maps, cosine per level [{}], mean {:.4}", v.mse, v.maps, cos.join(", "), v.mean_cosine());
    }
    let resume = format!("heatplan train --resume {} --steps {} ...(same options)", dir.display(), config.steps);
    if report.finished {
        eprintln!("weights written to {}", args.out.display());
    } else if report.interrupted {
        eprintln!("interrupted: checkpoint written at step {}; continue with: {resume}", report.steps_done);
    } else {
        eprintln!("continue with: {resume}");
    }
}
