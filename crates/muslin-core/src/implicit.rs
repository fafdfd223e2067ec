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
//!   dashpots give `D` with the same structure. Assembled each step into
//!   one 3×3 block per particle and mesh neighbour ([`Pattern`]).
//! * Bending: the second-derivative energy is quadratic, its Hessian
//!   `H = Σ_k w wᵀ ⊗ I` is exact and constant: summed once per model, its
//!   one-ring entries join the membrane blocks and its second ring stays a
//!   scalar sparse matrix (stencils across a seam, which act once it is
//!   joined, are applied through their curvatures).
//! * Seams: each pair's spring stiffness `k` ([`crate::seam::Seams::pair_force`])
//!   enters as `[k −k; −k k] ⊗ I`, a routed pair's pull toward its meeting
//!   point (held fixed in the step) as `[l l; l l] ⊗ I`.
//! * Holds ([`Model::hold`]): while sewing, a held particle's spring to its
//!   initial position adds `k I` to its diagonal.
//! * Medium damping `C = damping × m` joins the diagonal; air drag stays
//!   explicit in `f₀` (its Jacobian is small beside the mass at drape speeds).
//! * Touching cloth (self-collision on): each cloth–cloth pair within
//!   [`crate::cloth::TOUCH_REACH`] thicknesses at the end of the last step
//!   ([`State::touching`]) is a spring along its contact normal `n`, rest
//!   length the thickness, stiffness the fabric's stretch stiffness times
//!   [`TOUCH_STIFFNESS`]: `k (w wᵀ) ⊗ (n nᵀ)` over its four particles (`w`
//!   their weights in the contact point), applied matrix-free in the
//!   product, its diagonal blocks in the preconditioner. Without it the
//!   solve pulls a layer into the one it rests on every step and the cloth
//!   stage pushes it back, storing strain that the next solve lets go
//!   (two cloths stacked on a box: about 10 mJ a step, 3–5·10⁻³ J/kg at
//!   rest; with it 1.5·10⁻⁶ J/kg).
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

use crate::cloth::{Touch, TOUCH_REACH};
use crate::fabric::Friction;
use crate::forces::{job_len_at_least, Surroundings};

use crate::model::{Membrane, Model};
use crate::seam::PairForce;
use crate::state::{deterministic_sum, State};
use glam::{DMat3, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Items per parallel job of the solve's loops: each item costs 0.1–0.3 µs
/// here (3×3 blocks), so splitting pays from a few thousand items, well
/// below the force loops' threshold ([`crate::forces`]).
fn job_len(len: usize) -> usize {
    job_len_at_least(len, 2048)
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
    /// The system's sparsity, built on the first step ([`Pattern`]).
    pattern: Option<Pattern>,
    /// Per triangle, `area × (h D + h² K)`'s blocks `(C_uu, C_uv, C_vv)`
    /// over its deformation-gradient columns ([`Element`]).
    elements: Vec<[DMat3; 3]>,
    /// `h D + h² K` of the membranes and bending within the one-ring, one
    /// 3×3 block per slot of [`Pattern::columns`].
    system: Vec<DMat3>,
    /// Per triangle corner: `−h² K v₀` [N·s].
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
    /// Per particle, its term of a pass's dot product (`p · S q`, `r · P r`),
    /// written in jobs of any split and summed in fixed chunks
    /// ([`deterministic_sum`]): the same bits for any thread count.
    dots: Vec<f64>,
    /// Per seam pair, its force's stiffness ([`crate::seam::PairForce`]).
    seam_stiffness: Vec<PairForce>,
    /// Product workspace: the curvature of each seam bending stencil.
    curvature: Vec<DVec3>,
    /// The seams' joining times of the step (seam stencils act once joined).
    joined: Vec<Option<f64>>,
    /// Touching cloth pairs of the step, and per particle its entries
    /// `(pair, weight)`: `touch_entries[touch_starts[i]..touch_starts[i + 1]]`.
    touch_pairs: Vec<TouchPair>,
    touch_starts: Vec<u32>,
    touch_entries: Vec<(u32, f64)>,
    /// The contact springs' stiffness of the step [N/m].
    touch_stiffness: f64,
}

/// A touching pair in the solve: its spring's force at the step's start
/// [N], the pair's closing speed along the normal at the start [m/s] (its
/// weighted velocities), and the product workspace.
#[derive(Clone, Copy, Debug)]
struct TouchPair {
    touch: Touch,
    push: f64,
    closing: f64,
    product: f64,
}

/// The touching-cloth spring's stiffness [N/m] per unit of the fabric's
/// larger stretch stiffness [N/m].
pub const TOUCH_STIFFNESS: f64 = 1.0;

/// The sparsity of the step's system, fixed by the mesh (built once per
/// model): per particle, the columns of its membrane blocks (itself and its
/// mesh neighbours), where each triangle's blocks go, and the bending
/// Hessian `H = Σ_k w_k w_kᵀ` (⊗ I) of the stencils that always act, whose
/// rows reach two rings. A product is then one pass over the particles,
/// each gathering its row; summed element by element instead (triangle
/// corners, then stencil curvatures, then a gather) it took three passes
/// and 1.4 times as long on the peers' sphere (docs/benchmarks.md).
#[derive(Clone, Debug, Default)]
struct Pattern {
    /// Row i's slots `row_starts[i]..row_starts[i + 1]` of `columns`.
    row_starts: Vec<u32>,
    columns: Vec<u32>,
    /// Each slot's contributions `slot_parts[slot_starts[k]..slot_starts[k
    /// + 1]]`: (triangle corner 3t + k, corner l), block (k, l) of t.
    slot_starts: Vec<u32>,
    slot_parts: Vec<(u32, u32)>,
    /// H [N·m]: the entries within a membrane slot, per slot, and the
    /// others, row i's `bend_starts[i]..bend_starts[i + 1]` of
    /// `bend_columns`, `bend_values`.
    slot_bend: Vec<f64>,
    bend_starts: Vec<u32>,
    bend_columns: Vec<u32>,
    bend_values: Vec<f64>,
    /// Per particle, its entries (stencil − seam_first, weight) in the seam
    /// stencils, which act once their seam is joined.
    seam_bend_starts: Vec<u32>,
    seam_bends: Vec<(u32, f64)>,
}

impl Pattern {
    fn new(model: &Model) -> Pattern {
        let n = model.particle_count();
        let g = &model.gather;
        let mut p = Pattern {
            row_starts: vec![0],
            slot_starts: vec![0],
            bend_starts: vec![0],
            seam_bend_starts: vec![0],
            ..Pattern::default()
        };
        let mut row: Vec<u32> = Vec::new();
        let mut parts: Vec<Vec<(u32, u32)>> = Vec::new();
        for i in 0..n {
            let corners = &g.corners[g.corner_starts[i] as usize..g.corner_starts[i + 1] as usize];
            row.clear();
            row.push(i as u32);
            for &c in corners {
                row.extend(model.membranes[c as usize / 3].vertices);
            }
            row.sort_unstable();
            row.dedup();
            parts.clear();
            parts.resize(row.len(), Vec::new());
            for &c in corners {
                for (l, v) in model.membranes[c as usize / 3].vertices.iter().enumerate() {
                    let slot = row
                        .binary_search(v)
                        .expect("a corner's vertex is in its row");
                    parts[slot].push((c, l as u32));
                }
            }
            for list in &parts {
                p.slot_parts.extend_from_slice(list);
                p.slot_starts.push(p.slot_parts.len() as u32);
            }
            p.columns.extend_from_slice(&row);
            p.row_starts.push(p.columns.len() as u32);
        }
        // H, summed in stencil order.
        let bending = &model.bending;
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for k in 0..bending.len() {
            if bending.seam_stencil(k).is_some() {
                continue;
            }
            let entries = bending.starts[k] as usize..bending.starts[k + 1] as usize;
            for a in entries.clone() {
                let (va, wa) = (bending.vertices[a], bending.weights[a]);
                let row = &mut rows[va as usize];
                for b in entries.clone() {
                    let (vb, w) = (bending.vertices[b], wa * bending.weights[b]);
                    match row.iter_mut().find(|e| e.0 == vb) {
                        Some(e) => e.1 += w,
                        None => row.push((vb, w)),
                    }
                }
            }
        }
        // Entries in a membrane slot join its block; the rest (the second
        // ring) stay scalar.
        p.slot_bend = vec![0.0; p.columns.len()];
        for (i, mut row) in rows.into_iter().enumerate() {
            row.sort_unstable_by_key(|e| e.0);
            let slots = p.row(i);
            for (j, w) in row {
                match p.columns[slots.clone()].binary_search(&j) {
                    Ok(k) => p.slot_bend[slots.start + k] = w,
                    Err(_) => {
                        p.bend_columns.push(j);
                        p.bend_values.push(w);
                    }
                }
            }
            p.bend_starts.push(p.bend_columns.len() as u32);
        }
        for i in 0..n {
            for &(k, w) in &g.bends[g.bend_starts[i] as usize..g.bend_starts[i + 1] as usize] {
                if let Some(j) = bending.seam_stencil(k as usize) {
                    p.seam_bends.push((j as u32, w));
                }
            }
            p.seam_bend_starts.push(p.seam_bends.len() as u32);
        }
        p
    }

    fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.row_starts[i] as usize..self.row_starts[i + 1] as usize
    }

    fn bend_row(&self, i: usize) -> std::ops::Range<usize> {
        self.bend_starts[i] as usize..self.bend_starts[i + 1] as usize
    }

    fn seam_bends_of(&self, i: usize) -> &[(u32, f64)] {
        &self.seam_bends[self.seam_bend_starts[i] as usize..self.seam_bend_starts[i + 1] as usize]
    }

    fn diagonal_slot(&self, i: usize) -> usize {
        let row = self.row(i);
        let k = self.columns[row.clone()]
            .binary_search(&(i as u32))
            .expect("a row holds its diagonal");
        row.start + k
    }

    /// `(H p)_i` over the second ring (the entries outside the slots).
    #[inline]
    fn second_ring_product(&self, i: usize, p: &[DVec3]) -> DVec3 {
        let row = self.bend_row(i);
        (self.bend_columns[row.clone()].iter())
            .zip(&self.bend_values[row])
            .fold(DVec3::ZERO, |sum, (&j, &w)| sum + p[j as usize] * w)
    }

    /// `(H p)_i`.
    fn bend_product(&self, i: usize, p: &[DVec3]) -> DVec3 {
        self.row(i).fold(self.second_ring_product(i, p), |sum, k| {
            sum + p[self.columns[k] as usize] * self.slot_bend[k]
        })
    }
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
    /// `[C_uu, C_uv, C_vv]`.
    fn blocks(&self) -> [DMat3; 3] {
        let c_uu = outer(self.nu, self.nu * self.alpha_u)
            + outer(self.wv, self.wv * self.sigma)
            + DMat3::from_diagonal(DVec3::splat(self.beta_u));
        let c_vv = outer(self.nv, self.nv * self.alpha_v)
            + outer(self.wu, self.wu * self.sigma)
            + DMat3::from_diagonal(DVec3::splat(self.beta_v));
        [c_uu, outer(self.wv, self.wu * self.sigma), c_vv]
    }
}

/// Each corner's coefficients `(a_k, c_k)` in the columns `w_u = Σ a_k x_k`,
/// `w_v = Σ c_k x_k` ([`Membrane::columns`]): corner k's block (k, l) of an
/// element is `a_k a_l C_uu + a_k c_l C_uv + c_k a_l C_uvᵀ + c_k c_l C_vv`.
#[inline]
fn corner_coefficients(m: &Membrane) -> [(f64, f64); 3] {
    let [b00, b01, b10, b11] = m.rest_inverse;
    [(-(b00 + b10), -(b01 + b11)), (b00, b01), (b10, b11)]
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
    let pattern = s.pattern.get_or_insert_with(|| Pattern::new(model));
    s.elements.resize(nm, [DMat3::ZERO; 3]);
    s.system.resize(pattern.columns.len(), DMat3::ZERO);
    s.corner_rhs.resize(3 * nm, DVec3::ZERO);
    for v in [&mut s.b, &mut s.x, &mut s.r, &mut s.c, &mut s.q] {
        v.resize(n, DVec3::ZERO);
    }
    s.dots.resize(n, 0.0);
    s.preconditioner.resize(n, DMat3::ZERO);
    s.filter.resize(n, Filter::Free);
    s.curvature.resize(model.bending.seam_of.len(), DVec3::ZERO);
    s.joined.clone_from(&state.seams_closed_at);
    let k_touch = f.stretch_warp.max(f.stretch_weft) * TOUCH_STIFFNESS;
    s.touch_stiffness = k_touch;
    s.touch_pairs.clear();
    s.touch_starts.clear();
    s.touch_entries.clear();
    if let Some(gap) = model.self_collision.as_ref().map(|c| c.thickness) {
        let (x0, v0, touches) = (&state.positions, &state.velocities, &state.touching);
        // Pairs still touching at the step's start: their push and
        // approach speed along the normal.
        for t in touches {
            let d0 = t.along(x0);
            if d0 > TOUCH_REACH * gap {
                continue;
            }
            s.touch_pairs.push(TouchPair {
                touch: *t,
                push: k_touch * (gap - d0).max(0.0),
                closing: t.along(v0),
                product: 0.0,
            });
        }
        let mut counts = vec![0u32; n + 1];
        for t in &s.touch_pairs {
            for &i in &t.touch.ids {
                counts[i as usize + 1] += 1;
            }
        }
        for i in 0..n {
            counts[i + 1] += counts[i];
        }
        s.touch_entries.resize(counts[n] as usize, (0, 0.0));
        let mut next = counts.clone();
        for (k, t) in s.touch_pairs.iter().enumerate() {
            for j in 0..4 {
                let i = t.touch.ids[j] as usize;
                s.touch_entries[next[i] as usize] = (k as u32, t.touch.weights[j]);
                next[i] += 1;
            }
        }
        s.touch_starts = counts;
    }

    // Element blocks and −h² K v₀.
    let (k_u, k_v, k_s, damp) = (f.stretch_warp, f.stretch_weft, f.shear, f.stretch_damping);
    let (x0, v0) = (&state.positions, &state.velocities);
    s.elements
        .par_iter_mut()
        .zip(s.corner_rhs.par_chunks_mut(3))
        .zip(model.membranes.par_iter())
        .with_min_len(job_len(nm))
        .for_each(|((blocks, rhs), m)| {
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
            *blocks = e.blocks();
            let [b00, b01, b10, b11] = m.rest_inverse;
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
        });

    // The blocks into the system's slots, each summing its parts in order.
    {
        let (pattern, elements) = (&*pattern, &s.elements);
        let slots = s.system.len();
        s.system
            .par_iter_mut()
            .enumerate()
            .with_min_len(job_len(slots))
            .for_each(|(slot, block)| {
                let parts =
                    pattern.slot_starts[slot] as usize..pattern.slot_starts[slot + 1] as usize;
                let bend = DMat3::from_diagonal(DVec3::splat(pattern.slot_bend[slot] * h2));
                *block = pattern.slot_parts[parts].iter().fold(bend, |sum, &(c, l)| {
                    let t = c as usize / 3;
                    let coef = corner_coefficients(&model.membranes[t]);
                    let ((ak, ck), (al, cl)) = (coef[c as usize % 3], coef[l as usize]);
                    let [c_uu, c_uv, c_vv] = elements[t];
                    sum + c_uu * (ak * al)
                        + c_uv * (ak * cl)
                        + c_uv.transpose() * (ck * al)
                        + c_vv * (ck * cl)
                });
            });
    }

    let seams = &model.seams;
    s.seam_stiffness.clear();
    s.seam_stiffness.extend((0..seams.pairs.len()).map(|p| {
        let joined = state.seams_closed_at[seams.seam_of[p] as usize].is_some();
        let target = around.seam_targets.get(p).copied().flatten();
        seams.pair_force(p, x0, joined, target, around.time)
    }));

    // The seam stencils' curvature of v₀, for their share of −h² K v₀.
    let bending = &model.bending;
    seam_curvature(model, v0, &s.joined, &mut s.curvature);

    // Per particle: right-hand side, preconditioner, constraint.
    let g = &model.gather;
    let medium = h * around.damping;
    let friction = around.friction;
    {
        let (system, corner_rhs, curvature, seam_k) =
            (&s.system, &s.corner_rhs, &s.curvature, &s.seam_stiffness);
        let (touch_starts, touch_entries, touch_pairs) =
            (&s.touch_starts, &s.touch_entries, &s.touch_pairs);
        let (pattern, joined) = (&*pattern, &s.joined);
        let up = model.hold_axis();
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
                let mut diag = DMat3::from_diagonal(DVec3::splat(mass * (1.0 + medium)))
                    + system[pattern.diagonal_slot(i)];
                let mut rhs = forces[i] * h;
                for &c in &g.corners[g.corner_starts[i] as usize..g.corner_starts[i + 1] as usize] {
                    rhs += corner_rhs[c as usize];
                }
                // (H's diagonal is in the system's block.)
                let mut bend = 0.0;
                rhs -= pattern.bend_product(i, v0) * h2;
                for &(k, w) in pattern.seam_bends_of(i) {
                    if bending.acts(bending.seam_first + k as usize, joined) {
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
                // Touching cloth: a stiff spring along the contact normal.
                if !touch_starts.is_empty() {
                    let range = touch_starts[i] as usize..touch_starts[i + 1] as usize;
                    for &(k, c) in &touch_entries[range] {
                        let t = &touch_pairs[k as usize];
                        let nrm = t.touch.normal;
                        rhs += nrm * (c * (h * t.push - h2 * k_touch * t.closing));
                        diag += outer(nrm, nrm) * (h2 * k_touch * c * c);
                    }
                }
                // A held particle's spring to its initial position.
                let held = if around.hold { model.hold[i] } else { 0.0 };
                rhs -= up * (up.dot(v0[i]) * held * h2);
                diag += DMat3::from_diagonal(DVec3::splat(bend * h2)) + outer(up, up) * (held * h2);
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
                        // face and friction joins its forces, against the
                        // velocity the step's forces would give it (`trial`,
                        // as leapfrog's velocity-level Coulomb), never more
                        // than would stop it. (Against the velocity at the
                        // step's start, up to the whole tangential force
                        // pushed sideways wherever that velocity was small
                        // and turned: a cloth draped over a box chattered at
                        // 0.2–0.6 m/s, docs/benchmarks.md, "Friction that
                        // pushed sideways".)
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
                        let stop = trial.length() / (h * w);
                        let against = trial.normalize_or_zero();
                        rhs -= against * (resist.min(stop) * h);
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
            let job = job_len(n);
            s.x.par_chunks_mut(job)
                .zip(s.r.par_chunks_mut(job))
                .zip(s.dots.par_chunks_mut(job))
                .enumerate()
                .for_each(|(k, ((xs, rs), dots))| {
                    for (j, ((x, r), dot)) in xs.iter_mut().zip(rs.iter_mut()).zip(dots).enumerate()
                    {
                        let i = k * job + j;
                        *x += c[i] * alpha;
                        *r -= filter[i].apply(q[i]) * alpha;
                        *dot = r.dot(pre[i] * *r);
                    }
                });
            let dots = &s.dots;
            deterministic_sum(n, |i| dots[i])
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

/// `q = A p` for `p` = the scratch's `x` or `c`, unfiltered, with
/// `A = M (1 + h·damping) + h D + h² K`; returns `p · S q` (S the filter).
/// One pass: each particle gathers its row.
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
    let seam_stencils = !model.bending.seam_of.is_empty();
    if seam_stencils {
        seam_curvature(model, p, &s.joined, &mut s.curvature);
    }
    let touch_k = s.touch_stiffness * h2;
    for t in s.touch_pairs.iter_mut() {
        t.product = t.touch.along(p);
    }
    let (touch_starts, touch_entries, touch_pairs) =
        (&s.touch_starts, &s.touch_entries, &s.touch_pairs);
    let pattern = s.pattern.as_ref().expect("the step built the pattern");
    let (system, curvature, seam_k) = (&s.system, &s.curvature, &s.seam_stiffness);
    let g = &model.gather;
    let pairs = &model.seams.pairs;
    let filter = &s.filter;
    let up = model.hold_axis();
    let job = job_len(p.len());
    s.q.par_chunks_mut(job)
        .zip(s.dots.par_chunks_mut(job))
        .enumerate()
        .for_each(|(k, (out, dots))| {
            for (j, (q, dot)) in out.iter_mut().zip(dots).enumerate() {
                let i = k * job + j;
                let mut sum = p[i] * (model.mass[i] * (1.0 + medium));
                let row = pattern.row(i);
                for (block, &col) in system[row.clone()].iter().zip(&pattern.columns[row]) {
                    sum += *block * p[col as usize];
                }
                sum += pattern.second_ring_product(i, p) * h2;
                if seam_stencils {
                    for &(k, w) in pattern.seam_bends_of(i) {
                        sum += curvature[k as usize] * (w * h2);
                    }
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
                    sum += up * (up.dot(p[i]) * model.hold[i] * h2);
                }
                if !touch_starts.is_empty() {
                    let range = touch_starts[i] as usize..touch_starts[i + 1] as usize;
                    for &(k, c) in &touch_entries[range] {
                        let t = &touch_pairs[k as usize];
                        sum += t.touch.normal * (touch_k * c * t.product);
                    }
                }
                *q = sum;
                *dot = p[i].dot(filter[i].apply(sum));
            }
        });
    let dots = &s.dots;
    deterministic_sum(dots.len(), |i| dots[i])
}

/// The curvature `Σ w_j p_j` of each seam stencil of `p`, zero for those
/// whose seam is not joined ([`crate::model::Bending::acting_curvature`]).
fn seam_curvature(model: &Model, p: &[DVec3], joined: &[Option<f64>], out: &mut [DVec3]) {
    let (bending, len) = (&model.bending, out.len());
    out.par_iter_mut()
        .enumerate()
        .with_min_len(job_len(len))
        .for_each(|(k, d)| *d = bending.acting_curvature(bending.seam_first + k, p, joined));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assembly::sewn_rectangles;
    use crate::{Fabric, ModelBuilder, Placement};

    /// Two panels sewn along an edge, with stencils across the seam.
    fn sewn_panels() -> Model {
        let mut a = sewn_rectangles(&[("left", 0.1, 0.15), ("right", 0.1, 0.15)]);
        a.pieces[1].placement = Placement {
            position: DVec3::new(0.1, 0.0, 0.0),
            ..Placement::default()
        };
        let mut builder = ModelBuilder::new(Fabric {
            bending: 1e-4,
            ..Fabric::default()
        });
        builder.pieces = a.pieces;
        builder.seams = a.seams;
        builder.sewing.seam_bending = true;
        builder.build().unwrap()
    }

    /// `A p` summed from its definition, element by element: mass and
    /// medium, each triangle's 3 × 3 corner blocks, each acting bending
    /// stencil's `h² w wᵀ`, each seam pair's springs.
    fn reference_product(
        model: &Model,
        s: &ImplicitScratch,
        p: &[DVec3],
        h: f64,
        medium: f64,
        joined: &[Option<f64>],
    ) -> Vec<DVec3> {
        let h2 = h * h;
        let mut q: Vec<DVec3> = (0..p.len())
            .map(|i| p[i] * (model.mass[i] * (1.0 + medium)))
            .collect();
        for (t, m) in model.membranes.iter().enumerate() {
            let coef = corner_coefficients(m);
            let [c_uu, c_uv, c_vv] = s.elements[t];
            for (k, &(ak, ck)) in coef.iter().enumerate() {
                for (l, &(al, cl)) in coef.iter().enumerate() {
                    let block = c_uu * (ak * al)
                        + c_uv * (ak * cl)
                        + c_uv.transpose() * (ck * al)
                        + c_vv * (ck * cl);
                    q[m.vertices[k] as usize] += block * p[m.vertices[l] as usize];
                }
            }
        }
        let bending = &model.bending;
        for k in 0..bending.len() {
            let d = bending.acting_curvature(k, p, joined);
            for e in bending.starts[k] as usize..bending.starts[k + 1] as usize {
                q[bending.vertices[e] as usize] += d * (bending.weights[e] * h2);
            }
        }
        for (pair, &[a, b]) in model.seams.pairs.iter().enumerate() {
            let pull = &s.seam_stiffness[pair];
            let (pa, pb) = (p[a as usize], p[b as usize]);
            q[a as usize] += ((pa - pb) * pull.stiffness + (pa + pb) * pull.lift_stiffness) * h2;
            q[b as usize] += ((pb - pa) * pull.stiffness + (pa + pb) * pull.lift_stiffness) * h2;
        }
        q
    }

    /// The assembled system (membrane blocks per slot, bending's one-ring
    /// in the blocks and its second ring apart, seam stencils by their
    /// curvatures) multiplies as the sum of its elements does, with the
    /// seam open and joined.
    #[test]
    fn the_assembled_product_is_the_sum_of_the_elements_products() {
        let model = sewn_panels();
        assert!(
            !model.bending.seam_of.is_empty(),
            "stencils across the seam"
        );
        let h = 1.0 / 60.0;
        for joined in [None, Some(0.0)] {
            let mut state = State::new(&model);
            state.seams_closed_at = vec![joined];
            // A curved, stretched configuration and a velocity field.
            for (i, x) in state.positions.iter_mut().enumerate() {
                let k = i as f64;
                *x += DVec3::new(
                    0.01 * (3.0 * k).sin(),
                    0.02 * (0.7 * k).cos(),
                    0.03 * x.x * x.x,
                );
                state.velocities[i] = DVec3::new((1.3 * k).cos(), 0.1, (2.1 * k).sin()) * 0.1;
            }
            let forces = vec![DVec3::ZERO; model.particle_count()];
            let around = Surroundings::at(&model, 0.0, &state.seams_closed_at);
            let mut s = ImplicitScratch::default();
            integrate(
                &model,
                &mut state,
                &forces,
                &mut s,
                &ImplicitSettings::default(),
                around,
                h,
            );
            let p: Vec<DVec3> = (0..model.particle_count())
                .map(|i| DVec3::new((0.9 * i as f64).sin(), (0.4 * i as f64).cos(), 0.5))
                .collect();
            s.x.clone_from(&p);
            let medium = h * around.damping;
            multiply(&model, &mut s, h * h, medium, around.hold, Source::X);
            let expected = reference_product(&model, &s, &p, h, medium, &[joined]);
            let scale = expected.iter().map(|q| q.length()).fold(0.0, f64::max);
            for (i, (q, e)) in s.q.iter().zip(&expected).enumerate() {
                assert!(
                    (*q - *e).length() <= 1e-12 * scale,
                    "particle {i}: {q} against {e} (joined {joined:?})"
                );
            }
        }
    }
}
