//! A run's CSV logs (`loss.csv`, `val.csv`): held in memory and written whole through the run's
//! [`Writer`] every [`LOG_WRITE_SECS`] and with every checkpoint, so a log file is never
//! half-written; a resumed run keeps the rows up to its checkpoint's step.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::config::Writer;

/// Seconds between writes of the logs while a run trains (they are written with every
/// checkpoint too), so the loss can be followed during a run.
pub const LOG_WRITE_SECS: f64 = 5.0;

/// One CSV log: its path, its header and rows.
pub struct Log {
    path: PathBuf,
    text: String,
}

impl Log {
    /// A log with only its header (a fresh run).
    pub fn fresh(path: &Path, header: &str) -> Log {
        Log { path: path.to_path_buf(), text: format!("{header}\n") }
    }

    /// The log of a resumed run: the file's header and its rows whose first column (the step)
    /// is at most `step` (rows past the checkpoint belong to steps the resume runs again).
    pub fn resumed(path: &Path, header: &str, step: usize) -> Log {
        let Ok(old) = std::fs::read_to_string(path) else {
            return Log::fresh(path, header);
        };
        let mut text = String::new();
        for (i, line) in old.lines().enumerate() {
            let at = line.split(',').next().and_then(|s| s.parse::<usize>().ok());
            if i == 0 || at.is_some_and(|s| s <= step) {
                text.push_str(line);
                text.push('\n');
            }
        }
        Log { path: path.to_path_buf(), text }
    }

    /// Append one row.
    pub fn push(&mut self, row: &str) {
        self.text.push_str(row);
        self.text.push('\n');
    }

    /// Write the log whole.
    pub fn write(&self, writer: &Writer) -> Result<(), String> {
        writer.write(&self.path, self.text.as_bytes())
    }
}

/// The two logs of a run and when they were last written.
pub struct RunLogs {
    pub loss: Log,
    pub val: Log,
    written: Instant,
}

/// The header of `loss.csv`.
const LOSS_HEADER: &str = "step,loss,lr,elapsed_secs";

/// The header of `val.csv`: the step, the time, the MSE, the mean cosine and each level's.
fn val_header() -> String {
    let cos: Vec<String> = (0..crate::params::LEVELS).map(|l| format!("cos{l}")).collect();
    format!("step,elapsed_secs,mse,mean_cosine,{}", cos.join(","))
}

impl RunLogs {
    /// The logs at `loss` and `val`: empty for a fresh run, up to `resume_step` for a resumed one.
    pub fn open(loss: &Path, val: &Path, resume_step: Option<usize>) -> RunLogs {
        let (loss, val) = match resume_step {
            None => (Log::fresh(loss, LOSS_HEADER), Log::fresh(val, &val_header())),
            Some(step) => (Log::resumed(loss, LOSS_HEADER, step), Log::resumed(val, &val_header(), step)),
        };
        RunLogs { loss, val, written: Instant::now() }
    }

    /// Write both logs.
    pub fn write(&mut self, writer: &Writer) -> Result<(), String> {
        self.loss.write(writer)?;
        self.val.write(writer)?;
        self.written = Instant::now();
        Ok(())
    }

    /// Write both logs if [`LOG_WRITE_SECS`] have passed since the last write.
    pub fn write_if_due(&mut self, writer: &Writer) -> Result<(), String> {
        if self.written.elapsed().as_secs_f64() >= LOG_WRITE_SECS {
            self.write(writer)?;
        }
        Ok(())
    }
}
