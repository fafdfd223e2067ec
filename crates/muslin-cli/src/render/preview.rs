//! Pictures of a state: front, side and back views with a colour mode
//! (`DIR/preview.png`, `muslin render`).

use super::colors::{self, BODY, NEUTRAL, PIECES};
use super::raster::{Camera, Canvas, Mesh};
use super::{ColorMode, RunView};
use crate::error::CliError;
use glam::Vec3;
use muslin_formats::write_atomic_bytes;
use std::path::Path;

/// A camera direction of the viewer's buttons.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ViewSide {
    /// From +Z (the dress form faces +Z).
    Front,
    /// From +X.
    Side,
    /// From −Z.
    Back,
}

impl ViewSide {
    pub const ALL: [ViewSide; 3] = [ViewSide::Front, ViewSide::Side, ViewSide::Back];

    /// Direction from the target to the eye (slightly from above, as the viewer).
    fn direction(self) -> Vec3 {
        match self {
            ViewSide::Front => Vec3::new(0.0, 0.12, 1.0),
            ViewSide::Side => Vec3::new(1.0, 0.12, 0.0),
            ViewSide::Back => Vec3::new(0.0, 0.12, -1.0),
        }
    }
}

/// How much nearer the eye the cloth is drawn than it is [m]
/// ([`Mesh::toward_eye`]).
const CLOTH_OFFSET_M: f32 = 0.004;

/// Size of one view in the preview [px].
pub const PREVIEW_SIZE: (usize, usize) = (400, 600);

/// Largest edge stretch of every face relative to rest (l/L − 1), as the
/// viewer's strain map; `None` without rest lengths.
pub fn face_strain(view: &RunView) -> Option<Vec<f32>> {
    let rest = view.rest_edges.as_ref()?;
    Some(
        view.triangles
            .iter()
            .zip(rest)
            .map(|(tri, rest)| {
                (0..3)
                    .filter(|&e| rest[e] > 0.0)
                    .map(|e| {
                        let a = view.cloth[tri[e] as usize];
                        let b = view.cloth[tri[(e + 1) % 3] as usize];
                        (b - a).length() / rest[e] - 1.0
                    })
                    .fold(0.0f32, f32::max)
            })
            .collect(),
    )
}

/// One linear colour per cloth face for `mode`; an error names what the
/// saved data lacks.
pub fn face_colors(view: &RunView, mode: ColorMode) -> Result<Vec<[f32; 3]>, String> {
    let t = view.triangles.len();
    match mode {
        ColorMode::Fabric => {
            let mut colors = vec![PIECES[0]; t];
            for (i, piece) in view.pieces.iter().enumerate() {
                let end = piece.triangles.end.min(t);
                let start = piece.triangles.start.min(end);
                colors[start..end].fill(PIECES[i % PIECES.len()]);
            }
            Ok(colors)
        }
        ColorMode::Strain => {
            let strain = face_strain(view).ok_or("no rest lengths for a strain map")?;
            let scale = colors::scale_of(&strain, 0.02);
            Ok(strain.iter().map(|&s| colors::ramp(s / scale)).collect())
        }
        ColorMode::Contact => {
            let pressure = view
                .contact_pressure
                .as_ref()
                .ok_or("no contact forces for a contact map")?;
            let faces: Vec<f32> = view
                .triangles
                .iter()
                .map(|tri| tri.iter().map(|&v| pressure[v as usize]).sum::<f32>() / 3.0)
                .collect();
            let touching: Vec<f32> = faces.iter().copied().filter(|&p| p > 0.0).collect();
            let scale = colors::scale_of(&touching, 1e-3);
            Ok(faces
                .iter()
                .map(|&p| {
                    if p > 0.0 {
                        colors::ramp(p / scale)
                    } else {
                        NEUTRAL
                    }
                })
                .collect())
        }
    }
}

/// Renders `sides` next to each other, each `size` (width, height) pixels.
pub fn render(
    view: &RunView,
    mode: ColorMode,
    sides: &[ViewSide],
    size: (usize, usize),
) -> Result<Canvas, String> {
    let cloth_colors = face_colors(view, mode)?;
    let body_colors = vec![BODY; view.object_triangles.len()];
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in view.cloth.iter().chain(&view.object_positions) {
        min = min.min(*p);
        max = max.max(*p);
    }
    if min.x > max.x {
        return Err("nothing to draw".into());
    }
    let mut picture = Canvas::new(size.0 * sides.len(), size.1);
    for (i, &side) in sides.iter().enumerate() {
        let camera = Camera::framing(min, max, side.direction());
        let mut canvas = Canvas::new(size.0, size.1);
        canvas.draw(
            &camera,
            &Mesh {
                positions: &view.object_positions,
                triangles: &view.object_triangles,
                face_colors: &body_colors,
                toward_eye: 0.0,
            },
        );
        canvas.draw(
            &camera,
            &Mesh {
                positions: &view.cloth,
                triangles: &view.triangles,
                face_colors: &cloth_colors,
                toward_eye: CLOTH_OFFSET_M,
            },
        );
        picture.blit(&canvas, i * size.0);
    }
    Ok(picture)
}

/// Writes a picture as PNG, atomically.
pub fn write_png(path: &Path, canvas: &Canvas) -> Result<(), CliError> {
    let bytes = canvas.to_png().map_err(|e| {
        CliError::failure(format!("{}: cannot encode the PNG: {e}", path.display()))
    })?;
    write_atomic_bytes(path, &bytes).map_err(CliError::output)
}

/// `DIR/preview.png`: front, side and back in fabric colours.
pub fn write_preview(dir: &Path, view: &RunView) -> Result<(), CliError> {
    let canvas = render(view, ColorMode::Fabric, &ViewSide::ALL, PREVIEW_SIZE)
        .map_err(|e| CliError::failure(format!("preview.png: {e}")))?;
    write_png(&dir.join("preview.png"), &canvas)
}
