//! Patterns in scene files: FreeSewing's Penelope skirt (SVG, seams named in
//! the scene, front unfolded, back cut twice) sewn on the built-in dress
//! form made to the pattern's measurements; a DXF-AAMA pattern placed
//! automatically round the form; the scene's seam errors.

use std::path::{Path, PathBuf};

use muslin_core::placement::body_levels;
use muslin_core::{Aabb, DVec2};
use muslin_formats::parse_scene;
use muslin_formats::scenes::{asset_path, assets_dir, BuiltScene};

const EXAMPLE: &str = include_str!("../../../examples/penelope_dress_form.toml");

fn examples_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples"))
}

/// The example scene, its pattern read from the assets folder, at `spacing`
/// [m], without self-collision (the assembly checks, as in tests/sew.rs).
fn penelope_scene(spacing: f64) -> String {
    asset_path("patterns/freesewing/penelope_cisFemaleAdult36_outline.svg").unwrap();
    let assets = assets_dir();
    let text = EXAMPLE
        .replace(
            "file = \"../../shared/assets/",
            &format!("file = \"{}/", assets.display()),
        )
        .replace("spacing = 0.015", &format!("spacing = {spacing}"));
    assert!(text.contains(&format!("spacing = {spacing}")));
    // Without [self_collision]: the assembly checks (its vent flaps then
    // overlap, which the example's self-collision keeps apart).
    text.lines()
        .filter(|l| !l.starts_with("[self_collision]"))
        .collect::<Vec<_>>()
        .join("\n")
}

fn parse(text: &str) -> Result<BuiltScene, String> {
    parse_scene(text, &examples_dir(), Path::new("scene.toml")).map_err(|e| e.to_string())
}

/// The waist of the example's dress form [m] (its measurements' waist
/// height).
const WAIST_Y: f64 = 1.075;

#[test]
fn penelope_skirt_sews_on_the_dress_form_and_stays_at_the_waist() {
    let scene = parse(&penelope_scene(0.02)).unwrap();
    let model = scene.builder.build().unwrap();
    let names: Vec<&str> = model.pieces.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "penelope.back",
            "penelope.back.mirror",
            "penelope.front",
            "penelope.waistband"
        ]
    );
    let mut sim = scene.simulation(model);
    // Placed: nothing inside the form, no piece through another, the top at
    // the waist.
    assert_eq!(sim.penetrations(), 0);
    assert_eq!(sim.self_intersections(), 0);
    let front = sim.model.pieces.iter().find(|p| p.name == "penelope.front");
    let front = front.unwrap().particles.clone();
    let start = Aabb::from_points(sim.state.positions[front].iter().copied());
    assert!(
        (start.max.y - WAIST_Y).abs() < 0.03,
        "skirt top placed at {}",
        start.max.y
    );
    let settled = sim.run_until_settled(900, |_| {});
    assert!(sim.blow_up.is_none(), "{:?}", sim.blow_up);
    assert!(settled, "not settled in 15 s");
    let r = sim.report();
    assert_eq!(r.seams.len(), 13);
    let open: Vec<_> = r
        .seams
        .iter()
        .filter(|s| !(s.closed && s.gap_m <= 0.003))
        .map(|s| format!("{} {:.1} mm", s.name, 1e3 * s.gap_m))
        .collect();
    assert!(open.is_empty(), "open seams {open:?}");
    assert_eq!(r.penetrations, 0);
    // Not slid down: the waistband round the form's waist, the skirt's top
    // (its waist seam) within 5 cm of it, the hem where the skirt's 65 cm
    // length puts it.
    let bounds = |name: &str| {
        let piece = sim.model.pieces.iter().find(|p| p.name == name).unwrap();
        Aabb::from_points(sim.state.positions[piece.particles.clone()].iter().copied())
    };
    let band = bounds("penelope.waistband");
    assert!(
        band.min.y < WAIST_Y && band.max.y > WAIST_Y,
        "waistband at {}..{} m, the waist at {WAIST_Y} m",
        band.min.y,
        band.max.y
    );
    let skirt_top = bounds("penelope.front").max.y;
    assert!(
        skirt_top > WAIST_Y - 0.05,
        "skirt top slid to {skirt_top} m"
    );
    let end = Aabb::from_points(sim.state.positions.iter().copied());
    assert!(end.min.y > WAIST_Y - 0.651 - 0.05, "hem at {} m", end.min.y);
    println!(
        "penelope: {} particles, {} steps ({:.2} s simulated), waistband {:.3}..{:.3} m, skirt top {skirt_top:.3} m, hem {:.3} m, max seam gap {:.2} mm",
        r.particles,
        r.steps,
        r.simulated_time_s,
        band.min.y,
        band.max.y,
        end.min.y,
        1e3 * r.seams.iter().map(|s| s.gap_m).fold(0.0, f64::max)
    );
}

fn dxf_path() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/patterns/two_pieces.dxf"
    ))
}

#[test]
fn dxf_panels_are_placed_front_and_back_outside_the_form() {
    let text = format!(
        "[[object]]\nbuiltin = \"dress_form\"\n\n[[pattern]]\nfile = \"{}\"\nspacing = 0.02\n",
        dxf_path().display()
    );
    let scene = parse(&text).unwrap();
    let form = &scene.builder.objects[0].1;
    let axis = body_levels(form).unwrap().axis;
    let model = scene.builder.build().unwrap();
    let sim = scene.simulation(model);
    assert_eq!(sim.penetrations(), 0, "a particle starts inside the form");
    assert_eq!(sim.self_intersections(), 0);
    for piece in &sim.model.pieces {
        let points = &sim.state.positions[piece.particles.clone()];
        let mean_z = points.iter().map(|p| p.z).sum::<f64>() / points.len() as f64;
        let want = if piece.name == "FRONT" { 1.0 } else { -1.0 };
        assert!(
            (mean_z - axis.y) * want > 0.1,
            "{} at z = {mean_z}",
            piece.name
        );
        // Bent round the form: its particles at one distance from the axis.
        let r: Vec<f64> = points
            .iter()
            .map(|p| (DVec2::new(p.x, p.z) - axis).length())
            .collect();
        let (lo, hi) = r
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(hi - lo < 1e-6, "{}: radius {lo}..{hi}", piece.name);
    }
}

/// The scene error for `seams` (TOML appended to the Penelope scene).
fn seam_error(seams: &str) -> String {
    let text = format!("{}\n{seams}", penelope_scene(0.05));
    match parse(&text) {
        Ok(_) => panic!("accepted: {seams}"),
        Err(e) => e,
    }
}

/// The line (from 1) where `needle` starts in the Penelope scene + `seams`.
fn line_of(seams: &str, needle: &str) -> usize {
    let text = format!("{}\n{seams}", penelope_scene(0.05));
    let at = text.find(needle).unwrap();
    text[..at].matches('\n').count() + 1
}

#[test]
fn a_seam_naming_a_missing_panel_is_an_error_at_its_line() {
    let seams = "[[seam]]\nname = \"typo\"\na = \"penelope.frnt:3\"\nb = \"penelope.back:5\"\n";
    let e = seam_error(seams);
    let line = line_of(seams, "name = \"typo\"") - 1;
    assert!(
        e.starts_with(&format!("scene.toml:{line}: seam[13] 'typo'")),
        "{e}"
    );
    assert!(e.contains("no panel for 'penelope.frnt:3'"), "{e}");
    assert!(e.contains("penelope.back.mirror"), "lists the panels: {e}");
}

#[test]
fn a_seam_naming_a_missing_edge_is_an_error_listing_the_edges() {
    let seams = "[[seam]]\na = \"penelope.front:40\"\nb = \"penelope.back:5\"\n";
    let e = seam_error(seams);
    assert!(e.contains("seam[13] 'seam13'"), "{e}");
    assert!(
        e.contains("panel 'penelope.front' has no edge '40'") && e.contains("11m"),
        "{e}"
    );
    // The fold edge is gone once the front is unfolded.
    let e = seam_error("[[seam]]\na = \"penelope.front:0\"\nb = \"penelope.back:5\"\n");
    assert!(e.contains("has no edge '0'"), "{e}");
    // A skipped panel says so.
    let text = penelope_scene(0.05).replace("unfold = 3 ", "skip = true #");
    let e = parse(&text).unwrap_err();
    assert!(
        e.contains("seam[11] 'waist'") && e.contains("panel 'penelope.waistband' is skipped"),
        "{e}"
    );
}

#[test]
fn an_edge_sewn_twice_is_an_error_naming_both_seams() {
    let seams = "[[seam]]\nname = \"again\"\na = \"penelope.back:5\"\nb = \"penelope.front:3\"\n";
    let e = seam_error(seams);
    assert!(e.contains("seam[13] 'again'"), "{e}");
    assert!(
        e.contains("edge 'penelope.front:3' is already sewn by seam[9] 'left side'"),
        "{e}"
    );
}

#[test]
fn pattern_table_errors_name_the_panel_and_line() {
    let text = penelope_scene(0.05).replace(
        "name = \"penelope.back\"\ncut = 2",
        "name = \"penelope.bak\"\ncut = 2",
    );
    let e = parse(&text).unwrap_err();
    assert!(
        e.contains("pattern[0] panel[1] 'penelope.bak': no such panel")
            && e.contains("penelope.front"),
        "{e}"
    );
    let text = penelope_scene(0.05).replace("cut = 2 ", "cut = 3 ");
    let e = parse(&text).unwrap_err();
    assert!(e.contains("cut: expected 1 or 2"), "{e}");
    let text = penelope_scene(0.05).replace("unfold = 0 ", "unfold = 4 ");
    let e = parse(&text).unwrap_err();
    assert!(
        e.contains("unfold: panel 'penelope.front': edge 4 is curved"),
        "{e}"
    );
}

#[test]
fn dress_form_measurements_size_the_form_and_bad_ones_are_errors() {
    use muslin_core::shapes::girth_at;
    let scene = |m: &str| {
        format!("[[object]]\nbuiltin = \"dress_form\"\nmeasurements = {{ {m} }}\n\n[[piece]]\nrectangle = [0.2, 0.2]\nspacing = 0.05\nposition = [0.0, 2.0, 0.0]\n")
    };
    let s = parse(&scene("waist = 0.788, waist_height = 1.075")).unwrap();
    let form = &s.builder.objects[0].1;
    let g = girth_at(form, 1.075);
    assert!((g - 0.788).abs() < 0.01, "waist girth {g}");
    let e = parse(&scene("waist = 1.2")).unwrap_err();
    assert!(
        e.starts_with("scene.toml:1: object[0]") && e.contains("smaller than the bust"),
        "{e}"
    );
    let e = parse(&scene("standard = \"EU99\"")).unwrap_err();
    assert!(e.contains("EU34, EU36"), "{e}");
    let e = parse(&scene("hip = -1")).unwrap_err();
    assert!(e.contains("measurements.hip must be from"), "{e}");
}
