//! Bounding-volume hierarchy over the cloth triangles: the broad phase of
//! the cloth–cloth stage ([`crate::cloth`]), with normal-cone culling.
//!
//! The tree is built once, from the pattern layout (each piece's 2D rest
//! positions): the pieces first, then each piece split at the median of its
//! triangles' rest centroids along the longer side, down to leaves of at
//! most [`LEAF`] triangles. Its nodes are patches of one piece that stay
//! neighbours however the cloth moves; each step refits the boxes and the
//! normal cones bottom-up.
//!
//! **Culling** (Volino & Magnenat-Thalmann 1994, "Efficient self-collision
//! detection on smoothly discretized surface animations using geometrical
//! shape regularity"). Take a patch of one piece whose boundary is one
//! closed walk of edges, or walks that touch at corners where the patch's
//! triangles meet in separate fans; whose triangle normals all lie within
//! [`FLAT_ANGLE`] (< 90°) of an axis; and whose boundary, projected onto
//! the plane across that axis, crosses and folds onto itself nowhere, with
//! the fans at a shared corner apart. Then it projects one-to-one onto
//! that plane: the number of its triangles over a point is the projected
//! boundary's winding number about it, at most 1. So no two of its
//! triangles that share no corner meet. Here this holds for the whole
//! step: a triangle's normal while its corners move linearly is a positive
//! blend of three vectors (at the start, at the end, and a mixed term), all
//! kept within the cone; and the boundary is tested as moving segments
//! (the times an end crosses another segment, or two sides at a corner
//! turn parallel: quadratics). The search then skips the pairs within such
//! a patch: none of them can cross during the step, and a patch laid out
//! in one sheet has no layers to keep apart. Leaves of fewer than
//! [`MIN_CULLED`] triangles are not tested (their one to three pairs cost
//! less than the test).
//!
//! Every query visits node pairs in a fixed order, so the pairs come out in
//! the same order whatever the thread count.

use crate::mesh::Aabb;
use crate::model::Model;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};

/// Most triangles in a leaf.
const LEAF: usize = 4;

/// Fewest triangles in a patch tested for culling.
const MIN_CULLED: u32 = 4;

/// Largest angle between a culled patch's normals and its axis [rad].
pub const FLAT_ANGLE: f64 = std::f64::consts::FRAC_PI_3;

#[derive(Clone, Copy, Debug)]
struct Node {
    /// The node's triangles: `order[start..start + count]`.
    start: u32,
    count: u32,
    /// Right child (the left is the next node); 0 for a leaf.
    right: u32,
}

/// The hierarchy's fixed part (built once per model).
#[derive(Clone, Debug, Default)]
pub struct SurfaceBvh {
    /// Nodes in depth-first order (a parent before its children).
    nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    order: Vec<u32>,
    /// Per node of one piece with at least [`MIN_CULLED`] triangles, its
    /// boundary as closed walks of particles ([`boundary_walk`]; empty when
    /// it is not one such boundary): `loops[loop_starts[i]..loop_starts[i +
    /// 1]]`.
    loop_starts: Vec<u32>,
    loops: Vec<u32>,
}

/// A cone of directions: unit axis, cosine and sine of its half-angle (a
/// zero axis: no cone).
#[derive(Clone, Copy, Debug, Default)]
struct Cone {
    axis: DVec3,
    cos: f64,
    sin: f64,
}

/// The hierarchy's per-query part.
#[derive(Clone, Debug, Default)]
pub struct Refit {
    boxes: Vec<Aabb>,
    cones: Vec<Cone>,
    /// Per node: holds a triangle to search (all when no marks are given).
    marked: Vec<bool>,
}

/// The motion of a step, for culling: start and end positions.
#[derive(Clone, Copy)]
pub struct Motion<'a> {
    pub x0: &'a [DVec3],
    pub x1: &'a [DVec3],
}

/// A traversal task: the pairs within a node, or between two nodes.
#[derive(Clone, Copy, Debug)]
enum Task {
    Within(u32),
    Between(u32, u32),
}

/// Depth to which the traversal is split into tasks run in parallel.
const TASK_DEPTH: usize = 6;

impl SurfaceBvh {
    pub fn new(model: &Model) -> SurfaceBvh {
        let nt = model.triangles.len();
        let centroid: Vec<DVec2> = model
            .triangles
            .iter()
            .map(|t| t.iter().map(|&i| model.rest[i as usize]).sum::<DVec2>() / 3.0)
            .collect();
        let mut piece_of = vec![0u32; nt];
        for (k, p) in model.pieces.iter().enumerate() {
            piece_of[p.triangles.clone()].fill(k as u32);
        }
        let mut bvh = SurfaceBvh {
            nodes: Vec::with_capacity(2 * nt.div_ceil(LEAF)),
            order: (0..nt as u32).collect(),
            loop_starts: Vec::new(),
            loops: Vec::new(),
        };
        if nt > 0 {
            bvh.build(0, nt, &centroid, &piece_of);
        }
        bvh.find_loops(&model.triangles, &piece_of);
        bvh
    }

    fn build(&mut self, start: usize, end: usize, centroid: &[DVec2], piece_of: &[u32]) {
        let id = self.nodes.len();
        self.nodes.push(Node {
            start: start as u32,
            count: (end - start) as u32,
            right: 0,
        });
        if end - start <= LEAF {
            return;
        }
        let tris = &mut self.order[start..end];
        let mid = if one_piece(tris, piece_of) {
            // Median of the rest centroids along the longer side.
            let (lo, hi) = tris.iter().fold(
                (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |(lo, hi), &t| (lo.min(centroid[t as usize]), hi.max(centroid[t as usize])),
            );
            let axis = usize::from(hi.y - lo.y > hi.x - lo.x);
            let half = tris.len() / 2;
            tris.select_nth_unstable_by(half, |&a, &b| {
                centroid[a as usize][axis]
                    .total_cmp(&centroid[b as usize][axis])
                    .then(a.cmp(&b))
            });
            start + half
        } else {
            // Between pieces (each a contiguous run of triangles): at the
            // piece boundary nearest the middle.
            tris.sort_unstable();
            let half = tris.len() / 2;
            start
                + (1..tris.len())
                    .filter(|&k| piece_of[tris[k] as usize] != piece_of[tris[k - 1] as usize])
                    .min_by_key(|&k| k.abs_diff(half))
                    .unwrap_or(half)
        };
        self.build(start, mid, centroid, piece_of);
        self.nodes[id].right = self.nodes.len() as u32;
        self.build(mid, end, centroid, piece_of);
    }

    /// Each node's boundary (its oriented edges whose reverse is not in
    /// it), children before parents; kept as walks ([`boundary_walk`]) where
    /// it is one such boundary.
    fn find_loops(&mut self, triangles: &[[u32; 3]], piece_of: &[u32]) {
        let n = self.nodes.len();
        // Each oriented edge's triangle, by its third corner (a boundary
        // walk only asks for edges of the patch it walks round).
        let next: HashMap<[u32; 2], u32> = triangles
            .iter()
            .flat_map(|&[a, b, c]| [([a, b], c), ([b, c], a), ([c, a], b)])
            .collect();
        let mut boundary: Vec<Vec<[u32; 2]>> = vec![Vec::new(); n];
        let mut kept: Vec<Vec<u32>> = vec![Vec::new(); n];
        for i in (0..n).rev() {
            let node = self.nodes[i];
            let edges: Vec<[u32; 2]> = if node.right == 0 {
                self.node_triangles(i as u32)
                    .iter()
                    .flat_map(|&t| {
                        let [a, b, c] = triangles[t as usize];
                        [[a, b], [b, c], [c, a]]
                    })
                    .collect()
            } else {
                let (l, r) = (i + 1, node.right as usize);
                let mut e = std::mem::take(&mut boundary[l]);
                e.append(&mut std::mem::take(&mut boundary[r]));
                e
            };
            let set: HashSet<[u32; 2]> = edges.iter().copied().collect();
            let open: Vec<[u32; 2]> = edges
                .into_iter()
                .filter(|&[a, b]| !set.contains(&[b, a]))
                .collect();
            if node.count >= MIN_CULLED && one_piece(self.node_triangles(i as u32), piece_of) {
                kept[i] = boundary_walk(&open, &next).unwrap_or_default();
            }
            boundary[i] = open;
        }
        self.loop_starts = vec![0];
        for l in kept {
            self.loops.extend_from_slice(&l);
            self.loop_starts.push(self.loops.len() as u32);
        }
    }

    fn is_leaf(&self, i: u32) -> bool {
        self.nodes[i as usize].right == 0
    }

    /// The triangles of node `i`.
    pub fn node_triangles(&self, i: u32) -> &[u32] {
        let n = &self.nodes[i as usize];
        &self.order[n.start as usize..(n.start + n.count) as usize]
    }

    fn boundary_loop(&self, i: u32) -> &[u32] {
        &self.loops
            [self.loop_starts[i as usize] as usize..self.loop_starts[i as usize + 1] as usize]
    }

    /// Refits the node boxes to the triangles' `boxes` and, with `normals`
    /// (per triangle, [`normal_blend`] of the step), the normal cones; with
    /// `marks` (per triangle) only pairs with a marked triangle are to be
    /// searched.
    pub fn refit(
        &self,
        boxes: &[Aabb],
        normals: Option<&[[DVec3; 3]]>,
        marks: Option<&[bool]>,
        out: &mut Refit,
    ) {
        let n = self.nodes.len();
        out.boxes.clear();
        out.boxes.resize(n, Aabb::EMPTY);
        out.cones.clear();
        out.cones.resize(n, Cone::default());
        out.marked.clear();
        out.marked.resize(n, marks.is_none());
        for i in (0..n).rev() {
            let node = self.nodes[i];
            if node.right == 0 {
                let tris = self.node_triangles(i as u32);
                out.boxes[i] = tris
                    .iter()
                    .fold(Aabb::EMPTY, |b, &t| b.union(&boxes[t as usize]));
                if let Some(m) = marks {
                    out.marked[i] = tris.iter().any(|&t| m[t as usize]);
                }
                if let Some(normals) = normals {
                    out.cones[i] = cone_of(tris.iter().flat_map(|&t| normals[t as usize]));
                }
            } else {
                let (l, r) = (i + 1, node.right as usize);
                out.boxes[i] = out.boxes[l].union(&out.boxes[r]);
                if marks.is_some() {
                    out.marked[i] = out.marked[l] || out.marked[r];
                }
                if normals.is_some() {
                    out.cones[i] = merge(out.cones[l], out.cones[r]);
                }
            }
        }
    }

    /// Whether the pairs within node `i` can be skipped for this motion
    /// (see the module doc), with `cone` the node's normal cone.
    fn culled(&self, i: u32, cone: Cone, motion: &Motion) -> bool {
        let walks = self.boundary_loop(i);
        !walks.is_empty()
            && cone.axis != DVec3::ZERO
            && cone.cos >= FLAT_ANGLE.cos()
            && simple_loop(walks, cone.axis, motion.x0, motion.x1)
    }

    /// Whether node `i`, culled for some motion, may still be culled for
    /// the step `x0 → x1` (its cone found afresh from its triangles, the
    /// model's `triangles`).
    pub fn still_culled(&self, i: u32, triangles: &[[u32; 3]], x0: &[DVec3], x1: &[DVec3]) -> bool {
        let normals: Vec<DVec3> = self
            .node_triangles(i)
            .iter()
            .flat_map(|&t| normal_blend(&triangles[t as usize], x0, x1))
            .collect();
        self.culled(i, cone_of(normals.iter().copied()), &Motion { x0, x1 })
    }

    /// The particles of node `i`'s triangles (of the model's `triangles`),
    /// with repeats.
    pub fn node_particles<'a>(
        &'a self,
        i: u32,
        triangles: &'a [[u32; 3]],
    ) -> impl Iterator<Item = u32> + 'a {
        self.node_triangles(i)
            .iter()
            .flat_map(move |&t| triangles[t as usize])
    }

    /// Calls `emit(t, u, out)` for every pair of triangles whose boxes
    /// overlap (each unordered pair once, in a fixed order), less, with a
    /// motion, the pairs within culled patches and, with marks, the pairs
    /// without a marked triangle. Returns what the calls pushed, in that
    /// order, and the culled nodes.
    pub fn pairs<T: Send>(
        &self,
        refit: &Refit,
        boxes: &[Aabb],
        motion: Option<&Motion>,
        marks: Option<&[bool]>,
        emit: impl Fn(u32, u32, &mut Vec<T>) + Sync,
    ) -> (Vec<T>, Vec<u32>) {
        if self.nodes.is_empty() {
            return (Vec::new(), Vec::new());
        }
        let walk = |task: Task| {
            let mut w = Walk {
                bvh: self,
                refit,
                boxes,
                motion,
                marks,
                emit: &emit,
                out: Vec::new(),
                culled: Vec::new(),
            };
            match task {
                Task::Within(i) => w.within(i),
                Task::Between(i, j) => w.between(i, j),
            }
            (w.out, w.culled)
        };
        let mut tasks = Vec::new();
        let mut culled = Vec::new();
        self.split(0, 0, refit, motion, &mut tasks, &mut culled);
        let found: Vec<(Vec<T>, Vec<u32>)> = tasks.par_iter().map(|&t| walk(t)).collect();
        let mut out = Vec::new();
        for (pairs, c) in found {
            out.extend(pairs);
            culled.extend(c);
        }
        (out, culled)
    }

    /// Splits the search within node `i` into tasks in its depth-first
    /// order, down to [`TASK_DEPTH`] (independent of the thread count).
    fn split(
        &self,
        i: u32,
        depth: usize,
        refit: &Refit,
        motion: Option<&Motion>,
        tasks: &mut Vec<Task>,
        culled: &mut Vec<u32>,
    ) {
        if !refit.marked[i as usize] {
            return;
        }
        if motion.is_some_and(|m| self.culled(i, refit.cones[i as usize], m)) {
            culled.push(i);
            return;
        }
        if depth < TASK_DEPTH && !self.is_leaf(i) {
            let (l, r) = (i + 1, self.nodes[i as usize].right);
            self.split(l, depth + 1, refit, motion, tasks, culled);
            self.split(r, depth + 1, refit, motion, tasks, culled);
            tasks.push(Task::Between(l, r));
            return;
        }
        tasks.push(Task::Within(i));
    }
}

struct Walk<'a, T, F> {
    bvh: &'a SurfaceBvh,
    refit: &'a Refit,
    boxes: &'a [Aabb],
    motion: Option<&'a Motion<'a>>,
    marks: Option<&'a [bool]>,
    emit: &'a F,
    out: Vec<T>,
    culled: Vec<u32>,
}

impl<T, F: Fn(u32, u32, &mut Vec<T>)> Walk<'_, T, F> {
    fn take(&mut self, t: u32, u: u32) {
        let marked = |k: u32| self.marks.is_none_or(|m| m[k as usize]);
        if (marked(t) || marked(u)) && self.boxes[t as usize].overlaps(&self.boxes[u as usize]) {
            (self.emit)(t, u, &mut self.out);
        }
    }

    /// The search within node `i` (already known not culled, at a task's
    /// root).
    fn within(&mut self, i: u32) {
        let bvh = self.bvh;
        if bvh.is_leaf(i) {
            let tris = bvh.node_triangles(i);
            for (k, &t) in tris.iter().enumerate() {
                for &u in &tris[k + 1..] {
                    self.take(t, u);
                }
            }
            return;
        }
        let (l, r) = (i + 1, bvh.nodes[i as usize].right);
        self.child(l);
        self.child(r);
        self.between(l, r);
    }

    fn child(&mut self, i: u32) {
        if !self.refit.marked[i as usize] {
            return;
        }
        if self
            .motion
            .is_some_and(|m| self.bvh.culled(i, self.refit.cones[i as usize], m))
        {
            self.culled.push(i);
            return;
        }
        self.within(i);
    }

    fn between(&mut self, i: u32, j: u32) {
        let (refit, bvh) = (self.refit, self.bvh);
        if !(refit.marked[i as usize] || refit.marked[j as usize])
            || !refit.boxes[i as usize].overlaps(&refit.boxes[j as usize])
        {
            return;
        }
        let (li, lj) = (bvh.is_leaf(i), bvh.is_leaf(j));
        if li && lj {
            for &t in bvh.node_triangles(i) {
                if !self.boxes[t as usize].overlaps(&refit.boxes[j as usize]) {
                    continue;
                }
                for &u in bvh.node_triangles(j) {
                    self.take(t, u);
                }
            }
            return;
        }
        // Descend the larger node.
        if lj || (!li && bvh.nodes[i as usize].count >= bvh.nodes[j as usize].count) {
            let (l, r) = (i + 1, bvh.nodes[i as usize].right);
            self.between(l, j);
            self.between(r, j);
        } else {
            let (l, r) = (j + 1, bvh.nodes[j as usize].right);
            self.between(i, l);
            self.between(i, r);
        }
    }
}

/// Whether the triangles are all of one piece.
fn one_piece(tris: &[u32], piece_of: &[u32]) -> bool {
    tris.iter()
        .all(|&t| piece_of[t as usize] == piece_of[tris[0] as usize])
}

/// A triangle's normal during a step whose corners move linearly from `x0`
/// to `x1` is `(1 − s)² n₀ + s(1 − s) m + s² n₁`, `s ∈ [0, 1]`: a positive
/// blend of the three. Returned as unit vectors (zero: degenerate at the
/// start or end, so no cone holds it; a zero mixed term adds nothing and is
/// given as the start normal).
pub fn normal_blend(t: &[u32; 3], x0: &[DVec3], x1: &[DVec3]) -> [DVec3; 3] {
    let edges = |x: &[DVec3]| {
        let [a, b, c] = t.map(|i| x[i as usize]);
        (b - a, c - a)
    };
    let ((e0, f0), (e1, f1)) = (edges(x0), edges(x1));
    let unit = |n: DVec3| n.try_normalize().unwrap_or(DVec3::ZERO);
    let (n0, n1) = (unit(e0.cross(f0)), unit(e1.cross(f1)));
    let m = e0.cross(f1) + e1.cross(f0);
    [n0, m.try_normalize().unwrap_or(n0), n1]
}

/// The cone of some unit directions about their mean (none when one is
/// zero or they cancel).
fn cone_of(dirs: impl Iterator<Item = DVec3> + Clone) -> Cone {
    if dirs.clone().any(|n| n == DVec3::ZERO) {
        return Cone::default();
    }
    let Some(axis) = dirs.clone().sum::<DVec3>().try_normalize() else {
        return Cone::default();
    };
    let cos = dirs.map(|n| n.dot(axis)).fold(1.0f64, f64::min);
    Cone {
        axis,
        cos,
        sin: (1.0 - cos * cos).max(0.0).sqrt(),
    }
}

/// A cone holding both cones, about their axes' bisector; none when either
/// is wider than a flat patch's (a cone holding it is too).
fn merge(a: Cone, b: Cone) -> Cone {
    let flat = FLAT_ANGLE.cos();
    if a.axis == DVec3::ZERO || b.axis == DVec3::ZERO || a.cos < flat || b.cos < flat {
        return Cone::default();
    }
    let Some(axis) = (a.axis + b.axis).try_normalize() else {
        return Cone::default();
    };
    // cos(α + θ) for each, α its axis's angle to the bisector (both < 90°).
    let widen = |c: Cone| {
        let (ca, sa) = (c.axis.dot(axis), c.axis.cross(axis).length());
        ca * c.cos - sa * c.sin
    };
    let cos = widen(a).min(widen(b));
    Cone {
        axis,
        cos,
        sin: (1.0 - cos * cos).max(0.0).sqrt(),
    }
}

/// Separates the cycles of a node's boundary in [`SurfaceBvh::loops`].
const END: u32 = u32::MAX;

/// The boundary edges of a patch (its triangles' oriented edges whose
/// reverse is not among them) as closed walks of particles, each ended by
/// [`END`]: at a particle where the patch's triangles meet in more than one
/// fan, a walk goes on from the edge into a fan along the edge out of the
/// same fan (found by turning through the fan's triangles; `next`: for each
/// oriented edge of the mesh, the third corner of its triangle), so each
/// fan is a corner of one walk. `None` unless the walks all hang together
/// through shared particles (a patch of one piece touching itself at
/// corners, not one with a hole or in parts).
fn boundary_walk(edges: &[[u32; 2]], next: &HashMap<[u32; 2], u32>) -> Option<Vec<u32>> {
    let index: HashMap<[u32; 2], usize> = edges.iter().enumerate().map(|(k, &e)| (e, k)).collect();
    if edges.is_empty() || index.len() != edges.len() {
        return None;
    }
    // The edge out of `v` in the fan entered along `u → v`.
    let out_of = |u: u32, v: u32| -> Option<usize> {
        let mut w = *next.get(&[u, v])?;
        for _ in 0..=edges.len() {
            if let Some(&k) = index.get(&[v, w]) {
                return Some(k);
            }
            w = *next.get(&[w, v])?;
        }
        None
    };
    let mut used = vec![false; edges.len()];
    let mut walks = Vec::new();
    let mut cycles = 0;
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        cycles += 1;
        let mut k = start;
        loop {
            if used[k] {
                return None;
            }
            used[k] = true;
            walks.push(edges[k][0]);
            k = out_of(edges[k][0], edges[k][1])?;
            if k == start {
                break;
            }
        }
        walks.push(END);
    }
    if cycles > 1 {
        // One piece of boundary: the walks linked through shared particles.
        let mut seen: HashMap<u32, usize> = HashMap::new();
        let mut parent: Vec<usize> = (0..cycles).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        let mut c = 0;
        for &v in &walks {
            if v == END {
                c += 1;
                continue;
            }
            if let Some(&d) = seen.get(&v) {
                let (a, b) = (root(&mut parent, c), root(&mut parent, d));
                parent[a] = b;
            } else {
                seen.insert(v, c);
            }
        }
        let r = root(&mut parent, 0);
        if (0..cycles).any(|c| root(&mut parent, c) != r) {
            return None;
        }
    }
    Some(walks)
}

/// 2D cross product.
fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Roots in [0, 1] of `a s² + b s + c`, ascending; `None` when the
/// polynomial is about zero throughout.
fn roots01(a: f64, b: f64, c: f64) -> Option<([f64; 2], usize)> {
    let scale = a.abs().max(b.abs()).max(c.abs());
    let mut out = [0.0; 2];
    let mut n = 0;
    let mut push = |s: f64| {
        if (0.0..=1.0).contains(&s) {
            out[n] = s;
            n += 1;
        }
    };
    if scale == 0.0 {
        return None;
    }
    if a.abs() <= 1e-12 * scale {
        if b.abs() > 1e-12 * scale {
            push(-c / b);
        }
    } else {
        let d = b * b - 4.0 * a * c;
        if d >= 0.0 {
            let q = -0.5 * (b + b.signum() * d.sqrt());
            let (r1, r2) = (q / a, if q != 0.0 { c / q } else { 0.0 });
            push(r1.min(r2));
            push(r1.max(r2));
        }
    }
    Some((out, n))
}

/// Whether point `p` touches segment `q r` at some time of the step (all
/// three moving linearly: `[start, end]`), or is within `tol` of it at
/// either end.
fn point_meets_segment(p: [DVec2; 2], q: [DVec2; 2], r: [DVec2; 2], tol: f64) -> bool {
    let at = |v: [DVec2; 2], s: f64| v[0].lerp(v[1], s);
    let near = |s: f64| {
        let (p, q, r) = (at(p, s), at(q, s), at(r, s));
        let d = r - q;
        let len2 = d.length_squared();
        let w = if len2 > 0.0 {
            ((p - q).dot(d) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (q + d * w)).length() <= tol
    };
    if near(0.0) || near(1.0) {
        return true;
    }
    // cross(r − q, p − q) along the step: a quadratic in s.
    let (d0, d1) = (r[0] - q[0], r[1] - q[1] - (r[0] - q[0]));
    let (w0, w1) = (p[0] - q[0], p[1] - q[1] - (p[0] - q[0]));
    let (a, b, c) = (
        cross2(d1, w1),
        cross2(d0, w1) + cross2(d1, w0),
        cross2(d0, w0),
    );
    let Some((roots, n)) = roots01(a, b, c) else {
        return true; // on the segment's line all step
    };
    roots[..n].iter().any(|&s| {
        let (p, q, r) = (at(p, s), at(q, s), at(r, s));
        let d = r - q;
        let len2 = d.length_squared();
        len2 == 0.0 || {
            let w = (p - q).dot(d) / len2;
            (-1e-9..=1.0 + 1e-9).contains(&w)
        }
    })
}

/// Whether two directions, each moving linearly over the step (`[start,
/// end]`), ever point the same way: their cross product, a quadratic,
/// vanishes where they are parallel.
fn ever_aligned(d: [DVec2; 2], e: [DVec2; 2]) -> bool {
    let (d0, d1) = (d[0], d[1] - d[0]);
    let (e0, e1) = (e[0], e[1] - e[0]);
    let dot = |s: f64| (d0 + d1 * s).dot(e0 + e1 * s);
    match roots01(
        cross2(d1, e1),
        cross2(d0, e1) + cross2(d1, e0),
        cross2(d0, e0),
    ) {
        Some((roots, n)) => roots[..n].iter().any(|&s| dot(s) > 0.0),
        // Parallel all step: aligned if the dot product, a quadratic, is
        // ever positive (largest at an end or its vertex).
        None => {
            let (a, b) = (d1.dot(e1), d0.dot(e1) + d1.dot(e0));
            let vertex = if a < 0.0 { -b / (2.0 * a) } else { 0.0 };
            [0.0, 1.0, vertex.clamp(0.0, 1.0)]
                .iter()
                .any(|&s| dot(s) > 0.0)
        }
    }
}

/// Whether the closed walk of particles ([`boundary_walk`]), projected onto
/// the plane across `axis`, stays the boundary of a region covered once
/// over the step `x0 → x1`:
/// - no two of its segments that share no particle meet;
/// - at each corner the segments in and out never point the same way (the
///   walk does not fold back on itself);
/// - where the walk passes a particle more than once, the patch's wedges
///   there (each from the way out counter-clockwise to the way in) are
///   disjoint at the start, and no two of their sides ever point the same
///   way, so they stay disjoint.
fn simple_loop(walks: &[u32], axis: DVec3, x0: &[DVec3], x1: &[DVec3]) -> bool {
    let u = axis.any_orthonormal_vector();
    let v = axis.cross(u);
    let project = |p: DVec3| DVec2::new(p.dot(u), p.dot(v));
    // The corners of all walks, each with the corners before and after it
    // on its walk.
    let ring: Vec<u32> = walks.iter().copied().filter(|&i| i != END).collect();
    let k = ring.len();
    let (mut prev, mut next) = (vec![0; k], vec![0; k]);
    let mut first = 0;
    let mut c = 0;
    for &i in walks {
        if i == END {
            for j in first..c {
                prev[j] = if j == first { c - 1 } else { j - 1 };
                next[j] = if j + 1 == c { first } else { j + 1 };
            }
            first = c;
        } else {
            c += 1;
        }
    }
    let pts: Vec<[DVec2; 2]> = ring
        .iter()
        .map(|&i| [project(x0[i as usize]), project(x1[i as usize])])
        .collect();
    let span = pts.iter().flatten().fold(Aabb::EMPTY, |b, p| {
        b.union(&Aabb::from_points([p.extend(0.0)]))
    });
    let tol = 1e-9 * span.size().length().max(1e-9);
    let ray = |from: usize, to: usize| [pts[to][0] - pts[from][0], pts[to][1] - pts[from][1]];
    let (ins, outs): (Vec<[DVec2; 2]>, Vec<[DVec2; 2]>) =
        (0..k).map(|c| (ray(c, prev[c]), ray(c, next[c]))).unzip();
    if (0..k).any(|c| ever_aligned(ins[c], outs[c])) {
        return false;
    }
    // Particles the walk passes more than once.
    let mut visits: HashMap<u32, Vec<usize>> = HashMap::new();
    for (c, &i) in ring.iter().enumerate() {
        visits.entry(i).or_default().push(c);
    }
    let mut pinched = false;
    for cs in visits.values().filter(|cs| cs.len() > 1) {
        pinched = true;
        for (x, &c) in cs.iter().enumerate() {
            for &d in &cs[x + 1..] {
                for r in [ins[c], outs[c]] {
                    if [ins[d], outs[d]].iter().any(|&q| ever_aligned(r, q)) {
                        return false;
                    }
                }
            }
        }
        // At the start, counter-clockwise from each way out comes its own
        // way in.
        let mut sides: Vec<(f64, usize, bool)> = cs
            .iter()
            .flat_map(|&c| {
                let angle = |d: DVec2| d.y.atan2(d.x);
                [(angle(outs[c][0]), c, true), (angle(ins[c][0]), c, false)]
            })
            .collect();
        sides.sort_by(|a, b| a.0.total_cmp(&b.0));
        let m = sides.len();
        if (0..m)
            .any(|j| sides[j].2 && (sides[(j + 1) % m].1 != sides[j].1 || sides[(j + 1) % m].2))
        {
            return false;
        }
    }
    // Segments sharing no particle: sweep their boxes along the first axis.
    let boxes: Vec<(DVec2, DVec2)> = (0..k)
        .map(|s| {
            let (a, b) = (pts[s], pts[next[s]]);
            let lo = a[0].min(a[1]).min(b[0]).min(b[1]) - DVec2::splat(tol);
            let hi = a[0].max(a[1]).max(b[0]).max(b[1]) + DVec2::splat(tol);
            (lo, hi)
        })
        .collect();
    let ends = |s: usize| [ring[s], ring[next[s]]];
    let mut by_x: Vec<usize> = (0..k).collect();
    by_x.sort_unstable_by(|&a, &b| boxes[a].0.x.total_cmp(&boxes[b].0.x).then(a.cmp(&b)));
    let mut active: Vec<usize> = Vec::new();
    for &s in &by_x {
        let (lo, hi) = boxes[s];
        active.retain(|&a| boxes[a].1.x >= lo.x);
        for &a in &active {
            let adjacent = next[a] == s
                || next[s] == a
                || (pinched && ends(a).iter().any(|i| ends(s).contains(i)));
            if adjacent || boxes[a].1.y < lo.y || boxes[a].0.y > hi.y {
                continue;
            }
            let (p, q) = (pts[s], pts[next[s]]);
            let (r, t) = (pts[a], pts[next[a]]);
            if point_meets_segment(p, r, t, tol)
                || point_meets_segment(q, r, t, tol)
                || point_meets_segment(r, p, q, tol)
                || point_meets_segment(t, p, q, tol)
                || segments_cross(at0(p), at0(q), at0(r), at0(t))
            {
                return false;
            }
        }
        active.push(s);
    }
    true
}

fn at0(p: [DVec2; 2]) -> DVec2 {
    p[0]
}

/// Whether segments `a b` and `c d` cross (interiors; touching is left to
/// [`point_meets_segment`]).
fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (d1, d2) = (cross2(b - a, c - a), cross2(b - a, d - a));
    let (d3, d4) = (cross2(d - c, a - c), cross2(d - c, b - c));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still(p: DVec2) -> [DVec2; 2] {
        [p, p]
    }

    #[test]
    fn a_point_sweeping_across_a_segment_meets_it() {
        let (q, r) = (still(DVec2::new(0.0, 0.0)), still(DVec2::new(1.0, 0.0)));
        let across = [DVec2::new(0.5, 1.0), DVec2::new(0.5, -1.0)];
        let beside = [DVec2::new(1.5, 1.0), DVec2::new(1.5, -1.0)];
        assert!(point_meets_segment(across, q, r, 1e-12));
        assert!(!point_meets_segment(beside, q, r, 1e-12));
        // The segment sweeping over a point at rest.
        let p = still(DVec2::new(0.5, 0.5));
        let q = [DVec2::new(0.0, 0.0), DVec2::new(0.0, 1.0)];
        let r = [DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0)];
        assert!(point_meets_segment(p, q, r, 1e-12));
    }

    #[test]
    fn a_square_loop_is_simple_and_a_bow_tie_is_not() {
        let square = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, -1.0),
            DVec3::new(0.0, 0.0, -1.0),
        ];
        let ring = [0, 1, 2, 3, END];
        assert!(simple_loop(&ring, DVec3::Y, &square, &square));
        // The last two corners swap during the step: the loop crosses.
        let twisted = [square[0], square[1], square[3], square[2]];
        assert!(!simple_loop(&ring, DVec3::Y, &square, &twisted));
        assert!(!simple_loop(&ring, DVec3::Y, &twisted, &twisted));
    }

    /// Two triangles meeting at one corner, 0: a walk round each, through
    /// 0; the patch is simple until the second triangle turns over the
    /// first.
    #[test]
    fn a_walk_through_a_pinch_is_simple_while_its_wedges_stay_apart() {
        let triangles = [[0, 1, 2], [0, 3, 4]];
        let mut edges = Vec::new();
        let mut next = HashMap::new();
        for [a, b, c] in triangles {
            for (e, w) in [([a, b], c), ([b, c], a), ([c, a], b)] {
                edges.push(e);
                next.insert(e, w);
            }
        }
        let walk = boundary_walk(&edges, &next).expect("walks through the pinch");
        assert_eq!(walk, [0, 1, 2, END, 0, 3, 4, END]);
        let p = |x: f64, z: f64| DVec3::new(x, 0.0, z);
        // Seen from +y the corners go counter-clockwise in the (z, x) plane
        // of `any_orthonormal_vector`; the test only needs both to agree.
        let apart = [
            p(0.0, 0.0),
            p(1.0, 0.0),
            p(1.0, -1.0),
            p(-1.0, 0.0),
            p(-1.0, 1.0),
        ];
        let axis = ((apart[1] - apart[0]).cross(apart[2] - apart[0])).normalize();
        assert!(simple_loop(&walk, axis, &apart, &apart));
        // The second triangle turned about corner 0 onto the first.
        let over = [apart[0], apart[1], apart[2], p(1.0, 0.2), p(1.0, -0.8)];
        assert!(!simple_loop(&walk, axis, &apart, &over));
        assert!(!simple_loop(&walk, axis, &over, &over));
    }

    fn sheet() -> Model {
        let mut p = crate::Piece::new("sheet", crate::Contour::rectangle(0.4, 0.3), 0.02);
        p.placement = crate::Placement::horizontal(DVec3::ZERO);
        let mut b = crate::ModelBuilder::new(crate::Fabric::default());
        b.pieces = vec![p];
        b.build().unwrap()
    }

    /// The triangles in culled patches, and the triangle pairs searched.
    fn search(model: &Model, x0: &[DVec3], x1: &[DVec3]) -> (usize, Vec<(u32, u32)>) {
        let bvh = SurfaceBvh::new(model);
        let boxes: Vec<Aabb> = model
            .triangles
            .iter()
            .map(|t| Aabb::from_points(t.iter().flat_map(|&i| [x0[i as usize], x1[i as usize]])))
            .collect();
        let normals: Vec<[DVec3; 3]> = model
            .triangles
            .iter()
            .map(|t| normal_blend(t, x0, x1))
            .collect();
        let mut refit = Refit::default();
        bvh.refit(&boxes, Some(&normals), None, &mut refit);
        let motion = Motion { x0, x1 };
        let (pairs, culled) = bvh.pairs(&refit, &boxes, Some(&motion), None, |t, u, out| {
            out.push((t, u))
        });
        (
            culled.iter().map(|&i| bvh.node_triangles(i).len()).sum(),
            pairs,
        )
    }

    #[test]
    fn a_flat_sheet_is_one_culled_patch_and_a_folded_one_two() {
        let model = sheet();
        let nt = model.triangles.len();
        let x = model.initial_positions.clone();
        let (culled, pairs) = search(&model, &x, &x);
        assert_eq!((culled, pairs.len()), (nt, 0));
        // Folded over at x = 0.2, the halves 5 mm apart: each half is
        // culled, and the pairs between the layers are searched.
        let folded: Vec<DVec3> = x
            .iter()
            .map(|&p| {
                if p.x > 0.2 {
                    DVec3::new(0.4 - p.x, 0.005, p.z)
                } else {
                    p
                }
            })
            .collect();
        let (culled, pairs) = search(&model, &folded, &folded);
        assert_eq!(culled, nt);
        let centre_x = |t: u32| {
            model.triangles[t as usize]
                .iter()
                .map(|&i| x[i as usize].x)
                .sum::<f64>()
                / 3.0
        };
        let across = pairs
            .iter()
            .filter(|&&(t, u)| (centre_x(t) < 0.2) != (centre_x(u) < 0.2))
            .count();
        assert!(
            across > nt / 2,
            "{across} pairs across the fold of {}",
            pairs.len()
        );
        // Lifted in the middle into a steep ridge, it is not one patch.
        let ridge: Vec<DVec3> = x
            .iter()
            .map(|&p| p + DVec3::Y * (0.3 * (1.0 - (p.x - 0.2).abs() / 0.05).max(0.0)))
            .collect();
        let (culled, _) = search(&model, &ridge, &ridge);
        assert!(culled < nt, "{culled}");
    }
}
