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
    model.bending.energy(positions, &[])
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
            // Every particle carries stencils, free edges too: the whole sheet.
            let expected = 0.5 * fabric.bending / (radius * radius) * 0.16;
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

/// A height field z(offset from the centre, κ) [m].
type Height = fn(DVec2, f64) -> f64;

/// A bend that is not cylindrical costs the sum of its two bends (bending
/// Poisson ratio 0, as fabrics: warp and weft yarns bend independently): a
/// saddle `z = κ(u² − v²)/2` and a twist `z = κuv` both have
/// `κ1² + κ2² = 2κ²`, so `E = B κ² A`. The squared mean curvature that this
/// energy replaced charged nothing for either.
#[test]
fn saddle_and_twist_cost_their_two_principal_bends() {
    let fabric = Fabric {
        bending: 1e-5,
        ..Fabric::default()
    };
    let kappa = 0.5; // small: z stays shallow, so the surface keeps its lengths.
    for spacing in [0.02, 0.01] {
        let model = sheet(0.4, spacing, fabric.clone());
        let centre = DVec2::splat(0.2);
        let shapes: [(&str, Height); 2] = [
            ("saddle", |d, k| 0.5 * k * (d.x * d.x - d.y * d.y)),
            ("twist", |d, k| k * d.x * d.y),
        ];
        for (name, z) in shapes {
            let bent: Vec<DVec3> = model
                .rest
                .iter()
                .map(|&p| {
                    let d = p - centre;
                    DVec3::new(d.x, d.y, z(d, kappa))
                })
                .collect();
            let expected = fabric.bending * kappa * kappa * 0.16;
            let e = bending_energy(&model, &bent);
            assert!(
                (e / expected - 1.0).abs() < 0.03,
                "spacing {spacing}, {name}: E = {e:.4e}, expected {expected:.4e}"
            );
        }
    }
}

/// No wrinkle is free: apart from the flat shapes (z = a + bu + cv: moved
/// or tilted), every out-of-plane shape costs bending energy, so the
/// stencils have no zero-energy mode for a drape to fall into. The lowest
/// eigenvalue of the bending Hessian on the other shapes is of the order of
/// a smooth bowl's Rayleigh quotient, not near zero.
#[test]
fn bending_has_no_zero_energy_wrinkle() {
    let model = sheet(
        0.1,
        0.01,
        Fabric {
            bending: 1.0,
            ..Fabric::default()
        },
    );
    let n = model.particle_count();
    let b = &model.bending;
    let mut k = vec![vec![0.0; n]; n];
    for s in 0..b.len() {
        let range = b.starts[s] as usize..b.starts[s + 1] as usize;
        for i in range.clone() {
            for j in range.clone() {
                k[b.vertices[i] as usize][b.vertices[j] as usize] += b.weights[i] * b.weights[j];
            }
        }
    }
    // The flat modes, orthonormal; lifted out of the way by `lift`.
    let mut flat: Vec<Vec<f64>> = vec![
        vec![1.0; n],
        model.rest.iter().map(|p| p.x).collect(),
        model.rest.iter().map(|p| p.y).collect(),
    ];
    let orthonormal = |basis: &mut Vec<Vec<f64>>, x: &mut Vec<f64>| {
        for q in basis.iter() {
            let d: f64 = x.iter().zip(q).map(|(a, b)| a * b).sum();
            x.iter_mut().zip(q).for_each(|(a, b)| *a -= d * b);
        }
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        x.iter_mut().for_each(|v| *v /= norm);
    };
    let mut basis = Vec::new();
    for mut f in flat.drain(..) {
        orthonormal(&mut basis, &mut f);
        basis.push(f);
    }
    let quotient = |x: &[f64]| -> f64 {
        let kx: f64 = (0..n)
            .map(|i| x[i] * (0..n).map(|j| k[i][j] * x[j]).sum::<f64>())
            .sum();
        kx / x.iter().map(|v| v * v).sum::<f64>()
    };
    let mut bowl: Vec<f64> = model
        .rest
        .iter()
        .map(|p| (p.x - 0.05).powi(2) + (p.y - 0.05).powi(2))
        .collect();
    orthonormal(&mut basis, &mut bowl);
    let smooth = quotient(&bowl);
    let lift = 10.0 * smooth;
    let mut m = k.clone();
    for q in &basis {
        for i in 0..n {
            for j in 0..n {
                m[i][j] += lift * q[i] * q[j];
            }
        }
    }
    // Cholesky of M, then inverse iteration for its smallest eigenvalue.
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = m[i][j] - (0..j).map(|c| l[i][c] * l[j][c]).sum::<f64>();
            if i == j {
                assert!(s > 0.0, "bending Hessian not positive on the wrinkles");
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    let solve = |rhs: &[f64]| -> Vec<f64> {
        let mut y = vec![0.0; n];
        for i in 0..n {
            y[i] = (rhs[i] - (0..i).map(|c| l[i][c] * y[c]).sum::<f64>()) / l[i][i];
        }
        for i in (0..n).rev() {
            y[i] = (y[i] - (i + 1..n).map(|c| l[c][i] * y[c]).sum::<f64>()) / l[i][i];
        }
        y
    };
    let mut x: Vec<f64> = (0..n).map(|i| ((i * 7919) % 101) as f64 - 50.0).collect();
    let mut lowest = 0.0;
    for _ in 0..200 {
        let y = solve(&x);
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        x = y.iter().map(|v| v / norm).collect();
        lowest = quotient(&x)
            + lift
                * basis
                    .iter()
                    .map(|q| q.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>().powi(2))
                    .sum::<f64>();
    }
    println!("lowest wrinkle eigenvalue {lowest:.4e}, smooth bowl {smooth:.4e}");
    assert!(lowest > 0.05 * smooth, "{lowest:e} vs bowl {smooth:e}");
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

/// With seam bending, a joined seam bends as the sheet does: two 0.2 × 0.4 m panels sewn
/// along their long edges and folded 30° at the seam cost what one
/// 0.4 × 0.4 m sheet folded 30° along its middle costs (measured: 3.5 %
/// more at 2 cm spacing), and nothing while
/// the seam is still open (its bending stencils act once it is joined).
/// Without the stencils across the seam the fold is free: each panel stays
/// flat, so its own stencils read no curvature, and a seam folded through
/// itself as it closed stayed folded.
#[test]
fn a_fold_at_a_joined_seam_costs_what_the_fold_costs_in_one_piece() {
    use muslin_core::assembly::{assemble_with, SeamChain};
    use muslin_core::pattern::{EdgeRef, Panel, Pattern};
    let fabric = Fabric {
        bending: 1e-5,
        ..Fabric::default()
    };
    let angle = 30f64.to_radians();
    // Folds the half x > 0.2 m about the line x = 0.2 m, z = 0.
    let fold = |p: DVec3| {
        if p.x <= 0.2 + 1e-9 {
            p
        } else {
            let d = p.x - 0.2;
            DVec3::new(0.2 + d * angle.cos(), p.y, d * angle.sin())
        }
    };
    let spacing = 0.02;
    let whole = sheet(0.4, spacing, fabric.clone());
    let folded: Vec<DVec3> = whole.rest.iter().map(|p| fold(p.extend(0.0))).collect();
    let one_piece = bending_energy(&whole, &folded);

    let pattern = Pattern {
        panels: vec![
            Panel::rectangle("left", 0.2, 0.4),
            Panel::rectangle("right", 0.2, 0.4),
        ],
        ..Pattern::default()
    };
    // The left panel's right edge (1) to the right panel's left edge (3).
    let chain = SeamChain {
        name: "middle".into(),
        a: vec![EdgeRef { panel: 0, edge: 1 }],
        b: vec![EdgeRef { panel: 1, edge: 3 }],
        right_wrong: false,
    };
    let mut a = assemble_with(&pattern, &[chain], spacing).unwrap();
    a.pieces[0].placement = Placement::default();
    a.pieces[1].placement = Placement {
        position: DVec3::new(0.2, 0.0, 0.0),
        ..Placement::default()
    };
    let mut builder = ModelBuilder::new(fabric);
    builder.pieces = a.pieces;
    builder.seams = a.seams;
    builder.sewing.seam_bending = true;
    let sewn = builder.build().unwrap();
    let flat = &sewn.initial_positions;
    let folded: Vec<DVec3> = flat.iter().map(|&p| fold(p)).collect();
    assert!(sewn.seams.gap(0, flat) < 1e-9, "the seam lies closed");
    let joined = sewn.bending.energy(&folded, &[Some(0.0)]);
    let open = sewn.bending.energy(&folded, &[None]);
    println!("fold of 30°: one piece {one_piece:.3e} J, sewn {joined:.3e} J, open {open:.3e} J");
    assert!(
        sewn.bending.energy(flat, &[Some(0.0)]) < 1e-20,
        "flat costs nothing"
    );
    assert!(open < 1e-3 * one_piece, "the open seam's panels stay flat");
    assert!(
        (joined / one_piece - 1.0).abs() < 0.1,
        "sewn {joined:.3e} J against one piece {one_piece:.3e} J"
    );
}
