//! `muslin fabrics [NAME] [--json FILE]`: the fabric library
//! (docs/fabrics.md): one line per fabric, or one fabric's parameters with
//! the source of each.

use crate::error::CliError;
use muslin_core::library::{self, LibraryFabric};
use muslin_core::measurement;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct FabricsArgs {
    /// Show this fabric's parameters and sources (default: list them all).
    pub name: Option<String>,
    /// Also write the fabrics (parameters in SI, sources) as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

pub fn run(args: &FabricsArgs, quiet: bool) -> Result<(), CliError> {
    let fabrics: Vec<LibraryFabric> = match &args.name {
        None => library::library(),
        Some(name) => vec![library::find(name).ok_or_else(|| {
            CliError::input(format!(
                "unknown fabric \"{name}\"; expected one of: {}",
                library::names().join(", ")
            ))
        })?],
    };
    if let Some(path) = &args.json {
        super::validate::check_output_file("--json", path)?;
    }
    let mut out = std::io::stdout();
    if !quiet {
        if args.name.is_some() {
            let f = &fabrics[0];
            let _ = writeln!(out, "{}: {}", f.name, f.description);
            let value = serde_json::to_value(&f.fabric).unwrap_or_default();
            for (field, source) in &f.sources {
                let _ = writeln!(
                    out,
                    "  {field:<16} {:<28} {source}",
                    value[field].to_string()
                );
            }
            if let Some([warp, bias, weft]) = f.bending_directions {
                let _ = writeln!(
                    out,
                    "  bending measured warp / bias / weft: {:.3} / {:.3} / {:.3} µN·m (muslin's bending is isotropic: the warp/weft mean)",
                    warp * 1e6,
                    bias * 1e6,
                    weft * 1e6
                );
            }
        } else {
            let _ = writeln!(
                out,
                "{:<28} {:>6} {:>9} {:>9} {:>7} {:>8} {:>6} {:>6}  description",
                "name", "g/m²", "warp N/m", "weft N/m", "shear", "B µN·m", "c cm", "t mm"
            );
            for f in &fabrics {
                let x = &f.fabric;
                let _ = writeln!(
                    out,
                    "{:<28} {:>6.1} {:>9.1} {:>9.1} {:>7.1} {:>8.2} {:>6.2} {:>6.2}  {}",
                    f.name,
                    x.density * 1e3,
                    x.stretch_warp,
                    x.stretch_weft,
                    x.shear,
                    x.bending * 1e6,
                    measurement::bending_length(x.bending, x.density) * 1e2,
                    x.thickness * 1e3,
                    f.description
                );
            }
        }
    }
    if let Some(path) = &args.json {
        let text =
            serde_json::to_string_pretty(&fabrics).map_err(|e| CliError::failure(e.to_string()))?;
        muslin_formats::write_atomic_bytes(path, text.as_bytes())
            .map_err(|e| CliError::input(e.to_string()))?;
    }
    Ok(())
}
