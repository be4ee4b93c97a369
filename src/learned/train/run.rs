//! The training loop ([`train`]): open the run (fresh, or resumed from its checkpoint), then per
//! step an Adam step on the next batch, the loss log, validation every `val_every` steps, and a
//! checkpoint every `ckpt_secs`, at the end of the session's time, on SIGINT / SIGTERM and at
//! the last step, when the final weights are written.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use burn::module::Module;
use burn::optim::AdamConfig;

use super::checkpoint::{fresh_model, read_state, resume, save_checkpoint, RunFiles, TrainState};
use super::config::{RunOptions, TrainConfig};
use super::data::{spawn_loader, DataMix};
use super::logs::RunLogs;
use super::trainer::Trainer;
use super::validate::{validate, validation_scenes, Validation};
use crate::learned::model::backend;
use crate::learned::model::weights::{self, Precision};
use crate::method::map::Scene;

/// Set when SIGINT or SIGTERM arrives: the loop checkpoints and stops after the current step.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Install the SIGINT / SIGTERM handler once per process.
fn catch_interrupts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // If another handler is already installed (an embedding program), keep it.
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::SeqCst));
    });
}

/// Ask a running [`train`] to checkpoint and stop after its current step (what SIGINT does).
pub fn request_stop() {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Checks what a run needs before it starts and makes its directories: the configuration's
/// bounds, a run directory that holds no run unless this one resumes it, and an output path
/// that can be written and is not the warm start's file.
fn prepare_run(config: &TrainConfig, opts: &RunOptions, files: &RunFiles) -> Result<(), String> {
    config.check()?;
    if !opts.resume && files.state.exists() {
        let at = read_state(files).map_or_else(|_| "a checkpoint".to_string(), |s| format!("a checkpoint at step {}", s.step));
        return Err(format!(
            "--run-dir {}: holds a run ({at}); continue it with --resume {0}, or give another --run-dir",
            opts.dir.display()
        ));
    }
    let out_dir = opts.out.parent().filter(|d| !d.as_os_str().is_empty());
    for dir in std::iter::once(opts.dir.as_path()).chain(out_dir) {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let inputs: Vec<&std::path::Path> = config.init.iter().map(|p| p.as_path()).collect();
    crate::files::check_output(&opts.out, &inputs).map_err(|e| format!("--out {e}"))
}

/// The trainer and state a session starts from: a fresh network and Adam, or the checkpoint's.
fn open_run(config: &TrainConfig, opts: &RunOptions, files: &RunFiles) -> Result<(Trainer, TrainState), String> {
    let device = backend::train_device();
    if opts.resume {
        return resume(config, files, &device);
    }
    let trainer = Trainer {
        model: fresh_model(config, &device)?,
        optim: AdamConfig::new().init(),
        target: config.target,
        mirror: false,
        loss_weights: config.loss_weights(),
        device,
    };
    let trainer = if config.mirror_equivariant { trainer.mirror_equivariant()? } else { trainer };
    Ok((trainer, TrainState::fresh(config)))
}

/// What one session has done so far.
struct Session {
    start: Instant,
    base_elapsed: f64,
    steps: usize,
    last_loss: f32,
    ema: Option<f32>,
    last_ckpt: Instant,
    last_val: Option<Validation>,
}

impl Session {
    fn new(base_elapsed: f64) -> Session {
        let now = Instant::now();
        Session { start: now, base_elapsed, steps: 0, last_loss: f32::NAN, ema: None, last_ckpt: now, last_val: None }
    }

    fn record(&mut self, loss: f32) {
        self.steps += 1;
        self.last_loss = loss;
        self.ema = Some(self.ema.map_or(loss, |e| 0.98 * e + 0.02 * loss));
    }

    fn secs(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

/// Train (or resume) a run; see the module documentation and [`crate::learned::train`].
pub fn train(config: &TrainConfig, opts: &RunOptions) -> Result<TrainReport, String> {
    let files = RunFiles::in_dir(&opts.dir);
    prepare_run(config, opts, &files)?;
    catch_interrupts();
    INTERRUPTED.store(false, Ordering::SeqCst);
    let (mut trainer, mut state) = open_run(config, opts, &files)?;
    let mut logs = RunLogs::open(&files.loss, &files.val, opts.resume.then_some(state.step));
    let val_scenes = validation_scenes(config.seed, config.val_maps, config.family_share > 0.0);
    let rx = spawn_loader(config.seed, state.step, config.steps, config.batch, DataMix::of(config), config.target);
    let bar = opts.progress.then(|| progress_bar(config.steps, state.step));
    let mut session = Session::new(state.elapsed_secs);
    let mut interrupted = false;
    while state.step < config.steps {
        let (k, batch) = rx.recv().map_err(|_| "data thread stopped".to_string())?;
        debug_assert_eq!(k, state.step);
        let lr = config.lr_at(k);
        let loss = trainer.step(&batch, lr);
        if !loss.is_finite() {
            return Err(format!("loss is not finite at step {k}"));
        }
        state.step += 1;
        session.record(loss);
        state.elapsed_secs = session.base_elapsed + session.secs();
        logs.loss.push(&format!("{},{:.6},{:.6e},{:.1}", state.step, loss, lr, state.elapsed_secs));
        if let Some(bar) = &bar {
            bar.set_position(state.step as u64);
            bar.set_message(format!("{:.4} (ema {:.4}) lr {:.1e}", loss, session.ema.unwrap_or(loss), lr));
        }
        let is_last = state.step == config.steps;
        if (config.val_every > 0 && state.step.is_multiple_of(config.val_every)) || is_last {
            session.last_val = Some(validate_and_log(&trainer, &val_scenes, &state, &mut logs, bar.as_ref()));
        }
        let out_of_time = opts.max_secs.is_some_and(|t| session.secs() >= t);
        interrupted = INTERRUPTED.load(Ordering::SeqCst);
        if is_last || out_of_time || interrupted || session.last_ckpt.elapsed().as_secs_f64() >= opts.ckpt_secs {
            save_checkpoint(&trainer, &mut state, &files, &mut logs, &opts.writer)?;
            session.last_ckpt = Instant::now();
        } else {
            logs.write_if_due(&opts.writer)?;
        }
        if (out_of_time || interrupted) && !is_last {
            break;
        }
    }
    if let Some(bar) = &bar {
        bar.finish();
    }
    finish(&trainer, &state, opts, session, interrupted)
}

/// The run's report, after writing the final weights (which record the run's target) if the
/// run is done.
fn finish(trainer: &Trainer, state: &TrainState, opts: &RunOptions, session: Session, interrupted: bool) -> Result<TrainReport, String> {
    let finished = state.step >= state.config.steps;
    if finished {
        let precision = if opts.f32_out { Precision::F32 } else { Precision::F16 };
        opts.writer.write(&opts.out, &weights::to_bytes_for(&trainer.model.valid(), precision, state.config.target)?)?;
    }
    Ok(TrainReport {
        steps_done: state.step,
        finished,
        interrupted: interrupted && !finished,
        elapsed_secs: state.elapsed_secs,
        secs_per_step: session.secs() / session.steps.max(1) as f64,
        last_loss: session.last_loss,
        validation: session.last_val,
    })
}

/// Validate on the held-out maps, log the row and print a summary line.
fn validate_and_log(
    trainer: &Trainer,
    scenes: &[(Scene, u64)],
    state: &TrainState,
    logs: &mut RunLogs,
    bar: Option<&indicatif::ProgressBar>,
) -> Validation {
    let v = validate(&trainer.field(), scenes);
    let cos = |sep: &str, prec: usize| v.cosine.iter().map(|c| format!("{c:.prec$}")).collect::<Vec<_>>().join(sep);
    logs.val.push(&format!("{},{:.1},{:.6},{:.5},{}", state.step, state.elapsed_secs, v.mse, v.mean_cosine(), cos(",", 5)));
    let msg = format!("step {} val mse {:.4} cosine {:.4} [{}]", state.step, v.mse, v.mean_cosine(), cos(" ", 3));
    match bar {
        Some(bar) if !bar.is_hidden() => bar.println(msg),
        _ => eprintln!("{msg}"),
    }
    v
}

fn progress_bar(steps: usize, at: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(steps as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {per_sec} loss {msg} ETA {eta_precise}")
            .expect("template")
            .progress_chars("=> "),
    );
    bar.set_position(at as u64);
    bar.reset_eta();
    bar
}

/// What a finished (or paused) training run reports.
#[derive(Clone, Debug)]
pub struct TrainReport {
    pub steps_done: usize,
    pub finished: bool,
    /// Stopped early by SIGINT / SIGTERM (after writing a checkpoint).
    pub interrupted: bool,
    pub elapsed_secs: f64,
    pub secs_per_step: f64,
    pub last_loss: f32,
    pub validation: Option<Validation>,
}
