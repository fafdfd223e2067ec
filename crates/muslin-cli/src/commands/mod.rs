//! The subcommands. Each turns its input into a [`BuiltScene`]; [`simulate`]
//! runs any scene the same way and writes its outputs.

pub mod demo;
pub mod drop;
pub mod fabrics;
pub mod render;
pub mod resume;
pub mod run;
pub mod sew;
pub mod validate;
pub mod view;

use crate::error::{exit, CliError};
use crate::output::{self, FrameWriter};
use crate::progress::Progress;
use muslin_core::{Model, RunReport, Simulation};
use muslin_formats::scenes::{BuiltScene, StepPlan};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options every simulating command shares.
pub struct Common {
    pub out: PathBuf,
    pub quiet: bool,
}

/// The checkpoint file in an output folder.
pub const CHECKPOINT: &str = "checkpoint.bin";

/// Exit code of a run stopped by SIGINT (128 + 2, the shell's convention).
pub const INTERRUPTED_EXIT: i32 = 130;

/// How to read a solid mesh file: its unit and up axis.
#[derive(clap::Args)]
pub struct SolidArgs {
    /// Unit of the mesh's coordinates: mm, cm, m, in.
    #[arg(long, default_value = "m")]
    pub unit: muslin_formats::LengthUnit,
    /// The mesh's up axis: x, y, z, -x, -y, -z.
    #[arg(long, default_value = "y", allow_hyphen_values = true)]
    pub up: muslin_formats::UpAxis,
}

impl SolidArgs {
    pub fn options(&self) -> muslin_formats::ImportOptions {
        muslin_formats::ImportOptions::new(self.unit, self.up)
    }
}

/// What a finished run produced.
pub struct Outcome {
    pub report: RunReport,
    /// Files written, relative to the output folder.
    pub outputs: Vec<String>,
    pub out: PathBuf,
}

/// Builds the model of `scene` (or takes `model`, already built from it),
/// runs it by its plan with a progress display, and writes the outputs.
/// A blow-up still writes everything (the state is the last good one).
pub fn simulate(
    scene: &BuiltScene,
    model: Option<Model>,
    common: &Common,
) -> Result<Outcome, CliError> {
    let model = match model {
        Some(m) => m,
        None => scene.builder.build()?,
    };
    output::prepare_dir(&common.out, scene.frames_every > 0)?;
    let mut sim = scene.simulation(model);
    let mut frames = FrameWriter::new(&common.out, scene.frames_every);
    let (planned, until_settled) = match scene.plan {
        StepPlan::Fixed(n) => (n, false),
        StepPlan::UntilSettled { max_steps } => (max_steps, true),
    };
    let checkpoint_path = common.out.join(CHECKPOINT);
    if let Some(file) = resume::take() {
        sim.restore(file.checkpoint)
            .map_err(|e| CliError::input(format!("{}: {e}", checkpoint_path.display())))?;
        frames.restore(file.frames);
    }
    let every = resume::checkpoint_every();
    let save = |sim: &Simulation, frames: &FrameWriter| {
        resume::save(&checkpoint_path, sim, frames, planned).map_err(CliError::output)
    };
    let mut progress = Progress::new(common.quiet, (!until_settled).then_some(planned), planned);
    let mut save_error = None;
    let remaining = planned.saturating_sub(sim.state.step);
    sim.run_control(remaining, until_settled, |s| {
        progress.update(s);
        frames.after_step(s);
        if every > 0 && s.state.step % every == 0 && save_error.is_none() {
            save_error = save(s, &frames).err();
        }
        !resume::interrupted()
    });
    progress.finish();
    if let Some(e) = save_error {
        return Err(e);
    }
    let interrupted = resume::interrupted() && sim.blow_up.is_none();
    if interrupted {
        save(&sim, &frames)?;
    }
    let (report, outputs) = output::write_results(&common.out, scene, &sim, frames)?;
    if !interrupted && checkpoint_path.exists() {
        // Finished and written: nothing left to resume. (Removed only now: a
        // run killed while writing its results resumes from the checkpoint.)
        let _ = std::fs::remove_file(&checkpoint_path);
    }
    if interrupted {
        return Err(CliError {
            message: format!(
                "interrupted at step {}: the state is saved in {}; continue with `muslin resume {}`",
                sim.state.step,
                checkpoint_path.display(),
                common.out.display()
            ),
            code: INTERRUPTED_EXIT,
        });
    }
    Ok(Outcome {
        report,
        outputs,
        out: common.out.clone(),
    })
}

/// Prints `line` on stdout unless quiet (a closed stdout is not an error).
pub fn say(quiet: bool, line: &str) {
    if !quiet {
        let _ = writeln!(std::io::stdout(), "{line}");
    }
}

/// The one-line summary every command prints at the end.
pub fn summary_line(outcome: &Outcome) -> String {
    let r = &outcome.report;
    format!(
        "{} steps ({:.2} s simulated) in {:.1} s, {}, {} penetrations; outputs in {}",
        r.steps,
        r.simulated_time_s,
        r.wall_s,
        if r.settled { "settled" } else { "not settled" },
        r.penetrations,
        outcome.out.display()
    )
}

/// Exit status after the outputs are written: a blow-up is exit code 3.
pub fn check_blow_up(outcome: &Outcome) -> Result<(), CliError> {
    match &outcome.report.blow_up {
        None => Ok(()),
        Some(b) => Err(CliError {
            message: format!(
                "the simulation blew up at step {}: {}; the outputs in {} hold the last good state",
                b.step,
                b.reason,
                outcome.out.display()
            ),
            code: exit::BLOW_UP,
        }),
    }
}

/// The library fabric `name` given to `--fabric`, or a bad-input error
/// listing the names.
pub fn library_fabric(name: &str) -> Result<muslin_core::library::LibraryFabric, CliError> {
    muslin_core::library::find(name).ok_or_else(|| {
        CliError::input(format!(
            "--fabric: unknown fabric \"{name}\"; expected one of: {}",
            muslin_core::library::names().join(", ")
        ))
    })
}

/// A positive, finite option value, or a usage error naming the option.
pub fn positive(option: &str, value: f64, unit: &str) -> Result<f64, CliError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CliError::input(format!(
            "{option} must be a positive number [{unit}], got {value}"
        )))
    }
}

/// `dir/name` for display.
pub fn shown(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}
