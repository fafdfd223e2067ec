//! Seeing a run: the self-contained viewer page (`DIR/index.html`) and
//! software-rendered pictures (`DIR/preview.png`, `muslin render`); see
//! docs/viewer.md.
//!
//! Both draw a [`RunView`]: the cloth and the objects of one state, with the
//! rest lengths and contact pressures the fit maps need. It comes from a
//! finished [`Simulation`] or from a saved output folder ([`saved`]).

pub mod base64;
pub mod colors;
pub mod page;
pub mod preview;
pub mod raster;
pub mod saved;

use crate::error::CliError;
use glam::Vec3;
use muslin_core::Simulation;
use muslin_formats::scenes::BuiltScene;
use std::ops::Range;
use std::path::Path;

/// A named run of triangles (a cloth piece, an object).
#[derive(Clone, Debug, PartialEq)]
pub struct Span {
    pub name: String,
    pub particles: Range<usize>,
    pub triangles: Range<usize>,
}

/// What the viewer and the rasterizer draw.
#[derive(Clone, Debug, Default)]
pub struct RunView {
    /// Cloth positions [m], shape (particle_count,).
    pub cloth: Vec<Vec3>,
    /// Cloth triangles, shape (triangle_count,).
    pub triangles: Vec<[u32; 3]>,
    /// The cloth pieces, in triangle order.
    pub pieces: Vec<Span>,
    /// The objects, all in one mesh [m].
    pub object_positions: Vec<Vec3>,
    pub object_triangles: Vec<[u32; 3]>,
    pub objects: Vec<Span>,
    /// Rest length of each triangle's edges (v0v1, v1v2, v2v0) [m], shape
    /// (triangle_count,), when known.
    pub rest_edges: Option<Vec<[f32; 3]>>,
    /// Normal contact pressure on each particle [Pa], shape
    /// (particle_count,), when known.
    pub contact_pressure: Option<Vec<f32>>,
}

/// Colour mode of a picture (the viewer has the same ones, and `seams`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ColorMode {
    /// A colour per pattern piece.
    Fabric,
    /// Largest edge stretch of each face relative to rest [%].
    Strain,
    /// Contact pressure on the body [Pa].
    Contact,
}

impl RunView {
    /// The final state of `sim`, with the objects of `scene`.
    pub fn from_simulation(scene: &BuiltScene, sim: &Simulation) -> RunView {
        let model = &sim.model;
        let v3 = |p: &glam::DVec3| p.as_vec3();
        let rest_edges = model
            .triangles
            .iter()
            .map(|&[a, b, c]| {
                let r = |i: u32, j: u32| {
                    (model.rest[j as usize] - model.rest[i as usize]).length() as f32
                };
                [r(a, b), r(b, c), r(c, a)]
            })
            .collect();
        let contact_pressure = muslin_core::fit::particle_pressure(model, &sim.state)
            .into_iter()
            .map(|p| p as f32)
            .collect();
        let mut view = RunView {
            cloth: sim.state.positions.iter().map(v3).collect(),
            triangles: model.triangles.clone(),
            pieces: model
                .pieces
                .iter()
                .map(|p| Span {
                    name: p.name.clone(),
                    particles: p.particles.clone(),
                    triangles: p.triangles.clone(),
                })
                .collect(),
            rest_edges: Some(rest_edges),
            contact_pressure: Some(contact_pressure),
            ..RunView::default()
        };
        for (name, mesh) in &scene.builder.objects {
            let first = view.object_positions.len() as u32;
            let start = view.object_triangles.len();
            view.object_positions.extend(mesh.positions.iter().map(v3));
            view.object_triangles.extend(
                mesh.triangles
                    .iter()
                    .map(|t| [t[0] + first, t[1] + first, t[2] + first]),
            );
            view.objects.push(Span {
                name: name.clone(),
                particles: first as usize..view.object_positions.len(),
                triangles: start..view.object_triangles.len(),
            });
        }
        view
    }
}

/// Writes `DIR/index.html` (the viewer with the run's data, frames read back
/// from `DIR/frames`) and `DIR/preview.png` (front, side, back). Called last
/// when a run writes its outputs, so report.json and frames/index.json are
/// already there.
pub fn write_run_views(dir: &Path, scene: &BuiltScene, sim: &Simulation) -> Result<(), CliError> {
    let view = RunView::from_simulation(scene, sim);
    page::write_page(dir, &view)?;
    preview::write_preview(dir, &view)
}
