//! `muslin run SCENE.toml --out DIR [--steps N] [--frames-every K]`.

use super::{check_blow_up, say, simulate, summary_line, Common};
use crate::error::CliError;
use muslin_formats::read_scene;
use muslin_formats::scenes::StepPlan;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct RunArgs {
    /// The scene file (TOML, see docs/scene-format.md).
    pub scene: PathBuf,
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Run exactly N steps, whatever the scene says.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Save every K-th step as frames/frame_<step>.ply (0: none), whatever
    /// the scene says.
    #[arg(long, value_name = "K")]
    pub frames_every: Option<u64>,
}

pub fn run(args: &RunArgs, quiet: bool) -> Result<(), CliError> {
    let mut scene = read_scene(&args.scene)?;
    if let Some(n) = args.steps {
        scene.plan = StepPlan::Fixed(n);
    }
    if let Some(k) = args.frames_every {
        scene.frames_every = k;
    }
    let common = Common {
        out: args.out.clone(),
        quiet,
    };
    let outcome = simulate(&scene, None, &common)?;
    say(
        quiet,
        &format!("{}: {}", scene.name, summary_line(&outcome)),
    );
    check_blow_up(&outcome)
}
