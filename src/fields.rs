//! Field sources: which score field a run plans on, and how it is computed for a scene.
//!
//! The exact insulator heat kernel and the plain Gaussian kernel are computed from the map and
//! the goals; the learned field reads the rendered image alone (see [`crate::model`]).

use crate::heat;
use crate::map::Scene;
use crate::score::ScoreGrid;

/// The score fields a planner can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldKind {
    /// The insulator heat kernel solved from the map (the upper bound).
    Exact,
    /// The U-net's prediction from the rendered image alone.
    Learned,
    /// The analytic Gaussian kernel at the goals, blind to obstacles (the baseline's kernel).
    Gaussian,
    /// The Gaussian-diffusion baseline's U-net: the plain Gaussian kernel learned from the
    /// image alone (`pretrained/gaussian.bpk`).
    #[serde(rename = "learned-gaussian")]
    LearnedGaussian,
}

crate::named_enum!(FieldKind, "field", {
    Exact => "exact",
    Learned => "learned",
    Gaussian => "gaussian",
    LearnedGaussian => "learned-gaussian",
});

impl FieldKind {
    /// The network behind a learned field.
    pub fn network(self) -> Option<crate::model::Target> {
        match self {
            FieldKind::Learned => Some(crate::model::Target::Heat),
            FieldKind::LearnedGaussian => Some(crate::model::Target::Gaussian),
            FieldKind::Exact | FieldKind::Gaussian => None,
        }
    }
}

/// Fields that need only the scene (no network).
pub fn analytic_field(kind: FieldKind, scene: &Scene) -> Option<ScoreGrid> {
    match kind {
        FieldKind::Exact => Some(heat::exact_field(scene)),
        FieldKind::Gaussian => Some(heat::gaussian_field(scene)),
        FieldKind::Learned | FieldKind::LearnedGaussian => None,
    }
}
