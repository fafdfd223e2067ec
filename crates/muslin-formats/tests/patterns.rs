//! Pattern readers on the real files of shared/assets/patterns (GarmentCode,
//! GarmentCodeData, FreeSewing) and on small DXF-AAMA files made from the
//! standard's structure; error paths name the file and the line or element.

use std::path::{Path, PathBuf};

use muslin_core::pattern::{Curve, Pattern};
use muslin_formats::{parse_dxf_aama, parse_garmentcode, parse_svg, read_pattern, FormatError};

fn shared(relative: &str) -> PathBuf {
    let path =
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared")).join(relative);
    assert!(
        path.exists(),
        "test asset missing: looked for {} (shared/ beside the project root)",
        path.display()
    );
    path
}

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/patterns")).join(name)
}

fn read(path: &Path) -> Pattern {
    read_pattern(path).unwrap_or_else(|e| panic!("{e}"))
}

/// Every panel closed, and its 1 cm contour a simple polygon.
fn check_contours(pattern: &Pattern, file: &str) {
    pattern.validate().unwrap_or_else(|e| panic!("{file}: {e}"));
    for panel in &pattern.panels {
        let contour = panel.contour(0.01);
        contour
            .validate()
            .unwrap_or_else(|e| panic!("{file}: panel '{}': {e}", panel.name));
        let ranges = panel.edge_ranges(0.01);
        assert_eq!(ranges.len(), panel.edges.len());
        assert_eq!(ranges.last().map(|r| r.end), Some(contour.outer.len()));
        assert!(
            ranges.windows(2).all(|w| w[0].end == w[1].start),
            "{file}: ranges not contiguous"
        );
        // Consecutive contour points are at most 1 cm apart.
        let n = contour.outer.len();
        for i in 0..n {
            let gap = (contour.outer[(i + 1) % n] - contour.outer[i]).length();
            assert!(gap <= 0.01 + 1e-12, "{file}: '{}' gap {gap}", panel.name);
        }
    }
}

fn garmentcode_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = Vec::new();
    for name in ["shirt_mean", "hoody_mean", "dress_pencil", "js_mean_all"] {
        files.push(shared(&format!(
            "assets/patterns/garmentcode/{name}_specification.json"
        )));
    }
    files
}

fn garmentcodedata_files() -> Vec<PathBuf> {
    let dir = shared("assets/patterns/garmentcodedata");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|d| {
            let name = d.file_name().unwrap().to_string_lossy().into_owned();
            d.join(format!("{name}_specification.json"))
        })
        .collect();
    files.sort();
    files
}

/// Stitch and panel counts straight from the JSON, for comparison.
fn json_counts(path: &Path) -> (usize, usize) {
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    (
        value["pattern"]["panels"].as_object().unwrap().len(),
        value["pattern"]["stitches"].as_array().unwrap().len(),
    )
}

#[test]
fn garmentcode_patterns_parse_closed_with_their_stitches() {
    for path in garmentcode_files() {
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let pattern = read(&path);
        let (panels, stitches) = json_counts(&path);
        assert_eq!(pattern.panels.len(), panels, "{file}");
        assert_eq!(pattern.stitches.len(), stitches, "{file}");
        check_contours(&pattern, &file);
        let area = pattern.total_area();
        assert!((0.4..4.0).contains(&area), "{file}: total area {area} m²");
        for panel in &pattern.panels {
            assert!(panel.placement.is_some(), "{file}: {}", panel.name);
        }
    }
}

#[test]
fn garmentcode_shirt_is_in_metres_and_placed() {
    let pattern = read(&shared(
        "assets/patterns/garmentcode/shirt_mean_specification.json",
    ));
    assert_eq!(pattern.name, "shirt_mean");
    let area = pattern.total_area();
    assert!((0.5..3.0).contains(&area), "shirt area {area} m²");
    let back = &pattern.panels[pattern.panel_index("left_btorso").unwrap()];
    // Vertex 1 is (0, 40.58043003350011) cm.
    assert!((back.edges[1].start.y - 0.4058043003350011).abs() < 1e-12);
    // Translation (0, 94.66, −20) cm.
    let placement = back.placement.unwrap();
    assert!((placement.position.y - 0.9466024668570651).abs() < 1e-12);
    assert!((placement.position.z + 0.2).abs() < 1e-12);
    // Edge 1 is a quadratic with relative control (0.15, −0.1).
    let e = &back.edges[1];
    let d = e.end - e.start;
    let expected = e.start + d * 0.15 + d.perp() * -0.1;
    match e.curve {
        Curve::Quadratic { control } => assert!((control - expected).length() < 1e-12),
        other => panic!("expected a quadratic, found {other:?}"),
    }
    // The panel with a −50.483° z rotation keeps it.
    let rotated = pattern
        .panels
        .iter()
        .find(|p| {
            let (axis, angle) = p.placement.unwrap().rotation.to_axis_angle();
            (angle.to_degrees() - 50.483).abs() < 1e-6 && axis.z.abs() > 0.999
        })
        .expect("a panel rotated 50.483° about z");
    assert!(!rotated.name.is_empty());
}

#[test]
fn garmentcode_right_wrong_and_circle_edges_are_read() {
    let mut right_wrong = 0;
    let mut arcs = 0;
    for path in garmentcode_files()
        .into_iter()
        .chain(garmentcodedata_files())
    {
        let pattern = read(&path);
        right_wrong += pattern.stitches.iter().filter(|s| s.right_wrong).count();
        for panel in &pattern.panels {
            for e in &panel.edges {
                if let Curve::Arc { center, radius, .. } = e.curve {
                    arcs += 1;
                    let rs = (e.start - center).length();
                    let re = (e.end - center).length();
                    assert!(
                        (rs - radius).abs() < 1e-6 * radius.max(1.0),
                        "{}",
                        panel.name
                    );
                    assert!(
                        (re - radius).abs() < 1e-6 * radius.max(1.0),
                        "{}",
                        panel.name
                    );
                }
            }
        }
    }
    assert_eq!(right_wrong, 10);
    assert_eq!(arcs, 202);
}

#[test]
fn all_garmentcodedata_samples_parse() {
    let files = garmentcodedata_files();
    assert_eq!(files.len(), 30);
    for path in files {
        let file = path.file_name().unwrap().to_string_lossy().into_owned();
        let pattern = read(&path);
        let (panels, stitches) = json_counts(&path);
        assert_eq!(pattern.panels.len(), panels, "{file}");
        assert_eq!(pattern.stitches.len(), stitches, "{file}");
        check_contours(&pattern, &file);
        let area = pattern.total_area();
        assert!((0.1..6.0).contains(&area), "{file}: total area {area} m²");
    }
}

/// (file, expected parts, each part's plausible size range in metres for
/// its longer bounding-box side).
#[test]
fn freesewing_svgs_give_their_parts() {
    let expected: [(&str, &[&str]); 5] = [
        (
            "aaron_cisMaleAdult40_outline.svg",
            &[
                "aaron.front",
                "aaron.back",
                "aaron.armBinding",
                "aaron.neckBinding",
            ],
        ),
        (
            "bella_cisFemaleAdult36_outline.svg",
            &["bella.back", "bella.frontSideDart", "bella.sleeve"],
        ),
        (
            "penelope_cisFemaleAdult36_outline.svg",
            &["penelope.back", "penelope.front", "penelope.waistband"],
        ),
        (
            "simon_cisMaleAdult40_outline.svg",
            &[
                "simon.back",
                "simon.collar",
                "simon.collarStand",
                "simon.cuff",
                "simon.frontRight",
                "simon.frontLeft",
                "simon.sleeve",
                "simon.sleevePlacketOverlap",
                "simon.sleevePlacketUnderlap",
                "simon.yoke",
            ],
        ),
        (
            "teagan_cisFemaleAdult36_outline.svg",
            &["teagan.front", "teagan.back", "teagan.sleeve"],
        ),
    ];
    for (file, parts) in expected {
        let pattern = read(&shared(&format!("assets/patterns/freesewing/{file}")));
        let names: Vec<&str> = pattern.panels.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, parts, "{file}");
        check_contours(&pattern, file);
        for panel in &pattern.panels {
            let contour = panel.contour(0.005);
            let max = contour
                .outer
                .iter()
                .fold(glam::DVec2::ZERO, |m, p| m.max(*p));
            let min = contour
                .outer
                .iter()
                .fold(glam::DVec2::splat(f64::INFINITY), |m, p| m.min(*p));
            assert!(
                min.length() < 1e-9,
                "{file}: {} not at the origin",
                panel.name
            );
            let long = max.max_element();
            assert!(
                (0.1..1.0).contains(&long),
                "{file}: {} is {long} m long",
                panel.name
            );
            for (i, e) in panel.edges.iter().enumerate() {
                assert_eq!(
                    e.label.as_deref(),
                    Some(format!("{}:{i}", panel.name).as_str())
                );
            }
        }
    }
}

#[test]
fn penelope_skirt_panels_have_skirt_sizes() {
    let pattern = read(&shared(
        "assets/patterns/freesewing/penelope_cisFemaleAdult36_outline.svg",
    ));
    let front = &pattern.panels[pattern.panel_index("penelope.front").unwrap()];
    // 256.62 mm wide, 635.46 + 15.51 mm high (the waist curves up).
    let c = front.contour(0.002);
    let max = c.outer.iter().fold(glam::DVec2::ZERO, |m, p| m.max(*p));
    assert!((max.x - 0.25662).abs() < 1e-6, "{max}");
    assert!((0.3..0.7).contains(&max.y), "{max}");
    assert!((0.1..0.2).contains(&front.area()), "{}", front.area());
    // The hem line (an open path) is counted, not a panel.
    assert_eq!(pattern.ignored.get("open paths (internal lines)"), 2);
    // Its first edge is the centre-front line, drawn downwards from (0, 0):
    // in the panel plane (v up) it runs down from the top.
    let e0 = &front.edges[0];
    assert!((e0.end - e0.start).y < 0.0);
    assert!(((e0.end - e0.start).length() - 0.63546).abs() < 1e-9);
}

#[test]
fn simon_back_dart_is_a_hole() {
    let pattern = read(&shared(
        "assets/patterns/freesewing/simon_cisMaleAdult40_outline.svg",
    ));
    let back = &pattern.panels[pattern.panel_index("simon.back").unwrap()];
    assert_eq!(back.holes.len(), 1);
    assert_eq!(back.holes[0].len(), 4);
    assert_eq!(
        back.holes[0][0].label.as_deref(),
        Some("simon.back:hole0:0")
    );
    // The collar's fold line is open: counted.
    assert_eq!(pattern.ignored.get("open paths (internal lines)"), 1);
}

#[test]
fn svg_units_transforms_and_shapes() {
    // 100 × 100 user units on a 10 cm sheet: 1 unit = 1 mm.
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="10cm" height="10cm" viewBox="0 0 100 100">
  <g id="front" transform="translate(10 0)">
    <rect x="0" y="0" width="40" height="20" transform="scale(2)"/>
  </g>
  <polygon id="tri" points="0,0 50,0 0,50" transform="translate(0 60)"/>
  <path id="round" d="M 0 0 A 25 25 0 0 1 50 0 A 25 25 0 0 1 0 0 Z" transform="translate(100 30)"/>
  <path id="rel" d="m 0 0 h 30 v 30 c 0 10 -30 10 -30 0 s 0 -10 0 -10 q -5 -5 0 -10 t 0 -10 z" transform="translate(200 0)"/>
  <path id="ellipse" d="M 0 0 A 40 20 0 1 0 80 0 A 40 20 0 1 0 0 0" transform="translate(100 100) rotate(30)"/>
  <circle cx="5" cy="5" r="2"/>
</svg>"#;
    let pattern = parse_svg(svg, Path::new("shapes.svg")).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<&str> = pattern.panels.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["front", "tri", "round", "rel", "ellipse"]);
    check_contours(&pattern, "shapes.svg");
    let front = &pattern.panels[0];
    assert!(
        (front.area() - 0.08 * 0.04).abs() < 1e-12,
        "{}",
        front.area()
    );
    let tri = &pattern.panels[1];
    assert!((tri.area() - 0.5 * 0.05 * 0.05).abs() < 1e-12);
    // Two half-circle arcs of radius 25 mm: exact circle.
    let round = &pattern.panels[2];
    assert_eq!(round.edges.len(), 2);
    assert!(matches!(round.edges[0].curve, Curve::Arc { .. }));
    let r = 0.025;
    assert!((round.area() - std::f64::consts::PI * r * r).abs() < 1e-10);
    assert!((round.perimeter() - std::f64::consts::TAU * r).abs() < 1e-12);
    // Elliptical arcs become cubic quarters: area within 0.1 % of π a b.
    let ellipse = &pattern.panels[4];
    assert!(ellipse
        .edges
        .iter()
        .all(|e| matches!(e.curve, Curve::Cubic { .. })));
    let exact = std::f64::consts::PI * 0.04 * 0.02;
    assert!(
        (ellipse.area() / exact - 1.0).abs() < 1e-3,
        "{}",
        ellipse.area()
    );
    assert_eq!(pattern.ignored.get("circles and ellipses"), 1);
}

#[test]
fn svg_px_and_inch_units() {
    let px = r#"<svg xmlns="http://www.w3.org/2000/svg" width="96" height="96"><rect width="96" height="48"/></svg>"#;
    let p = parse_svg(px, Path::new("px.svg")).unwrap();
    assert!((p.panels[0].area() - 0.0254 * 0.0127).abs() < 1e-12);
    let inch = r#"<svg xmlns="http://www.w3.org/2000/svg" width="2in" height="1in" viewBox="0 0 200 100"><rect width="100" height="100"/></svg>"#;
    let p = parse_svg(inch, Path::new("in.svg")).unwrap();
    assert!((p.panels[0].area() - 0.0254 * 0.0254).abs() < 1e-12);
}

#[test]
fn dxf_minimal_piece_from_the_format_notes() {
    let pattern = read(&shared("formats/minimal_piece.dxf"));
    assert_eq!(pattern.name, "DEMO");
    assert_eq!(pattern.panels.len(), 1);
    let piece = &pattern.panels[0];
    assert_eq!(piece.name, "DEMO_RECT");
    assert_eq!(piece.edges.len(), 4);
    assert!((piece.area() - 0.06).abs() < 1e-12);
    assert!(piece.is_counter_clockwise());
    assert_eq!(piece.notches.len(), 1);
    assert_eq!(piece.notches[0].edge, Some(1));
    assert!((piece.notches[0].depth - 0.006).abs() < 1e-12);
    let grain = piece.grain_line.unwrap();
    assert!((grain[1] - grain[0] - glam::DVec2::new(0.0, 0.2)).length() < 1e-12);
    assert_eq!(pattern.ignored.get("layer 2 turn points"), 4);
    assert!(piece.attributes.contains(&("quantity".into(), "1".into())));
}

#[test]
fn dxf_two_pieces_one_size_internal_lines_counted() {
    let pattern = read(&data("two_pieces.dxf"));
    assert_eq!(pattern.name, "TWO_PIECES");
    let names: Vec<&str> = pattern.panels.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["FRONT", "BACK"]);
    check_contours(&pattern, "two_pieces.dxf");
    // FRONT: a chain of 4 open segments, clockwise, one duplicate vertex and
    // one mid-edge vertex: 5 distinct vertices, turned counter-clockwise.
    let front = &pattern.panels[0];
    assert_eq!(front.edges.len(), 5);
    assert!(front.is_counter_clockwise());
    assert!((front.area() - 0.25 * 0.4).abs() < 1e-12);
    assert_eq!(front.notches.len(), 1);
    assert!((front.notches[0].depth - 0.003998).abs() < 1e-12);
    assert!((front.notches[0].width - 0.003).abs() < 1e-12);
    assert!(front.notches[0].edge.is_some());
    assert!(front
        .attributes
        .contains(&("category".into(), "BODY".into())));
    // BACK: the half against the mirror line unfolded: 2 × (200 × 300) mm
    // plus two segments of circle (bulge tan(22.5°) = a 90° arc each side).
    let back = &pattern.panels[1];
    assert_eq!(back.fold_lines.len(), 1);
    assert_eq!(back.edges.len(), 8);
    let arcs = back
        .edges
        .iter()
        .filter(|e| matches!(e.curve, Curve::Arc { .. }))
        .count();
    assert_eq!(arcs, 2);
    let chord: f64 = 0.1;
    let radius = chord / 2f64.sqrt();
    let segment = radius * radius * (std::f64::consts::FRAC_PI_2 - 1.0) / 2.0;
    let exact = 0.4 * 0.3 + 2.0 * segment;
    assert!(
        (back.area() - exact).abs() < 1e-12,
        "{} vs {exact}",
        back.area()
    );
    // Ignored and counted: the L size, internal lines, turn points, drill hole.
    assert_eq!(pattern.ignored.get("blocks of other sizes"), 1);
    assert_eq!(pattern.ignored.get("layer 8 internal lines"), 3);
    assert_eq!(pattern.ignored.get("layer 2 turn points"), 4);
    assert_eq!(pattern.ignored.get("layer 13 drill holes"), 1);
    assert!(pattern.warnings.is_empty(), "{:?}", pattern.warnings);
}

#[test]
fn dxf_other_size_can_be_chosen() {
    let text = std::fs::read_to_string(data("two_pieces.dxf")).unwrap();
    let pattern = parse_dxf_aama(&text, Path::new("two_pieces.dxf"), Some("L")).unwrap();
    assert_eq!(pattern.panels.len(), 1);
    assert!((pattern.panels[0].area() - 0.26 * 0.4).abs() < 1e-12);
    let err = parse_dxf_aama(&text, Path::new("two_pieces.dxf"), Some("XL")).unwrap_err();
    assert!(err.to_string().contains("no piece of size 'XL'"), "{err}");
}

// ---- error paths --------------------------------------------------------

fn expect_error(result: Result<Pattern, FormatError>, file: &str, location: &str, words: &[&str]) {
    let err = match result {
        Ok(_) => panic!("{file}: expected an error"),
        Err(e) => e.to_string(),
    };
    assert!(err.starts_with(&format!("{file}:{location}")), "{err}");
    for w in words {
        assert!(err.contains(w), "'{w}' not in: {err}");
    }
}

const GC_MINI: &str = r#"{
  "pattern": {
    "panels": {
      "front": {
        "translation": [0, 100, 20], "rotation": [0, 0, 0],
        "vertices": [[0, 0], [50, 0], [50, 60], [0, 60]],
        "edges": [
          {"endpoints": [0, 1]},
          {"endpoints": [1, 2], "curvature": {"type": "circle", "params": [40, 0, 1]}},
          {"endpoints": [2, 3], "curvature": [0.5, 0.2]},
          {"endpoints": [3, 0]}
        ]
      },
      "back": {
        "translation": [0, 100, -20], "rotation": [0, 180, 0],
        "vertices": [[0, 0], [50, 0], [50, 60], [0, 60]],
        "edges": [{"endpoints": [0, 1]}, {"endpoints": [1, 2]}, {"endpoints": [2, 3]}, {"endpoints": [3, 0]}]
      }
    },
    "stitches": [
      [{"panel": "front", "edge": 3}, {"panel": "back", "edge": 1}],
      [{"panel": "front", "edge": 1}, {"panel": "back", "edge": 3}, "right_wrong"]
    ]
  },
  "properties": {"curvature_coords": "relative", "units_in_meter": 100}
}"#;

#[test]
fn garmentcode_small_file_reads() {
    let p = parse_garmentcode(GC_MINI, Path::new("mini.json")).unwrap();
    assert_eq!(p.panels.len(), 2);
    assert_eq!(p.panels[0].name, "front");
    assert!(p.stitches[1].right_wrong && !p.stitches[0].right_wrong);
    assert_eq!(p.stitches[0].name, "front:3/back:1");
    check_contours(&p, "mini.json");
}

#[test]
fn garmentcode_stitch_to_a_missing_panel() {
    let text = GC_MINI.replace(
        r#"{"panel": "back", "edge": 1}"#,
        r#"{"panel": "sleeve", "edge": 1}"#,
    );
    expect_error(
        parse_garmentcode(&text, Path::new("bad.json")),
        "bad.json",
        "stitch 0",
        &["panel 'sleeve' does not exist", "front, back"],
    );
}

#[test]
fn garmentcode_stitch_to_a_missing_edge() {
    let text = GC_MINI.replace(
        r#"{"panel": "back", "edge": 3}"#,
        r#"{"panel": "back", "edge": 9}"#,
    );
    expect_error(
        parse_garmentcode(&text, Path::new("bad.json")),
        "bad.json",
        "stitch 1",
        &["panel 'back' has 4 edges", "edge 9 does not exist"],
    );
}

#[test]
fn garmentcode_unterminated_json() {
    let text = &GC_MINI[..GC_MINI.len() / 2];
    let lines = text.lines().count();
    expect_error(
        parse_garmentcode(text, Path::new("cut.json")),
        "cut.json",
        &format!("{lines}:"),
        &["unterminated JSON"],
    );
}

#[test]
fn garmentcode_wrong_type() {
    let text = GC_MINI.replace("[50, 60], [0, 60]]", "[50, \"sixty\"], [0, 60]]");
    expect_error(
        parse_garmentcode(&text, Path::new("type.json")),
        "type.json",
        "6:",
        &["invalid type", "string \"sixty\"", "column"],
    );
}

#[test]
fn garmentcode_bad_curvature_and_endpoint() {
    let text = GC_MINI.replace("\"type\": \"circle\"", "\"type\": \"spiral\"");
    expect_error(
        parse_garmentcode(&text, Path::new("c.json")),
        "c.json",
        "panel 'front' edge 1",
        &["unknown curvature type 'spiral'"],
    );
    let text = GC_MINI.replace("{\"endpoints\": [3, 0]}\n", "{\"endpoints\": [3, 7]}\n");
    expect_error(
        parse_garmentcode(&text, Path::new("e.json")),
        "e.json",
        "panel 'front' edge 3",
        &["endpoint 7 does not exist", "4 vertices"],
    );
}

#[test]
fn garmentcode_open_loop() {
    let text = GC_MINI.replace("{\"endpoints\": [3, 0]}\n", "{\"endpoints\": [3, 1]}\n");
    expect_error(
        parse_garmentcode(&text, Path::new("open.json")),
        "open.json",
        " ",
        &["panel 'front'", "outline is open", "edge 3"],
    );
}

const SVG_HEAD: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">"#;

#[test]
fn svg_open_outline() {
    let svg = format!("{SVG_HEAD}\n<g id=\"front\">\n<path id=\"cut\" d=\"M 0 0 L 50 0 L 50 50 L 0 40\"/>\n</g>\n</svg>");
    expect_error(
        parse_svg(&svg, Path::new("open.svg")),
        "open.svg",
        "3:",
        &["<path id=\"cut\">", "open outline", "40.00 mm"],
    );
}

#[test]
fn svg_unsupported_units() {
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100%" height="100%" viewBox="0 0 10 10"><rect width="5" height="5"/></svg>"#;
    expect_error(
        parse_svg(svg, Path::new("units.svg")),
        "units.svg",
        "1:",
        &["unsupported unit", "width=\"100%\"", "mm, cm, in"],
    );
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="12em" height="10mm"><rect width="5" height="5"/></svg>"#;
    expect_error(
        parse_svg(svg, Path::new("em.svg")),
        "em.svg",
        "1:",
        &["12em"],
    );
}

#[test]
fn svg_malformed_path_data() {
    let svg = format!("{SVG_HEAD}\n\n<path id=\"p\" d=\"M 0 0 L 10 x Z\"/>\n</svg>");
    // 'x' stands where the y of L belongs: a malformed number, not a command.
    expect_error(
        parse_svg(&svg, Path::new("bad.svg")),
        "bad.svg",
        "3:",
        &["<path id=\"p\">", "malformed path data", "character"],
    );
    let svg = format!("{SVG_HEAD}\n<path id=\"q\" d=\"M 0 0 L 10\"/>\n</svg>");
    expect_error(
        parse_svg(&svg, Path::new("short.svg")),
        "short.svg",
        "2:",
        &["<path id=\"q\">", "malformed path data"],
    );
}

#[test]
fn svg_unknown_path_command() {
    let svg = format!("{SVG_HEAD}\n<path id=\"p\" d=\"M 0 0 L 10 0 X 10 10 Z\"/>\n</svg>");
    expect_error(
        parse_svg(&svg, Path::new("cmd.svg")),
        "cmd.svg",
        "2:",
        &["unknown path command 'X'", "character 14"],
    );
}

#[test]
fn svg_use_of_an_outline_and_bad_xml() {
    let svg = format!(
        "{SVG_HEAD}\n<defs><path id=\"piece\" d=\"M 0 0 H 10 V 10 Z\"/></defs>\n<use href=\"#piece\"/>\n</svg>"
    );
    expect_error(
        parse_svg(&svg, Path::new("use.svg")),
        "use.svg",
        "3:",
        &["<use>", "not supported"],
    );
    expect_error(
        parse_svg("<svg>\n<g>\n</svg>", Path::new("xml.svg")),
        "xml.svg",
        "3:",
        &["invalid XML"],
    );
}

fn two_pieces() -> String {
    std::fs::read_to_string(data("two_pieces.dxf")).unwrap()
}

#[test]
fn dxf_truncated_file() {
    let text = two_pieces();
    let lines: Vec<&str> = text.lines().collect();
    // Cut in the middle of the BLOCKS section, after a value line.
    let cut = lines[..400].join("\n");
    expect_error(
        parse_dxf_aama(&cut, Path::new("cut.dxf"), None),
        "cut.dxf",
        "",
        &["truncated"],
    );
    // Cut after a group code: the value is missing.
    let cut = lines[..401].join("\n");
    expect_error(
        parse_dxf_aama(&cut, Path::new("cut.dxf"), None),
        "cut.dxf",
        "401:",
        &["no value line", "truncated"],
    );
}

#[test]
fn dxf_block_without_boundary() {
    let text = std::fs::read_to_string(shared("formats/minimal_piece.dxf")).unwrap();
    // Move the boundary polyline and its vertices to layer 14 (sew line).
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let start = lines.iter().position(|l| l == "POLYLINE").unwrap();
    let end = lines.iter().position(|l| l == "SEQEND").unwrap();
    for i in start..end + 3 {
        if lines[i].trim() == "8" {
            lines[i + 1] = "14".into();
        }
    }
    let block_line = lines.iter().position(|l| l == "BLOCK").unwrap();
    expect_error(
        parse_dxf_aama(&lines.join("\n"), Path::new("noboundary.dxf"), None),
        "noboundary.dxf",
        &format!("{block_line}:"),
        &["block 'DEMO_RECT_M'", "no boundary", "layer 1"],
    );
}

#[test]
fn dxf_bad_group_code() {
    let text = std::fs::read_to_string(shared("formats/minimal_piece.dxf")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[20] = "1O"; // a letter O for a zero, on a code line
    expect_error(
        parse_dxf_aama(&lines.join("\n"), Path::new("code.dxf"), None),
        "code.dxf",
        "21:",
        &["expected an integer group code", "'1O'"],
    );
}

#[test]
fn dxf_bad_number_and_open_boundary() {
    let text = std::fs::read_to_string(shared("formats/minimal_piece.dxf")).unwrap();
    let bad = text.replacen("200.0\n", "2OO.0\n", 1);
    let line = bad.lines().position(|l| l == "2OO.0").unwrap() + 1;
    expect_error(
        parse_dxf_aama(&bad, Path::new("num.dxf"), None),
        "num.dxf",
        &format!("{line}:"),
        &["expects a number", "'2OO.0'"],
    );
    // Clear the closed flag (70 = 1 → 0) of the boundary.
    let open = text.replacen(" 70\n1\n  0\nVERTEX", " 70\n0\n  0\nVERTEX", 1);
    assert_ne!(open, text);
    expect_error(
        parse_dxf_aama(&open, Path::new("open.dxf"), None),
        "open.dxf",
        "",
        &["block 'DEMO_RECT_M'", "open", "not flagged closed"],
    );
}

#[test]
fn unknown_extension_is_an_error() {
    let err = read_pattern(Path::new("pattern.pdf"))
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("pattern.pdf: unknown pattern format '.pdf'"),
        "{err}"
    );
}

#[test]
fn svg_rounded_rect_and_nonuniform_scale() {
    // 40 × 20 mm with 5 mm corner radii: area w h − (4 − π) r².
    let svg = format!(
        "{SVG_HEAD}<rect id=\"r\" width=\"40\" height=\"20\" rx=\"5\"/>\
         <path id=\"c\" transform=\"translate(0 50) scale(2 1)\" d=\"M 0 0 A 10 10 0 0 0 20 0 A 10 10 0 0 0 0 0 Z\"/></svg>"
    );
    let p = parse_svg(&svg, Path::new("round.svg")).unwrap_or_else(|e| panic!("{e}"));
    check_contours(&p, "round.svg");
    let exact = 0.04 * 0.02 - (4.0 - std::f64::consts::PI) * 0.005 * 0.005;
    assert!(
        (p.panels[0].area() - exact).abs() < 1e-12,
        "{}",
        p.panels[0].area()
    );
    assert_eq!(p.panels[0].edges.len(), 8);
    // A circle stretched 2 × 1 is an ellipse of cubic quarters.
    let c = &p.panels[1];
    assert_eq!(c.edges.len(), 4);
    let exact = std::f64::consts::PI * 0.02 * 0.01;
    assert!((c.area() / exact - 1.0).abs() < 1e-3, "{}", c.area());
}
