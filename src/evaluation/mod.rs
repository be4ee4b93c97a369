//! The paper's evaluation (`docs/method.md` §8-§9): the protocol, the baselines and Table 1.
//!
//! - [`eval`]: the evaluation protocol;
//! - [`baselines`]: behaviour cloning, Gaussian diffusion, Gaussian diffusion + RRT*;
//! - [`table`]: the paper's Table 1, every method on the same episodes.

pub mod baselines;
pub mod eval;
pub mod table;
