//! What a network of this architecture has been trained to predict: the heat kernel's score
//! (the method), the plain Gaussian kernel's score or the expert's displacement (the baselines).

use crate::params::{sigma_px, LEVELS};

/// Typical size (RMS over free cells of random training maps) of each level's sigma-scaled
/// target. The head predicts the target divided by this scale, so every level's output is O(1)
/// and the training loss weighs the ten levels equally (with the raw sigma-scaled MSE, the wall
/// spikes of the top level, up to 500, would outweigh the level-0 field, RMS 1.8, 100 to 1).
pub const LEVEL_SCALE: [f32; LEVELS] = [1.8, 2.15, 2.75, 3.6, 4.85, 6.5, 8.4, 10.9, 14.1, 17.8];

/// What the network learns to predict (one U-net architecture for all three).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    /// The insulator heat kernel's sigma-scaled score (this project's method).
    #[default]
    Heat,
    /// The plain Gaussian kernel's sigma-scaled score, blind to obstacles (the Gaussian
    /// diffusion baseline); its loss covers every cell, obstacles included.
    Gaussian,
    /// The expert's displacement toward one goal picked at random (the behaviour-cloning
    /// baseline), in px per step.
    Bc,
}

impl Target {
    pub fn name(self) -> &'static str {
        match self {
            Target::Heat => "heat",
            Target::Gaussian => "gaussian",
            Target::Bc => "bc",
        }
    }

    /// Typical size (RMS over the loss cells of random maps) of each level's target. The head
    /// predicts the target divided by it, so every output is O(1) and the training loss weighs
    /// the ten levels equally. For the heat kernel it is [`LEVEL_SCALE`]; the
    /// Gaussian target `(goal - x) / sigma_i` is about 20 px / sigma_i; the expert's unit step
    /// has components of RMS about 0.7 px at every level.
    pub fn output_scale(self) -> [f32; LEVELS] {
        match self {
            Target::Heat => LEVEL_SCALE,
            Target::Gaussian => std::array::from_fn(|i| 20.0 / sigma_px(i)),
            Target::Bc => [0.7; LEVELS],
        }
    }
}

impl std::str::FromStr for Target {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "heat" => Ok(Target::Heat),
            "gaussian" => Ok(Target::Gaussian),
            "bc" => Ok(Target::Bc),
            other => Err(format!("unknown target '{other}' (expected heat, gaussian or bc)")),
        }
    }
}

/// `[1, 20, 1, 1]`: the output scale of each channel (both components of a level share it).
pub fn channel_scale(target: Target, device: &burn::tensor::Device) -> burn::tensor::Tensor<4> {
    let s = target.output_scale();
    let v: Vec<f32> = (0..2 * LEVELS).map(|c| s[c / 2]).collect();
    burn::tensor::Tensor::from_data(burn::tensor::TensorData::new(v, [1, 2 * LEVELS, 1, 1]), device)
}
