//! No lost work: a run killed with SIGKILL at a random step, or stopped by
//! SIGINT, continues with `muslin resume DIR` to the same final state bits
//! as an uninterrupted run (compared by report.json's `state_hash`).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const SCENE: &str = r#"
[simulation]
steps = 500
frames_every = 100
[[object]]
builtin = "sphere"
radius = 0.3
[[piece]]
rectangle = [0.8, 0.8]
spacing = 0.02
position = [0, 0.4, 0]
center = true
"#;

fn muslin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_muslin"))
}

fn report_field(dir: &Path, key: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("report.json")).expect("report.json");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v[key].clone()
}

fn uninterrupted_hash(work: &Path) -> serde_json::Value {
    let out = work.join("full");
    let status = muslin()
        .args(["-q", "run", "scene.toml", "--out"])
        .arg(&out)
        .current_dir(work)
        .status()
        .unwrap();
    assert!(status.success());
    report_field(&out, "state_hash")
}

fn setup() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), SCENE).unwrap();
    dir
}

/// A delay drawn from the clock: a different kill step each run.
fn random_delay_ms(max: u64) -> u64 {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as u64;
    (nanos.wrapping_mul(6364136223846793005) >> 33) % max
}

#[test]
fn killed_run_resumes_to_the_same_bits_as_an_uninterrupted_one() {
    let work = setup();
    let expected = uninterrupted_hash(work.path());
    let out = work.path().join("killed");
    let mut child = muslin()
        .args([
            "-q",
            "--checkpoint-every",
            "20",
            "run",
            "scene.toml",
            "--out",
        ])
        .arg(&out)
        .current_dir(work.path())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // Wait for the first checkpoint, then kill at a random later moment.
    let start = Instant::now();
    while !out.join("checkpoint.bin").exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no checkpoint was written"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    std::thread::sleep(Duration::from_millis(random_delay_ms(400)));
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    // It finished before the kill landed (its results written, the
    // checkpoint then removed, the process not yet gone): nothing to
    // resume. The hash must still match.
    if status.success() || !out.join("checkpoint.bin").exists() {
        assert_eq!(report_field(&out, "state_hash"), expected);
        return;
    }
    let resumed = muslin()
        .args(["-q", "resume"])
        .arg(&out)
        .current_dir(work.path())
        .output()
        .unwrap();
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(report_field(&out, "state_hash"), expected);
    assert_eq!(report_field(&out, "steps"), 500);
    assert!(
        !out.join("checkpoint.bin").exists(),
        "a finished run leaves no checkpoint"
    );
    // Every frame of the plan is listed, those from before the kill too.
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("frames/index.json")).unwrap())
            .unwrap();
    assert_eq!(index["frames"].as_array().unwrap().len(), 5);
}

#[test]
fn sigint_saves_a_checkpoint_and_exits_cleanly_then_resumes() {
    let work = setup();
    let expected = uninterrupted_hash(work.path());
    let out = work.path().join("stopped");
    let child = muslin()
        .args(["-q", "run", "scene.toml", "--out"])
        .arg(&out)
        .current_dir(work.path())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let result = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    if result.status.success() {
        return; // finished before the signal arrived
    }
    assert_eq!(result.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("muslin resume"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.join("checkpoint.bin").exists());
    let resumed = muslin()
        .args(["-q", "resume"])
        .arg(&out)
        .current_dir(work.path())
        .status()
        .unwrap();
    assert!(resumed.success());
    assert_eq!(report_field(&out, "state_hash"), expected);
}

#[test]
fn resume_without_a_checkpoint_is_a_clear_error() {
    let work = setup();
    let r = muslin().args(["resume"]).arg(work.path()).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("checkpoint.bin") && stderr.contains("no checkpoint"),
        "{stderr}"
    );
}

#[test]
fn damaged_checkpoint_is_a_clear_error() {
    let work = setup();
    let dir = work.path().join("bad");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("checkpoint.bin"),
        b"MUSLINCK\x01\x00\x00\x00garbage",
    )
    .unwrap();
    let r = muslin().args(["resume"]).arg(&dir).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("checkpoint") && !stderr.contains("panicked"),
        "{stderr}"
    );
}
