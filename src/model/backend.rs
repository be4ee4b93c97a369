//! The one place where the compute backend and device are chosen.
//!
//! burn 0.22 tensors carry their backend in their [`Device`] (chosen at run time), so the model
//! code has no backend type parameter; this module decides which device it runs on:
//!
//! - default (`flex` feature): burn's pure-Rust Flex CPU backend (native and wasm32);
//! - `ndarray` feature: burn's (deprecated) ndarray backend, same model code. If both features
//!   are enabled, ndarray wins, so `--features ndarray` switches backends;
//! - `wgpu` feature: burn's wgpu GPU backend (Vulkan, Metal, DirectX 12; the adapter is wgpu's
//!   default choice, or `CUBECL_WGPU_DEFAULT_DEVICE`), for training a larger model on a GPU;
//! - `cuda` feature: burn's CUDA backend on the default CUDA device (needs the CUDA driver at
//!   run time). It wins over `wgpu`, which wins over the CPU backends.
//!
//! The CPU backends stay the default and the reference (`tests/backend.rs`); the test suite
//! only proves that the GPU builds compile (`cargo check --features wgpu` / `cuda`), since this
//! machine has no GPU.
//!
//! Training wraps the same device in autodiff ([`train_device`], native only).
//! Threads: the Flex backend uses rayon natively; set `RAYON_NUM_THREADS=1` before the first
//! tensor operation for single-threaded timings.

pub use burn::tensor::Device;

/// Name of the backend compiled in ("cuda", "wgpu", "ndarray" or "flex").
pub const BACKEND_NAME: &str = if cfg!(feature = "cuda") {
    "cuda"
} else if cfg!(feature = "wgpu") {
    "wgpu"
} else if cfg!(feature = "ndarray") {
    "ndarray"
} else {
    "flex"
};

/// The inference device (no autodiff).
pub fn device() -> Device {
    #[cfg(feature = "cuda")]
    {
        Device::cuda(burn::tensor::DeviceIndex::Default)
    }
    #[cfg(all(feature = "wgpu", not(feature = "cuda")))]
    {
        Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)
    }
    #[cfg(all(feature = "ndarray", not(any(feature = "cuda", feature = "wgpu"))))]
    {
        #[allow(deprecated)]
        Device::ndarray()
    }
    #[cfg(not(any(feature = "ndarray", feature = "cuda", feature = "wgpu")))]
    {
        Device::flex()
    }
}

/// The training device: [`device`] with autodiff (native only).
#[cfg(not(target_arch = "wasm32"))]
pub fn train_device() -> Device {
    device().autodiff()
}
