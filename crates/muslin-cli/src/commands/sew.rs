//! `muslin sew PATTERN --body MESH --out DIR`: assembles a sewing pattern
//! on a body with the defaults of `muslin_formats::sew` — 1 cm spacing, a
//! measured cotton/polyester interlock, the implicit solver at 1/60 s, a
//! weightless frictionless sewing stage, then the drape until settled (at
//! most 10 s simulated). Same outputs as `muslin run`, with per-seam
//! results in report.json `seams`.

use super::{
    check_blow_up, library_fabric, positive, say, simulate, summary_line, Common, SolidArgs,
};
use crate::error::CliError;
use muslin_core::SelfCollision;
use muslin_formats::sew::{sew_scene, SewOptions};
use muslin_formats::{read_pattern, read_solid};
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct SewArgs {
    /// The pattern: GarmentCode specification (.json); SVG and DXF-AAMA
    /// patterns have no seams: name them in a scene file and use `muslin
    /// run`. Panels without a placement are placed round the body. A
    /// folder: every pattern under it, each into OUT/<name>/, with
    /// OUT/batch.json.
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
    /// Switch cloth-against-cloth collision off (faster; pieces may then
    /// pass through each other).
    #[arg(long)]
    pub no_self_collision: bool,
    /// Let the two sides of a seam pass through each other near its line
    /// until it has closed and untangled (`[self_collision] seam_bands`):
    /// closes more seams, may leave a seam's sides through each other.
    #[arg(long, conflicts_with = "no_self_collision")]
    pub seam_bands: bool,
    /// The fabric, by its name in the library (`muslin fabrics` lists
    /// them; default: the measured interlock `wang2011/gray-interlock`).
    #[arg(long, value_name = "NAME")]
    pub fabric: Option<String>,
}

pub fn run(args: &SewArgs, quiet: bool) -> Result<(), CliError> {
    let fabric = match &args.fabric {
        Some(name) => library_fabric(name)?.fabric,
        None => muslin_formats::sew::sewing_fabric(),
    };
    let options = SewOptions {
        fabric,
        spacing: positive("--spacing", args.spacing, "m")?,
        dt: positive("--dt", args.dt, "s")?,
        max_time: positive("--max-time", args.max_time, "s")?,
        self_collision: (!args.no_self_collision).then(|| SelfCollision {
            seam_bands: args.seam_bands,
            ..SelfCollision::default()
        }),
        ..SewOptions::default()
    };
    let name = args
        .body
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "body".into());
    if args.pattern.is_dir() {
        let (body, _) = read_solid(&args.body, &args.solid.options())?;
        return batch(args, &options, &name, &body, quiet);
    }
    // The pattern first: a bad pattern should not wait for a large body.
    let pattern = read_pattern(&args.pattern)?;
    let (body, import) = read_solid(&args.body, &args.solid.options())?;
    let scene = sew_scene(&pattern, &args.pattern, &name, body, Some(import), &options)?;
    let common = Common {
        out: args.out.clone(),
        quiet,
    };
    let outcome = simulate(&scene, None, &common)?;
    let open = open_seams(&outcome.report);
    if !open.is_empty() {
        say(
            quiet,
            &format!("warning: seams not closed: {}", open.join(", ")),
        );
    }
    let r = &outcome.report;
    if r.fallen_particles > 0 {
        say(
            quiet,
            &format!(
                "warning: {} of {} particles fell below the body: the garment slid off it",
                r.fallen_particles, r.particles
            ),
        );
    }
    say(quiet, &summary_line(&outcome));
    check_blow_up(&outcome)
}

fn open_seams(report: &muslin_core::RunReport) -> Vec<String> {
    report
        .seams
        .iter()
        .filter(|s| !s.closed)
        .map(|s| {
            let mut line = format!("{} ({:.1} mm", s.name, 1e3 * s.gap_m);
            if s.blocked_pairs > 0 {
                line += &format!(
                    "; cloth of {} between {} of its {} pairs",
                    s.blocked_by.join(" and "),
                    s.blocked_pairs,
                    s.pairs
                );
            }
            line + ")"
        })
        .collect()
}

/// One pattern of a batch (batch.json rows).
#[derive(serde::Serialize)]
struct BatchRow {
    pattern: String,
    /// Its output folder, relative to the batch's.
    out: Option<String>,
    particles: usize,
    steps: u64,
    simulated_time_s: f64,
    wall_s: f64,
    stages: std::collections::BTreeMap<String, f64>,
    settled: bool,
    penetrations: usize,
    /// Particles that fell below the body (report.json `fallen_particles`).
    fallen_particles: usize,
    seams: usize,
    open_seams: Vec<String>,
    blow_up: Option<String>,
    /// Why the pattern could not be sewn at all.
    error: Option<String>,
}

/// Every `*_specification.json`, `.svg` and `.dxf` under `dir`, sorted.
fn pattern_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            pattern_files(&path, out)?;
        } else {
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().to_ascii_lowercase());
            let wanted = name.is_some_and(|n| {
                n.ends_with("_specification.json") || n.ends_with(".svg") || n.ends_with(".dxf")
            });
            if wanted {
                out.push(path);
            }
        }
    }
    Ok(())
}

/// `muslin sew DIR --body MESH --out OUT`: every pattern under DIR into
/// OUT/<pattern stem>/, one row each in OUT/batch.json (a pattern that fails
/// is recorded and the batch goes on).
fn batch(
    args: &SewArgs,
    options: &SewOptions,
    body_name: &str,
    body: &muslin_core::TriMesh,
    quiet: bool,
) -> Result<(), CliError> {
    let mut files = Vec::new();
    pattern_files(&args.pattern, &mut files)
        .map_err(|e| CliError::input(format!("{}: {e}", args.pattern.display())))?;
    files.sort();
    if files.is_empty() {
        return Err(CliError::input(format!(
            "{}: no patterns (*_specification.json, .svg, .dxf) in this folder",
            args.pattern.display()
        )));
    }
    std::fs::create_dir_all(&args.out)
        .map_err(|e| CliError::failure(format!("{}: {e}", args.out.display())))?;
    let mut rows = Vec::new();
    for file in &files {
        let stem = file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let stem = stem
            .strip_suffix("_specification")
            .unwrap_or(&stem)
            .to_string();
        let common = Common {
            out: args.out.join(&stem),
            quiet: true,
        };
        let result = read_pattern(file)
            .and_then(|p| sew_scene(&p, file, body_name, body.clone(), None, options))
            .map_err(CliError::from)
            .and_then(|scene| simulate(&scene, None, &common));
        let row = match result {
            Ok(outcome) => {
                let r = &outcome.report;
                BatchRow {
                    pattern: file.display().to_string(),
                    out: Some(stem.clone()),
                    particles: r.particles,
                    steps: r.steps,
                    simulated_time_s: r.simulated_time_s,
                    wall_s: r.wall_s,
                    stages: r.stages.clone(),
                    settled: r.settled,
                    penetrations: r.penetrations,
                    fallen_particles: r.fallen_particles,
                    seams: r.seams.len(),
                    open_seams: open_seams(r),
                    blow_up: r
                        .blow_up
                        .as_ref()
                        .map(|b| format!("step {}: {}", b.step, b.reason)),
                    error: None,
                }
            }
            Err(e) => BatchRow {
                pattern: file.display().to_string(),
                out: None,
                particles: 0,
                steps: 0,
                simulated_time_s: 0.0,
                wall_s: 0.0,
                stages: Default::default(),
                settled: false,
                penetrations: 0,
                fallen_particles: 0,
                seams: 0,
                open_seams: Vec::new(),
                blow_up: None,
                error: Some(e.message),
            },
        };
        say(
            quiet,
            &match &row.error {
                Some(e) => format!("{stem}: error: {e}"),
                None => format!(
                    "{stem}: {} particles, {} steps ({:.2} s simulated) in {:.1} s, {}, {} penetrations, {}/{} seams open{}{}",
                    row.particles,
                    row.steps,
                    row.simulated_time_s,
                    row.wall_s,
                    if row.settled { "settled" } else { "not settled" },
                    row.penetrations,
                    row.open_seams.len(),
                    row.seams,
                    match row.fallen_particles {
                        0 => String::new(),
                        n => format!(", {n} particles fell below the body"),
                    },
                    if row.blow_up.is_some() { ", BLEW UP" } else { "" }
                ),
            },
        );
        rows.push(row);
    }
    let text = serde_json::to_string_pretty(&rows).map_err(|e| CliError::failure(e.to_string()))?;
    muslin_formats::write_atomic_bytes(&args.out.join("batch.json"), text.as_bytes())
        .map_err(CliError::output)?;
    say(
        quiet,
        &format!(
            "{} patterns; rows in {}",
            rows.len(),
            args.out.join("batch.json").display()
        ),
    );
    Ok(())
}
