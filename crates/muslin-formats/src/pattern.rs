//! Reading a sewing pattern from any supported format, chosen by the file's
//! extension: `.json` (GarmentCode specification), `.svg`, `.dxf`
//! (DXF-AAMA/ASTM). See docs/patterns.md.

use std::path::Path;

use muslin_core::pattern::Pattern;

use crate::error::FormatError;
use crate::{dxf_aama, garmentcode, svg};

/// The extensions [`read_pattern`] understands, lower case.
pub const PATTERN_EXTENSIONS: [&str; 3] = ["json", "svg", "dxf"];

/// Reads a pattern file, choosing the reader by extension (any case).
pub fn read_pattern(path: &Path) -> Result<Pattern, FormatError> {
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match extension.as_str() {
        "json" => garmentcode::read_garmentcode(path),
        "svg" => svg::read_svg(path),
        "dxf" => dxf_aama::read_dxf_aama(path),
        other => Err(FormatError::whole(
            path,
            format!(
                "unknown pattern format '.{other}': expected .json (GarmentCode), .svg or .dxf (DXF-AAMA/ASTM)"
            ),
        )),
    }
}
