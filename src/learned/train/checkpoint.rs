//! A run's checkpoint: the weights (f32) and the Adam state in files named by their step, and
//! the manifest `state.json` that names them with their fingerprints, written last.
//!
//! Every file goes through the run's [`Writer`] (whole or not at all), and the files of the
//! previous checkpoint are removed only after the new manifest is in place, so a kill between
//! any two writes leaves a manifest whose files are all there: the previous checkpoint or the
//! new one, which a resume continues from exactly.

use std::path::{Path, PathBuf};

use burn::optim::AdamConfig;

use super::config::{TrainConfig, Writer};
use super::logs::RunLogs;
use super::plot::plot_loss;
use super::trainer::Trainer;
use crate::learned::model::backend;
use crate::learned::model::unet::{UNet, UNetConfig};
use crate::learned::model::weights::{self, Precision};

/// The manifest of a checkpoint (`state.json`): where the run is and which files hold it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TrainState {
    /// Steps done.
    pub step: usize,
    /// Wall-clock training seconds over all sessions.
    pub elapsed_secs: f64,
    /// The run's configuration.
    pub config: TrainConfig,
    /// The weights' file in the run directory (a manifest without the key: `ckpt.bpk`).
    #[serde(default = "default_weights_file")]
    pub weights: String,
    /// Fingerprint (FNV-1a) of the weights' file (None: not checked).
    #[serde(default)]
    pub weights_fnv: Option<u64>,
    /// The Adam state's file in the run directory (a manifest without the key: `optim.bin`).
    #[serde(default = "default_optim_file")]
    pub optim: String,
    /// Fingerprint (FNV-1a) of the Adam state's file (None: not checked).
    #[serde(default)]
    pub optim_fnv: Option<u64>,
}

fn default_weights_file() -> String {
    "ckpt.bpk".into()
}

fn default_optim_file() -> String {
    "optim.bin".into()
}

impl TrainState {
    /// The state of a fresh run of `config`, before its first step.
    pub fn fresh(config: &TrainConfig) -> TrainState {
        TrainState {
            step: 0,
            elapsed_secs: 0.0,
            config: config.clone(),
            weights: default_weights_file(),
            weights_fnv: None,
            optim: default_optim_file(),
            optim_fnv: None,
        }
    }
}

/// A run's files in its directory.
pub struct RunFiles {
    pub dir: PathBuf,
    /// The manifest.
    pub state: PathBuf,
    pub loss: PathBuf,
    pub val: PathBuf,
    pub plot: PathBuf,
}

impl RunFiles {
    pub fn in_dir(dir: &Path) -> RunFiles {
        RunFiles {
            dir: dir.to_path_buf(),
            state: dir.join("state.json"),
            loss: dir.join("loss.csv"),
            val: dir.join("val.csv"),
            plot: dir.join("loss.png"),
        }
    }

    /// A file the manifest names, which must be a plain name in the run directory.
    fn named(&self, name: &str) -> Result<PathBuf, String> {
        match Path::new(name).file_name() {
            Some(n) if n == name => Ok(self.dir.join(name)),
            _ => Err(format!("{}: names {name:?}, not a file of the run directory", self.state.display())),
        }
    }
}

/// 64-bit FNV-1a: a fingerprint of a checkpoint's file, so a resume notices a foreign one.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// Reads the manifest of the run in `files`.
pub fn read_state(files: &RunFiles) -> Result<TrainState, String> {
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", files.state.display());
    let text = std::fs::read_to_string(&files.state).map_err(|e| at(&e))?;
    serde_json::from_str(&text).map_err(|e| at(&e))
}

/// A checkpoint's file, checked against the manifest's fingerprint.
fn read_checked(files: &RunFiles, name: &str, fnv: Option<u64>, what: &str) -> Result<Vec<u8>, String> {
    let path = files.named(name)?;
    let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    match fnv {
        Some(expected) if fnv1a(&bytes) != expected => {
            Err(format!("{} is not the {what} this checkpoint wrote (fingerprint differs)", path.display()))
        }
        _ => Ok(bytes),
    }
}

/// Writes the checkpoint of `trainer` at `state.step`: the weights, the Adam state and the logs,
/// then the manifest naming them, then removes the previous checkpoint's files and redraws the
/// loss plot. `state` becomes the new manifest.
pub fn save_checkpoint(
    trainer: &Trainer,
    state: &mut TrainState,
    files: &RunFiles,
    logs: &mut RunLogs,
    writer: &Writer,
) -> Result<(), String> {
    let weights_bytes = weights::to_bytes(&trainer.model, Precision::F32)?;
    let optim_bytes = trainer.optim.into_bytes().map_err(|e| format!("optimizer state: {e:?}"))?;
    let next = TrainState {
        weights: format!("ckpt-{:07}.bpk", state.step),
        weights_fnv: Some(fnv1a(&weights_bytes)),
        optim: format!("optim-{:07}.bin", state.step),
        optim_fnv: Some(fnv1a(&optim_bytes)),
        ..state.clone()
    };
    writer.write(&files.named(&next.weights)?, &weights_bytes)?;
    writer.write(&files.named(&next.optim)?, &optim_bytes)?;
    logs.write(writer)?;
    let json = serde_json::to_string_pretty(&next).map_err(|e| e.to_string())?;
    writer.write(&files.state, json.as_bytes())?;
    *state = next;
    remove_stale(files, state);
    let _ = plot_loss(&files.loss, &files.val, &files.plot);
    Ok(())
}

/// Removes the checkpoint files of the run directory that the manifest `state` does not name
/// (the previous checkpoint's, or those of a checkpoint whose manifest was never written).
fn remove_stale(files: &RunFiles, state: &TrainState) {
    let Ok(entries) = std::fs::read_dir(&files.dir) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let checkpoint_file = (name.starts_with("ckpt") && name.ends_with(".bpk")) || (name.starts_with("optim") && name.ends_with(".bin"));
        if checkpoint_file && name != state.weights && name != state.optim {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// The network of a fresh run: initialised from the seed, or warm-started from `config.init`
/// after checking that the file's network fits this run's.
pub fn fresh_model(config: &TrainConfig, device: &backend::Device) -> Result<UNet, String> {
    device.seed(config.seed);
    let mut model = UNet::new(&config.unet, device);
    if let Some(init) = &config.init {
        let at = |e: &dyn std::fmt::Display| format!("--init {}: {e}", init.display());
        let bytes = std::fs::read(init).map_err(|e| at(&e))?;
        check_init(&weights::config_of(&bytes).map_err(|e| at(&e))?, &config.unet).map_err(|e| at(&e))?;
        let fresh = weights::load_warm_start(&mut model, &bytes).map_err(|e| at(&e))?;
        eprintln!("warm start from {} ({} tensors kept their initialisation)", init.display(), fresh.len());
    }
    Ok(model)
}

/// Why a warm start's network `file` does not fit the run's `run`, if it does not: another
/// down-sampling (the mirror-equivariant one or not), other GroupNorm groups (which no shape
/// shows, so they would load and compute otherwise), or a far-field head the run lacks (which
/// would be dropped without a word).
fn check_init(file: &UNetConfig, run: &UNetConfig) -> Result<(), String> {
    let (f, r) = (file.down_kernel, run.down_kernel);
    if f != r {
        let hint = if f == UNetConfig::mirror().down_kernel { "add --mirror-equivariant" } else { "drop --mirror-equivariant" };
        return Err(format!("its down-sampling is {f} x {f}, this run's network has {r} x {r} ({hint})"));
    }
    if file.groups != run.groups {
        return Err(format!("its GroupNorms have {} groups, this run's network has {}", file.groups, run.groups));
    }
    if file.far_head && !run.far_head {
        return Err("it has a far-field head, which this run's network lacks (give --far-head)".into());
    }
    Ok(())
}

/// The checkpoint of a resumed run: its network, Adam state and manifest, after checking that
/// they belong to this command (the same configuration but for `steps`, a step within `steps`,
/// weights of the configured shape, the files the manifest names with their fingerprints).
pub fn resume(config: &TrainConfig, files: &RunFiles, device: &backend::Device) -> Result<(Trainer, TrainState), String> {
    let prefix = |e: String| format!("--resume: {e}");
    let state = read_state(files).map_err(prefix)?;
    check_resume_config(&state, config).map_err(prefix)?;
    let bytes = read_checked(files, &state.weights, state.weights_fnv, "network").map_err(prefix)?;
    let model = load_checkpoint_weights(&bytes, config, &files.named(&state.weights)?, device).map_err(prefix)?;
    let ob = read_checked(files, &state.optim, state.optim_fnv, "optimiser state").map_err(prefix)?;
    let optim = AdamConfig::new()
        .init()
        .from_bytes(burn::tensor::Bytes::from_bytes_vec(ob))
        .map_err(|e| format!("--resume: {}: {e:?}", state.optim))?;
    // A resumed equivariant run's weights are equivariant already (projecting them again
    // changes nothing but rounding); they are projected after every step as in any run.
    let trainer = Trainer {
        model,
        optim,
        target: config.target,
        mirror: config.mirror_equivariant,
        loss_weights: config.loss_weights(),
        device: device.clone(),
    };
    Ok((trainer, TrainState { config: config.clone(), ..state }))
}

/// A resumed run may be extended or shortened (more or fewer steps, not fewer than it has
/// done); nothing else of its configuration may change.
fn check_resume_config(state: &TrainState, config: &TrainConfig) -> Result<(), String> {
    let mut cfg = state.config.clone();
    cfg.steps = config.steps;
    if cfg != *config {
        return Err(format!(
            "the checkpoint's configuration differs from this command's:\n  checkpoint {:?}\n  command    {:?}",
            state.config, config
        ));
    }
    if state.step > config.steps {
        return Err(format!(
            "the checkpoint is at step {}, past --steps {}; pass --steps {} or more",
            state.step, config.steps, state.step
        ));
    }
    Ok(())
}

/// The checkpoint's network from its bytes (at `path`), which must have the configured width
/// and far-field head.
fn load_checkpoint_weights(bytes: &[u8], config: &TrainConfig, path: &Path, device: &backend::Device) -> Result<UNet, String> {
    let at = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let found = weights::config_of(bytes).map_err(|e| at(&e))?;
    let shape = |c: &UNetConfig| (c.width, c.far_head);
    if shape(&found) != shape(&config.unet) {
        let far = |c: &UNetConfig| if c.far_head { "a far-field head" } else { "no far-field head" };
        return Err(format!(
            "{} holds a network of width {} ({}), the run is configured for width {} ({})",
            path.display(),
            found.width,
            far(&found),
            config.unet.width,
            far(&config.unet)
        ));
    }
    weights::from_bytes(bytes, &config.unet, device).map_err(|e| at(&e))
}

/// Export the checkpoint of a run directory as shipped weights (and redraw its loss plot).
pub fn export(dir: &Path, out: &Path, precision: Precision) -> Result<(), String> {
    let files = RunFiles::in_dir(dir);
    crate::files::check_output(out, &[])?;
    let state = read_state(&files)?;
    let bytes = read_checked(&files, &state.weights, state.weights_fnv, "network")?;
    let model = weights::from_bytes(&bytes, &state.config.unet, &backend::device())?;
    let _ = plot_loss(&files.loss, &files.val, &files.plot);
    crate::files::write_atomic(out, &weights::to_bytes_for(&model, precision, state.config.target)?)
}
