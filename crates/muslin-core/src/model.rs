//! The immutable model: what the user described (pieces, fabric, objects),
//! built once by [`ModelBuilder`] into the arrays the solver reads.

use crate::cloth::{ClothCollision, SelfCollision, UntangleReport};
use crate::collision::grid::GridSpec;
use crate::collision::CollisionObject;
use crate::fabric::Fabric;
use crate::mesh::TriMesh;
use crate::piece::{mesh_contour, sample_ring, ContourError, Piece, Pins};
use crate::seam::{OutlinePoint, SeamSpec, Seams, Sewing};
use glam::{DVec2, DVec3};
use std::f64::consts::SQRT_2;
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

impl Membrane {
    /// Warp and weft columns `(w_u, w_v)` of `[e1 e2] B` for the edge
    /// vectors `e1 = x1 − x0`, `e2 = x2 − x0` (positions: the deformation
    /// gradient; velocities: its rate).
    #[inline]
    pub fn columns(&self, e1: DVec3, e2: DVec3) -> (DVec3, DVec3) {
        let [b00, b01, b10, b11] = self.rest_inverse;
        (e1 * b00 + e2 * b10, e1 * b01 + e2 * b11)
    }
}

/// The bending elements: three per particle, the rest-frame second
/// derivatives of the embedding, `E_v = ½ B A_v (|x_uu|² + 2|x_uv|² +
/// |x_vv|²)`, each a linear stencil over the particle's neighbourhood (a
/// least-squares quadratic fit in the rest plane, see
/// [`second_derivative_stencils`]). For a bend that keeps lengths, `x_ab`
/// is the second fundamental form times the normal, so this is the plate
/// energy `½ B ∫ (κ1² + κ2²) dA` with no coupling between the two
/// directions (a bending Poisson ratio of 0): `½ B κ²` for a cylindrical
/// bend along the warp, the weft or the bias alike, and a saddle or a twist
/// costs as much as its two bends (tests/elements.rs). Particles on a free
/// edge carry their own stencils (one-sided fits), so a strip is as stiff
/// at its edges as in its middle. The energy is quadratic with a constant
/// Hessian: a flat rest state costs nothing, and the implicit solver gets an
/// exact Jacobian. Stored as stencils of (particle, weight) with the weights
/// already scaled by `√(B A_v)`.
///
/// With [`Sewing::seam_bending`], a joined seam carries stencils of its own
/// across the seam line (`add_seam_bending`), stored after the pieces' and
/// acting only once the seam is joined ([`Bending::acts`]).
///
/// This replaced the squared cotangent Laplacian `½ B |L x|² / A_v`
/// (squared mean curvature, interior particles only): it charges nothing
/// for a saddle, so a cantilever strip curled across its free edges and
/// read 9–14 % short of its bending length (docs/fabrics.md).
#[derive(Clone, Debug, Default)]
pub struct Bending {
    /// `starts[k]..starts[k + 1]` indexes `vertices` and `weights` for stencil k.
    pub starts: Vec<u32>,
    pub vertices: Vec<u32>,
    /// [√(N·m)/m]
    pub weights: Vec<f64>,
    /// The stencil of each entry (for the force gather).
    pub stencil_of: Vec<u32>,
    /// Stencils `seam_first..` span a seam ([`add_seam_bending`]): stencil
    /// k belongs to seam `seam_of[k - seam_first]` and acts only once that
    /// seam is joined.
    pub seam_first: usize,
    pub seam_of: Vec<u32>,
}

impl Bending {
    pub fn len(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `Σ w_j x_j` of stencil `k` [√(N·m)].
    #[inline]
    pub fn curvature_vector(&self, k: usize, positions: &[DVec3]) -> DVec3 {
        let (a, b) = (self.starts[k] as usize, self.starts[k + 1] as usize);
        self.vertices[a..b]
            .iter()
            .zip(&self.weights[a..b])
            .fold(DVec3::ZERO, |acc, (&v, &w)| acc + positions[v as usize] * w)
    }

    /// Adds the three stencils of a particle's plate energy
    /// `½ B A (|x_uu|² + 2|x_uv|² + |x_vv|²)`: the second-derivative
    /// coefficients of the points `ids` ([`second_derivative_stencils`]),
    /// scaled by `scale` = √(B A).
    fn push_plate(&mut self, ids: &[u32], [uu, uv, vv]: [Vec<f64>; 3], scale: f64) {
        if self.starts.is_empty() {
            self.starts.push(0);
        }
        for (coefficients, factor) in [(uu, scale), (vv, scale), (uv, scale * SQRT_2)] {
            let k = self.len() as u32;
            for (&j, &c) in ids.iter().zip(&coefficients) {
                if c != 0.0 {
                    self.vertices.push(j);
                    self.weights.push(c * factor);
                    self.stencil_of.push(k);
                }
            }
            self.starts.push(self.vertices.len() as u32);
        }
    }

    /// Stencil `k`'s place among the seam stencils (`k − seam_first`), if
    /// it is one.
    #[inline]
    pub fn seam_stencil(&self, k: usize) -> Option<usize> {
        let j = k.wrapping_sub(self.seam_first);
        (j < self.seam_of.len()).then_some(j)
    }

    /// Does stencil `k` act, given the seams' joining times (a seam's
    /// stencils act once it is joined)?
    #[inline]
    pub fn acts(&self, k: usize, joined: &[Option<f64>]) -> bool {
        self.seam_stencil(k).is_none_or(|j| {
            joined
                .get(self.seam_of[j] as usize)
                .is_some_and(Option::is_some)
        })
    }

    /// [`Bending::curvature_vector`] of a stencil that acts, zero otherwise.
    #[inline]
    pub fn acting_curvature(&self, k: usize, positions: &[DVec3], joined: &[Option<f64>]) -> DVec3 {
        if self.acts(k, joined) {
            self.curvature_vector(k, positions)
        } else {
            DVec3::ZERO
        }
    }

    /// Bending energy of a configuration [J], with the seams' joining
    /// times (an empty slice: no seam joined).
    pub fn energy(&self, positions: &[DVec3], joined: &[Option<f64>]) -> f64 {
        (0..self.len())
            .filter(|&k| self.acts(k, joined))
            .map(|k| 0.5 * self.curvature_vector(k, positions).length_squared())
            .sum()
    }
}

/// Compressed per-particle lists for the force gather: particle i sums the
/// membrane corner forces `corners[corner_starts[i]..corner_starts[i + 1]]`
/// (slot 3t + c: triangle t, corner c) and `−w d_k` for its bending pairs
/// `(k, w)` in `bends[bend_starts[i]..bend_starts[i + 1]]`.
#[derive(Clone, Debug, Default)]
pub(crate) struct Gather {
    pub corner_starts: Vec<u32>,
    pub corners: Vec<u32>,
    pub bend_starts: Vec<u32>,
    pub bends: Vec<(u32, f64)>,
    /// Per particle, its seam pairs and the sign of the pair force it gets
    /// (+1 first particle, −1 second).
    pub seam_starts: Vec<u32>,
    pub seams: Vec<(u32, f64)>,
}

/// Where a piece's particles and triangles sit in the model arrays.
#[derive(Clone, Debug, PartialEq)]
pub struct PieceRange {
    pub name: String,
    pub particles: Range<usize>,
    pub triangles: Range<usize>,
    /// Layer order ([`Piece::layer`]).
    pub layer: i32,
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
    pub bending: Bending,
    pub seams: Seams,
    /// Rest lengths of the triangle edges [m] with their vertices, for the
    /// strain report.
    pub edges: Vec<([u32; 2], f64)>,
    /// Per particle, the element forces it sums (see [`Gather`]).
    pub(crate) gather: Gather,
    pub objects: Vec<CollisionObject>,
    /// Cloth against cloth, when switched on ([`crate::cloth`]).
    pub self_collision: Option<ClothCollision>,
    /// What the untangling of the initial placement did.
    pub untangle: UntangleReport,
    /// Particles placed inside a closed object and moved out of it at build.
    pub pushed_out: usize,
    /// Per particle, the stiffness [N/m] of the spring that holds it at its
    /// initial height while seams are open ([`Sewing::hold`],
    /// [`Model::hold_axis`]); 0 for one not held, empty when none is.
    pub hold: Vec<f64>,
}

impl Model {
    /// The direction a held particle is held along: up, against gravity (Y
    /// without gravity). Only its height is held; across, a held waist is
    /// free to wrap round the body as its side seams close (held in all
    /// three directions, GarmentCode's dress_pencil kept its skirt's waist
    /// corners 38 cm apart until the sewing stage ended, and the bodice
    /// sewn to them sank 23 cm off the shoulders: docs/benchmarks.md,
    /// "Routing seams over the shoulder; a waist held by its height").
    pub fn hold_axis(&self) -> DVec3 {
        (-self.gravity).try_normalize().unwrap_or(DVec3::Y)
    }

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

    /// Elastic energy of the stretch and shear elements [J] (their
    /// dashpots aside).
    pub fn membrane_energy(&self, positions: &[DVec3]) -> f64 {
        let f = &self.fabric;
        self.membranes
            .iter()
            .map(|m| {
                let [i0, i1, i2] = m.vertices.map(|i| positions[i as usize]);
                let (wu, wv) = m.columns(i1 - i0, i2 - i0);
                let (cu, cv, cs) = (wu.length() - 1.0, wv.length() - 1.0, wu.dot(wv));
                0.5 * m.area
                    * (f.stretch_warp * cu * cu + f.stretch_weft * cv * cv + f.shear * cs * cs)
            })
            .sum()
    }

    /// Potential energy [J]: elastic (stretch, shear, bending) plus
    /// gravitational, relative to y = 0.
    pub fn potential_energy(&self, positions: &[DVec3], joined: &[Option<f64>]) -> f64 {
        let gravity: f64 = positions
            .iter()
            .zip(&self.mass)
            .map(|(p, m)| -m * self.gravity.dot(*p))
            .sum();
        gravity + self.membrane_energy(positions) + self.bending.energy(positions, joined)
    }

    /// Is `p` inside one of the closed objects?
    pub fn inside_an_object(&self, p: DVec3) -> bool {
        self.objects.iter().any(|o| o.contains(p))
    }

    /// The largest stable leapfrog step [s], estimated for the lightest
    /// particle: symplectic Euler on `m x'' = −k x − c x'` is stable while
    /// `(h ω)² + 2 h γ < 4` with `ω² = k/m`, `γ = c/m`, so
    /// `h < (√(γ² + 4ω²) − γ) / ω²`. k and c are the particle's summed
    /// stretch stiffness and dashpots, taken as 4 × the per-unit values
    /// (a particle has about four stretch neighbours). Conservative: the
    /// peers' scene runs at 1.7 × this.
    pub fn stable_step_estimate(&self) -> f64 {
        let f = &self.fabric;
        // A seam pair's spring adds to the particles it joins.
        let seam = self.seams.stiffness.iter().copied().fold(0.0, f64::max);
        let k = 4.0 * f.stretch_warp.max(f.stretch_weft).max(f.shear) + seam;
        let c = 4.0 * f.stretch_damping;
        let m = self
            .mass
            .iter()
            .zip(&self.inverse_mass)
            .filter(|(_, &w)| w > 0.0)
            .map(|(&m, _)| m)
            .fold(f64::INFINITY, f64::min);
        let (omega2, gamma) = (k / m, c / m + f.damping);
        ((gamma * gamma + 4.0 * omega2).sqrt() - gamma) / omega2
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
    #[error("seam '{0}': {1}")]
    Seam(String, String),
    #[error("{0}")]
    Sewing(String),
    #[error("{0}")]
    SelfCollision(String),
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
    pub seams: Vec<SeamSpec>,
    pub sewing: Sewing,
    /// Outline points held at the height they were placed at while sewing
    /// ([`Sewing::hold`]).
    pub held: Vec<OutlinePoint>,
    /// Cloth against cloth: off when None.
    pub self_collision: Option<SelfCollision>,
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
            bending: Bending::default(),
            seams: Seams::default(),
            edges: Vec::new(),
            gather: Gather::default(),
            objects: Vec::new(),
            self_collision: None,
            untangle: UntangleReport::default(),
            pushed_out: 0,
            hold: Vec::new(),
        };
        self.sewing.validate().map_err(ModelError::Sewing)?;
        let mut outline_counts = Vec::with_capacity(self.pieces.len());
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
            // (After meshing, which checked the particle cap.)
            outline_counts.push(sample_ring(&piece.contour.outer, piece.spacing).len());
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
                model.initial_positions.push(piece.initial_position(p));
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
            add_bending_and_edges(&mut model, &mesh.triangles, &mesh.rest, base);
            model.pieces.push(PieceRange {
                name: piece.name.clone(),
                particles: base as usize..model.rest.len(),
                triangles: first_tri..model.triangles.len(),
                layer: piece.layer,
            });
        }
        // Seam bands come with the bending across seams that unfolds them.
        let sewing = Sewing {
            seam_bending: self.sewing.seam_bending
                || self.self_collision.is_some_and(|c| c.seam_bands),
            ..self.sewing
        };
        add_seams(&mut model, &self.seams, &outline_counts, &sewing)?;
        add_seam_bending(&mut model);
        if self.sewing.hold && !self.held.is_empty() {
            model.hold = vec![0.0; model.rest.len()];
            let k = seam_stiffness(f, &self.sewing);
            for p in &self.held {
                let i = outline_particle(&model, &outline_counts, *p)
                    .map_err(|e| ModelError::Sewing(format!("held point: {e}")))?;
                model.hold[i] = k;
            }
        }
        build_gather(&mut model);
        if self.sewing.gather {
            ease_long_edges(&mut model);
        }
        if let Some(settings) = self.self_collision {
            settings.validate().map_err(ModelError::SelfCollision)?;
            model.self_collision = Some(ClothCollision::new(&model, settings));
        }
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
        model.pushed_out = push_out_of_objects(&mut model);
        if let Some(cloth) = &model.self_collision {
            let mut x = std::mem::take(&mut model.initial_positions);
            let separated = crate::cloth::separate(&model, cloth, &mut x);
            model.initial_positions = x;
            let (positions, report) = crate::cloth::untangle(&model, cloth);
            model.initial_positions = positions;
            model.untangle = UntangleReport {
                separated_pieces: separated,
                ..report
            };
        }
        let x = &model.initial_positions;
        model.seams.start_gap = (model.seams.pairs.iter())
            .map(|&[a, b]| (x[a as usize] - x[b as usize]).length())
            .collect();
        Ok(model)
    }
}

/// Moves the particles that start inside a closed object out of it, each to
/// the fabric thickness beyond its closest point on the object, and returns
/// how many moved. A pattern's own placement can cut into the body
/// (GarmentCodeData's flat back panels into the buttocks: 23 particles of
/// rand_3W3DXKRE0V), and the collision stages keep a particle on the side
/// it came from, so one that starts inside stays inside.
fn push_out_of_objects(model: &mut Model) -> usize {
    let thickness = model.fabric.thickness;
    let mut moved = 0;
    for x in model.initial_positions.iter_mut() {
        for o in &model.objects {
            if !o.contains(*x) {
                continue;
            }
            let Some(q) = o.closest_in_rings(*x, &[0.05, 0.2, 1.0]) else {
                continue;
            };
            let out = (q - *x).normalize_or_zero();
            if out == DVec3::ZERO {
                continue;
            }
            // Beyond the surface; further where a fold of it is near.
            if let Some(k) = (1..=4).find(|&k| !o.contains(q + out * (thickness * k as f64))) {
                *x = q + out * (thickness * k as f64);
                moved += 1;
            }
        }
    }
    moved
}

/// A closed seam's pair stiffness [N/m]: the fabric's larger stretch
/// stiffness times [`Sewing::stiffness_factor`].
fn seam_stiffness(f: &Fabric, sewing: &Sewing) -> f64 {
    sewing.stiffness_factor * f.stretch_warp.max(f.stretch_weft)
}

/// The particle of outline point `p`, or why there is none.
fn outline_particle(
    model: &Model,
    outline_counts: &[usize],
    p: OutlinePoint,
) -> Result<usize, String> {
    let (Some(range), Some(&count)) = (model.pieces.get(p.piece), outline_counts.get(p.piece))
    else {
        return Err(format!("piece {} does not exist", p.piece));
    };
    if p.point >= count {
        return Err(format!(
            "point {} of piece '{}' is beyond its {count} outline points",
            p.point, range.name
        ));
    }
    Ok(range.particles.start + p.point)
}

/// Resolves the seams' outline points to particles and sets their springs.
fn add_seams(
    model: &mut Model,
    seams: &[SeamSpec],
    outline_counts: &[usize],
    sewing: &Sewing,
) -> Result<(), ModelError> {
    let k = seam_stiffness(&model.fabric, sewing);
    model.seams.sewing = *sewing;
    model.seams.starts.push(0);
    for (s, seam) in seams.iter().enumerate() {
        if seam.pairs.is_empty() {
            return Err(ModelError::Seam(
                seam.name.clone(),
                "no particle pairs".into(),
            ));
        }
        // Each pair's share of the seam's pulling line force [N].
        let pair_spacing =
            seam.lengths[0].max(seam.lengths[1]) / (seam.pairs.len().max(2) - 1) as f64;
        let max_force = sewing.pull_strain * k / sewing.stiffness_factor * pair_spacing;
        for pair in &seam.pairs {
            let mut ids = [0u32; 2];
            for (id, p) in ids.iter_mut().zip(pair) {
                *id = outline_particle(model, outline_counts, *p)
                    .map_err(|e| ModelError::Seam(seam.name.clone(), e))?
                    as u32;
            }
            if ids[0] == ids[1] {
                continue; // a dart's tip: the same particle on both edges
            }
            let m = model.mass[ids[0] as usize].min(model.mass[ids[1] as usize]);
            let out = &mut model.seams;
            out.pairs.push(ids);
            out.seam_of.push(s as u32);
            out.stiffness.push(k);
            out.max_force
                .push(max_force.min(m * sewing.max_acceleration));
        }
        let out = &mut model.seams;
        out.names.push(seam.name.clone());
        out.lengths.push(seam.lengths);
        out.starts.push(out.pairs.len() as u32);
    }
    Ok(())
}

/// Eases each seam's longer edge into the shorter, as a gathering stitch
/// does: the thread holds the long edge at the short edge's length, and the
/// fabric beyond it is free to fold. The triangles touching the longer
/// edge get their rest shape shortened along the edge by the ratio of the
/// two lengths, so that the seam can close without compressing the whole
/// panel's edge (a 2:1 sleeve cap meets a compression of 50 % otherwise,
/// which no bounded pull overcomes) and the gathered fullness shows as
/// folds in the rows beyond. Seams within 0.1 % of equal are left alone.
/// Needs the gather's corner lists ([`build_gather`]).
fn ease_long_edges(model: &mut Model) {
    let (seams, g) = (&model.seams, &model.gather);
    // (triangle, edge tangent at one of its vertices, shortening factor).
    let mut scalings: Vec<(u32, DVec2, f64)> = Vec::new();
    for s in 0..seams.len() {
        let [la, lb] = seams.lengths[s];
        let (long, ratio) = if la >= lb { (0, la / lb) } else { (1, lb / la) };
        if !(ratio.is_finite() && ratio > 1.001) {
            continue;
        }
        let range = seams.starts[s] as usize..seams.starts[s + 1] as usize;
        let mut edge: Vec<u32> = seams.pairs[range].iter().map(|p| p[long]).collect();
        edge.dedup();
        if edge.len() < 2 {
            continue;
        }
        for (k, &i) in edge.iter().enumerate() {
            let (prev, next) = (edge[k.saturating_sub(1)], edge[(k + 1).min(edge.len() - 1)]);
            let tangent =
                (model.rest[next as usize] - model.rest[prev as usize]).normalize_or_zero();
            if tangent == DVec2::ZERO {
                continue;
            }
            let i = i as usize;
            for &c in &g.corners[g.corner_starts[i] as usize..g.corner_starts[i + 1] as usize] {
                scalings.push((c / 3, tangent, 1.0 / ratio));
            }
        }
    }
    // Each triangle once per seam edge it touches, with the mean tangent of
    // its vertices on that edge.
    scalings.sort_by(|a, b| a.0.cmp(&b.0).then(a.2.total_cmp(&b.2)));
    for group in scalings.chunk_by(|a, b| a.0 == b.0 && a.2 == b.2) {
        let (t, _, factor) = group[0];
        let tangent = group
            .iter()
            .fold(DVec2::ZERO, |sum, &(_, d, _)| {
                sum + if sum.dot(d) < 0.0 { -d } else { d }
            })
            .normalize_or_zero();
        let m = &mut model.membranes[t as usize];
        let [i0, i1, i2] = m.vertices.map(|i| model.rest[i as usize]);
        // The rest edges in pattern and in warp/weft coordinates: the
        // tangent goes from the one to the other by E_m E_p⁻¹. (Written
        // out rather than with glam's DMat2, whose inverse multiplies by
        // the reciprocal determinant: the same to rounding, other bits.)
        let (p1, p2) = (i1 - i0, i2 - i0);
        let det_p = p1.x * p2.y - p2.x * p1.y;
        let [b00, b01, b10, b11] = m.rest_inverse;
        let det_b = b00 * b11 - b01 * b10;
        if tangent == DVec2::ZERO || det_p == 0.0 || det_b == 0.0 {
            continue;
        }
        // E_m = B⁻¹ (columns d1, d2).
        let e_m = [b11 / det_b, -b01 / det_b, -b10 / det_b, b00 / det_b];
        let ep_inv = [p2.y / det_p, -p2.x / det_p, -p1.y / det_p, p1.x / det_p];
        let r = [
            e_m[0] * ep_inv[0] + e_m[1] * ep_inv[2],
            e_m[0] * ep_inv[1] + e_m[1] * ep_inv[3],
            e_m[2] * ep_inv[0] + e_m[3] * ep_inv[2],
            e_m[2] * ep_inv[1] + e_m[3] * ep_inv[3],
        ];
        let tm = DVec2::new(
            r[0] * tangent.x + r[1] * tangent.y,
            r[2] * tangent.x + r[3] * tangent.y,
        )
        .normalize_or_zero();
        // B' = B S⁻¹, S = I + (f − 1) t tᵀ: S⁻¹ = I + (1/f − 1) t tᵀ.
        let g = 1.0 / factor - 1.0;
        let s_inv = [
            1.0 + g * tm.x * tm.x,
            g * tm.x * tm.y,
            g * tm.x * tm.y,
            1.0 + g * tm.y * tm.y,
        ];
        m.rest_inverse = [
            b00 * s_inv[0] + b01 * s_inv[2],
            b00 * s_inv[1] + b01 * s_inv[3],
            b10 * s_inv[0] + b11 * s_inv[2],
            b10 * s_inv[1] + b11 * s_inv[3],
        ];
        m.area *= factor;
    }
}

/// Edges of one piece (each once) and its bending stencils.
fn add_bending_and_edges(model: &mut Model, triangles: &[[u32; 3]], rest: &[DVec2], base: u32) {
    let n = rest.len();
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(triangles.len() * 3);
    let mut vertex_area = vec![0.0; n];
    for t in triangles {
        let p = t.map(|i| rest[i as usize]);
        let area = 0.5 * (p[1] - p[0]).perp_dot(p[2] - p[0]).abs();
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            pairs.push((a.min(b), a.max(b)));
            vertex_area[a as usize] += area / 3.0;
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    for &(a, b) in &pairs {
        model.edges.push((
            [a + base, b + base],
            (rest[b as usize] - rest[a as usize]).length(),
        ));
    }
    let ring = neighbour_lists(n, pairs.iter().map(|&(a, b)| [a, b]));
    let bending = model.fabric.bending;
    if bending <= 0.0 {
        return;
    }
    let out = &mut model.bending;
    for (v, &area) in vertex_area.iter().enumerate() {
        if area <= 0.0 {
            continue;
        }
        let Some((points, coefficients)) = second_derivative_stencils(v, rest, &ring) else {
            continue;
        };
        let ids: Vec<u32> = points.iter().map(|&j| j + base).collect();
        // E_v = ½ B A_v (|x_uu|² + 2|x_uv|² + |x_vv|²).
        out.push_plate(&ids, coefficients, (bending * area).sqrt());
    }
}

/// Per particle, its neighbours along `edges` (both ways), in the edges'
/// order.
pub(crate) fn neighbour_lists(
    n: usize,
    edges: impl IntoIterator<Item = [u32; 2]>,
) -> Vec<Vec<u32>> {
    let mut ring: Vec<Vec<u32>> = vec![Vec::new(); n];
    for [a, b] in edges {
        ring[a as usize].push(b);
        ring[b as usize].push(a);
    }
    ring
}

/// Grows `points` by one ring of `ring`'s neighbours: sorted, each once.
fn grow_ring(points: &mut Vec<u32>, ring: &[Vec<u32>]) {
    let inner = points.clone();
    for &j in &inner {
        points.extend(ring[j as usize].iter().copied());
    }
    points.sort_unstable();
    points.dedup();
}

/// Bending across the seams. A joined seam makes its two pieces one sheet,
/// and the sheet bends at the seam line as it does beside it: without this
/// a seam is a free hinge (each piece's stencils are one-sided fits there,
/// and a fold along the line leaves both sides flat), so two panels folded
/// through each other at a seam stay folded. Per seam pair (a, b): the
/// [`second_derivative_stencils`] of a over a's ring in its piece and b's
/// ring in its piece, b's unfolded into a's rest plane across the seam line
/// (b onto a, b's seam tangent along a's, scaled by the ratio of the two
/// edge lengths as the ease gathers it, b's piece on the far side of the
/// line from a's), weighted by both particles' areas. The flat
/// continuation of one piece into the other costs nothing. These stencils
/// act only once their seam is joined ([`Bending::acts`]): the pairs of an
/// open seam are far apart.
fn add_seam_bending(model: &mut Model) {
    let Model {
        fabric,
        rest,
        edges,
        particle_area,
        bending: out,
        seams,
        ..
    } = model;
    if !seams.sewing.seam_bending || fabric.bending <= 0.0 || seams.pairs.is_empty() {
        return;
    }
    let ring = neighbour_lists(rest.len(), edges.iter().map(|&(e, _)| e));
    // Seam tangent and inward normal of outline particle c in its rest plane.
    let frame = |c: u32, before: u32, after: u32| -> Option<(DVec2, DVec2)> {
        let t = (rest[after as usize] - rest[before as usize]).normalize_or_zero();
        let inward: DVec2 = ring[c as usize]
            .iter()
            .map(|&j| rest[j as usize] - rest[c as usize])
            .sum();
        let normal = t.perp();
        (t != DVec2::ZERO).then_some((
            t,
            if normal.dot(inward) < 0.0 {
                -normal
            } else {
                normal
            },
        ))
    };
    out.seam_first = out.len();
    for s in 0..seams.len() {
        let (first, last) = (seams.starts[s] as usize, seams.starts[s + 1] as usize);
        if last - first < 2 {
            continue;
        }
        let [la, lb] = seams.lengths[s];
        let ease = if la > 0.0 && lb > 0.0 { la / lb } else { 1.0 };
        for p in first..last {
            let [a, b] = seams.pairs[p];
            let [pa, pb] = seams.pairs[p.saturating_sub(1).max(first)];
            let [na, nb] = seams.pairs[(p + 1).min(last - 1)];
            let (Some((ta, ia)), Some((tb, ib))) = (frame(a, pa, na), frame(b, pb, nb)) else {
                continue;
            };
            let unfold = |q: u32| {
                let d = rest[q as usize] - rest[b as usize];
                rest[a as usize] + ta * (ease * d.dot(tb)) - ia * d.dot(ib)
            };
            let (mut side_a, mut side_b) = (vec![a], vec![b]);
            for _ in 1..=2 {
                grow_ring(&mut side_a, &ring);
                grow_ring(&mut side_b, &ring);
                // A seam within one piece (a dart): a point near both
                // particles belongs to a's side.
                side_b.retain(|q| !side_a.contains(q));
                if !side_b.contains(&b) {
                    break; // a and b are neighbours: no unfolding
                }
                let ids: Vec<u32> = side_a.iter().chain(&side_b).copied().collect();
                if ids.len() < 7 {
                    continue;
                }
                let chart: Vec<DVec2> = side_a
                    .iter()
                    .map(|&q| rest[q as usize])
                    .chain(side_b.iter().map(|&q| unfold(q)))
                    .collect();
                let local: Vec<u32> = (0..ids.len() as u32).collect();
                let centre = side_a
                    .iter()
                    .position(|&q| q == a)
                    .expect("a is on its side");
                let Some((coefficients, gain)) = quadratic_fit(centre, &local, &chart) else {
                    continue;
                };
                if gain > MAX_STENCIL_GAIN {
                    continue;
                }
                let area = particle_area[a as usize] + particle_area[b as usize];
                out.push_plate(&ids, coefficients, (fabric.bending * area).sqrt());
                out.seam_of.extend([s as u32; 3]);
                break;
            }
        }
    }
}

/// The rest-frame second derivatives of particle `v`'s neighbourhood as
/// linear stencils: `x_uu ≈ Σ_j uu_j x_j` and likewise `x_uv`, `x_vv`, from
/// a weighted least-squares fit of a quadratic in (u, v) to the particle and
/// its neighbours (weights `exp(−(d/h)²)`, `h` the mean neighbour distance).
/// The one-ring is used when it has a spare point and fits well; otherwise
/// (free edges, sparse rings) the two-ring, then the three-ring. A fit is
/// good when its coefficients stay small (`Σ_j |c_j| h² ≤`
/// [`MAX_STENCIL_GAIN`]; 4 for a regular second difference): a ring that
/// spans too few directions (a sharp corner of a pattern, a sliver at the
/// contour) fits a quadratic only with huge coefficients of both signs,
/// stiff enough to stall the solvers. A quadratic field is reproduced
/// exactly, so linear fields (rest, rigid motions) give zero. Returns the
/// points and the three coefficient lists, or `None` when no ring fits well
/// (the tip of a sharp corner, which then carries no bending of its own).
fn second_derivative_stencils(
    v: usize,
    rest: &[DVec2],
    ring: &[Vec<u32>],
) -> Option<(Vec<u32>, [Vec<f64>; 3])> {
    let mut points: Vec<u32> = std::iter::once(v as u32)
        .chain(ring[v].iter().copied())
        .collect();
    for rings in 1..=3 {
        if rings > 1 {
            grow_ring(&mut points, ring);
        }
        if points.len() < 7 {
            continue;
        }
        if let Some((c, gain)) = quadratic_fit(v, &points, rest) {
            if gain <= MAX_STENCIL_GAIN {
                return Some((points, c));
            }
        }
    }
    None
}

/// Largest `Σ_j |c_j| h²` of a second-derivative stencil
/// ([`second_derivative_stencils`]).
pub const MAX_STENCIL_GAIN: f64 = 40.0;

/// Weighted least-squares quadratic fit about `rest[v]` through `points`:
/// the rows of the fit's pseudo-inverse that give the second derivatives,
/// and the largest of their `Σ_j |c_j| h²`.
fn quadratic_fit(v: usize, points: &[u32], rest: &[DVec2]) -> Option<([Vec<f64>; 3], f64)> {
    let centre = rest[v];
    let h = points
        .iter()
        .map(|&j| (rest[j as usize] - centre).length())
        .sum::<f64>()
        / (points.len() - 1).max(1) as f64;
    if h <= 0.0 {
        return None;
    }
    // Rows a_j = [1, u, v, u²/2, uv, v²/2] in units of h.
    let rows: Vec<([f64; 6], f64)> = points
        .iter()
        .map(|&j| {
            let d = (rest[j as usize] - centre) / h;
            let a = [1.0, d.x, d.y, 0.5 * d.x * d.x, d.x * d.y, 0.5 * d.y * d.y];
            (a, (-d.length_squared()).exp())
        })
        .collect();
    let mut normal = [[0.0; 6]; 6];
    for (a, w) in &rows {
        for r in 0..6 {
            for c in 0..6 {
                normal[r][c] += w * a[r] * a[c];
            }
        }
    }
    let inverse = invert6(normal)?;
    let scale = 1.0 / (h * h);
    let derivative = |k: usize| -> Vec<f64> {
        rows.iter()
            .map(|(a, w)| w * scale * (0..6).map(|c| inverse[k][c] * a[c]).sum::<f64>())
            .collect()
    };
    let c = [derivative(3), derivative(4), derivative(5)];
    let gain = c
        .iter()
        .map(|d| d.iter().map(|x| x.abs()).sum::<f64>() * h * h)
        .fold(0.0, f64::max);
    Some((c, gain))
}

/// Inverse of a symmetric positive semi-definite 6×6 matrix by Gauss–Jordan
/// elimination with partial pivoting; `None` when a pivot falls below 1e-9
/// of the largest diagonal entry (the points do not determine a quadratic).
fn invert6(mut m: [[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let tiny = 1e-9 * (0..6).map(|i| m[i][i]).fold(0.0, f64::max);
    let mut inv = [[0.0; 6]; 6];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for col in 0..6 {
        let pivot = (col..6).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[pivot][col].abs() <= tiny {
            return None;
        }
        m.swap(col, pivot);
        inv.swap(col, pivot);
        let p = m[col][col];
        for c in 0..6 {
            m[col][c] /= p;
            inv[col][c] /= p;
        }
        for r in 0..6 {
            if r != col {
                let f = m[r][col];
                if f != 0.0 {
                    for c in 0..6 {
                        m[r][c] -= f * m[col][c];
                        inv[r][c] -= f * inv[col][c];
                    }
                }
            }
        }
    }
    Some(inv)
}

/// Per particle, what to sum in the force gather, in a fixed order (the
/// gather that keeps the force sum independent of threads): its membrane
/// corner slots, its (bending stencil, weight) pairs, its seam pairs.
fn build_gather(model: &mut Model) {
    let n = model.rest.len();
    let mut corners: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (m, e) in model.membranes.iter().enumerate() {
        for (k, &v) in e.vertices.iter().enumerate() {
            corners[v as usize].push((3 * m + k) as u32);
        }
    }
    let mut bends: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    let b = &model.bending;
    for e in 0..b.vertices.len() {
        bends[b.vertices[e] as usize].push((b.stencil_of[e], b.weights[e]));
    }
    let mut seams: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    for (p, [a, b]) in model.seams.pairs.iter().enumerate() {
        seams[*a as usize].push((p as u32, 1.0));
        seams[*b as usize].push((p as u32, -1.0));
    }
    let g = &mut model.gather;
    *g = Gather::default();
    g.corner_starts.push(0);
    g.bend_starts.push(0);
    g.seam_starts.push(0);
    for ((c, b), s) in corners.into_iter().zip(bends).zip(seams) {
        g.corners.extend(c);
        g.corner_starts.push(g.corners.len() as u32);
        g.bends.extend(b);
        g.bend_starts.push(g.bends.len() as u32);
        g.seams.extend(s);
        g.seam_starts.push(g.seams.len() as u32);
    }
}
