//! The reach stage: value iteration on the U-net's 32 x 32 (or full-resolution) features
//! (Tamar et al. 2016, "Value Iteration Networks"), so that the fields far from a goal can know
//! which way the route runs. An experiment of session 16: it did not lift the mazes, and the
//! shipped network has no such stage (`pretrained/MODEL_CARD.md`, "Session 16").
//!
//! Why: the narrowest levels' score far from a goal is the descent of the geodesic distance
//! (`docs/method.md` §4a), which depends on the whole route. Convolutions, even weight-tied
//! ones, carry it a few cells per layer; in a maze's dead end the U-net's fine levels point the
//! wrong way.
//!
//! How: from the 32 x 32 skip (2 px per cell; or the 64 x 64 one) a 1 x 1 convolution reads, per cell, the cost of
//! entering it (`softplus + COST_MIN`: about 1 in free space, large on a wall, learned) and a
//! start value (`D_MAX * sigmoid`: near 0 on a goal, learned). Then `iters` rounds of
//! `d <- min(d, cost + min over the 3 x 3 neighbours of d)` (a min-pool, so one cheap operation
//! per round and no weights) turn them into a distance to the goals along the free space, in the
//! cells' maximum norm. The planes `tanh(d / D_SCALE)` and the signs of its x and y differences
//! are mixed back into the skip by a 1 x 1 convolution that starts at zero, so a network without
//! the stage loads into one with it and computes the same fields until training changes them.
//! The whole stage is differentiable (the min passes the gradient to the cell it chose), so the
//! cost and the start values are learned from the fields' loss; training can also tell the cost
//! where the insulators are (`train --reach-cost-weight`, `train::reach_cost_loss`), since the
//! fields' loss alone was measured to leave it flat, a straight-line distance, and the start
//! where the goals are (`--reach-start-weight`, `train::reach_start_loss`). The input is still
//! the image alone.
//!
//! Mirror-equivariance ([`super::mirror`]): the cost and the start value are mirror-invariant
//! planes, the min-pool and the differences commute with a mirror (the x difference changes
//! sign under the left-right mirror), so the stage keeps the network equivariant.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::tensor::activation::{sigmoid, softplus};
use burn::tensor::module::max_pool2d;
use burn::tensor::ops::{MaxPoolOptions, PadMode};
use burn::tensor::{Device, Tensor};

/// Rounds of value iteration when a weight file does not say otherwise: at 32 x 32 a route of
/// up to 128 cells of 2 px, four times the map's side.
pub const REACH_ITERS: usize = 128;
/// The largest start value (cells): farther than nearly any route on the stage's grid.
pub const D_MAX: f32 = 256.0;
/// The smallest cost of entering a cell, so that distances grow along every route.
const COST_MIN: f32 = 0.1;
/// The distance (cells) at which the distance plane `tanh(d / D_SCALE)` reaches 0.76.
const D_SCALE: f32 = 64.0;
/// Planes the stage mixes back: the distance, its x difference, its y difference.
pub const PLANES: usize = 3;
/// The plane of the x difference (negated by the left-right mirror).
pub const X_PLANE: usize = 1;
/// The plane of the y difference (negated by the up-down mirror).
pub const Y_PLANE: usize = 2;

/// The reach stage (module doc).
#[derive(Module, Debug)]
pub struct Reach {
    /// 1 x 1: skip -> (cost logit, start logit).
    head: Conv2d,
    /// 1 x 1: the planes -> the skip's channels, initialised to zero.
    out: Conv2d,
}

impl Reach {
    /// A stage for a skip of `channels` channels.
    pub fn new(channels: usize, device: &Device) -> Self {
        Reach {
            head: Conv2dConfig::new([channels, 2], [1, 1]).init(device),
            out: Conv2dConfig::new([PLANES, channels], [1, 1]).with_initializer(burn::nn::Initializer::Zeros).init(device),
        }
    }

    /// Channels of the skip it reads.
    pub fn skip_channels(&self) -> usize {
        self.head.weight.val().dims()[1]
    }

    /// The cost of entering each cell `[B, 1, H, W]` and the start values `[B, 1, H, W]` the
    /// stage reads from `skip` `[B, C, H, W]`.
    pub fn cost_and_start(&self, skip: Tensor<4>) -> (Tensor<4>, Tensor<4>) {
        let [b, _, h, w] = skip.dims();
        let head = self.head.forward(skip);
        let cost = softplus(head.clone().slice([0..b, 0..1, 0..h, 0..w]), 1.0) + COST_MIN;
        (cost, sigmoid(head.slice([0..b, 1..2, 0..h, 0..w])) * D_MAX)
    }

    /// The distance to the goals the stage computes from `skip` `[B, C, H, W]`, in cells
    /// `[B, 1, H, W]`, after `iters` rounds.
    pub fn distance(&self, skip: Tensor<4>, iters: usize) -> Tensor<4> {
        let (cost, d) = self.cost_and_start(skip);
        Self::iterate(cost, d, iters)
    }

    /// `iters` rounds of value iteration from the start values `d`.
    fn iterate(cost: Tensor<4>, mut d: Tensor<4>, iters: usize) -> Tensor<4> {
        let pool = MaxPoolOptions::new([3, 3]).with_stride([1, 1]).with_padding([1, 1]);
        for _ in 0..iters {
            let nearest = -max_pool2d(-d.clone(), pool.clone());
            d = d.min_pair(nearest + cost.clone());
        }
        d
    }

    /// The skip refined by the stage, and the cost and start planes it used (for the
    /// training's auxiliary losses, `train::reach_cost_loss` and `train::reach_start_loss`).
    pub fn forward(&self, skip: Tensor<4>, iters: usize) -> (Tensor<4>, [Tensor<4>; 2]) {
        let (cost, start) = self.cost_and_start(skip.clone());
        let d = Self::iterate(cost.clone(), start.clone(), iters);
        let [b, _, h, w] = d.dims();
        // Central differences with the edge value repeated beyond the map, squashed to signs:
        // which way the distance falls, not how steeply (a wall's cost makes it steep).
        let p = d.clone().pad((1, 1, 1, 1), PadMode::Edge);
        let dx = p.clone().slice([0..b, 0..1, 1..h + 1, 2..w + 2]) - p.clone().slice([0..b, 0..1, 1..h + 1, 0..w]);
        let dy = p.clone().slice([0..b, 0..1, 2..h + 2, 1..w + 1]) - p.slice([0..b, 0..1, 0..h, 1..w + 1]);
        let planes = Tensor::cat(vec![(d / D_SCALE).tanh(), dx.tanh(), dy.tanh()], 1);
        (skip + self.out.forward(planes), [cost, start])
    }
}
