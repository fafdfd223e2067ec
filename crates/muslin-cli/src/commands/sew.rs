//! `muslin sew PATTERN --body MESH --out DIR`: assembles a sewing pattern
//! on a body with the defaults of `muslin_formats::sew` — 1 cm spacing, a
//! measured cotton/polyester interlock, the implicit solver at 1/60 s, a
//! weightless frictionless sewing stage, then the drape until settled (at
//! most 10 s simulated). Same outputs as `muslin run`, with per-seam
//! results in report.json `seams`.

use super::{check_blow_up, positive, say, simulate, summary_line, Common, SolidArgs};
use crate::error::CliError;
use muslin_formats::sew::{sew_scene, SewOptions};
use muslin_formats::{read_pattern, read_solid};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct SewArgs {
    /// The pattern: GarmentCode specification (.json); SVG and DXF-AAMA
    /// patterns need their placement given in a scene file.
    pub pattern: PathBuf,
    /// The body (.obj, .stl, .ply, .faces/.fl/.txt).
    #[arg(long, value_name = "MESH")]
    pub body: PathBuf,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub solid: SolidArgs,
    /// Particle spacing [m].
    #[arg(long, value_name = "M", default_value_t = 0.01)]
    pub spacing: f64,
    /// Step [s].
    #[arg(long, value_name = "S", default_value_t = 1.0 / 60.0)]
    pub dt: f64,
    /// Simulated time at most [s].
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub max_time: f64,
}

pub fn run(args: &SewArgs, quiet: bool) -> Result<(), CliError> {
    let options = SewOptions {
        spacing: positive("--spacing", args.spacing, "m")?,
        dt: positive("--dt", args.dt, "s")?,
        max_time: positive("--max-time", args.max_time, "s")?,
        ..SewOptions::default()
    };
    let pattern = read_pattern(&args.pattern)?;
    let (body, import) = read_solid(&args.body, &args.solid.options())?;
    let name = args
        .body
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "body".into());
    let scene = sew_scene(&pattern, &args.pattern, &name, body, Some(import), &options)?;
    let common = Common {
        out: args.out.clone(),
        quiet,
    };
    let outcome = simulate(&scene, None, &common)?;
    let open: Vec<String> = outcome
        .report
        .seams
        .iter()
        .filter(|s| !s.closed)
        .map(|s| format!("{} ({:.1} mm)", s.name, 1e3 * s.gap_m))
        .collect();
    if !open.is_empty() {
        say(
            quiet,
            &format!("warning: seams not closed: {}", open.join(", ")),
        );
    }
    say(quiet, &summary_line(&outcome));
    check_blow_up(&outcome)
}
