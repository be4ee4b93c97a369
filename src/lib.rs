//! heatplan: heat-inspired diffusion with insulators for collision-free motion planning.
//!
//! Obstacles are insulators: heat released at the goals flows around them, and its
//! log-gradient (the score) leads particles along collision-free routes to the goals that can be
//! reached. Modules follow the concepts of the paper:
//!
//! - [`params`]: every number of the method, in one place;
//! - [`map`]: obstacles, insulators, free-space components, reachability;
//! - [`scenario`]: the scenario JSON format (`docs/method.md` §10) and its validation;
//! - [`generate`]: seeded random maps (the paper's distribution and a richer one);
//! - [`families`]: map families beyond the paper's (mazes, rooms with doors, serpentines, ...);
//! - [`files`]: output files written whole or not at all, never over an input (native only);
//! - [`import`]: real map files (ROS map_server, Moving AI `.map`, images) to occupancy grids;
//! - [`render`]: the network's visual input image, one renderer for training, CLI and page;
//! - [`heat`]: the insulator heat-kernel solver (ten levels);
//! - [`score`]: score fields and their bilinear lookup;
//! - [`forward`]: the forward process, particles random-walking out of the goals;
//! - [`sampler`]: the annealed Langevin sampler;
//! - [`metrics`]: success, collisions, KL, mode shares, the state of a particle;
//! - [`inspect`]: what the teaching views show (cross-sections, field angle errors, run history);
//! - [`session`]: one interactive run (scene, field, sampler, particle states), under the page;
//! - [`baselines`]: behaviour cloning, Gaussian diffusion, Gaussian diffusion + RRT*;
//! - [`eval`]: the evaluation protocol;
//! - [`table`]: the paper's Table 1, every method on the same episodes.

pub mod baselines;
pub mod eval;
pub mod families;
pub mod fields;
#[cfg(not(target_arch = "wasm32"))]
pub mod files;
pub mod forward;
pub mod generate;
pub mod geodesic;
pub mod heat;
pub mod import;
pub mod inspect;
pub mod map;
pub mod metrics;
pub mod model;
pub mod params;
pub mod render;
pub mod sampler;
pub mod scenario;
pub mod score;
pub mod seed;
pub mod session;
pub mod table;
#[cfg(not(target_arch = "wasm32"))]
pub mod train;
#[cfg(target_arch = "wasm32")]
pub mod web;
