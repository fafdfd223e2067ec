//! Meshes written by the tests (STL, face list) or by the crate's writers
//! (OBJ, PLY) read back with the same counts and positions.

use std::path::Path;

use glam::DVec3;
use muslin_core::TriMesh;
use muslin_formats::{
    read_solid, write_atomic_bytes, write_obj, write_ply, write_ply_with, ImportOptions,
    PlyEncoding,
};

/// A closed tetrahedron with non-round coordinates.
fn tetrahedron() -> TriMesh {
    TriMesh::new(
        vec![
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(1.25, 0.0, -0.5),
            DVec3::new(0.0, 1.5, 0.125),
            DVec3::new(0.3, 0.4, 1.75),
        ],
        vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
    )
}

fn read(path: &Path) -> (TriMesh, muslin_formats::ImportReport) {
    read_solid(path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn assert_same(a: &TriMesh, b: &TriMesh, tolerance: f64) {
    assert_eq!(a.positions.len(), b.positions.len());
    assert_eq!(a.triangles.len(), b.triangles.len());
    for (p, q) in a.positions.iter().zip(&b.positions) {
        assert!((*p - *q).length() <= tolerance, "{p} vs {q}");
    }
    assert_eq!(a.triangles, b.triangles);
}

/// Same triangles at the same corner positions (vertex numbering may differ:
/// welded formats number vertices by first appearance).
fn assert_same_triangles(a: &TriMesh, b: &TriMesh, tolerance: f64) {
    assert_eq!(a.positions.len(), b.positions.len());
    assert_eq!(a.triangles.len(), b.triangles.len());
    for t in 0..a.triangles.len() {
        for (p, q) in a.triangle(t).iter().zip(b.triangle(t)) {
            assert!((*p - q).length() <= tolerance, "triangle {t}: {p} vs {q}");
        }
    }
}

fn stl_ascii(mesh: &TriMesh) -> Vec<u8> {
    let mut s = String::from("solid test\n");
    for t in 0..mesh.triangles.len() {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for p in mesh.triangle(t) {
            s.push_str(&format!("      vertex {} {} {}\n", p.x, p.y, p.z));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid test\n");
    s.into_bytes()
}

fn stl_binary(mesh: &TriMesh, header: &[u8; 80]) -> Vec<u8> {
    let mut b = header.to_vec();
    b.extend_from_slice(&(mesh.triangles.len() as u32).to_le_bytes());
    for t in 0..mesh.triangles.len() {
        b.extend_from_slice(&[0u8; 12]);
        for p in mesh.triangle(t) {
            for c in [p.x, p.y, p.z] {
                b.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

#[test]
fn stl_ascii_round_trip_welds_shared_corners() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tet.STL");
    let mesh = tetrahedron();
    write_atomic_bytes(&path, &stl_ascii(&mesh)).unwrap();
    let (back, report) = read(&path);
    assert_same_triangles(&mesh, &back, 0.0);
    assert_eq!(report.vertices_welded, 12 - 4);
    assert_eq!(report.boundary_edges, 0);
}

#[test]
fn stl_binary_round_trip_even_when_header_says_solid() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tet.stl");
    let mesh = tetrahedron();
    let mut header = [b' '; 80];
    header[..11].copy_from_slice(b"solid cube ");
    write_atomic_bytes(&path, &stl_binary(&mesh, &header)).unwrap();
    let (back, report) = read(&path);
    assert_same_triangles(&mesh, &back, 1e-7);
    assert_eq!(report.faces_read, 4);
    assert!(back.is_closed());
}

#[test]
fn ply_binary_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tet.ply");
    let mesh = tetrahedron();
    write_ply(&path, &mesh.positions, &mesh.triangles).unwrap();
    let (back, report) = read(&path);
    assert_same(&mesh, &back, 1e-7);
    assert_eq!(report.triangles, 4);
}

#[test]
fn ply_ascii_round_trip_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tet.ply");
    let mesh = tetrahedron();
    write_ply_with(&path, &mesh.positions, &mesh.triangles, PlyEncoding::Ascii).unwrap();
    let (back, _) = read(&path);
    assert_same(&mesh, &back, 0.0);
}

#[test]
fn ply_big_endian_with_extra_elements_and_properties() {
    // Vertex with properties around x y z, an extra element with a list before
    // the faces, a quad face with a float property after the list.
    let mut b = b"ply\nformat binary_big_endian 1.0\ncomment x\nelement vertex 4\nproperty uchar red\nproperty float z\nproperty double x\nproperty float y\nelement edge 1\nproperty list uint short ends\nelement face 1\nproperty list uchar uint vertex_index\nproperty float quality\nend_header\n".to_vec();
    let verts = [
        [0.0f64, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    for [x, y, z] in verts {
        b.push(255);
        b.extend_from_slice(&(z as f32).to_be_bytes());
        b.extend_from_slice(&x.to_be_bytes());
        b.extend_from_slice(&(y as f32).to_be_bytes());
    }
    b.extend_from_slice(&2u32.to_be_bytes());
    b.extend_from_slice(&0i16.to_be_bytes());
    b.extend_from_slice(&1i16.to_be_bytes());
    b.push(4);
    for i in 0..4u32 {
        b.extend_from_slice(&i.to_be_bytes());
    }
    b.extend_from_slice(&0.5f32.to_be_bytes());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("quad.ply");
    write_atomic_bytes(&path, &b).unwrap();
    let (back, report) = read(&path);
    assert_eq!(back.positions.len(), 4);
    assert_eq!(back.positions[2], DVec3::new(1.0, 1.0, 0.0));
    assert_eq!(back.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(report.quads_split, 1);
}

#[test]
fn ply_ascii_skips_other_elements() {
    let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty list uchar float extra\nelement material 2\nproperty list uchar int ids\nproperty float shine\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 2 9 9\n1 0 0 0\n0 1 0 1 7\n3 1 2 3 0.5\n0 0.25\n3 0 1 2\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tri.ply");
    write_atomic_bytes(&path, text.as_bytes()).unwrap();
    let (back, _) = read(&path);
    assert_eq!(back.triangles, vec![[0, 1, 2]]);
    assert_eq!(back.positions[1], DVec3::X);
}

#[test]
fn face_list_round_trip_splits_quads_as_the_method_says() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("box.faces");
    let mesh = tetrahedron();
    let mut text = String::from("# AutoCAD face list\n\n");
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.triangle(t);
        text.push_str(&format!(
            "{}, {}, {}  {} {} {},{},{},{}\n",
            a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z
        ));
    }
    text.push_str("5 0 0  6 0 0  6 1 0  5 1 0 # a quad r1 r2 r3 r4\n");
    write_atomic_bytes(&path, text.as_bytes()).unwrap();
    let (back, report) = read(&path);
    assert_eq!(report.faces_read, 5);
    assert_eq!(report.quads_split, 1);
    assert_eq!(report.triangles, 6);
    assert_eq!(back.positions.len(), 8);
    assert_same_triangles(
        &TriMesh::new(back.positions[..4].to_vec(), back.triangles[..4].to_vec()),
        &mesh,
        0.0,
    );
    // (r1, r2, r3) and (r3, r4, r1)
    assert_eq!(back.triangles[4], [4, 5, 6]);
    assert_eq!(back.triangles[5], [6, 7, 4]);
}

#[test]
fn obj_round_trip_with_groups_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("cloth.obj");
    let mesh = tetrahedron();
    let groups = vec![("front".to_string(), 0..2), ("back".to_string(), 2..3)];
    write_obj(&path, &mesh.positions, &mesh.triangles, &groups).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("g front\nf 1 3 2\n"), "{text}");
    assert!(
        text.contains("g back\n") && text.contains("\ng\nf"),
        "{text}"
    );
    let (back, _) = read(&path);
    assert_same(&mesh, &back, 0.0);
}

#[test]
fn obj_reader_handles_corner_forms_negative_indices_and_continuations() {
    let text = "mtllib a.mtl\no thing\nv 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\ns off\nusemtl m\nf 1/1/1 2//1 \\\n  3/1\nf -4 -2 -1\nf 1 2 3 4 3 # pentagon (degenerate-free fan)\nl 1 2\np 1\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("forms.OBJ");
    write_atomic_bytes(&path, text.as_bytes()).unwrap();
    let (back, report) = read(&path);
    assert_eq!(report.faces_read, 3);
    assert_eq!(report.polygons_triangulated, 1);
    assert_eq!(&back.triangles[..2], &[[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn writers_replace_files_atomically_and_leave_no_temp_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.json");
    write_atomic_bytes(&path, b"old").unwrap();
    muslin_formats::write_atomic(&path, |out| out.write_all(b"{\"new\": true}")).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"{\"new\": true}");
    // A failing writer leaves the old file untouched.
    let failed = muslin_formats::write_atomic(&path, |out| {
        out.write_all(b"half")?;
        Err(std::io::Error::other("crash"))
    });
    assert!(failed.unwrap_err().to_string().contains("report.json"));
    assert_eq!(std::fs::read(&path).unwrap(), b"{\"new\": true}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}
