//! Reading a solid object (the surface cloth falls on) from any supported
//! format into a [`TriMesh`] in SI metres, +Y up, with a report of what was
//! repaired.
//!
//! Pipeline: parse (one module per format) → scale to metres → rotate the
//! file's up axis onto +Y → drop degenerate triangles → count boundary edges.

use std::collections::HashMap;
use std::fmt;
use std::path::Path;
use std::str::FromStr;

use glam::{DQuat, DVec3};
use muslin_core::TriMesh;
use serde::{Deserialize, Serialize};

use crate::error::FormatError;
use crate::{facelist, obj, ply, stl};

/// Length unit of the coordinates in a file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum LengthUnit {
    Millimetre,
    Centimetre,
    #[default]
    Metre,
    Inch,
}

impl LengthUnit {
    /// Metres per file unit [m/unit].
    pub fn scale_to_metres(self) -> f64 {
        match self {
            LengthUnit::Millimetre => 1e-3,
            LengthUnit::Centimetre => 1e-2,
            LengthUnit::Metre => 1.0,
            LengthUnit::Inch => 0.0254,
        }
    }

    /// The short name: "mm", "cm", "m", "in".
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Millimetre => "mm",
            LengthUnit::Centimetre => "cm",
            LengthUnit::Metre => "m",
            LengthUnit::Inch => "in",
        }
    }
}

impl FromStr for LengthUnit {
    type Err = String;

    fn from_str(s: &str) -> Result<LengthUnit, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "mm" | "millimetre" | "millimeter" => Ok(LengthUnit::Millimetre),
            "cm" | "centimetre" | "centimeter" => Ok(LengthUnit::Centimetre),
            "m" | "metre" | "meter" => Ok(LengthUnit::Metre),
            "in" | "inch" => Ok(LengthUnit::Inch),
            _ => Err(format!(
                "expected a length unit 'mm', 'cm', 'm' or 'in', found '{s}'"
            )),
        }
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

impl TryFrom<String> for LengthUnit {
    type Error = String;
    fn try_from(s: String) -> Result<LengthUnit, String> {
        s.parse()
    }
}

impl From<LengthUnit> for String {
    fn from(unit: LengthUnit) -> String {
        unit.symbol().to_string()
    }
}

/// The axis that points up in the file; it is rotated onto +Y.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum UpAxis {
    PosX,
    NegX,
    #[default]
    PosY,
    NegY,
    PosZ,
    NegZ,
}

impl UpAxis {
    /// The up direction in file coordinates.
    pub fn direction(self) -> DVec3 {
        match self {
            UpAxis::PosX => DVec3::X,
            UpAxis::NegX => DVec3::NEG_X,
            UpAxis::PosY => DVec3::Y,
            UpAxis::NegY => DVec3::NEG_Y,
            UpAxis::PosZ => DVec3::Z,
            UpAxis::NegZ => DVec3::NEG_Z,
        }
    }

    /// The proper rotation (right-handed, no mirroring) taking this axis onto
    /// +Y. Z up → Y up is -90° about X: (0,0,1) → (0,1,0), (0,1,0) → (0,0,-1).
    pub fn rotation_to_y_up(self) -> DQuat {
        use std::f64::consts::{FRAC_PI_2, PI};
        match self {
            UpAxis::PosY => DQuat::IDENTITY,
            UpAxis::NegY => DQuat::from_rotation_x(PI),
            UpAxis::PosZ => DQuat::from_rotation_x(-FRAC_PI_2),
            UpAxis::NegZ => DQuat::from_rotation_x(FRAC_PI_2),
            UpAxis::PosX => DQuat::from_rotation_z(FRAC_PI_2),
            UpAxis::NegX => DQuat::from_rotation_z(-FRAC_PI_2),
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            UpAxis::PosX => "+x",
            UpAxis::NegX => "-x",
            UpAxis::PosY => "+y",
            UpAxis::NegY => "-y",
            UpAxis::PosZ => "+z",
            UpAxis::NegZ => "-z",
        }
    }
}

impl FromStr for UpAxis {
    type Err = String;

    fn from_str(s: &str) -> Result<UpAxis, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "x" | "+x" => Ok(UpAxis::PosX),
            "-x" => Ok(UpAxis::NegX),
            "y" | "+y" => Ok(UpAxis::PosY),
            "-y" => Ok(UpAxis::NegY),
            "z" | "+z" => Ok(UpAxis::PosZ),
            "-z" => Ok(UpAxis::NegZ),
            _ => Err(format!(
                "expected an up axis 'x', 'y', 'z', '-x', '-y' or '-z', found '{s}'"
            )),
        }
    }
}

impl fmt::Display for UpAxis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

impl TryFrom<String> for UpAxis {
    type Error = String;
    fn try_from(s: String) -> Result<UpAxis, String> {
        s.parse()
    }
}

impl From<UpAxis> for String {
    fn from(axis: UpAxis) -> String {
        axis.symbol().to_string()
    }
}

/// Default cap on the triangles of one object: far above any garment scene's
/// need (the largest asset has 50 000), low enough that a forged header count
/// cannot make the reader reserve gigabytes.
pub const DEFAULT_MAX_TRIANGLES: usize = 50_000_000;

/// How to interpret a solid-object file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImportOptions {
    /// Unit of the file's coordinates.
    pub unit: LengthUnit,
    /// Axis that is up in the file.
    pub up: UpAxis,
    /// Largest number of triangles accepted (after triangulating polygons).
    pub max_triangles: usize,
}

impl ImportOptions {
    pub fn new(unit: LengthUnit, up: UpAxis) -> ImportOptions {
        ImportOptions {
            unit,
            up,
            max_triangles: DEFAULT_MAX_TRIANGLES,
        }
    }
}

impl Default for ImportOptions {
    fn default() -> ImportOptions {
        ImportOptions::new(LengthUnit::Metre, UpAxis::PosY)
    }
}

/// What the import found and repaired.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize)]
pub struct ImportReport {
    /// Vertices of the returned mesh.
    pub vertices: usize,
    /// Face records in the file (triangles, quads, polygons).
    pub faces_read: usize,
    /// Triangles of the returned mesh (after dropping degenerate ones).
    pub triangles: usize,
    /// Polygons of 5 or more vertices, fan-triangulated.
    pub polygons_triangulated: usize,
    /// Quadrilaterals split into two triangles.
    pub quads_split: usize,
    /// Triangles dropped for zero area or a repeated vertex.
    pub degenerate_dropped: usize,
    /// Vertices merged because their positions were bitwise equal (STL and
    /// face list, which store no shared vertices).
    pub vertices_welded: usize,
    /// Edges used by one triangle only (0 for a closed surface).
    pub boundary_edges: usize,
}

/// The supported solid-object formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolidFormat {
    Obj,
    Stl,
    Ply,
    FaceList,
}

/// Extensions (lowercase) and the format each is read as.
pub const SOLID_EXTENSIONS: &[(&str, SolidFormat)] = &[
    ("obj", SolidFormat::Obj),
    ("stl", SolidFormat::Stl),
    ("ply", SolidFormat::Ply),
    ("faces", SolidFormat::FaceList),
    ("fl", SolidFormat::FaceList),
    ("txt", SolidFormat::FaceList),
];

impl SolidFormat {
    /// The format of `path` from its extension, case-insensitive.
    pub fn from_path(path: &Path) -> Result<SolidFormat, FormatError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        SOLID_EXTENSIONS
            .iter()
            .find(|(e, _)| *e == ext)
            .map(|&(_, format)| format)
            .ok_or_else(|| {
                let list: Vec<String> = SOLID_EXTENSIONS
                    .iter()
                    .map(|(e, _)| format!(".{e}"))
                    .collect();
                FormatError::whole(
                    path,
                    format!(
                        "expected a solid-object file with extension {}, found '{}'",
                        list.join(", "),
                        if ext.is_empty() {
                            "no extension".to_string()
                        } else {
                            format!(".{ext}")
                        }
                    ),
                )
            })
    }
}

/// Reads a solid object: parses by extension, converts to metres and +Y up,
/// drops degenerate triangles.
pub fn read_solid(
    path: &Path,
    opts: &ImportOptions,
) -> Result<(TriMesh, ImportReport), FormatError> {
    let format = SolidFormat::from_path(path)?;
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, e))?;
    read_solid_bytes(path, &bytes, format, opts)
}

/// As [`read_solid`], from memory; `name` is used in error messages only.
pub fn read_solid_bytes(
    name: &Path,
    bytes: &[u8],
    format: SolidFormat,
    opts: &ImportOptions,
) -> Result<(TriMesh, ImportReport), FormatError> {
    let limits = Limits {
        max_triangles: opts.max_triangles,
    };
    let parsed = match format {
        SolidFormat::Obj => obj::parse(name, bytes, &limits)?,
        SolidFormat::Stl => stl::parse(name, bytes, &limits)?,
        SolidFormat::Ply => ply::parse(name, bytes, &limits)?,
        SolidFormat::FaceList => facelist::parse(name, bytes, &limits)?,
    };
    finish(name, parsed, opts)
}

fn finish(
    name: &Path,
    parsed: Parsed,
    opts: &ImportOptions,
) -> Result<(TriMesh, ImportReport), FormatError> {
    let mut mesh = parsed.mesh;
    mesh.transform(
        opts.unit.scale_to_metres(),
        opts.up.rotation_to_y_up(),
        DVec3::ZERO,
    );
    // Coordinates near the f64 limit (±1.8e308) can overflow in the rotation.
    if let Some(i) = mesh.positions.iter().position(|p| !p.is_finite()) {
        return Err(FormatError::at_element(
            name,
            "vertex",
            i,
            format!(
                "expected coordinates that stay finite in metres, +Y up, found {} (counted from 0; coordinates too close to the f64 limit)",
                mesh.positions[i]
            ),
        ));
    }
    // A triangle is degenerate below (1e-9 · diagonal)² [m²]: relative, so it
    // drops only true zero-area slivers at any object size.
    let diagonal = mesh.bounds().size().length();
    let min_area = (1e-9 * diagonal).powi(2);
    if !min_area.is_finite() {
        // Past 1.3e163 m the threshold overflows and every triangle would be
        // dropped as degenerate: say what is wrong instead.
        return Err(FormatError::whole(
            name,
            format!(
                "expected an object less than 1e160 m across, found a bounding box diagonal of {diagonal:e} m"
            ),
        ));
    }
    let before = mesh.triangles.len();
    let degenerate_dropped = mesh.remove_degenerate(min_area);
    if mesh.triangles.is_empty() {
        return Err(FormatError::whole(
            name,
            format!(
                "expected at least one non-degenerate triangle, found all {before} degenerate (zero area or a repeated vertex)"
            ),
        ));
    }
    let report = ImportReport {
        vertices: mesh.positions.len(),
        faces_read: parsed.faces_read,
        triangles: mesh.triangles.len(),
        polygons_triangulated: parsed.polygons_triangulated,
        quads_split: parsed.quads_split,
        degenerate_dropped,
        vertices_welded: parsed.vertices_welded,
        boundary_edges: mesh.boundary_edge_count(),
    };
    Ok((mesh, report))
}

/// Caps applied while parsing.
pub(crate) struct Limits {
    pub max_triangles: usize,
}

impl Limits {
    pub fn check_triangles(&self, count: usize) -> Result<(), String> {
        if count > self.max_triangles {
            Err(format!(
                "expected at most {} triangles (ImportOptions::max_triangles), found {count}",
                self.max_triangles
            ))
        } else {
            Ok(())
        }
    }
}

/// What a format parser hands to [`finish`]: a mesh in file units and axes.
#[derive(Default)]
pub(crate) struct Parsed {
    pub mesh: TriMesh,
    pub faces_read: usize,
    pub polygons_triangulated: usize,
    pub quads_split: usize,
    pub vertices_welded: usize,
}

impl Parsed {
    /// Adds one face record; polygons are fan-triangulated from the first
    /// vertex, which for a quad `r1 r2 r3 r4` gives `(r1,r2,r3)`, `(r1,r3,r4)`.
    pub fn push_polygon(&mut self, corners: &[u32], limits: &Limits) -> Result<(), String> {
        let n = corners.len();
        if n < 3 {
            return Err(format!("expected a face of at least 3 vertices, found {n}"));
        }
        limits.check_triangles(self.mesh.triangles.len() + n - 2)?;
        self.faces_read += 1;
        match n {
            3 => {}
            4 => self.quads_split += 1,
            _ => self.polygons_triangulated += 1,
        }
        let first = corners[0];
        for pair in corners[1..].windows(2) {
            self.mesh.triangles.push([first, pair[0], pair[1]]);
        }
        Ok(())
    }

    /// Adds a vertex and returns its index.
    pub fn push_vertex(&mut self, p: DVec3) -> Result<u32, String> {
        let index = u32::try_from(self.mesh.positions.len())
            .map_err(|_| "expected at most 2^32 vertices, found more".to_string())?;
        self.mesh.positions.push(p);
        Ok(index)
    }
}

/// Merges bitwise-equal positions, for formats without shared vertices.
#[derive(Default)]
pub(crate) struct ExactWelder {
    indices: HashMap<[u64; 3], u32>,
}

impl ExactWelder {
    /// The index of `p` in `parsed`, adding it if it is new. `-0.0` and `+0.0`
    /// are the same point.
    pub fn vertex(&mut self, parsed: &mut Parsed, p: [f64; 3]) -> Result<u32, String> {
        let key = p.map(|c| (c + 0.0).to_bits());
        if let Some(&index) = self.indices.get(&key) {
            parsed.vertices_welded += 1;
            return Ok(index);
        }
        let index = parsed.push_vertex(DVec3::from_array(p))?;
        self.indices.insert(key, index);
        Ok(index)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_axes_map_onto_plus_y() {
        for axis in ["x", "-x", "y", "-y", "z", "-z", "+Z"] {
            let up: UpAxis = axis.parse().unwrap();
            let mapped = up.rotation_to_y_up() * up.direction();
            assert!((mapped - DVec3::Y).length() < 1e-12, "{axis}: {mapped}");
        }
        // Z up → Y up: the file's +Y (forward) becomes -Z.
        let r = UpAxis::PosZ.rotation_to_y_up() * DVec3::Y;
        assert!((r - DVec3::NEG_Z).length() < 1e-12);
    }

    #[test]
    fn units_parse_and_scale() {
        assert_eq!("cm".parse::<LengthUnit>().unwrap().scale_to_metres(), 0.01);
        assert_eq!("MM".parse::<LengthUnit>().unwrap(), LengthUnit::Millimetre);
        assert_eq!(
            "in".parse::<LengthUnit>().unwrap().scale_to_metres(),
            0.0254
        );
        assert!("ft".parse::<LengthUnit>().unwrap_err().contains("'ft'"));
    }

    #[test]
    fn unknown_extension_lists_supported_ones() {
        let e = SolidFormat::from_path(Path::new("thing.3ds"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("thing.3ds") && e.contains(".obj") && e.contains(".faces"),
            "{e}"
        );
    }
}
