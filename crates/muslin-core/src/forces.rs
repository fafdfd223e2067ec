//! Forces on every particle (method.md, "Fabric model"):
//! `F = m g − C r' + Σ F_kl + F_air`, with the internal interactions of
//! [`crate::model::Membrane`] (stretch, shear, their damping) and
//! [`crate::model::Bending`] (bending), air drag per triangle, the
//! seams' sewing springs ([`crate::seam`]), and while sewing the springs
//! that hold a pattern's waist where it was placed ([`Model::hold`]).
//!
//! Elements write their corner forces into a buffer in parallel; each
//! particle then sums its own entries in a fixed order. No atomics, no
//! order-dependent float sums: the same bits for any thread count.

use crate::fabric::{Friction, AIR_DENSITY};
use crate::model::Model;
use crate::seam::PairForce;
use glam::DVec3;
use rayon::prelude::*;

/// Workspace of the force stage: holds no state, can be freed at any time.
#[derive(Clone, Debug, Default)]
pub struct ForceScratch {
    /// Corner forces of the membranes, 3 per triangle [N].
    corners: Vec<DVec3>,
    /// `d_k = Σ_j w_j x_j` of each bending stencil.
    curvature: Vec<DVec3>,
    /// Each seam pair's force ([`crate::seam::PairForce`]).
    seam: Vec<PairForce>,
}

/// Items per parallel job: one job per worker for large loops, a single
/// inline job for small ones. Handing a job to the other core costs tens of
/// µs on the 2-core VMs we measure on (the sibling worker must be woken), a
/// membrane 50 ns: below ~16 000 items a loop is faster on one core.
pub(crate) fn job_len(len: usize) -> usize {
    const MIN_JOB: usize = 16_384;
    len.div_ceil(rayon::current_num_threads()).max(MIN_JOB)
}

/// What acts on the whole cloth this step: the model's, except while
/// sewing (see [`crate::seam::Sewing`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surroundings<'a> {
    /// [m/s²]
    pub gravity: DVec3,
    /// Medium damping [1/s].
    pub damping: f64,
    /// Friction against the objects.
    pub friction: Friction,
    /// Whether the held particles ([`Model::hold`]) are held.
    pub hold: bool,
    /// Per seam pair, where it meets when routed round an object
    /// ([`seam_targets`]); empty: none is.
    pub seam_targets: &'a [Option<DVec3>],
    /// The state's time [s]: where the open seams are in their closing
    /// ([`crate::seam::Seams::pair_force`]).
    pub time: f64,
}

impl Surroundings<'static> {
    /// For a state at `time` [s] whose seams closed at `closed_at`, no seam
    /// routed.
    pub fn at(model: &Model, time: f64, closed_at: &[Option<f64>]) -> Self {
        let seams = &model.seams;
        if seams.sewing(time, closed_at) {
            Surroundings {
                gravity: model.gravity * seams.sewing.gravity_while_sewing,
                damping: model.fabric.damping + seams.sewing.damping_while_sewing,
                friction: if seams.sewing.frictionless_sewing {
                    Friction::coulomb(0.0)
                } else {
                    model.fabric.friction
                },
                hold: !model.hold.is_empty(),
                seam_targets: &[],
                time,
            }
        } else {
            Surroundings {
                gravity: model.gravity,
                damping: model.fabric.damping,
                friction: model.fabric.friction,
                hold: false,
                seam_targets: &[],
                time,
            }
        }
    }

    /// The same, with the seams routed to these meeting points.
    pub fn routed(self, seam_targets: &[Option<DVec3>]) -> Surroundings<'_> {
        Surroundings {
            seam_targets,
            ..self
        }
    }
}

/// How far outside the object a seam routed around it meets [m]: about
/// where the cloth rests on it.
pub const ROUTE_CLEARANCE: f64 = 0.01;

/// Where each open seam pair meets while sewing when the straight line
/// between its two particles passes through a closed object (its midpoint
/// is inside): the object's surface point nearest that midpoint, moved
/// [`ROUTE_CLEARANCE`] out; None where the line is clear, and an empty
/// `out` outside the sewing stage. A strap placed in front of a shoulder
/// and its partner behind it then meet on top of the shoulder, where a
/// tailor sews them, instead of being dragged under the arm.
pub fn seam_targets(
    model: &Model,
    positions: &[DVec3],
    time: f64,
    seams_closed_at: &[Option<f64>],
    out: &mut Vec<Option<DVec3>>,
) {
    out.clear();
    let seams = &model.seams;
    if !seams.sewing(time, seams_closed_at) || !model.objects.iter().any(|o| o.closed) {
        return;
    }
    seams
        .pairs
        .par_iter()
        .zip(&seams.seam_of)
        .map(|([a, b], &s)| {
            if seams_closed_at[s as usize].is_some() {
                return None;
            }
            let mid = (positions[*a as usize] + positions[*b as usize]) * 0.5;
            let object = model.objects.iter().find(|o| o.contains(mid))?;
            let q = object.closest_in_rings(mid, &[0.02, 0.05, 0.1, 0.2, 0.5])?;
            Some(q + (q - mid).normalize_or_zero() * ROUTE_CLEARANCE)
        })
        .with_min_len(256)
        .collect_into_vec(out);
}

/// Computes the total force on each particle [N] into `forces` in
/// `around`; `seams_closed_at` is the state's (a closed seam's force is
/// unbounded).
pub fn compute_forces(
    model: &Model,
    positions: &[DVec3],
    velocities: &[DVec3],
    around: Surroundings,
    seams_closed_at: &[Option<f64>],
    scratch: &mut ForceScratch,
    forces: &mut [DVec3],
) {
    let fabric = &model.fabric;
    let nm = model.membranes.len();
    scratch.corners.resize(3 * nm, DVec3::ZERO);
    let (k_u, k_v, k_s, damp) = (
        fabric.stretch_warp,
        fabric.stretch_weft,
        fabric.shear,
        fabric.stretch_damping,
    );
    let drag = 0.5 * AIR_DENSITY * fabric.drag;
    scratch
        .corners
        .par_chunks_mut(3)
        .zip(model.membranes.par_iter())
        .with_min_len(job_len(nm))
        .for_each(|(out, m)| {
            let [i0, i1, i2] = m.vertices.map(|i| i as usize);
            let x0 = positions[i0];
            let (e1, e2) = (positions[i1] - x0, positions[i2] - x0);
            let [b00, b01, b10, b11] = m.rest_inverse;
            // Deformation gradient columns: F = [e1 e2] B.
            let (wu, wv) = m.columns(e1, e2);
            let (lu, lv) = (wu.length().max(1e-12), wv.length().max(1e-12));
            let (nu, nv) = (wu * lu.recip(), wv * lv.recip());
            // Their rates, for the strain-rate damping.
            let v0 = velocities[i0];
            let (r1, r2) = (velocities[i1] - v0, velocities[i2] - v0);
            let (du, dv) = m.columns(r1, r2);
            // P = ∂Ψ/∂F per rest area, columns (P_u, P_v):
            // Ψ = ½k_u(|w_u|−1)² + ½k_v(|w_v|−1)² + ½k_s(w_u·w_v)², plus the
            // dashpots d·Ċ on each condition C.
            let cu = k_u * (lu - 1.0) + damp * nu.dot(du);
            let cv = k_v * (lv - 1.0) + damp * nv.dot(dv);
            let cs = k_s * wu.dot(wv) + damp * (du.dot(wv) + wu.dot(dv));
            let pu = (nu * cu + wv * cs) * m.area;
            let pv = (nv * cv + wu * cs) * m.area;
            // f_k = −∂E/∂e_k = −Σ_j P_j B_kj; f_0 = −(f_1 + f_2).
            let f1 = -(pu * b00 + pv * b01);
            let f2 = -(pu * b10 + pv * b11);
            // Air drag on the triangle, a third to each corner:
            // F = −½ ρ C_d A (v·n)|v·n| n, v the triangle's mean velocity.
            let normal2 = e1.cross(e2); // |normal2| = 2 × area
            let area2 = normal2.length();
            let mean_v = (v0 * 3.0 + r1 + r2) * (1.0 / 3.0);
            let vn = mean_v.dot(normal2) / area2.max(1e-300);
            let f_air = normal2 * (-drag * vn * vn.abs() / 6.0);
            out[0] = f_air - (f1 + f2);
            out[1] = f_air + f1;
            out[2] = f_air + f2;
        });
    // Bending: E_k = ½|d_k|², d_k = Σ_j w_j x_j  ⇒  f_j = −w_j d_k.
    let bending = &model.bending;
    scratch.curvature.resize(bending.len(), DVec3::ZERO);
    scratch
        .curvature
        .par_iter_mut()
        .enumerate()
        .with_min_len(job_len(bending.len()))
        .for_each(|(k, d)| *d = bending.acting_curvature(k, positions, seams_closed_at));
    let Surroundings {
        gravity,
        damping,
        hold,
        ..
    } = around;
    // Seams (few pairs: one pass on this thread).
    let seams = &model.seams;
    scratch.seam.clear();
    scratch.seam.extend((0..seams.pairs.len()).map(|p| {
        let joined = seams_closed_at[seams.seam_of[p] as usize].is_some();
        let target = around.seam_targets.get(p).copied().flatten();
        seams.pair_force(p, positions, joined, target, around.time)
    }));
    let seam = &scratch.seam;
    let corners = &scratch.corners;
    let curvature = &scratch.curvature;
    let g = &model.gather;
    forces
        .par_iter_mut()
        .enumerate()
        .with_min_len(job_len(model.particle_count()))
        .for_each(|(i, f)| {
            let m = model.mass[i];
            // Gravity and the medium's damping (the paper's −C r', C = damping × m).
            let mut sum = gravity * m - velocities[i] * (damping * m);
            for &s in &g.corners[g.corner_starts[i] as usize..g.corner_starts[i + 1] as usize] {
                sum += corners[s as usize];
            }
            for &(k, w) in &g.bends[g.bend_starts[i] as usize..g.bend_starts[i + 1] as usize] {
                sum -= curvature[k as usize] * w;
            }
            for &(p, sign) in &g.seams[g.seam_starts[i] as usize..g.seam_starts[i + 1] as usize] {
                let pull = &seam[p as usize];
                sum += pull.force * sign + pull.lift;
            }
            if hold {
                sum -= (positions[i] - model.initial_positions[i]) * model.hold[i];
            }
            *f = sum;
        });
}
