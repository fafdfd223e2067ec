//! `muslin drop MESH --out DIR`: drapes a square of fabric over a mesh.
//!
//! Defaults: the square is 1.2 × the larger horizontal extent of the mesh,
//! 60 × 60 particles (spacing = size / 59), centred 5 cm above the mesh's
//! top; the fabric is `scenes::scene_fabric()`; the step is
//! min(1/600 s, 0.9 × the model's stable step estimate); it runs until
//! settled, for at most 3 s of simulated time.

use super::{check_blow_up, positive, say, simulate, summary_line, Common, SolidArgs};
use crate::error::CliError;
use muslin_core::solver::Integrator;
use muslin_core::{DVec3, ModelBuilder, SettleCriterion};
use muslin_formats::read_solid;
use muslin_formats::scenes::{self, BuiltScene, StepPlan};
use std::path::PathBuf;

/// Height of the square above the mesh's top [m].
const CLEARANCE: f64 = 0.05;
/// Particles along a side of the default square.
const PARTICLES_PER_SIDE: f64 = 60.0;
/// Simulated time cap of the default until-settled run [s].
const MAX_SIMULATED_TIME: f64 = 3.0;

#[derive(clap::Args)]
pub struct DropArgs {
    /// The solid object (.obj, .stl, .ply, .faces/.fl/.txt).
    pub mesh: PathBuf,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub solid: SolidArgs,
    /// Side of the square [m] (default: 1.2 × the mesh's larger horizontal extent).
    #[arg(long, value_name = "M")]
    pub size: Option<f64>,
    /// Particle spacing [m] (default: size / 59, 60 × 60 particles).
    #[arg(long, value_name = "M")]
    pub spacing: Option<f64>,
    /// Run exactly N steps (default: until settled, at most 3 s simulated).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Step [s] (default: min(1/600, 0.9 × the stable step estimate)).
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    /// Fabric thickness [m]: how far the cloth stays off the mesh.
    #[arg(long, value_name = "M")]
    pub thickness: Option<f64>,
}

pub fn run(args: &DropArgs, quiet: bool) -> Result<(), CliError> {
    // Options first: a bad option should not wait for a large mesh to load.
    let size = args.size.map(|s| positive("--size", s, "m")).transpose()?;
    let spacing = args
        .spacing
        .map(|s| positive("--spacing", s, "m"))
        .transpose()?;
    let dt = args.dt.map(|s| positive("--dt", s, "s")).transpose()?;
    let thickness = args
        .thickness
        .map(|s| positive("--thickness", s, "m"))
        .transpose()?;

    let (mesh, import) = read_solid(&args.mesh, &args.solid.options())?;
    let bounds = mesh.bounds();
    let extent = bounds.size().x.max(bounds.size().z);
    let size = match size {
        Some(s) => s,
        None if extent > 0.0 => 1.2 * extent,
        None => {
            return Err(CliError::input(format!(
                "{}: the mesh has no horizontal extent; give --size",
                args.mesh.display()
            )))
        }
    };
    let spacing = spacing.unwrap_or(size / (PARTICLES_PER_SIDE - 1.0));
    let center = DVec3::new(
        bounds.center().x,
        bounds.max.y + CLEARANCE,
        bounds.center().z,
    );
    let mut fabric = scenes::scene_fabric();
    if let Some(t) = thickness {
        fabric.thickness = t;
    }
    let name = args
        .mesh
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "object".into());
    let builder = ModelBuilder::new(fabric)
        .piece(scenes::square("cloth", size, spacing, center))
        .object(name.clone(), mesh);
    let model = builder.build()?;
    let estimate = model.stable_step_estimate();
    let dt = match dt {
        Some(dt) => {
            if dt > estimate && !quiet {
                eprintln_warning(&format!(
                    "--dt {dt} s is above the stable step estimate {estimate:.3e} s; the run may blow up"
                ));
            }
            dt
        }
        None => (1.0 / 600.0f64).min(0.9 * estimate),
    };
    let plan = match args.steps {
        Some(n) => StepPlan::Fixed(n),
        None => StepPlan::UntilSettled {
            max_steps: (MAX_SIMULATED_TIME / dt).ceil() as u64,
        },
    };
    let scene = BuiltScene {
        name: format!("drop {name}"),
        builder,
        dt,
        plan,
        settle: SettleCriterion::default(),
        frames_every: 0,
        imports: vec![(name, import)],
        integrator: Integrator::Leapfrog,
    };
    let common = Common {
        out: args.out.clone(),
        quiet,
    };
    let outcome = simulate(&scene, Some(model), &common)?;
    say(quiet, &summary_line(&outcome));
    check_blow_up(&outcome)
}

fn eprintln_warning(message: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "warning: {message}");
}
