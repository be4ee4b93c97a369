//! heatplan: heat-inspired diffusion with insulators for collision-free motion planning.
//!
//! Obstacles are insulators: heat released at the goals flows around them, and its
//! log-gradient (the score) leads particles along collision-free routes to the goals that can be
//! reached. The crate is layered; a layer uses the ones above it in this list, never one below:
//!
//! - [`params`]: every number of the method, and every bound on what a user gives, in one place;
//!   [`seed`]: seeds and the named-enum helper shared by every layer; [`files`]: input
//!   files read with a bound, output files (native only) written whole or not at all;
//! - [`method`]: the paper's method on a given map: map and insulators, heat solver, score,
//!   forward process, Langevin sampler, far field, metrics;
//! - [`learned`]: the learned score field: training maps, the input image, the U-net, its
//!   training, and the field sources a run can plan on;
//! - [`io`]: files in: the scenario format and the import of real maps;
//! - [`evaluation`]: the paper's protocol, its baselines and Table 1;
//! - [`app`]: one interactive run under the page and the CLI, and what the teaching views show;
//! - `web` (wasm32 only): the page's wasm API, marshalling only. The CLI is the `heatplan` binary
//!   (`src/cli/`).

pub mod files;
pub mod params;
pub mod seed;

pub mod method;

pub mod learned;

pub mod io;

pub mod evaluation;

pub mod app;

#[cfg(target_arch = "wasm32")]
pub mod web;
