//! Pairwise geometric queries used by collision handling, named
//! `<operation>_<shape>_<shape>` after parry's convention.

use crate::mesh::Aabb;
use glam::DVec3;

/// A triangle packed for the inner collision loop: 21 f64 = 168 bytes.
#[derive(Clone, Copy, Debug)]
pub struct PackedFace {
    /// First vertex [m].
    pub a: DVec3,
    /// Edge vectors b − a and c − a [m].
    pub e1: DVec3,
    pub e2: DVec3,
    /// Unit normal, (b − a) × (c − a) normalised.
    pub normal: DVec3,
    /// Barycentric solve: e1·e1, e1·e2, e2·e2, 1 / (d00 d11 − d01²).
    pub d00: f64,
    pub d01: f64,
    pub d11: f64,
    pub inv_denom: f64,
    /// Bounding sphere: centre [m] and radius [m].
    pub center: DVec3,
    pub radius: f64,
    /// Shortest altitude [m]: a point whose barycentric coordinate is −β
    /// lies at least β × this outside the triangle, in its plane.
    pub min_altitude: f64,
}

impl PackedFace {
    pub fn new(a: DVec3, b: DVec3, c: DVec3) -> PackedFace {
        let (e1, e2) = (b - a, c - a);
        let (d00, d01, d11) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let center = (a + b + c) / 3.0;
        let radius = (a - center)
            .length()
            .max((b - center).length())
            .max((c - center).length());
        let twice_area = e1.cross(e2).length();
        let longest = d00.max(d11).max((c - b).length_squared()).sqrt();
        PackedFace {
            center,
            radius,
            min_altitude: twice_area / longest.max(1e-300),
            a,
            e1,
            e2,
            normal: e1.cross(e2).normalize_or_zero(),
            d00,
            d01,
            d11,
            inv_denom: 1.0 / (d00 * d11 - d01 * d01),
        }
    }

    /// Signed distance of `p` from the face's plane [m], positive on the
    /// normal's side.
    #[inline]
    pub fn plane_distance(&self, p: DVec3) -> f64 {
        self.normal.dot(p - self.a)
    }

    /// Barycentric coordinates (u, v, w) of `p`'s projection onto the plane
    /// (p ≈ u a + v b + w c).
    #[inline]
    pub fn barycentric(&self, p: DVec3) -> (f64, f64, f64) {
        let d = p - self.a;
        let (d20, d21) = (d.dot(self.e1), d.dot(self.e2));
        let v = (self.d11 * d20 - self.d01 * d21) * self.inv_denom;
        let w = (self.d00 * d21 - self.d01 * d20) * self.inv_denom;
        (1.0 - v - w, v, w)
    }

    /// The paper's inside test (method.md, "Finding collisions"), done with
    /// barycentric coordinates and a tolerance so that a point on an edge
    /// shared by two faces is inside both: nothing slips between them.
    #[inline]
    pub fn contains_projection(&self, p: DVec3) -> bool {
        const TOLERANCE: f64 = 1e-7;
        let (u, v, w) = self.barycentric(p);
        u >= -TOLERANCE && v >= -TOLERANCE && w >= -TOLERANCE
    }

    pub fn vertices(&self) -> [DVec3; 3] {
        [self.a, self.a + self.e1, self.a + self.e2]
    }

    pub fn aabb(&self) -> Aabb {
        Aabb::from_points(self.vertices())
    }

    /// Closest point of the triangle to `p` (Ericson, Real-Time Collision
    /// Detection, 5.1.5).
    pub fn closest_point(&self, p: DVec3) -> DVec3 {
        let [a, b, c] = self.vertices();
        let (ab, ac, ap) = (b - a, c - a, p - a);
        let (d1, d2) = (ab.dot(ap), ac.dot(ap));
        if d1 <= 0.0 && d2 <= 0.0 {
            return a;
        }
        let bp = p - b;
        let (d3, d4) = (ab.dot(bp), ac.dot(bp));
        if d3 >= 0.0 && d4 <= d3 {
            return b;
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            return a + ab * (d1 / (d1 - d3));
        }
        let cp = p - c;
        let (d5, d6) = (ab.dot(cp), ac.dot(cp));
        if d6 >= 0.0 && d5 <= d6 {
            return c;
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            return a + ac * (d2 / (d2 - d6));
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
            return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
        }
        let denom = 1.0 / (va + vb + vc);
        a + ab * (vb * denom) + ac * (vc * denom)
    }
}

/// Parameters `(s, t)` of the closest points `p1 + s (q1 − p1)` and
/// `p2 + t (q2 − p2)` of segments `p1 q1`, `p2 q2` (Ericson, Real-Time
/// Collision Detection, 5.1.9).
pub fn closest_segment_segment(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (f64, f64) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(d1), d2.dot(d2), d2.dot(r));
    let eps = 1e-30;
    if a <= eps && e <= eps {
        return (0.0, 0.0);
    }
    if a <= eps {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(r);
    if e <= eps {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(d2);
    let denom = a * e - b * b;
    let mut s = if denom > eps {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// Distance between segments `p1 q1` and `p2 q2` [m].
pub fn distance_segment_segment(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
    let (s, t) = closest_segment_segment(p1, q1, p2, q2);
    (p1.lerp(q1, s) - p2.lerp(q2, t)).length()
}

/// Distance between two triangles that do not intersect [m]: the least of
/// the six vertex/triangle and nine edge/edge distances.
pub fn distance_face_face(f: &PackedFace, g: &PackedFace) -> f64 {
    let (vf, vg) = (f.vertices(), g.vertices());
    let mut best = f64::INFINITY;
    for v in vf {
        best = best.min((g.closest_point(v) - v).length());
    }
    for v in vg {
        best = best.min((f.closest_point(v) - v).length());
    }
    for i in 0..3 {
        for j in 0..3 {
            best = best.min(distance_segment_segment(
                vf[i],
                vf[(i + 1) % 3],
                vg[j],
                vg[(j + 1) % 3],
            ));
        }
    }
    best
}

/// A trajectory's contact with a face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceHit {
    /// Fraction of the step's trajectory at which the contact starts, in
    /// [0, 1]; a particle found resting inside the thickness layer has 1.
    pub t: f64,
    /// Contact point on the face's plane [m] (the paper's intersection point R).
    pub point: DVec3,
    /// Which side the particle came from: +1 along the normal, −1 against it.
    pub side: f64,
    /// Unit direction the particle is pushed out along: the face normal on
    /// its side, or, for a particle resting over an edge or corner of the
    /// face, the direction from the face's closest point to it.
    pub direction: DVec3,
}

/// The paper's trajectory/face test, extended by the thickness: does the
/// segment `p0 → p1` come closer than `thickness` [m] to the face, on the side
/// it started from? Tests the crossing of the plane offset by the thickness
/// (inside the face's prism) and the crossing of the face itself, so that near
/// a convex edge, where the offset prisms leave a gap, the face still stops it.
/// `side_hint` is used when `p0` lies on the plane (±1, or 0 for none).
#[inline]
pub fn ccd_segment_face(
    face: &PackedFace,
    p0: DVec3,
    p1: DVec3,
    thickness: f64,
    side_hint: f64,
) -> Option<FaceHit> {
    let d0 = face.plane_distance(p0);
    let d1 = face.plane_distance(p1);
    let eps = 1e-12;
    let side = if d0 > eps {
        1.0
    } else if d0 < -eps {
        -1.0
    } else if side_hint != 0.0 {
        side_hint
    } else if d1 < d0 {
        1.0
    } else {
        -1.0
    };
    let (s0, s1) = (side * d0, side * d1);
    // A particle held at the thickness (sliding, or corrected last step) ends
    // there up to rounding: that is contact, not a new hit.
    if s1 >= thickness * (1.0 - 1e-9) {
        return None;
    }
    let lerp = |t: f64| p0 + (p1 - p0) * t;
    if s0 >= thickness {
        // Came from outside the layer: first the offset plane.
        let t = (s0 - thickness) / (s0 - s1);
        let point = lerp(t) - face.normal * (side * thickness);
        if face.contains_projection(point) {
            return Some(FaceHit {
                t,
                point,
                side,
                direction: face.normal * side,
            });
        }
    }
    if s1 < 0.0 && s0 >= 0.0 {
        // Crosses the face's plane.
        let t = s0 / (s0 - s1);
        let point = lerp(t);
        if face.contains_projection(point) {
            return Some(FaceHit {
                t,
                point,
                side,
                direction: face.normal * side,
            });
        }
        return None;
    }
    if s1 >= 0.0 && (p1 - face.center).length_squared() < (face.radius + thickness).powi(2) {
        // Ends inside the layer on its side of the face: push it out, along
        // the normal over the face, radially around its edges and corners
        // (where the offset planes of neighbouring faces leave gaps).
        let point = p1 - face.normal * d1;
        if face.contains_projection(point) {
            return Some(FaceHit {
                t: 1.0,
                point,
                side,
                direction: face.normal * side,
            });
        }
        let closest = face.closest_point(p1);
        let away = p1 - closest;
        let distance = away.length();
        if distance < thickness && distance > 1e-12 * thickness {
            return Some(FaceHit {
                t: 1.0,
                point: closest,
                side,
                direction: away / distance,
            });
        }
    }
    None
}

/// Ray/triangle intersection (Möller–Trumbore): distance along `dir` to the
/// hit, and whether the hit lies near an edge (an ambiguous ray for parity
/// counting).
pub fn raycast_face(face: &PackedFace, origin: DVec3, dir: DVec3) -> Option<(f64, bool)> {
    let p = dir.cross(face.e2);
    let det = face.e1.dot(p);
    if det.abs() < 1e-18 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - face.a;
    let u = s.dot(p) * inv;
    if !(-1e-9..=1.0 + 1e-9).contains(&u) {
        return None;
    }
    let q = s.cross(face.e1);
    let v = dir.dot(q) * inv;
    if v < -1e-9 || u + v > 1.0 + 1e-9 {
        return None;
    }
    let t = face.e2.dot(q) * inv;
    if t <= 0.0 {
        return None;
    }
    let near_edge = u < 1e-9 || v < 1e-9 || u + v > 1.0 - 1e-9;
    Some((t, near_edge))
}

/// Triangle/box overlap by the separating axis theorem (Akenine-Möller 2001):
/// the 3 box axes, the triangle normal and the 9 edge cross products.
pub fn intersect_triangle_aabb(tri: [DVec3; 3], aabb: &Aabb) -> bool {
    let c = aabb.center();
    let h = aabb.size() * 0.5;
    let v = [tri[0] - c, tri[1] - c, tri[2] - c];
    // Box axes.
    for k in 0..3 {
        let (lo, hi) = (
            v[0][k].min(v[1][k]).min(v[2][k]),
            v[0][k].max(v[1][k]).max(v[2][k]),
        );
        if lo > h[k] || hi < -h[k] {
            return false;
        }
    }
    let e = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    let separated = |axis: DVec3| {
        if axis.length_squared() < 1e-30 {
            return false;
        }
        let p = [axis.dot(v[0]), axis.dot(v[1]), axis.dot(v[2])];
        let r = h.x * axis.x.abs() + h.y * axis.y.abs() + h.z * axis.z.abs();
        p[0].min(p[1]).min(p[2]) > r || p[0].max(p[1]).max(p[2]) < -r
    };
    if separated(e[0].cross(e[1])) {
        return false;
    }
    for edge in e {
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            if separated(axis.cross(edge)) {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor() -> PackedFace {
        PackedFace::new(DVec3::ZERO, DVec3::X, DVec3::Z * -1.0)
    }

    #[test]
    fn falling_particle_stops_at_thickness() {
        let f = floor();
        assert!(f.normal.y > 0.99);
        let hit = ccd_segment_face(
            &f,
            DVec3::new(0.2, 0.1, -0.2),
            DVec3::new(0.2, -0.1, -0.2),
            0.01,
            0.0,
        )
        .unwrap();
        assert_eq!(hit.side, 1.0);
        assert!((hit.t - 0.45).abs() < 1e-12);
        assert!(hit.point.y.abs() < 1e-12);
    }

    #[test]
    fn point_on_shared_edge_is_inside_both_faces() {
        let a = PackedFace::new(DVec3::ZERO, DVec3::X, DVec3::new(1.0, 0.0, -1.0));
        let b = PackedFace::new(
            DVec3::ZERO,
            DVec3::new(1.0, 0.0, -1.0),
            DVec3::new(0.0, 0.0, -1.0),
        );
        let p = DVec3::new(0.3, 0.0, -0.3);
        assert!(a.contains_projection(p) && b.contains_projection(p));
    }

    #[test]
    fn triangle_box_overlap_rejects_diagonal_miss() {
        let tri = [
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(0.0, 0.0, 2.0),
        ];
        let inside = Aabb {
            min: DVec3::splat(0.5),
            max: DVec3::splat(0.8),
        };
        let below = Aabb {
            min: DVec3::splat(0.0),
            max: DVec3::splat(0.3),
        };
        assert!(intersect_triangle_aabb(tri, &inside));
        assert!(!intersect_triangle_aabb(tri, &below));
    }

    #[test]
    fn closest_point_on_edge_region() {
        let f = floor();
        let q = f.closest_point(DVec3::new(0.5, 1.0, 0.5));
        assert!((q - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-12);
    }
}
