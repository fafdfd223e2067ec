//! Cloth against cloth: folds, stacks and piles end with no intersecting
//! triangles (exact test), stacks keep their order and rest without jitter.
//! Each scene is also run with self-collision off, to show the check bites.

use muslin_core::implicit::ImplicitSettings;
use muslin_core::shapes;
use muslin_core::solver::Integrator;
use muslin_core::{
    Contour, DQuat, DVec3, Fabric, ModelBuilder, Piece, Placement, SelfCollision, Simulation,
    TriMesh,
};

/// A cotton-like woven: 150 g/m², 200 N/m, 1 mm thick.
fn cotton() -> Fabric {
    Fabric {
        density: 0.15,
        thickness: 0.001,
        stretch_warp: 200.0,
        stretch_weft: 200.0,
        shear: 20.0,
        bending: 1e-5,
        ..Fabric::default()
    }
}

fn flat(name: &str, w: f64, h: f64, spacing: f64, corner: DVec3) -> Piece {
    let mut p = Piece::new(name, Contour::rectangle(w, h), spacing);
    p.placement = Placement::horizontal(corner);
    p
}

fn simulate(
    pieces: Vec<Piece>,
    object: TriMesh,
    self_collision: bool,
    dt: f64,
    seconds: f64,
) -> Simulation {
    let mut builder = ModelBuilder::new(cotton()).object("object", object);
    builder.pieces = pieces;
    builder.self_collision = self_collision.then(SelfCollision::default);
    let mut sim = Simulation::new(builder.build().unwrap(), dt);
    sim.integrator = Integrator::Implicit(ImplicitSettings::default());
    sim.run((seconds / dt).round() as u64, |_| {});
    assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
    sim
}

#[test]
fn square_falling_on_a_sphere_folds_without_intersecting_itself() {
    let scene = |on| {
        simulate(
            vec![flat("square", 1.0, 1.0, 0.025, DVec3::new(-0.5, 0.32, 0.5))],
            shapes::sphere_with_faces(0.25, 2000),
            on,
            1.0 / 200.0,
            1.5,
        )
    };
    let off = scene(false);
    assert!(
        off.self_intersections() > 0,
        "without self-collision the folds pass through each other (else the scene tests nothing)"
    );
    let on = scene(true);
    let r = on.report();
    assert_eq!(r.self_intersections, 0, "folds intersect");
    assert_eq!(r.penetrations, 0);
    let sc = r.self_collision.expect("on");
    assert!(sc.contacts_max_step > 100, "folds touch: {sc:?}");
}

/// Two 0.5 m squares 2 cm apart (the top one offset by less than a
/// spacing) dropped on a 0.3 m box, `seconds` at 1/100 s.
fn stack_on_box_for(seconds: f64) -> Simulation {
    let size = 0.5;
    let corner = |y| DVec3::new(-0.5 * size, y, 0.5 * size);
    let pieces = vec![
        flat("bottom", size, size, 0.02, corner(0.31)),
        flat(
            "top",
            size,
            size,
            0.02,
            corner(0.33) + DVec3::new(0.007, 0.0, 0.011),
        ),
    ];
    let bx = shapes::box_mesh(DVec3::splat(0.3), DVec3::new(0.0, 0.15, 0.0));
    simulate(pieces, bx, true, 1.0 / 100.0, seconds)
}

fn stack_on_box() -> Simulation {
    stack_on_box_for(2.0)
}

/// The touching pairs the next implicit step holds apart are part of the
/// state: a stack checkpointed while its layers touch resumes to the bits
/// of the run that went straight on.
#[test]
fn a_stack_restored_from_a_checkpoint_continues_to_the_same_bits() {
    let mut straight = stack_on_box_for(1.2);
    let saved = straight.checkpoint();
    assert!(
        saved.state.touching.len() > 100,
        "the layers touch: {} pairs",
        saved.state.touching.len()
    );
    straight.run(30, |_| {});
    let mut resumed = stack_on_box_for(0.0);
    resumed.restore(saved).unwrap();
    resumed.run(30, |_| {});
    assert_eq!(resumed.state.step, straight.state.step);
    assert_eq!(resumed.state.hash(), straight.state.hash());
}

/// No cloth through cloth, nothing inside the box, the top layer over the
/// bottom one. It failed for a while (one particle ending inside the box,
/// the result flipping with details far from the contact) and was ignored;
/// it passes again at 959a335 and after the clearance cache was made to
/// hold only for the position it was computed at (a particle put back at
/// its start kept the cache of where it had got to, and was then not
/// searched: one way in that the object fail-safe does not catch).
#[test]
fn two_stacked_cloths_on_a_box_keep_their_order() {
    let sim = stack_on_box();
    let r = sim.report();
    assert_eq!(r.self_intersections, 0);
    assert_eq!(r.penetrations, 0);
    let th = sim.model.fabric.thickness;
    // Over the box top, each top particle stays above the bottom layer: its
    // height over the bottom surface (the bottom triangle under it,
    // interpolated) is positive, and the layers are held about a thickness
    // apart (at least half of it: a step may end inside the layer).
    let ranges = &sim.model.pieces;
    let x = &sim.state.positions;
    let bottom: Vec<[DVec3; 3]> = sim.model.triangles[ranges[0].triangles.clone()]
        .iter()
        .map(|t| t.map(|i| x[i as usize]))
        .collect();
    let height_over_bottom = |p: DVec3| -> Option<f64> {
        bottom.iter().find_map(|[a, b, c]| {
            // Barycentric coordinates of p in the triangle's xz projection.
            let (ab, ac, ap) = (*b - *a, *c - *a, p - *a);
            let det = ab.x * ac.z - ab.z * ac.x;
            if det.abs() < 1e-12 {
                return None;
            }
            let v = (ap.x * ac.z - ap.z * ac.x) / det;
            let w = (ab.x * ap.z - ab.z * ap.x) / det;
            (v >= 0.0 && w >= 0.0 && v + w <= 1.0).then_some(p.y - (a.y + v * ab.y + w * ac.y))
        })
    };
    let mut checked = 0;
    let mut lowest = f64::INFINITY;
    for i in ranges[1].particles.clone() {
        let p = x[i];
        if p.x.abs() > 0.12 || p.z.abs() > 0.12 {
            continue;
        }
        let gap = height_over_bottom(p).expect("the bottom layer covers the box top");
        lowest = lowest.min(gap);
        checked += 1;
    }
    println!(
        "{checked} top particles over the box top, lowest {:.2} mm over the bottom layer (thickness {:.1} mm)",
        lowest * 1e3,
        th * 1e3
    );
    assert!(checked > 100);
    assert!(
        lowest > 0.5 * th,
        "a top particle is {:.2} mm over the bottom layer (thickness {:.1} mm)",
        lowest * 1e3,
        th * 1e3
    );
}

/// At rest for another second: the kinetic energy averages under half the
/// settling threshold (10⁻⁴ J/kg) and no particle reaches 0.3 m/s. Before
/// the touching pairs became springs in the implicit solve, the cloth
/// stage's pushes stored about 10 mJ of strain a step that the next solve
/// let go: 3–5·10⁻³ J/kg and 0.63 m/s. With the springs at 0.3–3 times the
/// fabric's stiffness: 1.5·10⁻⁶–2.4·10⁻⁵ J/kg and 0.07–0.28 m/s (1.5·10⁻⁶
/// and 0.067 at 1), at the box's vertical edges, where one cloth alone
/// moves as much (docs/benchmarks.md, "Touching cloth as springs").
#[test]
fn two_stacked_cloths_on_a_box_rest_without_jitter() {
    let mut sim = stack_on_box();
    let dt = sim.dt;
    let mass = sim.model.total_mass();
    let (mut fastest, mut energy, mut steps) = (0.0f64, 0.0, 0);
    let mut where_ = (0, DVec3::ZERO, 0);
    sim.run((1.0 / dt) as u64, |s| {
        energy += s.last_step().kinetic_energy / mass;
        steps += 1;
        if s.last_step().max_speed > fastest {
            fastest = s.last_step().max_speed;
            let (i, _) = s
                .state
                .velocities
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.length().total_cmp(&b.1.length()))
                .unwrap();
            where_ = (i, s.state.positions[i], s.state.step);
        }
    });
    let energy = energy / steps as f64;
    println!(
        "at rest: mean kinetic energy {energy:.2e} J/kg, fastest {fastest:.3} m/s at {where_:?}"
    );
    assert!(energy < 5e-5, "the stack jitters: {energy:.2e} J/kg");
    assert!(
        fastest < 0.3,
        "the stack jitters: {fastest} m/s (particle, position, step: {where_:?})"
    );
    assert_eq!(sim.self_intersections(), 0);
}

#[test]
fn long_strip_piled_onto_a_plane_does_not_intersect_itself() {
    // A 3 m × 5 cm strip standing on end, its foot on the floor, slightly
    // tilted: it falls and folds onto itself.
    let scene = |on| {
        let mut strip = Piece::new("strip", Contour::rectangle(0.05, 3.0), 0.0125);
        strip.placement = Placement {
            position: DVec3::new(0.0, 0.002, 0.0),
            rotation: DQuat::from_rotation_x(0.05),
        };
        simulate(
            vec![strip],
            shapes::plane(4.0, 4.0, DVec3::ZERO, DVec3::Y),
            on,
            1.0 / 200.0,
            2.0,
        )
    };
    let off = scene(false);
    assert!(
        off.self_intersections() > 0,
        "the pile must fold through itself when off"
    );
    let on = scene(true);
    let r = on.report();
    assert_eq!(r.self_intersections, 0, "the pile intersects itself");
    assert!(r.self_collision.unwrap().contacts_max_step > 50);
}

#[test]
fn self_collision_gives_the_same_bits_on_one_and_two_threads() {
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let s = simulate(
                    vec![flat("square", 0.6, 0.6, 0.03, DVec3::new(-0.3, 0.22, 0.3))],
                    shapes::sphere_with_faces(0.15, 800),
                    true,
                    1.0 / 200.0,
                    0.6,
                );
                s.state.hash()
            })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn intersection_test_is_exact_on_touching_and_crossing_triangles() {
    use muslin_core::cloth::triangles_intersect;
    let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let crossing = [
        DVec3::new(0.2, 0.2, -1.0),
        DVec3::new(0.2, 0.2, 1.0),
        DVec3::new(5.0, 5.0, 0.5),
    ];
    assert!(triangles_intersect(t, crossing));
    let above = crossing.map(|p| p + DVec3::new(0.0, 0.0, 1.0 + 1e-12));
    assert!(!triangles_intersect(t, above));
    let beside = crossing.map(|p| p + DVec3::new(10.0, 0.0, 0.0));
    assert!(!triangles_intersect(t, beside));
}

#[test]
fn layer_order_untangles_interpenetrating_pieces_at_the_start() {
    // A tilted sheet passes through a flat one; the tilted one is the outer
    // layer: it ends wholly above the flat one, at the thickness or more.
    let mut tilted = Piece::new("outer", Contour::rectangle(0.4, 0.4), 0.02);
    tilted.placement = Placement {
        position: DVec3::new(-0.2, 0.28, 0.2),
        rotation: DQuat::from_rotation_z(0.1)
            * DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2),
    };
    tilted.layer = 1;
    let mut builder =
        ModelBuilder::new(cotton()).object("floor", shapes::plane(2.0, 2.0, DVec3::ZERO, DVec3::Y));
    builder.pieces = vec![
        flat("inner", 0.5, 0.5, 0.02, DVec3::new(-0.25, 0.3, 0.25)),
        tilted,
    ];
    builder.self_collision = Some(SelfCollision::default());
    let model = builder.build().unwrap();
    let u = model.untangle;
    assert!(
        u.intersections_before > 10,
        "the pieces must start tangled: {u:?}"
    );
    assert_eq!(u.intersections_after, 0, "{u:?}");
    assert_eq!(
        muslin_core::cloth::count_self_intersections(&model, &model.initial_positions),
        0
    );
    let x = &model.initial_positions;
    let (inner, outer) = (
        model.pieces[0].particles.clone(),
        model.pieces[1].particles.clone(),
    );
    let floor_y = inner.map(|i| x[i].y).fold(f64::NEG_INFINITY, f64::max);
    for i in outer {
        let p = x[i];
        if p.x.abs() < 0.2 && p.z.abs() < 0.2 {
            assert!(
                p.y >= floor_y + 0.99 * model.fabric.thickness,
                "outer particle {i} at {} m, inner sheet at {floor_y} m",
                p.y
            );
        }
    }
}

/// Pieces placed on one another (in one plane, within the thickness) are
/// moved apart at build: the later one 5 mm outward, whole; pieces placed
/// edge to edge, or crossing at an angle, stay where they were placed.
#[test]
fn pieces_placed_on_one_another_start_apart_the_later_outside() {
    // Three sheets in one plane above a floor: the second overlaps half of
    // the first, the third touches the first along an edge only; a fourth
    // stands across the third. Within
    // the thickness of each other the cloth stage would have to guess
    // their sides; the second (later) moves off the first, away from the
    // floor; the third and fourth, which lie on nothing, stay.
    let y = 0.3;
    let build = |self_collision: bool| {
        let mut crossing = Piece::new("crossing", Contour::rectangle(0.2, 0.2), 0.02);
        crossing.placement = Placement {
            position: DVec3::new(-0.51, y - 0.1, 0.01),
            rotation: DQuat::IDENTITY,
        };
        let mut builder = ModelBuilder::new(cotton())
            .object("floor", shapes::plane(3.0, 3.0, DVec3::ZERO, DVec3::Y));
        builder.pieces = vec![
            flat("first", 0.4, 0.4, 0.02, DVec3::new(-0.2, y, 0.2)),
            flat("second", 0.4, 0.4, 0.02, DVec3::new(0.0, y, 0.1)),
            flat("beside", 0.4, 0.4, 0.02, DVec3::new(-0.6, y, 0.2)),
            crossing,
        ];
        builder.self_collision = self_collision.then(SelfCollision::default);
        builder.build().unwrap()
    };
    let model = build(true);
    assert_eq!(model.untangle.separated_pieces, 1, "{:?}", model.untangle);
    let heights = |k: usize| {
        let x = &model.initial_positions;
        let ys: Vec<f64> = model.pieces[k].particles.clone().map(|i| x[i].y).collect();
        let (lo, hi) = ys
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &y| (a.min(y), b.max(y)));
        (lo, hi)
    };
    let sep = muslin_core::cloth::SEPARATION;
    for (k, want) in [(0, y), (1, y + sep), (2, y)] {
        let (lo, hi) = heights(k);
        assert!(
            (lo - want).abs() < 1e-12 && (hi - want).abs() < 1e-12,
            "piece {k} at {lo}..{hi} m, expected {want} m"
        );
    }
    // Without cloth against cloth the placement is the pattern's own.
    let off = build(false);
    let crossing = model.pieces[3].particles.clone();
    assert!(crossing
        .clone()
        .all(|i| model.initial_positions[i] == off.initial_positions[i]));
    assert!(muslin_core::cloth::count_self_intersections(&model, &model.initial_positions) > 0);
    assert!((off.pieces[..3].iter())
        .flat_map(|p| p.particles.clone())
        .all(|i| (off.initial_positions[i].y - y).abs() < 1e-12));
}

/// Seam bands: the two pieces of a seam that is still open pass through
/// each other within two rings of its line, and are kept apart without the
/// bands. A panel whose seam edge lies 1 cm over the other panel, 6 cm in
/// from that one's seam edge (both bands, 4 cm wide, overlap), moves down
/// through it at 0.3 m/s, weightless and with the seam's pull switched
/// off: with the bands its overlapping edge ends below the other panel,
/// without them above (and with them, the two were seen through each
/// other on the way: [`muslin_core::cloth::ClothCollision::band_tangled`]).
#[test]
fn the_two_sides_of_an_open_seam_band_pass_through_each_other() {
    use muslin_core::assembly::{assemble_with, SeamChain};
    use muslin_core::pattern::{EdgeRef, Panel, Pattern};
    let run = |seam_bands: bool| {
        let pattern = Pattern {
            panels: vec![
                Panel::rectangle("low", 0.2, 0.2),
                Panel::rectangle("high", 0.2, 0.2),
            ],
            ..Pattern::default()
        };
        // The low panel's right edge (1) to the high one's left edge (3).
        let chain = SeamChain {
            name: "seam".into(),
            a: vec![EdgeRef { panel: 0, edge: 1 }],
            b: vec![EdgeRef { panel: 1, edge: 3 }],
            right_wrong: false,
        };
        let mut a = assemble_with(&pattern, &[chain], 0.02).unwrap();
        a.pieces[0].placement = Placement::horizontal(DVec3::ZERO);
        a.pieces[1].placement = Placement::horizontal(DVec3::new(0.14, 0.01, 0.0));
        let mut builder = ModelBuilder::new(cotton());
        builder.pieces = a.pieces;
        builder.seams = a.seams;
        builder.gravity = Some(DVec3::ZERO);
        builder.sewing.pull_strain = 1e-9;
        builder.sewing.stiffness_factor = 1e-9;
        builder.self_collision = Some(SelfCollision {
            seam_bands,
            ..SelfCollision::default()
        });
        let model = builder.build().unwrap();
        let high = model.pieces[1].particles.clone();
        let mut sim = Simulation::new(model, 1.0 / 100.0);
        sim.integrator = Integrator::Implicit(ImplicitSettings::default());
        for v in &mut sim.state.velocities[high.clone()] {
            *v = DVec3::new(0.0, -0.3, 0.0);
        }
        // Over the low panel, off its border (where one may slip past) and
        // off the seam line (whose particles skip their partners' triangles
        // with bands or without).
        let over: Vec<usize> = high
            .filter(|&i| {
                let p = sim.state.positions[i];
                p.x > 0.15 && p.x < 0.19 && p.z < -0.01 && p.z > -0.19
            })
            .collect();
        assert!(
            over.len() >= 15,
            "{} particles over the low panel",
            over.len()
        );
        // Halfway through, the two sides' triangles intersect: the test
        // that keeps a band open until they no longer do sees it.
        let mut tangled = false;
        for _ in 0..10 {
            sim.step();
            let cloth = sim.model.self_collision.as_ref().unwrap();
            tangled |= cloth.band_tangled(&sim.model, 0, &sim.state.positions);
        }
        assert!(sim.blow_up.is_none());
        assert_eq!(tangled, seam_bands, "seen through each other");
        let below = over
            .iter()
            .filter(|&&i| sim.state.positions[i].y < 0.0)
            .count();
        (below, over.len(), sim.report().seams[0].band_closed_at_s)
    };
    let (below, over, band) = run(true);
    assert_eq!(below, over, "with bands: {below} of {over} passed");
    assert_eq!(band, None, "the seam is open: its band too");
    let (below, _, band) = run(false);
    assert_eq!(below, 0, "without bands: {below} of {over} passed");
    assert_eq!(band, None, "no band without seam bands");
}
