//! What defines a training run ([`TrainConfig`]), where a session writes ([`RunOptions`]) and
//! what it reports ([`TrainReport`]), and the bounds a configuration is checked against.

use std::path::PathBuf;

use crate::learned::model::mirror;
use crate::learned::model::unet::UNetConfig;
pub use crate::learned::model::Target;
use crate::params::{LEVELS, TRAIN_BATCH_MAX, TRAIN_STEPS_MAX, TRAIN_VAL_MAPS_MAX, TRAIN_WIDTH_MAX, TRAIN_WIDTH_X_BATCH_MAX};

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
    /// What the network predicts (a checkpoint without the field trained the heat kernel).
    #[serde(default)]
    pub target: Target,
    /// Share of maps from the map families ([`crate::learned::families`]: mazes, rooms, serpentines,
    /// ...); the rest split by `rich_share`. 0 = the paper's and the rich maps alone.
    #[serde(default)]
    pub family_share: f64,
    /// Warm start: initial weights from this file (a U-net's weights load into one with a
    /// far-field head, whose head starts from its initialisation); None = random initialisation.
    #[serde(default)]
    pub init: Option<PathBuf>,
    /// Keep the weights mirror-equivariant ([`crate::learned::model::mirror`]): projected at the
    /// initialisation and after every optimiser step (needs `unet.down_kernel` 4).
    #[serde(default)]
    pub mirror_equivariant: bool,
    /// Train on the planner's exact field ([`far_field_target`](super::far_field_target)): where the heat is unresolved,
    /// the far-field limit ([`crate::method::geodesic`]) instead of the solved score's rounding noise,
    /// its size capped at this many times the level's output scale. None = the solved score
    /// alone. Validation keeps the solved score either way.
    #[serde(default)]
    pub far_field_cap: Option<f32>,
    /// Share of the training maps shifted by a few px ([`shifted`](super::shifted)), so that goals reach the
    /// frame's vicinity, beyond the generators' goal range (a user's goal can be anywhere).
    #[serde(default)]
    pub shift_share: f64,
    /// The largest shift of [`shifted`](super::shifted), px (each axis uniform in -max..=max).
    #[serde(default = "default_shift_max")]
    pub shift_max: i32,
    /// Per-level weights of the training loss (scaled to a mean of 1, so the step size stays
    /// where it was); None = every level alike. Validation is
    /// unweighted either way.
    #[serde(default)]
    pub level_weights: Option<[f32; LEVELS]>,
    /// Weight of the direction loss of the narrowest levels ([`direction_loss`](super::direction_loss)) beside the
    /// MSE; None = the MSE alone.
    #[serde(default)]
    pub direction_weight: Option<f32>,
    /// The close-goal cells ([`close_goal_cells`](super::close_goal_cells)): the free cells within this many px of a
    /// goal that has another goal within it. The direction loss leaves them out, and
    /// [`TrainConfig::close_goal_weight`] weighs their squared error; None = no such cells.
    #[serde(default)]
    pub close_goals: Option<f32>,
    /// Weight of the close-goal loss ([`close_goal_loss`](super::close_goal_loss)) beside the MSE; None = none.
    #[serde(default)]
    pub close_goal_weight: Option<f32>,
    /// Train the far-field head alone ([`crate::learned::model::far`], `unet.far_head`): no fields'
    /// loss, so the U-net's weights stay those of `init` bit for bit.
    #[serde(default)]
    pub freeze_fields: bool,
}

fn default_shift_max() -> i32 {
    SHIFT_MAX
}

impl TrainConfig {
    /// Checks the sizes and counts against their bounds ([`crate::params`]) and the
    /// architecture against what it must hold, before any work or any file: each message names
    /// the flag and the limit.
    pub fn check(&self) -> Result<(), String> {
        let in_range = |flag: &str, v: usize, max: usize| {
            if (1..=max).contains(&v) {
                Ok(())
            } else {
                Err(format!("{flag} {v}: expected 1 to {max}"))
            }
        };
        in_range("--steps", self.steps, TRAIN_STEPS_MAX)?;
        in_range("--batch", self.batch, TRAIN_BATCH_MAX)?;
        in_range("--width", self.unet.width, TRAIN_WIDTH_MAX)?;
        if self.val_maps == 0 {
            return Err(format!("--val-maps 0: validation needs at least 1 held-out map (1 to {TRAIN_VAL_MAPS_MAX})"));
        }
        in_range("--val-maps", self.val_maps, TRAIN_VAL_MAPS_MAX)?;
        let (width, groups) = (self.unet.width, self.unet.groups);
        if groups == 0 || !width.is_multiple_of(groups) {
            return Err(format!("--width {width}: must be a multiple of {groups}, the network's GroupNorm group count"));
        }
        if width * self.batch > TRAIN_WIDTH_X_BATCH_MAX {
            return Err(format!(
                "--width {width} with --batch {}: width x batch is at most {TRAIN_WIDTH_X_BATCH_MAX} (the memory of one step grows with both)",
                self.batch
            ));
        }
        match mirror::unsupported(&self.unet) {
            Some(why) if self.mirror_equivariant => Err(format!("--mirror-equivariant: {why}")),
            _ => Ok(()),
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
    /// Writes every file of the run ([`Writer::atomic`] unless a test simulates a failure).
    pub writer: Writer,
}

/// How a run writes a file: a function of the path and the bytes. [`Writer::atomic`], the
/// default, writes through [`crate::files::write_atomic`] (whole or not at all); a test can
/// stand in one that fails at a chosen write, as a kill there would stop the run.
#[derive(Clone)]
pub struct Writer(pub std::sync::Arc<WriteFn>);

/// The function behind a [`Writer`]: writes the bytes to the path, or says why not.
pub type WriteFn = dyn Fn(&std::path::Path, &[u8]) -> Result<(), String> + Send + Sync;

impl Writer {
    /// Every file through [`crate::files::write_atomic`].
    pub fn atomic() -> Writer {
        Writer(std::sync::Arc::new(crate::files::write_atomic))
    }

    /// Write `bytes` to `path`.
    pub fn write(&self, path: &std::path::Path, bytes: &[u8]) -> Result<(), String> {
        (self.0)(path, bytes)
    }
}

impl Default for Writer {
    fn default() -> Writer {
        Writer::atomic()
    }
}

impl std::fmt::Debug for Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Writer")
    }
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
    /// Fingerprint (FNV-1a) of the optimiser file written with this state (absent from checkpoints made
    /// without one).
    #[serde(default)]
    pub optim_fnv: Option<u64>,
}

/// The default largest shift of [`super::data::shifted`] ([`TrainConfig::shift_max`]), px: the generators'
/// goals are at least 6.4 px from the map's edge, so shifted ones come to 2.4 px before
/// [`super::data::shifted`] limits them.
pub const SHIFT_MAX: i32 = 4;
