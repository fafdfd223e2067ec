//! Physical checks of the engine: each can fail, each says what it expects.

use muslin_core::shapes;
use muslin_core::{
    Contour, DQuat, DVec3, Fabric, Friction, ModelBuilder, Piece, Placement, Simulation, TriMesh,
};

fn square(size: f64, spacing: f64, center: DVec3) -> Piece {
    let mut p = Piece::new("cloth", Contour::rectangle(size, size), spacing);
    p.placement = Placement::horizontal(center + DVec3::new(-0.5 * size, 0.0, 0.5 * size));
    p
}

fn nearest_distance(sim: &Simulation, p: DVec3) -> f64 {
    sim.model
        .objects
        .iter()
        .filter_map(|o| o.distance_within(p, 0.1))
        .fold(f64::INFINITY, f64::min)
}

/// Drops a 0.8 m cloth on `object` and returns the simulation after
/// `seconds` of simulated time, at the model's stable leapfrog step.
fn drop_on(object: TriMesh, fabric: Fabric, seconds: f64) -> Simulation {
    let top = object.bounds().max.y;
    let model = ModelBuilder::new(fabric)
        .piece(square(0.8, 0.025, DVec3::new(0.0, top + 0.05, 0.0)))
        .object("object", object)
        .build()
        .unwrap();
    let dt = model.stable_step_estimate();
    let mut sim = Simulation::new(model, dt);
    sim.run((seconds / dt).ceil() as u64, |_| {});
    assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
    sim
}

fn assert_rests_at_thickness(sim: &Simulation) {
    let th = sim.model.fabric.thickness;
    assert_eq!(sim.penetrations(), 0, "no particle may be inside the solid");
    let touching: Vec<f64> = sim
        .state
        .positions
        .iter()
        .enumerate()
        .filter(|(i, _)| sim.state.contacts[*i].is_some())
        .map(|(_, &p)| nearest_distance(sim, p))
        .collect();
    assert!(
        touching.len() > 50,
        "the cloth should rest on the object, {} contacts",
        touching.len()
    );
    for d in &touching {
        assert!(
            (d - th).abs() < 0.05 * th,
            "a resting particle is {d} m from the surface, expected the thickness {th} m"
        );
    }
    let closest = sim
        .state
        .positions
        .iter()
        .map(|&p| nearest_distance(sim, p))
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest >= 0.99 * th,
        "closest particle {closest} m, thickness {th} m"
    );
}

#[test]
fn cloth_dropped_on_a_sphere_rests_on_it_at_the_thickness() {
    let fabric = Fabric {
        thickness: 0.005,
        ..Fabric::default()
    };
    let sim = drop_on(shapes::uv_sphere(0.25, 48, 33), fabric, 1.5);
    assert_rests_at_thickness(&sim);
    // The cloth hangs around the sphere: below its equator.
    let lowest = sim
        .state
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest < -0.05,
        "the cloth should drape below the equator, lowest y {lowest}"
    );
}

#[test]
fn cloth_dropped_on_a_box_rests_on_its_top_and_folds_over_the_sharp_edges() {
    let fabric = Fabric {
        thickness: 0.004,
        ..Fabric::default()
    };
    let sim = drop_on(
        shapes::box_mesh(DVec3::new(0.4, 0.3, 0.4), DVec3::ZERO),
        fabric,
        1.5,
    );
    assert_rests_at_thickness(&sim);
    let on_top = sim
        .state
        .positions
        .iter()
        .filter(|p| p.x.abs() < 0.18 && p.z.abs() < 0.18)
        .all(|p| (p.y - 0.154).abs() < 0.002);
    assert!(on_top, "particles over the top face rest 4 mm above it");
}

/// A small patch resting on a plane tilted by `degrees` about z; returns how
/// far it moved down the slope [m] in `seconds`, and the theory's distance
/// for a block with the same friction.
fn slide(degrees: f64, friction: Friction, seconds: f64) -> (f64, f64) {
    let tilt = DQuat::from_rotation_z(degrees.to_radians());
    let mut plane = shapes::plane(4.0, 4.0, DVec3::ZERO, DVec3::Y);
    plane.transform(1.0, tilt, DVec3::ZERO);
    let fabric = Fabric {
        thickness: 0.003,
        friction,
        damping: 0.0,
        drag: 0.0,
        ..Fabric::default()
    };
    let mut piece = Piece::new("patch", Contour::rectangle(0.1, 0.1), 0.02);
    // Lying on the slope at the thickness, at rest.
    piece.placement = Placement {
        position: tilt * DVec3::new(-0.05, 0.003, 0.05),
        rotation: tilt * DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2),
    };
    let model = ModelBuilder::new(fabric)
        .piece(piece)
        .object("slope", plane)
        .build()
        .unwrap();
    let dt = 1.0 / 1000.0;
    let mut sim = Simulation::new(model, dt);
    let start = sim.state.positions.clone();
    sim.run((seconds / dt) as u64, |_| {});
    let down = tilt * DVec3::NEG_X; // down the slope
    let moved = sim
        .state
        .positions
        .iter()
        .zip(&start)
        .map(|(p, q)| (*p - *q).dot(down))
        .sum::<f64>()
        / start.len() as f64;
    let (s, c) = degrees.to_radians().sin_cos();
    let g = 9.80665;
    let a = match friction {
        Friction::Coulomb {
            kinetic_coefficient,
            static_coefficient,
        } => {
            if s <= static_coefficient * c {
                0.0
            } else {
                g * (s - kinetic_coefficient * c)
            }
        }
        Friction::Paper { fraction } => g * s * (1.0 - fraction),
    };
    (moved, 0.5 * a * seconds * seconds)
}

#[test]
fn coulomb_static_friction_holds_below_the_friction_angle() {
    // tan 20° = 0.36 < μ = 0.5: it stays.
    let (moved, _) = slide(20.0, Friction::coulomb(0.5), 0.5);
    assert!(
        moved.abs() < 1e-4,
        "moved {moved} m on a 20° slope with μ = 0.5"
    );
}

#[test]
fn coulomb_friction_slides_above_the_friction_angle_at_the_kinetic_rate() {
    // tan 35° = 0.70 > μ = 0.5: it slides with a = g (sin θ − μ cos θ).
    let (moved, expected) = slide(35.0, Friction::coulomb(0.5), 0.5);
    assert!(expected > 0.1);
    assert!(
        (moved - expected).abs() < 0.05 * expected,
        "moved {moved} m, expected {expected} m"
    );
}

#[test]
fn frictionless_contact_slides_at_g_sin_theta() {
    let (moved, expected) = slide(20.0, Friction::coulomb(0.0), 0.5);
    assert!(
        (moved - expected).abs() < 0.05 * expected,
        "moved {moved} m, expected {expected} m"
    );
}

#[test]
fn paper_friction_removes_its_fraction_of_the_sliding_force() {
    let (moved, expected) = slide(20.0, Friction::Paper { fraction: 0.4 }, 0.5);
    assert!(
        (moved - expected).abs() < 0.05 * expected,
        "moved {moved} m, expected {expected} m"
    );
}

/// Shoots a small patch at `speed` [m/s] straight down at `target` on `object`.
fn shoot(object: TriMesh, target: DVec3, speed: f64) -> Simulation {
    let fabric = Fabric {
        thickness: 0.002,
        ..Fabric::default()
    };
    let mut piece = Piece::new("bullet", Contour::rectangle(0.02, 0.02), 0.01);
    piece.placement = Placement::horizontal(target + DVec3::new(-0.01, 0.05, 0.01));
    let model = ModelBuilder::new(fabric)
        .piece(piece)
        .object("target", object)
        .build()
        .unwrap();
    let mut sim = Simulation::new(model, 1.0 / 600.0);
    sim.state.velocities.fill(DVec3::new(0.0, -speed, 0.0));
    sim.run(60, |_| {});
    sim
}

#[test]
fn fast_particle_does_not_tunnel_through_a_thin_open_plane() {
    // 60 m/s moves 10 cm a step: 50 thicknesses. Aimed at the shared
    // diagonal of the plane's two triangles.
    let plane = shapes::plane(1.0, 1.0, DVec3::ZERO, DVec3::Y);
    let sim = shoot(plane, DVec3::ZERO, 60.0);
    for p in &sim.state.positions {
        assert!(p.y > 0.0, "particle at y = {} went through the plane", p.y);
    }
}

#[test]
fn fast_particle_does_not_tunnel_at_a_sharp_box_corner() {
    let cube = shapes::box_mesh(DVec3::splat(0.2), DVec3::ZERO);
    let sim = shoot(cube, DVec3::new(0.1, 0.1, 0.1), 60.0);
    assert_eq!(sim.penetrations(), 0);
    for p in &sim.state.positions {
        let inside = p.abs().max_element() < 0.1;
        assert!(!inside, "particle {p} is inside the cube");
    }
}

#[test]
fn energy_does_not_grow_without_input() {
    // No damping, no drag, no friction: the total energy of a cloth falling
    // onto a sphere may only be lost (in collisions), never gained.
    let fabric = Fabric {
        damping: 0.0,
        drag: 0.0,
        stretch_damping: 0.0,
        friction: Friction::coulomb(0.0),
        ..Fabric::default()
    };
    let sphere = shapes::uv_sphere(0.25, 48, 33);
    let model = ModelBuilder::new(fabric)
        .piece(square(0.6, 0.03, DVec3::new(0.0, 0.3, 0.0)))
        .object("sphere", sphere)
        .build()
        .unwrap();
    let mut sim = Simulation::new(model, 1.0 / 600.0);
    let e0 = sim.total_energy();
    let scale = sim.model.total_mass() * 9.81 * 0.3; // energy of the whole fall
    let mut highest = e0;
    for _ in 0..30 {
        sim.run(20, |_| {});
        highest = highest.max(sim.total_energy());
    }
    assert!(sim.blow_up.is_none());
    assert!(
        highest - e0 < 0.01 * scale,
        "energy rose from {e0} J to {highest} J (fall energy {scale} J)"
    );
}

#[test]
fn cloth_over_two_objects_touches_both_and_enters_neither() {
    let fabric = Fabric {
        thickness: 0.004,
        ..Fabric::default()
    };
    let left = shapes::box_mesh(DVec3::new(0.2, 0.3, 0.4), DVec3::new(-0.2, 0.0, 0.0));
    let right = shapes::uv_sphere(0.15, 32, 21);
    let mut right = right;
    right.transform(1.0, DQuat::IDENTITY, DVec3::new(0.2, 0.0, 0.0));
    let model = ModelBuilder::new(fabric)
        .piece(square(0.8, 0.025, DVec3::new(0.0, 0.2, 0.0)))
        .object("box", left)
        .object("ball", right)
        .build()
        .unwrap();
    let dt = model.stable_step_estimate();
    let mut sim = Simulation::new(model, dt);
    sim.run((1.0 / dt) as u64, |_| {});
    assert!(sim.blow_up.is_none());
    assert_eq!(sim.penetrations(), 0);
    for object in 0..2u32 {
        let touching = sim
            .state
            .contacts
            .iter()
            .flatten()
            .filter(|c| c.object == object)
            .count();
        assert!(touching > 20, "object {object} has {touching} contacts");
    }
}

/// Symptom: particles resting near the UV sphere's pole sat 4.4 mm from the
/// surface with a 5 mm thickness. Expectation: every particle stays at least
/// the thickness away, every step. Cause: after a push out of one face's
/// layer, the re-test found that same face first (ties broken by face
/// index) and stopped, though the particle was still inside a neighbour's
/// layer; hits at the same t now go deepest first.
#[test]
fn regression_particle_pushed_out_of_one_face_stays_in_a_neighbours_layer() {
    let fabric = Fabric {
        thickness: 0.005,
        ..Fabric::default()
    };
    let sphere = shapes::uv_sphere(0.25, 48, 33);
    let model = ModelBuilder::new(fabric)
        .piece(square(0.8, 0.025, DVec3::new(0.0, 0.3, 0.0)))
        .object("sphere", sphere)
        .build()
        .unwrap();
    let dt = model.stable_step_estimate();
    let mut sim = Simulation::new(model, dt);
    for _ in 0..(0.4 / dt) as u64 {
        sim.step();
        for (i, &p) in sim.state.positions.iter().enumerate() {
            let d = nearest_distance(&sim, p);
            assert!(
                d >= 0.999 * 0.005,
                "step {}: particle {i} is {d} m from the sphere",
                sim.state.step
            );
        }
    }
}

/// Symptom: at the end of a GarmentCodeData sample's sewing run (without
/// self-collision) two particles of a closed back seam lay 1–3 mm inside
/// mean_all, and with them through it. Cause: the detection skips a
/// particle whose cached clearance exceeds its travel, and the cache was
/// kept when the particle was put elsewhere than where the cache had seen
/// it: an implicit step split in halves starts again from the step's start,
/// and Python's `set_positions` moves particles. Expectation: a cloth put a
/// few millimetres above the sphere after a step far from it, falling
/// through the surface within its next step, is stopped on it.
#[test]
fn regression_particle_moved_after_a_step_far_from_the_sphere_does_not_pass_into_it() {
    let sphere = shapes::uv_sphere(0.25, 48, 33);
    let model = ModelBuilder::new(Fabric::default())
        .piece(square(0.1, 0.025, DVec3::new(0.0, 1.0, 0.0)))
        .object("sphere", sphere)
        .build()
        .unwrap();
    let mut sim = Simulation::new(model, 0.01);
    sim.step();
    // Far above the sphere: the clearance cached is about 0.75 m.
    for x in sim.state.positions.iter_mut() {
        x.y = 0.255;
    }
    sim.state.positions_prev.clone_from(&sim.state.positions);
    sim.state.velocities.fill(DVec3::new(0.0, -2.0, 0.0)); // 2 cm a step
    sim.step();
    assert_eq!(sim.penetrations(), 0, "the cloth fell into the sphere");
    let thickness = sim.model.fabric.thickness;
    for (i, &p) in sim.state.positions.iter().enumerate() {
        let d = nearest_distance(&sim, p);
        assert!(
            d >= 0.999 * thickness,
            "particle {i} is {d} m from the sphere"
        );
    }
}

/// A 0.4 m edge sewn to a 0.2 m one (a gather 2:1, as the sleeve caps of
/// GarmentCodeData samples are) closes, the longer edge eased in. With
/// gathering off and the open pull unbounded it closes too (bounded at
/// 1 000 m/s² it stayed 41 mm open), by compressing the long edge by half,
/// and less tightly.
#[test]
fn a_two_to_one_gathered_seam_closes() {
    use muslin_core::assembly::{assemble_with, SeamChain};
    use muslin_core::implicit::ImplicitSettings;
    use muslin_core::pattern::{EdgeRef, Panel, Pattern};
    use muslin_core::solver::Integrator;
    let gap = |gather: bool| {
        let pattern = Pattern {
            panels: vec![
                Panel::rectangle("skirt", 0.4, 0.2),
                Panel::rectangle("band", 0.2, 0.05),
            ],
            ..Pattern::default()
        };
        // The skirt's top (edge 2) to the band's bottom (edge 0).
        let chain = SeamChain {
            name: "waist".into(),
            a: vec![EdgeRef { panel: 0, edge: 2 }],
            b: vec![EdgeRef { panel: 1, edge: 0 }],
            right_wrong: false,
        };
        let mut a = assemble_with(&pattern, &[chain], 0.02).unwrap();
        // Side by side in a vertical plane, the band 3 cm over the skirt.
        a.pieces[0].placement.position = DVec3::new(-0.2, 1.0, 0.0);
        a.pieces[1].placement.position = DVec3::new(-0.1, 1.23, 0.0);
        let mut builder = ModelBuilder::new(Fabric::default());
        builder.pieces = a.pieces;
        builder.seams = a.seams;
        builder.sewing.gather = gather;
        let mut sim = Simulation::new(builder.build().unwrap(), 1.0 / 60.0);
        sim.integrator = Integrator::Implicit(ImplicitSettings::default());
        sim.run(120, |_| {});
        assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
        sim.report().seams[0].gap_m
    };
    let (on, off) = (gap(true), gap(false));
    println!(
        "gap after 2 s: {:.1} mm gathered, {:.1} mm not",
        1e3 * on,
        1e3 * off
    );
    assert!(on <= 0.003, "the gathered seam is {:.1} mm open", 1e3 * on);
    assert!(
        on < off,
        "the gathered seam ({:.1} mm) is not tighter than the compressed one ({:.1} mm)",
        1e3 * on,
        1e3 * off
    );
}

/// A cloth dropped beside a sphere falls past it and is counted as fallen
/// (report.json `fallen_particles`: every particle below the sphere's
/// lowest point); one dropped onto it drapes there and none is.
#[test]
fn cloth_that_misses_the_object_is_reported_fallen() {
    let run = |x: f64| {
        let mut p = Piece::new("cloth", Contour::rectangle(0.3, 0.3), 0.03);
        // Horizontal, 10 cm over the sphere's top, centred at (x, 0).
        p.placement = Placement {
            position: DVec3::new(x - 0.15, 0.3, 0.15),
            rotation: DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2),
        };
        let model = ModelBuilder::new(Fabric::default())
            .piece(p)
            .object("sphere", shapes::sphere_with_faces(0.2, 2000))
            .build()
            .unwrap();
        let dt = model.stable_step_estimate();
        let mut sim = Simulation::new(model, dt);
        // 0.6 s: a free fall of 1.8 m.
        sim.run((0.6 / dt) as u64, |_| {});
        let r = sim.report();
        (r.fallen_particles, r.particles)
    };
    assert_eq!(run(0.0).0, 0, "a cloth on the sphere counted as fallen");
    let (fallen, all) = run(0.5);
    assert_eq!(
        fallen, all,
        "a cloth that missed the sphere: {fallen} of {all} fallen"
    );
}

/// A cloth placed through a sphere (as a pattern's own placement can cut
/// into the body) starts outside it: the builder moves the particles inside
/// out to the thickness, and none is inside after the drape.
#[test]
fn a_cloth_placed_through_the_object_starts_and_ends_outside_it() {
    let sphere = shapes::sphere_with_faces(0.2, 2000);
    // A vertical square cutting 3 cm into the sphere's front.
    let mut p = Piece::new("cloth", Contour::rectangle(0.6, 0.6), 0.02);
    p.placement = Placement {
        position: DVec3::new(-0.3, -0.3, 0.17),
        rotation: DQuat::IDENTITY,
    };
    let model = ModelBuilder::new(Fabric::default())
        .piece(p)
        .object("sphere", sphere)
        .build()
        .unwrap();
    assert!(model.pushed_out > 20, "moved {}", model.pushed_out);
    let inside = |x: &[DVec3]| x.iter().filter(|&&q| model.inside_an_object(q)).count();
    assert_eq!(inside(&model.initial_positions), 0);
    let dt = model.stable_step_estimate();
    let mut sim = Simulation::new(model.clone(), dt);
    sim.run((0.5 / dt) as u64, |_| {});
    assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
    assert_eq!(sim.penetrations(), 0);
}

/// A waistband whose top edge is labelled `lower_interface` (GarmentCode's
/// waist) stays where it was placed while a heavier skirt panel 4 cm below
/// it is sewn on: the skirt comes up to the band. Unheld, the light band is
/// pulled most of the way down to the skirt.
#[test]
fn a_held_waist_stays_where_it_was_placed_while_the_skirt_is_sewn_to_it() {
    use muslin_core::assembly::assemble;
    use muslin_core::implicit::ImplicitSettings;
    use muslin_core::pattern::{EdgeRef, Panel, Pattern, Stitch};
    use muslin_core::solver::Integrator;
    let run = |hold: bool| {
        let mut band = Panel::rectangle("band", 0.3, 0.04);
        band.edges[2].label = Some("lower_interface".into());
        let pattern = Pattern {
            panels: vec![Panel::rectangle("skirt", 0.3, 0.3), band],
            // The skirt's top (edge 2) to the band's bottom (edge 0).
            stitches: vec![Stitch {
                name: "waist".into(),
                a: EdgeRef { panel: 0, edge: 2 },
                b: EdgeRef { panel: 1, edge: 0 },
                right_wrong: false,
            }],
            ..Pattern::default()
        };
        let mut a = assemble(&pattern, 0.02).unwrap();
        assert_eq!(a.held.len(), 16, "the band's top edge, end points included");
        a.pieces[0].placement.position = DVec3::new(-0.15, 0.7, 0.0);
        a.pieces[1].placement.position = DVec3::new(-0.15, 1.04, 0.0);
        let mut builder = ModelBuilder::new(Fabric::default());
        builder.pieces = a.pieces;
        builder.seams = a.seams;
        builder.held = a.held;
        builder.sewing.hold = hold;
        let model = builder.build().unwrap();
        let top: Vec<usize> = (0..model.particle_count())
            .filter(|&i| model.initial_positions[i].y > 1.079)
            .collect();
        let mut sim = Simulation::new(model, 1.0 / 60.0);
        sim.integrator = Integrator::Implicit(ImplicitSettings::default());
        // Weightless sewing until the seam joins (well within 1 s; gravity
        // comes on then).
        for _ in 0..60 {
            sim.step();
            if sim.state.seams_closed_at[0].is_some() {
                break;
            }
        }
        assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
        assert!(
            sim.state.seams_closed_at[0].is_some(),
            "{:?}",
            sim.report().seams[0]
        );
        top.iter()
            .map(|&i| 1.08 - sim.state.positions[i].y)
            .fold(0.0, f64::max)
    };
    let (held, free) = (run(true), run(false));
    println!(
        "band top moved down {:.1} mm held, {:.1} mm not",
        1e3 * held,
        1e3 * free
    );
    assert!(held < 0.005, "the held band moved {:.1} mm", 1e3 * held);
    assert!(free > 0.02, "the free band moved only {:.1} mm", 1e3 * free);
}

/// A skirt's front and back, their waists (top edges) labelled
/// `lower_interface`, hung 20 cm apart and sewn at both sides: the held
/// waist keeps its height while its corners come together, so both side
/// seams close. Held in all three directions, the waist corners stayed
/// 20 cm apart until the sewing stage ended (regression: GarmentCode's
/// dress_pencil, whose bodice, sewn to such a waist, sank off the
/// shoulders meanwhile).
#[test]
fn a_held_waist_keeps_its_height_but_wraps_as_its_side_seams_close() {
    use muslin_core::assembly::assemble;
    use muslin_core::implicit::ImplicitSettings;
    use muslin_core::pattern::{EdgeRef, Panel, Pattern, Stitch};
    use muslin_core::solver::Integrator;
    let panel = |name: &str| {
        let mut p = Panel::rectangle(name, 0.3, 0.2);
        p.edges[2].label = Some("lower_interface".into());
        p
    };
    // Front edge 1 (its right side, bottom to top) to the back's edge 3
    // (top to bottom): end meets start, top to top; the same at the left.
    let side = |name: &str, a: usize, b: usize| Stitch {
        name: name.into(),
        a: EdgeRef { panel: 0, edge: a },
        b: EdgeRef { panel: 1, edge: b },
        right_wrong: false,
    };
    let pattern = Pattern {
        panels: vec![panel("front"), panel("back")],
        stitches: vec![side("right", 1, 3), side("left", 3, 1)],
        ..Pattern::default()
    };
    let mut a = assemble(&pattern, 0.02).unwrap();
    // The front facing +z at z = 10 cm, the back turned to face −z at
    // z = −10 cm; waists at y = 1.0 m.
    a.pieces[0].placement.position = DVec3::new(-0.15, 0.8, 0.1);
    a.pieces[1].placement = Placement {
        position: DVec3::new(0.15, 0.8, -0.1),
        rotation: DQuat::from_rotation_y(std::f64::consts::PI),
    };
    let mut builder = ModelBuilder::new(Fabric::default());
    builder.pieces = a.pieces;
    builder.seams = a.seams;
    builder.held = a.held;
    let model = builder.build().unwrap();
    let waist: Vec<usize> = (0..model.particle_count())
        .filter(|&i| model.initial_positions[i].y > 0.999)
        .collect();
    let mut sim = Simulation::new(model, 1.0 / 60.0);
    sim.integrator = Integrator::Implicit(ImplicitSettings::default());
    // Weightless sewing until both seams join (at 0.25 m/s the 20 cm gaps
    // close within 1 s; gravity comes on then, and nothing holds the skirt
    // up).
    for _ in 0..90 {
        sim.step();
        if sim.state.seams_closed_at.iter().all(Option::is_some) {
            break;
        }
    }
    assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
    for seam in sim.report().seams {
        assert!(seam.gap_m < 0.01, "{seam:?}");
    }
    let drop = waist
        .iter()
        .map(|&i| (1.0 - sim.state.positions[i].y).abs())
        .fold(0.0, f64::max);
    assert!(
        drop < 0.005,
        "the waist moved {:.1} mm in height",
        1e3 * drop
    );
}

/// Two 20 cm square panels, the left one's right side (edge 1) sewn to
/// the right one's left side (edge 3).
fn side_by_side() -> muslin_core::pattern::Pattern {
    use muslin_core::pattern::{EdgeRef, Panel, Pattern, Stitch};
    Pattern {
        panels: vec![
            Panel::rectangle("left", 0.2, 0.2),
            Panel::rectangle("right", 0.2, 0.2),
        ],
        stitches: vec![Stitch {
            name: "side".into(),
            a: EdgeRef { panel: 0, edge: 1 },
            b: EdgeRef { panel: 1, edge: 3 },
            right_wrong: false,
        }],
        ..Pattern::default()
    }
}

/// Regression: an open seam's bounded pull entered the implicit solve with
/// no stiffness along its gap (the constant-magnitude pull's own Jacobian),
/// so it acted explicitly and one 1/60 s step threw the sewn edges past each
/// other (GarmentCodeData edges at 11 m/s). As the spring that gives the
/// pull at the current gap it closes at most the gap in a step.
#[test]
fn an_open_seam_does_not_throw_its_edges_past_each_other_in_a_step() {
    use muslin_core::assembly::assemble;
    use muslin_core::implicit::ImplicitSettings;
    use muslin_core::solver::Integrator;
    // 1.5 cm apart in one plane.
    let mut a = assemble(&side_by_side(), 0.02).unwrap();
    a.pieces[0].placement.position = DVec3::new(-0.215, 1.0, 0.0);
    a.pieces[1].placement.position = DVec3::new(0.0, 1.0, 0.0);
    let mut builder = ModelBuilder::new(Fabric::default());
    builder.pieces = a.pieces;
    builder.seams = a.seams;
    let model = builder.build().unwrap();
    let pairs = model.seams.pairs.clone();
    let mut sim = Simulation::new(model, 1.0 / 60.0);
    sim.integrator = Integrator::Implicit(ImplicitSettings::default());
    let before: Vec<DVec3> = pairs
        .iter()
        .map(|&[i, j]| sim.state.positions[i as usize] - sim.state.positions[j as usize])
        .collect();
    sim.step();
    assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
    for (&[i, j], d0) in pairs.iter().zip(&before) {
        let d = sim.state.positions[i as usize] - sim.state.positions[j as usize];
        assert!(
            d.dot(*d0) > 0.0,
            "pair {i}/{j} crossed: {:.1} mm apart before, {:?} after",
            1e3 * d0.length(),
            d
        );
    }
}

/// Regression: an open seam pulled its edges together within one 1/60 s
/// step however far apart they were placed (the GarmentCode shirt at 2 cm:
/// every seam closed in the first step, the pieces crossing each other in
/// 1 117 triangle pairs, and the cloth collision then held most particles
/// every step). Two panels 30 cm apart close at the closing speed,
/// 0.25 m/s: 25 cm apart after 0.2 s, joined by 1.5 s. With no closing
/// speed the same seam is shut after the first step.
#[test]
fn an_open_seam_closes_at_the_closing_speed_not_in_one_step() {
    use muslin_core::assembly::assemble;
    use muslin_core::implicit::ImplicitSettings;
    use muslin_core::solver::Integrator;
    let sim = |speed: f64| {
        let mut a = assemble(&side_by_side(), 0.02).unwrap();
        a.pieces[0].placement.position = DVec3::new(-0.5, 1.0, 0.0);
        a.pieces[1].placement.position = DVec3::new(0.0, 1.0, 0.0);
        let mut builder = ModelBuilder::new(Fabric::default());
        builder.pieces = a.pieces;
        builder.seams = a.seams;
        builder.sewing.closing_speed = speed;
        let mut sim = Simulation::new(builder.build().unwrap(), 1.0 / 60.0);
        sim.integrator = Integrator::Implicit(ImplicitSettings::default());
        sim
    };
    let gap = |sim: &Simulation| sim.model.seams.gap(0, &sim.state.positions);
    let mut slow = sim(0.25);
    assert!((gap(&slow) - 0.3).abs() < 1e-9);
    slow.run(12, |_| {});
    let at = gap(&slow);
    assert!(
        (0.24..0.27).contains(&at),
        "{:.1} mm apart after 0.2 s",
        1e3 * at
    );
    slow.run(78, |_| {});
    assert!(slow.blow_up.is_none(), "{:?}", slow.blow_up);
    assert!(
        slow.state.seams_closed_at[0].is_some(),
        "{:.1} mm apart after 1.5 s",
        1e3 * gap(&slow)
    );
    let mut snap = sim(0.0);
    snap.step();
    assert!(gap(&snap) < 0.05, "{:.1} mm", 1e3 * gap(&snap));
}

/// Two 20 × 10 cm panels hung upright in front of and behind a block
/// 0.3 m wide, `depth` [m] deep, its top at 1.0 m, at z = ±`z` [m], with
/// their top edges, sewn together, at `top` [m]: weightless sewing, then
/// 1 s under gravity (the block holds it). The seam must close over the
/// block, every particle of it above the top, nothing inside.
fn assert_sewn_over_a_block(depth: f64, z: f64, top: f64) {
    use muslin_core::assembly::assemble;
    use muslin_core::implicit::ImplicitSettings;
    use muslin_core::pattern::{EdgeRef, Panel, Pattern, Stitch};
    use muslin_core::solver::Integrator;
    let pattern = Pattern {
        panels: vec![
            Panel::rectangle("front", 0.2, 0.1),
            Panel::rectangle("back", 0.2, 0.1),
        ],
        // The two top edges (edge 2).
        stitches: vec![Stitch {
            name: "shoulder".into(),
            a: EdgeRef { panel: 0, edge: 2 },
            b: EdgeRef { panel: 1, edge: 2 },
            right_wrong: false,
        }],
        ..Pattern::default()
    };
    let mut a = assemble(&pattern, 0.02).unwrap();
    // The front facing +z, the back turned to face −z.
    a.pieces[0].placement.position = DVec3::new(-0.1, top - 0.1, z);
    a.pieces[1].placement = Placement {
        position: DVec3::new(0.1, top - 0.1, -z),
        rotation: DQuat::from_rotation_y(std::f64::consts::PI),
    };
    let mut builder = ModelBuilder::new(Fabric::default());
    builder.pieces = a.pieces;
    builder.seams = a.seams;
    let block = shapes::box_mesh(DVec3::new(0.3, 0.4, depth), DVec3::new(0.0, 0.8, 0.0));
    let model = builder.object("block", block).build().unwrap();
    let pairs = model.seams.pairs.clone();
    let mut sim = Simulation::new(model, 1.0 / 60.0);
    sim.integrator = Integrator::Implicit(ImplicitSettings::default());
    for _ in 0..90 {
        sim.step();
    }
    assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
    let seam = &sim.report().seams[0];
    assert!(seam.closed, "the seam over the block: {seam:?}");
    for &[i, j] in &pairs {
        for k in [i, j] {
            let y = sim.state.positions[k as usize].y;
            assert!(
                y > 1.0,
                "particle {k} of the seam at y = {y:.3} m, not over the block"
            );
        }
    }
    assert_eq!(sim.penetrations(), 0);
}

/// A seam whose two edges hang on either side of a block, 2 cm below its
/// top, is sewn over the top (as a shoulder seam over the shoulder): the
/// straight pull between the edges runs through the block and held them
/// against its sides, 12 cm apart (regression: GarmentCodeData shoulder
/// straps dragged through the shoulder to under the arm). Routed round the
/// block, the seam closes above it.
#[test]
fn a_seam_whose_straight_line_runs_through_the_body_is_sewn_over_it() {
    assert_sewn_over_a_block(0.12, 0.08, 0.98);
}

/// A seam over a thin block, its edges hung in front of and behind it 6 cm
/// below its top: the block's surface nearest the straight line's
/// midpoint is its front face, 3 cm away, which lies along the seam, not
/// across it. Routed there, the back edge was dragged under the block
/// (regression: GarmentCode's dress_pencil, whose shoulder straps slid off
/// the shoulders under the arms). Routed across the line, the shortest way
/// round, the seam closes over the top.
#[test]
fn a_seam_over_a_thin_body_is_routed_across_its_line_not_to_the_nearest_face() {
    assert_sewn_over_a_block(0.06, 0.06, 0.94);
}

/// Crossings of the ray from `p` along `dir` with every triangle of `mesh`
/// (no grid): the reference for the inside test.
fn brute_force_inside(mesh: &TriMesh, p: DVec3, dir: DVec3) -> bool {
    let mut crossings = 0;
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.triangle(t);
        let (e1, e2) = (b - a, c - a);
        let q = dir.cross(e2);
        let det = e1.dot(q);
        if det.abs() < 1e-18 {
            continue;
        }
        let s = p - a;
        let u = s.dot(q) / det;
        let r = s.cross(e1);
        let v = dir.dot(r) / det;
        if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && e2.dot(r) / det > 0.0 {
            crossings += 1;
        }
    }
    crossings % 2 == 1
}

/// The inside test casts its ray along whichever axis crosses the fewest
/// grid cells: on the (non-convex) dress form it agrees with a ray tested
/// against every face, at points spread through the whole box.
#[test]
fn the_inside_test_agrees_with_every_face_whatever_ray_it_casts() {
    use muslin_core::collision::CollisionObject;
    use muslin_core::GridSpec;
    let m = shapes::DressFormMeasurements::standard(shapes::StandardSize::Eu38);
    let mesh = shapes::dress_form(&m, 8000);
    let object = CollisionObject::new("form", &mesh, GridSpec::Auto, 0.002, 0.01);
    let b = mesh.bounds();
    // An irrational-looking direction never grazes an edge of the form.
    let dir = DVec3::new(0.8, 0.3, 0.52).normalize();
    let (mut inside, mut n) = (0, 0);
    for i in 0..13 {
        for j in 0..29 {
            for k in 0..11 {
                let f = DVec3::new(i as f64 + 0.37, j as f64 + 0.61, k as f64 + 0.19)
                    / DVec3::new(13.0, 29.0, 11.0);
                let p = b.min + f * b.size();
                let expected = brute_force_inside(&mesh, p, dir);
                assert_eq!(object.contains(p), expected, "at {p}");
                inside += expected as u32;
                n += 1;
            }
        }
    }
    assert!(inside > n / 5 && inside < n, "{inside} of {n} inside");
}

/// The ray walk through the grid's cells (seam routing's way out of the
/// body) finds the same nearest face as a ray tested against every face of
/// the dress form, from points through its whole box, in directions of
/// every sign and along the axes, and finds none beyond its reach.
#[test]
fn the_ray_walk_finds_the_nearest_face_as_every_face_does() {
    use muslin_core::GridSpec;
    let m = shapes::DressFormMeasurements::standard(shapes::StandardSize::Eu38);
    // Fine faces in the automatic grid, and coarse faces in a fine grid
    // (each face in many cells, hit far beyond the first that lists it).
    for (faces, grid) in [(8000, GridSpec::Auto), (600, GridSpec::Fixed([24, 48, 24]))] {
        check_ray_walk(&shapes::dress_form(&m, faces), grid);
    }
}

fn check_ray_walk(mesh: &TriMesh, grid: muslin_core::GridSpec) {
    use muslin_core::collision::CollisionObject;
    let object = CollisionObject::new("form", mesh, grid, 0.002, 0.01);
    let nearest = |p: DVec3, dir: DVec3| {
        (0..mesh.triangles.len())
            .filter_map(|t| {
                let [a, b, c] = mesh.triangle(t);
                let (e1, e2) = (b - a, c - a);
                let q = dir.cross(e2);
                let det = e1.dot(q);
                if det.abs() < 1e-18 {
                    return None;
                }
                let s = p - a;
                let (u, r) = (s.dot(q) / det, s.cross(e1));
                let v = dir.dot(r) / det;
                let t = e2.dot(r) / det;
                (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0).then_some(t)
            })
            .fold(None, |best: Option<f64>, t| {
                Some(best.map_or(t, |b| b.min(t)))
            })
    };
    let b = mesh.bounds();
    let dirs = [
        DVec3::new(0.8, 0.3, 0.52),
        DVec3::new(-0.2, 0.9, -0.4),
        DVec3::new(0.1, -0.7, 0.7),
        DVec3::new(-0.6, -0.5, -0.62),
        DVec3::X,
        DVec3::NEG_Y,
        DVec3::Z,
    ]
    .map(DVec3::normalize);
    let (mut hits, mut n) = (0, 0);
    for i in 0..7 {
        for j in 0..13 {
            for k in 0..5 {
                let f = DVec3::new(i as f64 + 0.37, j as f64 + 0.61, k as f64 + 0.19)
                    / DVec3::new(7.0, 13.0, 5.0);
                let p = b.min + f * b.size();
                for dir in dirs {
                    let expected = nearest(p, dir);
                    let found = object.ray_distance(p, dir, 10.0);
                    match (expected, found) {
                        (Some(e), Some(f)) => assert!((e - f).abs() < 1e-9, "{p} {dir}: {e} {f}"),
                        (None, None) => {}
                        _ => panic!("{p} along {dir}: {expected:?} against {found:?}"),
                    }
                    if let Some(e) = expected {
                        hits += 1;
                        assert_eq!(object.ray_distance(p, dir, 0.999 * e), None);
                    }
                    n += 1;
                }
            }
        }
    }
    assert!(hits > n / 4 && hits < n, "{hits} of {n} rays hit");
}
