//! Garment assembly on the body the patterns were drafted for
//! (`bodies/mean_all.obj`): every seam closed, nothing inside the body,
//! settled, and the garment where it belongs — these with self-collision
//! off (with it, the default, the shirt ends with three seams 4–10 mm
//! open: docs/benchmarks.md, "Sewing at a closing speed") — and with
//! self-collision on, no cloth through cloth. At 2 cm spacing to keep the
//! test short (the benchmark sews at 1 cm).

use muslin_core::{Aabb, Simulation};
use muslin_formats::scenes::{asset_path, load, BuiltScene};
use muslin_formats::sew::{sew_scene, SewOptions};
use muslin_formats::{read_pattern, LengthUnit};

/// The pattern's scene on mean_all at 2 cm, as `muslin sew` makes it.
fn scene(relative: &str, self_collision: bool) -> BuiltScene {
    let path = asset_path(relative).unwrap();
    let pattern = read_pattern(&path).unwrap();
    let (body, report) = load("bodies/mean_all.obj", LengthUnit::Metre).unwrap();
    let options = SewOptions {
        spacing: 0.02,
        self_collision: self_collision.then(Default::default),
        ..SewOptions::default()
    };
    sew_scene(&pattern, &path, "body", body, Some(report), &options).unwrap()
}

/// The garment's highest point when placed [m], and the run.
fn sew(relative: &str, self_collision: bool) -> (f64, Simulation) {
    let scene = scene(relative, self_collision);
    let mut sim = scene.simulation(scene.builder.build().unwrap());
    let placed = Aabb::from_points(sim.state.positions.iter().copied()).max.y;
    let settled = sim.run_until_settled(600, |_| {});
    assert!(sim.blow_up.is_none(), "{relative}: {:?}", sim.blow_up);
    assert!(settled, "{relative}: not settled in 10 s");
    (placed, sim)
}

/// Every seam within 3 mm, no particle inside the body, and the garment
/// where it was put on: its top above `min_top` [m] (mean_all's shoulders
/// are at about 1.42 m, its waist at 1.05 m), its hem off the floor — a
/// garment that slid down or fell fails this.
fn assert_assembled(relative: &str, min_top: f64) {
    assert_assembled_to(relative, min_top, 0.05);
}

/// [`assert_assembled`] with the hem above `min_hem` [m]; the run.
fn assert_assembled_to(relative: &str, min_top: f64, min_hem: f64) -> Simulation {
    let (placed, sim) = sew(relative, false);
    let r = sim.report();
    let open: Vec<_> = r
        .seams
        .iter()
        .filter(|s| !s.closed)
        .map(|s| format!("{} {:.1} mm", s.name, 1e3 * s.gap_m))
        .collect();
    assert!(open.is_empty(), "{relative}: open seams {open:?}");
    assert!(r.seams.iter().all(|s| s.gap_m <= 0.003));
    assert_eq!(r.penetrations, 0, "{relative}");
    let bounds = Aabb::from_points(sim.state.positions.iter().copied());
    assert!(
        bounds.max.y > min_top,
        "{relative}: top at {} m (placed at {placed} m)",
        bounds.max.y
    );
    assert!(
        r.lowest_y_m > min_hem,
        "{relative}: hem at {} m",
        r.lowest_y_m
    );
    println!(
        "{relative}: {} particles, {} seams closed, {} steps ({:.2} s simulated), top {:.3} m, hem {:.3} m",
        r.particles,
        r.seams.len(),
        r.steps,
        r.simulated_time_s,
        bounds.max.y,
        r.lowest_y_m
    );
    sim
}

#[test]
fn garmentcode_shirt_assembles_on_mean_all() {
    assert_assembled("patterns/garmentcode/shirt_mean_specification.json", 1.38);
}

#[test]
fn garmentcode_hoody_assembles_on_mean_all() {
    assert_assembled("patterns/garmentcode/hoody_mean_specification.json", 1.38);
}

/// A pencil dress: a bodice on shoulder straps sewn to a skirt. Slid off
/// the shoulders (top 1.14-1.16 m) while its skirt's waist, sewn to the
/// bodice, was held where placed and its straps were routed to the body
/// surface nearest their midpoints, the chest (docs/benchmarks.md,
/// "Routing seams over the shoulder").
#[test]
fn garmentcode_dress_pencil_assembles_on_mean_all() {
    assert_assembled("patterns/garmentcode/dress_pencil_specification.json", 1.38);
}

/// A jumpsuit: bodice, sleeves and full-length trousers, on the shoulders
/// and with the trousers' waist on the hips (above 1.0 m). Its strap ends
/// beside the arms, routed pair by pair, went under them and stayed 38-75
/// mm open; with its trousers' waist, sewn to the bodice, held at its
/// placed height (0.96 m), it hung 6 cm low, the legs 5 cm below the soles.
#[test]
fn garmentcode_jumpsuit_assembles_on_mean_all() {
    let relative = "patterns/garmentcode/js_mean_all_specification.json";
    let sim = assert_assembled_to(relative, 1.38, 0.05);
    for piece in sim
        .model
        .pieces
        .iter()
        .filter(|p| p.name.starts_with("pant"))
    {
        let top = sim.state.positions[piece.particles.clone()]
            .iter()
            .map(|x| x.y)
            .fold(f64::MIN, f64::max);
        assert!(top > 1.0, "{relative}: {} up to {top:.3} m", piece.name);
    }
}

fn sample(name: &str) -> String {
    format!("patterns/garmentcodedata/{name}/{name}_specification.json")
}

/// The GarmentCodeData samples that assemble at 2 cm with the interlock
/// (self-collision off): trousers on two fitted waistbands, a pencil skirt,
/// godet skirts on a straight and on a fitted waistband, two circle skirts
/// on waistbands whose back panels GarmentCode places cutting into the body
/// (moved out at build: `Model::pushed_out`), a fitted shirt, and a fitted
/// shirt over a fitted waistband and an asymmetric circle skirt. The waists
/// (`lower_interface`) are held while sewing; the shirts stay on the
/// shoulders since the open seams pull hard enough to move whole panels
/// (`Sewing::pull_strain`), closing at `Sewing::closing_speed`. Of the 30
/// samples here 11 pass (one more, rand_3K71N2J4TJ, is left out for time)
/// and the others do not yet (docs/benchmarks.md, "Sewing at a closing
/// speed"): most shirts end with their top 1–9 cm under the shoulder mark,
/// long skirts hang below the soles, two skirts slide off the hips once the
/// waist is let go. Each of these passes at 1.95, 2 and 2.05 cm (and did
/// so with the matrix-free implicit product's rounding too, before the
/// friction and face-edge fixes: docs/benchmarks.md, "Sew tests over an
/// ensemble"), so the list does not sit on one trajectory. rand_4DFJ1G28K5, a shirt over a godet skirt, was
/// on it and is not: its shirt slides 11–13 cm from where it is placed,
/// ending with its top at 1.351–1.383 m over those six runs against the
/// 1.38 asked, and passed at exactly 2 cm with one rounding (it passes
/// now, below).
#[test]
fn garmentcodedata_samples_assemble_on_mean_all() {
    for (name, min_top) in [
        ("rand_14JTBA2OBL", 1.0),
        ("rand_3VVEOIHDZD", 1.38),
        ("rand_3W3DXKRE0V", 1.0),
        ("rand_4XCU32VYML", 1.0),
        ("rand_6YR5QJ6KOY", 1.0),
        ("rand_7W3LZED1C2", 1.0),
        ("rand_873KMDM5Y5", 1.0),
        ("rand_8PETK28LAN", 1.38),
        ("rand_8TL4C2FDT9", 1.0),
    ] {
        assert_assembled(&sample(name), min_top);
    }
}

/// Twelve more GarmentCodeData samples, garments with bodices: shirts over
/// trousers, skirts and waistbands, collars, a hoodie over trousers. Of
/// these only rand_3K71N2J4TJ passed before a waist sewn to a bodice was
/// no longer held at its placed height (which pulled the bodice down to
/// it); now each passes at 1.95, 2 and 2.05 cm, and with the samples
/// above 21 of the 30 do (docs/benchmarks.md, "Routing seams over the
/// shoulder").
#[test]
fn garmentcodedata_samples_with_bodices_sewn_to_a_waist_assemble_on_mean_all() {
    for name in [
        "rand_1CC1X5R0NR",
        "rand_1PSXI9D50T",
        "rand_1SR34YTITJ",
        "rand_2OGPG824E3",
        "rand_2R4A43ANWV",
        "rand_300PM233IZ",
        "rand_3K71N2J4TJ",
        "rand_3NEP05MKI0",
        "rand_3T2IO849QH",
        "rand_4DFJ1G28K5",
        "rand_5LR7Q171V5",
        "rand_69LB9LNXAJ",
    ] {
        assert_assembled(&sample(name), 1.38);
    }
}

/// Trousers with a strapless top. Failed from the saddle-charging bending
/// energy on (the right inseam `pant_f_r:6/pant_b_r:1`, 10 % longer on one
/// side, stayed 13.7 mm open at 1/60 s) until seams eased their longer
/// edge in.
#[test]
fn garmentcodedata_trousers_rand_30g6xuundi_assemble_on_mean_all() {
    assert_assembled(&sample("rand_30G6XUUNDI"), 1.0);
}

/// Self-collision on (as `muslin sew` does by default): no intersecting
/// cloth triangles at the end, where without it the shirt ends with 122.
#[test]
fn sewn_shirt_and_hoody_do_not_pass_through_themselves() {
    for relative in [
        "patterns/garmentcode/shirt_mean_specification.json",
        "patterns/garmentcode/hoody_mean_specification.json",
    ] {
        let (_, sim) = sew(relative, true);
        let r = sim.report();
        assert!(r.self_collision.is_some());
        assert_eq!(r.self_intersections, 0, "{relative}: cloth through cloth");
        assert_eq!(r.penetrations, 0, "{relative}");
    }
}

/// Regression: rand_3K71N2J4TJ's three skirt tiers, front and back, are
/// placed in one plane, on one another. The cloth stage then met 1 004
/// contacts in the first step, took each tier's side from its first
/// motion, and held 9 000–18 000 particles a step from step 25: the sample
/// ran for over 30 minutes at 2 cm. Moved apart at build (later tiers
/// outside), the first steps have next to none.
#[test]
fn skirt_tiers_placed_on_one_another_start_apart() {
    let scene = scene(&sample("rand_3K71N2J4TJ"), true);
    let model = scene.builder.build().unwrap();
    assert_eq!(model.untangle.separated_pieces, 4, "{:?}", model.untangle);
    let mut sim = scene.simulation(model);
    sim.run(3, |_| {});
    let r = sim.report();
    let cloth = r.self_collision.unwrap();
    assert!(
        cloth.contacts_max_step < 50 && cloth.held_particles == 0,
        "{cloth:?}"
    );
}

#[test]
fn a_pattern_without_placement_is_refused_by_name() {
    use muslin_core::pattern::{Panel, Pattern};
    let square = |name: &str| Panel::rectangle(name, 0.3, 0.3);
    let pattern = Pattern {
        name: "unplaced".into(),
        panels: vec![square("front"), square("back")],
        ..Pattern::default()
    };
    let (body, _) = load("bodies/mean_all.obj", LengthUnit::Metre).unwrap();
    let err = sew_scene(
        &pattern,
        std::path::Path::new("unplaced.svg"),
        "body",
        body,
        None,
        &SewOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("unplaced.svg") && err.contains("front, back"),
        "{err}"
    );
}

#[test]
fn a_pattern_with_stitches_but_no_placement_is_placed_round_the_body() {
    use muslin_core::pattern::{Panel, Pattern, Stitch};
    use muslin_core::shapes::{dress_form, DressFormMeasurements};
    let square = |name: &str| Panel::rectangle(name, 0.4, 0.5);
    // A tube: the front's right side to the back's left, and back again.
    let pattern = Pattern {
        name: "tube".into(),
        panels: vec![square("skirt_front"), square("skirt_back")],
        stitches: vec![
            Stitch::new("left", (0, 1), (1, 3)),
            Stitch::new("right", (1, 1), (0, 3)),
        ],
        ..Pattern::default()
    };
    let form = dress_form(&DressFormMeasurements::default(), 2400);
    let options = SewOptions {
        spacing: 0.04,
        self_collision: None,
        ..SewOptions::default()
    };
    let scene = sew_scene(
        &pattern,
        std::path::Path::new("tube.json"),
        "form",
        form,
        None,
        &options,
    )
    .unwrap();
    let sim = scene.simulation(scene.builder.build().unwrap());
    assert_eq!(sim.penetrations(), 0);
    assert_eq!(sim.self_intersections(), 0);
    // Front in front (+Z), back behind.
    for piece in &sim.model.pieces {
        let z: f64 = sim.state.positions[piece.particles.clone()]
            .iter()
            .map(|p| p.z)
            .sum::<f64>()
            / piece.particles.len() as f64;
        let front = piece.name == "skirt_front";
        assert!(
            if front { z > 0.05 } else { z < -0.05 },
            "{}: z {z}",
            piece.name
        );
    }
}

/// Regression: rand_2R4A43ANWV has a particle of 5.6 µg (a sliver at a
/// contour corner, 1/20 of its neighbours) on a seam 55 cm open. With the
/// open pull at 5 (`Sewing::pull_strain`) the whole first step ended at
/// 32 m/s, changed
/// an edge by more than half its length and was halved; the halves damp the
/// stiff pull less, and the sixteenths reached 10⁸ m/s and blew up. A step
/// whose halves do worse than the whole step keeps the whole step.
#[test]
fn a_stiff_pull_on_a_sliver_particle_does_not_blow_the_first_step_up() {
    let mut scene = scene(&sample("rand_2R4A43ANWV"), false);
    scene.builder.sewing.pull_strain = 5.0;
    let mut sim = scene.simulation(scene.builder.build().unwrap());
    let lightest = sim.model.mass.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        lightest < 1e-5,
        "the sliver particle is gone: {lightest} kg"
    );
    sim.step();
    assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
    assert!(sim.last_step().max_speed < 100.0, "{:?}", sim.last_step());
}
