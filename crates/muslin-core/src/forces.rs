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

use crate::collision::CollisionObject;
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

/// Items per parallel job of the force loops ([`job_len_at_least`]):
/// handing a job to the other core costs tens of µs on the 2-core VMs we
/// measure on (the sibling worker must be woken), a membrane 50 ns: below
/// ~16 000 items a loop is faster on one core.
pub(crate) fn job_len(len: usize) -> usize {
    job_len_at_least(len, 16_384)
}

/// Items per parallel job: one job per worker for large loops, a single
/// inline job for loops under `min_job` items (set by what an item costs).
pub(crate) fn job_len_at_least(len: usize, min_job: usize) -> usize {
    len.div_ceil(rayon::current_num_threads()).max(min_job)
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

/// How many directions round a routed seam's line look for its way out of
/// the object ([`seam_targets`]).
pub const ROUTE_DIRECTIONS: usize = 8;

/// How far those rays look [m].
pub const ROUTE_REACH: f64 = 0.5;

/// What a turn between neighbouring pairs' directions costs a seam's route,
/// in metres of way, times `1 − cos` of the angle ([`seam_targets`]): a
/// half turn costs 0.2 m, so a strap's end does not leave the rest of the
/// strap for a few centimetres' shorter way, while a seam round an arm
/// turns with it (an eighth of a turn costs 3 cm).
pub const ROUTE_TURN: f64 = 0.1;

/// How much shorter a seam's way counts for going up over the object
/// rather than across, and longer for going under it [m] ([`seam_targets`]):
/// a garment hangs from the top of the body.
pub const ROUTE_RISE: f64 = 0.05;

/// Where each open seam pair meets while sewing when the straight line
/// between its two particles passes through a closed object (its midpoint
/// is inside), moved [`ROUTE_CLEARANCE`] out of it: the surface point
/// nearest the midpoint, unless the way from one particle over it to the
/// other still runs through the object (the midpoint of either leg is
/// inside), or where a ray from the midpoint, square to the line, leaves
/// the object, one of [`ROUTE_DIRECTIONS`] at even angles round the seam's
/// mean line. Each seam picks one of these for each such pair, the choice
/// that makes the ways over them shortest in sum, a way up over the object
/// counting [`ROUTE_RISE`] shorter and one under it as much longer, a turn
/// between neighbouring pairs' directions costing [`ROUTE_TURN`] (a
/// shortest path over the pairs in order). None where the line is clear,
/// and an empty `out` outside the sewing stage. A strap placed in front of a shoulder
/// and its partner behind it then meet on top of the shoulder, where a
/// tailor sews them, instead of being dragged under the arm. (Routed to
/// the nearest surface point alone, the straps of GarmentCode's
/// dress_pencil met on the chest, through the body from the back, slid off
/// the shoulders under the arms and the dress sank 20 cm; routed pair by
/// pair, the jumpsuit's strap ends beside the arm went under it; without
/// the preference for the way up, one of its seams stayed 6 mm open at
/// 2 cm: docs/benchmarks.md, "Routing seams over the shoulder".)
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
    let routes: Vec<Vec<Option<DVec3>>> = (0..seams.len())
        .into_par_iter()
        .map(|s| {
            let pairs = &seams.pairs[seams.starts[s] as usize..seams.starts[s + 1] as usize];
            if seams_closed_at[s].is_some() {
                vec![None; pairs.len()]
            } else {
                route_seam(model, positions, pairs)
            }
        })
        .collect();
    out.extend(routes.into_iter().flatten());
}

/// A way a routed seam pair may take ([`seam_targets`]): its length [m],
/// the meeting point, and the unit direction to it from the midpoint.
#[derive(Clone, Copy)]
struct Way {
    length: f64,
    meet: DVec3,
    dir: DVec3,
}

/// One open seam's meeting points ([`seam_targets`]).
fn route_seam(model: &Model, positions: &[DVec3], pairs: &[[u32; 2]]) -> Vec<Option<DVec3>> {
    // The square rays, then the nearest point.
    const N: usize = ROUTE_DIRECTIONS + 1;
    let ends = |[a, b]: [u32; 2]| (positions[a as usize], positions[b as usize]);
    let inside: Vec<Option<&CollisionObject>> = pairs
        .iter()
        .map(|&p| {
            let (xa, xb) = ends(p);
            model.objects.iter().find(|o| o.contains((xa + xb) * 0.5))
        })
        .collect();
    if inside.iter().all(Option::is_none) {
        return vec![None; pairs.len()];
    }
    let along: DVec3 = pairs
        .iter()
        .zip(&inside)
        .filter(|(_, o)| o.is_some())
        .map(|(&p, _)| {
            let (xa, xb) = ends(p);
            (xb - xa).normalize_or_zero()
        })
        .sum();
    let (u, v) = along.normalize_or(DVec3::Y).any_orthonormal_pair();
    let square: [DVec3; ROUTE_DIRECTIONS] = std::array::from_fn(|k| {
        let angle = std::f64::consts::TAU * k as f64 / ROUTE_DIRECTIONS as f64;
        u * angle.cos() + v * angle.sin()
    });
    // Per pair: its ways, and the nearest point whether clear or not.
    let ways: Vec<([Option<Way>; N], Option<DVec3>)> = pairs
        .iter()
        .zip(&inside)
        .map(|(&p, object)| {
            let mut ways = [None; N];
            let Some(object) = object else {
                return (ways, None);
            };
            let (xa, xb) = ends(p);
            let (mid, d) = ((xa + xb) * 0.5, (xb - xa).normalize_or_zero());
            let way = |dir: DVec3, t: f64| {
                let meet = mid + dir * (t + ROUTE_CLEARANCE);
                Way {
                    length: (meet - xa).length() + (meet - xb).length(),
                    meet,
                    dir,
                }
            };
            for (w, s) in ways.iter_mut().zip(square) {
                *w = (s - d * d.dot(s)).try_normalize().and_then(|dir| {
                    let t = object.ray_distance(mid, dir, ROUTE_REACH)?;
                    Some(way(dir, t))
                });
            }
            let nearest = object
                .closest_in_rings(mid, &[0.02, 0.05, 0.1, 0.2, 0.5])
                .map(|q| way((q - mid).normalize_or_zero(), (q - mid).length()));
            ways[N - 1] = nearest.filter(|w| {
                !object.contains((xa + w.meet) * 0.5) && !object.contains((xb + w.meet) * 0.5)
            });
            (ways, nearest.map(|w| w.meet))
        })
        .collect();
    // A miss costs more than any way found; a pair outside costs nothing.
    let miss = 4.0 * ROUTE_REACH;
    let up = model.hold_axis();
    let cost = |p: usize, k: usize| match (inside[p], ways[p].0[k]) {
        (None, _) => 0.0,
        (Some(_), Some(w)) => w.length - ROUTE_RISE * w.dir.dot(up),
        (Some(_), None) => miss,
    };
    let dir = |p: usize, k: usize| ways[p].0[k].map_or(DVec3::ZERO, |w| w.dir);
    let turn = |p: usize, j: usize, k: usize| ROUTE_TURN * (1.0 - dir(p - 1, j).dot(dir(p, k)));
    let argmin = |f: &dyn Fn(usize) -> f64| {
        (0..N)
            .map(|j| (j, f(j)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("N > 0")
    };
    let mut total: [f64; N] = std::array::from_fn(|k| cost(0, k));
    let mut came_from: Vec<[usize; N]> = Vec::with_capacity(pairs.len());
    for p in 1..pairs.len() {
        let step: [(usize, f64); N] =
            std::array::from_fn(|k| argmin(&|j| total[j] + turn(p, j, k)));
        came_from.push(step.map(|(j, _)| j));
        total = std::array::from_fn(|k| step[k].1 + cost(p, k));
    }
    let mut k = argmin(&|j| total[j]).0;
    let mut chosen = vec![0; pairs.len()];
    for p in (0..pairs.len()).rev() {
        chosen[p] = k;
        if p > 0 {
            k = came_from[p - 1][k];
        }
    }
    (0..pairs.len())
        .map(|p| {
            inside[p]?;
            let (ways, nearest) = &ways[p];
            ways[chosen[p]].map(|w| w.meet).or(*nearest)
        })
        .collect()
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
    let up = model.hold_axis();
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
                sum -= up * (up.dot(positions[i] - model.initial_positions[i]) * model.hold[i]);
            }
            *f = sum;
        });
}
