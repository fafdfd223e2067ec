//! `muslin demo [--out DIR]`: the built-in demo scene (`scenes::demo()`, a
//! bodice and skirt sewn onto the dress form), no files needed.

use super::{check_blow_up, say, shown, simulate, Common};
use crate::error::CliError;
use muslin_formats::scenes;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct DemoArgs {
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR", default_value = "muslin-demo")]
    pub out: PathBuf,
}

pub fn run(args: &DemoArgs, quiet: bool) -> Result<(), CliError> {
    let scene = scenes::demo();
    let common = Common {
        out: args.out.clone(),
        quiet,
    };
    let outcome = simulate(&scene, None, &common)?;
    let r = &outcome.report;
    let frames = outcome
        .outputs
        .iter()
        .filter(|f| f.starts_with("frames/frame_"))
        .count();
    let frames_note = if frames > 0 {
        format!(
            ", and {frames} frames in {} (listed in frames/index.json)",
            shown(&outcome.out, "frames")
        )
    } else {
        String::new()
    };
    let closed = r.seams.iter().filter(|s| s.closed).count();
    let strain = r
        .fit
        .pieces
        .iter()
        .map(|p| format!("{} {:.1} %", p.name, p.p95_strain * 100.0))
        .collect::<Vec<_>>()
        .join(", ");
    say(
        quiet,
        &format!(
            "Demo: a sleeveless dress (bodice and skirt, {} pieces, {} particles, {} triangles) \
             sewn onto the built-in dress form ({} faces). It ran {} steps of {:.2} ms ({:.2} s \
             simulated) in {:.1} s of wall time on {} threads and {}; {closed} of {} seams \
             closed, {} particles ended inside the form, strain (95th percentile) {strain}. \
             The garment is in {} and {}, the form in {}, the numbers in {}, the viewer in \
             {}{frames_note}.",
            r.fit.pieces.len(),
            r.particles,
            r.triangles,
            r.faces,
            r.steps,
            r.dt_s * 1e3,
            r.simulated_time_s,
            r.wall_s,
            rayon::current_num_threads(),
            match (&r.blow_up, r.settled) {
                (Some(b), _) => format!("blew up at step {}", b.step),
                (None, true) => "settled".to_string(),
                (None, false) => "had not settled when it reached its step cap".to_string(),
            },
            r.seams.len(),
            r.penetrations,
            shown(&outcome.out, "cloth.obj"),
            shown(&outcome.out, "cloth.ply"),
            shown(&outcome.out, "object.obj"),
            shown(&outcome.out, "report.json"),
            shown(&outcome.out, "index.html"),
        ),
    );
    check_blow_up(&outcome)
}
