//! One test per error path of every parser: the message names the file, the
//! line or element, and what was expected. No input may panic.

use std::path::Path;

use muslin_formats::{read_solid, read_solid_bytes, ImportOptions, SolidFormat};

/// Parses `bytes` as `name` and returns the error message.
fn error(name: &str, bytes: &[u8]) -> String {
    let format = SolidFormat::from_path(Path::new(name)).unwrap();
    match read_solid_bytes(Path::new(name), bytes, format, &ImportOptions::default()) {
        Ok((mesh, _)) => panic!(
            "{name}: expected an error, read {} triangles",
            mesh.triangles.len()
        ),
        Err(e) => e.to_string(),
    }
}

fn assert_contains(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "'{part}' missing from: {message}");
    }
}

const TRI_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

// ---- OBJ ----

#[test]
fn obj_vertex_with_two_coordinates() {
    let m = error("a.obj", b"v 0 0 0\nv 1 2\n");
    assert_eq!(m, "a.obj:2: expected 3 coordinates after 'v', found 2");
}

#[test]
fn obj_bad_number() {
    let m = error("a.obj", b"v 0 0 0\nv 1 2,5 3\n");
    assert_contains(
        &m,
        &[
            "a.obj:2:",
            "expected a number for the y coordinate",
            "'2,5'",
        ],
    );
}

#[test]
fn obj_nan_coordinate() {
    let m = error("a.obj", b"v 0 nan 0\n");
    assert_contains(&m, &["a.obj:1:", "expected a finite y coordinate", "'nan'"]);
}

#[test]
fn obj_index_zero() {
    let m = error("a.obj", format!("{TRI_OBJ}f 0 1 2\n").as_bytes());
    assert_contains(
        &m,
        &[
            "a.obj:4:",
            "expected a vertex index of 1 or more",
            "found 0",
        ],
    );
}

#[test]
fn obj_index_out_of_range() {
    let m = error("a.obj", format!("{TRI_OBJ}f 1 2 3\nf 1 2 9\n").as_bytes());
    assert_contains(
        &m,
        &["a.obj:5:", "expected a vertex index from 1 to 3", "found 9"],
    );
}

#[test]
fn obj_relative_index_out_of_range() {
    let m = error("a.obj", format!("{TRI_OBJ}f -1 -2 -4\n").as_bytes());
    assert_contains(&m, &["a.obj:4:", "relative vertex index", "found -4"]);
}

#[test]
fn obj_bad_index() {
    let m = error("a.obj", format!("{TRI_OBJ}f 1 two 3\n").as_bytes());
    assert_contains(&m, &["a.obj:4:", "expected a vertex index", "'two'"]);
}

#[test]
fn obj_face_with_two_vertices() {
    let m = error("a.obj", format!("{TRI_OBJ}f 1 2\n").as_bytes());
    assert_contains(
        &m,
        &[
            "a.obj:4:",
            "expected at least 3 vertices after 'f', found 2",
        ],
    );
}

#[test]
fn obj_without_faces() {
    let m = error("a.obj", TRI_OBJ.as_bytes());
    assert_contains(&m, &["a.obj:", "expected at least one face", "found none"]);
}

#[test]
fn obj_empty_file() {
    let m = error("empty.obj", b"");
    assert_contains(&m, &["empty.obj", "expected at least one face"]);
}

#[test]
fn obj_non_utf8() {
    let m = error("a.obj", b"v 0 0 0\nv 1 \xff 0\n");
    assert_contains(&m, &["a.obj:2:", "expected UTF-8 text", "0xff"]);
}

#[test]
fn obj_error_in_continued_line_names_its_first_line() {
    let m = error("a.obj", b"v 0 0 \\\n 0\nv 1 \\\n 0\n");
    assert_contains(
        &m,
        &["a.obj:3:", "expected 3 coordinates after 'v', found 2"],
    );
}

#[test]
fn all_degenerate_faces() {
    let m = error("a.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n");
    assert_contains(
        &m,
        &[
            "a.obj:",
            "expected at least one non-degenerate triangle",
            "all 2 degenerate",
        ],
    );
}

#[test]
fn triangle_cap_is_enforced() {
    let opts = ImportOptions {
        max_triangles: 1,
        ..ImportOptions::default()
    };
    let text = format!("{TRI_OBJ}v 1 1 0\nf 1 2 3 4\n");
    let e = read_solid_bytes(
        Path::new("big.obj"),
        text.as_bytes(),
        SolidFormat::Obj,
        &opts,
    )
    .unwrap_err();
    assert_contains(
        &e.to_string(),
        &["big.obj:5:", "expected at most 1 triangles", "found 2"],
    );
}

// ---- STL ----

fn binary_stl(count_in_header: u32, triangles: usize) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&count_in_header.to_le_bytes());
    for t in 0..triangles {
        b.extend_from_slice(&[0u8; 12]);
        for p in [[0.0f32, 0.0, t as f32], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in p {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

#[test]
fn stl_binary_truncated() {
    let mut b = binary_stl(3, 3);
    b.truncate(b.len() - 10);
    let m = error("part.stl", &b);
    assert_contains(
        &m,
        &[
            "part.stl:byte 80:",
            "declares 3 triangles",
            "234 bytes",
            "found 224 bytes",
        ],
    );
}

#[test]
fn stl_binary_count_mismatch_forged_huge_count() {
    let m = error("part.stl", &binary_stl(u32::MAX, 2));
    assert_contains(
        &m,
        &[
            "part.stl:byte 80:",
            "declares 4294967295 triangles",
            "found 184 bytes",
        ],
    );
}

#[test]
fn stl_binary_nan_coordinate() {
    let mut b = binary_stl(2, 2);
    let offset = 84 + 50 + 12 + 4; // triangle 1, vertex 0, y
    b[offset..offset + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let m = error("part.stl", &b);
    assert_contains(
        &m,
        &[
            "part.stl:triangle 1:",
            "expected finite coordinates for vertex 0",
            "NaN",
        ],
    );
}

#[test]
fn stl_binary_zero_triangles() {
    let m = error("part.stl", &binary_stl(0, 0));
    assert_contains(&m, &["part.stl:byte 80:", "expected at least one triangle"]);
}

#[test]
fn stl_empty_file() {
    let m = error("part.stl", b"");
    assert_contains(
        &m,
        &[
            "part.stl:",
            "expected an ASCII STL starting with 'solid' or a binary STL",
            "found 0 bytes",
        ],
    );
}

const FACET: &str =
    "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n";

#[test]
fn stl_ascii_bad_number() {
    let text = format!("solid s\n{}", FACET.replace("vertex 1 0 0", "vertex 1 x 0"));
    let m = error("part.stl", text.as_bytes());
    assert_contains(
        &m,
        &[
            "part.stl:5:",
            "expected a number for the y coordinate",
            "'x'",
        ],
    );
}

#[test]
fn stl_ascii_missing_coordinate() {
    let text = format!("solid s\n{}", FACET.replace("vertex 1 0 0", "vertex 1 0"));
    let m = error("part.stl", text.as_bytes());
    assert_contains(
        &m,
        &[
            "part.stl:5:",
            "expected 3 coordinates after 'vertex', found 2",
        ],
    );
}

#[test]
fn stl_ascii_four_vertices() {
    let text = format!(
        "solid s\n{}",
        FACET.replace("vertex 0 1 0\n", "vertex 0 1 0\nvertex 1 1 0\n")
    );
    let m = error("part.stl", text.as_bytes());
    assert_contains(
        &m,
        &[
            "part.stl:7:",
            "expected 'endloop' (a facet has 3 vertices), found 'vertex'",
        ],
    );
}

#[test]
fn stl_ascii_truncated() {
    let text = "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n";
    let m = error("part.stl", text.as_bytes());
    assert_contains(&m, &["part.stl:4:", "expected 'vertex', found end of file"]);
}

#[test]
fn stl_ascii_nan_coordinate() {
    let text = format!(
        "solid s\n{}",
        FACET.replace("vertex 0 1 0", "vertex 0 inf 0")
    );
    let m = error("part.stl", text.as_bytes());
    assert_contains(
        &m,
        &["part.stl:6:", "expected a finite y coordinate", "'inf'"],
    );
}

#[test]
fn stl_ascii_without_facets() {
    let m = error("part.stl", b"solid s\nendsolid s\n");
    assert_contains(&m, &["part.stl:", "expected at least one facet"]);
}

#[test]
fn stl_ascii_non_utf8() {
    let m = error("part.stl", b"solid s\nfacet normal 0 0 1\xc3\n");
    assert_contains(&m, &["part.stl:2:", "expected UTF-8 text"]);
}

#[test]
fn stl_not_an_stl() {
    let m = error("part.stl", &[7u8; 100]);
    assert_contains(
        &m,
        &[
            "part.stl:byte 80:",
            "binary STL declares",
            "found 100 bytes",
        ],
    );
}

// ---- PLY ----

const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

#[test]
fn ply_unknown_format() {
    let text = PLY_HEAD.replace("format ascii", "format binary_middle_endian");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:2:",
            "expected format 'ascii', 'binary_little_endian' or 'binary_big_endian'",
            "'binary_middle_endian'",
        ],
    );
}

#[test]
fn ply_missing_magic() {
    let m = error("m.ply", b"PLY\nformat ascii 1.0\n");
    assert_contains(&m, &["m.ply:1:", "expected 'ply' on the first line"]);
}

#[test]
fn ply_empty_file() {
    let m = error("m.ply", b"");
    assert_contains(
        &m,
        &[
            "m.ply:1:",
            "expected 'ply' on the first line, found an empty file",
        ],
    );
}

#[test]
fn ply_missing_end_header() {
    let m = error("m.ply", b"ply\nformat ascii 1.0\nelement vertex 3\n");
    assert_contains(
        &m,
        &["m.ply:3:", "expected 'end_header', found end of file"],
    );
}

#[test]
fn ply_missing_vertex_element() {
    let text = PLY_HEAD.replace("element vertex 3", "element point 3");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:",
            "expected an 'element vertex' in the header, found none",
        ],
    );
}

#[test]
fn ply_missing_face_element() {
    let text = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n";
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:",
            "expected an 'element face' in the header, found none",
        ],
    );
}

#[test]
fn ply_missing_z_property() {
    let text = PLY_HEAD.replace("property float z", "property float w");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:3:",
            "expected scalar properties x, y and z in element 'vertex', found [x, y, w]",
        ],
    );
}

#[test]
fn ply_missing_index_list() {
    let text = PLY_HEAD.replace("vertex_indices", "corners");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:7:",
            "expected a list property 'vertex_indices' or 'vertex_index'",
        ],
    );
}

#[test]
fn ply_unknown_property_type() {
    let text = PLY_HEAD.replace("property float y", "property quad y");
    let m = error("m.ply", text.as_bytes());
    assert_contains(&m, &["m.ply:5:", "expected a property type", "'quad'"]);
}

#[test]
fn ply_bad_element_count() {
    let text = PLY_HEAD.replace("element vertex 3", "element vertex -3");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:3:",
            "expected a non-negative integer count for element 'vertex'",
            "'-3'",
        ],
    );
}

#[test]
fn ply_ascii_bad_number() {
    let text = format!("{PLY_HEAD}0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:11:",
            "vertex 1: expected a number for property 'y'",
            "'zero'",
        ],
    );
}

#[test]
fn ply_ascii_nan_coordinate() {
    let text = format!("{PLY_HEAD}0 0 0\n1 0 0\n0 NaN 0\n3 0 1 2\n");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &["m.ply:12:", "vertex 2: expected a finite 'y' coordinate"],
    );
}

#[test]
fn ply_ascii_index_out_of_range() {
    let text = format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:13:",
            "face 0: expected vertex indices from 0 to 2, found 3",
        ],
    );
}

#[test]
fn ply_ascii_face_with_two_vertices() {
    let text = format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:13:",
            "face 0: expected a face of at least 3 vertices, found 2",
        ],
    );
}

#[test]
fn ply_ascii_truncated() {
    let text = format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1\n");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:13:",
            "face 0: expected a value for property 'vertex_indices', found end of file",
        ],
    );
}

#[test]
fn ply_ascii_non_utf8() {
    let mut bytes = PLY_HEAD.as_bytes().to_vec();
    bytes.extend_from_slice(b"0 0 0\n1 \xfe 0\n0 1 0\n3 0 1 2\n");
    let m = error("m.ply", &bytes);
    assert_contains(&m, &["m.ply:11:", "expected UTF-8 text"]);
}

#[test]
fn ply_count_larger_than_file() {
    let text = PLY_HEAD
        .replace("format ascii", "format binary_little_endian")
        .replace("element face 1", "element face 4000000000");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:7:",
            "expected at most 50000000 triangles",
            "found 4000000000",
        ],
    );
    let text = PLY_HEAD
        .replace("format ascii", "format binary_little_endian")
        .replace("element vertex 3", "element vertex 3000000");
    let m = error("m.ply", text.as_bytes());
    assert_contains(
        &m,
        &[
            "m.ply:3:",
            "element 'vertex' declares 3000000 entries of at least 12 bytes",
            "only 0 bytes follow the header",
        ],
    );
}

#[test]
fn ply_binary_truncated() {
    let mut bytes = PLY_HEAD
        .replace("format ascii", "format binary_little_endian")
        .into_bytes();
    for c in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bytes.extend_from_slice(&c.to_le_bytes());
    }
    bytes.push(3);
    bytes.extend_from_slice(&0i32.to_le_bytes());
    bytes.extend_from_slice(&1i32.to_le_bytes());
    let m = error("m.ply", &bytes);
    assert_contains(
        &m,
        &[
            "m.ply:face 0:",
            "expected 4 bytes for property 'vertex_indices'",
            "found end of file",
        ],
    );
}

#[test]
fn ply_binary_nan_and_bad_index() {
    let mut bytes = PLY_HEAD
        .replace("format ascii", "format binary_little_endian")
        .into_bytes();
    let head = bytes.len();
    for c in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bytes.extend_from_slice(&c.to_le_bytes());
    }
    bytes.push(3);
    for i in [0i32, 1, -2] {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    let m = error("m.ply", &bytes);
    assert_contains(
        &m,
        &[
            "m.ply:face 0:",
            "expected vertex indices from 0 to 2, found -2",
        ],
    );
    bytes[head + 16..head + 20].copy_from_slice(&f32::INFINITY.to_le_bytes());
    let m = error("m.ply", &bytes);
    assert_contains(
        &m,
        &[
            "m.ply:vertex 1:",
            "expected a finite 'y' coordinate, found inf",
        ],
    );
}

// ---- face list ----

#[test]
fn face_list_record_with_seven_numbers() {
    let m = error("obj.faces", b"# header\n0 0 0 1 0 0 0 1 0\n0 0 0 1 0 0 0\n");
    assert_eq!(
        m,
        "obj.faces:3: expected 9 or 12 numbers (3 or 4 vertices of x y z), found 7"
    );
}

#[test]
fn face_list_record_with_fifteen_numbers() {
    let m = error("obj.fl", b"0 0 0 1 0 0 0 1 0 1 1 0 2 2 0\n");
    assert_contains(&m, &["obj.fl:1:", "expected 9 or 12 numbers", "found 15"]);
}

#[test]
fn face_list_bad_number() {
    let m = error("obj.txt", b"0 0 0, 1 0 0, 0 1 O\n");
    assert_contains(
        &m,
        &[
            "obj.txt:1:",
            "expected a number for the z coordinate of vertex 3",
            "'O'",
        ],
    );
}

#[test]
fn face_list_nan() {
    let m = error("obj.faces", b"0 0 0 1 0 0 0 1 0\n0 0 0 1 nan 0 0 1 0\n");
    assert_contains(
        &m,
        &[
            "obj.faces:2:",
            "expected a finite y coordinate of vertex 2",
            "'nan'",
        ],
    );
}

#[test]
fn face_list_empty() {
    let m = error("obj.faces", b"# nothing\n\n");
    assert_contains(&m, &["obj.faces", "expected at least one face record"]);
}

#[test]
fn face_list_non_utf8() {
    let m = error("obj.faces", b"0 0 0 1 0 0 0 1 0\n\x80\n");
    assert_contains(&m, &["obj.faces:2:", "expected UTF-8 text"]);
}

// ---- dispatch ----

#[test]
fn unknown_extension() {
    let e = read_solid(Path::new("model.fbx"), &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert_contains(
        &e,
        &[
            "model.fbx",
            "expected a solid-object file with extension .obj, .stl, .ply, .faces, .fl, .txt",
            "'.fbx'",
        ],
    );
}

#[test]
fn missing_file() {
    let e = read_solid(
        Path::new("/nonexistent/dir/model.obj"),
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, muslin_formats::FormatError::Io { .. }));
    assert_contains(&e.to_string(), &["/nonexistent/dir/model.obj"]);
}

#[test]
fn garbage_never_panics() {
    // Cheap deterministic fuzzing: prefixes and byte flips of valid files.
    let samples: Vec<(&str, Vec<u8>)> = vec![
        (
            "f.obj",
            format!("{TRI_OBJ}f 1 2 3\nf -1 -2 -3/1/1\n").into_bytes(),
        ),
        ("f.stl", format!("solid s\n{FACET}endsolid\n").into_bytes()),
        ("f.stl", binary_stl(2, 2)),
        (
            "f.ply",
            format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").into_bytes(),
        ),
        ("f.faces", b"0 0 0 1 0 0 0 1 0\n".to_vec()),
    ];
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    for (name, bytes) in samples {
        let format = SolidFormat::from_path(Path::new(name)).unwrap();
        for cut in 0..=bytes.len() {
            let _ = read_solid_bytes(
                Path::new(name),
                &bytes[..cut],
                format,
                &ImportOptions::default(),
            );
        }
        for _ in 0..2000 {
            let mut b = bytes.clone();
            for _ in 0..3 {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let i = (state % b.len() as u64) as usize;
                b[i] = (state >> 32) as u8;
            }
            let _ = read_solid_bytes(Path::new(name), &b, format, &ImportOptions::default());
        }
    }
}
