//! Weights as burnpack bytes: save to / load from memory, no file system needed (the browser
//! hands the bytes over, the library embeds `pretrained/heat.bpk`).

use burn::store::{BurnpackStore, HalfPrecisionAdapter, ModuleSnapshot, ModuleStore};
use burn::tensor::{Bytes, DType, Device};

use super::target::Target;
use super::unet::{GoalLayer, UNet, UNetConfig};
use crate::params::{MAX_NETWORK_WIDTH, MAX_WEIGHTS_BYTES};

/// The shipped weights (`pretrained/heat.bpk`, half precision), embedded in the library.
pub static PRETRAINED_BPK: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/pretrained/heat.bpk"));
/// The Gaussian-diffusion baseline's weights (`pretrained/gaussian.bpk`); native builds only
/// (the page fetches them when asked, to keep the wasm small).
#[cfg(not(target_arch = "wasm32"))]
pub static PRETRAINED_GAUSSIAN_BPK: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/pretrained/gaussian.bpk"));
/// The behaviour-cloning baseline's weights (`pretrained/bc.bpk`); native builds only.
#[cfg(not(target_arch = "wasm32"))]
pub static PRETRAINED_BC_BPK: &[u8] = include_bytes!(concat!(env!("CARGO_MANIFEST_DIR"), "/pretrained/bc.bpk"));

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

/// Serialise a network's weights to burnpack bytes (recording no target: see [`to_bytes_for`]).
pub fn to_bytes(model: &UNet, precision: Precision) -> Result<Vec<u8>, String> {
    to_bytes_with(model, precision, None)
}

/// Serialise the weights of a network trained on `target`; the file records the target
/// ([`target_of`]), so that it cannot be loaded as another kind of field.
pub fn to_bytes_for(model: &UNet, precision: Precision, target: Target) -> Result<Vec<u8>, String> {
    to_bytes_with(model, precision, Some(target))
}

fn to_bytes_with(model: &UNet, precision: Precision, target: Option<Target>) -> Result<Vec<u8>, String> {
    let mut store = BurnpackStore::from_bytes(None)
        .metadata("model", "heatplan-unet")
        .metadata("width", model_width(model).to_string())
        .metadata(GROUPS_KEY, model.config().groups.to_string());
    if model.config().goal_layer != GoalLayer::OnTop {
        store = store.metadata(GOAL_LAYER_KEY, model.config().goal_layer.name());
    }
    if let Some(t) = target {
        store = store.metadata(TARGET_KEY, t.name());
    }
    if precision == Precision::F16 {
        store = store.with_to_adapter(HalfPrecisionAdapter::new());
    }
    model.save_into(&mut store).map_err(|e| format!("cannot serialise the weights: {e}"))?;
    let bytes = store.get_bytes().map_err(|e| format!("cannot serialise the weights: {e}"))?;
    Ok(bytes.to_vec())
}

/// The metadata key of the GroupNorm group count (files without it have 8).
const GROUPS_KEY: &str = "groups";

/// The metadata key of the goal markers' layer in the network's input image (files without it:
/// [`GoalLayer::OnTop`]).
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

/// Load burnpack bytes (f32 or f16) into a network of the given architecture on `device`. The
/// bytes and the architecture are checked first ([`check_size`], [`check_config`]): a file that
/// does not fit is an error, never a panic or an allocation past the limits.
pub fn from_bytes(bytes: &[u8], config: &UNetConfig, device: &Device) -> Result<UNet, String> {
    check_size(bytes.len())?;
    check_config(config)?;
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

/// Write weights to a file (native only), creating the parent directory; the file is written
/// whole or not at all, never through a link or onto a device ([`crate::files::write_atomic`]).
#[cfg(not(target_arch = "wasm32"))]
pub fn save_file(model: &UNet, path: &std::path::Path, precision: Precision) -> Result<(), String> {
    write_file(path, &to_bytes(model, precision)?)
}

/// [`save_file`] for a network trained on `target`, which the file records ([`to_bytes_for`]).
#[cfg(not(target_arch = "wasm32"))]
pub fn save_file_for(model: &UNet, path: &std::path::Path, precision: Precision, target: Target) -> Result<(), String> {
    write_file(path, &to_bytes_for(model, precision, target)?)
}

#[cfg(not(target_arch = "wasm32"))]
fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        }
    }
    crate::files::write_atomic(path, bytes)
}

/// Read weights from a file (native only), at most [`MAX_WEIGHTS_BYTES`] of it.
#[cfg(not(target_arch = "wasm32"))]
pub fn load_file(path: &std::path::Path, config: &UNetConfig, device: &Device) -> Result<UNet, String> {
    let bytes = read_file(path).map_err(|e| format!("{}: {e}", path.display()))?;
    from_bytes(&bytes, config, device)
}

/// The bytes of a weight file (native only): at most [`MAX_WEIGHTS_BYTES`] + 1 bytes are read,
/// so a larger file, or a device such as `/dev/zero`, is refused at once. The error does not
/// name the file (the caller does).
#[cfg(not(target_arch = "wasm32"))]
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>, String> {
    let bytes = crate::files::read_at_most(path, MAX_WEIGHTS_BYTES as u64).map_err(|e| format!("cannot read: {e}"))?;
    check_size(bytes.len())?;
    Ok(bytes)
}

/// Weight bytes must be at most [`MAX_WEIGHTS_BYTES`] long.
pub fn check_size(len: usize) -> Result<(), String> {
    if len > MAX_WEIGHTS_BYTES {
        return Err(format!("larger than {MAX_WEIGHTS_BYTES} bytes (params::MAX_WEIGHTS_BYTES): not a weight file of this network"));
    }
    Ok(())
}

/// Whether a network of `config` can be built: a base width in 1..=[`MAX_NETWORK_WIDTH`], a
/// GroupNorm group count that divides it (every norm has a multiple of the width's channels)
/// and a 3 x 3 or 4 x 4 down-sampling. The architecture comes from a file's shapes and
/// metadata, which may hold anything.
pub fn check_config(config: &UNetConfig) -> Result<(), String> {
    let w = config.width;
    if !(1..=MAX_NETWORK_WIDTH).contains(&w) {
        return Err(format!(
            "the weights' network has width {w}; this build loads widths 1..={MAX_NETWORK_WIDTH} (params::MAX_NETWORK_WIDTH)"
        ));
    }
    if config.groups == 0 || !w.is_multiple_of(config.groups) {
        return Err(format!(
            "the weights' metadata has {GROUPS_KEY} = {}, which does not divide the network's width {w} (each GroupNorm needs whole groups)",
            config.groups
        ));
    }
    if !(3..=4).contains(&config.down_kernel) {
        return Err(format!("the weights' down-sampling is {0} x {0}; the network has 3 x 3 or 4 x 4", config.down_kernel));
    }
    Ok(())
}

/// The metadata key of what the network was trained on ([`Target::name`]).
const TARGET_KEY: &str = "target";

/// The output biases (`out_conv.bias`, 20 values) of the shipped files, which record no
/// target: a file with these biases (to 0.1%, so the full-precision file of the same training
/// too) is that file. Any other training ends with other biases. `tests` below check them
/// against the embedded files.
const SHIPPED_HEAD_BIASES: [(Target, [f32; 20]); 3] = [
    (
        Target::Heat,
        [
            0.0,
            0.001332283,
            0.0,
            -0.03302002,
            0.0,
            -0.006469727,
            0.0,
            -7.587671e-05,
            0.0,
            -0.00920105,
            0.0,
            -0.015296936,
            0.0,
            -0.018585205,
            0.0,
            -0.020431519,
            0.0,
            -0.021347046,
            0.0,
            -0.021408081,
        ],
    ),
    (
        Target::Bc,
        [
            -0.003458023,
            0.033691406,
            0.003292084,
            0.004226685,
            0.006381989,
            -0.002283096,
            -0.0008935928,
            -0.0022296906,
            0.002433777,
            0.03643799,
            -0.014022827,
            -0.012084961,
            0.02458191,
            0.008842468,
            0.005260468,
            0.02027893,
            0.021865845,
            0.014190674,
            0.0025367737,
            0.032196045,
        ],
    ),
    (
        Target::Gaussian,
        [
            -0.02319336,
            0.021621704,
            -0.0075263977,
            -0.0062446594,
            -0.017456055,
            -0.024368286,
            -0.024749756,
            -0.024459839,
            -0.0020961761,
            0.04055786,
            -0.03031921,
            -0.03543091,
            0.027648926,
            -0.007202148,
            -0.014984131,
            0.01713562,
            0.026107788,
            -0.0023326874,
            -0.010971069,
            0.030227661,
        ],
    ),
];

/// What the network of these weights was trained on, if the file tells: the `target` key of
/// its metadata ([`to_bytes_for`]), or for the shipped files, which have no key, their output
/// biases ([`SHIPPED_HEAD_BIASES`]). None for any other file without the key.
pub fn target_of(bytes: &[u8]) -> Result<Option<Target>, String> {
    let unreadable = |e: burn_pack::Error| format!("cannot read the weights: {e}");
    let reader = burn_pack::Reader::from_bytes(Bytes::from_bytes_vec(bytes.to_vec())).map_err(unreadable)?;
    if let Some(v) = reader.metadata().get(TARGET_KEY) {
        return v.parse::<Target>().map(Some).map_err(|e| format!("the weights' metadata has {TARGET_KEY} = {v:?}: {e}"));
    }
    let tensors = reader.into_tensors().map_err(unreadable)?;
    let Some(bias) = tensors.iter().find(|t| t.name == "out_conv.bias").and_then(values) else { return Ok(None) };
    let close = |a: &[f32], b: &[f32; 20]| a.len() == 20 && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-3 * y.abs() + 1e-6);
    Ok(SHIPPED_HEAD_BIASES.iter().find(|(_, b)| close(&bias, b)).map(|(t, _)| *t))
}

/// A small tensor's values as f32 (f32 or f16 files; None for another type).
fn values(t: &burn_pack::Tensor) -> Option<Vec<f32>> {
    let bytes = t.to_bytes().ok()?;
    match t.dtype {
        DType::F32 => Some(bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()),
        DType::F16 => Some(bytes.chunks_exact(2).map(|c| burn::tensor::f16::from_le_bytes([c[0], c[1]]).to_f32()).collect()),
        _ => None,
    }
}

/// What a target's field is called in messages.
fn field_name(target: Target) -> &'static str {
    match target {
        Target::Heat => "the heat kernel's score field (heat.bpk)",
        Target::Gaussian => "the Gaussian-diffusion baseline's field (gaussian.bpk)",
        Target::Bc => "the behaviour-cloning baseline's policy (bc.bpk)",
    }
}

/// The weights of a network trained on `target`, checked before use: the size, the
/// architecture of the file's shapes and metadata ([`config_of`], [`check_config`]), every
/// tensor's shape ([`from_bytes`]) and what it was trained on ([`target_of`]: the weights of
/// another field are refused, saying what they are).
pub fn from_bytes_for(bytes: &[u8], target: Target, device: &Device) -> Result<UNet, String> {
    check_size(bytes.len())?;
    if let Some(t) = target_of(bytes)? {
        if t != target {
            return Err(format!("these are the weights of {}, not of {}", field_name(t), field_name(target)));
        }
    }
    from_bytes_any(bytes, device)
}

fn model_width(model: &UNet) -> usize {
    model.width()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(not(target_arch = "wasm32"))]
    #[test]
    fn the_shipped_files_are_known_by_their_head_biases() {
        for (t, _) in SHIPPED_HEAD_BIASES {
            let bytes = pretrained_bytes(t).unwrap();
            assert_eq!(target_of(bytes).unwrap(), Some(t), "{}", t.name());
        }
    }

    #[test]
    fn the_target_key_names_the_field_and_a_wrong_one_is_refused() {
        let device = super::super::backend::device();
        let net = UNet::new(&UNetConfig::default(), &device);
        for t in [Target::Heat, Target::Gaussian, Target::Bc] {
            let bytes = to_bytes_for(&net, Precision::F16, t).unwrap();
            assert_eq!(target_of(&bytes).unwrap(), Some(t));
            assert!(from_bytes_for(&bytes, t, &device).is_ok());
            let other = if t == Target::Heat { Target::Bc } else { Target::Heat };
            let err = from_bytes_for(&bytes, other, &device).unwrap_err();
            assert!(err.contains(field_name(t)) && err.contains(&format!("not of {}", field_name(other))), "{err}");
        }
        // A file without the key and of no shipped training is taken as what it is asked for.
        assert_eq!(target_of(&to_bytes(&net, Precision::F32).unwrap()).unwrap(), None);
    }

    #[test]
    fn a_group_count_that_does_not_divide_the_width_is_an_error() {
        for (groups, ok) in [(8, true), (16, true), (5, false), (32, false), (0, false)] {
            let r = check_config(&UNetConfig { groups, ..UNetConfig::default() });
            assert_eq!(r.is_ok(), ok, "{groups}: {r:?}");
        }
        assert!(check_config(&UNetConfig { width: MAX_NETWORK_WIDTH + 1, groups: 1, ..UNetConfig::default() }).is_err());
        assert!(check_config(&UNetConfig { down_kernel: 1000, ..UNetConfig::default() }).is_err());
        assert!(check_size(MAX_WEIGHTS_BYTES + 1).is_err() && check_size(MAX_WEIGHTS_BYTES).is_ok());
    }
}
