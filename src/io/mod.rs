//! Files in: the scenario format and the import of real map files (output files are written
//! by [`crate::files`]).
//!
//! - [`scenario`]: the scenario JSON format (`docs/method.md` §10) and its validation;
//! - [`import`]: real map files (ROS map_server, Moving AI `.map`, images) to scenarios;

pub mod import;
pub mod scenario;
