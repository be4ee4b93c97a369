//! The one place where the compute backend and device are chosen.
//!
//! burn 0.22 tensors carry their backend in their [`Device`] (chosen at run time), so the model
//! code has no backend type parameter; this module decides which device it runs on:
//!
//! - default (`flex` feature): burn's pure-Rust Flex CPU backend (native and wasm32);
//! - `ndarray` feature: burn's (deprecated) ndarray backend, same model code. If both features
//!   are enabled, ndarray wins, so `--features ndarray` switches backends.
//!
//! Training wraps the same device in autodiff ([`train_device`], native only).
//! Threads: the Flex backend uses rayon natively; set `RAYON_NUM_THREADS=1` before the first
//! tensor operation for single-threaded timings.

pub use burn::tensor::Device;

/// Name of the backend compiled in ("flex" or "ndarray").
pub const BACKEND_NAME: &str = if cfg!(feature = "ndarray") { "ndarray" } else { "flex" };

/// The inference device (no autodiff).
pub fn device() -> Device {
    #[cfg(feature = "ndarray")]
    {
        #[allow(deprecated)]
        Device::ndarray()
    }
    #[cfg(not(feature = "ndarray"))]
    {
        Device::flex()
    }
}

/// The training device: [`device`] with autodiff (native only).
#[cfg(not(target_arch = "wasm32"))]
pub fn train_device() -> Device {
    device().autodiff()
}
