//! Helpers shared by the tests of the learned field (`tests/model.rs`, `tests/training.rs`).
#![allow(dead_code)]

use heatplan::learned::generate::{self, Setting};
use heatplan::learned::model::device;
use heatplan::learned::render::{self, input_planes};

/// A few fixed held-out maps of each kind.
pub fn fixed_scenes() -> Vec<(heatplan::method::map::Scene, u64)> {
    let mut v = Vec::new();
    for s in 0..2u64 {
        v.push((generate::episode(900_000 + s, Setting::Uni), s));
        v.push((generate::episode(910_000 + s, Setting::Multi), s));
        v.push((generate::episode(920_000 + s, Setting::Unreachable), s));
        v.push((generate::rich_episode(930_000 + s), s));
    }
    v
}

/// RGB planes of rendered training maps, as a batch tensor.
pub fn rendered_batch(n: u64) -> burn::tensor::Tensor<4> {
    let mut planes = Vec::new();
    for s in 0..n {
        planes.extend(input_planes(&render::render(&generate::rich_episode(940_000 + s), s)));
    }
    burn::tensor::Tensor::from_data(burn::tensor::TensorData::new(planes, [n as usize, 3, 64, 64]), &device())
}

/// The tests of this file one at a time. burn's device has one random generator per process:
/// `device.seed(s)` and the draws of a network's initial weights (`UNet::new`, also inside every
/// weight load and training start) would interleave between tests running in parallel, and a
/// run's initial weights would depend on the timing (`training_is_reproducible_and_resumable`
/// failed so once).
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}
