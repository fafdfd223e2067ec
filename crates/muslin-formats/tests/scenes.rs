//! The built-in scenes, run as tests: each checks the physical invariants
//! the engine promises on real third-party objects (../shared/assets).

use muslin_core::shapes::DressFormMeasurements;
use muslin_core::{GridSpec, Simulation};
use muslin_formats::scenes::{self, BuiltScene, StepPlan};
use muslin_formats::LengthUnit;

/// Runs `scene` for `steps` (or its plan), checking after every step that no
/// particle's trajectory of that step crossed an object face: the
/// no-tunnelling promise, tested independently of the solver's own
/// bookkeeping.
fn run_checking_tunnelling(scene: BuiltScene, steps: Option<u64>) -> Simulation {
    let planned = match scene.plan {
        StepPlan::Fixed(n) => n,
        StepPlan::UntilSettled { max_steps } => max_steps,
    };
    let model = scene.builder.build().unwrap();
    let mut sim = Simulation::new(model, scene.dt);
    for _ in 0..steps.unwrap_or(planned) {
        sim.step();
        assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
        for (i, (&p0, &p1)) in sim
            .state
            .positions_prev
            .iter()
            .zip(&sim.state.positions)
            .enumerate()
        {
            for (k, o) in sim.model.objects.iter().enumerate() {
                let (hit, _) = o.detect(k as u32, p0, p1, 1e-9, None);
                if let Some(h) = hit {
                    assert!(
                        h.hit.t >= 1.0,
                        "step {}: particle {i} crossed face {} of {} on its way {p0} → {p1}",
                        sim.state.step,
                        h.contact.face,
                        o.name
                    );
                }
            }
        }
    }
    sim
}

#[test]
fn peers_scene_drapes_the_sphere_at_the_thickness() {
    let scene = scenes::peers().unwrap();
    let sim = run_checking_tunnelling(scene, None);
    assert_eq!(sim.penetrations(), 0);
    let th = sim.model.fabric.thickness;
    let closest = sim
        .state
        .positions
        .iter()
        .map(|p| p.length())
        .fold(f64::INFINITY, f64::min);
    // Faces are chords of the sphere: up to 0.7 mm inside its radius.
    assert!(
        closest > 0.5 + th - 0.0015 && closest < 0.5 + th + 0.002,
        "lowest particle-to-centre distance {closest} m, expected R + thickness = {} m",
        0.5 + th
    );
    let lowest = sim
        .state
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f64::INFINITY, f64::min);
    assert!(
        lowest < -0.3,
        "the sheet should hang around the sphere, lowest y {lowest}"
    );
    assert!(sim.last_step().contacts > 1000);
}

#[test]
fn cloth_on_the_open_oak_chair_does_not_pass_through_its_thin_parts() {
    let scene = scenes::chair_sized(
        "objects/oakChair.obj",
        LengthUnit::Centimetre,
        GridSpec::Auto,
    )
    .unwrap();
    let sim = run_checking_tunnelling(scene, Some(500));
    assert!(
        !sim.model.objects[0].closed,
        "the oak chair is an open mesh"
    );
    assert_eq!(sim.penetrations(), 0);
    assert!(
        sim.last_step().contacts > 100,
        "the cloth should lie on the chair"
    );
}

#[test]
fn cloth_on_the_mean_body_stays_outside_it() {
    let scene =
        scenes::chair_sized("bodies/mean_all.obj", LengthUnit::Metre, GridSpec::Auto).unwrap();
    let sim = run_checking_tunnelling(scene, Some(500));
    assert!(sim.model.objects[0].closed);
    assert_eq!(sim.penetrations(), 0);
    // 500 steps are a quarter second: the cloth has reached the head.
    assert!(
        sim.last_step().contacts > 20,
        "contacts {}",
        sim.last_step().contacts
    );
}

#[test]
fn demo_sews_the_dress_onto_the_form_and_it_hangs_from_the_shoulders() {
    let scene = scenes::demo();
    let StepPlan::UntilSettled { max_steps } = scene.plan else {
        panic!("the demo runs until settled")
    };
    let mut sim = scene.simulation(scene.builder.build().unwrap());
    assert!(sim.run_until_settled(max_steps, |_| {}), "not settled");
    let r = sim.report();
    assert!(r.blow_up.is_none());
    assert_eq!(r.penetrations, 0);
    assert_eq!(r.self_intersections, 0);
    assert_eq!(r.seams.len(), 10);
    for seam in &r.seams {
        assert!(
            seam.closed && seam.gap_m <= 0.003,
            "{}: gap {} m",
            seam.name,
            seam.gap_m
        );
    }
    // Where it hangs: the shoulders carry it (its top between the shoulder
    // points and the top of the neck stub), the waist seam is at the form's
    // waist, the skirt hangs below the form.
    let l = DressFormMeasurements::default().landmarks();
    let y = |i: u32| sim.state.positions[i as usize].y;
    let top = sim
        .state
        .positions
        .iter()
        .map(|p| p.y)
        .fold(f64::MIN, f64::max);
    assert!(top > l.shoulder_y && top < l.neck_top_y, "top at {top} m");
    let seams = &sim.model.seams;
    let waist = seams.names.iter().position(|n| n == "front_waist").unwrap();
    let pairs = &seams.pairs[seams.starts[waist] as usize..seams.starts[waist + 1] as usize];
    let mean = pairs.iter().map(|p| y(p[0])).sum::<f64>() / pairs.len() as f64;
    assert!(
        (mean - l.waist_y).abs() < 0.03,
        "waist seam at {mean} m, the form's waist at {} m",
        l.waist_y
    );
    assert!(r.lowest_y_m < l.base_y, "hem at {} m", r.lowest_y_m);
    // The fit report: the bodice touches the form, nothing is stretched
    // like a rubber sheet.
    assert_eq!(r.fit.pieces.len(), 4);
    for piece in &r.fit.pieces {
        assert!(piece.p95_strain < 0.10, "{}: {:?}", piece.name, piece);
    }
    assert!(
        r.fit.pieces[0].contact_fraction > 0.1,
        "{:?}",
        r.fit.pieces[0]
    );
    assert_eq!(r.fit.face_strain.len(), r.triangles);
}
