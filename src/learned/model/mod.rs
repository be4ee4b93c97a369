//! The learned score field (`docs/method.md` §4, §5, §11): a compact U-net in burn 0.22 that maps the
//! 64 x 64 RGB map image to the sigma-scaled score fields of all ten heat levels in one pass.
//!
//! - [`backend`]: the one place where the device (Flex by default, ndarray by feature) is chosen;
//! - [`unet`]: the architecture;
//! - [`far`]: its optional far-field head (the insulators and goals the far field is taken from);
//! - [`weights`]: burnpack bytes in and out (the shipped weights are embedded);
//! - [`field`]: [`LearnedField`], image -> [`crate::method::score::ScoreGrid`];
//! - [`target`]: what a network was trained on (heat kernel, Gaussian kernel, expert moves);
//! - [`mirror`]: mirror-equivariant weights (the projection training applies; native only:
//!   such weights load as any others).
//!
//! Training lives in [`crate::learned::train`] (native only).

pub mod backend;
pub mod far;
pub mod field;
#[cfg(not(target_arch = "wasm32"))]
pub mod mirror;
pub mod target;
pub mod unet;
pub mod weights;

pub use backend::{device, Device};
pub use field::LearnedField;
pub use target::Target;
pub use unet::{UNet, UNetConfig};
pub use weights::{Precision, PRETRAINED_BPK};
