//! Malformed inputs through the `muslin` binary: `drop FILE` and `run SCENE`
//! exit with code 2, say `error: ` and the file's name on stderr, never
//! panic or hang, and leave nothing half-written in the output folder.
//! The files are muslin-formats' malformed-input corpus
//! (crates/muslin-formats/tests/data/malformed/, docs/fuzzing.md).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a rejected input may take [s]: a read error comes before any
/// simulation.
const LIMIT: Duration = Duration::from_secs(30);

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../muslin-formats/tests/data/malformed")
        .join(name)
}

struct Run {
    code: Option<i32>,
    stderr: String,
}

/// Runs `muslin ARGS`, killing it past [`LIMIT`].
fn muslin(args: &[&str]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_muslin"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the muslin binary runs");
    let mut stderr_pipe = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr_pipe.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("muslin {args:?} still running after {LIMIT:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Run {
        code: status.code(),
        stderr: reader.join().unwrap(),
    }
}

/// Every file under `dir`, relative to it.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                out.extend(files_under(&path));
            } else {
                out.push(path.strip_prefix(dir).unwrap_or(&path).to_path_buf());
            }
        }
    }
    out
}

/// Exit code 2, `error: ` naming `file`, no panic, and `out` holding only
/// what was there before (the `keep.txt` sentinel).
fn assert_rejected(run: &Run, file: &str, out: &Path) {
    let e = &run.stderr;
    assert_eq!(run.code, Some(2), "stderr: {e}");
    assert!(e.starts_with("error: "), "stderr: {e}");
    assert!(e.contains(file), "'{file}' not named in: {e}");
    for bad in ["panicked", "RUST_BACKTRACE", "stack backtrace"] {
        assert!(!e.contains(bad), "'{bad}' in: {e}");
    }
    let left = files_under(out);
    assert_eq!(
        left,
        vec![PathBuf::from("keep.txt")],
        "output folder changed: {left:?}"
    );
}

/// An output folder that already holds one file, which must be left alone.
fn out_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("keep.txt"), "from before").unwrap();
    dir
}

fn drop_rejects(name: &str) {
    let out = out_dir();
    let mesh = corpus(name);
    let run = muslin(&[
        "drop",
        mesh.to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_rejected(&run, name, out.path());
}

fn run_rejects(scene: &Path, named: &str) {
    let out = out_dir();
    let run = muslin(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_rejected(&run, named, out.path());
}

#[test]
fn drop_truncated_obj() {
    drop_rejects("truncated_mid_record.obj");
}

#[test]
fn drop_utf16_obj() {
    drop_rejects("utf16.obj");
}

#[test]
fn drop_binary_garbage_stl() {
    drop_rejects("binary_garbage.stl");
}

#[test]
fn drop_ply_with_huge_list_count() {
    drop_rejects("huge_list_count.ply");
}

#[test]
fn drop_ply_at_the_f64_limit() {
    drop_rejects("near_f64_limit.ply");
}

#[test]
fn drop_all_degenerate_face_list() {
    drop_rejects("all_degenerate.faces");
}

#[test]
fn drop_empty_file() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("empty.obj");
    std::fs::write(&mesh, "").unwrap();
    let out = out_dir();
    let run = muslin(&[
        "drop",
        mesh.to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
    ]);
    assert_rejected(&run, "empty.obj", out.path());
}

#[test]
fn run_unterminated_string() {
    run_rejects(
        &corpus("unterminated_string.toml"),
        "unterminated_string.toml:4",
    );
}

#[test]
fn run_non_utf8_scene() {
    run_rejects(&corpus("non_utf8.toml"), "non_utf8.toml:4");
}

#[test]
fn run_empty_scene() {
    run_rejects(&corpus("empty.toml"), "empty.toml");
}

#[test]
fn run_tiny_spacing_fails_fast() {
    run_rejects(&corpus("tiny_spacing.toml"), "tiny_spacing.toml:1");
}

#[test]
fn run_circle_with_too_many_segments() {
    run_rejects(&corpus("circle_segments.toml"), "circle_segments.toml:1");
}

#[test]
fn run_scene_whose_object_file_is_malformed() {
    // The error is the object file's own, with its line.
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(corpus("huge_exponent.obj"), dir.path().join("form.obj")).unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        "[[piece]]\nrectangle = [1, 1]\nspacing = 0.25\n\n[[object]]\nfile = \"form.obj\"\n",
    )
    .unwrap();
    run_rejects(&scene, "form.obj:2");
}

#[test]
fn sew_rejects_a_malformed_pattern_with_its_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let pattern = dir.path().join("broken_specification.json");
    std::fs::write(&pattern, "{\n  \"pattern\": {\n    \"panels\": [1, 2\n").unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "x").unwrap();
    // The pattern is read first: the body need not exist.
    let run = muslin(&[
        "sew",
        pattern.to_str().unwrap(),
        "--body",
        "missing.obj",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_rejected(&run, "broken_specification.json:", &out);
}

/// `muslin sew` of missing files with one bad option: refused before
/// anything is read, naming `expected`, the output folder untouched.
fn assert_sew_option_rejected(option: &str, value: &str, expected: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "x").unwrap();
    let run = muslin(&[
        "sew",
        "missing.json",
        "--body",
        "missing.obj",
        option,
        value,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_rejected(&run, expected, &out);
}

#[test]
fn sew_rejects_a_bad_spacing_before_reading_anything() {
    assert_sew_option_rejected("--spacing", "0", "--spacing");
}

#[test]
fn sew_rejects_an_unknown_fabric_naming_the_library() {
    assert_sew_option_rejected(
        "--fabric",
        "tweed",
        "--fabric: unknown fabric \"tweed\"; expected one of: cotton",
    );
}
