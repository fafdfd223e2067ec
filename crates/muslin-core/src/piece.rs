//! Pattern pieces: a contour in the piece's plane, meshed into particles.
//!
//! Method.md stage 1: "particles fill the inside of the contour and lie on the
//! contour itself". Our meshing: the contour is sampled at the particle
//! spacing (every corner kept), the inside is filled with a regular lattice at
//! the same spacing (points closer than half a spacing to the contour are
//! left out), and the points are joined by a constrained Delaunay
//! triangulation (spade) whose constraint edges are the contour segments.
//! For a rectangle whose sides are multiples of the spacing the result is the
//! paper's particle grid exactly, with the boundary particles on the contour.

use glam::{DQuat, DVec2, DVec3};
use serde::{Deserialize, Serialize};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// A closed polygon in the piece's plane [m], with optional holes. The
/// closing edge from the last point to the first is implied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contour {
    pub outer: Vec<DVec2>,
    #[serde(default)]
    pub holes: Vec<Vec<DVec2>>,
}

/// Why a contour cannot be meshed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ContourError {
    #[error("contour has {0} points, a polygon needs at least 3")]
    TooFewPoints(usize),
    #[error("contour point {0} is not a finite number")]
    NotFinite(usize),
    #[error("contour encloses no area")]
    ZeroArea,
    #[error("contour crosses itself: edge {0} intersects edge {1}")]
    SelfIntersecting(usize, usize),
    #[error("particle spacing must be positive and finite, got {0} m")]
    BadSpacing(f64),
    #[error(
        "spacing {spacing} m would make {count} particles (limit {limit}); use a larger spacing"
    )]
    TooManyParticles {
        spacing: f64,
        count: usize,
        limit: usize,
    },
    #[error("triangulation failed: {0}")]
    Triangulation(String),
}

/// Most particles one piece may have (a 2 m × 2 m piece at 2 mm spacing).
pub const MAX_PIECE_PARTICLES: usize = 1_000_000;

impl Contour {
    /// An axis-aligned rectangle `width × height` [m] with its lower-left
    /// corner at the origin.
    pub fn rectangle(width: f64, height: f64) -> Contour {
        Contour {
            outer: vec![
                DVec2::ZERO,
                DVec2::new(width, 0.0),
                DVec2::new(width, height),
                DVec2::new(0.0, height),
            ],
            holes: Vec::new(),
        }
    }

    /// A regular polygon approximating a circle of `radius` [m] centred at the
    /// origin.
    pub fn circle(radius: f64, segments: usize) -> Contour {
        let outer = (0..segments)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / segments as f64;
                DVec2::new(radius * a.cos(), radius * a.sin())
            })
            .collect();
        Contour {
            outer,
            holes: Vec::new(),
        }
    }

    /// Signed area of the outer ring [m²] (positive when counter-clockwise).
    pub fn signed_area(ring: &[DVec2]) -> f64 {
        let n = ring.len();
        (0..n)
            .map(|i| ring[i].perp_dot(ring[(i + 1) % n]))
            .sum::<f64>()
            * 0.5
    }

    /// Checks the contour is a simple polygon (and so are its holes).
    pub fn validate(&self) -> Result<(), ContourError> {
        let rings: Vec<&[DVec2]> = std::iter::once(self.outer.as_slice())
            .chain(self.holes.iter().map(|h| h.as_slice()))
            .collect();
        let mut offset = 0;
        for ring in &rings {
            if ring.len() < 3 {
                return Err(ContourError::TooFewPoints(ring.len()));
            }
            if let Some(i) = ring.iter().position(|p| !p.is_finite()) {
                return Err(ContourError::NotFinite(offset + i));
            }
            if Contour::signed_area(ring).abs() <= 1e-14 {
                return Err(ContourError::ZeroArea);
            }
            offset += ring.len();
        }
        // Every pair of non-adjacent edges, over all rings: O(n²), fine for
        // contours of a few thousand points.
        let edges: Vec<(DVec2, DVec2)> = rings
            .iter()
            .flat_map(|r| (0..r.len()).map(move |i| (r[i], r[(i + 1) % r.len()])))
            .collect();
        let ring_of: Vec<(usize, usize, usize)> = rings
            .iter()
            .enumerate()
            .flat_map(|(k, r)| (0..r.len()).map(move |i| (k, i, r.len())))
            .collect();
        for i in 0..edges.len() {
            for j in i + 1..edges.len() {
                let (ri, ii, ni) = ring_of[i];
                let (rj, jj, _) = ring_of[j];
                if ri == rj && (jj == ii + 1 || (ii == 0 && jj == ni - 1)) {
                    continue; // adjacent edges share a corner
                }
                if segments_intersect(edges[i].0, edges[i].1, edges[j].0, edges[j].1) {
                    return Err(ContourError::SelfIntersecting(i, j));
                }
            }
        }
        Ok(())
    }

    /// True when `p` is inside the outer ring and outside every hole.
    pub fn contains(&self, p: DVec2) -> bool {
        point_in_ring(&self.outer, p) && !self.holes.iter().any(|h| point_in_ring(h, p))
    }

    /// Distance from `p` to the nearest contour edge [m].
    pub fn distance_to_boundary(&self, p: DVec2) -> f64 {
        std::iter::once(&self.outer)
            .chain(self.holes.iter())
            .flat_map(|r| (0..r.len()).map(move |i| (r[i], r[(i + 1) % r.len()])))
            .map(|(a, b)| distance_point_segment_2d(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }
}

fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// Proper or touching intersection of segments `ab` and `cd`.
fn segments_intersect(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (d1, d2, d3, d4) = (
        orient(c, d, a),
        orient(c, d, b),
        orient(a, b, c),
        orient(a, b, d),
    );
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: DVec2, q: DVec2, r: DVec2, o: f64| {
        o == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

fn point_in_ring(ring: &[DVec2], p: DVec2) -> bool {
    let mut inside = false;
    let n = ring.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (ring[i], ring[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

fn distance_point_segment_2d(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    (a + t * ab - p).length()
}

/// Where a piece sits in the scene: its plane's origin [m] and orientation.
/// The piece's (u, v) plane maps to the local x and y axes; local z is the
/// piece's normal (its outside face).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub position: DVec3,
    pub rotation: DQuat,
}

impl Default for Placement {
    fn default() -> Placement {
        Placement {
            position: DVec3::ZERO,
            rotation: DQuat::IDENTITY,
        }
    }
}

impl Placement {
    /// Lying flat, face up (+Y), with u along +X and v along −Z, the piece's
    /// (0, 0) at `position`.
    pub fn horizontal(position: DVec3) -> Placement {
        Placement {
            position,
            rotation: DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2),
        }
    }

    /// From XYZ Euler angles in degrees (rotation about x first, then y, then z).
    pub fn from_euler_deg(position: DVec3, degrees: DVec3) -> Placement {
        let r = degrees * (std::f64::consts::PI / 180.0);
        Placement {
            position,
            rotation: DQuat::from_euler(glam::EulerRot::ZYX, r.z, r.y, r.x),
        }
    }

    pub fn apply(&self, uv: DVec2) -> DVec3 {
        self.position + self.rotation * DVec3::new(uv.x, uv.y, 0.0)
    }
}

/// A bend of the placed piece onto a vertical cylinder (garment CAD's
/// arrangement around the body): a point placed at horizontal distance `h`
/// from the axis and `s` along the tangent of the piece's plane goes to
/// the angle `s / radius` round the axis at distance `h`. Arc length on the
/// cylinder of `radius` [m] equals `s`, so a piece lying in the plane
/// tangent to that cylinder is bent without stretch; heights are kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wrap {
    /// A point of the vertical axis [m] (its y does not matter).
    pub axis: DVec3,
    /// [m]
    pub radius: f64,
}

impl Wrap {
    /// Bends `p` [m], a point placed by `placement`, onto the cylinder.
    pub fn apply(&self, placement: &Placement, p: DVec3) -> DVec3 {
        let normal = placement.rotation * DVec3::Z;
        let n = DVec3::new(normal.x, 0.0, normal.z);
        if n.length_squared() < 1e-12 || self.radius.is_nan() || self.radius <= 0.0 {
            return p; // a horizontal piece: nothing to bend round a vertical axis
        }
        let n = n.normalize();
        let t = DVec3::Y.cross(n);
        let d = p - self.axis;
        let (s, h) = (d.dot(t), d.dot(n));
        let (sin, cos) = (s / self.radius).sin_cos();
        DVec3::new(self.axis.x, p.y, self.axis.z) + (t * sin + n * cos) * h
    }
}

/// Which particles of a piece are held fixed.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Pins {
    #[default]
    None,
    /// The particles nearest to these points of the piece's plane [m].
    Points(Vec<DVec2>),
}

/// A pattern piece: what the user describes.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    pub name: String,
    pub contour: Contour,
    /// Particle spacing [m].
    pub spacing: f64,
    pub placement: Placement,
    /// Bent onto a cylinder after the placement ([`Wrap`]); None: flat.
    pub wrap: Option<Wrap>,
    pub pins: Pins,
    /// Angle of the warp (grain line) from the piece's u axis [rad].
    pub grain_angle: f64,
    /// Layer order for cloth against cloth: a piece of a higher layer lies
    /// outside one of a lower layer (shirt 0 under jacket 1) where they start
    /// interpenetrated ([`crate::cloth::untangle`]).
    pub layer: i32,
}

impl Piece {
    /// Where the piece-plane point `uv` [m] starts in the scene [m]: the
    /// placement, then the wrap if there is one.
    pub fn initial_position(&self, uv: DVec2) -> DVec3 {
        let p = self.placement.apply(uv);
        match &self.wrap {
            Some(w) => w.apply(&self.placement, p),
            None => p,
        }
    }

    pub fn new(name: impl Into<String>, contour: Contour, spacing: f64) -> Piece {
        Piece {
            name: name.into(),
            contour,
            spacing,
            placement: Placement::default(),
            wrap: None,
            pins: Pins::None,
            grain_angle: 0.0,
            layer: 0,
        }
    }
}

/// The particle mesh of one piece, in the piece's plane.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PieceMesh {
    /// Rest positions in the piece's plane [m].
    pub rest: Vec<DVec2>,
    /// Triangles, counter-clockwise in the (u, v) plane.
    pub triangles: Vec<[u32; 3]>,
    /// Indices of the particles on the contour, ring by ring in contour order.
    pub boundary: Vec<u32>,
}

/// Points along a closed ring, at most `spacing` apart, every corner kept.
pub fn sample_ring(ring: &[DVec2], spacing: f64) -> Vec<DVec2> {
    let n = ring.len();
    let mut out = Vec::new();
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        let segments = ((b - a).length() / spacing).round().max(1.0) as usize;
        for k in 0..segments {
            // a + (b − a) t, not a (1 − t) + b t: a coordinate the edge's two
            // ends share stays exact, so the samples of a straight edge are
            // collinear and make no sliver triangles.
            out.push(a + (b - a) * (k as f64 / segments as f64));
        }
    }
    out
}

/// How many points [`sample_ring`] makes (as f64: unbounded for a forged
/// spacing or size).
fn ring_sample_count(ring: &[DVec2], spacing: f64) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            ((ring[(i + 1) % n] - ring[i]).length() / spacing)
                .round()
                .max(1.0)
        })
        .sum()
}

/// Meshes a contour at the given spacing [m] (see the module doc).
pub fn mesh_contour(contour: &Contour, spacing: f64) -> Result<PieceMesh, ContourError> {
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(ContourError::BadSpacing(spacing));
    }
    contour.validate()?;
    // Interior lattice: the step is the spacing adjusted so the bounding box
    // holds a whole number of steps (a rectangle's lattice then meets its
    // contour samples exactly).
    let lo = contour
        .outer
        .iter()
        .fold(DVec2::splat(f64::INFINITY), |m, p| m.min(*p));
    let hi = contour
        .outer
        .iter()
        .fold(DVec2::splat(f64::NEG_INFINITY), |m, p| m.max(*p));
    let size = hi - lo;
    let nx = (size.x / spacing).round().max(1.0);
    let ny = (size.y / spacing).round().max(1.0);
    // Counted before anything is allocated, contour samples included, in f64
    // so that a huge size or tiny spacing saturates instead of overflowing.
    let samples: f64 = std::iter::once(&contour.outer)
        .chain(contour.holes.iter())
        .map(|ring| ring_sample_count(ring, spacing))
        .sum();
    let estimate = (nx + 1.0) * (ny + 1.0) + samples;
    if estimate.is_nan() || estimate > MAX_PIECE_PARTICLES as f64 {
        return Err(ContourError::TooManyParticles {
            spacing,
            count: estimate.min(usize::MAX as f64) as usize,
            limit: MAX_PIECE_PARTICLES,
        });
    }
    let (nx, ny) = (nx as usize, ny as usize);
    let mut rest: Vec<DVec2> = Vec::new();
    let mut edges: Vec<[usize; 2]> = Vec::new();
    let mut boundary = Vec::new();
    for ring in std::iter::once(&contour.outer).chain(contour.holes.iter()) {
        let samples = sample_ring(ring, spacing);
        let start = rest.len();
        for k in 0..samples.len() {
            edges.push([start + k, start + (k + 1) % samples.len()]);
            boundary.push((start + k) as u32);
        }
        rest.extend(samples);
    }
    let step = DVec2::new(size.x / nx as f64, size.y / ny as f64);
    let min_gap = 0.5 * step.min_element();
    for j in 0..=ny {
        for i in 0..=nx {
            let p = lo + DVec2::new(i as f64, j as f64) * step;
            if contour.contains(p) && contour.distance_to_boundary(p) >= min_gap {
                rest.push(p);
            }
        }
    }
    let points: Vec<Point2<f64>> = rest.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let mut conflicts = 0usize;
    let cdt =
        ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(points, edges, |_| {
            conflicts += 1
        })
        .map_err(|e| ContourError::Triangulation(format!("{e:?}")))?;
    if cdt.num_vertices() != rest.len() || conflicts > 0 {
        return Err(ContourError::Triangulation(format!(
            "{} coincident points, {conflicts} conflicting contour edges",
            rest.len() - cdt.num_vertices()
        )));
    }
    let mut triangles = Vec::new();
    // Triangles thinner than this are rounding slivers between nearly
    // collinear contour samples: no area, no mass, and a singular rest shape.
    let min_area = 1e-6 * step.min_element().powi(2);
    for face in cdt.inner_faces() {
        let v = face.vertices();
        let ids = [v[0].fix().index(), v[1].fix().index(), v[2].fix().index()];
        let centroid = (rest[ids[0]] + rest[ids[1]] + rest[ids[2]]) / 3.0;
        let area = 0.5 * orient(rest[ids[0]], rest[ids[1]], rest[ids[2]]).abs();
        if area < min_area || !contour.contains(centroid) {
            continue;
        }
        let mut t = [ids[0] as u32, ids[1] as u32, ids[2] as u32];
        if orient(rest[ids[0]], rest[ids[1]], rest[ids[2]]) < 0.0 {
            t.swap(1, 2);
        }
        triangles.push(t);
    }
    // In particle order, so the force loops walk memory forwards (the
    // triangulation's own order is scattered: 100 000-particle pieces ran
    // their forces several times slower).
    triangles.sort_unstable_by_key(|t| (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2])));
    Ok(PieceMesh {
        rest,
        triangles,
        boundary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_meshes_to_the_paper_grid() {
        let m = mesh_contour(&Contour::rectangle(1.0, 0.5), 0.1).unwrap();
        assert_eq!(m.rest.len(), 11 * 6);
        assert_eq!(m.triangles.len(), 2 * 10 * 5);
        assert_eq!(m.boundary.len(), 2 * (10 + 5));
        let area: f64 = m
            .triangles
            .iter()
            .map(|t| {
                0.5 * orient(
                    m.rest[t[0] as usize],
                    m.rest[t[1] as usize],
                    m.rest[t[2] as usize],
                )
            })
            .sum();
        assert!((area - 0.5).abs() < 1e-12);
    }

    #[test]
    fn regression_square_of_1_4_m_has_no_sliver_triangles() {
        // Symptom: a 1.4 m square blew up at step 1. Cause: contour samples
        // off the x = 1.4 edge by one ulp made zero-area triangles.
        for size in [1.4, 0.7, 2.1, 1.3] {
            let m = mesh_contour(&Contour::rectangle(size, size), size / 69.0).unwrap();
            assert_eq!(m.triangles.len(), 2 * 69 * 69, "size {size}");
        }
    }

    #[test]
    fn circle_boundary_particles_lie_on_the_contour() {
        let c = Contour::circle(0.3, 64);
        let m = mesh_contour(&c, 0.02).unwrap();
        for &b in &m.boundary {
            assert!(c.distance_to_boundary(m.rest[b as usize]) < 1e-12);
        }
        assert!(m.triangles.iter().all(|t| {
            orient(
                m.rest[t[0] as usize],
                m.rest[t[1] as usize],
                m.rest[t[2] as usize],
            ) > 0.0
        }));
    }

    #[test]
    fn self_intersecting_contour_is_rejected() {
        let bow = Contour {
            // Edge (1, 3) → (0, 0) crosses edge (2, 0) → (0, 2).
            outer: vec![
                DVec2::ZERO,
                DVec2::new(2.0, 0.0),
                DVec2::new(0.0, 2.0),
                DVec2::new(1.0, 3.0),
            ],
            holes: vec![],
        };
        assert!(matches!(
            mesh_contour(&bow, 0.1),
            Err(ContourError::SelfIntersecting(..))
        ));
    }

    #[test]
    fn holes_are_left_empty() {
        let mut c = Contour::rectangle(1.0, 1.0);
        c.holes.push(vec![
            DVec2::new(0.4, 0.4),
            DVec2::new(0.4, 0.6),
            DVec2::new(0.6, 0.6),
            DVec2::new(0.6, 0.4),
        ]);
        let m = mesh_contour(&c, 0.05).unwrap();
        let area: f64 = m
            .triangles
            .iter()
            .map(|t| {
                0.5 * orient(
                    m.rest[t[0] as usize],
                    m.rest[t[1] as usize],
                    m.rest[t[2] as usize],
                )
            })
            .sum();
        assert!((area - 0.96).abs() < 1e-9, "area {area}");
    }

    #[test]
    fn degenerate_spacing_is_an_error() {
        assert!(matches!(
            mesh_contour(&Contour::rectangle(1.0, 1.0), 0.0),
            Err(ContourError::BadSpacing(_))
        ));
        assert!(matches!(
            mesh_contour(&Contour::rectangle(10.0, 10.0), 1e-4),
            Err(ContourError::TooManyParticles { .. })
        ));
    }
}
