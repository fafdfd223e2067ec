//! Cloth against cloth (self-collision), within a piece and across pieces.
//!
//! Two stages per step after the object collision stages ([`crate::solver`]):
//! 1. [`push`], on the end positions `x1` the integration and the object
//!    stages proposed for the step that started at `x0` (which is free of
//!    cloth intersections):
//!    - **broad phase**: a bounding-volume hierarchy over the triangles
//!      ([`crate::surface_bvh`], built once from the pattern layout),
//!      refitted to their swept boxes (`x0 ∪ x1`, grown by the thickness
//!      and a margin); triangle pairs whose boxes overlap give the
//!      vertex–triangle and edge–edge pairs, each found once (every
//!      particle and edge is paired from the one triangle that owns it),
//!      less those whose start distance minus their travel exceeds the
//!      thickness, and less those within a patch that cannot meet itself
//!      this step (normal-cone culling: a patch of one piece whose normals
//!      stay within 60° of an axis and whose boundary, projected across it,
//!      stays a simple polygon). The pairs are sorted by their particles
//!      and edges, so what follows does not depend on the order the
//!      hierarchy visits them in;
//!    - **proximity**: each pair keeps the side it had at `x0`; a pair closer
//!      than the thickness at `x1` (or passed through, when it started over
//!      the triangle) is pushed apart along the triangle normal (edge–edge:
//!      the edges' common normal) to the thickness, mass-weighted, Gauss–
//!      Seidel in the pairs' fixed order; a particle resting on an object
//!      at the step's start does not move (the layer above does: one that
//!      fell through it onto the body goes back on top). Then Coulomb
//!      friction between the layers on the pair's relative slip (what it
//!      takes off the step's displacement it takes off the velocity). A
//!      pushed particle is checked against the objects again, and loses its
//!      velocity against the push and gains none (inelastic: no energy
//!      added).
//! 2. [`fail_safe`]: the pairs are searched again around particles the
//!    push moved farther than the margin, and in culled patches the push
//!    moved that no longer pass the culling test; then every pair's
//!    trajectory `x0 → x` is tested for an actual crossing (the times its
//!    four points are coplanar, a cubic, then the distance at those times).
//!    Each particle of a crossing pair stays where the step started
//!    (`x = x0`, `v = 0`), repeated until no pair crosses. Since `x0` had no
//!    intersection and a particle that stays cannot cross anything, this
//!    ends, and the cloth never tunnels through itself.
//! 3. [`record_touching`]: the pairs within [`TOUCH_REACH`] thicknesses at
//!    the step's end (but not at a seam still open) go into the state; the
//!    next implicit step holds each
//!    apart as a stiff spring ([`crate::implicit`]), so that a layer resting
//!    on another is not pulled into it by the solve and pushed back here
//!    every step (which stored strain that the next step let go: a stack
//!    of cloths never came to rest).
//!
//! Pairs that share a particle, or a seam partner of one, are skipped:
//! they are neighbours, or become neighbours when the seam closes.
//!
//! **Seam bands** ([`SelfCollision::seam_bands`], off by default). Within
//! [`BAND_RINGS`] rings of a seam line the two sides of the seam (its two
//! edges' pieces) are not kept apart while the seam's band is open: from
//! the start until the seam is within the closing gap and no triangle of
//! one side intersects one of the other ([`ClothCollision::band_tangled`],
//! checked after each step; the band then closes for good,
//! `State::bands_closed_at`). Two panels' edges
//! arrive at a seam twisted — the front edge outside the back at one pair,
//! inside it at the next — and joining them takes one through the other
//! there: measured on the GarmentCode shirt with the sides kept apart,
//! 72 of 90 seams closed over five spacings at 2 cm, the side seams and
//! armholes left 4–10 mm open. A seam folded through itself as it closes
//! is to unfold under the bending across the joined seam
//! ([`crate::Sewing::seam_bending`], on with the bands), and the band
//! closes once it has; measured, in most runs some fold stays through
//! (docs/benchmarks.md, "Bending across seams; seam bands").
//! [`untangle`] removes initial intersections between pieces of different
//! layers; [`count_self_intersections`] is the exact end-of-run count.

use crate::collision::query::closest_segment_segment;
use crate::mesh::Aabb;
use crate::model::Model;
use crate::surface_bvh::{normal_blend, Motion, Refit, SurfaceBvh};
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Self-collision settings (scene `[self_collision]`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SelfCollision {
    /// Distance kept between cloth layers [m]; 0 takes the fabric
    /// thickness.
    pub thickness: f64,
    /// Coulomb friction coefficient between cloth layers (dimensionless).
    pub friction: f64,
    /// Jacobi passes of the proximity correction per step.
    pub iterations: u32,
    /// Seam bands: the two sides of a seam pass through each other near
    /// its line until it is closed and untangled (see the module doc).
    /// Off by default: measured, it closes more seams and often leaves a
    /// seam's sides through each other (docs/benchmarks.md, "Bending across
    /// seams; seam bands").
    pub seam_bands: bool,
}

impl Default for SelfCollision {
    fn default() -> SelfCollision {
        SelfCollision {
            thickness: 0.0,
            // Cotton on cotton, kinetic, about 0.3 (textile handbooks give
            // 0.2–0.6 for fabric on fabric).
            friction: 0.3,
            iterations: 4,
            seam_bands: false,
        }
    }
}

impl SelfCollision {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.thickness >= 0.0 && self.thickness.is_finite()) {
            return Err(format!(
                "self_collision.thickness must be ≥ 0 m, got {}",
                self.thickness
            ));
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            return Err(format!(
                "self_collision.friction must be ≥ 0, got {}",
                self.friction
            ));
        }
        if self.iterations == 0 || self.iterations > 100 {
            return Err(format!(
                "self_collision.iterations must be 1 to 100, got {}",
                self.iterations
            ));
        }
        Ok(())
    }
}

/// Self-collision data of a model: settings and the cloth topology.
#[derive(Clone, Debug)]
pub struct ClothCollision {
    pub settings: SelfCollision,
    /// Distance kept between layers [m].
    pub thickness: f64,
    /// Unique cloth edges.
    pub edges: Vec<[u32; 2]>,
    /// The three edges of each triangle (indexes `edges`).
    pub triangle_edges: Vec<[u32; 3]>,
    /// Per particle, its seam partners: `partners[partner_starts[i]..
    /// partner_starts[i + 1]]`.
    partner_starts: Vec<u32>,
    partners: Vec<u32>,
    /// Per triangle, which of its corners (bits 0–2) and edges (bits 3–5)
    /// it owns: each particle and edge is owned by its first triangle, and
    /// is paired only from there (no pair found twice).
    owned: Vec<u8>,
    /// The broad phase's hierarchy over the triangles.
    bvh: SurfaceBvh,
    /// Per particle, the seam bands it lies in: entries `2 s + side` in
    /// `band[band_starts[i]..band_starts[i + 1]]` (side 0: the seam's first
    /// edge's piece, 1: the second's), within [`BAND_RINGS`] rings of the
    /// seam line.
    band_starts: Vec<u32>,
    band: Vec<u32>,
    /// Per seam, the triangles with a corner in each side of its band.
    bands: Vec<[Vec<u32>; 2]>,
}

/// Width of a seam's band in rings of particles from the seam line.
pub const BAND_RINGS: usize = 2;

impl ClothCollision {
    pub fn new(model: &Model, settings: SelfCollision) -> ClothCollision {
        let n = model.particle_count();
        let mut edge_index = std::collections::HashMap::new();
        let mut edges = Vec::new();
        let triangle_edges: Vec<[u32; 3]> = model
            .triangles
            .iter()
            .map(|t| {
                [0, 1, 2].map(|k| {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    let key = (a.min(b), a.max(b));
                    *edge_index.entry(key).or_insert_with(|| {
                        edges.push([key.0, key.1]);
                        edges.len() as u32 - 1
                    })
                })
            })
            .collect();
        let mut lists = vec![Vec::new(); n];
        for &[a, b] in &model.seams.pairs {
            lists[a as usize].push(b);
            lists[b as usize].push(a);
        }
        let mut partner_starts = vec![0u32];
        let mut partners = Vec::new();
        for mut l in lists {
            l.sort_unstable();
            l.dedup();
            partners.extend_from_slice(&l);
            partner_starts.push(partners.len() as u32);
        }
        let mut vertex_owned = vec![false; n];
        let mut edge_owned = vec![false; edges.len()];
        let owned = model
            .triangles
            .iter()
            .zip(&triangle_edges)
            .map(|(t, e): (&[u32; 3], &[u32; 3])| {
                let mut bits = 0u8;
                for k in 0..3 {
                    if !std::mem::replace(&mut vertex_owned[t[k] as usize], true) {
                        bits |= 1 << k;
                    }
                    if !std::mem::replace(&mut edge_owned[e[k] as usize], true) {
                        bits |= 8 << k;
                    }
                }
                bits
            })
            .collect();
        let thickness = if settings.thickness > 0.0 {
            settings.thickness
        } else {
            model.fabric.thickness
        };
        let (band_starts, band, bands) = if settings.seam_bands {
            seam_bands(model, &edges)
        } else {
            (vec![0; n + 1], Vec::new(), Vec::new())
        };
        ClothCollision {
            settings,
            thickness,
            edges,
            triangle_edges,
            partner_starts,
            partners,
            owned,
            bvh: SurfaceBvh::new(model),
            band_starts,
            band,
            bands,
        }
    }

    fn bands_of(&self, i: u32) -> &[u32] {
        &self.band[self.band_starts[i as usize] as usize..self.band_starts[i as usize + 1] as usize]
    }

    /// Does a particle of `x` lie on one side of an open seam's band and
    /// one of `y` on the other (`open`: per seam, its band is open)?
    #[inline]
    fn across_open_band(&self, open: &[bool], x: &[u32], y: &[u32]) -> bool {
        x.iter().any(|&i| {
            self.bands_of(i).iter().any(|&e| {
                open[(e >> 1) as usize] && y.iter().any(|&j| self.bands_of(j).contains(&(e ^ 1)))
            })
        })
    }

    /// Does a triangle of one side of seam s's band intersect one of the
    /// other side (exact test; neighbours excluded)?
    pub fn band_tangled(&self, model: &Model, s: usize, positions: &[DVec3]) -> bool {
        let Some([first, second]) = self.bands.get(s) else {
            return false; // no bands
        };
        let corners = |t: u32| model.triangles[t as usize].map(|i| positions[i as usize]);
        let boxes: Vec<Aabb> = second
            .iter()
            .map(|&u| Aabb::from_points(corners(u)))
            .collect();
        first.iter().any(|&t| {
            let (a, pa) = (model.triangles[t as usize], corners(t));
            let ba = Aabb::from_points(pa);
            second.iter().zip(&boxes).any(|(&u, bu)| {
                let b = model.triangles[u as usize];
                ba.overlaps(bu)
                    && !a.iter().any(|&i| b.iter().any(|&j| self.related(i, j)))
                    && triangles_intersect(pa, corners(u))
            })
        })
    }

    fn partners_of(&self, i: u32) -> &[u32] {
        &self.partners
            [self.partner_starts[i as usize] as usize..self.partner_starts[i as usize + 1] as usize]
    }

    /// Same particle, or seam partners.
    #[inline]
    fn related(&self, a: u32, b: u32) -> bool {
        a == b || self.partners_of(a).contains(&b)
    }
}

/// The seam bands ([`ClothCollision`]): per particle its `2 s + side`
/// entries (a particle within reach of both sides of one seam, near a
/// dart's tip, is in neither), and per seam each side's triangles: those
/// with a corner in the side. A pair is exempt when a particle of each
/// feature lies in a side ([`ClothCollision::across_open_band`]), so any
/// intersection an exempt crossing leaves is between such triangles, and
/// [`ClothCollision::band_tangled`] sees it before the band closes.
#[allow(clippy::type_complexity)]
fn seam_bands(model: &Model, edges: &[[u32; 2]]) -> (Vec<u32>, Vec<u32>, Vec<[Vec<u32>; 2]>) {
    let n = model.particle_count();
    let ring = crate::model::neighbour_lists(n, edges.iter().copied());
    let seams = &model.seams;
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut bands = Vec::with_capacity(seams.len());
    let mut mark = vec![0u8; n];
    for s in 0..seams.len() {
        let pairs = &seams.pairs[seams.starts[s] as usize..seams.starts[s + 1] as usize];
        // Breadth first from each side's line, BAND_RINGS rings.
        let mut members: [Vec<u32>; 2] = [Vec::new(), Vec::new()];
        for (side, set) in members.iter_mut().enumerate() {
            let mut front: Vec<u32> = pairs.iter().map(|p| p[side]).collect();
            for _ in 0..=BAND_RINGS {
                let mut next = Vec::new();
                for &i in &front {
                    if mark[i as usize] & (1 << side) == 0 {
                        mark[i as usize] |= 1 << side;
                        set.push(i);
                        next.extend(ring[i as usize].iter().copied());
                    }
                }
                front = next;
            }
        }
        for (side, set) in members.iter().enumerate() {
            for &i in set {
                if mark[i as usize] == 1 << side {
                    lists[i as usize].push(2 * s as u32 + side as u32);
                }
            }
        }
        bands.push([1u8, 2u8].map(|bit| {
            (0..model.triangles.len() as u32)
                .filter(|&t| {
                    model.triangles[t as usize]
                        .iter()
                        .any(|&i| mark[i as usize] == bit)
                })
                .collect()
        }));
        for &i in members.iter().flatten() {
            mark[i as usize] = 0;
        }
    }
    let mut starts = vec![0u32];
    let mut band = Vec::new();
    for l in lists {
        band.extend(l);
        starts.push(band.len() as u32);
    }
    (starts, band, bands)
}

/// What the stage did in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClothStepReport {
    /// Vertex–triangle and edge–edge pairs pushed apart (cloth–cloth
    /// contacts).
    pub contacts: usize,
    /// Particles held at their start by the fail-safe.
    pub held: usize,
    /// Rounds of the fail-safe's crossing test.
    pub rounds: usize,
}

/// A pair of cloth features near each other this step.
#[derive(Clone, Copy, Debug)]
enum Pair {
    /// Particle, triangle; side: +1 when the particle starts on the side
    /// of the triangle's normal; over: it starts over the triangle (its
    /// projection inside), so ending behind it means it passed through.
    VertexFace {
        p: u32,
        t: u32,
        side: f64,
        over: bool,
    },
    /// Two edges; `reference`: the direction from the first edge to the
    /// second at the start; over: their closest points start inside both.
    EdgeEdge {
        a: u32,
        b: u32,
        reference: DVec3,
        over: bool,
    },
}

/// A cloth–cloth contact at the end of a step: a pair's four particles,
/// their weights in its contact point (first feature's point minus the
/// second's) and the normal from the second feature to the first; the
/// implicit solve of the next step keeps the pair from closing in as a
/// stiff spring ([`crate::implicit`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Touch {
    pub ids: [u32; 4],
    pub weights: [f64; 4],
    pub normal: DVec3,
}

impl Touch {
    /// `Σ_j w_j n · p_j` over the pair's particles: the contact's distance
    /// along its normal for positions, its closing rate for velocities.
    #[inline]
    pub fn along(&self, p: &[DVec3]) -> f64 {
        (0..4)
            .map(|j| self.normal.dot(p[self.ids[j] as usize]) * self.weights[j])
            .sum()
    }
}

/// Workspace of the stage.
#[derive(Clone, Debug, Default)]
pub struct ClothScratch {
    refit: Refit,
    /// Per particle, its box over the step (`x0 ∪ x1`) and its travel [m].
    particle_boxes: Vec<Aabb>,
    travels: Vec<f64>,
    triangle_boxes: Vec<Aabb>,
    /// Per triangle, its normals over the step ([`normal_blend`]).
    normals: Vec<[DVec3; 3]>,
    /// The patches the last full search culled.
    culled: Vec<u32>,
    pairs: Vec<Pair>,
    before: Vec<DVec3>,
    held: Vec<bool>,
    /// Inverse masses in the stage [1/kg].
    weights: Vec<f64>,
    /// Per particle, how far friction held it back this step [m].
    slowed: Vec<DVec3>,
    /// The push's passes ([`push`]): per particle, the push count at its
    /// last move; per pair, the count + 1 from which it did nothing.
    moved_at: Vec<u32>,
    idle_since: Vec<u32>,
    /// Per seam, whether its band is open: the two sides of an open band
    /// pass through each other (set by the solver each step; empty: none).
    pub open_bands: Vec<bool>,
}

impl Pair {
    /// The pair's features, as a sort key: vertex–triangle pairs by
    /// particle then triangle, then edge–edge pairs by their edges.
    fn key(&self) -> u64 {
        match *self {
            Pair::VertexFace { p, t, .. } => ((p as u64) << 32) | t as u64,
            Pair::EdgeEdge { a, b, .. } => (1 << 63) | ((a as u64) << 32) | b as u64,
        }
    }

    /// The particles of the pair and their weights in the contact point
    /// (the first with +, the others with −), for the given positions.
    fn stencil(&self, cloth: &ClothCollision, model: &Model) -> [u32; 4] {
        match *self {
            Pair::VertexFace { p, t, .. } => {
                let [a, b, c] = model.triangles[t as usize];
                [p, a, b, c]
            }
            Pair::EdgeEdge { a, b, .. } => {
                let [a0, a1] = cloth.edges[a as usize];
                let [b0, b1] = cloth.edges[b as usize];
                [a0, a1, b0, b1]
            }
        }
    }
}

/// Closest point on triangle `abc` to `p`, as barycentric weights of a, b, c.
fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> [f64; 3] {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    [1.0 - v - w, v, w]
}

/// How far outside a triangle (in barycentric coordinates) a projection
/// still counts as over it: a particle right above a vertex or an edge of
/// a layer below (identical pieces stacked) is over every triangle there.
const OVER_TOLERANCE: f64 = 1e-6;

/// Barycentric weights of `p`'s projection on triangle `abc`'s plane when
/// it falls inside the triangle (clamped to it), None otherwise.
fn projection_over(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<[f64; 3]> {
    let (e1, e2, r) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d20, d21) = (r.dot(e1), r.dot(e2));
    let denom = d00 * d11 - d01 * d01;
    if denom <= 1e-300 {
        return None;
    }
    let v = (d11 * d20 - d01 * d21) / denom;
    let w = (d00 * d21 - d01 * d20) / denom;
    let u = 1.0 - v - w;
    if u < -OVER_TOLERANCE || v < -OVER_TOLERANCE || w < -OVER_TOLERANCE {
        return None;
    }
    let [u, v, w] = [u, v, w].map(|x| x.max(0.0));
    let sum = u + v + w;
    Some([u / sum, v / sum, w / sum])
}

/// The weights of the pair's four particles in its contact: the first
/// feature's point minus the second's (vertex–face: `p − Σ βq`), with the
/// contact normal pointing from the second feature to the first at the
/// kept side, and the signed distance along it [m]. None when the feature
/// points are not over each other (a vertex beside the triangle, edges
/// whose closest points are at an end: another pair covers those).
fn contact(pair: &Pair, x: [DVec3; 4], cloth_thickness: f64) -> Option<([f64; 4], DVec3, f64)> {
    match *pair {
        Pair::VertexFace { side, over, .. } => {
            let [p, a, b, c] = x;
            let n = (b - a).cross(c - a);
            let len = n.length();
            if len < 1e-18 {
                return None;
            }
            let n = n / len * side;
            let d = n.dot(p - a);
            if d >= cloth_thickness || (d <= -cloth_thickness && !over) {
                return None;
            }
            let w = projection_over(p, a, b, c)?;
            Some(([1.0, -w[0], -w[1], -w[2]], n, d))
        }
        Pair::EdgeEdge {
            reference, over, ..
        } => {
            let [a0, a1, b0, b1] = x;
            let cross = (a1 - a0).cross(b1 - b0);
            // Where the closest points are inside both edges they are the
            // lines' own, a distance |n̂ · (a0 − b0)| apart: with that at least
            // the thickness (and a margin over rounding) the pair is apart
            // (the same answer as below, found without the closest points),
            // unless the edges were over each other at the start (`over`:
            // then a far distance on the wrong side is a crossing to undo).
            if !over {
                let (c2, apart) = (cross.length_squared(), cloth_thickness * (1.0 + 1e-6));
                if c2 > 0.0 && cross.dot(a0 - b0).powi(2) >= apart * apart * c2 {
                    return None;
                }
            }
            let (s, t) = closest_segment_segment(a0, a1, b0, b1);
            if s <= 0.0 || s >= 1.0 || t <= 0.0 || t >= 1.0 {
                return None;
            }
            let scale = (a1 - a0).length() * (b1 - b0).length();
            if cross.length() <= 1e-6 * scale {
                return None; // parallel edges: the vertex–face pairs hold them
            }
            // Normal from the second edge to the first, on the start side.
            let mut n = cross.normalize();
            if n.dot(reference) > 0.0 {
                n = -n;
            }
            let pa = a0.lerp(a1, s);
            let pb = b0.lerp(b1, t);
            let d = n.dot(pa - pb);
            if d >= cloth_thickness || (d <= -cloth_thickness && !over) {
                return None;
            }
            Some(([1.0 - s, s, -(1.0 - t), -t], n, d))
        }
    }
}

/// Runs the stage on the step just proposed: `state.positions_prev` → `state.positions`.
/// `recheck(i, x)` re-runs the object collision of particle i for a moved
/// end position and returns the corrected one, or None when that is inside
/// an object (the push is then undone).
#[allow(clippy::too_many_arguments)]
pub fn push(
    model: &Model,
    x0: &[DVec3],
    x: &mut [DVec3],
    v: &mut [DVec3],
    resting: &[bool],
    dt: f64,
    scratch: &mut ClothScratch,
    recheck: impl Fn(usize, DVec3) -> Option<DVec3> + Sync,
) -> ClothStepReport {
    let Some(cloth) = &model.self_collision else {
        return ClothStepReport::default();
    };
    let h = cloth.thickness;
    let mut report = ClothStepReport::default();
    find_pairs(model, cloth, x0, x, margin(cloth), None, scratch);
    scratch.before.clear();
    scratch.before.extend_from_slice(x);

    // Proximity: push pairs apart to the thickness. A particle that rested
    // on an object at the step's start is held by it: the layer above moves,
    // not it. (One that only reached the object this step may have passed
    // through the layer resting there, and must be free to go back.)
    scratch.weights.clear();
    scratch.weights.extend(
        model
            .inverse_mass
            .iter()
            .zip(resting)
            .map(|(&w, &r)| if r { 0.0 } else { w }),
    );
    let w = &scratch.weights;
    // Gauss–Seidel over the pairs in their (fixed) order: each push sees
    // the ones before it, so a particle in several pairs gets its full
    // correction (a Jacobi average would dilute it), and the bits do not
    // depend on the thread count.
    let mut depth = vec![0.0f64; scratch.pairs.len()];
    // A pair that did nothing when last looked at, none of whose particles
    // a push has moved since, would do nothing again: it is passed over
    // (the same bits; on the 1 cm shirt the passes took 1.8 s instead of
    // 3.0). `clock` counts the pushes, `moved_at` holds each particle's
    // count at its last push, `idle_since` each pair's count + 1 when it
    // last did nothing (0: it pushed).
    let mut clock = 0u32;
    scratch.moved_at.clear();
    scratch.moved_at.resize(x.len(), 0);
    scratch.idle_since.clear();
    scratch.idle_since.resize(scratch.pairs.len(), 0);
    let (moved_at, idle_since) = (&mut scratch.moved_at, &mut scratch.idle_since);
    for _ in 0..cloth.settings.iterations {
        let mut any = false;
        for (k, pair) in scratch.pairs.iter().enumerate() {
            let ids = pair.stencil(cloth, model);
            let idle = idle_since[k];
            if idle > 0 && ids.iter().all(|&i| moved_at[i as usize] < idle) {
                continue;
            }
            let pos = ids.map(|i| x[i as usize]);
            let Some((c, normal, d)) = contact(pair, pos, h) else {
                idle_since[k] = clock + 1;
                continue;
            };
            let wsum: f64 = (0..4).map(|k| c[k] * c[k] * w[ids[k] as usize]).sum();
            if wsum <= 0.0 {
                idle_since[k] = clock + 1;
                continue;
            }
            idle_since[k] = 0;
            clock += 1;
            for &i in &ids {
                moved_at[i as usize] = clock;
            }
            // No particle moves farther than the gap: where only particles
            // of small weight in the contact point can move (the others
            // held), the full correction would fling them.
            let lambda = (h - d) / wsum;
            let largest = (0..4)
                .map(|k| (lambda * c[k] * w[ids[k] as usize]).abs())
                .fold(0.0, f64::max);
            let lambda = lambda * ((h - d) / largest).min(1.0);
            for j in 0..4 {
                x[ids[j] as usize] += normal * (lambda * c[j] * w[ids[j] as usize]);
            }
            depth[k] += h - d;
            any = true;
        }
        if !any {
            break;
        }
    }
    report.contacts = depth.iter().filter(|&&d| d > 0.0).count();

    // Friction between the layers, on the pairs that were pushed: static
    // cancels the relative slip of the step, kinetic reduces it by μ × push.
    let mu = cloth.settings.friction;
    scratch.slowed.clear();
    scratch.slowed.resize(x.len(), DVec3::ZERO);
    if mu > 0.0 && report.contacts > 0 {
        for (pair, &pushed) in scratch.pairs.iter().zip(&depth) {
            if pushed <= 0.0 {
                continue;
            }
            let ids = pair.stencil(cloth, model);
            let pos = ids.map(|i| x[i as usize]);
            let Some((c, normal, _)) = contact(pair, pos, h * (1.0 + 1e-6)) else {
                continue;
            };
            let rel: DVec3 = (0..4).map(|k| (pos[k] - x0[ids[k] as usize]) * c[k]).sum();
            let tangential = rel - normal * normal.dot(rel);
            let slip = tangential.length();
            let wsum: f64 = (0..4).map(|k| c[k] * c[k] * w[ids[k] as usize]).sum();
            if slip <= 0.0 || wsum <= 0.0 {
                continue;
            }
            let cancel = if slip <= mu * pushed {
                tangential
            } else {
                tangential * (mu * pushed / slip)
            };
            let largest = (0..4)
                .map(|k| (c[k] * w[ids[k] as usize] / wsum).abs())
                .fold(0.0, f64::max);
            let cancel = cancel * (1.0 / largest).min(1.0);
            for j in 0..4 {
                let d = cancel * (c[j] * w[ids[j] as usize] / wsum);
                x[ids[j] as usize] -= d;
                scratch.slowed[ids[j] as usize] += d;
            }
        }
    }

    // A push must not put a particle into an object.
    x.par_iter_mut()
        .zip(scratch.before.par_iter())
        .enumerate()
        .with_min_len(4096)
        .for_each(|(i, (x, before))| {
            if *x != *before {
                *x = recheck(i, *x).unwrap_or(*before);
            }
        });

    // Velocities: a pushed particle loses its speed against the push and
    // gains none along it (inelastic; a deep push is a position fix, not a
    // launch); friction's change of the step's slip is a change of its
    // velocity (held back over the step, it is held back at its end).
    v.par_iter_mut()
        .zip(x.par_iter())
        .zip(scratch.before.par_iter())
        .zip(scratch.slowed.par_iter())
        .with_min_len(4096)
        .for_each(|(((v, x), before), slowed)| {
            if *x == *before {
                return;
            }
            let push = *x - *before + *slowed;
            let len = push.length();
            if len > 0.0 {
                let dir = push / len;
                let against = v.dot(dir);
                if against < 0.0 {
                    *v -= dir * against;
                }
            }
            *v -= *slowed / dt;
        });
    report
}

/// After [`fail_safe`]: the pairs within [`TOUCH_REACH`] thicknesses at
/// the step's end positions `x`, sorted, into `out`; less those with a
/// particle `sewing` marks (on a seam still open: a spring there held the
/// cloth a seam pair has to pass; measured on the 1 cm shirt, 11 of 18
/// seams closed with them, 17 without).
pub fn record_touching(
    model: &Model,
    cloth: &ClothCollision,
    x: &[DVec3],
    scratch: &ClothScratch,
    sewing: &[bool],
    out: &mut Vec<Touch>,
) {
    let h = cloth.thickness;
    let mut found: Vec<(u64, Touch)> = scratch
        .pairs
        .par_iter()
        .with_min_len(1024)
        .filter_map(|pair| {
            let ids = pair.stencil(cloth, model);
            if ids.iter().any(|&i| sewing[i as usize]) {
                return None;
            }
            let (weights, normal, d) = contact(pair, ids.map(|i| x[i as usize]), TOUCH_REACH * h)?;
            (d > -h).then_some((
                pair.key(),
                Touch {
                    ids,
                    weights,
                    normal,
                },
            ))
        })
        .collect();
    // The fail-safe's searches add pairs found before.
    found.sort_by_key(|f| f.0);
    found.dedup_by_key(|f| f.0);
    out.clear();
    out.extend(found.into_iter().map(|f| f.1));
}

/// How near, in thicknesses, a pair counts as touching.
pub const TOUCH_REACH: f64 = 1.1;

/// After [`push`]: holds every particle of a
/// pair whose trajectory `x0 → x` crosses at its start, until none does.
pub fn fail_safe(
    model: &Model,
    cloth: &ClothCollision,
    x0: &[DVec3],
    x: &mut [DVec3],
    v: &mut [DVec3],
    scratch: &mut ClothScratch,
    report: &mut ClothStepReport,
) {
    let n = model.particle_count();
    // Fail-safe: no trajectory may cross. The pairs found hold for the
    // trajectories as they now are, except those of a particle a push moved
    // by more than the margin: the pairs of the triangles around such
    // particles are found again and added (a pair found before that no
    // longer comes near cannot cross, so keeping it changes nothing).
    // The patches the search culled hold for the motion it saw; one whose
    // particles a push moved at all is tested again for the motion as it
    // now is, and searched if it fails.
    let (far, pushed): (Vec<bool>, Vec<bool>) = x
        .par_iter()
        .zip(scratch.before.par_iter())
        .with_min_len(4096)
        .map(|(x, b)| ((*x - *b).length() > margin(cloth), x != b))
        .unzip();
    let touched: Vec<u32> = scratch
        .culled
        .iter()
        .copied()
        .filter(|&i| {
            cloth
                .bvh
                .node_particles(i, &model.triangles)
                .any(|p| pushed[p as usize])
        })
        .collect();
    let mut failed: Vec<u32> = Vec::new();
    if !touched.is_empty() {
        let x: &[DVec3] = x;
        failed = touched
            .into_par_iter()
            .filter(|&i| !cloth.bvh.still_culled(i, &model.triangles, x0, x))
            .collect();
    }
    if far.iter().any(|&f| f) || !failed.is_empty() {
        let mut dirty: Vec<bool> = model
            .triangles
            .iter()
            .map(|t| t.iter().any(|&i| far[i as usize]))
            .collect();
        for &i in &failed {
            for &t in cloth.bvh.node_triangles(i) {
                dirty[t as usize] = true;
            }
        }
        find_pairs(model, cloth, x0, x, 0.0, Some(&dirty), scratch);
    }
    scratch.held.clear();
    scratch.held.resize(n, false);
    let mut fresh: Vec<u32> = Vec::new();
    loop {
        report.rounds += 1;
        let held = &scratch.held;
        let xs: &[DVec3] = x;
        let check_all = report.rounds == 1;
        let mark: Vec<bool> = if check_all {
            Vec::new()
        } else {
            let mut m = vec![false; n];
            for &i in &fresh {
                m[i as usize] = true;
            }
            m
        };
        let crossing: Vec<[u32; 4]> = scratch
            .pairs
            .par_iter()
            .with_min_len(1024)
            .filter_map(|pair| {
                let ids = pair.stencil(cloth, model);
                if !check_all && !ids.iter().any(|&i| mark[i as usize]) {
                    return None;
                }
                if ids.iter().all(|&i| held[i as usize]) {
                    return None;
                }
                let start = ids.map(|i| x0[i as usize]);
                let end = ids.map(|i| xs[i as usize]);
                let crosses = match pair {
                    Pair::VertexFace { .. } => crosses_vertex_face(start, end),
                    Pair::EdgeEdge { .. } => crosses_edge_edge(start, end),
                };
                crosses.then_some(ids)
            })
            .collect();
        fresh.clear();
        for ids in crossing {
            for i in ids {
                if !scratch.held[i as usize] {
                    scratch.held[i as usize] = true;
                    fresh.push(i);
                }
            }
        }
        if fresh.is_empty() {
            break;
        }
        for &i in &fresh {
            x[i as usize] = x0[i as usize];
        }
        report.held += fresh.len();
        if report.rounds > 10_000 {
            break; // cannot happen: each round holds a new particle
        }
    }

    for (v, &held) in v.iter_mut().zip(&scratch.held) {
        if held {
            *v = DVec3::ZERO;
        }
    }
}

/// How far the positions may move after the pairs were found, with the
/// pairs still valid [m].
fn margin(cloth: &ClothCollision) -> f64 {
    cloth.thickness
}

/// The broad phase: fills `scratch.pairs` with the pairs that may come
/// within the thickness during the step `x0 → x1`, from the triangle pairs
/// whose swept boxes overlap. A pair is dropped when its distance at the
/// start, less the distance its particles travel, is still more than the
/// thickness (distance is 1-Lipschitz in the motion): this leaves out the
/// flat neighbourhood of each particle. Pairs within a patch the hierarchy
/// culls for this motion are not searched (the patches are kept in
/// `scratch.culled` by a full search). The pairs found come sorted
/// ([`Pair::key`]). With `dirty` (per triangle) only the pairs of the dirty
/// triangles are searched, and added to the pairs already there.
fn find_pairs(
    model: &Model,
    cloth: &ClothCollision,
    x0: &[DVec3],
    x1: &[DVec3],
    margin: f64,
    dirty: Option<&[bool]>,
    scratch: &mut ClothScratch,
) {
    // Boxes grown by the margin, pairs kept within twice it: the pairs
    // then also hold for end positions moved by up to `margin`.
    let h = cloth.thickness + margin;
    let keep = cloth.thickness + 2.0 * margin;
    x0.par_iter()
        .zip(x1.par_iter())
        .with_min_len(4096)
        .map(|(&a, &b)| (Aabb::from_points([a, b]), (b - a).length()))
        .unzip_into_vecs(&mut scratch.particle_boxes, &mut scratch.travels);
    let (particle_boxes, travels) = (&scratch.particle_boxes, &scratch.travels);
    let travel = |i: u32| travels[i as usize];
    let swept = |ids: &[u32]| {
        ids.iter()
            .fold(Aabb::EMPTY, |b, &i| b.union(&particle_boxes[i as usize]))
    };
    model
        .triangles
        .par_iter()
        .with_min_len(4096)
        .map(|t| (swept(t).inflated(h), normal_blend(t, x0, x1)))
        .unzip_into_vecs(&mut scratch.triangle_boxes, &mut scratch.normals);
    cloth.bvh.refit(
        &scratch.triangle_boxes,
        Some(&scratch.normals),
        dirty,
        &mut scratch.refit,
    );
    let boxes = &scratch.triangle_boxes;
    let motion = Motion { x0, x1 };
    let open = &scratch.open_bands;
    let banded = open.iter().any(|&o| o);
    let fixed = |ids: [u32; 4]| ids.iter().all(|&i| model.inverse_mass[i as usize] == 0.0);
    let vertex_face = |p: u32, t: u32, out: &mut Vec<Pair>| {
        let tri = model.triangles[t as usize];
        if !swept(&[p]).inflated(h).overlaps(&boxes[t as usize])
            || tri.iter().any(|&q| cloth.related(p, q))
            || fixed([p, tri[0], tri[1], tri[2]])
            || (banded && cloth.across_open_band(open, &[p], &tri))
        {
            return;
        }
        let p0 = x0[p as usize];
        let [a, b, c] = tri.map(|i| x0[i as usize]);
        let w = closest_on_triangle(p0, a, b, c);
        let q = a * w[0] + b * w[1] + c * w[2];
        let reach = travel(p) + tri.iter().map(|&i| travel(i)).fold(0.0, f64::max);
        if (p0 - q).length() - reach > keep {
            return;
        }
        let normal = (b - a).cross(c - a);
        let side = if normal.dot(p0 - a) >= 0.0 { 1.0 } else { -1.0 };
        let over = projection_over(p0, a, b, c).is_some();
        out.push(Pair::VertexFace { p, t, side, over });
    };
    let edge_edge = |e: u32, f: u32, out: &mut Vec<Pair>| {
        let [a0, a1] = cloth.edges[e as usize];
        let [b0, b1] = cloth.edges[f as usize];
        if !swept(&[a0, a1]).inflated(h).overlaps(&swept(&[b0, b1]))
            || [a0, a1]
                .iter()
                .any(|&i| cloth.related(i, b0) || cloth.related(i, b1))
            || fixed([a0, a1, b0, b1])
            || (banded && cloth.across_open_band(open, &[a0, a1], &[b0, b1]))
        {
            return;
        }
        let (p, q) = (x0[a0 as usize], x0[a1 as usize]);
        let (r, s) = (x0[b0 as usize], x0[b1 as usize]);
        let (sa, tb) = closest_segment_segment(p, q, r, s);
        let mut reference = r.lerp(s, tb) - p.lerp(q, sa);
        let reach = travel(a0).max(travel(a1)) + travel(b0).max(travel(b1));
        if reference.length() - reach > keep {
            return;
        }
        let over = sa > 0.0 && sa < 1.0 && tb > 0.0 && tb < 1.0;
        if reference.length_squared() < 1e-24 {
            reference = (q - p).cross(s - r);
        }
        out.push(Pair::EdgeEdge {
            a: e,
            b: f,
            reference,
            over,
        });
    };
    let (mut found, culled) = cloth.bvh.pairs(
        &scratch.refit,
        boxes,
        Some(&motion),
        dirty,
        |ta, tb, out: &mut Vec<Pair>| {
            let (va, ea) = (
                model.triangles[ta as usize],
                cloth.triangle_edges[ta as usize],
            );
            let (vb, eb) = (
                model.triangles[tb as usize],
                cloth.triangle_edges[tb as usize],
            );
            let (own_a, own_b) = (cloth.owned[ta as usize], cloth.owned[tb as usize]);
            for k in 0..3 {
                if own_a & (1 << k) != 0 {
                    vertex_face(va[k], tb, out);
                }
                if own_b & (1 << k) != 0 {
                    vertex_face(vb[k], ta, out);
                }
            }
            for (i, &e) in ea.iter().enumerate() {
                if own_a & (8 << i) == 0 {
                    continue;
                }
                for (j, &f) in eb.iter().enumerate() {
                    if own_b & (8 << j) != 0 {
                        edge_edge(e.min(f), e.max(f), out);
                    }
                }
            }
        },
    );
    found.sort_unstable_by_key(Pair::key);
    if dirty.is_none() {
        scratch.pairs.clear();
        scratch.culled = culled;
    }
    scratch.pairs.extend(found);
}

/// Times in [0, 1] where `(B(t) × C(t)) · P(t) = 0` for linear `B, C, P`
/// (four points coplanar), ascending; at most 3 roots plus the ends.
fn coplanar_times(b: [DVec3; 2], c: [DVec3; 2], p: [DVec3; 2]) -> ([f64; 6], usize) {
    let (b0, b1, c0, c1, p0, p1) = (b[0], b[1], c[0], c[1], p[0], p[1]);
    let x0 = b0.cross(c0);
    let x1 = b0.cross(c1) + b1.cross(c0);
    let x2 = b1.cross(c1);
    let k = [
        x0.dot(p0),
        x1.dot(p0) + x0.dot(p1),
        x2.dot(p0) + x1.dot(p1),
        x2.dot(p1),
    ];
    let f = |t: f64| ((k[3] * t + k[2]) * t + k[1]) * t + k[0];
    let scale = k.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let tiny = 1e-12 * scale;
    // The cubic lies within its Bernstein coefficients over [0, 1]: all of
    // one sign, clear of `tiny` (with as much again for the rounding of the
    // values below), it has no root there, and no value within `tiny`.
    let bernstein = [
        k[0],
        k[0] + k[1] / 3.0,
        k[0] + (2.0 * k[1] + k[2]) / 3.0,
        k[0] + k[1] + k[2] + k[3],
    ];
    if bernstein.iter().all(|&b| b > 2.0 * tiny) || bernstein.iter().all(|&b| b < -2.0 * tiny) {
        return ([0.0; 6], 0);
    }
    // Split [0, 1] at the turning points, then bisect each sign change.
    let mut cuts = [0.0, 1.0, 1.0, 1.0];
    let mut ncuts = 1;
    let (qa, qb, qc) = (3.0 * k[3], 2.0 * k[2], k[1]);
    let mut turning = [f64::NAN; 2];
    if qa.abs() > 1e-300 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let r = disc.sqrt();
            turning = [(-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)];
            if turning[0] > turning[1] {
                turning.swap(0, 1);
            }
        }
    } else if qb.abs() > 1e-300 {
        turning[0] = -qc / qb;
    }
    for t in turning {
        if t > 0.0 && t < 1.0 {
            cuts[ncuts] = t;
            ncuts += 1;
        }
    }
    cuts[ncuts] = 1.0;
    ncuts += 1;
    let mut times = [0.0; 6];
    let mut count = 0;
    for w in cuts[..ncuts].windows(2) {
        let (mut lo, mut hi) = (w[0], w[1]);
        let (flo, fhi) = (f(lo), f(hi));
        if flo.abs() <= tiny || fhi.abs() <= tiny {
            if flo.abs() <= tiny {
                times[count] = lo;
                count += 1;
            }
            if fhi.abs() <= tiny {
                times[count] = hi;
                count += 1;
            }
            continue;
        }
        if (flo < 0.0) == (fhi < 0.0) {
            continue;
        }
        let neg_lo = flo < 0.0;
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if (f(mid) < 0.0) == neg_lo {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        times[count] = 0.5 * (lo + hi);
        count += 1;
    }
    (times, count)
}

/// Distance below which two features meeting at a coplanar time count as
/// crossing [m]: far below any thickness, above rounding.
const CROSSING_DISTANCE: f64 = 1e-7;

/// Does particle 0 pass through triangle (1, 2, 3) between `start` and `end`?
fn crosses_vertex_face(start: [DVec3; 4], end: [DVec3; 4]) -> bool {
    let at = |t: f64| [0, 1, 2, 3].map(|k| start[k].lerp(end[k], t));
    let b = [
        start[2] - start[1],
        (end[2] - end[1]) - (start[2] - start[1]),
    ];
    let c = [
        start[3] - start[1],
        (end[3] - end[1]) - (start[3] - start[1]),
    ];
    let p = [
        start[0] - start[1],
        (end[0] - end[1]) - (start[0] - start[1]),
    ];
    let (times, count) = coplanar_times(b, c, p);
    times[..count].iter().any(|&t| {
        let [p, a, b, c] = at(t);
        let w = closest_on_triangle(p, a, b, c);
        (p - (a * w[0] + b * w[1] + c * w[2])).length() < CROSSING_DISTANCE
    })
}

/// Do edges (0, 1) and (2, 3) pass through each other between `start` and `end`?
fn crosses_edge_edge(start: [DVec3; 4], end: [DVec3; 4]) -> bool {
    let at = |t: f64| [0, 1, 2, 3].map(|k| start[k].lerp(end[k], t));
    let rel = |k: usize| {
        [
            start[k] - start[0],
            (end[k] - end[0]) - (start[k] - start[0]),
        ]
    };
    let (times, count) = coplanar_times(rel(1), rel(3), rel(2));
    times[..count].iter().any(|&t| {
        let [a0, a1, b0, b1] = at(t);
        let (s, u) = closest_segment_segment(a0, a1, b0, b1);
        (a0.lerp(a1, s) - b0.lerp(b1, u)).length() < CROSSING_DISTANCE
    })
}

/// What [`untangle`] did to the initial placement.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UntangleReport {
    /// Intersecting triangle pairs between pieces of different layers at
    /// the start, and after untangling.
    pub intersections_before: usize,
    pub intersections_after: usize,
    /// Particles moved outward.
    pub moved_particles: usize,
    pub passes: usize,
    /// Pieces moved off pieces they were placed on ([`separate`]).
    pub separated_pieces: usize,
}

/// Each cloth triangle's piece (an index into `model.pieces`).
fn triangle_pieces(model: &Model) -> Vec<usize> {
    let mut piece_of = vec![0usize; model.triangles.len()];
    for (k, p) in model.pieces.iter().enumerate() {
        piece_of[p.triangles.clone()].fill(k);
    }
    piece_of
}

/// The nearest point to `p` of all the objects' faces within `radius` [m].
fn nearest_object_point(model: &Model, p: DVec3, radius: f64) -> Option<DVec3> {
    (model.objects.iter())
        .filter_map(|o| o.closest_within(p, radius))
        .min_by(|a, b| (*a - p).length().total_cmp(&(*b - p).length()))
}

/// Distance a piece placed on another moves off it per pass of
/// [`separate`] [m].
pub const SEPARATION: f64 = 0.005;

/// Least |cos| between the normals of two triangles [`separate`] takes as
/// placed on one another (25°).
const PARALLEL: f64 = 0.906;

/// Pieces placed on one another (in one plane, as GarmentCode places the
/// tiers of a tiered skirt or the two halves of a wrap front): where a
/// particle of one piece lies within [`TOUCH_REACH`] thicknesses of a
/// triangle of another piece facing the same way (normals within 25°) —
/// for a particle on the piece's outline, over the triangle's inside, not
/// on its edges up to rounding — the piece later in (layer, pattern) order
/// moves by [`SEPARATION`] along its mean normal turned away from the
/// nearest object (the outside), whole, so its shape and seams' lengths
/// stay; repeated
/// until no two pieces are that close (at most 10 passes). Which side of
/// each other they start on is then given, not left to rounding: started
/// within the thickness, the cloth stage took the tiers' sides from the
/// first step's motion and held thousands of particles a step
/// (docs/benchmarks.md). Pieces placed edge to edge stay, and so do pieces
/// that cross (a triangle through one of the other's, at an angle): that is
/// for the layers' [`untangle`].
/// Returns the number of pieces moved.
pub fn separate(model: &Model, cloth: &ClothCollision, x: &mut [DVec3]) -> usize {
    let pieces = &model.pieces;
    if pieces.len() < 2 {
        return 0;
    }
    let piece_of = triangle_pieces(model);
    // Outline particles: on an edge of one triangle only.
    let mut sides: Vec<[u32; 2]> = (model.triangles.iter())
        .flat_map(|t| (0..3).map(move |k| [t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])]))
        .collect();
    sides.sort_unstable();
    let mut outline = vec![false; x.len()];
    for run in sides.chunk_by(|a, b| a == b) {
        if run.len() == 1 {
            for i in run[0] {
                outline[i as usize] = true;
            }
        }
    }
    let reach = TOUCH_REACH * cloth.thickness;
    let rank = |k: usize| (pieces[k].layer, k);
    let mut moved = vec![false; pieces.len()];
    for _ in 0..10 {
        let boxes: Vec<Aabb> = model
            .triangles
            .iter()
            .map(|t| Aabb::from_points(t.map(|i| x[i as usize])).inflated(reach))
            .collect();
        let mut refit = Refit::default();
        cloth.bvh.refit(&boxes, None, None, &mut refit);
        let (found, _) = cloth.bvh.pairs(&refit, &boxes, None, None, |t, u, out| {
            let (pt, pu) = (piece_of[t as usize], piece_of[u as usize]);
            if pt == pu {
                return;
            }
            let (a, b) = (model.triangles[t as usize], model.triangles[u as usize]);
            let normal = |tri: [u32; 3]| {
                let [a, b, c] = tri.map(|j| x[j as usize]);
                (b - a).cross(c - a).normalize_or_zero()
            };
            if normal(a).dot(normal(b)).abs() < PARALLEL {
                return;
            }
            let over = |p: u32, tri: [u32; 3]| {
                if tri.iter().any(|&j| cloth.related(p, j)) {
                    return false;
                }
                let [a, b, c] = tri.map(|j| x[j as usize]);
                let w = closest_on_triangle(x[p as usize], a, b, c);
                (!outline[p as usize] || w.iter().all(|&w| w > 1e-6))
                    && (a * w[0] + b * w[1] + c * w[2] - x[p as usize]).length() < reach
            };
            let (pa, pb) = (a.map(|j| x[j as usize]), b.map(|j| x[j as usize]));
            let pair = if rank(pt) > rank(pu) {
                [pt, pu]
            } else {
                [pu, pt]
            };
            // Crossing at an angle, not lying in one plane to rounding.
            let off_plane = |p: &[DVec3; 3], q: &[DVec3; 3]| {
                let n = (q[1] - q[0]).cross(q[2] - q[0]).normalize_or_zero();
                p.iter().any(|&v| n.dot(v - q[0]).abs() > reach)
            };
            if triangles_intersect(pa, pb) && (off_plane(&pa, &pb) || off_plane(&pb, &pa)) {
                out.push((pair, true));
            } else if a.iter().any(|&p| over(p, b)) || b.iter().any(|&p| over(p, a)) {
                out.push((pair, false));
            }
        });
        let crossing: Vec<[usize; 2]> = (found.iter())
            .filter(|(_, c)| *c)
            .map(|(p, _)| *p)
            .collect();
        let mut later: Vec<usize> = (found.iter())
            .filter(|(p, c)| !*c && !crossing.contains(p))
            .map(|(p, _)| p[0])
            .collect();
        later.sort_unstable();
        later.dedup();
        if later.is_empty() {
            break;
        }
        for &k in &later {
            let piece = &pieces[k];
            let tris = &model.triangles[piece.triangles.clone()];
            let (mut normal, mut area, mut centre) = (DVec3::ZERO, 0.0, DVec3::ZERO);
            for t in tris {
                let [a, b, c] = t.map(|i| x[i as usize]);
                let n = (b - a).cross(c - a);
                normal += n;
                area += n.length();
                centre += n.length() * (a + b + c) / 3.0;
            }
            if area <= 0.0 {
                continue;
            }
            centre /= area;
            let nearest = nearest_object_point(model, centre, 1.0);
            let outward = nearest.map(|q| centre - q).unwrap_or(normal);
            // A piece bent round the body has no one normal: it moves away
            // from the body instead.
            let mut dir = if normal.length() > 0.5 * area {
                normal.normalize()
            } else {
                outward.normalize_or_zero()
            };
            if dir.dot(outward) < 0.0 {
                dir = -dir;
            }
            for p in &mut x[piece.particles.clone()] {
                *p += SEPARATION * dir;
            }
            moved[k] = true;
        }
    }
    moved.iter().filter(|&&m| m).count()
}

/// The untangling pass over the initial placement: where a piece of a
/// higher layer intersects one of a lower layer, the higher piece's
/// particles near the lower triangle are moved to the lower piece's outside
/// (its side away from the nearest object; its normal's side without
/// objects), at the thickness, until no such pair intersects (at most 20
/// passes). Pieces of one layer are left as placed. Returns the positions.
pub fn untangle(model: &Model, cloth: &ClothCollision) -> (Vec<DVec3>, UntangleReport) {
    let mut x = model.initial_positions.clone();
    let mut report = UntangleReport::default();
    let layers: Vec<i32> = model.pieces.iter().map(|p| p.layer).collect();
    if layers.iter().all(|&l| l == layers[0]) {
        return (x, report);
    }
    let piece_of = triangle_pieces(model);
    let mut moved = vec![false; x.len()];
    let h = cloth.thickness;
    for pass in 0..=20 {
        let pairs = intersecting_pairs(model, cloth, &x, |t, u| {
            layers[piece_of[t as usize]] != layers[piece_of[u as usize]]
        });
        if pass == 0 {
            report.intersections_before = pairs.len();
        }
        report.intersections_after = pairs.len();
        if pairs.is_empty() || pass == 20 {
            break;
        }
        report.passes += 1;
        let mut push = vec![DVec3::ZERO; x.len()];
        for (t, u) in pairs {
            let (low, high) = if layers[piece_of[t as usize]] < layers[piece_of[u as usize]] {
                (t, u)
            } else {
                (u, t)
            };
            let [a, b, c] = model.triangles[low as usize].map(|i| x[i as usize]);
            let mut n = (b - a).cross(c - a).normalize_or_zero();
            let centre = (a + b + c) / 3.0;
            if let Some(q) = nearest_object_point(model, centre, 0.5) {
                if n.dot(centre - q) < 0.0 {
                    n = -n;
                }
            }
            for i in model.triangles[high as usize] {
                let d = n.dot(x[i as usize] - a);
                if d < h {
                    let want = n * (h - d);
                    if want.length() > push[i as usize].length() {
                        push[i as usize] = want;
                    }
                }
            }
        }
        for (i, p) in push.iter().enumerate() {
            if *p != DVec3::ZERO {
                x[i] += *p;
                moved[i] = true;
            }
        }
    }
    report.moved_particles = moved.iter().filter(|&&m| m).count();
    (x, report)
}

/// Intersecting pairs of cloth triangles `(t, u)`, `t < u`, that `keep`
/// accepts, by the exact test; neighbours (sharing a particle or a seam
/// partner) excluded. In triangle order.
fn intersecting_pairs(
    model: &Model,
    cloth: &ClothCollision,
    positions: &[DVec3],
    keep: impl Fn(u32, u32) -> bool + Sync,
) -> Vec<(u32, u32)> {
    let boxes: Vec<Aabb> = model
        .triangles
        .iter()
        .map(|t| Aabb::from_points(t.map(|i| positions[i as usize])))
        .collect();
    let mut refit = Refit::default();
    cloth.bvh.refit(&boxes, None, None, &mut refit);
    let (mut found, _) = cloth.bvh.pairs(&refit, &boxes, None, None, |t, u, out| {
        let (t, u) = (t.min(u), t.max(u));
        let (a, b) = (model.triangles[t as usize], model.triangles[u as usize]);
        if !keep(t, u) || a.iter().any(|&i| b.iter().any(|&j| cloth.related(i, j))) {
            return;
        }
        let pa = a.map(|i| positions[i as usize]);
        if triangles_intersect(pa, b.map(|i| positions[i as usize])) {
            out.push((t, u));
        }
    });
    found.sort_unstable();
    found
}

/// Pairs of cloth triangles that intersect, by an exact test (Shewchuk's
/// orientation predicates): triangles sharing a particle or a seam partner
/// are neighbours and not counted.
pub fn count_self_intersections(model: &Model, positions: &[DVec3]) -> usize {
    let own;
    let cloth = match &model.self_collision {
        Some(c) => c,
        None => {
            own = ClothCollision::new(model, SelfCollision::default());
            &own
        }
    };
    intersecting_pairs(model, cloth, positions, |_, _| true).len()
}

fn orient(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let p = |v: DVec3| robust::Coord3D {
        x: v.x,
        y: v.y,
        z: v.z,
    };
    robust::orient3d(p(a), p(b), p(c), p(d))
}

/// Does segment `pq` cross triangle `abc` (properly: touching and coplanar
/// cases do not count)?
fn segment_crosses_triangle(p: DVec3, q: DVec3, [a, b, c]: [DVec3; 3]) -> bool {
    let (sp, sq) = (orient(a, b, c, p), orient(a, b, c, q));
    if sp == 0.0 || sq == 0.0 || (sp > 0.0) == (sq > 0.0) {
        return false;
    }
    let s1 = orient(p, q, a, b);
    let s2 = orient(p, q, b, c);
    let s3 = orient(p, q, c, a);
    (s1 > 0.0 && s2 > 0.0 && s3 > 0.0) || (s1 < 0.0 && s2 < 0.0 && s3 < 0.0)
}

/// Two triangles intersect when an edge of one crosses the other.
pub fn triangles_intersect(a: [DVec3; 3], b: [DVec3; 3]) -> bool {
    (0..3).any(|k| segment_crosses_triangle(a[k], a[(k + 1) % 3], b))
        || (0..3).any(|k| segment_crosses_triangle(b[k], b[(k + 1) % 3], a))
}

#[cfg(test)]
mod tests {
    use super::{
        closest_on_triangle, contact, coplanar_times, find_pairs, margin, ClothScratch, Pair,
    };
    use crate::collision::query::closest_segment_segment;
    use crate::{Contour, DVec3, ModelBuilder, Piece, Placement, SelfCollision};

    /// The fail-safe's search of the dirty triangles alone, added to the
    /// pairs found before the push, holds every pair a search of the whole
    /// cloth would find: two sheets 6 mm apart, the upper one dented 5 mm
    /// (more than the margin) towards the lower after the pairs were found.
    #[test]
    fn searching_the_dirty_triangles_finds_every_pair_a_full_search_does() {
        let sheet = |name: &str, y: f64| {
            let mut p = Piece::new(name, Contour::rectangle(0.1, 0.1), 0.01);
            p.placement = Placement::horizontal(DVec3::new(0.0, y, 0.0));
            p
        };
        let mut builder = ModelBuilder::new(crate::Fabric::default());
        builder.pieces = vec![sheet("low", 0.0), sheet("high", 0.006)];
        builder.self_collision = Some(SelfCollision::default());
        let model = builder.build().unwrap();
        let cloth = model.self_collision.as_ref().unwrap();
        let x0 = model.initial_positions.clone();
        let high = |p: DVec3| p.y > 0.003;
        let x1: Vec<DVec3> = x0
            .iter()
            .map(|&p| if high(p) { p - DVec3::Y * 0.0005 } else { p })
            .collect();
        let centre = DVec3::new(0.05, 0.006, -0.05);
        let dented = |p: DVec3| high(p) && (p - centre).length() < 0.025;
        let x2: Vec<DVec3> = x1
            .iter()
            .map(|&p| if dented(p) { p - DVec3::Y * 0.005 } else { p })
            .collect();
        assert!(x0.iter().filter(|&&p| dented(p)).count() >= 9);

        let mut s = ClothScratch::default();
        find_pairs(&model, cloth, &x0, &x1, margin(cloth), None, &mut s);
        let before = s.pairs.len();
        let dirty: Vec<bool> = model
            .triangles
            .iter()
            .map(|t| t.iter().any(|&i| dented(x0[i as usize])))
            .collect();
        find_pairs(&model, cloth, &x0, &x2, 0.0, Some(&dirty), &mut s);
        let incremental: std::collections::BTreeSet<_> = s.pairs.iter().map(Pair::key).collect();
        assert!(s.pairs.len() > before, "the dent adds pairs");

        let mut full = ClothScratch::default();
        find_pairs(&model, cloth, &x0, &x2, 0.0, None, &mut full);
        let full: std::collections::BTreeSet<_> = full.pairs.iter().map(Pair::key).collect();
        assert!(!full.is_empty());
        let missing: Vec<_> = full.difference(&incremental).collect();
        assert!(missing.is_empty(), "missed (keys in hex) {missing:x?}");
    }

    /// The search skips pairs within flat patches (normal-cone culling), and
    /// leaves out no pair in contact: a strip in a Z fold (its outer layers
    /// face the same way, 3 mm apart, a layer between them) and a strip
    /// rolled up (its turns face the same way, 3 mm apart). Every
    /// vertex–triangle and edge–edge pair nearer than the thickness plus the
    /// margin, by brute force, is among the pairs found.
    #[test]
    fn culling_flat_patches_leaves_out_no_pair_in_contact() {
        let mut p = Piece::new("strip", Contour::rectangle(0.6, 0.06), 0.01);
        p.placement = Placement::horizontal(DVec3::ZERO);
        let mut builder = ModelBuilder::new(crate::Fabric::default());
        builder.pieces = vec![p];
        builder.self_collision = Some(SelfCollision::default());
        let model = builder.build().unwrap();
        let cloth = model.self_collision.as_ref().unwrap();
        let reach = cloth.thickness + margin(cloth);
        let g = 0.0015;
        let zfold = |p: DVec3| {
            let u = p.x / 0.2;
            let x = match u {
                u if u < 1.0 => u,
                u if u < 2.0 => 2.0 - u,
                u => u - 2.0,
            };
            DVec3::new(0.2 * x, g * u, p.z)
        };
        let roll = |p: DVec3| {
            let theta = p.x / 0.04;
            let r = 0.04 + 2.0 * g * theta / std::f64::consts::TAU;
            DVec3::new(r * theta.cos(), r * theta.sin(), p.z)
        };
        for (name, shape) in [
            ("z fold", &zfold as &dyn Fn(DVec3) -> DVec3),
            ("roll", &roll),
        ] {
            let x: Vec<DVec3> = model.initial_positions.iter().map(|&p| shape(p)).collect();
            let mut s = ClothScratch::default();
            find_pairs(&model, cloth, &x, &x, margin(cloth), None, &mut s);
            let found: std::collections::BTreeSet<_> = s.pairs.iter().map(Pair::key).collect();
            let mut near = Vec::new();
            for p in 0..x.len() as u32 {
                for (t, tri) in model.triangles.iter().enumerate() {
                    if tri.iter().any(|&q| cloth.related(p, q)) {
                        continue;
                    }
                    let [a, b, c] = tri.map(|i| x[i as usize]);
                    let w = closest_on_triangle(x[p as usize], a, b, c);
                    let q = a * w[0] + b * w[1] + c * w[2];
                    if (x[p as usize] - q).length() < reach {
                        let t = t as u32;
                        near.push(
                            Pair::VertexFace {
                                p,
                                t,
                                side: 1.0,
                                over: false,
                            }
                            .key(),
                        );
                    }
                }
            }
            for (e, &[a0, a1]) in cloth.edges.iter().enumerate() {
                for (f, &[b0, b1]) in cloth.edges.iter().enumerate().skip(e + 1) {
                    if [a0, a1]
                        .iter()
                        .any(|&i| cloth.related(i, b0) || cloth.related(i, b1))
                    {
                        continue;
                    }
                    let [p, q, r, t] = [a0, a1, b0, b1].map(|i| x[i as usize]);
                    let (sa, tb) = closest_segment_segment(p, q, r, t);
                    if (r.lerp(t, tb) - p.lerp(q, sa)).length() < reach {
                        let (a, b, reference) = (e as u32, f as u32, DVec3::ZERO);
                        near.push(
                            Pair::EdgeEdge {
                                a,
                                b,
                                reference,
                                over: false,
                            }
                            .key(),
                        );
                    }
                }
            }
            assert!(near.len() > 500, "{name}: {} pairs in contact", near.len());
            let missing: Vec<_> = near.iter().filter(|k| !found.contains(k)).collect();
            assert!(
                missing.is_empty(),
                "{name}: missed {} of {} (keys in hex): {:x?}",
                missing.len(),
                near.len(),
                &missing[..missing.len().min(5)]
            );
            // The culling is at work: most triangles lie in culled patches.
            let culled: usize = s
                .culled
                .iter()
                .map(|&i| cloth.bvh.node_triangles(i).len())
                .sum();
            assert!(
                2 * culled > model.triangles.len(),
                "{name}: {culled} of {} triangles culled",
                model.triangles.len()
            );
        }
    }

    /// Points in the cube [−1, 1]³ from a fixed sequence.
    fn points(seed: &mut u64) -> impl FnMut() -> DVec3 + '_ {
        move || {
            let mut next = || {
                *seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (*seed >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            };
            DVec3::new(next(), next(), next())
        }
    }

    /// The Bernstein shortcut in `coplanar_times` leaves out no time: where
    /// the cubic changes sign over [0, 1] (sampled finely), a time is found.
    #[test]
    fn coplanar_times_finds_every_sign_change_of_the_cubic() {
        let mut seed = 7;
        let mut point = points(&mut seed);
        let mut changes = 0;
        for _ in 0..20_000 {
            let [b, c, p] = [0; 3].map(|_| [point(), point() * 0.3]);
            let at = |t: f64| {
                (b[0] + b[1] * t)
                    .cross(c[0] + c[1] * t)
                    .dot(p[0] + p[1] * t)
            };
            let signs = (0..=1000).map(|k| at(k as f64 / 1000.0) < 0.0);
            let changed = signs.clone().any(|s| s) && signs.clone().any(|s| !s);
            let (_, count) = coplanar_times(b, c, p);
            if changed {
                changes += 1;
                assert!(
                    count > 0,
                    "a sign change over [0, 1] with no time: {b:?} {c:?} {p:?}"
                );
            }
        }
        assert!(
            changes > 1_000,
            "the test should see sign changes: {changes}"
        );
    }

    /// The edge–edge contact by the lines' distance gives what the closest
    /// points give: on random pairs of edges, some within the thickness.
    #[test]
    fn edge_contact_from_the_lines_matches_the_closest_points() {
        let h = 0.05;
        let mut seed = 11;
        let mut point = points(&mut seed);
        let mut near = 0;
        for k in 0..50_000 {
            let (a0, b0) = (point(), point() * 0.1);
            let x = [a0, a0 + point() * 0.5, a0 + b0, a0 + b0 + point() * 0.5];
            let pair = Pair::EdgeEdge {
                a: 0,
                b: 1,
                reference: point(),
                over: k % 2 == 0,
            };
            let [p0, p1, q0, q1] = x;
            let (s, t) = closest_segment_segment(p0, p1, q0, q1);
            let cross = (p1 - p0).cross(q1 - q0);
            let d = (q0.lerp(q1, t) - p0.lerp(p1, s)).length();
            let expected = s > 0.0
                && s < 1.0
                && t > 0.0
                && t < 1.0
                && cross.length() > 1e-6 * (p1 - p0).length() * (q1 - q0).length()
                && (d < h || k % 2 == 0);
            let found = contact(&pair, x, h);
            if !expected {
                assert!(found.is_none(), "pair {k}: {x:?}");
            } else if k % 2 == 1 {
                assert!(found.is_some(), "pair {k}: {x:?}");
                near += 1;
            }
        }
        assert!(near > 100, "the test should see pairs in contact: {near}");
    }
}
