//! `muslin render DIR --out FILE.png [--mode M] [--view V] [--size WxH]
//! [--frame K]`: a software-rendered picture of a saved output folder.

use crate::error::CliError;
use crate::render::preview::{self, ViewSide, PREVIEW_SIZE};
use crate::render::{saved, ColorMode};
use std::path::PathBuf;

/// Which side(s) to draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewChoice {
    Front,
    Side,
    Back,
    /// Front, side and back next to each other.
    All,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Output folder of a run (cloth.obj, object.obj; index.html for the
    /// strain and contact maps).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// PNG file to write.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Colour mode.
    #[arg(long, value_enum, default_value = "fabric")]
    pub mode: ColorMode,
    /// Camera.
    #[arg(long, value_enum, default_value = "all")]
    pub view: ViewChoice,
    /// Size of one view [px], e.g. 400x600.
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    pub size: Option<(usize, usize)>,
    /// Draw recorded frame K (0-based, frames/index.json order) instead of the
    /// final state; the contact map is always the final state's.
    #[arg(long, value_name = "K")]
    pub frame: Option<usize>,
}

fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or("expected WxH, e.g. 400x600")?;
    let parse = |s: &str| {
        s.trim()
            .parse::<usize>()
            .ok()
            .filter(|&v| (1..=8192).contains(&v))
    };
    match (parse(w), parse(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err(format!("expected WxH with each from 1 to 8192, got {text}")),
    }
}

pub fn run(args: &RenderArgs, quiet: bool) -> Result<(), CliError> {
    let started = std::time::Instant::now();
    let mut view = saved::read_run(&args.dir)?;
    if let Some(k) = args.frame {
        let frames = saved::read_frames(&args.dir, view.cloth.len())?.ok_or_else(|| {
            CliError::input(format!("{} has no recorded frames", args.dir.display()))
        })?;
        let count = frames.positions.len();
        view.cloth = frames.positions.into_iter().nth(k).ok_or_else(|| {
            CliError::input(format!(
                "--frame {k}: the run has {count} frames (0 to {})",
                count - 1
            ))
        })?;
    }
    let sides: Vec<ViewSide> = match args.view {
        ViewChoice::Front => vec![ViewSide::Front],
        ViewChoice::Side => vec![ViewSide::Side],
        ViewChoice::Back => vec![ViewSide::Back],
        ViewChoice::All => ViewSide::ALL.to_vec(),
    };
    let canvas = preview::render(&view, args.mode, &sides, args.size.unwrap_or(PREVIEW_SIZE))
        .map_err(|e| CliError::input(format!("{}: {e}", args.dir.display())))?;
    preview::write_png(&args.out, &canvas)?;
    super::say(
        quiet,
        &format!(
            "{} × {} px picture of {} in {:.2} s: {}",
            canvas.width,
            canvas.height,
            args.dir.display(),
            started.elapsed().as_secs_f64(),
            args.out.display()
        ),
    );
    Ok(())
}
