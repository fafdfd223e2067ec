//! The fit report: where a garment pulls and where it presses on the body
//! (report.json `fit`).
//!
//! Strain per face comes from the membrane's deformation gradient
//! `F = [w_u w_v]` (warp and weft columns, [`crate::model::Membrane`]): the
//! principal stretches are the square roots of the eigenvalues of the
//! right Cauchy–Green tensor `C = FᵀF`, and a face's strain is its larger
//! principal stretch minus one (0.05 = the fabric is 5 % longer than cut in
//! its most stretched direction; negative = compressed in every direction).
//! Warp and weft strains are `|w_u| − 1` and `|w_v| − 1`. Unlike the
//! per-edge stretch of `max_strain`, this does not depend on how the piece
//! was triangulated.
//!
//! Pressure on the body per face is the normal contact force of its
//! particles ([`crate::State::contact_forces`], N) over their share of the
//! cloth's area ([`crate::Model::particle_area`], m²), averaged over the
//! face's three particles [Pa].

use crate::model::Model;
use crate::state::State;
use serde::Serialize;

/// Per-piece summary and per-face maps of the fit.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct FitReport {
    /// One per piece, in the model's order.
    pub pieces: Vec<PieceFit>,
    /// Larger principal stretch − 1 of each cloth triangle (same order as
    /// the saved cloth mesh's faces) [1].
    pub face_strain: Vec<f32>,
    /// Contact pressure on the body of each cloth triangle [Pa].
    pub face_pressure_pa: Vec<f32>,
}

/// The fit of one piece.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PieceFit {
    pub name: String,
    pub triangles: usize,
    /// Rest area [m²].
    pub area_m2: f64,
    /// Area-weighted mean of the face strain [1].
    pub mean_strain: f64,
    /// 95th percentile of the face strain by area [1].
    pub p95_strain: f64,
    pub max_strain: f64,
    /// Smallest principal stretch − 1 over the faces (most compressed) [1].
    pub min_strain: f64,
    /// Area-weighted mean warp and weft strain [1].
    pub mean_warp_strain: f64,
    pub mean_weft_strain: f64,
    /// Share of the piece's area whose particles touch an object [1].
    pub contact_fraction: f64,
    /// Cloth area touching an object [m²].
    pub contact_area_m2: f64,
    /// Mean pressure over the touching area, and the largest [Pa].
    pub mean_pressure_pa: f64,
    pub max_pressure_pa: f64,
    /// Total normal force on the objects [N].
    pub contact_force_n: f64,
}

/// Strains of one membrane at `positions`: (larger principal − 1, smaller
/// principal − 1, warp, weft).
fn membrane_strain(model: &Model, m: usize, positions: &[glam::DVec3]) -> [f64; 4] {
    let e = &model.membranes[m];
    let [a, b, c] = e.vertices.map(|v| positions[v as usize]);
    let (wu, wv) = e.columns(b - a, c - a);
    let (c11, c22, c12) = (wu.length_squared(), wv.length_squared(), wu.dot(wv));
    let mean = 0.5 * (c11 + c22);
    let radius = (0.25 * (c11 - c22).powi(2) + c12 * c12).sqrt();
    let high = (mean + radius).sqrt();
    let low = (mean - radius).max(0.0).sqrt();
    [high - 1.0, low - 1.0, wu.length() - 1.0, wv.length() - 1.0]
}

/// Contact pressure on the objects per particle [Pa]: its normal contact
/// force over the fabric area it stands for.
pub fn particle_pressure(model: &Model, state: &State) -> Vec<f64> {
    state
        .contact_forces
        .iter()
        .zip(&model.particle_area)
        .map(|(&f, &area)| if area > 0.0 { f / area } else { 0.0 })
        .collect()
}

/// The fit of every piece of `model` in `state`.
pub fn fit_report(model: &Model, state: &State) -> FitReport {
    let positions = &state.positions;
    let pressure = particle_pressure(model, state);
    // In contact: resting on a face, or pushed by one in the last step.
    let touching = |i: usize| state.contacts[i].is_some() || state.contact_forces[i] > 0.0;
    let strains: Vec<[f64; 4]> = (0..model.membranes.len())
        .map(|m| membrane_strain(model, m, positions))
        .collect();
    let face_pressure: Vec<f64> = model
        .triangles
        .iter()
        .map(|t| t.iter().map(|&v| pressure[v as usize]).sum::<f64>() / 3.0)
        .collect();
    let pieces = model
        .pieces
        .iter()
        .map(|piece| {
            let faces = piece.triangles.clone();
            let area: f64 = faces.clone().map(|f| model.membranes[f].area).sum();
            let weighted = |k: usize| -> f64 {
                faces
                    .clone()
                    .map(|f| strains[f][k] * model.membranes[f].area)
                    .sum::<f64>()
                    / area.max(f64::MIN_POSITIVE)
            };
            // 95th percentile by area: sort the faces by strain.
            let mut order: Vec<usize> = faces.clone().collect();
            order.sort_by(|&a, &b| strains[a][0].total_cmp(&strains[b][0]));
            let mut acc = 0.0;
            let p95 = order
                .iter()
                .find(|&&f| {
                    acc += model.membranes[f].area;
                    acc >= 0.95 * area
                })
                .or(order.last())
                .map_or(0.0, |&f| strains[f][0]);
            let particles = piece.particles.clone();
            let (mut contact_area, mut force, mut max_pressure) = (0.0, 0.0, 0.0f64);
            for i in particles.clone().filter(|&i| touching(i)) {
                contact_area += model.particle_area[i];
                force += state.contact_forces[i];
                max_pressure = max_pressure.max(pressure[i]);
            }
            let piece_area: f64 = particles.map(|i| model.particle_area[i]).sum();
            PieceFit {
                name: piece.name.clone(),
                triangles: faces.len(),
                area_m2: area,
                mean_strain: weighted(0),
                p95_strain: p95,
                max_strain: order.last().map_or(0.0, |&f| strains[f][0]),
                min_strain: faces
                    .clone()
                    .map(|f| strains[f][1])
                    .reduce(f64::min)
                    .unwrap_or(0.0),
                mean_warp_strain: weighted(2),
                mean_weft_strain: weighted(3),
                contact_fraction: if piece_area > 0.0 {
                    contact_area / piece_area
                } else {
                    0.0
                },
                contact_area_m2: contact_area,
                mean_pressure_pa: if contact_area > 0.0 {
                    force / contact_area
                } else {
                    0.0
                },
                max_pressure_pa: max_pressure,
                contact_force_n: force,
            }
        })
        .collect();
    FitReport {
        pieces,
        face_strain: strains.iter().map(|s| s[0] as f32).collect(),
        face_pressure_pa: face_pressure.iter().map(|&p| p as f32).collect(),
    }
}
