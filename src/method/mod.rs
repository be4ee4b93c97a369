//! The paper's method on a given map (`docs/method.md` §1-§8): nothing here reads an image or a
//! file.
//!
//! - [`map`]: obstacles, insulators, free-space components, reachability;
//! - [`heat`]: the insulator heat-kernel solver (ten levels);
//! - [`score`]: score fields and their bilinear lookup;
//! - [`forward`]: the forward process, particles random-walking out of the goals;
//! - [`sampler`]: the annealed Langevin sampler;
//! - [`geodesic`]: distances along the free space and the far-field limit of the score;
//! - [`metrics`]: success, collisions, KL, mode shares, the state of a particle.

pub mod forward;
pub mod geodesic;
pub mod heat;
pub mod map;
pub mod metrics;
pub mod sampler;
pub mod score;
