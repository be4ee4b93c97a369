//! Mirror-equivariant weights: a U-net whose fields of a mirrored image are the mirrored
//! fields, exactly (`pretrained/MODEL_CARD.md`, "Mirror-equivariant weights"): under the
//! left-right mirror ([`Mirrors::X`], the shipped network) or under both the left-right and the
//! up-down mirror ([`Mirrors::XY`]).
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
//! The up-down mirror is the same with y for x: the y plane and every dy negated, the kernels
//! flipped in y, and hidden channels c and c ^ 2 partners, so that with both mirrors the
//! channels come in fours (a feature and its images under the two mirrors and under both); a
//! GroupNorm group must then map onto a group under both partner maps (sizes 1, 2 or a multiple
//! of 4, [`UNetConfig::mirror_both`]: 4 groups). The two projections commute, so applying both
//! gives the mean over the four conjugates.
//!
//! Nearest up-sampling, SiLU, sums and concatenations of whole pairs are equivariant as they
//! are; a stride-2 convolution is when its windows map onto windows ([`UNetConfig::mirror`]:
//! 4 x 4 kernels). [`project`] replaces every weight by `(W + T(W)) / 2`, the nearest
//! equivariant weights; training projects after every optimiser step (`train
//! --mirror-equivariant`), so the network stays equivariant from its initialisation on. The
//! result is a plain [`UNet`]: the same file format and the same inference code.

use burn::module::{Module, ModuleMapper, Param};
use burn::tensor::{Int, Tensor, TensorData};

use super::unet::{UNet, UNetConfig, IN_CHANNELS, OUT_CHANNELS, X_PLANE, Y_PLANE};

/// One mirror of the map: left-right (x -> -x) or up-down (y -> -y).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Mirror {
    X,
    Y,
}

impl Mirror {
    /// The tensor axis of a `[B, C, H, W]` plane (or `[O, I, kH, kW]` kernel) the mirror flips.
    fn dim(self) -> usize {
        match self {
            Mirror::X => 3,
            Mirror::Y => 2,
        }
    }
}

/// The mirrors a network is equivariant under.
#[derive(Clone, Copy, PartialEq, Eq, Debug, serde::Serialize, serde::Deserialize)]
pub enum Mirrors {
    /// Left-right only (hidden channels in pairs).
    X,
    /// Left-right and up-down (hidden channels in fours).
    XY,
}

impl Mirrors {
    /// The mirrors of the set.
    pub fn each(self) -> &'static [Mirror] {
        match self {
            Mirrors::X => &[Mirror::X],
            Mirrors::XY => &[Mirror::X, Mirror::Y],
        }
    }

    /// The plain configuration that can hold such weights.
    pub fn config(self) -> UNetConfig {
        match self {
            Mirrors::X => UNetConfig::mirror(),
            Mirrors::XY => UNetConfig::mirror_both(),
        }
    }
}

/// Channel counts of the network's GroupNorms, as multiples of the base width (the encoder, the
/// middle, the decoder's concatenations and the head: `src/model/unet.rs`).
const NORM_WIDTHS: [usize; 6] = [1, 2, 3, 4, 6, 8];

/// Why a configuration cannot hold weights equivariant under `mirrors`, if it cannot.
pub fn unsupported(config: &UNetConfig, mirrors: Mirrors) -> Option<String> {
    // The recurrent stage's convolutions are 1 x 1 and 3 x 3 at stride 1 between hidden
    // channels, equivariant as any other; its GroupNorms need whole pairs (fours) per group too.
    let r = config.recur_width;
    let unit = if mirrors == Mirrors::XY { 4 } else { 2 };
    if r > 0 && (!r.is_multiple_of(config.groups.max(1)) || !(r / config.groups.max(1)).is_multiple_of(unit)) {
        return Some(format!(
            "a recurrent stage of {r} channels in {} groups: every group must hold whole {} of channels",
            config.groups,
            if unit == 4 { "fours" } else { "pairs" }
        ));
    }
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
    if mirrors == Mirrors::XY {
        let fours = config.width.is_multiple_of(4);
        // A group of s channels maps onto a group under c -> c ^ 2 when s is 1, 2 or a multiple of 4.
        let bad = NORM_WIDTHS.iter().map(|k| k * config.width).find(|&c| {
            let s = c / config.groups.min(c);
            !(s <= 2 || s.is_multiple_of(4))
        });
        if !fours || bad.is_some() {
            return Some(format!(
                "width {} with {} groups: under both mirrors the channels must form fours and every GroupNorm group map onto a group{} (width 16: 4 groups)",
                config.width,
                config.groups,
                bad.map(|c| format!("; the {c}-channel norm has groups of {}", c / config.groups.min(c))).unwrap_or_default()
            ));
        }
    }
    None
}

/// The role of a tensor's channel axis in a mirror.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Channels {
    /// The input planes: the mirrored coordinate plane ([`X_PLANE`] or [`Y_PLANE`]) negated,
    /// the rest kept.
    Input,
    /// Hidden features: partners swapped (c ^ 1 under the left-right mirror, c ^ 2 under the
    /// up-down one).
    Hidden,
    /// The head's output: every dx channel (even index) negated under the left-right mirror,
    /// every dy (odd) under the up-down one.
    Output,
    /// Planes that each stay themselves (the reach stage's cost and start value).
    Scalar,
    /// The reach stage's planes: the distance kept, its x difference negated under the
    /// left-right mirror and its y difference under the up-down one.
    Reach,
    /// The far-field head's input: the RGB planes kept, then hidden features in partners.
    FarInput,
}

impl Channels {
    /// (partner, sign) of channel `c` under `mirror`.
    fn map(self, c: usize, mirror: Mirror) -> (usize, f32) {
        let neg = |yes: bool| if yes { -1.0 } else { 1.0 };
        match (self, mirror) {
            (Channels::Input, Mirror::X) => (c, neg(c == X_PLANE)),
            (Channels::Input, Mirror::Y) => (c, neg(c == Y_PLANE)),
            (Channels::Hidden, Mirror::X) => (c ^ 1, 1.0),
            (Channels::Hidden, Mirror::Y) => (c ^ 2, 1.0),
            (Channels::Output, Mirror::X) => (c, neg(c.is_multiple_of(2))),
            (Channels::Output, Mirror::Y) => (c, neg(!c.is_multiple_of(2))),
            (Channels::Scalar, _) => (c, 1.0),
            (Channels::Reach, Mirror::X) => (c, neg(c == super::reach::X_PLANE)),
            (Channels::Reach, Mirror::Y) => (c, neg(c == super::reach::Y_PLANE)),
            (Channels::FarInput, _) if c < super::far::RGB => (c, 1.0),
            (Channels::FarInput, m) => {
                let (p, _) = Channels::Hidden.map(c - super::far::RGB, m);
                (p + super::far::RGB, 1.0)
            }
        }
    }
}

/// The channel roles of a parameter from its path in the module (`stem.weight`,
/// `dec0.conv2.bias`, `out_norm.gamma`...): (output axis, input axis).
fn roles(path: &str) -> (Channels, Channels) {
    let module = path.split('.').next().unwrap_or("");
    match path.split('.').take(2).collect::<Vec<_>>()[..] {
        ["reach", "head"] => return (Channels::Scalar, Channels::Hidden),
        ["reach", "out"] => return (Channels::Hidden, Channels::Reach),
        ["far", "c0"] => return (Channels::Hidden, Channels::FarInput),
        ["far", "c2"] => return (Channels::Scalar, Channels::Hidden),
        _ => {}
    }
    let out = if module == "out_conv" { Channels::Output } else { Channels::Hidden };
    let inp = if module == "stem" { Channels::Input } else { Channels::Hidden };
    (out, inp)
}

/// The channels of axis `dim` of `t` permuted to their partners under `mirror` and signed, by
/// `role`.
fn mirror_axis<const D: usize>(t: Tensor<D>, dim: usize, role: Channels, mirror: Mirror) -> Tensor<D> {
    let n = t.dims()[dim];
    let device = t.device();
    let (idx, sign): (Vec<i64>, Vec<f32>) = (0..n).map(|c| role.map(c, mirror)).map(|(p, s)| (p as i64, s)).unzip();
    let idx = Tensor::<1, Int>::from_data(TensorData::new(idx, [n]), &device);
    let mut shape = [1usize; D];
    shape[dim] = n;
    let sign = Tensor::<1>::from_data(TensorData::new(sign, [n]), &device).reshape(shape);
    t.select(dim, idx) * sign
}

/// `T(t)` under `mirror`: the tensor's channels permuted and signed on its first (and, for a
/// convolution, its second) axis, and its kernel flipped in x or y.
fn conjugate<const D: usize>(t: Tensor<D>, out: Channels, inp: Channels, mirror: Mirror) -> Tensor<D> {
    let t = mirror_axis(t, 0, out, mirror);
    if D == 4 {
        mirror_axis(t, 1, inp, mirror).flip([mirror.dim()])
    } else {
        t
    }
}

/// Replaces every float parameter `W` by `(W + T(W)) / 2` for one mirror, keeping its id and
/// training state.
struct Projector {
    path: Vec<String>,
    mirror: Mirror,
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
            let w = (w.clone() + conjugate(w, out, inp, self.mirror)) * 0.5;
            let w = if autodiff { w.autodiff() } else { w };
            if grad {
                w.require_grad()
            } else {
                w
            }
        })
    }
}

/// The nearest weights equivariant under `mirrors` (see the module doc): exact for a network of
/// a supported configuration ([`unsupported`]), idempotent.
pub fn project(model: UNet, mirrors: Mirrors) -> UNet {
    assert_eq!(unsupported(&model.config(), mirrors), None, "mirror::project of an unsupported configuration");
    project_unchecked(model, mirrors)
}

/// [`project`] without the check of the configuration (for the tests that show why it is
/// needed: the result of an unsupported one is not equivariant).
#[doc(hidden)]
pub fn project_unchecked(model: UNet, mirrors: Mirrors) -> UNet {
    const { assert!(IN_CHANNELS == 5 && OUT_CHANNELS.is_multiple_of(2)) };
    mirrors.each().iter().fold(model, |m, &mirror| m.map(&mut Projector { path: Vec::new(), mirror }))
}

/// The mirror of RGB input planes `[B, 3, H, W]` (flipped in x or y).
pub fn mirror_image(rgb: Tensor<4>, mirror: Mirror) -> Tensor<4> {
    rgb.flip([mirror.dim()])
}

/// The mirror of the network's output `[B, 20, H, W]`: flipped, every dx (left-right) or dy
/// (up-down) negated.
pub fn mirror_fields(out: Tensor<4>, mirror: Mirror) -> Tensor<4> {
    mirror_axis(out.flip([mirror.dim()]), 1, Channels::Output, mirror)
}

/// How far a network is from equivariant under `mirror` on `rgb`: the RMS of
/// `N(mirror(I)) - mirror(N(I))` over the RMS of `N(I)` (0 for exactly equivariant weights, up
/// to float rounding).
pub fn equivariance_error(model: &UNet, rgb: Tensor<4>, mirror: Mirror) -> f32 {
    let a = model.forward_normalized(mirror_image(rgb.clone(), mirror));
    let b = mirror_fields(model.forward_normalized(rgb), mirror);
    let diff = (a - b.clone()).powi_scalar(2).mean().into_scalar::<f32>().sqrt();
    let norm = b.powi_scalar(2).mean().into_scalar::<f32>().sqrt();
    diff / norm.max(f32::MIN_POSITIVE)
}
