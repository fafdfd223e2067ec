//! `DIR/index.html`: the viewer page (viewer/dist/index.html, built by
//! `npm run build` in viewer/) with one run's data in its
//! `<script type="application/json" id="muslin-data">` block, so the page
//! is self-contained. The data format ("muslin-viewer-1") is in
//! docs/viewer.md and viewer/src/data.ts.
//!
//! Frames are the bulk: 50 000 particles × 300 frames are 180 MB as f32.
//! They are quantised to u16 over the bounding box of all frames (2 m /
//! 65 535 ≈ 0.03 mm), each stored as its difference from a prediction
//! from the two frames before (`2·q[f-1] − q[f-2]`: constant velocity;
//! frame 1 from frame 0, frame 0 from 0), zigzag-coded, split into a
//! low-byte and a high-byte plane and zlib-compressed: the high plane is
//! almost all zeros, the low one small residuals (sizes in docs/viewer.md;
//! against the previous frame alone the high plane was a quarter non-zero
//! on a falling sheet, the page 18 % larger and slower to inflate).

use super::base64::{self, f32_bytes};
use super::saved::{self, Frames};
use super::RunView;
use crate::error::CliError;
use muslin_formats::write_atomic_bytes;
use serde_json::{json, Value};
use std::path::Path;

/// The built viewer, empty (its data block holds `null`).
pub const VIEWER_HTML: &str = include_str!("../../../../viewer/dist/index.html");

const DATA_OPEN: &str = r#"<script type="application/json" id="muslin-data">"#;

/// The viewer page holding `data`.
pub fn page_with(data: &Value) -> Result<String, CliError> {
    let start = VIEWER_HTML
        .find(DATA_OPEN)
        .map(|i| i + DATA_OPEN.len())
        .ok_or_else(|| {
            CliError::failure("the embedded viewer lacks its data block (rebuild viewer/)")
        })?;
    let end = start
        + VIEWER_HTML[start..]
            .find("</script>")
            .ok_or_else(|| CliError::failure("the embedded viewer's data block is not closed"))?;
    let json =
        serde_json::to_string(data).map_err(|e| CliError::failure(format!("viewer data: {e}")))?;
    // `<` only occurs inside JSON strings, where \u003c means the same: no
    // "</script>" can end the block early.
    let json = json.replace('<', "\\u003c");
    Ok([&VIEWER_HTML[..start], &json, &VIEWER_HTML[end..]].concat())
}

fn u32_base64(triangles: &[[u32; 3]]) -> String {
    base64::encode(
        &triangles
            .iter()
            .flatten()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<u8>>(),
    )
}

fn vec3_base64(points: &[glam::Vec3]) -> String {
    base64::encode(&f32_bytes(points.iter().flat_map(|p| p.to_array())))
}

/// `frames.encoding`, read by viewer/src/data.ts.
pub const FRAME_ENCODING: &str = "u16-zigzag-delta2-planes-zlib";

/// The encoded frames, or `None` without frames (see the module doc).
pub fn frames_json(frames: &Frames) -> Option<Value> {
    let count = frames.positions.len();
    let particles = frames.positions.first()?.len();
    let (mut min, mut max) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in frames.positions.iter().flatten() {
        for c in 0..3 {
            min[c] = min[c].min(p[c]);
            max[c] = max[c].max(p[c]);
        }
    }
    let quantum: [f32; 3] = [0, 1, 2].map(|c| ((max[c] - min[c]) / 65535.0).max(1e-9));
    let per = 3 * particles;
    let total = per * count;
    let mut planes = vec![0u8; 2 * total];
    // q of the frame before and of the one before that (0 before frame 0).
    let mut previous = vec![0u16; per];
    let mut before = vec![0u16; per];
    for (f, frame) in frames.positions.iter().enumerate() {
        for (i, p) in frame.iter().enumerate() {
            for c in 0..3 {
                let q = ((p[c] - min[c]) / quantum[c]).round().clamp(0.0, 65535.0) as u16;
                let k = 3 * i + c;
                let predicted = if f >= 2 {
                    previous[k].wrapping_mul(2).wrapping_sub(before[k])
                } else {
                    previous[k]
                };
                let residual = q.wrapping_sub(predicted) as i16;
                let zigzag = ((residual << 1) ^ (residual >> 15)) as u16;
                before[k] = previous[k];
                previous[k] = q;
                planes[f * per + k] = zigzag as u8;
                planes[total + f * per + k] = (zigzag >> 8) as u8;
            }
        }
    }
    let compressed = miniz_oxide::deflate::compress_to_vec_zlib(&planes, 3);
    Some(json!({
        "count": count,
        "particles": particles,
        "steps": frames.steps,
        "times_s": frames.times_s,
        "origin": min,
        "quantum": quantum,
        "encoding": FRAME_ENCODING,
        "data": base64::encode(&compressed),
    }))
}

/// The page's data block for `view`, with `report` (report.json) and
/// optional frames.
pub fn page_data(view: &RunView, report: &Value, frames: Option<&Frames>) -> Value {
    let spans = |spans: &[super::Span]| -> Vec<Value> {
        spans
            .iter()
            .map(|s| {
                json!({
                    "name": s.name,
                    "triangles": [s.triangles.start, s.triangles.end],
                    "particles": [s.particles.start, s.particles.end],
                })
            })
            .collect()
    };
    let object = (!view.object_triangles.is_empty()).then(|| {
        json!({
            "positions": vec3_base64(&view.object_positions),
            "triangles": u32_base64(&view.object_triangles),
            "groups": spans(&view.objects),
        })
    });
    json!({
        "format": "muslin-viewer-1",
        "cloth": {
            "positions": vec3_base64(&view.cloth),
            "triangles": u32_base64(&view.triangles),
            "pieces": spans(&view.pieces),
            "rest_edges": view.rest_edges.as_ref().map(|r| base64::encode(&f32_bytes(r.iter().flatten().copied()))),
            "contact_pressure": view.contact_pressure.as_ref().map(|p| base64::encode(&f32_bytes(p.iter().copied()))),
        },
        "object": object,
        "frames": frames.and_then(frames_json),
        "seams": report.get("seams").cloned().unwrap_or(Value::Null),
        "report": without_face_maps(report),
    })
}

/// report.json without `fit`'s per-face arrays: the page computes its own
/// maps from the positions, and the arrays would double a large run's page.
fn without_face_maps(report: &Value) -> Value {
    let mut report = report.clone();
    if let Some(fit) = report.get_mut("fit").and_then(Value::as_object_mut) {
        fit.remove("face_strain");
        fit.remove("face_pressure_pa");
    }
    report
}

/// Writes `DIR/index.html` for `view`, with DIR/report.json and the frames
/// listed in DIR/frames/index.json (when present).
pub fn write_page(dir: &Path, view: &RunView) -> Result<(), CliError> {
    let report = saved::read_report(dir)?.unwrap_or(Value::Null);
    let frames = saved::read_frames(dir, view.cloth.len())?;
    let html = page_with(&page_data(view, &report, frames.as_ref()))?;
    write_atomic_bytes(&dir.join("index.html"), html.as_bytes()).map_err(CliError::output)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The page's decoder (viewer/src/data.ts, decodeFrames and
    /// framePositions), in Rust.
    fn decode(json: &Value) -> Vec<Vec<[f32; 3]>> {
        assert_eq!(json["encoding"], FRAME_ENCODING);
        let count = json["count"].as_u64().unwrap() as usize;
        let particles = json["particles"].as_u64().unwrap() as usize;
        let deflated = base64::decode(json["data"].as_str().unwrap()).unwrap();
        let raw = miniz_oxide::inflate::decompress_to_vec_zlib(&deflated).unwrap();
        let (per, total) = (3 * particles, 3 * particles * count);
        assert_eq!(raw.len(), 2 * total);
        let mut q = vec![0u16; total];
        for k in 0..total {
            let z = u16::from(raw[k]) | u16::from(raw[total + k]) << 8;
            let residual = ((z >> 1) as i16 ^ -((z & 1) as i16)) as u16;
            let predicted = match k / per {
                0 => 0,
                1 => q[k - per],
                _ => q[k - per].wrapping_mul(2).wrapping_sub(q[k - 2 * per]),
            };
            q[k] = predicted.wrapping_add(residual);
        }
        let axis = |key: &str, c: usize| json[key][c].as_f64().unwrap() as f32;
        (0..count)
            .map(|f| {
                (0..particles)
                    .map(|i| {
                        [0, 1, 2].map(|c| {
                            axis("origin", c)
                                + f32::from(q[f * per + 3 * i + c]) * axis("quantum", c)
                        })
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn frames_round_trip_within_half_a_quantum() {
        // Falling and swinging particles: large steps (the high plane) and
        // changes of speed (the residuals), with a still one.
        let positions: Vec<Vec<glam::Vec3>> = (0..7)
            .map(|f| {
                let t = f as f32 * 0.05;
                vec![
                    glam::Vec3::new(0.0, 1.5 - 4.9 * t * t, 0.0),
                    glam::Vec3::new((10.0 * t).sin() * 0.3, 0.8, (7.0 * t).cos() * 0.2 - 0.1),
                    glam::Vec3::new(-0.4, -0.2, 0.5),
                ]
            })
            .collect();
        let frames = Frames {
            steps: (0..7).collect(),
            times_s: (0..7).map(|f| f as f64 * 0.05).collect(),
            positions,
        };
        let json = frames_json(&frames).unwrap();
        let quantum: Vec<f32> = (0..3)
            .map(|c| json["quantum"][c].as_f64().unwrap() as f32)
            .collect();
        let decoded = decode(&json);
        assert_eq!(decoded.len(), 7);
        for (f, (got, want)) in decoded.iter().zip(&frames.positions).enumerate() {
            for (i, (g, w)) in got.iter().zip(want).enumerate() {
                for c in 0..3 {
                    assert!(
                        (g[c] - w[c]).abs() <= 0.51 * quantum[c] + 1e-6,
                        "frame {f} particle {i} axis {c}: {} vs {}",
                        g[c],
                        w[c]
                    );
                }
            }
        }
    }
}
