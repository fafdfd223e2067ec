//! Fuzz targets for every muslin reader, and a small seeded mutation engine
//! that runs them on the stable toolchain (docs/fuzzing.md).
//!
//! A target is one entry point fed arbitrary bytes; [`Target::check`] runs it
//! and asserts the property every reader promises:
//!
//! - it never panics and returns in bounded time;
//! - an error is a [`FormatError::Parse`] whose message names the file;
//! - a result is sane: finite positions, triangle indices in range, an
//!   [`ImportReport`] that counts what the mesh holds.
//!
//! The same `check` is called by the libFuzzer binaries (`fuzz_targets/`,
//! coverage guided, `cargo fuzz run TARGET`) and by [`engine::run`], a
//! deterministic mutation loop over the seed corpus that needs no extra tool
//! and runs inside `cargo test` (tests/smoke.rs).

use std::path::Path;

use muslin_core::pattern::Pattern;
use muslin_core::TriMesh;
use muslin_formats::{
    parse_dxf_aama, parse_garmentcode, parse_scene, parse_svg, read_solid_bytes, FormatError,
    ImportOptions, ImportReport, LengthUnit, SolidFormat, UpAxis,
};

pub mod engine;
pub mod seeds;

/// The folder of the third-party assets the seed corpus is cut from.
pub const ASSETS_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/assets");

/// Scene object files are resolved here: a folder that does not exist, so a
/// `file = …` object costs one failed `stat` and no reading.
const NO_SUCH_DIR: &str = "/nonexistent/muslin-fuzz";

/// Objects with more faces than this are not built by [`Target::SceneBuild`]:
/// building collision objects is superlinear (50 000 faces 1.8 s, 200 000
/// faces 9.3 s, 1 000 000 faces over 60 s on the 2-core VM) while a builtin may
/// have up to 10 000 000, so any `faces = 9999999` would read as a hang. A
/// known limit (docs/fuzzing.md), left out so the fuzzer looks for new ones.
pub const KNOWN_SLOW_OBJECT_FACES: usize = 100_000;

/// Pattern points farther than this from the origin [m] are not measured by
/// the pattern targets (see `within_known_limit`).
pub const KNOWN_SLOW_PATTERN_EXTENT: f64 = 100.0;

/// One fuzzed entry point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// `read_solid_bytes(.., SolidFormat::Obj, ..)`.
    Obj,
    /// `read_solid_bytes(.., SolidFormat::Stl, ..)`, ASCII and binary.
    Stl,
    /// `read_solid_bytes(.., SolidFormat::Ply, ..)`, ASCII and binary.
    Ply,
    /// `read_solid_bytes(.., SolidFormat::FaceList, ..)`.
    FaceList,
    /// `parse_scene`: TOML, schema checks, builtin objects, piece meshing.
    Scene,
    /// `parse_scene` then `builder.build()`: the whole model, collision
    /// objects and their grids included.
    SceneBuild,
    /// `parse_garmentcode`: GarmentCode specification JSON.
    GarmentCode,
    /// `parse_svg`: SVG pattern outlines.
    Svg,
    /// `parse_dxf_aama`: AAMA/ASTM DXF patterns.
    Dxf,
}

impl Target {
    pub const ALL: [Target; 9] = [
        Target::Obj,
        Target::Stl,
        Target::Ply,
        Target::FaceList,
        Target::Scene,
        Target::SceneBuild,
        Target::GarmentCode,
        Target::Svg,
        Target::Dxf,
    ];

    /// The name used by `scripts/fuzz.sh`, the binaries and the corpus folders.
    pub fn name(self) -> &'static str {
        match self {
            Target::Obj => "obj",
            Target::Stl => "stl",
            Target::Ply => "ply",
            Target::FaceList => "facelist",
            Target::Scene => "scene",
            Target::SceneBuild => "scene_build",
            Target::GarmentCode => "garmentcode",
            Target::Svg => "svg",
            Target::Dxf => "dxf",
        }
    }

    pub fn from_name(name: &str) -> Option<Target> {
        Target::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The file name the input is read as; every error must contain it.
    pub fn file_name(self) -> &'static str {
        match self {
            Target::Obj => "fuzz-input.obj",
            Target::Stl => "fuzz-input.stl",
            Target::Ply => "fuzz-input.ply",
            Target::FaceList => "fuzz-input.faces",
            Target::Scene | Target::SceneBuild => "fuzz-input.toml",
            Target::GarmentCode => "fuzz-input_specification.json",
            Target::Svg => "fuzz-input.svg",
            Target::Dxf => "fuzz-input.dxf",
        }
    }

    /// Runs the target on `data` and panics if the property is broken.
    pub fn check(self, data: &[u8]) {
        let name = Path::new(self.file_name());
        let format = match self {
            Target::Obj => SolidFormat::Obj,
            Target::Stl => SolidFormat::Stl,
            Target::Ply => SolidFormat::Ply,
            Target::FaceList => SolidFormat::FaceList,
            Target::Scene | Target::SceneBuild => return check_scene(self, data, name),
            Target::GarmentCode | Target::Svg | Target::Dxf => {
                return check_pattern(self, data, name)
            }
        };
        let opts = options_for(data);
        match read_solid_bytes(name, data, format, &opts) {
            Ok((mesh, report)) => check_mesh(&mesh, &report),
            Err(e) => check_error(&e, name),
        }
    }
}

/// Import options chosen from the input's length, so that every unit and up
/// axis (the scale and rotation of `finish`) is exercised, reproducibly.
fn options_for(data: &[u8]) -> ImportOptions {
    const UNITS: [LengthUnit; 4] = [
        LengthUnit::Metre,
        LengthUnit::Millimetre,
        LengthUnit::Centimetre,
        LengthUnit::Inch,
    ];
    const UPS: [UpAxis; 6] = [
        UpAxis::PosY,
        UpAxis::PosZ,
        UpAxis::NegX,
        UpAxis::NegY,
        UpAxis::PosX,
        UpAxis::NegZ,
    ];
    let n = data.len();
    ImportOptions::new(UNITS[n % 4], UPS[(n / 4) % 6])
}

fn check_error(e: &FormatError, name: &Path) {
    let message = e.to_string();
    assert!(
        matches!(e, FormatError::Parse { .. }),
        "reading from memory gave an I/O error: {message}"
    );
    assert!(
        message.starts_with(&name.display().to_string()),
        "error does not start with the file name: {message}"
    );
    assert!(
        message.len() > name.as_os_str().len() + 2,
        "error says nothing: {message}"
    );
}

fn check_mesh(mesh: &TriMesh, report: &ImportReport) {
    assert!(!mesh.triangles.is_empty(), "Ok with no triangles");
    assert_eq!(report.vertices, mesh.positions.len(), "report.vertices");
    assert_eq!(report.triangles, mesh.triangles.len(), "report.triangles");
    assert!(
        report.faces_read >= 1 && report.faces_read <= report.triangles + report.degenerate_dropped,
        "report.faces_read {} for {} triangles + {} dropped",
        report.faces_read,
        report.triangles,
        report.degenerate_dropped
    );
    for (i, p) in mesh.positions.iter().enumerate() {
        assert!(p.is_finite(), "vertex {i} is not finite: {p}");
    }
    let n = mesh.positions.len();
    for (i, t) in mesh.triangles.iter().enumerate() {
        assert!(
            t.iter().all(|&v| (v as usize) < n),
            "triangle {i} {t:?} indexes past {n} vertices"
        );
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "triangle {i} {t:?} repeats a vertex (should have been dropped)"
        );
    }
}

fn check_scene(target: Target, data: &[u8], name: &Path) {
    // Scene files are read with read_to_string, so non-UTF-8 never reaches
    // the parser; the lossy text still exercises it with U+FFFD.
    let text = String::from_utf8_lossy(data);
    let scene = match parse_scene(&text, Path::new(NO_SUCH_DIR), name) {
        Ok(scene) => scene,
        Err(e) => return check_error(&e, name),
    };
    assert!(
        scene.dt.is_finite() && scene.dt > 0.0,
        "scene dt {}",
        scene.dt
    );
    assert!(!scene.builder.pieces.is_empty(), "scene without pieces");
    for (object, mesh) in &scene.builder.objects {
        for p in &mesh.positions {
            assert!(
                p.is_finite(),
                "object '{object}' has a non-finite vertex {p}"
            );
        }
    }
    if target != Target::SceneBuild {
        return;
    }
    let object_faces: usize = scene
        .builder
        .objects
        .iter()
        .map(|(_, mesh)| mesh.triangles.len())
        .sum();
    if object_faces > KNOWN_SLOW_OBJECT_FACES {
        return;
    }
    match scene.builder.build() {
        Ok(model) => {
            assert!(model.particle_count() > 0, "model without particles");
            for (i, p) in model.initial_positions.iter().enumerate() {
                assert!(p.is_finite(), "particle {i} is not finite: {p}");
            }
            for (i, m) in model.mass.iter().enumerate() {
                assert!(m.is_finite() && *m > 0.0, "particle {i} has mass {m}");
            }
        }
        Err(e) => assert!(!e.to_string().is_empty(), "empty model error"),
    }
}

/// Curve lengths are refined to an absolute 1e-12 m (`Edge::length`), which
/// never converges for far-out points: a control point at 1e200 makes 2^27
/// intervals and aborts out of memory (docs/fuzzing.md, known limits). Panels
/// with a point beyond [`KNOWN_SLOW_PATTERN_EXTENT`] are parsed but not
/// measured, so the fuzzer looks for new problems.
fn within_known_limit(panel: &muslin_core::pattern::Panel) -> bool {
    use muslin_core::pattern::Curve;
    let near =
        |p: muslin_core::DVec2| p.is_finite() && p.abs().max_element() <= KNOWN_SLOW_PATTERN_EXTENT;
    panel
        .edges
        .iter()
        .chain(panel.holes.iter().flatten())
        .all(|e| {
            near(e.start)
                && near(e.end)
                && match e.curve {
                    Curve::Straight => true,
                    Curve::Quadratic { control } => near(control),
                    Curve::Cubic { control1, control2 } => near(control1) && near(control2),
                    Curve::Arc {
                        center,
                        radius,
                        sweep,
                    } => {
                        near(center)
                            && radius.abs() <= KNOWN_SLOW_PATTERN_EXTENT
                            && sweep.is_finite()
                    }
                }
        })
}

fn check_pattern(target: Target, data: &[u8], name: &Path) {
    // The pattern readers take text; the lossy text still exercises them.
    let text = String::from_utf8_lossy(data);
    let parsed = match target {
        Target::GarmentCode => parse_garmentcode(&text, name),
        Target::Svg => parse_svg(&text, name),
        _ => parse_dxf_aama(&text, name, None),
    };
    let pattern: Pattern = match parsed {
        Ok(pattern) => pattern,
        Err(e) => return check_error(&e, name),
    };
    // Whatever it says, validating must not panic.
    let _ = pattern.validate();
    for panel in &pattern.panels {
        if !within_known_limit(panel) {
            continue;
        }
        // About 64 contour samples per panel: exercises curve sampling
        // without letting a huge panel allocate.
        let perimeter = panel.perimeter();
        if perimeter.is_finite() && perimeter > 0.0 {
            let contour = panel.contour(perimeter / 64.0);
            assert!(
                contour.outer.len() <= 64 * 4 + 4 * panel.edges.len(),
                "panel '{}': {} samples at perimeter/64",
                panel.name,
                contour.outer.len()
            );
        }
    }
}
