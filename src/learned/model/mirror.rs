//! Mirror-equivariant weights: a U-net whose fields of a mirrored image are the mirrored
//! fields, exactly, under the left-right mirror (`pretrained/MODEL_CARD.md`,
//! "Mirror-equivariant weights"; the shipped network's weights are such weights).
//!
//! Why: on a map that is its own mirror image, the heat kernel's score has no x component on the
//! axis, so particles that start there split between mirrored goals. A network that is only
//! nearly equivariant leans a few hundredths of sigma to one side at the levels where the
//! particles choose, and sends almost all of them to one goal.
//!
//! How: write M for the mirror of a network's planes (flip x, and for each channel either keep
//! it, negate it or swap it with its partner). The network is equivariant when
//! `N(M_in I) = M_out N(I)`. For one convolution this holds when its weights equal their mirror
//! conjugate `T(W)[o, i, y, x] = s(o) s(i) W[p(o), p(i), y, k - 1 - x]` (and
//! `T(b)[o] = s(o) b[p(o)]`), where p pairs the channels and s is the sign:
//! - input planes: R, G, B and the y plane are kept; the x plane is negated (x -> -x);
//! - hidden channels: channels 2c and 2c + 1 are partners (a feature and its mirror image);
//!   GroupNorm keeps pairs together (even group sizes), with equal scale and shift for partners;
//! - output channels: level i's dx (channel 2i) is negated, its dy (2i + 1) kept.
//!
//! Nearest up-sampling, SiLU, sums and concatenations of whole pairs are equivariant as they
//! are; a stride-2 convolution is when its windows map onto windows ([`UNetConfig::mirror`]:
//! 4 x 4 kernels). [`project`] replaces every weight by `(W + T(W)) / 2`, the nearest
//! equivariant weights; training projects after every optimiser step (`train
//! --mirror-equivariant`), so the network stays equivariant from its initialisation on. The
//! result is a plain [`UNet`]: the same file format and the same inference code.

use burn::module::{Module, ModuleMapper, Param};
use burn::tensor::{Int, Tensor, TensorData};

use super::unet::{UNet, UNetConfig, IN_CHANNELS, OUT_CHANNELS, X_PLANE};

/// Why a configuration cannot hold mirror-equivariant weights, if it cannot.
pub fn unsupported(config: &UNetConfig) -> Option<String> {
    if config.down_kernel != 4 {
        return Some(format!(
            "{0} x {0} stride-2 convolutions are not mirror-equivariant here: the down-sampling must be 4 x 4",
            config.down_kernel
        ));
    }
    let pairs = |n: usize| n.is_multiple_of(2);
    if !pairs(config.width) || config.groups == 0 || !config.width.is_multiple_of(config.groups) || !pairs(config.width / config.groups) {
        return Some(format!(
            "width {} with {} groups: the channels must form pairs and every group whole pairs",
            config.width, config.groups
        ));
    }
    None
}

/// The tensor axis of a `[B, C, H, W]` plane (or `[O, I, kH, kW]` kernel) the mirror flips.
const X_DIM: usize = 3;

/// The role of a tensor's channel axis in the mirror.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Channels {
    /// The input planes: the x coordinate plane ([`X_PLANE`]) negated, the rest kept.
    Input,
    /// Hidden features: partners (c and c ^ 1) swapped.
    Hidden,
    /// The head's output: every dx channel (even index) negated.
    Output,
    /// Planes that each stay themselves (the far-field head's logits).
    Scalar,
    /// The far-field head's input: the RGB planes kept, then hidden features in partners.
    FarInput,
}

impl Channels {
    /// (partner, sign) of channel `c` under the mirror.
    fn map(self, c: usize) -> (usize, f32) {
        let neg = |yes: bool| if yes { -1.0 } else { 1.0 };
        match self {
            Channels::Input => (c, neg(c == X_PLANE)),
            Channels::Hidden => (c ^ 1, 1.0),
            Channels::Output => (c, neg(c.is_multiple_of(2))),
            Channels::Scalar => (c, 1.0),
            Channels::FarInput if c < super::far::RGB => (c, 1.0),
            Channels::FarInput => (((c - super::far::RGB) ^ 1) + super::far::RGB, 1.0),
        }
    }
}

/// The channel roles of a parameter from its path in the module (`stem.weight`,
/// `dec0.conv2.bias`, `out_norm.gamma`...): (output axis, input axis).
fn roles(path: &str) -> (Channels, Channels) {
    let module = path.split('.').next().unwrap_or("");
    match path.split('.').take(2).collect::<Vec<_>>()[..] {
        ["far", "c0"] => return (Channels::Hidden, Channels::FarInput),
        ["far", "c2"] => return (Channels::Scalar, Channels::Hidden),
        _ => {}
    }
    let out = if module == "out_conv" { Channels::Output } else { Channels::Hidden };
    let inp = if module == "stem" { Channels::Input } else { Channels::Hidden };
    (out, inp)
}

/// The channels of axis `dim` of `t` permuted to their partners and signed, by `role`.
fn mirror_axis<const D: usize>(t: Tensor<D>, dim: usize, role: Channels) -> Tensor<D> {
    let n = t.dims()[dim];
    let device = t.device();
    let (idx, sign): (Vec<i64>, Vec<f32>) = (0..n).map(|c| role.map(c)).map(|(p, s)| (p as i64, s)).unzip();
    let idx = Tensor::<1, Int>::from_data(TensorData::new(idx, [n]), &device);
    let mut shape = [1usize; D];
    shape[dim] = n;
    let sign = Tensor::<1>::from_data(TensorData::new(sign, [n]), &device).reshape(shape);
    t.select(dim, idx) * sign
}

/// `T(t)`: the tensor's channels permuted and signed on its first (and, for a convolution, its
/// second) axis, and its kernel flipped in x.
fn conjugate<const D: usize>(t: Tensor<D>, out: Channels, inp: Channels) -> Tensor<D> {
    let t = mirror_axis(t, 0, out);
    if D == 4 {
        mirror_axis(t, 1, inp).flip([X_DIM])
    } else {
        t
    }
}

/// Replaces every float parameter `W` by `(W + T(W)) / 2`, keeping its id and training state.
struct Projector {
    path: Vec<String>,
}

impl ModuleMapper for Projector {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (out, inp) = roles(&self.path.join("."));
        param.map(|t| {
            let (autodiff, grad) = (t.is_autodiff(), t.is_require_grad());
            let w = t.inner();
            let w = (w.clone() + conjugate(w, out, inp)) * 0.5;
            let w = if autodiff { w.autodiff() } else { w };
            if grad {
                w.require_grad()
            } else {
                w
            }
        })
    }
}

/// The nearest mirror-equivariant weights (see the module doc): exact for a network of a
/// supported configuration ([`unsupported`]), idempotent.
pub fn project(model: UNet) -> UNet {
    assert_eq!(unsupported(&model.config()), None, "mirror::project of an unsupported configuration");
    project_unchecked(model)
}

/// [`project`] without the check of the configuration (for the tests that show why it is
/// needed: the result of an unsupported one is not equivariant).
#[doc(hidden)]
pub fn project_unchecked(model: UNet) -> UNet {
    const { assert!(IN_CHANNELS == 5 && OUT_CHANNELS.is_multiple_of(2)) };
    model.map(&mut Projector { path: Vec::new() })
}

/// The mirror of RGB input planes `[B, 3, H, W]` (flipped in x).
pub fn mirror_image(rgb: Tensor<4>) -> Tensor<4> {
    rgb.flip([X_DIM])
}

/// The mirror of the network's output `[B, 20, H, W]`: flipped in x, every dx negated.
pub fn mirror_fields(out: Tensor<4>) -> Tensor<4> {
    mirror_axis(out.flip([X_DIM]), 1, Channels::Output)
}

/// How far a network is from mirror-equivariant on `rgb`: the RMS of
/// `N(mirror(I)) - mirror(N(I))` over the RMS of `N(I)` (0 for exactly equivariant weights, up
/// to float rounding).
pub fn equivariance_error(model: &UNet, rgb: Tensor<4>) -> f32 {
    let a = model.forward_normalized(mirror_image(rgb.clone()));
    let b = mirror_fields(model.forward_normalized(rgb));
    let diff = (a - b.clone()).powi_scalar(2).mean().into_scalar::<f32>().sqrt();
    let norm = b.powi_scalar(2).mean().into_scalar::<f32>().sqrt();
    diff / norm.max(f32::MIN_POSITIVE)
}
