//! The far-field head: the U-net reads from the image where the insulators and the goals are,
//! and the learned field takes its far field from them (`docs/method.md` §11).
//!
//! Why: far from a goal along a winding route, the narrow levels' score is the far-field limit
//! of the heat kernel, `-(d / sigma^2) grad d` with `d` the geodesic distance
//! (`docs/method.md` §4a), and `grad d` depends on the whole route. More data, other losses
//! and stages (weight-tied recurrence, value iteration mixed into the features; the code at
//! commit 7ed8b75) left the U-net pointing into the dead ends of a maze; its few misses were all
//! there.
//!
//! How: two per-cell logits, read by a small convolution stack from the U-net's last
//! full-resolution features (whose receptive field spans the map, so a goal's marker is seen
//! whole) and the RGB image (whose black pixels are the obstacles): "this cell insulates" and
//! "a goal is within [`crate::learned::train::REACH_GOAL_PX`] of this cell". The field then runs the
//! planner's own far-field construction on them ([`crate::method::geodesic::far_field_by_route`]):
//! the chamfer distance from the goal cells through the cells read as free, and, wherever that
//! route is longer than [`crate::params::FAR_ROUTE_SIGMAS`] times a level's std, the far-field
//! limit in place of the network's score. Near the goals the network's own fields stay.
//!
//! The head reads the features detached: its loss never reaches the U-net, so a head trained on
//! top of a finished network (`heatplan train --far-head --freeze-fields`) leaves its fields bit
//! for bit. The input is still the image alone; the distance is an algorithm, not a weight (a
//! Value Iteration Network's planning module with its kernel fixed to the free space's moves),
//! and is stated as such.
//!
//! Mirror-equivariance ([`super::mirror`]): the RGB planes are kept by a mirror, the features
//! come in partner pairs, the two logits are mirror-invariant planes, so projected weights keep
//! the network equivariant.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::PaddingConfig2d;
use burn::tensor::activation::silu;
use burn::tensor::{Device, Tensor};

use crate::method::map::Grid;

/// Channels of the head's two hidden layers.
pub const FAR_WIDTH: usize = 8;
/// The RGB planes come first in the head's input, then the U-net's features.
pub const RGB: usize = 3;
/// The logit plane of "this cell insulates".
pub const INSULATOR: usize = 0;
/// The logit plane of "a goal is here".
pub const GOAL: usize = 1;

/// The far-field head (module doc).
#[derive(Module, Debug)]
pub struct FarHead {
    c0: Conv2d,
    c1: Conv2d,
    c2: Conv2d,
}

impl FarHead {
    /// A head reading `features` channels of the U-net beside the RGB planes.
    pub fn new(features: usize, device: &Device) -> Self {
        let conv3 = |i, o| Conv2dConfig::new([i, o], [3, 3]).with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1)).init(device);
        FarHead {
            c0: conv3(RGB + features, FAR_WIDTH),
            c1: conv3(FAR_WIDTH, FAR_WIDTH),
            c2: Conv2dConfig::new([FAR_WIDTH, 2], [1, 1]).init(device),
        }
    }

    /// The two logit planes `[B, 2, 64, 64]` from the RGB planes `[B, 3, 64, 64]` and the
    /// U-net's features `[B, C, 64, 64]` (detached here).
    pub fn forward(&self, rgb: Tensor<4>, features: Tensor<4>) -> Tensor<4> {
        let x = Tensor::cat(vec![rgb, features.detach()], 1);
        let h = silu(self.c0.forward(x));
        self.c2.forward(silu(self.c1.forward(h)))
    }
}

/// What the head read from one map's logits (`2 x 64 x 64`, planes [`INSULATOR`], [`GOAL`]):
/// the insulators (a positive logit, and always the map's frame, which the distance relies on)
/// and the goal cells (a positive logit outside the insulators).
pub fn read(logits: &[f32], grid: Grid) -> (Vec<bool>, Vec<usize>) {
    let n = grid.cells();
    assert_eq!(logits.len(), 2 * n, "far::read: two logit planes of the grid");
    let ins: Vec<bool> = (0..n)
        .map(|c| {
            let (x, y) = grid.xy(c);
            grid.in_frame(x, y) || logits[INSULATOR * n + c] > 0.0
        })
        .collect();
    let goals = (0..n).filter(|&c| !ins[c] && logits[GOAL * n + c] > 0.0).collect();
    (ins, goals)
}
