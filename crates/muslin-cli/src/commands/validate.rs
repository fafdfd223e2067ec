//! `muslin validate [--json FILE] [--quick] [--fabric NAME]...`: the
//! validation scenes (cantilever, Cusick drape, hanging sheet; see
//! `muslin_formats::validate` and docs/fabrics.md), one line per scene and
//! fabric: simulated value, reference, relative error, verdict.

use super::library_fabric;
use crate::error::CliError;
use muslin_core::library::{self, LibraryFabric};
use muslin_formats::validate::{self, Check, ValidationPlan};
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ValidateArgs {
    /// Also write the checks as JSON to FILE (written to a temporary file
    /// and renamed).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Coarser spacings (5 mm strip, 10 mm Cusick, 20 mm sheet): a minute
    /// instead of about 40 on a 2-core machine.
    #[arg(long)]
    pub quick: bool,
    /// Run the cantilever and hanging-sheet scenes on these library fabrics
    /// only (default: every Wang 2011 fabric and the presets). Repeatable.
    #[arg(long, value_name = "NAME")]
    pub fabric: Vec<String>,
    /// Leave out the Cusick drape test (the slowest scene).
    #[arg(long)]
    pub no_cusick: bool,
    /// The Cusick specimen's particle spacing in millimetres (default 2.5,
    /// 10 with --quick), 1 to 20: its drape coefficients still change from
    /// 5 to 2.5 mm (docs/fabrics.md); 2.5 takes 2½–6 minutes per fabric on
    /// a 2-core machine.
    #[arg(long, value_name = "MM")]
    pub cusick_spacing: Option<f64>,
}

pub fn run(args: &ValidateArgs, quiet: bool) -> Result<(), CliError> {
    // Check every input before the first simulation.
    let fabrics: Vec<LibraryFabric> = if args.fabric.is_empty() {
        library::library()
            .into_iter()
            .filter(|f| !f.name.starts_with("petrak2025/"))
            .collect()
    } else {
        args.fabric
            .iter()
            .map(|name| library_fabric(name))
            .collect::<Result<_, _>>()?
    };
    if let Some(path) = &args.json {
        check_output_file("--json", path)?;
    }
    let mut plan = if args.quick {
        ValidationPlan {
            cantilever_spacing: 0.005,
            cusick_spacing: 0.01,
            sheet_spacing: 0.02,
        }
    } else {
        ValidationPlan::full()
    };
    if let Some(mm) = args.cusick_spacing {
        if !(1.0..=20.0).contains(&mm) {
            return Err(CliError::input(format!(
                "--cusick-spacing {mm}: expected a spacing in millimetres from 1 to 20"
            )));
        }
        plan.cusick_spacing = mm * 1e-3;
    }
    let mut checks = Vec::new();
    let mut print = |batch: Vec<Check>| {
        for c in &batch {
            if !quiet {
                let mut out = std::io::stdout();
                let _ = writeln!(out, "{}", line(c));
                let _ = out.flush();
            }
        }
        checks.extend(batch);
    };
    if !quiet {
        let _ = writeln!(
            std::io::stdout(),
            "{:<32} {:<28} {:>12} {:>12} {:>9}  verdict",
            "scene",
            "fabric",
            "simulated",
            "reference",
            "rel.err"
        );
    }
    for f in &fabrics {
        print(vec![validate::cantilever_check(f, plan.cantilever_spacing)]);
    }
    for f in &fabrics {
        print(vec![validate::sag_check(f, plan.sheet_spacing)]);
    }
    if !args.no_cusick {
        let (mut simulated, mut measured) = (Vec::new(), Vec::new());
        for p in &library::PETRAK2025 {
            let (check, dc) = validate::cusick_check(p, plan.cusick_spacing);
            if let Some(dc) = dc {
                simulated.push(dc);
                measured.push(p.drape_measured_pct);
            }
            print(vec![check]);
        }
        if simulated.len() == library::PETRAK2025.len() {
            print(vec![validate::cusick_order_check(&simulated, &measured)]);
        }
    }
    if let Some(path) = &args.json {
        let text =
            serde_json::to_string_pretty(&checks).map_err(|e| CliError::failure(e.to_string()))?;
        muslin_formats::write_atomic_bytes(path, text.as_bytes()).map_err(CliError::output)?;
    }
    let failed = checks.iter().filter(|c| c.pass == Some(false)).count();
    if !quiet {
        let gated = checks.iter().filter(|c| c.pass.is_some()).count();
        let _ = writeln!(
            std::io::stdout(),
            "{} of {gated} gated checks pass ({} reported without a gate)",
            gated - failed,
            checks.len() - gated
        );
    }
    if failed > 0 {
        return Err(CliError::failure(format!(
            "{failed} validation check(s) failed (lines marked FAIL)"
        )));
    }
    Ok(())
}

/// A file `option` will write: its folder must exist and it must not be a
/// folder (bad input, exit code 2, before any work is done).
pub fn check_output_file(option: &str, path: &std::path::Path) -> Result<(), CliError> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if !dir.is_dir() || path.is_dir() {
        return Err(CliError::input(format!(
            "{option} {}: expected a file path in an existing folder",
            path.display()
        )));
    }
    Ok(())
}

fn line(c: &Check) -> String {
    let verdict = match c.pass {
        Some(true) => format!("pass (±{:.0} %)", 100.0 * c.tolerance.unwrap_or(0.0)),
        Some(false) => format!("FAIL (±{:.0} %)", 100.0 * c.tolerance.unwrap_or(0.0)),
        None => "reported".into(),
    };
    let scene: String = c.scene.chars().take(32).collect();
    format!(
        "{scene:<32} {:<28} {:>12.5} {:>12.5} {:>+8.1}%  {verdict}; {}: {}",
        c.fabric,
        c.simulated,
        c.reference,
        100.0 * c.relative_error,
        c.quantity,
        c.note
    )
}
