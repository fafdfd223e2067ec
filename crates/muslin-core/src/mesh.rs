//! Triangle meshes of solid objects, and axis-aligned boxes.
//!
//! A [`TriMesh`] is what every object reader produces and what the collision
//! stage consumes: vertex positions [m] and triangles as vertex index triples.

use glam::{DQuat, DVec3};

/// Axis-aligned bounding box [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    /// An empty box: contains nothing, grows with [`Aabb::grow`].
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    pub fn from_points(points: impl IntoIterator<Item = DVec3>) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in points {
            b.grow(p);
        }
        b
    }

    pub fn grow(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    pub fn inflated(&self, margin: f64) -> Aabb {
        Aabb {
            min: self.min - DVec3::splat(margin),
            max: self.max + DVec3::splat(margin),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    pub fn size(&self) -> DVec3 {
        self.max - self.min
    }

    pub fn center(&self) -> DVec3 {
        0.5 * (self.min + self.max)
    }

    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    pub fn overlaps(&self, other: &Aabb) -> bool {
        self.min.cmple(other.max).all() && other.min.cmple(self.max).all()
    }
}

/// A triangulated surface: the solid objects cloth falls on.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions [m], shape (vertex_count,).
    pub positions: Vec<DVec3>,
    /// Triangles as indices into `positions`, counter-clockwise seen from outside
    /// when the source was consistently wound (not required).
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> TriMesh {
        TriMesh {
            positions,
            triangles,
        }
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.positions.iter().copied())
    }

    pub fn triangle(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Area of triangle `t` [m²].
    pub fn triangle_area(&self, t: usize) -> f64 {
        let [a, b, c] = self.triangle(t);
        0.5 * (b - a).cross(c - a).length()
    }

    /// Drops triangles that repeat a vertex index or whose area is below
    /// `min_area` [m²] (zero-area slivers give no usable normal). Returns how
    /// many were dropped.
    pub fn remove_degenerate(&mut self, min_area: f64) -> usize {
        let before = self.triangles.len();
        let positions = &self.positions;
        self.triangles.retain(|&[a, b, c]| {
            if a == b || b == c || a == c {
                return false;
            }
            let (pa, pb, pc) = (
                positions[a as usize],
                positions[b as usize],
                positions[c as usize],
            );
            let area = 0.5 * (pb - pa).cross(pc - pa).length();
            area.is_finite() && area > min_area
        });
        before - self.triangles.len()
    }

    /// Applies `p -> rotation * (scale * p) + translation` to every vertex.
    pub fn transform(&mut self, scale: f64, rotation: DQuat, translation: DVec3) {
        for p in &mut self.positions {
            *p = rotation * (*p * scale) + translation;
        }
    }

    /// Appends another mesh (indices shifted).
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
    }

    /// Number of edges used by exactly one triangle (0 for a closed mesh).
    /// Edges are matched by vertex index, so duplicate vertices count as holes.
    pub fn boundary_edge_count(&self) -> usize {
        let mut edges: Vec<(u32, u32)> = self
            .triangles
            .iter()
            .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        edges.sort_unstable();
        let mut boundary = 0;
        let mut i = 0;
        while i < edges.len() {
            let mut j = i + 1;
            while j < edges.len() && edges[j] == edges[i] {
                j += 1;
            }
            if j - i == 1 {
                boundary += 1;
            }
            i = j;
        }
        boundary
    }

    /// True when every edge is shared by exactly two triangles.
    pub fn is_closed(&self) -> bool {
        !self.triangles.is_empty() && self.boundary_edge_count() == 0
    }

    /// Merges vertices closer than `tolerance` [m] (exported meshes often split
    /// vertices at UV seams), returning how many were merged. Triangles that
    /// become degenerate are left for [`TriMesh::remove_degenerate`].
    pub fn weld_vertices(&mut self, tolerance: f64) -> usize {
        let n = self.positions.len();
        if n == 0 {
            return 0;
        }
        let cell = tolerance.max(1e-12);
        let key = |p: DVec3| {
            (
                (p.x / cell).floor() as i64,
                (p.y / cell).floor() as i64,
                (p.z / cell).floor() as i64,
            )
        };
        let mut map = vec![u32::MAX; n];
        let mut new_positions: Vec<DVec3> = Vec::with_capacity(n);
        let mut cells: std::collections::HashMap<(i64, i64, i64), Vec<u32>> =
            std::collections::HashMap::new();
        // Process vertices in index order so the result does not depend on hashing.
        for (i, &p) in self.positions.iter().enumerate() {
            let (kx, ky, kz) = key(p);
            let mut found = None;
            'search: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = cells.get(&(kx + dx, ky + dy, kz + dz)) {
                            for &j in list {
                                if new_positions[j as usize] == p
                                    || (new_positions[j as usize] - p).length() <= tolerance
                                {
                                    found = Some(j);
                                    break 'search;
                                }
                            }
                        }
                    }
                }
            }
            let id = match found {
                Some(j) => j,
                None => {
                    let j = new_positions.len() as u32;
                    new_positions.push(p);
                    cells.entry((kx, ky, kz)).or_default().push(j);
                    j
                }
            };
            map[i] = id;
        }
        let merged = n - new_positions.len();
        self.positions = new_positions;
        for t in &mut self.triangles {
            for v in t.iter_mut() {
                *v = map[*v as usize];
            }
        }
        merged
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> TriMesh {
        TriMesh::new(
            vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y],
            vec![[0, 1, 2], [2, 3, 0]],
        )
    }

    #[test]
    fn degenerate_triangles_are_dropped_and_counted() {
        let mut m = quad();
        m.triangles.push([0, 0, 1]);
        m.positions.push(DVec3::new(2.0, 0.0, 0.0));
        m.triangles.push([0, 1, 4]); // collinear: zero area
        assert_eq!(m.remove_degenerate(1e-18), 2);
        assert_eq!(m.triangles.len(), 2);
    }

    #[test]
    fn open_quad_has_four_boundary_edges() {
        assert_eq!(quad().boundary_edge_count(), 4);
        assert!(!quad().is_closed());
    }

    #[test]
    fn weld_merges_split_vertices() {
        let mut m = quad();
        m.positions.push(DVec3::new(1.0, 1.0, 1e-9));
        m.triangles[1] = [4, 3, 0];
        assert_eq!(m.weld_vertices(1e-6), 1);
        assert_eq!(m.triangles[1], [2, 3, 0]);
    }
}
