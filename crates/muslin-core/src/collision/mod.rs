//! Collision handling between fabric particles and solid objects: the
//! paper's two stages per step (method.md, "Collision handling"), object by
//! object: bounding-box cull, uniform grid, trajectory/face tests; then the
//! correction to the thickness, sliding and friction (in [`crate::solver`]).

pub mod grid;
pub mod query;

use crate::mesh::{Aabb, TriMesh};
use glam::DVec3;
use grid::{GridSpec, UniformGrid};
use query::{ccd_segment_face, distance_face_face, raycast_face, FaceHit, PackedFace};
use rayon::prelude::*;

/// A fixed solid object, prepared for collision queries.
#[derive(Clone, Debug)]
pub struct CollisionObject {
    pub name: String,
    /// The object's bounding box [m] (the paper's cull box).
    pub bounds: Aabb,
    pub faces: Vec<PackedFace>,
    pub grid: UniformGrid,
    /// Faces sharing a vertex with each face (compressed: `adjacent_starts[f]..
    /// adjacent_starts[f + 1]` indexes `adjacent`), for the sliding test.
    adjacent_starts: Vec<u32>,
    adjacent: Vec<u32>,
    /// Per face, the distance to the nearest face not adjacent to it [m]
    /// (capped at one cell; 0 where the mesh intersects itself). A particle sliding on face q that moves less
    /// than this in a step cannot reach any face but q's neighbours, so
    /// testing only those (the paper's rule) is exact.
    clearance: Vec<f64>,
    /// Every edge shared by exactly two faces: inside/outside is defined.
    pub closed: bool,
    pub vertex_count: usize,
}

/// A particle's contact with a face of an object.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Contact {
    pub object: u32,
    pub face: u32,
    /// +1 when the particle is on the side the face normal points to.
    pub side: f64,
}

/// Result of one trajectory test against all objects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectHit {
    pub contact: Contact,
    pub hit: FaceHit,
}

impl ObjectHit {
    /// Which of two hits of one trajectory ending at `end` to correct first:
    /// the earlier; among particles found inside the thickness layer (same
    /// t), the face it is deepest in — pushing out of the nearest face first
    /// leaves it clear of the others on convex parts (a tie by index would
    /// leave it in the layer of a neighbour); then the lower object, face.
    pub fn precedes(&self, other: &ObjectHit, end: DVec3) -> bool {
        if self.hit.t != other.hit.t {
            return self.hit.t < other.hit.t;
        }
        let (a, b) = (
            (end - self.hit.point).length_squared(),
            (end - other.hit.point).length_squared(),
        );
        if a != b {
            return a < b;
        }
        (self.contact.object, self.contact.face) < (other.contact.object, other.contact.face)
    }
}

impl CollisionObject {
    /// Prepares `mesh` for collisions. `margin` is the fabric thickness [m];
    /// `travel` the largest distance a particle is expected to move in a step
    /// [m] (used by the automatic grid).
    pub fn new(
        name: &str,
        mesh: &TriMesh,
        grid: GridSpec,
        margin: f64,
        travel: f64,
    ) -> CollisionObject {
        let mut mesh = mesh.clone();
        // Adjacency and closedness need shared vertices; exported meshes
        // often split them at texture seams.
        mesh.weld_vertices(1e-9);
        mesh.remove_degenerate(0.0);
        let faces: Vec<PackedFace> = (0..mesh.triangles.len())
            .map(|t| {
                let [a, b, c] = mesh.triangle(t);
                PackedFace::new(a, b, c)
            })
            .collect();
        let bounds = mesh.bounds();
        let grid_bounds = bounds.inflated(margin + 1e-9);
        let dims = match grid {
            GridSpec::Auto => grid::auto_dims(&grid_bounds, &faces, travel),
            GridSpec::Fixed(d) => {
                let d = d.map(|n| n.max(1));
                let mut d = d;
                while d[0] * d[1] * d[2] > grid::MAX_CELLS {
                    d = d.map(|n| n.div_ceil(2));
                }
                d
            }
        };
        let grid = UniformGrid::build(grid_bounds, dims, &faces, margin);
        let (adjacent_starts, adjacent) = face_adjacency(&mesh);
        let closed = mesh.is_closed();
        let mut object = CollisionObject {
            name: name.to_string(),
            bounds,
            faces,
            grid,
            adjacent_starts,
            adjacent,
            clearance: Vec::new(),
            closed,
            vertex_count: mesh.positions.len(),
        };
        object.clearance = object.compute_clearance();
        object
    }

    pub fn clearance_of(&self, f: u32) -> f64 {
        self.clearance[f as usize]
    }

    pub fn adjacent_faces(&self, f: u32) -> &[u32] {
        &self.adjacent[self.adjacent_starts[f as usize] as usize
            ..self.adjacent_starts[f as usize + 1] as usize]
    }

    fn compute_clearance(&self) -> Vec<f64> {
        let size = self.grid.bounds.size();
        let d = self.grid.dims;
        let reach = (size.x / d[0] as f64)
            .min(size.y / d[1] as f64)
            .min(size.z / d[2] as f64);
        (0..self.faces.len() as u32)
            .into_par_iter()
            .map(|f| {
                let bf = self.faces[f as usize].aabb();
                let adjacent = self.adjacent_faces(f);
                let mut clearance = reach;
                self.grid.for_each_face_near(&bf.inflated(reach), |g| {
                    if g == f || adjacent.contains(&g) {
                        return;
                    }
                    let bg = self.faces[g as usize].aabb();
                    let gap = (bg.min - bf.max).max(bf.min - bg.max).max(DVec3::ZERO);
                    if gap.length() < clearance {
                        let d =
                            distance_face_face(&self.faces[f as usize], &self.faces[g as usize]);
                        clearance = clearance.min(d);
                    }
                });
                clearance
            })
            .collect()
    }

    /// Tests the trajectory `p0 → p1` against the faces near it and returns
    /// the earliest hit, with a lower bound of the distance from `p1` to
    /// every face of the object when there is none (0 when unknown). `hint`
    /// is the particle's contact of the last step.
    pub fn detect(
        &self,
        object: u32,
        p0: DVec3,
        p1: DVec3,
        thickness: f64,
        hint: Option<Contact>,
    ) -> (Option<ObjectHit>, f64) {
        let seg = Aabb::from_points([p0, p1]).inflated(thickness);
        if !seg.overlaps(&self.bounds.inflated(thickness)) {
            // The paper's bounding-box cull.
            let gap = (self.bounds.min - p1)
                .max(p1 - self.bounds.max)
                .max(DVec3::ZERO);
            return (None, gap.length());
        }
        let mut best: Option<ObjectHit> = None;
        let mut clearance = f64::INFINITY;
        let mut test = |f: u32| {
            let face = &self.faces[f as usize];
            // The plane is never farther than the triangle.
            clearance = clearance.min(face.plane_distance(p1).abs());
            let side_hint = match hint {
                Some(c) if c.object == object && c.face == f => c.side,
                _ => 0.0,
            };
            if let Some(hit) = ccd_segment_face(face, p0, p1, thickness, side_hint) {
                let candidate = ObjectHit {
                    contact: Contact {
                        object,
                        face: f,
                        side: hit.side,
                    },
                    hit,
                };
                let better = best.as_ref().is_none_or(|b| candidate.precedes(b, p1));
                if better {
                    best = Some(candidate);
                }
            }
        };
        // Sliding (method.md): after a move along face q, only the faces
        // adjacent to q can be reached, provided the move is shorter than q's
        // clearance; otherwise search the grid as usual.
        if let Some(c) = hint.filter(|c| c.object == object) {
            let travel = (p1 - p0).length() + thickness;
            if travel < self.clearance[c.face as usize] {
                for &f in self.adjacent_faces(c.face) {
                    test(f);
                }
                return (best, 0.0);
            }
        }
        self.grid.for_each_face_near(&seg, &mut test);
        // Faces listed in none of the visited cells lie outside them.
        let outside = self.grid.distance_to_region_boundary(&seg, p1);
        (best, clearance.min(outside))
    }

    /// Is `p` inside this closed object? Parity of the crossings of a ray
    /// along an axis: the direction (±x, ±y, ±z) that crosses the fewest
    /// grid cells to the grid's edge first, the next when it grazes an edge
    /// (for a closed surface the parity is the same along every ray; the
    /// +x ray alone crossed 27 cells of the GarmentCode body's 27 × 35 × 7
    /// grid where a ±z ray crosses at most 7). Open objects have no inside:
    /// always false.
    pub fn contains(&self, p: DVec3) -> bool {
        if !self.closed || !self.bounds.contains(p) {
            return false;
        }
        let g = &self.grid.bounds;
        let size = g.size().max(DVec3::splat(1e-300));
        let mut dirs = [(0.0, DVec3::X); 6];
        let mut k = 0;
        for axis in 0..3 {
            let cells = self.grid.dims[axis] as f64 / size[axis];
            let mut d = DVec3::ZERO;
            d[axis] = 1.0;
            dirs[k] = ((g.max[axis] - p[axis]) * cells, d);
            dirs[k + 1] = ((p[axis] - g.min[axis]) * cells, -d);
            k += 2;
        }
        dirs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut hits: Vec<(u32, f64)> = Vec::new();
        'axis: for (_, dir) in dirs {
            let far = p + dir * (size.dot(dir.abs()) + 1.0);
            let ray_box = Aabb::from_points([p, far]);
            hits.clear();
            let mut grazing = false;
            self.grid.for_each_face_near(&ray_box, |f| {
                if let Some((t, near_edge)) = raycast_face(&self.faces[f as usize], p, dir) {
                    grazing |= near_edge;
                    hits.push((f, t));
                }
            });
            if grazing {
                continue 'axis;
            }
            hits.sort_unstable_by_key(|h| h.0);
            hits.dedup_by_key(|h| h.0);
            return hits.len() % 2 == 1;
        }
        false
    }

    /// How far a ray from `p` along the unit `dir` runs to the first face
    /// it meets within `reach` [m] (from inside a closed object: where it
    /// leaves it).
    pub fn ray_distance(&self, p: DVec3, dir: DVec3, reach: f64) -> Option<f64> {
        let mut best: Option<f64> = None;
        self.grid.walk_ray(p, dir, reach, |faces, exit| {
            for &f in faces {
                if let Some((t, _)) = raycast_face(&self.faces[f as usize], p, dir) {
                    if t <= reach && best.is_none_or(|b| t < b) {
                        best = Some(t);
                    }
                }
            }
            // A face listed here may be hit beyond this cell; a nearer one
            // would be listed in a cell before.
            best.is_some_and(|b| b <= exit)
        });
        best
    }

    /// The nearest point of the object's faces within `radius` [m] of `p`.
    pub fn closest_within(&self, p: DVec3, radius: f64) -> Option<DVec3> {
        self.nearest_face_within(p, radius).map(|(_, q)| q)
    }

    /// The face nearest to `p` within `radius` [m], and its point nearest
    /// to `p` (the first found among equally near ones).
    pub fn nearest_face_within(&self, p: DVec3, radius: f64) -> Option<(u32, DVec3)> {
        let mut best: Option<(f64, u32, DVec3)> = None;
        self.grid
            .for_each_face_near(&Aabb::from_points([p]).inflated(radius), |f| {
                let q = self.faces[f as usize].closest_point(p);
                let d = (q - p).length();
                if d <= radius && best.is_none_or(|b| d < b.0) {
                    best = Some((d, f, q));
                }
            });
        best.map(|b| (b.1, b.2))
    }

    /// The nearest point of the object's faces to `p`, searched within each
    /// of the growing `radii` [m] in turn (the first that holds a face).
    pub fn closest_in_rings(&self, p: DVec3, radii: &[f64]) -> Option<DVec3> {
        radii.iter().find_map(|&r| self.closest_within(p, r))
    }

    /// Distance from `p` to the nearest face within `radius` [m], if any.
    pub fn distance_within(&self, p: DVec3, radius: f64) -> Option<f64> {
        let mut best: Option<f64> = None;
        self.grid
            .for_each_face_near(&Aabb::from_points([p]).inflated(radius), |f| {
                let d = (self.faces[f as usize].closest_point(p) - p).length();
                if d <= radius && best.is_none_or(|b| d < b) {
                    best = Some(d);
                }
            });
        best
    }
}

/// For each face, the faces sharing at least one vertex with it (itself
/// included), sorted.
fn face_adjacency(mesh: &TriMesh) -> (Vec<u32>, Vec<u32>) {
    let nv = mesh.positions.len();
    let mut vstart = vec![0u32; nv + 1];
    for t in &mesh.triangles {
        for &v in t {
            vstart[v as usize + 1] += 1;
        }
    }
    for i in 1..=nv {
        vstart[i] += vstart[i - 1];
    }
    let mut fill = vstart.clone();
    let mut vfaces = vec![0u32; vstart[nv] as usize];
    for (f, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            vfaces[fill[v as usize] as usize] = f as u32;
            fill[v as usize] += 1;
        }
    }
    let mut starts = Vec::with_capacity(mesh.triangles.len() + 1);
    let mut list = Vec::new();
    starts.push(0u32);
    let mut scratch = Vec::new();
    for t in &mesh.triangles {
        scratch.clear();
        for &v in t {
            scratch.extend_from_slice(
                &vfaces[vstart[v as usize] as usize..vstart[v as usize + 1] as usize],
            );
        }
        scratch.sort_unstable();
        scratch.dedup();
        list.extend_from_slice(&scratch);
        starts.push(list.len() as u32);
    }
    (starts, list)
}
