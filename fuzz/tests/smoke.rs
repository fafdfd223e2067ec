//! A short, deterministic run of every fuzz target, so `cargo test` exercises
//! the harnesses and the seed corpus: a fixed seed and a fixed number of
//! inputs per target (a few seconds in all). The long runs are
//! scripts/fuzz.sh (docs/fuzzing.md).

use std::time::Duration;

use muslin_fuzz::engine::{self, Budget};
use muslin_fuzz::{seeds, Target};

fn smoke(target: Target, iterations: u64) {
    let budget = Budget {
        iterations: Some(iterations),
        duration: None,
        input_timeout: Duration::from_secs(10),
    };
    match engine::run(target, 0x6d75_736c_696e, budget) {
        Ok(stats) => assert!(stats.inputs >= iterations, "{stats:?}"),
        Err(failure) => panic!(
            "{}: {} on a {}-byte input: {:?}",
            target.name(),
            failure.message,
            failure.input.len(),
            String::from_utf8_lossy(&failure.input[..failure.input.len().min(400)])
        ),
    }
}

#[test]
fn obj_smoke() {
    smoke(Target::Obj, 3000);
}

#[test]
fn stl_smoke() {
    smoke(Target::Stl, 3000);
}

#[test]
fn ply_smoke() {
    smoke(Target::Ply, 3000);
}

#[test]
fn facelist_smoke() {
    smoke(Target::FaceList, 3000);
}

#[test]
fn scene_smoke() {
    smoke(Target::Scene, 1500);
}

#[test]
fn scene_build_smoke() {
    smoke(Target::SceneBuild, 400);
}

#[test]
fn garmentcode_smoke() {
    smoke(Target::GarmentCode, 1000);
}

#[test]
fn svg_smoke() {
    smoke(Target::Svg, 1000);
}

#[test]
fn dxf_smoke() {
    smoke(Target::Dxf, 3000);
}

#[test]
fn every_target_has_seeds() {
    for target in Target::ALL {
        let corpus = seeds::corpus(target);
        assert!(!corpus.is_empty(), "{}: no seeds", target.name());
        assert!(corpus
            .iter()
            .all(|(_, bytes)| bytes.len() <= seeds::MAX_SEED_BYTES));
    }
}

#[test]
fn obj_prefix_keeps_faces_of_kept_vertices() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n";
    let cut = String::from_utf8(seeds::obj_prefix(obj.as_bytes(), 60)).unwrap();
    assert!(cut.contains("f 1 2 3"), "{cut}");
    assert!(!cut.contains("f 2 4 3"), "{cut}");
}
