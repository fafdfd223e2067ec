//! The implicit integrator: stable at large steps with the stiffest fabric,
//! adds no energy, keeps a cloth at rest at rest, and rests where leapfrog
//! rests.

use muslin_core::implicit::ImplicitSettings;
use muslin_core::shapes;
use muslin_core::solver::Integrator;
use muslin_core::{
    Contour, DVec2, DVec3, Fabric, Friction, Model, ModelBuilder, Piece, Pins, Placement,
    SettleCriterion, Simulation,
};

/// The stiffest fabric of muslin's measured set: Wang et al. 2011
/// "royal-target" (65/35 cotton/polyester pants twill), first strain sample:
/// 2 017 / 2 035 N/m warp/weft, 105 N/m shear, 220 g/m².
fn stiffest() -> Fabric {
    Fabric {
        density: 0.22,
        stretch_warp: 2016.6,
        stretch_weft: 2035.0,
        shear: 104.8,
        bending: 1.25e-4,
        ..Fabric::default()
    }
}

/// A `size` square hanging in the XY plane from its two top corners.
fn hanging(fabric: Fabric, size: f64, spacing: f64) -> Model {
    let mut piece = Piece::new("sheet", Contour::rectangle(size, size), spacing);
    piece.placement = Placement {
        position: DVec3::new(-0.5 * size, 1.0, 0.0),
        ..Placement::default()
    };
    piece.pins = Pins::Points(vec![DVec2::new(0.0, size), DVec2::new(size, size)]);
    ModelBuilder::new(fabric).piece(piece).build().unwrap()
}

fn implicit(model: Model, dt: f64) -> Simulation {
    let mut sim = Simulation::new(model, dt);
    sim.integrator = Integrator::Implicit(ImplicitSettings::default());
    sim
}

#[test]
fn stiffest_fabric_at_5_mm_is_stable_at_1_60_and_1_200_s_and_gains_no_energy() {
    for (dt, seconds) in [(1.0 / 60.0, 1.5), (1.0 / 200.0, 0.75)] {
        let mut sim = implicit(hanging(stiffest(), 0.2, 0.005), dt);
        assert!(
            dt > 100.0 * sim.model.stable_step_estimate(),
            "the step must be far beyond leapfrog's"
        );
        let e0 = sim.total_energy();
        let fall = sim.model.total_mass() * 9.81 * 0.2;
        let mut highest = e0;
        sim.run((seconds / dt) as u64, |s| {
            highest = highest.max(s.total_energy())
        });
        let r = sim.report();
        assert!(r.blow_up.is_none(), "dt {dt}: {:?}", r.blow_up);
        assert!(
            highest - e0 < 1e-3 * fall,
            "dt {dt}: energy rose from {e0} J to {highest} J"
        );
        // A stiff woven barely stretches under its own weight: away from the
        // two pin points (where the load concentrates) strain stays small.
        assert!(
            r.mean_strain < 0.005,
            "dt {dt}: mean strain {}",
            r.mean_strain
        );
        let solve = r.linear_solve.expect("implicit runs report their solves");
        assert!(solve.iterations > 0 && solve.last_residual.is_finite());
        println!(
            "dt {dt:.4}: {} steps, mean {:.1} CG iterations, energy {e0:.5} → {:.5} J",
            r.steps,
            solve.mean_iterations,
            sim.total_energy()
        );
    }
}

#[test]
fn a_cloth_at_rest_on_the_ground_stays_at_rest() {
    // Stiff fabric resting flat at the thickness on a box: 300 steps of
    // 1/60 s must not set it moving.
    let fabric = stiffest();
    let th = fabric.thickness;
    let mut piece = Piece::new("cloth", Contour::rectangle(0.3, 0.3), 0.01);
    piece.placement = Placement::horizontal(DVec3::new(-0.15, th, 0.15));
    let ground = shapes::box_mesh(DVec3::new(1.0, 0.2, 1.0), DVec3::new(0.0, -0.1, 0.0));
    let model = ModelBuilder::new(fabric)
        .piece(piece)
        .object("ground", ground)
        .build()
        .unwrap();
    let start = model.initial_positions.clone();
    let mut sim = implicit(model, 1.0 / 60.0);
    let mut fastest: f64 = 0.0;
    sim.run(300, |s| fastest = fastest.max(s.last_step().max_speed));
    let moved = sim
        .state
        .positions
        .iter()
        .zip(&start)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(sim.blow_up.is_none());
    assert!(fastest < 1e-3, "a particle reached {fastest} m/s");
    assert!(moved < 1e-4, "a particle moved {moved} m");
    assert_eq!(sim.penetrations(), 0);
}

#[test]
fn hanging_sheet_rests_where_leapfrog_rests() {
    let fabric = Fabric {
        damping: 2.0,
        ..Fabric::default()
    };
    let model = hanging(fabric.clone(), 0.3, 0.02);
    let dt = model.stable_step_estimate();
    // Settled to an RMS speed of 0.14 mm/s, so both are at rest.
    let still = SettleCriterion {
        kinetic_energy: 1e-8,
        duration: 0.2,
    };
    let mut leapfrog = Simulation::new(model, dt);
    leapfrog.settle = still;
    assert!(leapfrog.run_until_settled(100_000, |_| {}));
    let mut big = implicit(hanging(fabric, 0.3, 0.02), 1.0 / 100.0);
    big.settle = still;
    assert!(big.run_until_settled(5_000, |_| {}));
    let worst = leapfrog
        .state
        .positions
        .iter()
        .zip(&big.state.positions)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    println!(
        "leapfrog {} steps of {dt:.2e} s, implicit {} of 1/100 s: largest difference {worst:.2e} m",
        leapfrog.state.step, big.state.step
    );
    // Stated tolerance: 0.5 mm on a 30 cm sheet that sags about 4 cm
    // (measured: 0.16 mm).
    assert!(worst < 5e-4, "rest shapes differ by up to {worst} m");
}

#[test]
fn implicit_steps_are_the_same_bits_for_1_and_2_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut fabric = stiffest();
            fabric.friction = Friction::coulomb(0.5);
            let mut piece = Piece::new("cloth", Contour::rectangle(0.6, 0.6), 0.01);
            piece.placement = Placement::horizontal(DVec3::new(-0.3, 0.3, 0.3));
            let model = ModelBuilder::new(fabric)
                .piece(piece)
                .object("sphere", shapes::uv_sphere(0.25, 48, 33))
                .build()
                .unwrap();
            let mut sim = implicit(model, 1.0 / 60.0);
            sim.run(40, |_| {});
            assert!(sim.last_step().contacts > 100);
            sim.state.hash()
        })
    };
    assert_eq!(run(1), run(2));
}
