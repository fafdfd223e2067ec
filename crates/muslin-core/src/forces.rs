//! Forces on every particle (method.md, "Fabric model"):
//! `F = m g − C r' + Σ F_kl + F_air`, with the internal interactions of
//! [`crate::model::Membrane`] (stretch, shear, their damping) and
//! [`crate::model::Bending`] (bending).
//!
//! Elements write their corner forces into a buffer in parallel; each
//! particle then sums its own slots in a fixed order. No atomics, no
//! order-dependent float sums: the same bits for any thread count.

use crate::fabric::AIR_DENSITY;
use crate::model::Model;
use glam::DVec3;
use rayon::prelude::*;

/// Workspace of the force stage: holds no state, can be freed at any time.
#[derive(Clone, Debug, Default)]
pub struct ForceScratch {
    element: Vec<DVec3>,
    /// Area-weighted normals of the cloth triangles (|n| = 2 × area) [m²].
    triangle_normals: Vec<DVec3>,
    /// Curvature vector of each bending stencil.
    curvature: Vec<DVec3>,
}

/// Parallel loops below this many items run on one thread.
const MIN_PAR: usize = 512;

/// Computes the total force on each particle [N] into `forces`.
pub fn compute_forces(
    model: &Model,
    positions: &[DVec3],
    velocities: &[DVec3],
    scratch: &mut ForceScratch,
    forces: &mut [DVec3],
) {
    let fabric = &model.fabric;
    let nm = model.membranes.len();
    scratch.element.resize(3 * nm, DVec3::ZERO);
    scratch.triangle_normals.resize(nm, DVec3::ZERO);
    let membrane_out = &mut scratch.element[..];
    let (k_u, k_v, k_s, damp) = (
        fabric.stretch_warp,
        fabric.stretch_weft,
        fabric.shear,
        fabric.stretch_damping,
    );
    membrane_out
        .par_chunks_mut(3)
        .zip(scratch.triangle_normals.par_iter_mut())
        .zip(model.membranes.par_iter())
        .with_min_len(MIN_PAR)
        .for_each(|((out, normal), m)| {
            let [i0, i1, i2] = m.vertices.map(|i| i as usize);
            let (x0, x1, x2) = (positions[i0], positions[i1], positions[i2]);
            let (e1, e2) = (x1 - x0, x2 - x0);
            *normal = e1.cross(e2);
            let [b00, b01, b10, b11] = m.rest_inverse;
            // Deformation gradient columns: F = [e1 e2] B.
            let wu = e1 * b00 + e2 * b10;
            let wv = e1 * b01 + e2 * b11;
            let (lu, lv) = (wu.length().max(1e-12), wv.length().max(1e-12));
            let (nu, nv) = (wu / lu, wv / lv);
            // Their rates, for the strain-rate damping.
            let (v0, v1, v2) = (velocities[i0], velocities[i1], velocities[i2]);
            let (r1, r2) = (v1 - v0, v2 - v0);
            let du = r1 * b00 + r2 * b10;
            let dv = r1 * b01 + r2 * b11;
            let shear = wu.dot(wv);
            let shear_rate = du.dot(wv) + wu.dot(dv);
            // P = ∂Ψ/∂F per rest area, columns (P_u, P_v):
            // Ψ = ½k_u(|w_u|−1)² + ½k_v(|w_v|−1)² + ½k_s(w_u·w_v)², plus the
            // dashpots d·Ċ on each condition C.
            let cu = k_u * (lu - 1.0) + damp * nu.dot(du);
            let cv = k_v * (lv - 1.0) + damp * nv.dot(dv);
            let cs = k_s * shear + damp * shear_rate;
            let pu = (nu * cu + wv * cs) * m.area;
            let pv = (nv * cv + wu * cs) * m.area;
            // f_k = −∂E/∂e_k = −Σ_j P_j B_kj; f_0 = −(f_1 + f_2).
            let f1 = -(pu * b00 + pv * b01);
            let f2 = -(pu * b10 + pv * b11);
            out[0] = -(f1 + f2);
            out[1] = f1;
            out[2] = f2;
        });
    // Bending: E_k = ½|d_k|², d_k = Σ_j w_j x_j  ⇒  f_j = −w_j d_k (gathered below).
    let bending = &model.bending;
    scratch.curvature.resize(bending.len(), DVec3::ZERO);
    scratch
        .curvature
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_PAR)
        .for_each(|(k, d)| *d = bending.curvature_vector(k, positions));
    let element = &scratch.element;
    let normals = &scratch.triangle_normals;
    let curvature = &scratch.curvature;
    let gravity = model.gravity;
    let damping = fabric.damping;
    let drag = 0.5 * AIR_DENSITY * fabric.drag;
    let membrane_slots = (3 * nm) as u32;
    forces
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_PAR)
        .for_each(|(i, f)| {
            let slots = &model.gather_slots
                [model.gather_starts[i] as usize..model.gather_starts[i + 1] as usize];
            let mut sum = DVec3::ZERO;
            let mut normal = DVec3::ZERO;
            for &s in slots {
                if s < membrane_slots {
                    sum += element[s as usize];
                    normal += normals[(s / 3) as usize];
                } else {
                    let e = (s - membrane_slots) as usize;
                    sum -= curvature[bending.stencil_of[e] as usize] * bending.weights[e];
                }
            }
            let m = model.mass[i];
            let v = velocities[i];
            // Medium damping (the paper's −C r', C = damping × m) and air
            // drag on the velocity normal to the cloth:
            // F_air = −½ ρ C_d A (v·n)|v·n| n.
            let n = normal.normalize_or_zero();
            let vn = v.dot(n);
            *f = sum + gravity * m
                - v * (damping * m)
                - n * (drag * model.particle_area[i] * vn * vn.abs());
        });
}
