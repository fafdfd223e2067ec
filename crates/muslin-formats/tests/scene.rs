//! Scene files: the documented example parses into the expected builder, and
//! every error names the scene file and the line or element at fault.

use muslin_core::{Friction, GridSpec, Pins};
use muslin_formats::scenes::StepPlan;
use muslin_formats::{parse_scene, read_scene, FormatError};
use std::path::Path;

const FULL: &str = r#"
name = "full example"

[simulation]
dt = 0.001
until = "settled"
max_steps = 5000
gravity = [0.0, -9.0, 0.0]
grid = [8, 8, 8]
frames_every = 50

[simulation.settle]
kinetic_energy = 2e-4
duration = 0.1

[fabric]
density = 0.2
thickness = 0.003
friction = { mode = "paper", fraction = 0.3 }

[[object]]
name = "ball"
builtin = "sphere"
radius = 30
unit = "cm"
faces = 800
position = [0.0, 0.5, 0.0]

[[object]]
builtin = "box"
size = [2.0, 0.1, 2.0]
center = [0.0, -0.05, 0.0]

[[object]]
file = "sheet.obj"
unit = "cm"
up = "z"
scale = 2.0

[[piece]]
name = "square"
rectangle = [100, 100]
unit = "cm"
spacing = 5
position = [0.0, 1.0, 0.0]
center = true
pins = [[0, 0], [100, 0]]
grain_angle = 45

[[piece]]
name = "disc"
circle = { radius = 0.2, segments = 32 }
spacing = 0.04
position = [0.0, 1.5, 0.0]

[[piece]]
contour = [[0, 0], [0.4, 0], [0.4, 0.3], [0, 0.3]]
spacing = 0.05
"#;

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A 1 m × 1 m open square in the x–y plane of the file, z up (cm).
const SHEET_OBJ: &str = "v 0 0 0\nv 100 0 0\nv 100 100 0\nv 0 100 0\nf 1 2 3 4\n";

#[test]
fn full_example_parses_into_the_expected_scene() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "sheet.obj", SHEET_OBJ);
    let path = write(dir.path(), "full.toml", FULL);
    let scene = read_scene(&path).unwrap();
    assert_eq!(scene.name, "full example");
    assert_eq!(scene.dt, 0.001);
    assert_eq!(scene.plan, StepPlan::UntilSettled { max_steps: 5000 });
    assert_eq!(scene.frames_every, 50);
    assert_eq!(scene.settle.kinetic_energy, 2e-4);
    assert_eq!(scene.settle.duration, 0.1);
    let b = &scene.builder;
    assert_eq!(b.grid, GridSpec::Fixed([8, 8, 8]));
    assert_eq!(b.gravity.unwrap().y, -9.0);
    assert_eq!(b.fabric.density, 0.2);
    assert_eq!(b.fabric.thickness, 0.003);
    assert_eq!(b.fabric.friction, Friction::Paper { fraction: 0.3 });
    // Unspecified fabric fields keep their defaults.
    assert_eq!(b.fabric.bending, muslin_core::Fabric::default().bending);

    let names: Vec<&str> = b.objects.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["ball", "box", "sheet"]);
    let ball = b.objects[0].1.bounds();
    assert!((ball.size().y - 0.6).abs() < 1e-9, "{ball:?}");
    assert!((ball.center().y - 0.5).abs() < 1e-9);
    // The sheet: cm → m, z up → y up (flat), then scaled by 2.
    let sheet = b.objects[2].1.bounds();
    assert!(sheet.size().y.abs() < 1e-12 && (sheet.size().x - 2.0).abs() < 1e-12);
    assert_eq!(scene.imports.len(), 1);
    assert_eq!(scene.imports[0].0, "sheet");
    assert_eq!(scene.imports[0].1.quads_split, 1);

    assert_eq!(b.pieces.len(), 3);
    let square = &b.pieces[0];
    assert_eq!(square.name, "square");
    assert!((square.spacing - 0.05).abs() < 1e-12);
    assert!((square.grain_angle - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    assert!(
        matches!(&square.pins, Pins::Points(p) if p.len() == 2 && (p[1].x - 1.0).abs() < 1e-12)
    );
    // Centred: the middle of the square lies at `position`, flat.
    let middle = square.placement.apply(muslin_core::DVec2::new(0.5, 0.5));
    assert!((middle - muslin_core::DVec3::new(0.0, 1.0, 0.0)).length() < 1e-12);
    let corner = square.placement.apply(muslin_core::DVec2::new(1.0, 1.0));
    assert!((corner.y - 1.0).abs() < 1e-12, "default rotation lies flat");
    assert_eq!(b.pieces[1].contour.outer.len(), 32);
    assert_eq!(b.pieces[2].name, "piece2");

    let model = b.build().unwrap();
    assert_eq!(model.pieces.len(), 3);
    assert_eq!(model.objects.len(), 3);
    assert_eq!(model.pieces[0].particles.len(), 21 * 21);
    assert_eq!(
        model.inverse_mass.iter().filter(|&&w| w == 0.0).count(),
        2,
        "two pinned particles"
    );
}

#[test]
fn minimal_scene_takes_the_defaults() {
    let text = "[[piece]]\nrectangle = [0.5, 0.5]\nspacing = 0.05\n";
    let scene = parse_scene(text, Path::new("."), Path::new("dir/minimal.toml")).unwrap();
    assert_eq!(scene.name, "minimal");
    assert_eq!(scene.plan, StepPlan::UntilSettled { max_steps: 10_000 });
    assert_eq!(scene.frames_every, 0);
    let model = scene.builder.build().unwrap();
    let expected = model.stable_step_estimate().min(1.0 / 600.0);
    assert_eq!(scene.dt, expected);
    let fixed = parse_scene(
        &format!("[simulation]\nsteps = 7\n{text}"),
        Path::new("."),
        Path::new("m.toml"),
    )
    .unwrap();
    assert_eq!(fixed.plan, StepPlan::Fixed(7));
}

const PIECE: &str = "[[piece]]\nrectangle = [0.5, 0.5]\nspacing = 0.05\n";

/// Parses `text` as `bad.toml` and returns the error's text.
fn error_of(text: &str) -> String {
    match parse_scene(text, Path::new("/nonexistent-dir"), Path::new("bad.toml")) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_error(text: &str, at: &str, says: &[&str]) {
    let e = error_of(text);
    assert!(e.starts_with(&format!("bad.toml:{at}: ")), "{e}");
    for s in says {
        assert!(e.contains(s), "expected '{s}' in: {e}");
    }
}

#[test]
fn syntax_error_names_file_and_line() {
    assert_error(
        &format!("{PIECE}[simulation]\nsteps = = 3\n"),
        "5",
        &["steps = = 3"],
    );
    assert_error("name = \"x\"\n\n[[piece]\n", "3", &[]);
}

#[test]
fn type_errors_say_what_was_expected() {
    assert_error(
        &format!("{PIECE}[simulation]\nsteps = \"many\"\n"),
        "5",
        &["expected u64", "steps"],
    );
    assert_error(
        &format!("{PIECE}[simulation]\ngrid = [4, 4]\n"),
        "5",
        &["[Nx, Ny, Nz]"],
    );
    assert_error(
        &format!("{PIECE}[simulation]\ngrid = \"fine\"\n"),
        "5",
        &["\"auto\""],
    );
}

#[test]
fn unknown_keys_are_errors() {
    assert_error(
        &format!("{PIECE}spacin = 0.1\n"),
        "4",
        &["unknown field `spacin`"],
    );
    assert_error(
        &format!("{PIECE}[simulation]\nstep = 10\n"),
        "5",
        &["unknown field `step`", "steps"],
    );
    assert_error(
        &format!("{PIECE}[fabric]\ndensty = 0.1\n"),
        "5",
        &["unknown field `densty`"],
    );
    assert_error(
        &format!("title = \"x\"\n{PIECE}"),
        "1",
        &["unknown field `title`"],
    );
}

#[test]
fn bad_unit_is_an_error() {
    assert_error(
        "[[piece]]\nrectangle = [1, 1]\nunit = \"ft\"\nspacing = 0.1\n",
        "3",
        &["'mm', 'cm', 'm' or 'in'", "'ft'"],
    );
    assert_error(
        &format!("{PIECE}[[object]]\nbuiltin = \"sphere\"\nup = \"w\"\n"),
        "6",
        &["up axis"],
    );
}

#[test]
fn piece_errors_name_the_piece_and_its_line() {
    assert_error(
        &format!("{PIECE}\n[[piece]]\nname = \"b\"\nrectangle = [1, 1]\nspacing = -0.02\n"),
        "5",
        &["piece[1] 'b'", "spacing must be a positive"],
    );
    assert_error(
        "[[piece]]\nrectangle = [1, 1]\ncontour = [[0, 0], [1, 0], [0, 1]]\nspacing = 0.1\n",
        "1",
        &["piece[0]", "not several"],
    );
    assert_error(
        "[[piece]]\nspacing = 0.1\n",
        "1",
        &["piece[0]", "expected a shape"],
    );
    assert_error(
        "[[piece]]\ncontour = [[0, 0], [2, 0], [0, 1], [1, 2]]\nspacing = 0.1\n",
        "1",
        &["piece[0]", "crosses itself"],
    );
    assert_error(
        "[[piece]]\nrectangle = [1, 1]\nspacing = 0.1\npins = [[5, 5]]\n",
        "1",
        &["piece[0]", "pin [5, 5]"],
    );
    assert_error(
        "[[piece]]\nrectangle = [10, 10]\nspacing = 0.001\n",
        "1",
        &["piece[0]", "particles"],
    );
    assert_error(
        &format!(
            "[[piece]]\nname = \"a\"\nrectangle = [1, 1]\nspacing = 0.1\n{}",
            "[[piece]]\nname = \"a\"\nrectangle = [1, 1]\nspacing = 0.1\n"
        ),
        "5",
        &["piece[1]", "already used"],
    );
}

#[test]
fn scene_without_pieces_is_an_error() {
    let e = error_of("[simulation]\nsteps = 3\n");
    assert!(
        e.starts_with("bad.toml: ") && e.contains("[[piece]]"),
        "{e}"
    );
}

#[test]
fn object_errors_name_the_object_and_its_line() {
    assert_error(
        &format!("{PIECE}[[object]]\nname = \"form\"\nfile = \"a.obj\"\nbuiltin = \"sphere\"\n"),
        "4",
        &["object[0] 'form'", "not both"],
    );
    assert_error(
        &format!("{PIECE}[[object]]\nposition = [0, 0, 0]\n"),
        "4",
        &["object[0]", "expected `file"],
    );
    assert_error(
        &format!("{PIECE}[[object]]\nbuiltin = \"teapot\"\n"),
        "4",
        &["object[0]", "\"teapot\""],
    );
    assert_error(
        &format!("{PIECE}[[object]]\nbuiltin = \"box\"\nradius = 1\n"),
        "4",
        &["object[0]", "`radius`"],
    );
    assert_error(
        &format!("{PIECE}[[object]]\nbuiltin = \"sphere\"\nscale = -1\n"),
        "4",
        &["object[0]", "scale"],
    );
}

#[test]
fn missing_object_file_names_scene_object_and_resolved_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "scene.toml",
        &format!("{PIECE}\n[[object]]\nbuiltin = \"plane\"\n\n[[object]]\nname = \"form\"\nfile = \"meshes/body.obj\"\n"),
    );
    let e = read_scene(&path).unwrap_err().to_string();
    let resolved = dir.path().join("meshes/body.obj");
    assert!(e.starts_with(&format!("{}:8: ", path.display())), "{e}");
    assert!(e.contains("object[1] 'form'"), "{e}");
    assert!(e.contains(&resolved.display().to_string()), "{e}");
}

#[test]
fn object_import_errors_are_the_object_files_own() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "broken.obj", "v 0 0 0\nv 1 0\n");
    let path = write(
        dir.path(),
        "scene.toml",
        &format!("{PIECE}[[object]]\nfile = \"broken.obj\"\n"),
    );
    let e = read_scene(&path).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("broken.obj:2:"), "{text}");
    assert!(matches!(e, FormatError::Parse { .. }));
}

#[test]
fn simulation_errors_point_at_the_simulation_table() {
    assert_error(
        &format!("{PIECE}[simulation]\nsteps = 10\nuntil = \"settled\"\n"),
        "4",
        &["not both"],
    );
    assert_error(
        &format!("{PIECE}[simulation]\nuntil = \"done\"\n"),
        "5",
        &["\"settled\"", "\"done\""],
    );
    assert_error(&format!("{PIECE}[simulation]\ndt = -1.0\n"), "4", &["dt"]);
    assert_error(
        &format!("{PIECE}[simulation]\nsteps = 0\n"),
        "4",
        &["at least 1"],
    );
    assert_error(
        &format!("{PIECE}[fabric]\ndensity = 0\n"),
        "4",
        &["fabric.density"],
    );
}

#[test]
fn missing_scene_file_is_an_io_error_naming_it() {
    let e = read_scene(Path::new("/nonexistent/scene.toml")).unwrap_err();
    assert!(matches!(e, FormatError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/scene.toml"));
}
