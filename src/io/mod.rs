//! Files in and out: the scenario format, the import of real map files, and output files
//! written whole or not at all.
//!
//! - [`scenario`]: the scenario JSON format (`docs/method.md` §10) and its validation;
//! - [`import`]: real map files (ROS map_server, Moving AI `.map`, images) to scenarios;
//! - [`files`]: output files written whole or not at all, never over an input (native only).

#[cfg(not(target_arch = "wasm32"))]
pub mod files;
pub mod import;
pub mod scenario;
