//! `muslin resume DIR`, `--checkpoint-every N` and SIGINT: runs that can be
//! stopped — killed, interrupted, out of time — and continued to the same
//! bits as an uninterrupted run.
//!
//! A checkpoint (DIR/checkpoint.bin, written atomically) holds the command
//! line that started the run and the simulation's exact state. Resuming
//! re-runs that command line with the state restored: the scene is rebuilt
//! from the same inputs, and the run goes on from the saved step.

use crate::error::CliError;
use crate::output::FrameWriter;
use muslin_core::Simulation;
use muslin_formats::checkpoint::{read_checkpoint, write_checkpoint, CheckpointFile};
use muslin_formats::FormatError;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Mutex, OnceLock};

#[derive(clap::Args)]
pub struct ResumeArgs {
    /// The output folder of the stopped run (it holds checkpoint.bin).
    pub dir: PathBuf,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static CHECKPOINT_EVERY: AtomicU64 = AtomicU64::new(0);
static ARGV: OnceLock<(Vec<String>, String)> = OnceLock::new();
static RESUMING: Mutex<Option<CheckpointFile>> = Mutex::new(None);

/// Installs the SIGINT handler: the run stops after the current step, saves
/// a checkpoint and its outputs, and exits with code 130.
pub fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            // A second Ctrl-C: stop now.
            std::process::exit(super::INTERRUPTED_EXIT);
        }
    });
}

pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

/// Sets `--checkpoint-every` (0: only on SIGINT) and remembers the command
/// line to store in checkpoints.
pub fn configure(checkpoint_every: u64, argv: Vec<String>) {
    CHECKPOINT_EVERY.store(checkpoint_every, Ordering::Relaxed);
    let cwd = std::env::current_dir()
        .map(|d| d.display().to_string())
        .unwrap_or_default();
    let _ = ARGV.set((argv, cwd));
}

pub fn checkpoint_every() -> u64 {
    CHECKPOINT_EVERY.load(Ordering::Relaxed)
}

/// The checkpoint to continue from, once (taken by the simulating command).
pub fn take() -> Option<CheckpointFile> {
    RESUMING.lock().ok().and_then(|mut r| r.take())
}

/// Writes the run's checkpoint.
pub fn save(
    path: &Path,
    sim: &Simulation,
    frames: &FrameWriter,
    planned: u64,
) -> Result<(), FormatError> {
    let (argv, cwd) = ARGV.get().cloned().unwrap_or_default();
    write_checkpoint(
        path,
        &CheckpointFile {
            argv,
            cwd,
            planned_steps: planned,
            frames: frames.saved(),
            checkpoint: sim.checkpoint(),
        },
    )
}

/// Reads DIR/checkpoint.bin and returns the command line to run again; the
/// checkpoint waits in [`take`] for the command to pick it up.
pub fn prepare(args: &ResumeArgs) -> Result<Vec<String>, CliError> {
    let path = args.dir.join(super::CHECKPOINT);
    if !path.exists() {
        let finished = args.dir.join("report.json").exists();
        return Err(CliError::input(if finished {
            format!(
                "{}: no checkpoint; the run in {} finished (see its report.json)",
                path.display(),
                args.dir.display()
            )
        } else {
            format!("{}: no checkpoint to resume from", path.display())
        }));
    }
    let file = read_checkpoint(&path)?;
    if file.argv.is_empty() {
        return Err(CliError::input(format!(
            "{}: the checkpoint does not say which command made it",
            path.display()
        )));
    }
    if !file.cwd.is_empty() {
        std::env::set_current_dir(&file.cwd).map_err(|e| {
            CliError::input(format!(
                "{}: cannot return to the run's folder {}: {e}",
                path.display(),
                file.cwd
            ))
        })?;
    }
    let argv = file.argv.clone();
    *RESUMING
        .lock()
        .map_err(|_| CliError::failure("resume state poisoned"))? = Some(file);
    Ok(argv)
}
