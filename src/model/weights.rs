//! Weights as burnpack bytes: save to / load from memory, no file system needed (the browser
//! hands the bytes over, the library embeds `pretrained/heat.bpk`).

use burn::store::{BurnpackStore, HalfPrecisionAdapter, ModuleSnapshot, ModuleStore};
use burn::tensor::{Bytes, DType, Device};

use super::target::Target;
use super::unet::{GoalLayer, UNet, UNetConfig};

/// The shipped weights (`pretrained/heat.bpk`, half precision), embedded in the library.
pub static PRETRAINED_BPK: &[u8] = include_bytes!("../../pretrained/heat.bpk");
/// The Gaussian-diffusion baseline's weights (`pretrained/gaussian.bpk`); native builds only
/// (the page fetches them when asked, to keep the wasm small).
#[cfg(not(target_arch = "wasm32"))]
pub static PRETRAINED_GAUSSIAN_BPK: &[u8] = include_bytes!("../../pretrained/gaussian.bpk");
/// The behaviour-cloning baseline's weights (`pretrained/bc.bpk`); native builds only.
#[cfg(not(target_arch = "wasm32"))]
pub static PRETRAINED_BC_BPK: &[u8] = include_bytes!("../../pretrained/bc.bpk");

/// The embedded weights of a network, if this build carries them.
pub fn pretrained_bytes(target: Target) -> Option<&'static [u8]> {
    match target {
        Target::Heat => Some(PRETRAINED_BPK),
        #[cfg(not(target_arch = "wasm32"))]
        Target::Gaussian => Some(PRETRAINED_GAUSSIAN_BPK),
        #[cfg(not(target_arch = "wasm32"))]
        Target::Bc => Some(PRETRAINED_BC_BPK),
        #[cfg(target_arch = "wasm32")]
        _ => None,
    }
}

/// Storage precision of a weight file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// 32-bit floats (checkpoints).
    F32,
    /// 16-bit floats (shipped weights: half the size).
    F16,
}

/// Serialise a network's weights to burnpack bytes.
pub fn to_bytes(model: &UNet, precision: Precision) -> Result<Vec<u8>, String> {
    let mut store = BurnpackStore::from_bytes(None)
        .metadata("model", "heatplan-unet")
        .metadata("width", model_width(model).to_string())
        .metadata(GROUPS_KEY, model.config().groups.to_string());
    if model.config().goal_layer != GoalLayer::OnTop {
        store = store.metadata(GOAL_LAYER_KEY, model.config().goal_layer.name());
    }
    if precision == Precision::F16 {
        store = store.with_to_adapter(HalfPrecisionAdapter::new());
    }
    model.save_into(&mut store).map_err(|e| format!("cannot serialise the weights: {e}"))?;
    let bytes = store.get_bytes().map_err(|e| format!("cannot serialise the weights: {e}"))?;
    Ok(bytes.to_vec())
}

/// The metadata key of the GroupNorm group count (files written before it have 8).
const GROUPS_KEY: &str = "groups";

/// The metadata key of the goal markers' layer in the network's input image (files without it:
/// [`GoalLayer::OnTop`], the only rendering before session 13).
const GOAL_LAYER_KEY: &str = "goal_layer";

/// The architecture a weight file holds, read in one pass over its header: from the tensors'
/// shapes the base width (the stem), the far-field head if any and the down-sampling kernel
/// (the first down-sampling convolution); from its metadata the GroupNorm groups, which no
/// shape holds (files without the key have the default, 8). A file with a stage this network
/// does not have (`recur.*`, `reach.*` tensors) is refused.
pub fn config_of(bytes: &[u8]) -> Result<UNetConfig, String> {
    let unreadable = |e: burn_pack::Error| format!("cannot read the weights: {e}");
    let reader = burn_pack::Reader::from_bytes(Bytes::from_bytes_vec(bytes.to_vec())).map_err(unreadable)?;
    let plain = UNetConfig::default();
    let count = |key: &str, default: usize| match reader.metadata().get(key) {
        None => Ok(default),
        Some(v) => {
            v.parse().ok().filter(|&g| g > 0).ok_or_else(|| format!("the weights' metadata has {key} = {v:?}, not a positive count"))
        }
    };
    let groups = count(GROUPS_KEY, plain.groups)?;
    let goal_layer = match reader.metadata().get(GOAL_LAYER_KEY) {
        None => GoalLayer::OnTop,
        Some(v) => v.parse::<GoalLayer>().map_err(|e| format!("the weights' metadata has goal_layer = {v:?}: {e}"))?,
    };
    // Zero-copy views: no tensor data is read.
    let tensors = reader.into_tensors().map_err(unreadable)?;
    let dim = |name: &str, d: usize| tensors.iter().find(|t| t.name == name).and_then(|t| t.shape.get(d).copied());
    let width = dim("stem.weight", 0).ok_or("not a heatplan U-net: the weights have no stem.weight")?;
    if let Some(t) = tensors.iter().find(|t| t.name.starts_with("recur.") || t.name.starts_with("reach.")) {
        return Err(format!("the weights hold {}, a stage this network does not have", t.name));
    }
    Ok(UNetConfig {
        width,
        far_head: dim("far.c0.weight", 0).is_some(),
        down_kernel: dim("down0.weight", 2).unwrap_or(plain.down_kernel),
        groups,
        goal_layer,
    })
}

/// Load a network of the architecture the bytes hold (see [`config_of`]).
pub fn from_bytes_any(bytes: &[u8], device: &Device) -> Result<UNet, String> {
    from_bytes(bytes, &config_of(bytes)?, device)
}

/// Warm start: load `bytes` into `model`, where the model may have parts the file lacks (a
/// far-field head added to a finished U-net); those keep their initialisation and are returned.
/// Every tensor the file has must fit.
pub fn load_warm_start(model: &mut UNet, bytes: &[u8]) -> Result<Vec<String>, String> {
    load(model, bytes, true)
}

/// Load burnpack bytes (f32 or f16) into a network of the given architecture on `device`.
pub fn from_bytes(bytes: &[u8], config: &UNetConfig, device: &Device) -> Result<UNet, String> {
    let mut model = UNet::new(config, device);
    load_into(&mut model, bytes)?;
    Ok(model)
}

/// Load burnpack bytes into an existing network (shapes must match, nothing may be missing).
pub fn load_into(model: &mut UNet, bytes: &[u8]) -> Result<(), String> {
    let missing = load(model, bytes, false)?;
    if !missing.is_empty() {
        return Err(format!("weights are missing tensors: {missing:?}"));
    }
    Ok(())
}

/// Load f32 or f16 burnpack bytes into `model`; returns the model's tensors the file lacks
/// (an error unless `partial`).
fn load(model: &mut UNet, bytes: &[u8], partial: bool) -> Result<Vec<String>, String> {
    let mut store = BurnpackStore::from_bytes(Some(Bytes::from_bytes_vec(bytes.to_vec()))).allow_partial(partial);
    // The half-precision adapter casts both ways (f32 -> f16 too), so only f16 files get it.
    let half = store.get_all_tensors().map_err(|e| format!("cannot read the weights: {e}"))?.values().any(|t| t.dtype == DType::F16);
    if half {
        store = store.with_from_adapter(HalfPrecisionAdapter::new());
    }
    let result = model.load_from(&mut store).map_err(|e| format!("cannot load the weights: {e}"))?;
    if !result.errors.is_empty() {
        return Err(format!("cannot load the weights: {:?}", result.errors));
    }
    Ok(result.missing.iter().map(|m| format!("{m:?}")).collect())
}

/// Write weights to a file (native only), creating the parent directory.
#[cfg(not(target_arch = "wasm32"))]
pub fn save_file(model: &UNet, path: &std::path::Path, precision: Precision) -> Result<(), String> {
    let bytes = to_bytes(model, precision)?;
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
    }
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, &bytes).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Read weights from a file (native only).
#[cfg(not(target_arch = "wasm32"))]
pub fn load_file(path: &std::path::Path, config: &UNetConfig, device: &Device) -> Result<UNet, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    from_bytes(&bytes, config, device)
}

fn model_width(model: &UNet) -> usize {
    model.width()
}
