//! The `muslin` binary, run as a user would: outputs, report keys, exit codes
//! and error messages.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn muslin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_muslin"))
        .args(args)
        .output()
        .expect("the muslin binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn succeeded(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        stderr(o)
    );
}

/// Fails with exit code 2, an `error:` line, and no panic.
fn bad_input(o: &Output) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert!(e.starts_with("error: "), "stderr: {e}");
    assert!(
        !e.contains("panicked") && !e.contains("RUST_BACKTRACE"),
        "{e}"
    );
    e
}

fn report(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json written");
    serde_json::from_str(&text).expect("report.json is JSON")
}

const REQUIRED_KEYS: &[&str] = &[
    "steps",
    "wall_s",
    "stages",
    "particles",
    "faces",
    "penetrations",
    "max_strain",
    "settled",
    "scene",
    "muslin_version",
    "threads",
    "imports",
    "outputs",
];

fn assert_report_keys(r: &Value) {
    for key in REQUIRED_KEYS {
        assert!(r.get(key).is_some(), "report.json lacks '{key}': {r}");
    }
    for stage in ["forces", "integration", "collision_detection", "correction"] {
        assert!(r["stages"][stage].is_f64(), "stage {stage}: {r}");
    }
}

fn sphere_asset() -> PathBuf {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/assets/objects/sphere_r0.5_4800.obj"
    ));
    assert!(
        path.is_file(),
        "asset missing: {} (the shared assets folder is expected beside the project)",
        path.display()
    );
    path
}

const SMALL_SCENE: &str = r#"
name = "small sphere"
[simulation]
steps = 300

[[object]]
builtin = "sphere"
radius = 0.2
faces = 800

[[piece]]
name = "cloth"
rectangle = [0.5, 0.5]
spacing = 0.025
position = [0.0, 0.25, 0.0]
center = true
"#;

#[test]
fn demo_writes_outputs_and_a_sane_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let o = muslin(&[
        "demo",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ]);
    succeeded(&o);
    assert!(o.stdout.is_empty(), "--quiet prints nothing");
    let r = report(&out);
    assert_report_keys(&r);
    assert_eq!(r["scene"], "demo");
    assert_eq!(r["threads"], 2);
    assert_eq!(r["penetrations"], 0, "{r}");
    assert!(r["particles"].as_u64().unwrap() > 1000);
    assert!(r["faces"].as_u64().unwrap() > 1000);
    assert!(r["steps"].as_u64().unwrap() > 0);
    assert!(r["max_strain"].as_f64().unwrap() < 0.5, "{r}");
    assert!(r["blow_up"].is_null());
    for f in ["cloth.obj", "cloth.ply", "object.obj", "frames/index.json"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let outputs: Vec<&str> = r["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(outputs.last(), Some(&"report.json"));
    assert!(outputs.contains(&"cloth.obj") && outputs.contains(&"frames/index.json"));
}

#[test]
fn demo_prints_a_summary_paragraph() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d");
    // Fewer steps would be quicker, but demo has no options: it is the demo.
    let o = muslin(&["demo", "--out", out.to_str().unwrap()]);
    succeeded(&o);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("particles") && text.contains("inside the form"),
        "{text}"
    );
    assert!(
        text.contains(&out.join("cloth.obj").display().to_string()),
        "{text}"
    );
    assert!(
        stderr(&o).is_empty(),
        "no progress bar when stderr is not a terminal"
    );
}

#[test]
fn run_writes_meshes_report_and_frames() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small.toml");
    std::fs::write(&scene, SMALL_SCENE).unwrap();
    let out = dir.path().join("out");
    let o = muslin(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--frames-every",
        "100",
        "--threads",
        "2",
    ]);
    succeeded(&o);
    let summary = String::from_utf8_lossy(&o.stdout);
    assert!(
        summary.contains("300 steps") && summary.contains("penetrations"),
        "{summary}"
    );
    let r = report(&out);
    assert_report_keys(&r);
    assert_eq!(r["steps"], 300);
    assert_eq!(r["scene"], "small sphere");
    assert_eq!(r["particles"], 21 * 21);
    assert_eq!(r["penetrations"], 0);
    for f in ["cloth.obj", "cloth.ply", "object.obj"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let obj = std::fs::read_to_string(out.join("cloth.obj")).unwrap();
    assert!(obj.contains("\ng cloth\n"));
    assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 441);
    let index: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("frames/index.json")).unwrap())
            .unwrap();
    let frames = index["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 3);
    assert_eq!(frames[0]["step"], 100);
    assert_eq!(frames[0]["file"], "frames/frame_000100.ply");
    for f in frames {
        assert!(out.join(f["file"].as_str().unwrap()).is_file());
    }

    // --steps overrides the scene; no frames unless asked.
    let out2 = dir.path().join("out2");
    let o = muslin(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--steps",
        "20",
        "--quiet",
    ]);
    succeeded(&o);
    assert_eq!(report(&out2)["steps"], 20);
    assert!(!out2.join("frames").exists());
}

#[test]
fn drop_drapes_over_a_mesh_file() {
    let sphere = sphere_asset();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("drop");
    let o = muslin(&[
        "drop",
        sphere.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--steps",
        "200",
        "--quiet",
        "--threads",
        "2",
    ]);
    succeeded(&o);
    let r = report(&out);
    assert_report_keys(&r);
    assert_eq!(r["steps"], 200);
    assert_eq!(r["particles"], 3600, "60 × 60 by default");
    assert_eq!(r["faces"], 4800);
    assert_eq!(r["penetrations"], 0);
    assert_eq!(r["imports"]["sphere_r0.5_4800"]["triangles"], 4800);
    let dt = r["dt_s"].as_f64().unwrap();
    assert!(dt <= 1.0 / 600.0 && dt <= r["stable_dt_estimate_s"].as_f64().unwrap());
    // Centred 5 cm above the top, so 200 steps have not reached the floor.
    assert!(r["lowest_y_m"].as_f64().unwrap() > -0.6);
}

#[test]
fn missing_scene_file_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let o = muslin(&[
        "run",
        "no-such-scene.toml",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let e = bad_input(&o);
    assert!(e.contains("no-such-scene.toml"), "{e}");
}

#[test]
fn toml_syntax_error_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("broken.toml");
    std::fs::write(
        &scene,
        "[simulation]\nsteps = 10\n\n[[piece]\nspacing = 0.1\n",
    )
    .unwrap();
    let o = muslin(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let e = bad_input(&o);
    assert!(e.contains(&format!("{}:4:", scene.display())), "{e}");
}

#[test]
fn unknown_scene_key_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("typo.toml");
    std::fs::write(&scene, SMALL_SCENE.replace("spacing", "spaceing")).unwrap();
    let o = muslin(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let e = bad_input(&o);
    assert!(e.contains("typo.toml:") && e.contains("spaceing"), "{e}");
}

#[test]
fn missing_mesh_for_drop_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let o = muslin(&[
        "drop",
        "no-such-mesh.obj",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let e = bad_input(&o);
    assert!(e.contains("no-such-mesh.obj"), "{e}");
}

#[test]
fn unsupported_mesh_extension_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("thing.3ds");
    std::fs::write(&mesh, "not a mesh").unwrap();
    let o = muslin(&[
        "drop",
        mesh.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let e = bad_input(&o);
    assert!(e.contains("thing.3ds") && e.contains(".obj"), "{e}");
}

#[test]
fn zero_spacing_is_bad_input() {
    let sphere = sphere_asset();
    let dir = tempfile::tempdir().unwrap();
    let o = muslin(&[
        "drop",
        sphere.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
        "--spacing",
        "0",
    ]);
    let e = bad_input(&o);
    assert!(e.contains("--spacing"), "{e}");
}

#[test]
fn usage_errors_exit_with_2() {
    bad_input(&muslin(&["frobnicate"]));
    bad_input(&muslin(&["run"]));
    bad_input(&muslin(&["demo", "--threads", "0"]));
    let o = muslin(&["--help"]);
    succeeded(&o);
    let help = String::from_utf8_lossy(&o.stdout);
    for cmd in ["run", "drop", "demo", "bench"] {
        assert!(help.contains(cmd), "{help}");
    }
}

#[test]
fn blow_up_still_writes_outputs_and_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("stiff.toml");
    // A step 100× the stable one for this stiffness.
    std::fs::write(
        &scene,
        "[simulation]\ndt = 0.01\nsteps = 50\n[fabric]\nstretch_warp = 1e5\nstretch_weft = 1e5\n\
         [[piece]]\nrectangle = [0.5, 0.5]\nspacing = 0.05\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = muslin(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{e}");
    assert!(
        e.starts_with("error: the simulation blew up at step"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    let r = report(&out);
    assert!(r["blow_up"]["reason"].is_string(), "{r}");
    assert!(out.join("cloth.obj").is_file() && out.join("cloth.ply").is_file());
}

#[test]
fn sew_a_folder_sews_each_pattern_and_records_the_ones_that_fail() {
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/assets");
    let dir = tempfile::tempdir().unwrap();
    let patterns = dir.path().join("patterns");
    std::fs::create_dir(&patterns).unwrap();
    std::fs::copy(
        format!("{assets}/patterns/garmentcode/shirt_mean_specification.json"),
        patterns.join("shirt_specification.json"),
    )
    .unwrap();
    std::fs::write(patterns.join("broken_specification.json"), "{").unwrap();
    let out = dir.path().join("out");
    let o = muslin(&[
        "--quiet",
        "sew",
        patterns.to_str().unwrap(),
        "--body",
        &format!("{assets}/bodies/mean_all.obj"),
        "--spacing",
        "0.03",
        "--out",
        out.to_str().unwrap(),
    ]);
    succeeded(&o);
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("batch.json")).unwrap()).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert!(rows[0]["error"]
        .as_str()
        .unwrap()
        .contains("broken_specification.json:1"));
    assert_eq!(rows[1]["out"], "shirt");
    assert!(rows[1]["steps"].as_u64().unwrap() > 0);
    assert!(rows[1]["seams"].as_u64().unwrap() == 18);
    assert!(out.join("shirt/report.json").is_file());
}

#[test]
fn sew_on_an_svg_says_the_seams_go_in_a_scene_file() {
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/assets");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = muslin(&[
        "sew",
        &format!("{assets}/patterns/freesewing/penelope_cisFemaleAdult36_outline.svg"),
        "--body",
        &format!("{assets}/bodies/mean_all.obj"),
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = bad_input(&o);
    assert!(
        e.contains("penelope_cisFemaleAdult36_outline.svg")
            && e.contains("penelope.back, penelope.front, penelope.waistband")
            && e.contains("[[seam]]")
            && e.contains("muslin run"),
        "{e}"
    );
    assert!(!out.exists(), "nothing written");
}

#[test]
fn the_penelope_example_scene_reads_as_shipped() {
    // The example as shipped (its pattern path relative to the repository),
    // only checked to read and build here: tests/scene_patterns.rs runs it.
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/penelope_dress_form.toml"
    );
    let scene = muslin_formats::read_scene(Path::new(example)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene.builder.pieces.len(), 4);
    assert_eq!(scene.builder.seams.len(), 13);
}
