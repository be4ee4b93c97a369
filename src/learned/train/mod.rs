//! Training of the score U-net (native only; `docs/method.md` §4, §5, §11).
//!
//! - Data ([`data`]): random maps generated on the fly in a background thread — half from
//!   [`generate::rich_random`](crate::learned::generate::rich_random) (rectangles, discs, strokes, L/U
//!   shapes, walls with gaps, sealed rooms, 1-4 goals), half from the paper's distribution
//!   ([`generate::paper`](crate::learned::generate::paper), a share of them with a sealed second goal),
//!   a share from the map families ([`crate::learned::families`]) — rendered with
//!   [`render::render`](crate::learned::render::render), targets from the fast solver
//!   [`crate::learned::fields::solved_field`] (the score of the solved heat, sigma-scaled, 20 planes), or
//!   with `far_field_cap` the planner's exact field, the far field included ([`far_field_target`]).
//! - Loss ([`loss`]): dense MSE over free (non-insulator) cells, with optional direction and
//!   close-goal terms and the far-field head's loss. The insulator mask is known at training
//!   time only for the loss; the network sees only the image.
//! - Adam, linear warm-up then cosine decay of the learning rate ([`TrainConfig::lr_at`]).
//! - Reproducible: the weights are initialised from `seed`, and batch `k` is generated from
//!   `(seed, k)` alone, so the same command and seed give the same weights, and a resumed run
//!   continues exactly where the checkpoint left it.
//! - Checkpoints ([`checkpoint`]) every few minutes in the run directory: the weights and the
//!   Adam state in files named by their step and the manifest `state.json` naming them, written
//!   last, so that a run killed at any moment resumes from its last whole checkpoint; with
//!   `loss.csv`, `val.csv` and `loss.png` next to them. Every file goes through
//!   [`crate::files::write_atomic`].
//! - Validation ([`validate`]): held-out maps from a seed stream the training never draws from;
//!   per-level cosine similarity between learned and exact score over free cells reachable from
//!   a goal.

pub mod checkpoint;
pub mod config;
pub mod data;
pub mod logs;
pub mod loss;
pub mod plot;
pub mod run;
pub mod trainer;
pub mod validate;

pub use checkpoint::{export, TrainState};
pub use config::{RunOptions, TrainConfig, Writer, SHIFT_MAX};
pub use data::{
    close_goal_cells, example, example_with, far_field_target, goal_cells, make_batch, random_scene, shifted, Batch, DataMix, Example,
    REACH_GOAL_PX, SHIFT_GOAL_MARGIN,
};
pub use loss::{close_goal_loss, direction_loss, far_head_loss, LossWeights, DIRECTION_LEVELS, FOCAL_GAMMA};
pub use plot::plot_loss;
pub use run::{request_stop, train, TrainReport};
pub use trainer::Trainer;
pub use validate::{field_cosine, reachable_free_cells, validate, validation_scenes, Validation};

pub use crate::learned::model::Target;
