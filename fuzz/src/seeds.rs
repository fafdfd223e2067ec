//! The seed corpus, built at run time: small files written here, the
//! malformed-input corpus of muslin-formats' tests, and pieces cut from the
//! third-party meshes in `shared/assets` (never copied into the repo). A
//! missing assets folder only makes the corpus smaller.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use muslin_core::TriMesh;
use muslin_formats::{read_solid_bytes, ImportOptions, SolidFormat};

use crate::{Target, ASSETS_DIR};

/// Largest seed cut from an asset [bytes].
pub const MAX_SEED_BYTES: usize = 64 * 1024;

/// Triangles kept from an asset for the STL, PLY and face-list seeds.
const SEED_TRIANGLES: usize = 300;

/// The malformed-input corpus of muslin-formats' tests.
pub const MALFORMED_DIR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../crates/muslin-formats/tests/data/malformed"
);

/// The scene-format documentation, whose TOML examples seed the scene targets.
const SCENE_DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/scene-format.md");

/// Named seed inputs for `target`, in a fixed order.
pub fn corpus(target: Target) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = builtin_seeds(target)
        .into_iter()
        .enumerate()
        .map(|(i, s)| (format!("builtin-{i}"), s))
        .collect();
    out.extend(malformed_files(target));
    out.extend(asset_seeds(target));
    for (_, bytes) in &mut out {
        bytes.truncate(MAX_SEED_BYTES);
    }
    out
}

fn extensions(target: Target) -> &'static [&'static str] {
    match target {
        Target::Obj => &["obj"],
        Target::Stl => &["stl"],
        Target::Ply => &["ply"],
        Target::FaceList => &["faces", "fl", "txt"],
        Target::Scene | Target::SceneBuild => &["toml"],
        Target::GarmentCode => &["json"],
        Target::Svg => &["svg"],
        Target::Dxf => &["dxf"],
    }
}

fn malformed_files(target: Target) -> Vec<(String, Vec<u8>)> {
    let mut paths: Vec<PathBuf> = match std::fs::read_dir(MALFORMED_DIR) {
        Ok(dir) => dir.filter_map(|e| e.ok()).map(|e| e.path()).collect(),
        Err(_) => return Vec::new(),
    };
    paths.sort();
    paths
        .into_iter()
        .filter(|p| {
            let ext = p
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("")
                .to_ascii_lowercase();
            extensions(target).contains(&ext.as_str())
        })
        .filter_map(|p| {
            let name = p.file_name()?.to_string_lossy().into_owned();
            Some((format!("malformed-{name}"), std::fs::read(&p).ok()?))
        })
        .collect()
}

/// The OBJ files of the assets, smallest first.
fn asset_objs() -> Vec<PathBuf> {
    let mut found = Vec::new();
    for folder in ["objects", "bodies"] {
        if let Ok(dir) = std::fs::read_dir(Path::new(ASSETS_DIR).join(folder)) {
            for entry in dir.filter_map(|e| e.ok()) {
                let path = entry.path();
                if path.extension().is_some_and(|e| e == "obj") {
                    let size = entry.metadata().map(|m| m.len()).unwrap_or(u64::MAX);
                    found.push((size, path));
                }
            }
        }
    }
    found.sort();
    found.into_iter().map(|(_, p)| p).collect()
}

/// The pattern test files of muslin-formats (its own, in the repo).
const PATTERN_TEST_DIR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../crates/muslin-formats/tests/data/patterns"
);

/// Files under `dir` (recursively) whose name ends with one of `endings`,
/// sorted.
fn files_ending(dir: &Path, endings: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for entry in entries.filter_map(|e| e.ok()) {
            let path = entry.path();
            if path.is_dir() {
                out.extend(files_ending(&path, endings));
            } else if endings.iter().any(|e| path.to_string_lossy().ends_with(e)) {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

fn pattern_seeds(target: Target) -> Vec<(String, Vec<u8>)> {
    let endings: &[&str] = match target {
        Target::GarmentCode => &["_specification.json"],
        Target::Svg => &[".svg"],
        Target::Dxf => &[".dxf"],
        _ => return Vec::new(),
    };
    let patterns = Path::new(ASSETS_DIR).join("patterns");
    files_ending(&patterns, endings)
        .into_iter()
        .chain(files_ending(Path::new(PATTERN_TEST_DIR), endings))
        .filter_map(|p| {
            let name = p.file_name()?.to_string_lossy().into_owned();
            Some((format!("pattern-{name}"), std::fs::read(&p).ok()?))
        })
        .collect()
}

fn asset_seeds(target: Target) -> Vec<(String, Vec<u8>)> {
    let mut out = pattern_seeds(target);
    for path in asset_objs() {
        let Ok(bytes) = std::fs::read(&path) else {
            continue;
        };
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let cut = obj_prefix(&bytes, MAX_SEED_BYTES);
        match target {
            Target::Obj => out.push((format!("asset-{stem}"), cut)),
            Target::Stl | Target::Ply | Target::FaceList => {
                let Ok((mesh, _)) =
                    read_solid_bytes(&path, &cut, SolidFormat::Obj, &ImportOptions::default())
                else {
                    continue;
                };
                let mesh = first_triangles(&mesh, SEED_TRIANGLES);
                match target {
                    Target::Stl => {
                        out.push((format!("asset-{stem}-ascii"), ascii_stl(&mesh)));
                        out.push((format!("asset-{stem}-binary"), binary_stl(&mesh)));
                    }
                    Target::Ply => {
                        out.push((format!("asset-{stem}-ascii"), ply(&mesh, false)));
                        out.push((format!("asset-{stem}-binary"), ply(&mesh, true)));
                    }
                    _ => out.push((format!("asset-{stem}"), face_list(&mesh))),
                }
            }
            _ => {}
        }
    }
    out
}

/// At most `limit` bytes of an OBJ that still has faces: the first vertex
/// (and other) lines up to half the limit, then the faces that use only
/// those vertices.
pub fn obj_prefix(bytes: &[u8], limit: usize) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes);
    let mut head = String::new();
    let mut faces = String::new();
    let mut vertices = 0usize;
    for line in text.lines() {
        let is_face = line.starts_with("f ");
        if !is_face && head.len() + line.len() < limit / 2 {
            if line.starts_with("v ") {
                vertices += 1;
            }
            head.push_str(line);
            head.push('\n');
        } else if is_face && head.len() + faces.len() + line.len() < limit {
            let uses_kept = line.split_whitespace().skip(1).all(|corner| {
                corner
                    .split('/')
                    .next()
                    .and_then(|i| i.parse::<usize>().ok())
                    .is_some_and(|i| i >= 1 && i <= vertices)
            });
            if uses_kept {
                faces.push_str(line);
                faces.push('\n');
            }
        }
    }
    head.push_str(&faces);
    head.into_bytes()
}

fn first_triangles(mesh: &TriMesh, n: usize) -> TriMesh {
    TriMesh {
        positions: mesh.positions.clone(),
        triangles: mesh.triangles.iter().take(n).copied().collect(),
    }
}

fn corners(mesh: &TriMesh) -> impl Iterator<Item = [[f64; 3]; 3]> + '_ {
    mesh.triangles
        .iter()
        .map(|t| t.map(|v| mesh.positions[v as usize].to_array()))
}

fn ascii_stl(mesh: &TriMesh) -> Vec<u8> {
    let mut s = String::from("solid seed\n");
    for tri in corners(mesh) {
        s.push_str("facet normal 0 0 0\nouter loop\n");
        for p in tri {
            let _ = writeln!(s, "vertex {} {} {}", p[0], p[1], p[2]);
        }
        s.push_str("endloop\nendfacet\n");
    }
    s.push_str("endsolid seed\n");
    s.into_bytes()
}

fn binary_stl(mesh: &TriMesh) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b[..4].copy_from_slice(b"seed");
    b.extend_from_slice(&(mesh.triangles.len() as u32).to_le_bytes());
    for tri in corners(mesh) {
        b.extend_from_slice(&[0u8; 12]);
        for p in tri {
            for c in p {
                b.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

fn ply(mesh: &TriMesh, binary: bool) -> Vec<u8> {
    let format = if binary {
        "binary_little_endian"
    } else {
        "ascii"
    };
    let mut b = format!(
        "ply\nformat {format} 1.0\ncomment seed\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.positions.len(),
        mesh.triangles.len()
    )
    .into_bytes();
    for p in &mesh.positions {
        if binary {
            for c in p.to_array() {
                b.extend_from_slice(&(c as f32).to_le_bytes());
            }
        } else {
            b.extend_from_slice(
                format!("{} {} {}\n", p.x as f32, p.y as f32, p.z as f32).as_bytes(),
            );
        }
    }
    for t in &mesh.triangles {
        if binary {
            b.push(3);
            for v in t {
                b.extend_from_slice(&(*v as i32).to_le_bytes());
            }
        } else {
            b.extend_from_slice(format!("3 {} {} {}\n", t[0], t[1], t[2]).as_bytes());
        }
    }
    b
}

fn face_list(mesh: &TriMesh) -> Vec<u8> {
    let mut s = String::from("# face list seed: x y z of each corner\n");
    for tri in corners(mesh) {
        let numbers: Vec<String> = tri.iter().flatten().map(|c| c.to_string()).collect();
        s.push_str(&numbers.join(" "));
        s.push('\n');
    }
    s.into_bytes()
}

/// The ```toml blocks of docs/scene-format.md, object files replaced by a
/// builtin so that no file is read.
fn doc_scenes() -> Vec<Vec<u8>> {
    let Ok(doc) = std::fs::read_to_string(SCENE_DOC) else {
        return Vec::new();
    };
    let mut scenes = Vec::new();
    let mut current: Option<String> = None;
    for line in doc.lines() {
        match (&mut current, line.trim_start()) {
            (None, l) if l.starts_with("```toml") => current = Some(String::new()),
            (Some(_), l) if l.starts_with("```") => {
                scenes.push(without_files(&current.take().unwrap()).into_bytes());
            }
            (Some(block), _) => {
                block.push_str(line);
                block.push('\n');
            }
            (None, _) => {}
        }
    }
    scenes
}

/// `file = "…"` lines become `builtin = "sphere"`, and the keys only a file
/// object takes are dropped.
pub fn without_files(scene: &str) -> String {
    let mut out = String::new();
    for line in scene.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        if key == "file" {
            out.push_str("builtin = \"sphere\"\nfaces = 200\n");
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

const SCENE_SMALL: &str = r#"name = "seed"

[simulation]
dt = 0.002
steps = 10
grid = "auto"
gravity = [0.0, -9.81, 0.0]

[fabric]
density = 0.2
thickness = 0.003

[[object]]
name = "ball"
builtin = "sphere"
radius = 30
unit = "cm"
faces = 200
position = [0.0, 0.5, 0.0]

[[object]]
builtin = "box"
size = [2.0, 0.1, 2.0]
center = [0.0, -0.05, 0.0]

[[object]]
builtin = "plane"
size = [1, 1]
up = "z"

[[piece]]
name = "square"
rectangle = [50, 50]
unit = "cm"
spacing = 10
position = [0.0, 1.0, 0.0]
center = true
pins = [[0, 0], [50, 0]]
grain_angle = 45

[[piece]]
name = "disc"
circle = { radius = 0.2, segments = 12 }
spacing = 0.1
position = [0.0, 1.5, 0.0]

[[piece]]
contour = [[0, 0], [0.4, 0], [0.4, 0.3], [0, 0.3]]
holes = [[[0.1, 0.1], [0.2, 0.1], [0.2, 0.2]]]
spacing = 0.1
"#;

const SCENE_SETTLE: &str = r#"[simulation]
until = "settled"
max_steps = 100
grid = [4, 4, 4]
frames_every = 5
[simulation.settle]
kinetic_energy = 1e-4
duration = 0.1
[fabric]
friction = { mode = "paper", fraction = 0.3 }
[[object]]
builtin = "dress_form"
faces = 300
[[piece]]
rectangle = [0.3, 0.2]
spacing = 0.1
rotation = [-90, 0, 0]
"#;

const GARMENTCODE_SMALL: &str = r#"{
  "pattern": {
    "panels": {
      "front": {
        "vertices": [[0, 0], [40, 0], [40, 60], [0, 60]],
        "edges": [
          {"endpoints": [0, 1]},
          {"endpoints": [1, 2], "curvature": [0.5, 0.1]},
          {"endpoints": [2, 3]},
          {"endpoints": [3, 0]}
        ],
        "translation": [0, 100, 20],
        "rotation": [0, 0, 0]
      },
      "back": {
        "vertices": [[0, 0], [40, 0], [40, 60], [0, 60]],
        "edges": [
          {"endpoints": [0, 1]},
          {"endpoints": [1, 2]},
          {"endpoints": [2, 3]},
          {"endpoints": [3, 0]}
        ],
        "translation": [0, 100, -20],
        "rotation": [0, 180, 0]
      }
    },
    "stitches": [
      [{"panel": "front", "edge": 1}, {"panel": "back", "edge": 3}]
    ]
  },
  "properties": {"units_in_meter": 100}
}
"#;

const SVG_SMALL: &str = r#"<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="100mm" viewBox="0 0 200 100">
  <g id="front"><path d="M 10 10 L 90 10 Q 95 50 90 90 L 10 90 Z"/></g>
  <g id="back"><path d="M110,10 h80 v80 C 150 100 130 100 110 90 z" transform="translate(1 2) rotate(3)"/></g>
  <rect x="5" y="5" width="20" height="10"/>
</svg>
"#;

/// Small inputs written here: valid files and near misses of each format.
fn builtin_seeds(target: Target) -> Vec<Vec<u8>> {
    let strs: Vec<String> = match target {
        Target::Obj => vec![
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".into(),
            "# quad and polygon\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\nvt 0 0\nvn 0 0 1\ng g1\nusemtl m\ns off\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -1 -4 -2 \\\n -3\no o\nl 1 2\n".into(),
            "v 0 0 0 1\nv 1e308 0 0\nv 0 -1e308 0\nv 0 0 1e-308\nf 1 2 3\nf 1 3 4\nf 1 1 2\n".into(),
        ],
        Target::Stl => {
            let text: Vec<String> = vec![
                "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n".into(),
                "solid\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n      vertex 0 1 0\n    endloop\n  endfacet\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n      vertex 2 0 0\n    endloop\n  endfacet\nendsolid\n".into(),
            ];
            let tri = TriMesh {
                positions: vec![
                    glam_vec(0.0, 0.0, 0.0),
                    glam_vec(1.0, 0.0, 0.0),
                    glam_vec(0.0, 1.0, 0.0),
                ],
                triangles: vec![[0, 1, 2], [0, 2, 1]],
            };
            // A binary STL whose header starts with "solid", as exporters write.
            let mut solid_header = binary_stl(&tri);
            solid_header[..5].copy_from_slice(b"solid");
            return text
                .into_iter()
                .map(String::into_bytes)
                .chain([solid_header, binary_stl(&tri)])
                .collect();
        }
        Target::Ply => {
            let tri = TriMesh {
                positions: vec![
                    glam_vec(0.0, 0.0, 0.0),
                    glam_vec(1.0, 0.0, 0.0),
                    glam_vec(0.0, 1.0, 0.0),
                    glam_vec(1.0, 1.0, 0.0),
                ],
                triangles: vec![[0, 1, 2], [1, 3, 2]],
            };
            let big_endian = String::from_utf8(ply(&tri, false))
                .unwrap()
                .replace("ascii", "binary_big_endian");
            let mut v = vec![ply(&tri, false), ply(&tri, true)];
            let mut be = big_endian.split("end_header\n").next().unwrap().to_string();
            be.push_str("end_header\n");
            let mut be = be.into_bytes();
            for p in &tri.positions {
                for c in p.to_array() {
                    be.extend_from_slice(&(c as f32).to_be_bytes());
                }
            }
            for t in &tri.triangles {
                be.push(3);
                for i in t {
                    be.extend_from_slice(&(*i as i32).to_be_bytes());
                }
            }
            v.push(be);
            v.push(
                b"ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nelement face 1\nproperty list uint8 uint32 vertex_index\nproperty float quality\nelement edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n0 0 0 255\n1 0 0 0\n1 1 0 7\n0 1 0 9\n4 0 1 2 3 0.5\n0 1\n"
                    .to_vec(),
            );
            return v;
        }
        Target::FaceList => vec![
            "# x y z of 3 or 4 corners\n0 0 0 1 0 0 0 1 0\n0 0 0, 1 0 0, 1 1 0, 0 1 0\n\n1 1 1 1 1 1 1 1 1\n".into(),
            "0 0 0 1e308 0 0 0 -1e308 0\n0 0 0 1 0 0 0 1 0\n".into(),
        ],
        Target::GarmentCode => vec![GARMENTCODE_SMALL.into()],
        Target::Svg => vec![SVG_SMALL.into()],
        Target::Dxf => vec![],
        Target::Scene | Target::SceneBuild => {
            let mut v: Vec<Vec<u8>> = vec![
                SCENE_SMALL.as_bytes().to_vec(),
                SCENE_SETTLE.as_bytes().to_vec(),
                b"[[piece]]\nrectangle = [1, 1]\nspacing = 0.25\n".to_vec(),
            ];
            v.extend(doc_scenes());
            return v;
        }
    };
    strs.into_iter().map(String::into_bytes).collect()
}

fn glam_vec(x: f64, y: f64, z: f64) -> muslin_core::DVec3 {
    muslin_core::DVec3::new(x, y, z)
}

/// Tokens the mutator splices in: keywords and numbers at the edges.
pub fn dictionary(target: Target) -> &'static [&'static [u8]] {
    const NUMBERS: &[&[u8]] = &[
        b"0",
        b"-1",
        b"1e400",
        b"1e308",
        b"-1e308",
        b"nan",
        b"inf",
        b"-0",
        b"4294967295",
        b"4294967296",
        b"18446744073709551616",
        b"2147483648",
        b"1e-320",
        b"0x10",
        b"\n",
        b" ",
        b"\t",
        b"\r\n",
        b"\\\n",
    ];
    match target {
        Target::Obj => &[
            b"v ",
            b"f ",
            b"vt ",
            b"vn ",
            b"g ",
            b"o ",
            b"l ",
            b"#",
            b"/",
            b"//",
            b"-2",
            b"f 1 2 3\n",
            b"v 1e308 1e308 1e308\n",
            b"0",
            b"1e400",
            b"nan",
            b"\\\n",
            b"4294967296",
            b"-0",
        ],
        Target::Stl => &[
            b"solid",
            b"facet normal",
            b"outer loop",
            b"vertex",
            b"endloop",
            b"endfacet",
            b"endsolid",
            b"\xff\xff\xff\xff",
            b"\x00\x00\xc0\x7f",
            b"\x00\x00\x80\x7f",
            b"1e400",
            b"nan",
            b"1e38",
            b"\x00\x00\x00\x00",
        ],
        Target::Ply => &[
            b"ply\n",
            b"format ascii 1.0\n",
            b"format binary_little_endian 1.0\n",
            b"format binary_big_endian 1.0\n",
            b"element vertex ",
            b"element face ",
            b"property float x\n",
            b"property list uchar int vertex_indices\n",
            b"property list uint uint vertex_indices\n",
            b"property double ",
            b"end_header\n",
            b"comment ",
            b"obj_info ",
            b"4294967295",
            b"255",
            b"-1",
            b"\xff\xff\xff\xff",
            b"\x00\x00\xc0\x7f",
            b"nan",
            b"1e400",
        ],
        Target::FaceList => NUMBERS,
        Target::GarmentCode => &[
            b"\"pattern\"",
            b"\"panels\"",
            b"\"vertices\"",
            b"\"edges\"",
            b"\"endpoints\"",
            b"\"curvature\"",
            b"\"translation\"",
            b"\"rotation\"",
            b"\"stitches\"",
            b"\"panel\"",
            b"\"edge\"",
            b"\"properties\"",
            b"\"units_in_meter\"",
            b"\"label\"",
            b"{",
            b"}",
            b"[",
            b"]",
            b",",
            b":",
            b"null",
            b"1e308",
            b"1e400",
            b"-1",
            b"0",
            b"4294967296",
            b"NaN",
        ],
        Target::Svg => &[
            b"<svg",
            b"</svg>",
            b"<path d=\"",
            b"<g ",
            b"</g>",
            b"<rect ",
            b"<polygon points=\"",
            b"transform=\"",
            b"matrix(",
            b"scale(",
            b"viewBox=\"",
            b"width=\"",
            b"mm",
            b"in",
            b"M",
            b"L",
            b"C",
            b"Q",
            b"A",
            b"Z",
            b"h",
            b"v",
            b"1e308",
            b"1e400",
            b"-1",
            b"0",
            b"nan",
            b"\"",
        ],
        Target::Dxf => &[
            b"  0\n",
            b"SECTION\n",
            b"ENTITIES\n",
            b"ENDSEC\n",
            b"EOF\n",
            b"POLYLINE\n",
            b"VERTEX\n",
            b"SEQEND\n",
            b"LINE\n",
            b"BLOCK\n",
            b"ENDBLK\n",
            b"INSERT\n",
            b"  8\n",
            b" 10\n",
            b" 20\n",
            b" 30\n",
            b" 66\n",
            b" 70\n",
            b"999\n",
            b"1e308",
            b"1e400",
            b"-1",
            b"0",
            b"nan",
            b"\r\n",
        ],
        Target::Scene | Target::SceneBuild => &[
            b"[[piece]]\n",
            b"[[object]]\n",
            b"[simulation]\n",
            b"[fabric]\n",
            b"[simulation.settle]\n",
            b"spacing = ",
            b"rectangle = [1, 1]\n",
            b"circle = { radius = 1, segments = 3 }\n",
            b"contour = [[0, 0], [1, 0], [0, 1]]\n",
            b"holes = [[[0.1, 0.1], [0.2, 0.1], [0.1, 0.2]]]\n",
            b"builtin = \"sphere\"\n",
            b"builtin = \"dress_form\"\n",
            b"builtin = \"box\"\n",
            b"builtin = \"plane\"\n",
            b"file = \"a.obj\"\n",
            b"faces = ",
            b"radius = ",
            b"size = [1, 1, 1]\n",
            b"unit = \"mm\"\n",
            b"up = \"z\"\n",
            b"scale = ",
            b"position = [1e308, 0, 0]\n",
            b"rotation = [1e308, 0, 0]\n",
            b"pins = [[0, 0]]\n",
            b"grain_angle = ",
            b"dt = ",
            b"steps = ",
            b"until = \"settled\"\n",
            b"max_steps = ",
            b"grid = [1, 1, 1]\n",
            b"gravity = [0, 1e308, 0]\n",
            b"1e308",
            b"-1e308",
            b"nan",
            b"inf",
            b"1e-300",
            b"0",
            b"-1",
            b"\"",
            b"[",
            b"]",
            b"{",
            b"}",
            b"=",
            b",",
            b"\n",
            b"1e400",
            b"18446744073709551615",
            b"center = true\n",
            b"center = [0, 0, 0]\n",
            b"friction = { mode = \"coulomb\", static = 0.5, kinetic = 0.3 }\n",
            b"density = ",
            b"thickness = ",
        ],
    }
}
