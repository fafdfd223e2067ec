//! The real meshes of shared/assets: triangle counts, units, up axis.

use std::path::PathBuf;

use muslin_formats::{read_solid, ImportOptions, LengthUnit, UpAxis};

fn asset(relative: &str) -> PathBuf {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/assets"
    ))
    .join(relative);
    assert!(
        path.is_file(),
        "test asset missing: looked for {} (shared/assets beside the project root)",
        path.display()
    );
    path
}

fn triangles(
    relative: &str,
    unit: LengthUnit,
) -> (muslin_core::TriMesh, muslin_formats::ImportReport) {
    let path = asset(relative);
    let opts = ImportOptions::new(unit, UpAxis::PosY);
    read_solid(&path, &opts).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn bodies_have_documented_triangle_counts() {
    for (file, count) in [
        ("bodies/makehuman_female_young_body.obj", 26_756),
        ("bodies/makehuman_female_young_body_10k.obj", 10_000),
        ("bodies/mean_all.obj", 47_500),
        ("bodies/f_smpl_average_A40.obj", 13_776),
    ] {
        let (mesh, report) = triangles(file, LengthUnit::Metre);
        assert_eq!(mesh.triangles.len(), count, "{file}: {report:?}");
        assert_eq!(report.triangles, count);
        assert_eq!(report.degenerate_dropped, 0, "{file}");
        let height = mesh.bounds().size().y;
        assert!((1.4..1.9).contains(&height), "{file}: height {height} m");
    }
}

#[test]
fn smpl_body_quads_are_split() {
    let (_, report) = triangles("bodies/f_smpl_average_A40.obj", LengthUnit::Metre);
    assert_eq!(report.faces_read, 6_900);
    assert_eq!(report.quads_split, 6_876);
}

#[test]
fn chair_in_centimetres_is_under_1_2_m() {
    let (mesh, report) = triangles("objects/chair.obj", LengthUnit::Centimetre);
    assert_eq!(report.triangles, 9_584, "{report:?}");
    let size = mesh.bounds().size();
    assert!(size.y > 0.4 && size.y < 1.2, "chair height {} m", size.y);
}

#[test]
fn oak_chair_is_open_and_reports_boundary_edges() {
    let (mesh, report) = triangles("objects/oakChair.obj", LengthUnit::Centimetre);
    assert_eq!(report.triangles, 31_786, "{report:?}");
    assert!(report.boundary_edges > 0);
    assert_eq!(report.boundary_edges, 1_025, "README: 1 025 boundary edges");
    assert_eq!(report.boundary_edges, mesh.boundary_edge_count());
    assert!(mesh.bounds().size().y < 1.2);
}

#[test]
fn bunny_is_closed() {
    let (mesh, report) = triangles("objects/bunny.obj", LengthUnit::Metre);
    assert_eq!(report.triangles, 6_598);
    assert_eq!(report.boundary_edges, 0);
    assert!(mesh.is_closed());
}

#[test]
fn spheres_have_radius_half_a_metre() {
    for (file, count) in [
        ("objects/sphere_r0.5_4800.obj", 4_800),
        ("objects/sphere_r0.5_50000.obj", 50_000),
    ] {
        let (mesh, report) = triangles(file, LengthUnit::Metre);
        assert_eq!(report.triangles, count, "{file}");
        for p in &mesh.positions {
            assert!(
                (p.length() - 0.5).abs() < 1e-6,
                "{file}: |p| = {}",
                p.length()
            );
        }
    }
}

#[test]
fn up_axis_option_rotates_the_body() {
    // Read the Y-up body as if it were Z-up: its height ends up along -Z.
    let path = asset("bodies/makehuman_female_young_body_10k.obj");
    let (y_up, _) = read_solid(&path, &ImportOptions::default()).unwrap();
    let (z_up, _) =
        read_solid(&path, &ImportOptions::new(LengthUnit::Metre, UpAxis::PosZ)).unwrap();
    let a = y_up.bounds().size();
    let b = z_up.bounds().size();
    assert!(
        (a.y - b.z).abs() < 1e-9 && (a.z - b.y).abs() < 1e-9,
        "{a} vs {b}"
    );
    // and in millimetres the body is 1000 times smaller than read as metres
    let (mm, _) = read_solid(
        &path,
        &ImportOptions::new(LengthUnit::Millimetre, UpAxis::PosY),
    )
    .unwrap();
    assert!((mm.bounds().size().y * 1000.0 - a.y).abs() < 1e-9);
}
