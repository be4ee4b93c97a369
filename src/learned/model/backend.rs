//! The one place where the compute backend and device are chosen.
//!
//! burn 0.22 tensors carry their backend in their [`Device`] (chosen at run time), so the model
//! code has no backend type parameter; this module decides which device it runs on:
//!
//! - default (`flex` feature): burn's pure-Rust Flex CPU backend (native and wasm32);
//! - `ndarray` feature: burn's (deprecated) ndarray backend, same model code. With `flex` also
//!   enabled (the default features plus `--features ndarray`) Flex stays the default device and
//!   ndarray is there beside it ([`cpu_devices`]), so one build can compare the two; ndarray is
//!   the default device only when Flex is not compiled in (`--no-default-features --features
//!   ndarray`);
//! - `wgpu` feature: burn's wgpu GPU backend (Vulkan, Metal, DirectX 12; the adapter is wgpu's
//!   default choice, or `CUBECL_WGPU_DEFAULT_DEVICE`), for training a larger model on a GPU;
//! - `cuda` feature: burn's CUDA backend on the default CUDA device (needs the CUDA driver at
//!   run time). It wins over `wgpu`, which wins over the CPU backends.
//!
//! The CPU backends stay the default and the reference (`tests/backend.rs`). This machine has
//! no GPU: the test suite proves that the wgpu build compiles (`cargo check --features wgpu`).
//! The cuda build is not checked here: burn's CUDA stack runs a build script that downloads an
//! LLVM bundle (`tracel-llvm-bundler`), which this machine's network refuses.
//!
//! Training wraps the same device in autodiff ([`train_device`], native only).
//! Threads: the Flex backend uses rayon natively; set `RAYON_NUM_THREADS=1` before the first
//! tensor operation for single-threaded timings.

pub use burn::tensor::Device;

#[cfg(not(any(feature = "flex", feature = "ndarray", feature = "cuda", feature = "wgpu")))]
compile_error!("heatplan needs a backend: the flex feature (default), ndarray, wgpu or cuda");

/// Name of the backend compiled in ("cuda", "wgpu", "ndarray" or "flex").
pub const BACKEND_NAME: &str = if cfg!(feature = "cuda") {
    "cuda"
} else if cfg!(feature = "wgpu") {
    "wgpu"
} else if cfg!(feature = "flex") {
    "flex"
} else {
    "ndarray"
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
    #[cfg(all(feature = "flex", not(any(feature = "cuda", feature = "wgpu"))))]
    {
        Device::flex()
    }
    #[cfg(all(feature = "ndarray", not(any(feature = "flex", feature = "cuda", feature = "wgpu"))))]
    {
        #[allow(deprecated)]
        Device::ndarray()
    }
}

/// Every CPU backend compiled into this build, by name (Flex first when it is there).
// The pushes depend on the features compiled in, so `vec![...]` cannot list them.
#[allow(clippy::vec_init_then_push)]
pub fn cpu_devices() -> Vec<(&'static str, Device)> {
    let mut devices = Vec::new();
    #[cfg(feature = "flex")]
    devices.push(("flex", Device::flex()));
    #[cfg(feature = "ndarray")]
    {
        #[allow(deprecated)]
        devices.push(("ndarray", Device::ndarray()));
    }
    devices
}

/// The training device: [`device`] with autodiff (native only).
#[cfg(not(target_arch = "wasm32"))]
pub fn train_device() -> Device {
    device().autodiff()
}
