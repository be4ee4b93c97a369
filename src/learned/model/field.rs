//! The learned score field: image -> the ten levels' score fields in one forward pass.
//!
//! The planner sees only the image: nothing is zeroed from knowledge of the map (the exact
//! field is zero inside insulators; the network has to learn that from the black pixels).

use burn::tensor::{Device, Tensor, TensorData};
use image::RgbImage;

use super::backend;
use super::far;
use super::target::{channel_scale, Target};
use super::unet::{UNet, OUT_CHANNELS};
use super::weights;
use crate::learned::render::input_planes;
use crate::method::map::Grid;
use crate::method::score::ScoreGrid;
use crate::params::{CELLS, FAR_ROUTE_SIGMAS, SIZE};

/// A trained U-net with its device and what it was trained on: computes [`ScoreGrid`]s (or,
/// for behaviour cloning, displacement fields) from images.
#[derive(Debug)]
pub struct LearnedField {
    model: UNet,
    device: Device,
    target: Target,
}

impl LearnedField {
    /// Wrap a heat-kernel network (moved to inference mode) running on `device`.
    pub fn new(model: UNet, device: Device) -> LearnedField {
        LearnedField::new_for(model, device, Target::Heat)
    }

    /// Wrap a network trained on `target`.
    pub fn new_for(model: UNet, device: Device, target: Target) -> LearnedField {
        LearnedField { model: burn::module::Module::valid(&model), device, target }
    }

    /// The shipped heat-kernel weights (embedded `pretrained/heat.bpk`) on the default device.
    pub fn pretrained() -> Result<LearnedField, String> {
        LearnedField::pretrained_for(Target::Heat)
    }

    /// The shipped weights of a network, if this build embeds them.
    pub fn pretrained_for(target: Target) -> Result<LearnedField, String> {
        let bytes = weights::pretrained_bytes(target).ok_or_else(|| format!("this build carries no {} weights", target.name()))?;
        LearnedField::from_bytes_for(bytes, target)
    }

    /// Heat-kernel weights handed over as burnpack bytes (e.g. fetched by the web page).
    pub fn from_bytes(bytes: &[u8]) -> Result<LearnedField, String> {
        LearnedField::from_bytes_for(bytes, Target::Heat)
    }

    /// Weights of a network trained on `target`, as burnpack bytes.
    pub fn from_bytes_for(bytes: &[u8], target: Target) -> Result<LearnedField, String> {
        LearnedField::from_bytes_on(bytes, target, backend::device())
    }

    /// Weights of a network trained on `target`, running on `device` (e.g. one of
    /// [`backend::cpu_devices`], to compare backends in one process).
    pub fn from_bytes_on(bytes: &[u8], target: Target, device: Device) -> Result<LearnedField, String> {
        Ok(LearnedField::new_for(weights::from_bytes_for(bytes, target, &device)?, device, target))
    }

    /// The network's input image of a scene: [`crate::learned::render::render_with`] with the goal layer
    /// it was trained on.
    pub fn input_image(&self, scene: &crate::method::map::Scene, seed: u64) -> RgbImage {
        crate::learned::render::render_with(scene, seed, self.model.config().goal_layer)
    }

    /// The same network shown images with the goal markers on `layer` ([`UNet::with_goal_layer`]).
    pub fn with_goal_layer(self, layer: crate::learned::render::GoalLayer) -> LearnedField {
        LearnedField { model: self.model.with_goal_layer(layer), ..self }
    }

    /// What the network was trained on.
    pub fn target(&self) -> Target {
        self.target
    }

    /// The network.
    pub fn model(&self) -> &UNet {
        &self.model
    }

    /// Number of trainable parameters.
    pub fn num_params(&self) -> usize {
        burn::module::Module::num_params(&self.model)
    }

    /// Score fields of all ten levels for one image (one forward pass). With a far-field head
    /// ([`super::far`]) the far field is taken along the routes it reads.
    pub fn fields(&self, img: &RgbImage) -> ScoreGrid {
        self.fields_from_planes(&input_planes(img), 1).pop().expect("one field")
    }

    /// Score fields for several images (one batched forward pass).
    pub fn fields_batch(&self, imgs: &[RgbImage]) -> Vec<ScoreGrid> {
        let mut planes = Vec::with_capacity(imgs.len() * 3 * CELLS);
        for img in imgs {
            planes.extend(input_planes(img));
        }
        self.fields_from_planes(&planes, imgs.len())
    }

    /// Score fields from `n` images given as planar RGB in [0, 1] (`n x 3 x 64 x 64`).
    pub fn fields_from_planes(&self, planes: &[f32], n: usize) -> Vec<ScoreGrid> {
        if n == 0 {
            return Vec::new();
        }
        let (out, far) = self.raw_and_far_from_planes(planes, n);
        let mut grids: Vec<ScoreGrid> =
            out.chunks(OUT_CHANNELS * CELLS).map(|planes| ScoreGrid::from_sigma_scaled(Grid::PAPER, planes)).collect();
        if let Some(far) = far {
            for (grid, logits) in grids.iter_mut().zip(far.chunks(2 * CELLS)) {
                let (ins, goals) = far::read(logits, Grid::PAPER);
                crate::method::geodesic::far_field_by_route(&ins, &goals, FAR_ROUTE_SIGMAS, grid);
            }
        }
        grids
    }

    /// The raw network output (the target's units: sigma-scaled scores, or px displacements for
    /// behaviour cloning; `n x 20 x 64 x 64`) for planar RGB input.
    pub fn raw_from_planes(&self, planes: &[f32], n: usize) -> Vec<f32> {
        self.raw_of(self.forward_planes(planes, n).fields)
    }

    /// [`LearnedField::raw_from_planes`] and the far-field head's logits (`n x 2 x 64 x 64`;
    /// None without a head, or for a network that was not trained on the heat kernel).
    pub fn raw_and_far_from_planes(&self, planes: &[f32], n: usize) -> (Vec<f32>, Option<Vec<f32>>) {
        let out = self.forward_planes(planes, n);
        let far = out.far_logits.filter(|_| self.target == Target::Heat).map(|l| l.into_data().try_to_vec::<f32>().expect("f32 logits"));
        (self.raw_of(out.fields), far)
    }

    /// One forward pass of `n` images given as planar RGB.
    fn forward_planes(&self, planes: &[f32], n: usize) -> super::unet::Outputs {
        assert_eq!(planes.len(), n * 3 * CELLS, "expected {n} x 3 x 64 x 64 input planes");
        self.model.forward_all(Tensor::<4>::from_data(TensorData::new(planes.to_vec(), [n, 3, SIZE, SIZE]), &self.device))
    }

    /// The head's output in the target's units.
    fn raw_of(&self, fields: Tensor<4>) -> Vec<f32> {
        (fields * channel_scale(self.target, &self.device)).into_data().try_to_vec::<f32>().expect("f32 output")
    }

    /// The same network without its far-field head ([`UNet::without_far_head`]).
    pub fn without_far_head(self) -> LearnedField {
        LearnedField { model: self.model.without_far_head(), ..self }
    }
}
