//! The implicit integrator: backward Euler with one Newton step per time
//! step, solved by a filtered, block-preconditioned conjugate gradient over
//! the sparse 3×3-block system (Baraff & Witkin 1998, "Large steps in cloth
//! simulation"). It replaces the leapfrog update of [`crate::solver`]; the
//! forces before it and the collision stages after it are the same code.
//!
//! With `K = −∂f/∂x` and `D = −∂f/∂v` at the step's start, the velocity
//! change solves
//!
//! ```text
//! (M + h D + h² K) Δv = h (f₀ − h K v₀),   v₁ = v₀ + Δv,   x₁ = x₀ + h v₁.
//! ```
//!
//! * Membranes: the stretch and shear Hessian per triangle in the
//!   deformation-gradient columns `(w_u, w_v)`, made positive semi-definite
//!   the usual way (the compressive geometric stiffness of a condition
//!   below its rest value and the `(w_u·w_v) I` term of shear dropped); the
//!   dashpots give `D` with the same structure. Stored as three 3×3 blocks
//!   per triangle and applied element by element: no global matrix.
//! * Bending: the second-derivative energy is quadratic, its Hessian
//!   `Σ_k w wᵀ ⊗ I` is exact and constant, applied through the stencils.
//! * Seams: each pair's spring stiffness `k` ([`crate::seam::Seams::pair_force`])
//!   enters as `[k −k; −k k] ⊗ I`, a routed pair's pull toward its meeting
//!   point (held fixed in the step) as `[l l; l l] ⊗ I`.
//! * Holds ([`Model::hold`]): while sewing, a held particle's spring to its
//!   initial position adds `k I` to its diagonal.
//! * Medium damping `C = damping × m` joins the diagonal; air drag stays
//!   explicit in `f₀` (its Jacobian is small beside the mass at drape speeds).
//! * Pins and contacts are constraints on `Δv` (BW98's filter): a pinned
//!   particle gets none, a particle sliding on a face none into it (its
//!   inward velocity removed), one that static friction holds none at all.
//!   Pressing and sticking are decided from the step's forces exactly as
//!   leapfrog decides them; kinetic friction is a force in the solve (so it
//!   is balanced against the implicit elastic forces, not against the small
//!   velocities they leave), and a contact whose constraint impulse (left in
//!   the residual) pulls is released.
//!
//! Every sum is in a fixed order (the force gather's lists, fixed-chunk dot
//! products): the same bits for any thread count.

use crate::fabric::Friction;
use crate::forces::Surroundings;

use crate::model::Model;
use crate::seam::PairForce;
use crate::state::{deterministic_sum, State};
use glam::{DMat3, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Items per parallel job of the solve's loops: each item costs 0.1–0.3 µs
/// here (3×3 blocks), so splitting pays from a few thousand items, well
/// below the force loops' threshold ([`crate::forces`]).
fn job_len(len: usize) -> usize {
    const MIN_JOB: usize = 2048;
    len.div_ceil(rayon::current_num_threads()).max(MIN_JOB)
}

/// How hard the linear solve of each step works.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImplicitSettings {
    /// Relative residual at which CG stops: `|r|_P ≤ tolerance × |b|_P` in
    /// the preconditioner's norm (dimensionless).
    pub tolerance: f64,
    /// CG iterations at most per step.
    pub max_iterations: u32,
}

impl Default for ImplicitSettings {
    /// 1e-2 and 100: a looser solve only delays stiff modes by a step (the
    /// next step's right-hand side carries what is left), measured in
    /// docs/benchmarks.md; rest shapes match leapfrog's (tests/implicit.rs).
    fn default() -> Self {
        ImplicitSettings {
            tolerance: 1e-2,
            max_iterations: 100,
        }
    }
}

/// What the linear solve of a step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveReport {
    pub iterations: u32,
    /// Final relative residual (see [`ImplicitSettings::tolerance`]).
    pub residual: f64,
    /// False when a force, position or the solve stopped being finite.
    pub finite: bool,
}

/// The constraint on a particle's velocity change.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
enum Filter {
    #[default]
    Free,
    /// On a face with this outward normal: no change along it.
    Plane(DVec3),
    /// Pinned.
    Fixed,
}

impl Filter {
    #[inline]
    fn apply(self, v: DVec3) -> DVec3 {
        match self {
            Filter::Free => v,
            Filter::Plane(n) => v - n * n.dot(v),
            Filter::Fixed => DVec3::ZERO,
        }
    }
}

/// Workspace of the implicit step: holds no state, can be freed at any time.
#[derive(Clone, Debug, Default)]
pub struct ImplicitScratch {
    /// Per triangle, `area × (h D + h² K)` in low-rank form.
    blocks: Vec<Element>,
    /// Per triangle corner: its diagonal block, and `−h² K v₀` [N·s].
    corner_diagonal: Vec<DMat3>,
    corner_rhs: Vec<DVec3>,
    /// Per particle: inverse diagonal block, constraint.
    preconditioner: Vec<DMat3>,
    filter: Vec<Filter>,
    /// Solve vectors, per particle.
    b: Vec<DVec3>,
    x: Vec<DVec3>,
    r: Vec<DVec3>,
    c: Vec<DVec3>,
    q: Vec<DVec3>,
    /// Per seam pair, its force's stiffness ([`crate::seam::PairForce`]).
    seam_stiffness: Vec<PairForce>,
    /// Product workspace: per corner, per bending stencil.
    corners: Vec<DVec3>,
    curvature: Vec<DVec3>,
    /// The seams' joining times of the step (seam stencils act once joined).
    joined: Vec<Option<f64>>,
}

/// A triangle's `area × (h D + h² K)` over its deformation-gradient columns
/// `(w_u, w_v)`: blocks `C_uu = α_u n_u n_uᵀ + β_u I + σ w_v w_vᵀ`,
/// `C_vv = α_v n_v n_vᵀ + β_v I + σ w_u w_uᵀ`, `C_uv = σ w_v w_uᵀ`.
#[derive(Clone, Copy, Debug, Default)]
struct Element {
    nu: DVec3,
    nv: DVec3,
    wu: DVec3,
    wv: DVec3,
    alpha_u: f64,
    beta_u: f64,
    alpha_v: f64,
    beta_v: f64,
    sigma: f64,
}

impl Element {
    /// `(C_uu, C_uv, C_vv)`.
    fn blocks(&self) -> (DMat3, DMat3, DMat3) {
        let c_uu = outer(self.nu, self.nu * self.alpha_u)
            + outer(self.wv, self.wv * self.sigma)
            + DMat3::from_diagonal(DVec3::splat(self.beta_u));
        let c_vv = outer(self.nv, self.nv * self.alpha_v)
            + outer(self.wu, self.wu * self.sigma)
            + DMat3::from_diagonal(DVec3::splat(self.beta_v));
        (c_uu, outer(self.wv, self.wu * self.sigma), c_vv)
    }

    /// `(C_uu du + C_uv dv, C_uvᵀ du + C_vv dv)`.
    #[inline]
    fn apply(&self, du: DVec3, dv: DVec3) -> (DVec3, DVec3) {
        let shear = (self.wv.dot(du) + self.wu.dot(dv)) * self.sigma;
        (
            self.nu * (self.nu.dot(du) * self.alpha_u) + du * self.beta_u + self.wv * shear,
            self.nv * (self.nv.dot(dv) * self.alpha_v) + dv * self.beta_v + self.wu * shear,
        )
    }
}

/// Outer product `a bᵀ`.
#[inline]
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// The velocity a contact keeps along its face after friction, from
/// `before` (at the step's start) and `trial` (what the forces alone would
/// give), pressed by `pressing` [N] over `dt` [s], inverse mass `w` [1/kg].
/// Shared by both integrators.
pub(crate) fn friction_velocity(
    friction: Friction,
    before: DVec3,
    trial: DVec3,
    pressing: f64,
    dt: f64,
    w: f64,
) -> DVec3 {
    match friction {
        // F_res = F_int − F_fr, |F_fr| = fraction × |F_int|: the force's
        // velocity change shrinks by the fraction.
        Friction::Paper { fraction } => before + (trial - before) * (1.0 - fraction),
        // Coulomb, at velocity level so friction never reverses the motion:
        // stick while the tangential velocity it would reach is within
        // μ_s N h / m of zero, else slow it by μ_k N h / m.
        Friction::Coulomb {
            static_coefficient,
            kinetic_coefficient,
        } => {
            let speed = trial.length();
            if speed <= static_coefficient * pressing * dt * w {
                DVec3::ZERO
            } else {
                trial * (1.0 - kinetic_coefficient * pressing * dt * w / speed).max(0.0)
            }
        }
    }
}

/// Replaces `state`'s velocities and positions by one backward-Euler step of
/// `dt` [s] under the forces `forces` = f(x₀, v₀) [N] computed in `around`
/// (whose medium damping the Jacobian uses); positions_prev gets
/// x₀. Contacts are updated (released where the face would pull) and
/// contact_forces get the normal forces [N].
pub(crate) fn integrate(
    model: &Model,
    state: &mut State,
    forces: &[DVec3],
    s: &mut ImplicitScratch,
    settings: &ImplicitSettings,
    around: Surroundings,
    dt: f64,
) -> SolveReport {
    let n = model.particle_count();
    let nm = model.membranes.len();
    let h = dt;
    let h2 = h * h;
    let f = &model.fabric;
    s.blocks.resize(nm, Element::default());
    s.corner_diagonal.resize(3 * nm, DMat3::ZERO);
    s.corner_rhs.resize(3 * nm, DVec3::ZERO);
    for v in [&mut s.b, &mut s.x, &mut s.r, &mut s.c, &mut s.q] {
        v.resize(n, DVec3::ZERO);
    }
    s.preconditioner.resize(n, DMat3::ZERO);
    s.filter.resize(n, Filter::Free);
    s.corners.resize(3 * nm, DVec3::ZERO);
    s.curvature.resize(model.bending.len(), DVec3::ZERO);
    s.joined.clone_from(&state.seams_closed_at);

    // Element blocks, their corner diagonals and −h² K v₀.
    let (k_u, k_v, k_s, damp) = (f.stretch_warp, f.stretch_weft, f.shear, f.stretch_damping);
    let (x0, v0) = (&state.positions, &state.velocities);
    s.blocks
        .par_iter_mut()
        .zip(s.corner_diagonal.par_chunks_mut(3))
        .zip(s.corner_rhs.par_chunks_mut(3))
        .zip(model.membranes.par_iter())
        .with_min_len(job_len(nm))
        .for_each(|(((block, diag), rhs), m)| {
            let [i0, i1, i2] = m.vertices.map(|i| i as usize);
            let (wu, wv) = m.columns(x0[i1] - x0[i0], x0[i2] - x0[i0]);
            let (lu, lv) = (wu.length().max(1e-12), wv.length().max(1e-12));
            // Stretch: k (n nᵀ + γ (I − n nᵀ)), γ = max(0, 1 − 1/|w|);
            // shear: k_s g gᵀ with g = (w_v, w_u); dashpots: d (n nᵀ) and
            // d g gᵀ.
            let (gu, gv) = ((1.0 - 1.0 / lu).max(0.0), (1.0 - 1.0 / lv).max(0.0));
            let (sd, sk) = (m.area * h * damp, m.area * h2);
            let e = Element {
                nu: wu / lu,
                nv: wv / lv,
                wu,
                wv,
                alpha_u: sd + sk * k_u * (1.0 - gu),
                beta_u: sk * k_u * gu,
                alpha_v: sd + sk * k_v * (1.0 - gv),
                beta_v: sk * k_v * gv,
                sigma: sd + sk * k_s,
            };
            let (c_uu, c_uv, c_vv) = e.blocks();
            let [b00, b01, b10, b11] = m.rest_inverse;
            // Corner k's coefficients of w_u and w_v.
            let coef = [(-(b00 + b10), -(b01 + b11)), (b00, b01), (b10, b11)];
            let cross = c_uv + c_uv.transpose();
            for (d, (a, c)) in diag.iter_mut().zip(coef) {
                *d = c_uu * (a * a) + cross * (a * c) + c_vv * (c * c);
            }
            // −h² K v₀, K alone (no dashpots).
            let (du, dv) = m.columns(v0[i1] - v0[i0], v0[i2] - v0[i0]);
            let shear = wv.dot(du) + wu.dot(dv);
            let k_du = (e.nu * (e.nu.dot(du) * (1.0 - gu)) + du * gu) * k_u + wv * (shear * k_s);
            let k_dv = (e.nv * (e.nv.dot(dv) * (1.0 - gv)) + dv * gv) * k_v + wu * (shear * k_s);
            let o1 = (k_du * b00 + k_dv * b01) * sk;
            let o2 = (k_du * b10 + k_dv * b11) * sk;
            rhs[0] = o1 + o2;
            rhs[1] = -o1;
            rhs[2] = -o2;
            *block = e;
        });

    let seams = &model.seams;
    s.seam_stiffness.clear();
    s.seam_stiffness.extend((0..seams.pairs.len()).map(|p| {
        let joined = state.seams_closed_at[seams.seam_of[p] as usize].is_some();
        let target = around.seam_targets.get(p).copied().flatten();
        seams.pair_force(p, x0, joined, target, around.time)
    }));

    // Bending's share of −h² K v₀, via the stencils' curvature of v₀.
    let bending = &model.bending;
    s.curvature
        .par_iter_mut()
        .enumerate()
        .with_min_len(job_len(bending.len()))
        .for_each(|(k, d)| *d = bending.acting_curvature(k, v0, &s.joined));

    // Per particle: right-hand side, preconditioner, constraint.
    let g = &model.gather;
    let medium = h * around.damping;
    let friction = around.friction;
    {
        let (corner_diagonal, corner_rhs, curvature, seam_k) = (
            &s.corner_diagonal,
            &s.corner_rhs,
            &s.curvature,
            &s.seam_stiffness,
        );
        let joined = &s.joined;
        s.b.par_iter_mut()
            .zip(s.preconditioner.par_iter_mut())
            .zip(s.filter.par_iter_mut())
            .zip(s.x.par_iter_mut())
            .zip(state.contacts.par_iter_mut())
            .zip(state.contact_forces.par_iter_mut())
            .enumerate()
            .with_min_len(job_len(n))
            .for_each(|(i, (((((b, p), filter), x), contact), normal_force))| {
                let mass = model.mass[i];
                let mut diag = DMat3::from_diagonal(DVec3::splat(mass * (1.0 + medium)));
                let mut rhs = forces[i] * h;
                for &c in &g.corners[g.corner_starts[i] as usize..g.corner_starts[i + 1] as usize] {
                    diag += corner_diagonal[c as usize];
                    rhs += corner_rhs[c as usize];
                }
                let mut bend = 0.0;
                for &(k, w) in &g.bends[g.bend_starts[i] as usize..g.bend_starts[i + 1] as usize] {
                    if bending.acts(k as usize, joined) {
                        bend += w * w;
                    }
                    rhs -= curvature[k as usize] * (w * h2);
                }
                for &(q, sign) in &g.seams[g.seam_starts[i] as usize..g.seam_starts[i + 1] as usize]
                {
                    let pull = &seam_k[q as usize];
                    let (k, l) = (pull.stiffness * h2, pull.lift_stiffness * h2);
                    let [a, b] = seams.pairs[q as usize];
                    let (va, vb) = (v0[a as usize], v0[b as usize]);
                    diag += DMat3::from_diagonal(DVec3::splat(k + l));
                    rhs -= (va - vb) * (k * sign) + (va + vb) * l;
                }
                // A held particle's spring to its initial position.
                let held = if around.hold { model.hold[i] } else { 0.0 };
                rhs -= v0[i] * (held * h2);
                diag += DMat3::from_diagonal(DVec3::splat((bend + held) * h2));
                *p = diag.inverse();
                let v = v0[i];
                let w = model.inverse_mass[i];
                *normal_force = 0.0;
                (*filter, *x) = (Filter::Free, DVec3::ZERO);
                if w == 0.0 {
                    (*filter, *x) = (Filter::Fixed, -v);
                } else if let Some(c) = *contact {
                    let normal =
                        model.objects[c.object as usize].faces[c.face as usize].normal * c.side;
                    let f_n = forces[i].dot(normal);
                    if f_n < 0.0 {
                        // Pressed on the face, as leapfrog decides it. Static
                        // friction holding at the step's forces stops the
                        // particle; a sliding one keeps no velocity into the
                        // face and friction joins its forces, against its
                        // sliding velocity (or the pull, from rest), never
                        // more than would stop it.
                        let pressing = -f_n;
                        *normal_force = pressing;
                        let v_t = v - normal * v.dot(normal);
                        let f_t = forces[i] - normal * f_n;
                        let trial = v_t + f_t * (h * w);
                        let resist = match friction {
                            Friction::Paper { fraction } => fraction * f_t.length(),
                            Friction::Coulomb {
                                kinetic_coefficient,
                                ..
                            } => kinetic_coefficient * pressing,
                        };
                        let held = matches!(friction, Friction::Coulomb { .. })
                            && friction_velocity(friction, v_t, trial, pressing, h, w)
                                == DVec3::ZERO;
                        let along = if v_t.length_squared() > 1e-12 {
                            v_t
                        } else {
                            f_t
                        };
                        let stop = (f_t + v_t / (h * w)).length();
                        rhs -= along.normalize_or_zero() * (resist.min(stop) * h);
                        (*filter, *x) = if held {
                            (Filter::Fixed, -v)
                        } else {
                            (Filter::Plane(normal), normal * (-v.dot(normal)).max(0.0))
                        };
                    } else {
                        *contact = None; // pulled off the face
                    }
                }
                *b = rhs;
            });
    }

    // Filtered PCG (BW98 §5.3) from x = z, the constraints' values.
    let mut iterations = 0;
    let _ = multiply(model, s, h2, medium, around.hold, Source::X);
    // The scale the residual is measured against: the right-hand side, or
    // gravity's impulse over the step where that is larger (a cloth near
    // rest has a tiny right-hand side that need not be solved finely).
    let gravity = model.gravity * h;
    let b_norm = deterministic_sum(n, |i| {
        let b = s.filter[i].apply(s.b[i]);
        let g = s.filter[i].apply(gravity * model.mass[i]);
        b.dot(s.preconditioner[i] * b)
            .max(g.dot(s.preconditioner[i] * g))
    });
    {
        let (b, q, filter, pre) = (&s.b, &s.q, &s.filter, &s.preconditioner);
        s.r.par_iter_mut()
            .zip(s.c.par_iter_mut())
            .enumerate()
            .with_min_len(job_len(n))
            .for_each(|(i, (r, c))| {
                *r = filter[i].apply(b[i] - q[i]);
                *c = filter[i].apply(pre[i] * *r);
            });
    }
    let mut delta = deterministic_sum(n, |i| s.r[i].dot(s.c[i]));
    let target = settings.tolerance * settings.tolerance * b_norm;
    while delta > target && iterations < settings.max_iterations && delta.is_finite() {
        let cq = multiply(model, s, h2, medium, around.hold, Source::C);
        if cq <= 0.0 || !cq.is_finite() {
            break;
        }
        let alpha = delta / cq;
        // x += α c, r −= α S q, and r·P r, in one pass.
        let delta_new: f64 = {
            let (c, q, filter, pre) = (&s.c, &s.q, &s.filter, &s.preconditioner);
            let partials: Vec<f64> =
                s.x.par_chunks_mut(SUM_CHUNK)
                    .zip(s.r.par_chunks_mut(SUM_CHUNK))
                    .enumerate()
                    .map(|(k, (xs, rs))| {
                        let mut dot = 0.0;
                        for (j, (x, r)) in xs.iter_mut().zip(rs.iter_mut()).enumerate() {
                            let i = k * SUM_CHUNK + j;
                            *x += c[i] * alpha;
                            *r -= filter[i].apply(q[i]) * alpha;
                            dot += r.dot(pre[i] * *r);
                        }
                        dot
                    })
                    .collect();
            partials.iter().sum()
        };
        let beta = delta_new / delta;
        delta = delta_new;
        {
            let (r, filter, pre) = (&s.r, &s.filter, &s.preconditioner);
            s.c.par_iter_mut()
                .enumerate()
                .with_min_len(job_len(n))
                .for_each(|(i, c)| *c = filter[i].apply(pre[i] * r[i] + *c * beta));
        }
        iterations += 1;
    }
    let residual = if b_norm > 0.0 {
        (delta.max(0.0) / b_norm).sqrt()
    } else {
        0.0
    };

    // The constraint impulses, A Δv − b, where there are contacts.
    let any_contact = s.filter.iter().any(|f| matches!(f, Filter::Plane(_)));
    if any_contact {
        let _ = multiply(model, s, h2, medium, around.hold, Source::X);
    }

    let (x, q, b, filter) = (&s.x, &s.q, &s.b, &s.filter);
    let finite = state
        .positions
        .par_iter_mut()
        .zip(state.positions_prev.par_iter_mut())
        .zip(state.velocities.par_iter_mut())
        .zip(state.contacts.par_iter_mut())
        .enumerate()
        .with_min_len(job_len(n))
        .map(|(i, (((pos, prev), v), contact))| {
            *prev = *pos;
            let mut v_new = *v + x[i];
            match filter[i] {
                Filter::Fixed => v_new = DVec3::ZERO,
                Filter::Plane(normal) => {
                    if (q[i] - b[i]).dot(normal) < 0.0 {
                        *contact = None; // the face would have to pull
                    }
                }
                Filter::Free => {}
            }
            *v = v_new;
            *pos += v_new * h;
            pos.is_finite() && forces[i].is_finite()
        })
        .reduce(|| true, |a, b| a && b);
    SolveReport {
        iterations,
        residual,
        finite: finite && residual.is_finite(),
    }
}

#[derive(Clone, Copy)]
enum Source {
    X,
    C,
}

/// Particles per chunk of the solve's fused sums: partial sums over fixed
/// chunks, added in chunk order, give the same bits for any thread count.
const SUM_CHUNK: usize = 4096;

/// `q = A p` for `p` = the scratch's `x` or `c`, unfiltered, with
/// `A = M (1 + h·damping) + h D + h² K`; returns `p · S q` (S the filter).
fn multiply(
    model: &Model,
    s: &mut ImplicitScratch,
    h2: f64,
    medium: f64,
    hold: bool,
    source: Source,
) -> f64 {
    let p: &[DVec3] = match source {
        Source::X => &s.x,
        Source::C => &s.c,
    };
    let nm = model.membranes.len();
    let blocks = &s.blocks;
    s.corners
        .par_chunks_mut(3)
        .zip(model.membranes.par_iter())
        .enumerate()
        .with_min_len(job_len(nm))
        .for_each(|(t, (out, m))| {
            let [i0, i1, i2] = m.vertices.map(|i| i as usize);
            let (du, dv) = m.columns(p[i1] - p[i0], p[i2] - p[i0]);
            let (gu, gv) = blocks[t].apply(du, dv);
            let [b00, b01, b10, b11] = m.rest_inverse;
            let o1 = gu * b00 + gv * b01;
            let o2 = gu * b10 + gv * b11;
            out[0] = -(o1 + o2);
            out[1] = o1;
            out[2] = o2;
        });
    let (bending, joined) = (&model.bending, &s.joined);
    s.curvature
        .par_iter_mut()
        .enumerate()
        .with_min_len(job_len(bending.len()))
        .for_each(|(k, d)| *d = bending.acting_curvature(k, p, joined));
    let g = &model.gather;
    let (corners, curvature, seam_k) = (&s.corners, &s.curvature, &s.seam_stiffness);
    let pairs = &model.seams.pairs;
    let filter = &s.filter;
    let partials: Vec<f64> = s
        .q
        .par_chunks_mut(SUM_CHUNK)
        .enumerate()
        .map(|(k, out)| {
            let mut dot = 0.0;
            for (j, q) in out.iter_mut().enumerate() {
                let i = k * SUM_CHUNK + j;
                let mut sum = p[i] * (model.mass[i] * (1.0 + medium));
                for &c in &g.corners[g.corner_starts[i] as usize..g.corner_starts[i + 1] as usize] {
                    sum += corners[c as usize];
                }
                for &(k, w) in &g.bends[g.bend_starts[i] as usize..g.bend_starts[i + 1] as usize] {
                    sum += curvature[k as usize] * (w * h2);
                }
                for &(k, sign) in &g.seams[g.seam_starts[i] as usize..g.seam_starts[i + 1] as usize]
                {
                    let [a, b] = pairs[k as usize];
                    let pull = &seam_k[k as usize];
                    let (pa, pb) = (p[a as usize], p[b as usize]);
                    sum += ((pa - pb) * (pull.stiffness * sign) + (pa + pb) * pull.lift_stiffness)
                        * h2;
                }
                if hold {
                    sum += p[i] * (model.hold[i] * h2);
                }
                *q = sum;
                dot += p[i].dot(filter[i].apply(sum));
            }
            dot
        })
        .collect();
    partials.iter().sum()
}
