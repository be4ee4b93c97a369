//! [`Trainer`]: a network with its Adam state, one optimiser step at a time.

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};

use super::data::Batch;
use super::loss::{tensors, total_loss, LossWeights};
use crate::learned::model::backend;
use crate::learned::model::mirror;
use crate::learned::model::unet::{UNet, UNetConfig};
use crate::learned::model::LearnedField;
pub use crate::learned::model::Target;

/// A network with its Adam state on the autodiff device: one optimiser step at a time.
pub struct Trainer {
    /// The network being trained (autodiff device).
    pub model: UNet,
    /// Adam.
    pub optim: burn::optim::ModuleOptimizer,
    /// What it learns.
    pub target: Target,
    /// Project the weights after every step onto the mirror-equivariant ones
    /// ([`TrainConfig::mirror_equivariant`]).
    pub mirror: bool,
    /// What the loss weighs ([`TrainConfig::loss_weights`]).
    pub loss_weights: LossWeights,
    pub(super) device: backend::Device,
}

impl Trainer {
    /// A fresh network initialised from `seed`, with a fresh Adam.
    pub fn new(config: &UNetConfig, seed: u64, target: Target) -> Trainer {
        let device = backend::train_device();
        device.seed(seed);
        Trainer {
            model: UNet::new(config, &device),
            optim: AdamConfig::new().init(),
            target,
            mirror: false,
            loss_weights: LossWeights::default(),
            device,
        }
    }

    /// Keep the weights mirror-equivariant from now on (projects them at once).
    pub fn mirror_equivariant(mut self) -> Result<Trainer, String> {
        if let Some(why) = mirror::unsupported(&self.model.config()) {
            return Err(format!("--mirror-equivariant: {why}"));
        }
        self.model = mirror::project(self.model);
        self.mirror = true;
        Ok(self)
    }

    /// One Adam step on `batch` at learning rate `lr`; returns the batch loss before the step.
    pub fn step(&mut self, batch: &Batch, lr: f64) -> f32 {
        let (x, y, m) = tensors(batch, &self.device);
        let loss = total_loss(&self.model, x, y, m, self.target, &self.loss_weights);
        let loss_v = loss.clone().into_scalar::<f32>();
        let grads = GradientsParams::from_grads(loss.backward(), &self.model);
        self.model = self.optim.step(lr, self.model.clone(), grads);
        if self.mirror {
            self.model = mirror::project(self.model.clone());
        }
        loss_v
    }

    /// The training loss on `batch` without a step.
    pub fn loss(&self, batch: &Batch) -> f32 {
        let device = backend::device();
        let (x, y, m) = tensors(batch, &device);
        total_loss(&self.model.valid(), x, y, m, self.target, &self.loss_weights).into_scalar::<f32>()
    }

    /// The current network as an inference field.
    pub fn field(&self) -> LearnedField {
        LearnedField::new_for(self.model.valid(), backend::device(), self.target)
    }
}
