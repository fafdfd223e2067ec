//! The immutable model: what the user described (pieces, fabric, objects),
//! built once by [`ModelBuilder`] into the arrays the solver reads.

use crate::collision::grid::GridSpec;
use crate::collision::CollisionObject;
use crate::fabric::Fabric;
use crate::mesh::TriMesh;
use crate::piece::{mesh_contour, ContourError, Piece, Pins};
use glam::{DVec2, DVec3};
use std::ops::Range;

/// Standard gravity [m/s²], along −Y (Y is up).
pub const GRAVITY: DVec3 = DVec3::new(0.0, -9.80665, 0.0);

/// A triangle's stretch and shear element (Baraff & Witkin 1998, §4.2):
/// the deformation gradient's warp and weft columns `w_u`, `w_v` are computed
/// from the rest shape, and the energy per rest area is
/// `½ k_warp (|w_u| − 1)² + ½ k_weft (|w_v| − 1)² + ½ k_shear (w_u · w_v)²`.
/// These are the paper's stretch/compression and shear springs, written per
/// triangle so the stiffness is per unit of fabric at any spacing.
#[derive(Clone, Copy, Debug)]
pub struct Membrane {
    pub vertices: [u32; 3],
    /// Inverse of the rest edge matrix `[r1 − r0, r2 − r0]` in warp/weft
    /// coordinates [1/m], row-major.
    pub rest_inverse: [f64; 4],
    /// Rest area [m²].
    pub area: f64,
}

/// A bending element on an interior edge: the quadratic bending energy of
/// Bergou et al. 2006 ("A quadratic bending model for inextensible
/// surfaces"), `E = ½ |Σ_i w_i x_i|²`, where the weights are the cotangent
/// stencil `K = (cot α1A + cot α1B, cot α0A + cot α0B, −cot α0A − cot α1A,
/// −cot α0B − cot α1B)` scaled by `√(B · 3 / (A_A + A_B))`. `Σ w_i x_i`
/// vanishes for any flat state, and E approaches `½ B ∫ κ² dA`.
#[derive(Clone, Copy, Debug)]
pub struct Bend {
    /// Edge vertices 0, 1, then the opposite vertices of its two triangles.
    pub vertices: [u32; 4],
    /// Weights [√(N·m)/m].
    pub weights: [f64; 4],
}

/// Where a piece's particles and triangles sit in the model arrays.
#[derive(Clone, Debug, PartialEq)]
pub struct PieceRange {
    pub name: String,
    pub particles: Range<usize>,
    pub triangles: Range<usize>,
}

/// The built model. Fields are read by the solver, never written.
#[derive(Clone, Debug)]
pub struct Model {
    pub fabric: Fabric,
    /// Gravity [m/s²].
    pub gravity: DVec3,
    /// Initial particle positions [m], shape (particle_count,).
    pub initial_positions: Vec<DVec3>,
    /// Rest positions in the piece planes [m].
    pub rest: Vec<DVec2>,
    /// Particle masses [kg] (lumped: a third of each adjacent triangle).
    pub mass: Vec<f64>,
    /// 1 / mass [1/kg]; 0 for pinned particles.
    pub inverse_mass: Vec<f64>,
    /// Fabric area each particle stands for [m²].
    pub particle_area: Vec<f64>,
    /// Cloth triangles (all pieces), shape (triangle_count,).
    pub triangles: Vec<[u32; 3]>,
    pub pieces: Vec<PieceRange>,
    pub membranes: Vec<Membrane>,
    pub bends: Vec<Bend>,
    /// Rest lengths of the triangle edges [m] with their vertices, for the
    /// strain report.
    pub edges: Vec<([u32; 2], f64)>,
    /// Per particle, the element force slots it sums (compressed rows):
    /// slots `< 3 × membranes` are membrane corners (slot / 3 = triangle).
    pub(crate) gather_starts: Vec<u32>,
    pub(crate) gather_slots: Vec<u32>,
    pub objects: Vec<CollisionObject>,
}

impl Model {
    pub fn particle_count(&self) -> usize {
        self.mass.len()
    }

    /// Total fabric mass [kg].
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    pub fn object_face_count(&self) -> usize {
        self.objects.iter().map(|o| o.faces.len()).sum()
    }

    /// The largest stable leapfrog step [s] estimated from the stiffest
    /// particle: `h < 2 √(m / k)` with k the particle's summed stretch
    /// stiffness (method.md's explicit scheme; the implicit solver lifts it).
    pub fn stable_step_estimate(&self) -> f64 {
        let k = self.fabric.stretch_warp.max(self.fabric.stretch_weft) * 4.0;
        let m = self
            .mass
            .iter()
            .zip(&self.inverse_mass)
            .filter(|(_, &w)| w > 0.0)
            .map(|(&m, _)| m)
            .fold(f64::INFINITY, f64::min);
        2.0 * (m / k).sqrt()
    }
}

/// Why a model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("piece '{piece}': {source}")]
    Contour {
        piece: String,
        #[source]
        source: ContourError,
    },
    #[error("fabric: {0}")]
    Fabric(String),
    #[error("piece '{0}' has no triangles after meshing; is the spacing larger than the piece?")]
    EmptyPiece(String),
    #[error("object '{0}' has no faces")]
    EmptyObject(String),
    #[error("the scene has no fabric pieces")]
    NoPieces,
}

/// Collects pieces, objects and the fabric, then builds the [`Model`].
#[derive(Clone, Debug, Default)]
pub struct ModelBuilder {
    pub fabric: Fabric,
    pub pieces: Vec<Piece>,
    pub objects: Vec<(String, TriMesh)>,
    pub grid: GridSpec,
    /// Expected largest per-step travel [m], for the automatic grid.
    pub travel_hint: f64,
    pub gravity: Option<DVec3>,
}

impl ModelBuilder {
    pub fn new(fabric: Fabric) -> ModelBuilder {
        ModelBuilder {
            fabric,
            ..Default::default()
        }
    }

    pub fn piece(mut self, piece: Piece) -> Self {
        self.pieces.push(piece);
        self
    }

    pub fn object(mut self, name: impl Into<String>, mesh: TriMesh) -> Self {
        self.objects.push((name.into(), mesh));
        self
    }

    pub fn grid(mut self, grid: GridSpec) -> Self {
        self.grid = grid;
        self
    }

    pub fn build(&self) -> Result<Model, ModelError> {
        self.fabric.validate().map_err(ModelError::Fabric)?;
        if self.pieces.is_empty() {
            return Err(ModelError::NoPieces);
        }
        let f = &self.fabric;
        let mut model = Model {
            fabric: f.clone(),
            gravity: self.gravity.unwrap_or(GRAVITY),
            initial_positions: Vec::new(),
            rest: Vec::new(),
            mass: Vec::new(),
            inverse_mass: Vec::new(),
            particle_area: Vec::new(),
            triangles: Vec::new(),
            pieces: Vec::new(),
            membranes: Vec::new(),
            bends: Vec::new(),
            edges: Vec::new(),
            gather_starts: Vec::new(),
            gather_slots: Vec::new(),
            objects: Vec::new(),
        };
        for piece in &self.pieces {
            let mesh = mesh_contour(&piece.contour, piece.spacing).map_err(|source| {
                ModelError::Contour {
                    piece: piece.name.clone(),
                    source,
                }
            })?;
            if mesh.triangles.is_empty() {
                return Err(ModelError::EmptyPiece(piece.name.clone()));
            }
            let base = model.rest.len() as u32;
            let first_tri = model.triangles.len();
            let (sin, cos) = piece.grain_angle.sin_cos();
            // Warp/weft coordinates: the piece plane rotated so the warp is u.
            let material = |p: DVec2| DVec2::new(cos * p.x + sin * p.y, -sin * p.x + cos * p.y);
            let mut area = vec![0.0; mesh.rest.len()];
            for t in &mesh.triangles {
                let [a, b, c] = t.map(|i| mesh.rest[i as usize]);
                let (ma, mb, mc) = (material(a), material(b), material(c));
                let (d1, d2) = (mb - ma, mc - ma);
                let det = d1.x * d2.y - d2.x * d1.y;
                let tri_area = 0.5 * det;
                for &i in t {
                    area[i as usize] += tri_area / 3.0;
                }
                model.membranes.push(Membrane {
                    vertices: t.map(|i| i + base),
                    // inverse of [[d1.x, d2.x], [d1.y, d2.y]]
                    rest_inverse: [d2.y / det, -d2.x / det, -d1.y / det, d1.x / det],
                    area: tri_area,
                });
                model.triangles.push(t.map(|i| i + base));
            }
            for (i, &p) in mesh.rest.iter().enumerate() {
                model.initial_positions.push(piece.placement.apply(p));
                model.rest.push(p);
                model.mass.push(f.density * area[i]);
                model.particle_area.push(area[i]);
                model.inverse_mass.push(1.0 / (f.density * area[i]));
            }
            if let Pins::Points(points) = &piece.pins {
                for p in points {
                    let nearest = (0..mesh.rest.len())
                        .min_by(|&a, &b| {
                            (mesh.rest[a] - *p)
                                .length_squared()
                                .total_cmp(&(mesh.rest[b] - *p).length_squared())
                        })
                        .expect("piece has particles");
                    model.inverse_mass[base as usize + nearest] = 0.0;
                }
            }
            add_bends_and_edges(&mut model, &mesh.triangles, &mesh.rest, base);
            model.pieces.push(PieceRange {
                name: piece.name.clone(),
                particles: base as usize..model.rest.len(),
                triangles: first_tri..model.triangles.len(),
            });
        }
        build_gather(&mut model);
        let travel = if self.travel_hint > 0.0 {
            self.travel_hint
        } else {
            0.0
        };
        for (name, mesh) in &self.objects {
            if mesh.triangles.is_empty() {
                return Err(ModelError::EmptyObject(name.clone()));
            }
            model.objects.push(CollisionObject::new(
                name,
                mesh,
                self.grid,
                f.thickness,
                travel,
            ));
        }
        Ok(model)
    }
}

fn cot(a: DVec2, b: DVec2) -> f64 {
    a.dot(b) / a.perp_dot(b).abs().max(1e-300)
}

/// Bending elements on the interior edges of one piece, and the edge list.
fn add_bends_and_edges(model: &mut Model, triangles: &[[u32; 3]], rest: &[DVec2], base: u32) {
    let bending = model.fabric.bending;
    // (edge min, edge max) -> (triangle, opposite vertex)
    let mut half: Vec<((u32, u32), u32, u32)> = Vec::with_capacity(triangles.len() * 3);
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
            half.push(((a.min(b), a.max(b)), t as u32, c));
        }
    }
    half.sort_unstable();
    let tri_area = |t: u32| {
        let [a, b, c] = triangles[t as usize].map(|i| rest[i as usize]);
        0.5 * (b - a).perp_dot(c - a).abs()
    };
    let mut i = 0;
    while i < half.len() {
        let ((v0, v1), ta, x2) = half[i];
        let (p0, p1) = (rest[v0 as usize], rest[v1 as usize]);
        model
            .edges
            .push(([v0 + base, v1 + base], (p1 - p0).length()));
        if i + 1 < half.len() && half[i + 1].0 == (v0, v1) {
            let (_, tb, x3) = half[i + 1];
            let (p2, p3) = (rest[x2 as usize], rest[x3 as usize]);
            // Angles at the edge's ends in triangle A (x0 x1 x2) and B (x0 x1 x3).
            let c0a = cot(p1 - p0, p2 - p0);
            let c1a = cot(p0 - p1, p2 - p1);
            let c0b = cot(p1 - p0, p3 - p0);
            let c1b = cot(p0 - p1, p3 - p1);
            let k = [c1a + c1b, c0a + c0b, -c0a - c1a, -c0b - c1b];
            let scale = (bending * 3.0 / (tri_area(ta) + tri_area(tb))).sqrt();
            if bending > 0.0 {
                model.bends.push(Bend {
                    vertices: [v0 + base, v1 + base, x2 + base, x3 + base],
                    weights: k.map(|w| w * scale),
                });
            }
            i += 2;
        } else {
            i += 1;
        }
    }
}

/// Per particle, the slots of the element force buffer to sum, in a fixed
/// order: the gather that keeps the force sum independent of threads.
fn build_gather(model: &mut Model) {
    let n = model.rest.len();
    let mut per: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (m, e) in model.membranes.iter().enumerate() {
        for (k, &v) in e.vertices.iter().enumerate() {
            per[v as usize].push((3 * m + k) as u32);
        }
    }
    let offset = 3 * model.membranes.len();
    for (b, e) in model.bends.iter().enumerate() {
        for (k, &v) in e.vertices.iter().enumerate() {
            per[v as usize].push((offset + 4 * b + k) as u32);
        }
    }
    model.gather_starts = Vec::with_capacity(n + 1);
    model.gather_starts.push(0);
    for slots in per {
        model.gather_slots.extend(slots);
        model.gather_starts.push(model.gather_slots.len() as u32);
    }
}
