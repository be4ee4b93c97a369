//! The learned score field: image -> the ten levels' score fields in one forward pass.
//!
//! The planner sees only the image: nothing is zeroed from knowledge of the map (the exact
//! field is zero inside insulators; the network has to learn that from the black pixels).

use burn::tensor::{Device, Tensor, TensorData};
use image::RgbImage;

use super::backend;
use super::unet::{UNet, UNetConfig, OUT_CHANNELS};
use super::weights;
use crate::params::{CELLS, SIZE};
use crate::render::input_planes;
use crate::score::ScoreGrid;

/// A trained U-net with its device: computes [`ScoreGrid`]s from images.
#[derive(Debug)]
pub struct LearnedField {
    model: UNet,
    device: Device,
}

impl LearnedField {
    /// Wrap a network (moved to inference mode) running on `device`.
    pub fn new(model: UNet, device: Device) -> LearnedField {
        LearnedField {
            model: burn::module::Module::valid(&model),
            device,
        }
    }

    /// The shipped weights (embedded `pretrained/heat.bpk`) on the default device.
    pub fn pretrained() -> Result<LearnedField, String> {
        let device = backend::device();
        Ok(LearnedField::new(weights::pretrained(&device)?, device))
    }

    /// Weights handed over as burnpack bytes (e.g. fetched by the web page).
    pub fn from_bytes(bytes: &[u8]) -> Result<LearnedField, String> {
        let device = backend::device();
        Ok(LearnedField::new(
            weights::from_bytes(bytes, &UNetConfig::default(), &device)?,
            device,
        ))
    }

    /// The network.
    pub fn model(&self) -> &UNet {
        &self.model
    }

    /// Number of trainable parameters.
    pub fn num_params(&self) -> usize {
        burn::module::Module::num_params(&self.model)
    }

    /// Score fields of all ten levels for one image (one forward pass).
    pub fn fields(&self, img: &RgbImage) -> ScoreGrid {
        self.fields_from_planes(&input_planes(img), 1)
            .pop()
            .expect("one field")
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
        let out = self.raw_from_planes(planes, n);
        out.chunks(OUT_CHANNELS * CELLS)
            .map(ScoreGrid::from_sigma_scaled)
            .collect()
    }

    /// The raw network output (sigma-scaled, `n x 20 x 64 x 64`) for planar RGB input.
    pub fn raw_from_planes(&self, planes: &[f32], n: usize) -> Vec<f32> {
        assert_eq!(
            planes.len(),
            n * 3 * CELLS,
            "expected {n} x 3 x 64 x 64 input planes"
        );
        let x = Tensor::<4>::from_data(
            TensorData::new(planes.to_vec(), [n, 3, SIZE, SIZE]),
            &self.device,
        );
        self.model
            .forward(x)
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32 output")
    }
}
