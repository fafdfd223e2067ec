//! The fabric library: its tables against the shared data files, every
//! number with a source, library fabrics in scene files, and the sewing
//! default taken from it.

use muslin_core::library::{self, PETRAK2025, WANG2011};
use muslin_core::Fabric;
use muslin_formats::parse_scene;
use std::path::Path;

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/assets");
const VALIDATION: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/validation");

fn read(path: &str) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"))
}

#[test]
fn wang2011_table_matches_the_arcsim_material_files() {
    let dir = format!("{ASSETS}/fabrics/wang2011");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot list {dir}: {e}"))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    files.sort();
    assert_eq!(
        files.len(),
        WANG2011.len(),
        "one table row per file in {dir}"
    );
    for file in files {
        let name = file.trim_end_matches(".json");
        let row = WANG2011
            .iter()
            .find(|w| w.name == name)
            .unwrap_or_else(|| panic!("{name} is not in the table"));
        let json: serde_json::Value =
            serde_json::from_str(&read(&format!("{dir}/{file}"))).unwrap();
        assert_eq!(json["density"].as_f64().unwrap(), row.density, "{name}");
        for (r, values) in json["stretching"].as_array().unwrap().iter().enumerate() {
            for (c, v) in values.as_array().unwrap().iter().enumerate() {
                assert_eq!(
                    v.as_f64().unwrap(),
                    row.stretching[r][c],
                    "{name} stretching[{r}][{c}]"
                );
            }
        }
        for (r, values) in json["bending"].as_array().unwrap().iter().enumerate() {
            for (c, v) in values.as_array().unwrap().iter().enumerate() {
                assert_eq!(
                    v.as_f64().unwrap(),
                    row.bending[r][c],
                    "{name} bending[{r}][{c}]"
                );
            }
        }
    }
}

#[test]
fn wang2011_mapping_on_gray_interlock() {
    let f = library::find("wang2011/gray-interlock").unwrap();
    // 2 c11, 2 c22, c33 / 2 at zero strain; B = mean of warp/weft ke / 4.
    assert!((f.fabric.stretch_warp - 2.0 * 16.593832).abs() < 1e-9);
    assert!((f.fabric.stretch_weft - 2.0 * 34.477123).abs() < 1e-9);
    assert!((f.fabric.shear - 0.5 * 36.860302).abs() < 1e-9);
    let b = 0.25 * 0.5 * (23.191698e-6 + 14.267624e-6);
    assert!((f.fabric.bending - b).abs() < 1e-15);
    assert_eq!(f.fabric.density, 0.187);
    let [warp, bias, weft] = f.bending_directions.unwrap();
    assert!(warp > weft && bias > warp, "{warp} {bias} {weft}");
}

#[test]
fn petrak2025_table_matches_drape_reference_csv() {
    let text = read(&format!("{VALIDATION}/drape_reference.csv"));
    let mut found = 0;
    for line in text.lines().filter(|l| l.starts_with("PETRAK2025,")) {
        // Fields after the quoted source: fabric_id, fabric, fibre, weave,
        // weight_gsm, thickness_mm, B_warp, B_weft, ...
        let after_source = line.split_once("\",").unwrap().1;
        let fields: Vec<&str> = after_source.split(',').collect();
        let id = fields[0];
        let p = PETRAK2025.iter().find(|p| p.id == id).unwrap();
        let num = |k: usize| fields[k].parse::<f64>().unwrap();
        assert_eq!(num(4), p.weight_gsm, "{id} weight");
        assert_eq!(num(5), p.thickness_mm, "{id} thickness");
        assert_eq!(num(6), p.bending_clo[0], "{id} B warp");
        assert_eq!(num(7), p.bending_clo[1], "{id} B weft");
        let dc = line
            .split(',')
            .skip_while(|f| !f.starts_with("CLO3D stretch"))
            .nth(1)
            .unwrap();
        assert_eq!(dc.parse::<f64>().unwrap(), p.drape_measured_pct, "{id} DC");
        found += 1;
    }
    assert_eq!(found, PETRAK2025.len());
}

#[test]
fn every_library_fabric_is_valid_named_once_and_sourced() {
    let all = library::library();
    let fields = [
        "density",
        "thickness",
        "stretch_warp",
        "stretch_weft",
        "shear",
        "bending",
        "stretch_damping",
        "damping",
        "drag",
        "friction",
    ];
    let mut names = std::collections::HashSet::new();
    for f in &all {
        assert!(names.insert(f.name.clone()), "{} twice", f.name);
        f.fabric
            .validate()
            .unwrap_or_else(|e| panic!("{}: {e}", f.name));
        for field in fields {
            let source = f.sources.iter().find(|(k, _)| *k == field);
            assert!(
                source.is_some_and(|(_, s)| !s.is_empty()),
                "{}: no source for {field}",
                f.name
            );
        }
    }
    for preset in ["cotton", "denim", "silk", "jersey", "leather"] {
        assert!(names.contains(preset), "{preset}");
    }
    assert_eq!(
        all.iter()
            .filter(|f| f.name.starts_with("wang2011/"))
            .count(),
        10
    );
}

const PIECE: &str = "[[piece]]\nrectangle = [1, 1]\nspacing = 0.1\n";

fn scene_fabric(text: &str) -> Fabric {
    parse_scene(text, Path::new("."), Path::new("scene.toml"))
        .unwrap()
        .builder
        .fabric
}

#[test]
fn scene_fabric_preset_with_overrides() {
    let f = scene_fabric(&format!(
        "{PIECE}[fabric]\npreset = \"wang2011/11oz-black-denim\"\nthickness = 0.0007\n"
    ));
    let denim = library::find("wang2011/11oz-black-denim").unwrap().fabric;
    assert_eq!(
        f,
        Fabric {
            thickness: 0.0007,
            ..denim
        }
    );
    // Without a preset: the engine default, as before.
    let f = scene_fabric(&format!("{PIECE}[fabric]\ndensity = 0.2\n"));
    assert_eq!(
        f,
        Fabric {
            density: 0.2,
            ..Fabric::default()
        }
    );
}

#[test]
fn every_fabric_field_is_accepted_in_a_scene() {
    // The [fabric] section lists Fabric's fields by hand: a field added to
    // Fabric and not to the section fails here.
    let mut wrapper = toml::Table::new();
    let silk = library::find("silk").unwrap().fabric;
    wrapper.insert("fabric".into(), toml::Value::try_from(&silk).unwrap());
    let table = toml::to_string(&wrapper).unwrap();
    let f = scene_fabric(&format!("{PIECE}{table}"));
    assert_eq!(f, library::find("silk").unwrap().fabric);
}

#[test]
fn unknown_preset_is_an_error_at_its_line() {
    let e = parse_scene(
        &format!("{PIECE}[fabric]\ndensity = 0.2\npreset = \"wang2011/grey-interlock\"\n"),
        Path::new("."),
        Path::new("scene.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("scene.toml:6:"), "{e}");
    assert!(
        e.contains("unknown fabric \"wang2011/grey-interlock\""),
        "{e}"
    );
    assert!(
        e.contains("wang2011/gray-interlock"),
        "lists the names: {e}"
    );
    // An override out of range is still checked.
    let e = parse_scene(
        &format!("{PIECE}[fabric]\npreset = \"denim\"\nbending = -1\n"),
        Path::new("."),
        Path::new("scene.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("fabric.bending"), "{e}");
}

#[test]
fn sewing_fabric_is_the_library_interlock() {
    assert_eq!(
        muslin_formats::sew::sewing_fabric(),
        library::find("wang2011/gray-interlock").unwrap().fabric
    );
}

#[test]
fn scene_fabric_from_a_kes_data_sheet() {
    let f = scene_fabric(&format!(
        "{PIECE}[fabric]\npreset = \"cotton\"\ndamping = 1.0\n[fabric.kes]\n\
         weight_mg_per_cm2 = 12.38\nthickness_mm = 0.497\nbending_warp = 0.118\n\
         bending_weft = 0.118\nshear_warp = 0.8\nshear_weft = 1.2\n\
         emt_warp_pct = 4.0\nemt_weft_pct = 8.0\n"
    ));
    assert!((f.density - 0.1238).abs() < 1e-12);
    assert!((f.bending - 0.118 * 9.80665e-5).abs() < 1e-12);
    assert!((f.stretch_warp - 490.3325 / 0.04).abs() < 1e-6);
    assert!((f.shear - 0.980665 * 180.0 / std::f64::consts::PI).abs() < 1e-9);
    // The explicit field wins over the preset; the rest of the preset stays.
    assert_eq!(f.damping, 1.0);
    assert_eq!(f.friction, library::find("cotton").unwrap().fabric.friction);

    let f = scene_fabric(&format!(
        "{PIECE}[fabric]\ncantilever = {{ bending_length_warp_cm = 2.0, \
         bending_length_weft_cm = 2.0, weight_gsm = 200 }}\n"
    ));
    assert!((f.bending - 0.2 * 9.80665 * 8e-6).abs() < 1e-12);
    assert_eq!(f.density, 0.2);
}

#[test]
fn bad_data_sheet_values_are_errors_at_their_table() {
    let e = parse_scene(
        &format!(
            "{PIECE}[fabric]\ndensity = 0.2\n[fabric.fast]\nweight_gsm = 200\nthickness_mm = 0.4\n\
             bending_warp_unm = 10\nbending_weft_unm = 6\ne100_warp_pct = 0\ne100_weft_pct = 4\neb5_pct = 1.2\n"
        ),
        Path::new("."),
        Path::new("scene.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("fabric.fast.e100_warp_pct must be a positive number"),
        "{e}"
    );
    assert!(e.starts_with("scene.toml:6:"), "at [fabric.fast]: {e}");
    let e = parse_scene(
        &format!("{PIECE}[fabric]\ncantilever = {{ bending_length_warp_cm = 2 }}\n"),
        Path::new("."),
        Path::new("scene.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("scene.toml:5:") && e.contains("missing field"),
        "{e}"
    );
}
