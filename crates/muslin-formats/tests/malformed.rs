//! The malformed-input corpus (tests/data/malformed/): one test per file.
//!
//! Broken files must give an error naming the file, the line or element, and
//! what was expected; messy files that a reader can use (duplicate vertices,
//! open meshes, inconsistent winding, degenerate faces, CRLF, a BOM) must be
//! read, with what was repaired counted in the `ImportReport`. errors.rs
//! covers the simpler cases from memory; this file covers files on disk, the
//! scene TOML, numbers at the edges of f64, and the regressions found by
//! fuzzing (docs/fuzzing.md), named `regression_<format>_<symptom>`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use muslin_formats::{
    read_scene, read_solid, FormatError, ImportOptions, ImportReport, LengthUnit, UpAxis,
};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/malformed")
        .join(name)
}

fn z_up() -> ImportOptions {
    ImportOptions::new(LengthUnit::Metre, UpAxis::PosZ)
}

/// Reads a corpus file that must fail; returns the message after checking it
/// starts with the file's path and `at` (":12", ":face 0" or "" for the whole
/// file).
fn solid_error_with(name: &str, opts: &ImportOptions, at: &str) -> String {
    let path = data(name);
    match read_solid(&path, opts) {
        Ok((mesh, _)) => panic!(
            "{name}: expected an error, read {} triangles",
            mesh.triangles.len()
        ),
        Err(e) => {
            assert!(matches!(e, FormatError::Parse { .. }), "{e}");
            let message = e.to_string();
            let prefix = format!("{}{at}: ", path.display());
            assert!(
                message.starts_with(&prefix),
                "expected '{prefix}' at the start of: {message}"
            );
            message[prefix.len()..].to_string()
        }
    }
}

fn solid_error(name: &str, at: &str) -> String {
    solid_error_with(name, &ImportOptions::default(), at)
}

fn solid_ok(name: &str) -> ImportReport {
    match read_solid(&data(name), &ImportOptions::default()) {
        Ok((mesh, report)) => {
            assert!(mesh.positions.iter().all(|p| p.is_finite()), "{name}");
            assert_eq!(report.triangles, mesh.triangles.len(), "{name}");
            report
        }
        Err(e) => panic!("{name}: expected to be read, got: {e}"),
    }
}

fn scene_error(name: &str, at: &str) -> String {
    let path = data(name);
    match read_scene(&path) {
        Ok(_) => panic!("{name}: expected an error"),
        Err(e) => {
            let message = e.to_string();
            let prefix = format!("{}{at}: ", path.display());
            assert!(
                message.starts_with(&prefix),
                "expected '{prefix}' at the start of: {message}"
            );
            message[prefix.len()..].to_string()
        }
    }
}

fn assert_says(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "'{part}' missing from: {message}");
    }
}

/// Runs `f` and checks it returned within `limit` (a hang regression).
fn within<T>(limit: Duration, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let value = f();
    let took = start.elapsed();
    assert!(took < limit, "took {took:?}, expected under {limit:?}");
    value
}

// ---- OBJ ----

#[test]
fn obj_truncated_mid_record() {
    let m = solid_error("truncated_mid_record.obj", ":5");
    assert_eq!(m, "expected 3 coordinates after 'v', found 1");
}

#[test]
fn obj_exponent_past_f64() {
    let m = solid_error("huge_exponent.obj", ":2");
    assert_eq!(m, "expected a finite x coordinate, found '1e400'");
}

#[test]
fn obj_forward_reference_past_the_last_vertex() {
    // Forward references are tolerated, but checked against the final count.
    let m = solid_error("forward_reference_past_end.obj", ":1");
    assert_says(&m, &["expected a vertex index from 1 to 3", "found 5"]);
}

#[test]
fn obj_relative_index_past_u32() {
    let m = solid_error("index_past_u32.obj", ":5");
    assert_says(
        &m,
        &["relative vertex index from -1 to -3", "found -4294967296"],
    );
}

#[test]
fn obj_control_bytes_only() {
    // Valid UTF-8 but no records: the whole file is at fault.
    let m = solid_error("control_bytes.obj", "");
    assert_says(
        &m,
        &["expected at least one face", "found none (0 vertices)"],
    );
}

#[test]
fn obj_utf16_text() {
    let m = solid_error("utf16.obj", ":1");
    assert_says(&m, &["expected UTF-8 text", "byte 0xff at column 1"]);
}

#[test]
fn obj_messy_but_usable_is_read_and_reported() {
    // BOM, CRLF, vt/vn corners, a quad, a pentagon on a continued line, a
    // duplicate vertex, a zero-area face, a repeated-vertex face, a face
    // wound against its neighbours, an open surface.
    let report = solid_ok("messy_ok.obj");
    let expected = ImportReport {
        vertices: 7,
        faces_read: 5,
        triangles: 6,
        polygons_triangulated: 1,
        quads_split: 1,
        degenerate_dropped: 2,
        vertices_welded: 0,
        boundary_edges: 3,
    };
    assert_eq!(report, expected);
}

#[test]
fn regression_obj_huge_extent_reported_as_all_degenerate() {
    // Symptom: a triangle plus one vertex at 1e200 m was rejected as "found
    // all 1 degenerate". Cause: the degenerate-area threshold (1e-9 · diag)²
    // overflowed to infinity. Now: the extent itself is the error.
    let m = solid_error("huge_extent.obj", "");
    assert_says(
        &m,
        &[
            "expected an object less than 1e160 m across",
            "diagonal of inf m",
        ],
    );
}

#[test]
fn regression_obj_rotation_to_y_up_overflows_to_nan() {
    // Symptom: with `up = z`, a vertex at 1.7e308 became NaN in the rotation
    // and was returned in the mesh when no triangle used it. Now: an error
    // at that vertex.
    let m = solid_error_with("near_f64_limit.obj", &z_up(), ":vertex 3");
    assert_says(
        &m,
        &["expected coordinates that stay finite in metres", "NaN"],
    );
    // +Y up: no rotation, but the extent overflows.
    let m = solid_error("near_f64_limit.obj", "");
    assert_says(&m, &["less than 1e160 m across"]);
}

// ---- STL ----

#[test]
fn stl_ascii_exponent_past_f64() {
    let m = solid_error("ascii_huge_exponent.stl", ":5");
    assert_says(
        &m,
        &[
            "expected a finite z coordinate, found '1e400'",
            "read as ASCII STL",
        ],
    );
}

#[test]
fn stl_ascii_facet_without_outer_loop() {
    let m = solid_error("ascii_missing_outer_loop.stl", ":3");
    assert_eq!(m, "expected 'outer loop', found 'vertex'");
}

#[test]
fn stl_binary_garbage() {
    let m = solid_error("binary_garbage.stl", ":byte 80");
    assert_says(
        &m,
        &[
            "binary STL declares 182829211 triangles",
            "found 300 bytes (truncated, or not an STL file)",
        ],
    );
}

#[test]
fn stl_binary_all_degenerate() {
    let m = solid_error("binary_all_degenerate.stl", "");
    assert_says(
        &m,
        &[
            "expected at least one non-degenerate triangle",
            "all 2 degenerate",
        ],
    );
}

#[test]
fn stl_binary_whose_header_says_solid_is_read_as_binary() {
    let report = solid_ok("binary_header_says_solid.stl");
    assert_eq!(
        (report.triangles, report.vertices, report.vertices_welded),
        (2, 4, 2)
    );
    assert_eq!(report.boundary_edges, 4, "two triangles sharing one edge");
}

#[test]
fn stl_ascii_messy_but_usable_is_read_and_reported() {
    // Mixed-case keywords, CRLF, no `endsolid`, a facet wound the other way,
    // a zero-area facet and a duplicate facet.
    let report = solid_ok("ascii_messy_ok.stl");
    let expected = ImportReport {
        vertices: 5,
        faces_read: 4,
        triangles: 3,
        polygons_triangulated: 0,
        quads_split: 0,
        degenerate_dropped: 1,
        vertices_welded: 7,
        boundary_edges: 2,
    };
    assert_eq!(report, expected);
}

// ---- PLY ----

#[test]
fn regression_ply_element_without_properties_hangs() {
    // Symptom: `element nothing 18446744073709551615` with no properties
    // looped over 2^64 empty entries (found by fuzzing). Cause: the body
    // reader iterated over every declared entry even when an entry holds no
    // bytes. Now: such an element is skipped, and the file reads.
    let report = within(Duration::from_secs(2), || {
        solid_ok("element_without_properties.ply")
    });
    assert_eq!(report.triangles, 1);
}

#[test]
fn ply_huge_list_count() {
    // A list length of 255 with three indices in the file: the reader stops
    // at the end of the data instead of trusting the count.
    let m = within(Duration::from_secs(2), || {
        solid_error("huge_list_count.ply", ":face 0")
    });
    assert_says(
        &m,
        &[
            "expected 4 bytes for property 'vertex_indices'",
            "found end of file",
        ],
    );
}

#[test]
fn ply_vertex_count_larger_than_the_data() {
    // The face line is read as the fourth vertex; the face then runs out.
    let m = solid_error("vertex_count_too_large.ply", ":13");
    assert_eq!(
        m,
        "face 0: expected a value for property 'vertex_indices', found end of file"
    );
}

#[test]
fn ply_fractional_index() {
    let m = solid_error("fractional_index.ply", ":13");
    assert_eq!(
        m,
        "face 0: expected an integer for property 'vertex_indices', found '1.5'"
    );
}

#[test]
fn ply_floating_point_index_type() {
    let m = solid_error("float_index_type.ply", ":7");
    assert_says(&m, &["expected an integer item type for 'vertex_indices'"]);
}

#[test]
fn ply_non_utf8_header() {
    let m = solid_error("non_utf8_header.ply", ":3");
    assert_says(&m, &["expected an ASCII header line", "non-text bytes"]);
}

#[test]
fn regression_ply_double_coordinates_overflow_in_rotation() {
    // Binary doubles at 1.7e308 with `up = z` became [inf, NaN, NaN].
    let m = solid_error_with("near_f64_limit.ply", &z_up(), ":vertex 0");
    assert_says(&m, &["expected coordinates that stay finite", "NaN"]);
}

#[test]
fn ply_messy_but_usable_is_read_and_reported() {
    // Comments, obj_info, an element before `vertex`, extra properties and
    // lists, `vertex_index` as uint8/uint32, a quad, a repeated-vertex face,
    // a duplicate vertex (PLY keeps it), a face wound the other way.
    let report = solid_ok("messy_ok.ply");
    let expected = ImportReport {
        vertices: 5,
        faces_read: 3,
        triangles: 3,
        polygons_triangulated: 0,
        quads_split: 1,
        degenerate_dropped: 1,
        vertices_welded: 0,
        boundary_edges: 5,
    };
    assert_eq!(report, expected);
}

// ---- face list ----

#[test]
fn face_list_exponent_past_f64() {
    let m = solid_error("huge_exponent.faces", ":1");
    assert_eq!(
        m,
        "expected a finite z coordinate of vertex 3, found '1e400'"
    );
}

#[test]
fn face_list_truncated_record() {
    let m = solid_error("truncated_record.faces", ":2");
    assert_eq!(
        m,
        "expected 9 or 12 numbers (3 or 4 vertices of x y z), found 5"
    );
}

#[test]
fn face_list_control_bytes() {
    let m = solid_error("control_bytes.faces", ":2");
    assert_says(&m, &["expected a number for the x coordinate of vertex 1"]);
}

#[test]
fn face_list_all_degenerate() {
    let m = solid_error("all_degenerate.faces", "");
    assert_says(&m, &["all 2 degenerate"]);
}

#[test]
fn face_list_messy_but_usable_is_read_and_reported() {
    // CRLF, blank lines, comments, commas, a zero-area record, shared
    // corners welded, a quad over the first two triangles (closing it).
    let report = solid_ok("messy_ok.faces");
    let expected = ImportReport {
        vertices: 5,
        faces_read: 4,
        triangles: 4,
        polygons_triangulated: 0,
        quads_split: 1,
        degenerate_dropped: 1,
        vertices_welded: 8,
        boundary_edges: 0,
    };
    assert_eq!(report, expected);
}

// ---- scene TOML ----

#[test]
fn scene_empty_file() {
    let m = scene_error("empty.toml", "");
    assert_eq!(
        m,
        "expected at least one [[piece]] or [[pattern]] of fabric, found none"
    );
}

#[test]
fn scene_unterminated_string() {
    let m = scene_error("unterminated_string.toml", ":4");
    assert_says(&m, &["invalid basic string", "name = \"drape"]);
}

#[test]
fn scene_unterminated_array() {
    // toml reports it where the array was expected to close.
    let m = scene_error("unterminated_array.toml", ":3");
    assert_says(&m, &["invalid array"]);
}

#[test]
fn scene_unterminated_inline_table() {
    let m = scene_error("unterminated_inline_table.toml", ":2");
    assert_says(&m, &["invalid inline table"]);
}

#[test]
fn scene_duplicate_table() {
    let m = scene_error("duplicate_table.toml", ":6");
    assert_says(&m, &["invalid table header", "duplicate key `simulation`"]);
}

#[test]
fn scene_wrong_type() {
    let m = scene_error("wrong_type.toml", ":4");
    assert_says(
        &m,
        &[
            "invalid type: string \"up\"",
            "expected an array of length 3",
        ],
    );
}

#[test]
fn scene_float_past_f64() {
    let m = scene_error("huge_number.toml", ":3");
    assert_says(&m, &["invalid floating-point number", "spacing = 1e400"]);
}

#[test]
fn scene_integer_past_u64() {
    let m = scene_error("huge_integer.toml", ":5");
    assert_says(&m, &["number too large", "steps = 18446744073709551616"]);
}

#[test]
fn scene_nan_gravity() {
    let m = scene_error("nan_gravity.toml", ":4");
    assert_eq!(m, "simulation.gravity must be finite numbers");
}

#[test]
fn regression_scene_non_utf8_has_no_line() {
    // Symptom: "scene.toml: stream did not contain valid UTF-8", with no line
    // (read_to_string's I/O error). Now a parse error at the line.
    let path = data("non_utf8.toml");
    let e = read_scene(&path).unwrap_err();
    assert!(matches!(e, FormatError::Parse { .. }), "{e}");
    let m = scene_error("non_utf8.toml", ":4");
    assert_eq!(m, "expected UTF-8 text, found byte 0xe9");
}

#[test]
fn regression_scene_object_scale_overflows_to_nan() {
    // Symptom: `radius = 10`, `scale = 1e308` gave a sphere of NaN vertices
    // that went on into the model. Now an error at the object.
    let m = scene_error("scale_overflow.toml", ":4");
    assert_says(
        &m,
        &["object[0]", "expected finite vertices after scale", "NaN"],
    );
}

#[test]
fn regression_scene_tiny_spacing_allocates_before_the_particle_cap() {
    // Symptom: a 1 km square at 1e-7 m spacing allocated the contour samples
    // (4e10 points, all the machine's memory) before the particle cap was
    // checked. Now the cap counts the samples first.
    let m = within(Duration::from_secs(2), || {
        scene_error("tiny_spacing.toml", ":1")
    });
    assert_says(&m, &["piece[0]", "particles (limit 1000000)"]);
}

#[test]
fn regression_scene_huge_rectangle_overflows_contour_length() {
    // Symptom: a 1e300 m square: its edge length overflowed to infinity, so
    // sampling it asked for 2^64 points (out of memory).
    let m = within(Duration::from_secs(2), || {
        scene_error("huge_rectangle.toml", ":1")
    });
    assert_says(&m, &["piece[0]", "particles (limit 1000000)"]);
}

#[test]
fn regression_scene_circle_segments_exhaust_memory() {
    // Symptom: `segments = 300000000` allocated 4.8 GB of contour points.
    let m = within(Duration::from_secs(2), || {
        scene_error("circle_segments.toml", ":1")
    });
    assert_says(
        &m,
        &[
            "piece[0] 'piece0'",
            "circle needs from 3 to 1000000 segments, got 300000000",
        ],
    );
}

#[test]
fn scene_messy_but_valid_is_read() {
    // Comments, CRLF, tables out of order, a trailing comma, a literal
    // string, `1_000`.
    let scene = read_scene(&data("messy_ok.toml")).unwrap();
    assert_eq!(scene.builder.pieces.len(), 2);
    assert_eq!(scene.builder.objects.len(), 1);
    assert_eq!(
        scene.plan,
        muslin_formats::scenes::StepPlan::Fixed(1000),
        "steps = 1_000"
    );
}

// ---- patterns ----

#[test]
fn regression_garmentcode_far_control_point_hangs_in_edge_length() {
    // Found by fuzzing: a quadratic control point at 1e200 (relative) made
    // Edge::length refine every interval to depth 24 (the absolute 1e-12 m
    // tolerance was never met): 2^27 intervals, then out of memory. Fixed
    // by a tolerance relative to the control polygon.
    let spec = r#"{"pattern": {"panels": {"front": {
        "vertices": [[0, 0], [40, 0], [40, 60], [0, 60]],
        "edges": [
            {"endpoints": [0, 1], "curvature": {"type": "quadratic", "params": [[0.5, 1e200]]}},
            {"endpoints": [1, 2]}, {"endpoints": [2, 3]}, {"endpoints": [3, 0]}],
        "translation": [0, 0, 0], "rotation": [0, 0, 0]}}, "stitches": []},
        "properties": {"units_in_meter": 100, "curvature_coords": "relative"}}"#;
    let name = Path::new("far_specification.json");
    let outcome = within(Duration::from_secs(2), || {
        muslin_formats::parse_garmentcode(spec, name).map(|p| p.panels[0].perimeter())
    });
    if let Err(e) = outcome {
        assert!(e.to_string().starts_with("far_specification.json"), "{e}");
    }
}

#[test]
fn regression_svg_far_control_point_hangs_in_edge_sampling() {
    // Found by fuzzing: parse_svg samples each edge, and Edge::length never
    // meets its absolute tolerance for a control point at 1e200.
    let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100mm" height="100mm" viewBox="0 0 100 100">
<path d="M 0 0 Q 50 1e200 100 0 L 100 100 L 0 100 Z"/>
</svg>"#;
    let name = Path::new("far.svg");
    let outcome = within(Duration::from_secs(2), || {
        muslin_formats::parse_svg(svg, name)
    });
    if let Err(e) = outcome {
        assert!(e.to_string().starts_with("far.svg"), "{e}");
    }
}

#[test]
fn every_corpus_file_has_a_test() {
    // A file added to data/malformed/ without a test here is a mistake.
    let source = include_str!("malformed.rs");
    let dir = data("");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            source.contains(&format!("\"{name}\"")),
            "{name} has no test in malformed.rs"
        );
    }
}
