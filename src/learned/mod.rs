//! The learned score field (`docs/method.md` §4-§5, §11): the maps it is trained on, the image
//! it sees, the U-net, its training, and the field sources a run can plan on.
//!
//! - [`generate`]: seeded random maps (the paper's distribution and a richer one);
//! - [`families`]: map families beyond the paper's (mazes, rooms with doors, serpentines, ...);
//! - [`expert`]: the behaviour-cloning expert, whose demonstrations train the BC baseline;
//! - [`render`]: the network's input image, one renderer for training, CLI and page;
//! - [`model`]: the U-net, its far-field head, weights and devices;
//! - [`train`]: training (native only);
//! - [`fields`]: the field sources (exact, Neumann, Gaussian, learned) and how each is computed.

pub mod expert;
pub mod families;
pub mod fields;
pub mod generate;
pub mod model;
pub mod render;
#[cfg(not(target_arch = "wasm32"))]
pub mod train;
