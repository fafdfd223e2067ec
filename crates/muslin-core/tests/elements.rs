//! The fabric elements reproduce the continuum quantities they stand for,
//! per unit of fabric, at any spacing.

use muslin_core::forces::{compute_forces, ForceScratch, Surroundings};
use muslin_core::{Contour, DVec2, DVec3, Fabric, ModelBuilder, Piece, Placement};

fn sheet(size: f64, spacing: f64, fabric: Fabric) -> muslin_core::Model {
    let mut piece = Piece::new("sheet", Contour::rectangle(size, size), spacing);
    piece.placement = Placement::default();
    ModelBuilder::new(fabric).piece(piece).build().unwrap()
}

fn bending_energy(model: &muslin_core::Model, positions: &[DVec3]) -> f64 {
    model.bending.energy(positions)
}

#[test]
fn bending_energy_of_a_cylinder_matches_half_b_kappa_squared() {
    // A sheet rolled onto a cylinder of radius R has curvature 1/R:
    // E = ½ B (1/R)² × area, whatever the spacing.
    let fabric = Fabric {
        bending: 1e-5,
        ..Fabric::default()
    };
    let radius = 0.2;
    for spacing in [0.02, 0.01, 0.005] {
        let model = sheet(0.4, spacing, fabric.clone());
        for angle in [0.0f64, 90.0, 45.0] {
            // Roll about an axis at `angle` from the weft (0: warp curls).
            let (s, c) = angle.to_radians().sin_cos();
            let rolled: Vec<DVec3> = model
                .rest
                .iter()
                .map(|p: &DVec2| {
                    let (along, across) = (c * p.x + s * p.y, -s * p.x + c * p.y);
                    let a = along / radius;
                    DVec3::new(radius * a.sin(), across, radius * a.cos())
                })
                .collect();
            // Boundary particles carry no bending stencil (a free edge has no
            // moment): the stencils cover the sheet less half a spacing all round.
            let covered = (0.4 - spacing) * (0.4 - spacing);
            let expected = 0.5 * fabric.bending / (radius * radius) * covered;
            let e = bending_energy(&model, &rolled);
            let rel = (e - expected).abs() / expected;
            assert!(
                rel < 0.02,
                "spacing {spacing}, roll at {angle}°: E = {e:.4e}, expected {expected:.4e}"
            );
        }
        assert!(bending_energy(&model, &model.initial_positions) < 1e-20);
    }
}

#[test]
fn uniaxial_stretch_force_is_stiffness_times_strain_per_width() {
    // Stretch the sheet by 1 % along the warp: the force through any cut
    // across the warp is k_warp × strain × width [N], at any spacing.
    for spacing in [0.05, 0.02, 0.01] {
        let fabric = Fabric {
            stretch_warp: 100.0,
            stretch_weft: 100.0,
            shear: 0.0,
            bending: 0.0,
            stretch_damping: 0.0,
            damping: 0.0,
            ..Fabric::default()
        };
        let model = sheet(0.5, spacing, fabric);
        let n = model.particle_count();
        let stretched: Vec<DVec3> = model
            .rest
            .iter()
            .map(|p| DVec3::new(p.x * 1.01, p.y, 0.0))
            .collect();
        let mut forces = vec![DVec3::ZERO; n];
        let mut gravity_free = model.clone();
        gravity_free.gravity = DVec3::ZERO;
        let around = Surroundings::at(&gravity_free, 0.0, &[]);
        compute_forces(
            &gravity_free,
            &stretched,
            &vec![DVec3::ZERO; n],
            around,
            &[],
            &mut ForceScratch::default(),
            &mut forces,
        );
        // Sum of x-forces on the particles of the right edge.
        let pull: f64 = (0..n)
            .filter(|&i| (model.rest[i].x - 0.5).abs() < 1e-9)
            .map(|i| forces[i].x)
            .sum();
        let expected = -100.0 * 0.01 * 0.5;
        assert!(
            (pull - expected).abs() < 0.02 * expected.abs(),
            "spacing {spacing}: {pull} N, expected {expected} N"
        );
    }
}

#[test]
fn particle_masses_add_up_to_the_fabric_mass() {
    let model = sheet(0.6, 0.013, Fabric::default());
    let expected = Fabric::default().density * 0.36;
    assert!((model.total_mass() - expected).abs() < 1e-12);
}
