//! What the front ends drive: one interactive run, and what the teaching views show.
//!
//! - [`session`]: one interactive run (scene, field, sampler, particle states), under the page;
//! - [`inspect`]: what the teaching views show (cross-sections, field angle errors, run history).

pub mod inspect;
pub mod session;
