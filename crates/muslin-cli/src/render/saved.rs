//! Reading a saved output folder back: cloth.obj (a group per piece),
//! object.obj, report.json, frames/index.json with its PLY frames, and the
//! rest lengths and contact pressures kept in index.html's data block.
//! These read what muslin writes (docs/cli.md, "Outputs"), not any OBJ or PLY.

use super::{base64, RunView, Span};
use crate::error::CliError;
use glam::Vec3;
use serde_json::Value;
use std::path::Path;

fn read_text(path: &Path) -> Result<String, CliError> {
    std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("cannot read {}: {e}", path.display())))
}

/// A mesh of muslin's OBJ output: positions, triangles, groups.
pub struct ObjMesh {
    pub positions: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
    pub groups: Vec<Span>,
}

/// Reads `v x y z`, `g name` and `f a b c` records (1-based; `a/…` forms
/// accepted); a group's particles are the span of the vertices its faces use.
pub fn read_obj(path: &Path) -> Result<ObjMesh, CliError> {
    let text = read_text(path)?;
    let bad =
        |line: usize, what: &str| CliError::input(format!("{}:{line}: {what}", path.display()));
    let mut mesh = ObjMesh {
        positions: Vec::new(),
        triangles: Vec::new(),
        groups: Vec::new(),
    };
    let mut in_group = false;
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let c: Vec<f32> = words
                    .take(3)
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad(i + 1, "expected `v x y z` with numbers"))?;
                if c.len() != 3 {
                    return Err(bad(i + 1, "expected `v x y z`"));
                }
                mesh.positions.push(Vec3::new(c[0], c[1], c[2]));
            }
            Some("g") => {
                // A bare `g` is the default group: faces after it belong to
                // no piece (muslin's writer ends each piece with one).
                let name = words.collect::<Vec<_>>().join(" ");
                in_group = !name.is_empty();
                if in_group {
                    let start = mesh.triangles.len();
                    mesh.groups.push(Span {
                        name,
                        particles: 0..0,
                        triangles: start..start,
                    });
                }
            }
            Some("f") => {
                let v: Vec<u32> = words
                    .map(|w| w.split('/').next().unwrap_or("").parse::<u32>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad(i + 1, "expected `f a b c` with vertex numbers"))?;
                if v.len() != 3
                    || v.iter()
                        .any(|&x| x == 0 || x as usize > mesh.positions.len())
                {
                    return Err(bad(
                        i + 1,
                        "expected a triangle of three vertices defined above",
                    ));
                }
                mesh.triangles.push([v[0] - 1, v[1] - 1, v[2] - 1]);
                if let Some(group) = mesh.groups.last_mut().filter(|_| in_group) {
                    group.triangles.end = mesh.triangles.len();
                }
            }
            _ => {}
        }
    }
    if mesh.groups.is_empty() {
        mesh.groups.push(Span {
            name: "cloth".into(),
            particles: 0..0,
            triangles: 0..mesh.triangles.len(),
        });
    }
    for group in &mut mesh.groups {
        let used = mesh.triangles[group.triangles.clone()].iter().flatten();
        let (lo, hi) = used.fold((u32::MAX, 0), |(lo, hi), &v| (lo.min(v), hi.max(v + 1)));
        group.particles = if lo <= hi {
            lo as usize..hi as usize
        } else {
            0..0
        };
    }
    Ok(mesh)
}

/// report.json as JSON, or `None` when the folder has none.
pub fn read_report(dir: &Path) -> Result<Option<Value>, CliError> {
    let path = dir.join("report.json");
    if !path.is_file() {
        return Ok(None);
    }
    serde_json::from_str(&read_text(&path)?)
        .map(Some)
        .map_err(|e| CliError::input(format!("{}: {e}", path.display())))
}

/// Recorded frames: positions [m] per frame, with their step and time [s].
pub struct Frames {
    pub steps: Vec<u64>,
    pub times_s: Vec<f64>,
    pub positions: Vec<Vec<Vec3>>,
}

/// Positions of a binary little-endian PLY written by muslin (`float x y z`
/// first in each vertex); `particles` is the count expected.
pub fn read_frame_ply(path: &Path, particles: usize) -> Result<Vec<Vec3>, CliError> {
    let bytes = std::fs::read(path)
        .map_err(|e| CliError::input(format!("cannot read {}: {e}", path.display())))?;
    let bad = |what: String| CliError::input(format!("{}: {what}", path.display()));
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .ok_or_else(|| bad("expected a PLY header ending in end_header".into()))?;
    let header = String::from_utf8_lossy(&bytes[..end]);
    if !header.contains("format binary_little_endian 1.0")
        || !header.contains("property float x\nproperty float y\nproperty float z\n")
    {
        return Err(bad(
            "expected muslin's binary little-endian PLY with float x y z".into(),
        ));
    }
    let count: usize = header
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .and_then(|n| n.trim().parse().ok())
        .ok_or_else(|| bad("expected `element vertex N`".into()))?;
    let stride = header
        .split("element vertex")
        .nth(1)
        .map(|rest| {
            rest.lines()
                .take_while(|l| !l.starts_with("element"))
                .filter(|l| l.starts_with("property float"))
                .count()
        })
        .unwrap_or(3)
        * 4;
    if count != particles {
        return Err(bad(format!(
            "expected {particles} vertices (the cloth's), found {count}"
        )));
    }
    let body = &bytes[end + 11..];
    if body.len() < count * stride {
        return Err(bad(format!(
            "expected {} bytes of vertices, found {}",
            count * stride,
            body.len()
        )));
    }
    let f = |o: usize| f32::from_le_bytes([body[o], body[o + 1], body[o + 2], body[o + 3]]);
    Ok((0..count)
        .map(|i| Vec3::new(f(i * stride), f(i * stride + 4), f(i * stride + 8)))
        .collect())
}

/// The frames listed in DIR/frames/index.json, or `None` when there is no
/// index or it lists none.
pub fn read_frames(dir: &Path, particles: usize) -> Result<Option<Frames>, CliError> {
    let path = dir.join("frames/index.json");
    if !path.is_file() {
        return Ok(None);
    }
    let index: Value = serde_json::from_str(&read_text(&path)?)
        .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    let list = index["frames"].as_array().cloned().unwrap_or_default();
    let mut frames = Frames {
        steps: Vec::new(),
        times_s: Vec::new(),
        positions: Vec::new(),
    };
    for entry in &list {
        let file = entry["file"].as_str().ok_or_else(|| {
            CliError::input(format!(
                "{}: expected a `file` in every frame",
                path.display()
            ))
        })?;
        frames
            .positions
            .push(read_frame_ply(&dir.join(file), particles)?);
        frames.steps.push(entry["step"].as_u64().unwrap_or(0));
        frames.times_s.push(entry["time_s"].as_f64().unwrap_or(0.0));
    }
    Ok((!frames.positions.is_empty()).then_some(frames))
}

/// The data block of DIR/index.html, or `None` when there is no page.
pub fn read_page_data(dir: &Path) -> Result<Option<Value>, CliError> {
    let path = dir.join("index.html");
    if !path.is_file() {
        return Ok(None);
    }
    let html = read_text(&path)?;
    let open = r#"<script type="application/json" id="muslin-data">"#;
    let Some(start) = html.find(open).map(|i| i + open.len()) else {
        return Ok(None);
    };
    let end = start
        + html[start..]
            .find("</script>")
            .unwrap_or(html.len() - start);
    serde_json::from_str(&html[start..end])
        .map(Some)
        .map_err(|e| CliError::input(format!("{}: the data block: {e}", path.display())))
}

fn f32_array(value: &Value, len: usize) -> Option<Vec<f32>> {
    let bytes = base64::decode(value.as_str()?)?;
    (bytes.len() == 4 * len).then(|| {
        bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    })
}

/// The final state of a saved run: DIR/cloth.obj, DIR/object.obj when
/// present, and the rest lengths and contact pressures of DIR/index.html
/// when it has them for this cloth.
pub fn read_run(dir: &Path) -> Result<RunView, CliError> {
    let cloth = read_obj(&dir.join("cloth.obj"))?;
    let mut view = RunView {
        cloth: cloth.positions,
        triangles: cloth.triangles,
        pieces: cloth.groups,
        ..RunView::default()
    };
    let object_path = dir.join("object.obj");
    if object_path.is_file() {
        let object = read_obj(&object_path)?;
        view.object_positions = object.positions;
        view.object_triangles = object.triangles;
        view.objects = object.groups;
    }
    if let Some(data) = read_page_data(dir)? {
        let cloth = &data["cloth"];
        let t = view.triangles.len();
        view.rest_edges = f32_array(&cloth["rest_edges"], 3 * t)
            .map(|r| r.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect());
        view.contact_pressure = f32_array(&cloth["contact_pressure"], view.cloth.len());
    }
    Ok(view)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A saved run's pieces were coloured as if every other piece existed
    /// (the writer's bare `g` after each piece was read as a group).
    #[test]
    fn bare_group_lines_end_a_piece_and_start_none() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cloth.obj");
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n\
                    g front\nf 1 2 3\ng\ng back\nf 2 4 3\ng\n";
        std::fs::write(&path, text).unwrap();
        let mesh = read_obj(&path).unwrap();
        let names: Vec<&str> = mesh.groups.iter().map(|g| g.name.as_str()).collect();
        assert_eq!(names, ["front", "back"]);
        assert_eq!(mesh.groups[1].triangles, 1..2);
    }
}
