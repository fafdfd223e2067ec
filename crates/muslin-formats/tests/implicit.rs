//! The implicit solver on the peers' sphere scene: at ten times leapfrog's
//! step it drapes to the same rest shape.

use muslin_core::implicit::ImplicitSettings;
use muslin_core::solver::Integrator;
use muslin_core::{DVec3, Simulation};
use muslin_formats::scenes;

/// Mean distance from each particle of one cloth to the nearest particle of
/// the other, both ways [m]: the fold patterns of two drapes need not match
/// particle for particle.
fn surface_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    let one = |a: &[DVec3], b: &[DVec3]| {
        a.iter()
            .map(|p| {
                b.iter()
                    .map(|q| (*p - *q).length_squared())
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .sum::<f64>()
            / a.len() as f64
    };
    0.5 * (one(a, b) + one(b, a))
}

fn settle(integrator: Integrator, dt: f64) -> Simulation {
    let scene = scenes::peers().unwrap();
    let mut sim = scene.simulation(scene.builder.build().unwrap());
    sim.dt = dt;
    sim.integrator = integrator;
    assert!(
        sim.run_until_settled((20.0 / dt) as u64, |_| {}),
        "not settled"
    );
    sim
}

#[test]
fn peers_sphere_rest_shape_at_1_60_s_matches_leapfrog_at_1_600_s() {
    let small = settle(Integrator::Leapfrog, 1.0 / 600.0);
    let large = settle(
        Integrator::Implicit(ImplicitSettings::default()),
        1.0 / 60.0,
    );
    let (a, b) = (small.report(), large.report());
    let distance = surface_distance(&small.state.positions, &large.state.positions);
    println!(
        "surface distance {distance:.4} m; lowest {:.4} / {:.4} m; contacts {} / {}",
        a.lowest_y_m, b.lowest_y_m, a.contacts, b.contacts
    );
    // Stated tolerance: the particle spacing (2.9 cm) for the mean surface
    // distance and the hem height, 5 % for the contact area (measured:
    // 2.5 cm, 1.9 cm, 0.5 %). Friction makes the folds path-dependent.
    let spacing = 2.0 / 69.0;
    assert!(distance < spacing, "surface distance {distance} m");
    assert!((a.lowest_y_m - b.lowest_y_m).abs() < spacing);
    let contacts = (a.contacts as f64 - b.contacts as f64).abs() / a.contacts as f64;
    assert!(contacts < 0.05, "contacts {} vs {}", a.contacts, b.contacts);
    assert_eq!(b.penetrations, 0);
}
