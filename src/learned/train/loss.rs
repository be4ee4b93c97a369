//! The training loss: the masked MSE of the ten levels' normalised score, the direction and
//! close-goal terms of the narrowest levels, and the far-field head's insulator and goal loss.

use burn::tensor::{Tensor, TensorData};

use super::config::TrainConfig;
use super::data::Batch;
use crate::learned::model::backend;
use crate::learned::model::far;
use crate::learned::model::unet::{UNet, OUT_CHANNELS};
pub use crate::learned::model::Target;
use crate::params::{LEVELS, SIZE};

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
/// it read blobs of free space as walls (`pretrained/MODEL_CARD.md`, the far-field head).
pub const FOCAL_GAMMA: i32 = 2;

/// The far-field head's loss ([`crate::learned::model::far`]) on its logits `[B, 2, 64, 64]`: the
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
/// map), whose direction is where the learned field's gap to the exact one lies
/// (`tests/families.rs`: with these levels' direction from the exact field, the rooms episodes
/// the network misses plan 95% or more).
pub const DIRECTION_LEVELS: usize = 3;

/// The training loss: `pred` is the head's normalised output, `target` the raw target, divided
/// here by [`Target::output_scale`]; the MSE over `mask` in those units, each level's squared
/// error weighted by `weights.levels`, plus `weights.direction` times [`direction_loss`] over
/// the mask less the close-goal cells `close`, plus `weights.close_goals` times
/// [`close_goal_loss`] over them.
fn training_loss(pred: Tensor<4>, target: Tensor<4>, [mask, close]: [Tensor<4>; 2], kind: Target, weights: &LossWeights) -> Tensor<1> {
    let device = target.device();
    let target = target * crate::learned::model::target::channel_scale(kind, &device).recip();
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
pub(super) fn total_loss(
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
pub(super) fn tensors(b: &Batch, device: &backend::Device) -> (Tensor<4>, Tensor<4>, [Tensor<4>; 3]) {
    let x = Tensor::from_data(TensorData::new(b.input.clone(), [b.n, 3, SIZE, SIZE]), device);
    let y = Tensor::from_data(TensorData::new(b.target.clone(), [b.n, OUT_CHANNELS, SIZE, SIZE]), device);
    let plane = |v: &[f32]| Tensor::from_data(TensorData::new(v.to_vec(), [b.n, 1, SIZE, SIZE]), device);
    (x, y, [plane(&b.mask), plane(&b.close_mask), plane(&b.goal_mask)])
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
