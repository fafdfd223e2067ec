//! Procedural objects: triangle counts, closedness, winding (positive signed
//! volume), volumes, and the dress form's girths and orientation.

use std::f64::consts::PI;

use muslin_core::shapes::{
    box_mesh, cylinder, dress_form, girth_at, octahedral_sphere, plane, sphere_with_faces,
    uv_sphere, DressFormMeasurements, StandardSize,
};
use muslin_core::{DVec3, TriMesh};

/// Signed volume [m³] enclosed by a closed mesh: Σ a·(b×c)/6, positive when
/// the triangles are wound counter-clockwise seen from outside.
fn signed_volume(mesh: &TriMesh) -> f64 {
    (0..mesh.triangles.len())
        .map(|t| {
            let [a, b, c] = mesh.triangle(t);
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// True when no two vertices share a position (closed meshes must share, not
/// duplicate, their seam vertices).
fn has_duplicate_vertices(mesh: &TriMesh) -> bool {
    let mut keys: Vec<[u64; 3]> = mesh
        .positions
        .iter()
        .map(|p| [p.x, p.y, p.z].map(|c| (c + 0.0).to_bits()))
        .collect();
    keys.sort_unstable();
    keys.windows(2).any(|w| w[0] == w[1])
}

fn assert_close(actual: f64, expected: f64, relative: f64, what: &str) {
    assert!(
        ((actual - expected) / expected).abs() <= relative,
        "{what}: {actual} vs expected {expected} (tolerance {relative})"
    );
}

#[test]
fn uv_sphere_matches_the_4800_face_asset_layout() {
    let sphere = uv_sphere(0.5, 60, 41);
    assert_eq!(sphere.triangles.len(), 4_800);
    assert_eq!(sphere.positions.len(), 2_402);
    assert!(sphere.is_closed());
    assert!(!has_duplicate_vertices(&sphere));
    // Indices as in sphere_r0.5_4800.obj (there 1-based): first fan triangle,
    // first quad of the first band, last triangle of the bottom fan.
    assert_eq!(sphere.triangles[0], [0, 1, 2]);
    assert_eq!(sphere.triangles[59], [0, 60, 1]);
    assert_eq!(sphere.triangles[60], [1, 61, 62]);
    assert_eq!(sphere.triangles[61], [1, 62, 2]);
    assert_eq!(sphere.triangles[4_799], [2_401, 2_341, 2_400]);
    // Vertices 1 and 16 of the asset: "0.0382746264 0.498532901 -0" and
    // "1.08e-17 0.498532901 -0.0382746264".
    assert!(
        (sphere.positions[1] - DVec3::new(0.038_274_626_4, 0.498_532_901, 0.0)).length() < 1e-9
    );
    assert!(
        (sphere.positions[16] - DVec3::new(0.0, 0.498_532_901, -0.038_274_626_4)).length() < 1e-9
    );
    for p in &sphere.positions {
        assert!((p.length() - 0.5).abs() < 1e-12);
    }
    let volume = signed_volume(&sphere);
    assert!(volume > 0.0);
    assert_close(volume, 4.0 / 3.0 * PI * 0.125, 0.02, "uv sphere volume");
}

#[test]
fn million_face_sphere_is_closed_and_round() {
    let sphere = sphere_with_faces(0.5, 1_000_000);
    assert_close(sphere.triangles.len() as f64, 1e6, 0.01, "face count");
    assert_eq!(sphere.positions.len(), sphere.triangles.len() / 2 + 2);
    assert!(sphere.is_closed());
    assert!(!has_duplicate_vertices(&sphere));
    for p in &sphere.positions {
        assert!((p.length() - 0.5).abs() < 1e-12);
    }
    assert_close(
        signed_volume(&sphere),
        4.0 / 3.0 * PI * 0.125,
        0.001,
        "volume",
    );
}

#[test]
fn octahedral_sphere_counts_and_evenness() {
    for divisions in [1, 2, 5, 16] {
        let sphere = octahedral_sphere(1.0, divisions);
        let n = divisions as usize;
        assert_eq!(sphere.triangles.len(), 8 * n * n);
        assert_eq!(sphere.positions.len(), 4 * n * n + 2);
        assert!(sphere.is_closed(), "divisions {divisions}");
        assert!(signed_volume(&sphere) > 0.0);
    }
    let sphere = octahedral_sphere(1.0, 32);
    let areas: Vec<f64> = (0..sphere.triangles.len())
        .map(|t| sphere.triangle_area(t))
        .collect();
    let (min, max) = areas.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &a| {
        (lo.min(a), hi.max(a))
    });
    assert!(max / min < 2.5, "area ratio {}", max / min);
}

#[test]
fn sphere_with_faces_stays_within_one_percent() {
    for target in [80_000, 100_000, 250_000, 1_000_000] {
        let faces = sphere_with_faces(1.0, target).triangles.len();
        assert_close(faces as f64, target as f64, 0.01, "face count");
    }
}

#[test]
fn box_is_closed_with_its_volume() {
    let size = DVec3::new(0.3, 0.2, 0.1);
    let mesh = box_mesh(size, DVec3::new(1.0, 2.0, -3.0));
    assert_eq!(mesh.triangles.len(), 12);
    assert!(mesh.is_closed());
    assert_close(signed_volume(&mesh), 0.3 * 0.2 * 0.1, 1e-12, "box volume");
    let bounds = mesh.bounds();
    assert!((bounds.size() - size).length() < 1e-12);
    assert!((bounds.center() - DVec3::new(1.0, 2.0, -3.0)).length() < 1e-12);
}

#[test]
fn cylinder_is_closed_with_its_volume() {
    let segments = 64;
    let mesh = cylinder(0.2, 0.5, segments);
    assert_eq!(mesh.triangles.len(), 4 * segments as usize);
    assert!(mesh.is_closed());
    // The inscribed polygon's area times the height.
    let polygon = 0.5 * segments as f64 * 0.2f64.powi(2) * (2.0 * PI / segments as f64).sin();
    assert_close(
        signed_volume(&mesh),
        polygon * 0.5,
        1e-12,
        "cylinder volume",
    );
    assert!(mesh.bounds().min.y.abs() < 1e-15);
}

#[test]
fn plane_faces_its_normal() {
    let normal = DVec3::new(0.0, 1.0, 1.0).normalize();
    let mesh = plane(2.0, 1.0, DVec3::new(0.0, 0.5, 0.0), normal);
    assert_eq!(mesh.triangles.len(), 2);
    assert_eq!(mesh.boundary_edge_count(), 4);
    for t in 0..2 {
        let [a, b, c] = mesh.triangle(t);
        let n = (b - a).cross(c - a);
        assert!((n.normalize() - normal).length() < 1e-12);
    }
    let area: f64 = (0..2).map(|t| mesh.triangle_area(t)).sum();
    assert_close(area, 2.0, 1e-12, "plane area");
}

/// The vertices of the ring at height `y` [m].
fn ring_at(mesh: &TriMesh, y: f64) -> Vec<DVec3> {
    mesh.positions
        .iter()
        .copied()
        .filter(|p| p.y == y)
        .collect()
}

/// Checks shared by every dress form built here.
fn assert_sound_form(mesh: &TriMesh, m: &DressFormMeasurements, target: usize) {
    assert_close(
        mesh.triangles.len() as f64,
        target as f64,
        0.02,
        "face count",
    );
    assert_eq!(mesh.boundary_edge_count(), 0);
    assert!(mesh.is_closed());
    assert!(!has_duplicate_vertices(mesh));
    assert!(signed_volume(mesh) > 0.0);
    let mut probe = mesh.clone();
    assert_eq!(probe.remove_degenerate(1e-7), 0, "degenerate triangles");

    let l = m.landmarks();
    for (y, girth, name) in [
        (l.bust_y, m.bust_girth_m, "bust"),
        (l.waist_y, m.waist_girth_m, "waist"),
        (l.hip_y, m.hip_girth_m, "hip"),
    ] {
        assert_close(girth_at(mesh, y), girth, 0.01, name);
        // Just off the ring the girth is still within 1 %.
        assert_close(girth_at(mesh, y + 0.003), girth, 0.01, name);
    }
    let bounds = mesh.bounds();
    assert!((bounds.min.y - l.base_y).abs() < 1e-12);
    assert!((bounds.max.y - l.neck_top_y).abs() < 1e-12);
    // Shoulder width honoured at the shoulder points.
    let shoulder_width = 2.0
        * ring_at(mesh, l.shoulder_y)
            .iter()
            .map(|p| p.x)
            .fold(0.0, f64::max);
    assert_close(shoulder_width, m.shoulder_width_m, 0.02, "shoulder width");
    // The waist is the narrowest level between hip and bust, the hip line the
    // fullest between base and waist.
    let waist = girth_at(mesh, l.waist_y);
    let hip = girth_at(mesh, l.hip_y);
    for i in 1..40 {
        let y = l.hip_y + (l.bust_y - l.hip_y) * i as f64 / 40.0;
        assert!(
            girth_at(mesh, y) >= waist - 1e-9,
            "below the waist girth at {y}"
        );
        let y = l.base_y + (l.waist_y - l.base_y) * i as f64 / 40.0;
        assert!(
            girth_at(mesh, y) <= hip + 1e-9,
            "above the hip girth at {y}"
        );
    }
}

#[test]
fn default_dress_form_is_a_closed_4800_face_torso() {
    let m = DressFormMeasurements::default();
    assert_eq!(m, DressFormMeasurements::standard(StandardSize::Eu38));
    let mesh = dress_form(&m, 4_800);
    assert_sound_form(&mesh, &m, 4_800);

    // Front is +Z: at the bust line the bust reaches further forward than the
    // back reaches backward.
    let l = m.landmarks();
    let bust_ring = ring_at(&mesh, l.bust_y);
    assert!(!bust_ring.is_empty());
    let front = bust_ring.iter().map(|p| p.z).fold(f64::MIN, f64::max);
    let back = bust_ring.iter().map(|p| p.z).fold(f64::MAX, f64::min);
    assert!(front > -back, "bust front {front} vs back {back}");
    // Plausible body: waist narrower than bust and hip; base near the top of
    // the thighs, neck top near head level of a standing 168 cm woman.
    assert!(girth_at(&mesh, l.waist_y) < girth_at(&mesh, l.bust_y));
    assert!((0.6..0.9).contains(&l.base_y));
    assert!((1.45..1.6).contains(&l.neck_top_y));
}

#[test]
fn larger_dress_form_keeps_the_measurements() {
    let m = DressFormMeasurements::default();
    let mesh = dress_form(&m, 20_000);
    assert_sound_form(&mesh, &m, 20_000);
}

#[test]
fn standard_sizes_grow_in_every_girth() {
    let mut previous: Option<[f64; 3]> = None;
    for size in StandardSize::ALL {
        let m = DressFormMeasurements::standard(size);
        let mesh = dress_form(&m, 4_800);
        assert_sound_form(&mesh, &m, 4_800);
        let l = m.landmarks();
        let girths = [l.bust_y, l.waist_y, l.hip_y].map(|y| girth_at(&mesh, y));
        if let Some(smaller) = previous {
            for (g, s) in girths.iter().zip(smaller) {
                assert!(*g > s, "{size:?}: {girths:?} vs {smaller:?}");
            }
        }
        previous = Some(girths);
    }
}

#[test]
fn girth_of_a_box_is_its_perimeter() {
    let mesh = box_mesh(DVec3::new(0.3, 1.0, 0.2), DVec3::ZERO);
    assert_close(girth_at(&mesh, 0.1), 1.0, 1e-12, "box girth");
    assert_eq!(girth_at(&mesh, 2.0), 0.0);
}
