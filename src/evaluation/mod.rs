//! The paper's evaluation (`docs/method.md` §8-§9): the protocol, the baselines and Table 1.
//!
//! - [`eval`]: the evaluation protocol;
//! - [`baselines`]: behaviour cloning, Gaussian diffusion, Gaussian diffusion + RRT*;
//! - [`bench_maps`]: the maps of the solver's benchmarks and size tests (rich maps tiled to any size);
//! - [`table`]: the paper's Table 1, every method on the same episodes.

pub mod baselines;
pub mod bench_maps;
pub mod eval;
pub mod table;
