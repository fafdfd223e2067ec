//! `DIR/index.html`: the viewer page (viewer/dist/index.html, built by
//! `npm run build` in viewer/) with one run's data in its
//! `<script type="application/json" id="muslin-data">` block, so the page
//! is self-contained. The data format ("muslin-viewer-1") is in
//! docs/viewer.md and viewer/src/data.ts.
//!
//! Frames are the bulk: 50 000 particles × 300 frames are 180 MB as f32.
//! They are quantised to u16 over the bounding box of all frames (2 m /
//! 65 535 ≈ 0.03 mm), stored as the difference from the previous frame
//! (zigzag-coded), split into a low-byte and a high-byte plane and
//! zlib-compressed: the high plane is almost all zeros, the low one small
//! steps (measured sizes in docs/viewer.md).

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
    let mut previous = vec![0u16; per];
    for (f, frame) in frames.positions.iter().enumerate() {
        for (i, p) in frame.iter().enumerate() {
            for c in 0..3 {
                let q = ((p[c] - min[c]) / quantum[c]).round().clamp(0.0, 65535.0) as u16;
                let k = 3 * i + c;
                let delta = q.wrapping_sub(previous[k]) as i16;
                let zigzag = ((delta << 1) ^ (delta >> 15)) as u16;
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
        "encoding": "u16-zigzag-delta-planes-zlib",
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
