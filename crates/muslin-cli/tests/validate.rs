//! `muslin validate` and `muslin fabrics`: report lines, JSON files, bad
//! input.

use serde_json::Value;
use std::process::{Command, Output};

fn muslin(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_muslin"))
        .args(args)
        .output()
        .expect("the muslin binary runs")
}

fn bad_input(o: &Output) -> String {
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert!(e.starts_with("error: "), "stderr: {e}");
    assert!(!e.contains("panicked"), "{e}");
    e
}

#[test]
fn validate_writes_one_check_per_scene_and_fabric() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("checks.json");
    let o = muslin(&[
        "validate",
        "--quick",
        "--no-cusick",
        "--fabric",
        "wang2011/royal-target",
        "--json",
        json.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let checks: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("JSON written")).unwrap();
    assert_eq!(checks.len(), 2, "{checks:?}");
    for c in &checks {
        assert_eq!(c["fabric"], "wang2011/royal-target");
        for key in ["simulated", "reference", "relative_error"] {
            assert!(c[key].as_f64().is_some_and(f64::is_finite), "{key} in {c}");
        }
        assert!(stdout.contains(c["scene"].as_str().unwrap().get(..20).unwrap()));
    }
    // The exit status says whether every gated check passed.
    let failed = checks.iter().any(|c| c["pass"] == Value::Bool(false));
    assert_eq!(
        o.status.code(),
        Some(if failed { 1 } else { 0 }),
        "{stdout}"
    );
    assert!(stdout.contains("gated checks pass"), "{stdout}");
    // Nothing but the JSON is left in the folder (temp file renamed).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn validate_rejects_an_unknown_fabric_and_a_bad_json_path() {
    let e = bad_input(&muslin(&["validate", "--fabric", "wang2011/tweed"]));
    assert!(e.contains("unknown fabric \"wang2011/tweed\""), "{e}");
    assert!(e.contains("wang2011/gray-interlock"), "{e}");
    let e = bad_input(&muslin(&[
        "validate",
        "--json",
        "/nonexistent/folder/checks.json",
    ]));
    assert!(e.contains("--json /nonexistent/folder/checks.json"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let e = bad_input(&muslin(&[
        "validate",
        "--json",
        dir.path().to_str().unwrap(),
    ]));
    assert!(e.contains("expected a file path"), "{e}");
    for bad in ["0", "-5", "50", "NaN"] {
        let arg = format!("--cusick-spacing={bad}");
        let e = bad_input(&muslin(&["validate", &arg]));
        assert!(e.contains("--cusick-spacing"), "{bad}: {e}");
    }
}

#[test]
fn fabrics_lists_the_library_and_shows_one_with_sources() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("fabrics.json");
    let o = muslin(&["fabrics", "--json", json.to_str().unwrap()]);
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    for name in ["wang2011/gray-interlock", "petrak2025/M6", "leather"] {
        assert!(stdout.contains(name), "{stdout}");
    }
    let all: Vec<Value> = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(all.len(), muslin_core::library::library().len());
    assert_eq!(all[0]["fabric"]["density"], 0.1238);

    let o = muslin(&["fabrics", "wang2011/gray-interlock"]);
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("2 × c11 at zero strain"), "{stdout}");
    assert!(stdout.contains("warp / bias / weft"), "{stdout}");

    let e = bad_input(&muslin(&["fabrics", "tweed"]));
    assert!(e.contains("unknown fabric \"tweed\""), "{e}");
    let o = muslin(&["fabrics", "--json", "/nonexistent/folder/f.json"]);
    let e = bad_input(&o);
    assert!(e.contains("existing folder"), "{e}");
    assert!(o.stdout.is_empty(), "nothing printed before the error");
}

#[test]
fn run_rejects_an_unknown_fabric_preset_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        "[[piece]]\nrectangle = [1, 1]\nspacing = 0.1\n[fabric]\npreset = \"tweed\"\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let e = bad_input(&muslin(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(e.contains("scene.toml:5:"), "{e}");
    assert!(
        e.contains("unknown fabric \"tweed\"; expected one of: cotton"),
        "{e}"
    );
    assert!(!out.exists(), "nothing written for bad input");
}
