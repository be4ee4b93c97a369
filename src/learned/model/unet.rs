//! A compact U-net (in the spirit of lucidrains' denoising-diffusion-pytorch, without the time
//! embedding): image -> the sigma-scaled score fields of all ten levels in one forward pass.
//!
//! ```text
//! input  [B, 5, 64, 64]   RGB in [0, 1] + fixed x / y coordinate planes in [-1, 1]
//! stem   conv3x3 5 -> w
//! down   64x64: Res(w, w)      -> skip0, conv3x3/2
//!        32x32: Res(w, 2w)     -> skip1, conv3x3/2
//!        16x16: Res(2w, 4w)    -> skip2, conv3x3/2
//!         8x8 : Res(4w, 4w), Res(4w, 4w), Res(4w, 4w)
//! up     16x16: nearest x2, cat skip2, Res(8w, 4w)
//!        32x32: nearest x2, cat skip1, Res(6w, 2w)
//!        64x64: nearest x2, cat skip0, Res(3w, w)
//! head   GroupNorm, SiLU, conv3x3 w -> 20   (channel 2i, 2i+1 = level i's sigma * (dx, dy))
//! ```
//!
//! Res = GroupNorm -> SiLU -> conv3x3 -> GroupNorm -> SiLU -> conv3x3, plus a 1x1 shortcut when
//! the width changes. With w = 16 this is about 0.5 M parameters. The down-sampling can be 4 x 4
//! instead of 3 x 3 ([`UNetConfig::down_kernel`]), which mirror-equivariant weights need
//! ([`super::mirror`]).
//!
//! Optionally ([`UNetConfig::far_head`]) the far-field head of [`super::far`] reads the
//! insulators and the goals from the last features and the image; the learned field takes its
//! far field from them ([`crate::learned::model::LearnedField::fields`]).
//!
//! Level conditioning: no time input. The ten levels share every feature and differ only in the
//! head's output channels, so one pass gives all ten fields (the paper's time embedding needs
//! ten passes per map for the same result).

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, PaddingConfig2d};
use burn::tensor::activation::silu;
use burn::tensor::{Device, Tensor, TensorData};

use super::far::FarHead;
pub use crate::learned::render::GoalLayer;
use crate::params::{LEVELS, SIZE};

/// Input channels: RGB + x + y coordinate planes.
pub const IN_CHANNELS: usize = 5;
/// The input channel of the x coordinate plane (after R, G, B).
pub const X_PLANE: usize = 3;
/// The input channel of the y coordinate plane.
pub const Y_PLANE: usize = 4;
/// Output channels: (dx, dy) for each of the ten levels.
pub const OUT_CHANNELS: usize = 2 * LEVELS;

/// Architecture hyper-parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct UNetConfig {
    /// Base width w (channels at full resolution).
    pub width: usize,
    /// GroupNorm groups (must divide w).
    pub groups: usize,
    /// The far-field head ([`super::far`]): the insulators and goals read from the image, from
    /// which the learned field takes its far field. Weight files record it through its tensors.
    #[serde(default)]
    pub far_head: bool,
    /// Kernel of the three stride-2 down-sampling convolutions: 3 (the first models) or 4. A
    /// 4 x 4 kernel with padding 1 covers the cells 2j-1 ..= 2j+2, a window that a left-right
    /// mirror of the 64-cell map maps onto another output's window (3 x 3 windows centred on
    /// the even cells map onto odd centres), which the mirror-equivariant U-net needs
    /// ([`super::mirror`]).
    #[serde(default = "down_kernel_default")]
    pub down_kernel: usize,
    /// The rendering of the goal markers the network reads ([`GoalLayer`]; not a weight, but
    /// part of what its input means, so its file records it).
    #[serde(default)]
    pub goal_layer: GoalLayer,
}

fn down_kernel_default() -> usize {
    3
}

impl Default for UNetConfig {
    fn default() -> Self {
        UNetConfig { width: 16, groups: 8, far_head: false, down_kernel: down_kernel_default(), goal_layer: GoalLayer::OnTop }
    }
}

impl UNetConfig {
    /// The plain U-net with 4 x 4 down-sampling, whose weights can be mirror-equivariant
    /// ([`super::mirror`]).
    pub fn mirror() -> UNetConfig {
        UNetConfig { down_kernel: 4, ..UNetConfig::default() }
    }
}

fn conv3(c_in: usize, c_out: usize, stride: usize, device: &Device) -> Conv2d {
    conv(c_in, c_out, 3, stride, device)
}

/// A `k` x `k` convolution with padding 1 on every side.
fn conv(c_in: usize, c_out: usize, k: usize, stride: usize, device: &Device) -> Conv2d {
    Conv2dConfig::new([c_in, c_out], [k, k]).with_stride([stride, stride]).with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1)).init(device)
}

fn norm(groups: usize, c: usize, device: &Device) -> GroupNorm {
    GroupNormConfig::new(groups.min(c), c).init(device)
}

/// Residual block: two GroupNorm/SiLU/conv3x3 stages plus a (1x1 when needed) shortcut.
#[derive(Module, Debug)]
pub struct ResBlock {
    norm1: GroupNorm,
    conv1: Conv2d,
    norm2: GroupNorm,
    conv2: Conv2d,
    skip: Option<Conv2d>,
}

impl ResBlock {
    fn new(c_in: usize, c_out: usize, groups: usize, device: &Device) -> Self {
        ResBlock {
            norm1: norm(groups, c_in, device),
            conv1: conv3(c_in, c_out, 1, device),
            norm2: norm(groups, c_out, device),
            conv2: conv3(c_out, c_out, 1, device),
            skip: (c_in != c_out).then(|| Conv2dConfig::new([c_in, c_out], [1, 1]).init(device)),
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let h = self.conv1.forward(silu(self.norm1.forward(x.clone())));
        let h = self.conv2.forward(silu(self.norm2.forward(h)));
        let s = match &self.skip {
            Some(c) => c.forward(x),
            None => x,
        };
        h + s
    }
}

/// Nearest-neighbour x2 upsampling.
fn up2(x: Tensor<4>) -> Tensor<4> {
    let [b, c, h, w] = x.dims();
    x.reshape([b, c, h, 1, w, 1]).expand([b, c, h, 2, w, 2]).reshape([b, c, 2 * h, 2 * w])
}

/// The score U-net.
#[derive(Module, Debug)]
pub struct UNet {
    stem: Conv2d,
    enc0: ResBlock,
    down0: Conv2d,
    enc1: ResBlock,
    down1: Conv2d,
    enc2: ResBlock,
    down2: Conv2d,
    mid: Vec<ResBlock>,
    far: Option<FarHead>,
    #[module(skip)]
    goal_layer: GoalLayer,
    dec2: ResBlock,
    dec1: ResBlock,
    dec0: ResBlock,
    out_norm: GroupNorm,
    out_conv: Conv2d,
}

impl UNet {
    /// A freshly initialised network (seed the device first for reproducible weights).
    pub fn new(config: &UNetConfig, device: &Device) -> Self {
        let (w, g, k) = (config.width, config.groups, config.down_kernel);
        UNet {
            stem: conv3(IN_CHANNELS, w, 1, device),
            enc0: ResBlock::new(w, w, g, device),
            down0: conv(w, w, k, 2, device),
            enc1: ResBlock::new(w, 2 * w, g, device),
            down1: conv(2 * w, 2 * w, k, 2, device),
            enc2: ResBlock::new(2 * w, 4 * w, g, device),
            down2: conv(4 * w, 4 * w, k, 2, device),
            mid: (0..3).map(|_| ResBlock::new(4 * w, 4 * w, g, device)).collect(),
            far: config.far_head.then(|| FarHead::new(w, device)),
            goal_layer: config.goal_layer,
            dec2: ResBlock::new(8 * w, 4 * w, g, device),
            dec1: ResBlock::new(6 * w, 2 * w, g, device),
            dec0: ResBlock::new(3 * w, w, g, device),
            out_norm: norm(g, w, device),
            out_conv: conv3(w, OUT_CHANNELS, 1, device),
        }
    }

    /// Base width w (channels of the stem).
    pub fn width(&self) -> usize {
        self.stem.weight.val().dims()[0]
    }

    /// The architecture of this network.
    pub fn config(&self) -> UNetConfig {
        UNetConfig {
            width: self.width(),
            groups: self.enc0.norm1.num_groups,
            far_head: self.far.is_some(),
            down_kernel: self.down0.weight.val().dims()[2],
            goal_layer: self.goal_layer,
        }
    }

    /// The same network reading images with the goal markers on `layer` (for a network trained
    /// on the other layer, a diagnostic of what the markers hide).
    pub fn with_goal_layer(mut self, layer: GoalLayer) -> Self {
        self.goal_layer = layer;
        self
    }

    /// The same network without its far-field head (no effect without one): the U-net's own
    /// fields everywhere (`--no-far-head`).
    pub fn without_far_head(mut self) -> Self {
        self.far = None;
        self
    }

    /// The input planes and the coordinate planes after them.
    fn with_coords(&self, rgb: Tensor<4>) -> Tensor<4> {
        let [b, _, _, _] = rgb.dims();
        let coords = coord_planes(&rgb.device()).expand([b, 2, SIZE, SIZE]);
        Tensor::cat(vec![rgb, coords], 1)
    }

    /// `[B, 3, 64, 64]` RGB planes in [0, 1] -> `[B, 20, 64, 64]` sigma-scaled heat-kernel
    /// scores (a network trained on another target: see [`crate::learned::model::Target::output_scale`]).
    pub fn forward(&self, rgb: Tensor<4>) -> Tensor<4> {
        let scale = super::target::channel_scale(super::target::Target::Heat, &rgb.device());
        self.forward_normalized(rgb) * scale
    }

    /// The head's output before the per-level output scale (the target divided by
    /// [`crate::learned::model::Target::output_scale`]; [`super::target::LEVEL_SCALE`] for the heat kernel).
    /// The coordinate planes are appended here.
    pub fn forward_normalized(&self, rgb: Tensor<4>) -> Tensor<4> {
        self.forward_all(rgb).fields
    }

    /// Everything one forward pass of RGB planes `[B, 3, 64, 64]` gives ([`Outputs`]).
    pub fn forward_all(&self, rgb: Tensor<4>) -> Outputs {
        let x = self.stem.forward(self.with_coords(rgb.clone()));
        let s0 = self.enc0.forward(x);
        let s1 = self.enc1.forward(self.down0.forward(s0.clone()));
        let s2 = self.enc2.forward(self.down1.forward(s1.clone()));
        let mut h = self.down2.forward(s2.clone());
        for block in &self.mid {
            h = block.forward(h);
        }
        let h = self.dec2.forward(Tensor::cat(vec![up2(h), s2], 1));
        let h = self.dec1.forward(Tensor::cat(vec![up2(h), s1], 1));
        let h = self.dec0.forward(Tensor::cat(vec![up2(h), s0], 1));
        let far_logits = self.far.as_ref().map(|far| far.forward(rgb, h.clone()));
        Outputs { fields: self.out_conv.forward(silu(self.out_norm.forward(h))), far_logits }
    }
}

/// What one forward pass gives ([`UNet::forward_all`]).
pub struct Outputs {
    /// The head's output before the per-level output scale `[B, 20, 64, 64]`
    /// ([`UNet::forward_normalized`]).
    pub fields: Tensor<4>,
    /// The far-field head's logits `[B, 2, 64, 64]` ([`super::far`]; None without a head).
    pub far_logits: Option<Tensor<4>>,
}

/// The two fixed coordinate planes `[1, 2, 64, 64]`: x then y of each cell centre in [-1, 1].
pub fn coord_planes(device: &Device) -> Tensor<4> {
    let mut v = Vec::with_capacity(2 * SIZE * SIZE);
    let c = |i: usize| (i as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0;
    for _y in 0..SIZE {
        for x in 0..SIZE {
            v.push(c(x));
        }
    }
    for y in 0..SIZE {
        for _x in 0..SIZE {
            v.push(c(y));
        }
    }
    Tensor::from_data(TensorData::new(v, [1, 2, SIZE, SIZE]), device)
}
