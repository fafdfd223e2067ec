//! Same input, same bits, whatever the thread count: the state hash after N
//! steps of a scene with contacts and friction is pinned, and checked with 1,
//! 2, 3 and 4 worker threads.

use muslin_core::shapes;
use muslin_core::{Contour, DVec3, Fabric, ModelBuilder, Piece, Placement, Simulation};

/// A 0.6 m cloth falling onto a sphere, at its stable step.
fn cloth_on_sphere() -> Simulation {
    let mut piece = Piece::new("cloth", Contour::rectangle(0.6, 0.6), 0.02);
    piece.placement = Placement::horizontal(DVec3::new(-0.3, 0.3, 0.3));
    let model = ModelBuilder::new(Fabric::default())
        .piece(piece)
        .object("sphere", shapes::uv_sphere(0.25, 48, 33))
        .build()
        .unwrap();
    let dt = model.stable_step_estimate();
    Simulation::new(model, dt)
}

fn hash_after(steps: u64, threads: usize) -> u64 {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = cloth_on_sphere();
        sim.run(steps, |_| {});
        assert!(
            sim.last_step().contacts > 100,
            "the scene must exercise contacts"
        );
        sim.state.hash()
    })
}

/// The pinned hash. It changes only when the physics changes on purpose:
/// then update it in the same commit, saying why.
const PINNED: u64 = 0x66e7_63dd_2994_9ac2;

#[test]
fn state_hash_is_the_same_for_1_2_3_and_4_threads() {
    let reference = hash_after(400, 1);
    for threads in [2, 3, 4] {
        assert_eq!(
            hash_after(400, threads),
            reference,
            "{threads} threads differ from 1"
        );
    }
    if PINNED != 0 {
        assert_eq!(
            reference, PINNED,
            "state hash after 400 steps changed: {reference:#x}"
        );
    } else {
        println!("state hash {reference:#x}");
    }
}

#[test]
fn a_restored_checkpoint_continues_to_the_same_bits() {
    let build = cloth_on_sphere;
    let mut straight = build();
    straight.run(300, |_| {});
    let mut first = build();
    first.run(170, |_| {});
    let saved = first.checkpoint();
    drop(first);
    // Resume on another thread count, too.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let resumed = pool.install(|| {
        let mut sim = build();
        sim.restore(saved).unwrap();
        sim.run(130, |_| {});
        sim
    });
    assert_eq!(resumed.state.step, 300);
    assert_eq!(resumed.state.hash(), straight.state.hash());
    assert_eq!(resumed.report().settled, straight.report().settled);
}
