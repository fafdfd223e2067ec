//! Procedural solid objects: spheres, boxes, planes, cylinders and a parametric
//! dress form.
//!
//! Conventions shared by every builder here: lengths in metres, +Y up, a body
//! faces +Z. Closed meshes share their vertices along every seam (no duplicate
//! vertices), so they pass [`TriMesh::is_closed`], and are wound
//! counter-clockwise seen from outside (outward normals, positive signed
//! volume).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::{DQuat, DVec2, DVec3};

use crate::mesh::TriMesh;

// ---------------------------------------------------------------------------
// Spheres
// ---------------------------------------------------------------------------

/// A latitude–longitude sphere of `radius` [m] centred at the origin.
///
/// The layout is that of `assets/objects/sphere_r0.5_4800.obj` (60 slices ×
/// 41 stacks): vertex 0 is the pole on +Y, then `stacks - 1` rings of
/// `slices` vertices from the top down, ring `j` at polar angle
/// `θ = π j / stacks`, vertex `i` at azimuth `φ = 2π i / slices` placed at
/// `(r sinθ cosφ, r cosθ, −r sinθ sinφ)`, and last the pole on −Y. Triangle
/// fans close the poles and every quad between rings is split in two, so
/// there are `2 · slices · (stacks − 1)` triangles (4 800 for 60 × 41).
pub fn uv_sphere(radius: f64, slices: u32, stacks: u32) -> TriMesh {
    assert!(
        slices >= 3 && stacks >= 2,
        "uv_sphere needs at least 3 slices and 2 stacks"
    );
    let ring_count = stacks - 1;
    let mut positions = Vec::with_capacity((2 + slices * ring_count) as usize);
    positions.push(DVec3::new(0.0, radius, 0.0));
    for j in 1..stacks {
        let (sin_theta, cos_theta) = (PI * f64::from(j) / f64::from(stacks)).sin_cos();
        for i in 0..slices {
            let (sin_phi, cos_phi) = (TAU * f64::from(i) / f64::from(slices)).sin_cos();
            positions
                .push(radius * DVec3::new(sin_theta * cos_phi, cos_theta, -sin_theta * sin_phi));
        }
    }
    let south = positions.len() as u32;
    positions.push(DVec3::new(0.0, -radius, 0.0));

    let ring = |j: u32, i: u32| 1 + j * slices + i % slices;
    let mut triangles = Vec::with_capacity((2 * slices * ring_count) as usize);
    for i in 0..slices {
        triangles.push([0, ring(0, i), ring(0, i + 1)]);
    }
    for j in 0..ring_count - 1 {
        for i in 0..slices {
            let (upper, lower) = (
                (ring(j, i), ring(j, i + 1)),
                (ring(j + 1, i), ring(j + 1, i + 1)),
            );
            triangles.push([upper.0, lower.0, lower.1]);
            triangles.push([upper.0, lower.1, upper.1]);
        }
    }
    for i in 0..slices {
        triangles.push([south, ring(ring_count - 1, i + 1), ring(ring_count - 1, i)]);
    }
    TriMesh::new(positions, triangles)
}

/// A sphere of `radius` [m] centred at the origin, made from an octahedron
/// whose eight faces are each split into `divisions²` triangles and projected
/// onto the sphere: `8 · divisions²` triangles, `4 · divisions² + 2` vertices.
///
/// The lattice points `(a, b, c) / n` with `|a| + |b| + |c| = n` are stored
/// ring by ring from the +Y pole down (ring `ℓ` holds the `4 · min(ℓ, 2n − ℓ)`
/// points with `b = n − ℓ`), so each is stored once and faces share their
/// border vertices. Before normalising, each coordinate goes through
/// `t ↦ sin(π t / 2)`, which evens out triangle sizes: the largest triangle is
/// about 1.8 times the smallest, against 5 for a plain central projection.
pub fn octahedral_sphere(radius: f64, divisions: u32) -> TriMesh {
    assert!(
        divisions >= 1,
        "octahedral_sphere needs at least 1 division"
    );
    let n = divisions as i64;
    let ring_size = |level: i64| -> i64 {
        let m = level.min(2 * n - level);
        if m == 0 {
            1
        } else {
            4 * m
        }
    };
    let mut ring_start = Vec::with_capacity(2 * n as usize + 2);
    let mut count = 0i64;
    for level in 0..=2 * n {
        ring_start.push(count);
        count += ring_size(level);
    }
    let inv_n = 1.0 / n as f64;
    let mut positions = Vec::with_capacity(count as usize);
    for level in 0..=2 * n {
        let b = n - level;
        let m = level.min(2 * n - level);
        for t in 0..ring_size(level) {
            let (a, c) = octahedron_ring_point(m, t);
            let on_octahedron = DVec3::new(a as f64, b as f64, c as f64) * inv_n;
            let warped = DVec3::new(
                (FRAC_PI_2 * on_octahedron.x).sin(),
                (FRAC_PI_2 * on_octahedron.y).sin(),
                (FRAC_PI_2 * on_octahedron.z).sin(),
            );
            positions.push(radius * warped.normalize());
        }
    }

    let index = |level: i64, t: i64| (ring_start[level as usize] + t % ring_size(level)) as u32;
    let mut triangles = Vec::with_capacity((8 * n * n) as usize);
    // Bands between a smaller ring (`m` points per quadrant side) and the next
    // larger one (`m + 1`): per quadrant `m + 1` triangles pointing away from
    // the pole and `m` pointing towards it. The lower hemisphere is the mirror
    // image, so its winding is reversed.
    for level in 0..2 * n {
        let upper_half = level < n;
        let (inner, outer) = if upper_half {
            (level, level + 1)
        } else {
            (level + 1, level)
        };
        let m = inner.min(2 * n - inner);
        for quadrant in 0..4 {
            let inner_at = |k: i64| index(inner, quadrant * m + k);
            let outer_at = |k: i64| index(outer, quadrant * (m + 1) + k);
            for k in 0..=m {
                let (i0, o0, o1) = (inner_at(k), outer_at(k), outer_at(k + 1));
                triangles.push(if upper_half {
                    [i0, o1, o0]
                } else {
                    [i0, o0, o1]
                });
            }
            for k in 0..m {
                let (i0, i1, o1) = (inner_at(k), inner_at(k + 1), outer_at(k + 1));
                triangles.push(if upper_half {
                    [i0, i1, o1]
                } else {
                    [i0, o1, i1]
                });
            }
        }
    }
    TriMesh::new(positions, triangles)
}

/// Lattice point `t` of the ring `|a| + |c| = m`, going from `(m, 0)` through
/// `(0, m)`, `(−m, 0)` and `(0, −m)` (counter-clockwise from +X towards +Z).
fn octahedron_ring_point(m: i64, t: i64) -> (i64, i64) {
    if m == 0 {
        return (0, 0);
    }
    let (quadrant, r) = (t / m, t % m);
    match quadrant {
        0 => (m - r, r),
        1 => (-r, m - r),
        2 => (r - m, -r),
        _ => (r, r - m),
    }
}

/// An [`octahedral_sphere`] of `radius` [m] whose triangle count `8 · n²` is
/// the closest to `target_faces`: off by at most about `1/n` (within 1 % from
/// about 80 000 faces up; 1 000 000 gives 1 002 528 with n = 354).
pub fn sphere_with_faces(radius: f64, target_faces: usize) -> TriMesh {
    let divisions = ((target_faces as f64 / 8.0).sqrt().round() as u32).max(1);
    octahedral_sphere(radius, divisions)
}

// ---------------------------------------------------------------------------
// Boxes, planes, cylinders
// ---------------------------------------------------------------------------

/// An axis-aligned box with edge lengths `size` [m] centred at `center` [m]:
/// 8 vertices, 12 triangles, closed.
pub fn box_mesh(size: DVec3, center: DVec3) -> TriMesh {
    let half = 0.5 * size;
    // Vertex `i` has bit 0 → +X, bit 1 → +Y, bit 2 → +Z.
    let positions = (0..8)
        .map(|i| {
            let corner = DVec3::new(
                if i & 1 != 0 { 1.0 } else { -1.0 },
                if i & 2 != 0 { 1.0 } else { -1.0 },
                if i & 4 != 0 { 1.0 } else { -1.0 },
            );
            center + corner * half
        })
        .collect();
    // Each face as a quad counter-clockwise seen from outside.
    let faces: [[u32; 4]; 6] = [
        [1, 3, 7, 5], // +X
        [0, 4, 6, 2], // −X
        [2, 6, 7, 3], // +Y
        [0, 1, 5, 4], // −Y
        [4, 5, 7, 6], // +Z
        [0, 2, 3, 1], // −Z
    ];
    let triangles = faces
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    TriMesh::new(positions, triangles)
}

/// An open rectangle of `size_x` × `size_z` [m] centred at `center` [m], facing
/// `normal` (2 triangles, wound counter-clockwise seen from the `normal` side).
///
/// With `normal = +Y` it spans X and Z; any other normal gives a tilted plane:
/// the rectangle is turned by the shortest rotation taking +Y to `normal`.
pub fn plane(size_x: f64, size_z: f64, center: DVec3, normal: DVec3) -> TriMesh {
    let rotation = DQuat::from_rotation_arc(DVec3::Y, normal.normalize());
    let (hx, hz) = (0.5 * size_x, 0.5 * size_z);
    let positions = [(-hx, -hz), (hx, -hz), (hx, hz), (-hx, hz)]
        .iter()
        .map(|&(x, z)| center + rotation * DVec3::new(x, 0.0, z))
        .collect();
    // (−x, −z) → (−x, +z) → (+x, +z) turns counter-clockwise seen from +Y.
    TriMesh::new(positions, vec![[0, 3, 2], [0, 2, 1]])
}

/// A closed cylinder of `radius` [m] and `height` [m] standing on y = 0 around
/// the Y axis: `segments` sides, flat caps as fans, `4 · segments` triangles.
pub fn cylinder(radius: f64, height: f64, segments: u32) -> TriMesh {
    assert!(segments >= 3, "cylinder needs at least 3 segments");
    let mut positions = Vec::with_capacity(2 * segments as usize + 2);
    for y in [0.0, height] {
        for i in 0..segments {
            let (sin_phi, cos_phi) = (TAU * f64::from(i) / f64::from(segments)).sin_cos();
            positions.push(DVec3::new(radius * cos_phi, y, radius * sin_phi));
        }
    }
    let (bottom_center, top_center) = (2 * segments, 2 * segments + 1);
    positions.push(DVec3::ZERO);
    positions.push(DVec3::new(0.0, height, 0.0));
    let mut triangles = Vec::with_capacity(4 * segments as usize);
    for i in 0..segments {
        let j = (i + 1) % segments;
        let (b0, b1, t0, t1) = (i, j, segments + i, segments + j);
        triangles.push([b0, t1, b1]);
        triangles.push([b0, t0, t1]);
        triangles.push([bottom_center, b0, b1]);
        triangles.push([top_center, t1, t0]);
    }
    TriMesh::new(positions, triangles)
}

// ---------------------------------------------------------------------------
// Girth of a horizontal cross-section
// ---------------------------------------------------------------------------

/// Tape-measure girth [m] of `mesh` at height `y` [m]: the perimeter of the
/// convex hull of the mesh's cross-section with the plane at `y`.
///
/// A tape passed around a body bridges hollows (between the breasts, along
/// the spine), which is why the hull is measured rather than the section
/// itself; for a convex section the two are the same. Vertices exactly at `y`
/// count as above the plane. Returns 0 when the plane misses the mesh. If the
/// plane cuts several separate loops, the hull spans all of them.
pub fn girth_at(mesh: &TriMesh, y: f64) -> f64 {
    let mut points = Vec::new();
    for triangle in &mesh.triangles {
        let corners = triangle.map(|i| mesh.positions[i as usize]);
        let above = corners.map(|p| p.y >= y);
        if above[0] == above[1] && above[1] == above[2] {
            continue;
        }
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            if above[a] != above[b] {
                let (pa, pb) = (corners[a], corners[b]);
                let crossing = pa + (pb - pa) * ((y - pa.y) / (pb.y - pa.y));
                points.push(DVec2::new(crossing.x, crossing.z));
            }
        }
    }
    convex_hull_perimeter(points)
}

/// Perimeter [m] of the convex hull of `points` (Andrew's monotone chain).
fn convex_hull_perimeter(mut points: Vec<DVec2>) -> f64 {
    points.sort_by(|p, q| p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y)));
    points.dedup();
    if points.len() < 2 {
        return 0.0;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * points.len());
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(points.iter())
        } else {
            Box::new(points.iter().rev())
        };
        for &p in ordered {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop(); // the chain's last point starts the other chain
    }
    (0..hull.len())
        .map(|i| (hull[(i + 1) % hull.len()] - hull[i]).length())
        .sum()
}

// ---------------------------------------------------------------------------
// Dress form
// ---------------------------------------------------------------------------

/// Standard women's sizes for [`DressFormMeasurements::standard`] (EU / German
/// size numbers, 168 cm stature).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StandardSize {
    Eu34,
    Eu36,
    Eu38,
    Eu40,
    Eu42,
    Eu44,
    Eu46,
}

impl StandardSize {
    /// Every size, smallest first.
    pub const ALL: [StandardSize; 7] = [
        StandardSize::Eu34,
        StandardSize::Eu36,
        StandardSize::Eu38,
        StandardSize::Eu40,
        StandardSize::Eu42,
        StandardSize::Eu44,
        StandardSize::Eu46,
    ];

    /// The size number on the label (34, 36, …, 46).
    pub fn eu_number(self) -> u32 {
        34 + 2 * self.steps_above_34()
    }

    fn steps_above_34(self) -> u32 {
        match self {
            StandardSize::Eu34 => 0,
            StandardSize::Eu36 => 1,
            StandardSize::Eu38 => 2,
            StandardSize::Eu40 => 3,
            StandardSize::Eu42 => 4,
            StandardSize::Eu44 => 5,
            StandardSize::Eu46 => 6,
        }
    }
}

/// Body measurements a [`dress_form`] is built to. Girths are horizontal
/// tape-measure girths (EN 13402-1 definitions); all values in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DressFormMeasurements {
    /// Bust girth [m]: horizontal, over the bust points.
    pub bust_girth_m: f64,
    /// Waist girth [m]: horizontal, at the natural waist (narrowest part).
    pub waist_girth_m: f64,
    /// Hip girth [m]: horizontal, at the fullest part of the buttocks.
    pub hip_girth_m: f64,
    /// Neck girth [m], at the base of the neck.
    pub neck_girth_m: f64,
    /// Back length [m]: nape (7th cervical vertebra) to waist, taken here as
    /// the vertical drop (a tape laid along the back reads ~1 cm more).
    pub back_length_m: f64,
    /// Shoulder width [m]: straight distance between the two shoulder points
    /// (acromions). Widened a little if the chest below is wider.
    pub shoulder_width_m: f64,
    /// Vertical distance from the waist down to the hip line [m].
    pub waist_to_hip_m: f64,
    /// Vertical distance from the hip line down to the flat base [m] (the
    /// form stops at the top of the thighs).
    pub hip_to_base_m: f64,
    /// Height of the waist above the floor [m]; places the form as if worn by
    /// a standing person (the form's base is then at
    /// `waist_height_m − waist_to_hip_m − hip_to_base_m`).
    pub waist_height_m: f64,
}

impl DressFormMeasurements {
    /// Measurements of a standard size for a woman of 168 cm.
    ///
    /// Bust / waist / hip follow the common German/EU size chart (DOB system,
    /// the basis of the EU numbers): 4 cm steps from EU 34 = 80 / 64 / 88 cm,
    /// so EU 38 = 88 / 72 / 96 cm; 4 cm is also the bust interval EN 13402-3
    /// uses in this range. Neck girth (32.5 cm + 0.75 cm per size), shoulder
    /// width (35.5 cm + 0.5 cm), back length (40.5 cm + 0.25 cm) and
    /// waist-to-hip depth (20 cm + 0.2 cm) are typical values of such charts
    /// at 168 cm, not taken from one table; the waist is 104 cm above the
    /// floor and the form ends 10 cm below the hip line.
    pub fn standard(size: StandardSize) -> DressFormMeasurements {
        let k = f64::from(size.steps_above_34());
        DressFormMeasurements {
            bust_girth_m: 0.80 + 0.04 * k,
            waist_girth_m: 0.64 + 0.04 * k,
            hip_girth_m: 0.88 + 0.04 * k,
            neck_girth_m: 0.325 + 0.0075 * k,
            back_length_m: 0.405 + 0.0025 * k,
            shoulder_width_m: 0.355 + 0.005 * k,
            waist_to_hip_m: 0.20 + 0.002 * k,
            hip_to_base_m: 0.10,
            waist_height_m: 1.04,
        }
    }

    /// Heights [m] of the levels the form is built from.
    pub fn landmarks(&self) -> DressFormLandmarks {
        let waist_y = self.waist_height_m;
        let nape_y = waist_y + self.back_length_m;
        let hip_y = waist_y - self.waist_to_hip_m;
        DressFormLandmarks {
            base_y: hip_y - self.hip_to_base_m,
            hip_y,
            waist_y,
            underbust_y: waist_y + 0.30 * self.back_length_m,
            bust_y: waist_y + 0.45 * self.back_length_m,
            armpit_y: waist_y + 0.62 * self.back_length_m,
            shoulder_y: nape_y - 0.045,
            nape_y,
            neck_top_y: nape_y + NECK_STUB_M,
        }
    }
}

impl Default for DressFormMeasurements {
    /// EU 38 (bust 88 cm, waist 72 cm, hip 96 cm).
    fn default() -> Self {
        DressFormMeasurements::standard(StandardSize::Eu38)
    }
}

/// Heights [m] above the floor of a dress form's levels; every one is a ring
/// of the mesh, so [`girth_at`] there measures that ring exactly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DressFormLandmarks {
    /// Flat bottom (top of the thighs).
    pub base_y: f64,
    /// Hip line: girth = hip girth.
    pub hip_y: f64,
    /// Natural waist: girth = waist girth.
    pub waist_y: f64,
    /// Under the breasts: 30 % of the back length above the waist.
    pub underbust_y: f64,
    /// Bust line: girth = bust girth, 45 % of the back length above the waist.
    pub bust_y: f64,
    /// Armpit level (arm plates of the form): 62 % of the back length above
    /// the waist.
    pub armpit_y: f64,
    /// Shoulder points: 4.5 cm below the nape.
    pub shoulder_y: f64,
    /// Nape (base of the neck at the back).
    pub nape_y: f64,
    /// Flat top of the neck stub.
    pub neck_top_y: f64,
}

/// Height of the neck stub above the nape [m].
const NECK_STUB_M: f64 = 0.08;

/// One horizontal section of the form, drawn in polar form around
/// `(0, center_z)`: a superellipse `|x/a|^p + |z/d|^p = 1` with its own depth
/// and exponent in front (z > 0) and behind, deepened at the centre front
/// and back by `mid_depth · sin⁴φ`, plus radial lobes for the bust and the
/// shoulder blades; then scaled so the tape-measure girth is `girth`.
#[derive(Clone, Copy, Debug)]
struct Section {
    /// Height above the floor [m].
    y: f64,
    /// Half-width of the superellipse along X [m].
    half_width: f64,
    /// Depth of the superellipse in front of the centre [m].
    front_depth: f64,
    /// Depth of the superellipse behind the centre [m].
    back_depth: f64,
    /// Superellipse exponent of the front half (2: ellipse; higher: flatter).
    front_exponent: f64,
    /// Superellipse exponent of the back half.
    back_exponent: f64,
    /// Z of the section's centre [m].
    center_z: f64,
    /// Extra depth at the centre front and back [m], nothing at the sides:
    /// makes the shoulder-level sections deep in the middle, thin at the tips.
    mid_depth: f64,
    /// Height of each of the two bust lobes [m].
    bust: f64,
    /// Height of each of the two shoulder-blade lobes [m].
    blades: f64,
    /// Tape-measure girth [m] the outline is scaled to.
    girth: f64,
}

/// Number of interpolated fields of a [`Section`].
const FIELDS: usize = 11;

/// Bust lobes: centred 38° either side of the centre front (bust points about
/// 18 cm apart on EU 38), angular width 0.42 rad.
const BUST_LOBE_OFFSET: f64 = 0.66;
const BUST_LOBE_WIDTH: f64 = 0.42;
/// Shoulder-blade lobes: 35° either side of the centre back.
const BLADE_LOBE_OFFSET: f64 = 0.61;
const BLADE_LOBE_WIDTH: f64 = 0.45;

impl Section {
    /// A plain elliptical section with everything else zero; keys start here.
    const PLAIN: Section = Section {
        y: 0.0,
        half_width: 0.0,
        front_depth: 0.0,
        back_depth: 0.0,
        front_exponent: 2.0,
        back_exponent: 2.0,
        center_z: 0.0,
        mid_depth: 0.0,
        bust: 0.0,
        blades: 0.0,
        girth: f64::NAN,
    };

    fn to_fields(self) -> [f64; FIELDS] {
        [
            self.y,
            self.half_width,
            self.front_depth,
            self.back_depth,
            self.front_exponent,
            self.back_exponent,
            self.center_z,
            self.mid_depth,
            self.bust,
            self.blades,
            self.girth,
        ]
    }

    fn from_fields(f: [f64; FIELDS]) -> Section {
        Section {
            y: f[0],
            half_width: f[1],
            front_depth: f[2],
            back_depth: f[3],
            front_exponent: f[4],
            back_exponent: f[5],
            center_z: f[6],
            mid_depth: f[7],
            bust: f[8],
            blades: f[9],
            girth: f[10],
        }
    }

    /// Distance [m] from the section's centre to its outline at angle `phi`
    /// (from +X towards +Z, so the front is `phi = π/2`), before scaling.
    fn radius(&self, phi: f64) -> f64 {
        let (sin_phi, cos_phi) = phi.sin_cos();
        let (depth, exponent) = if sin_phi >= 0.0 {
            (self.front_depth, self.front_exponent)
        } else {
            (self.back_depth, self.back_exponent)
        };
        let superellipse = ((cos_phi / self.half_width).abs().powf(exponent)
            + (sin_phi / depth).abs().powf(exponent))
        .powf(-1.0 / exponent);
        // Gaussian lobes in angle.
        let lobe = |centre: f64, width: f64| {
            let d = (phi - centre + PI).rem_euclid(TAU) - PI;
            (-(d / width).powi(2)).exp()
        };
        let bust = lobe(FRAC_PI_2 - BUST_LOBE_OFFSET, BUST_LOBE_WIDTH)
            + lobe(FRAC_PI_2 + BUST_LOBE_OFFSET, BUST_LOBE_WIDTH);
        let blades = lobe(1.5 * PI - BLADE_LOBE_OFFSET, BLADE_LOBE_WIDTH)
            + lobe(1.5 * PI + BLADE_LOBE_OFFSET, BLADE_LOBE_WIDTH);
        superellipse + self.mid_depth * sin_phi.powi(4) + self.bust * bust + self.blades * blades
    }

    /// Tape-measure girth [m] of the unscaled outline of `segments` points.
    fn unscaled_girth(&self, segments: usize) -> f64 {
        convex_hull_perimeter(self.outline_scaled_by(1.0, segments))
    }

    /// Factor taking the unscaled outline of `segments` points to `girth`.
    fn scale(&self, segments: usize) -> f64 {
        self.girth / self.unscaled_girth(segments)
    }

    /// This section with its dimensions multiplied by its scale for an outline
    /// of `segments` points (so the scale becomes 1).
    fn scaled(&self, segments: usize) -> Section {
        let s = self.scale(segments);
        Section {
            half_width: s * self.half_width,
            front_depth: s * self.front_depth,
            back_depth: s * self.back_depth,
            mid_depth: s * self.mid_depth,
            bust: s * self.bust,
            blades: s * self.blades,
            ..*self
        }
    }

    /// The section's outline as `segments` points (x, z) [m], scaled so its
    /// convex-hull perimeter is `girth`.
    fn outline(&self, segments: usize) -> Vec<DVec2> {
        self.outline_scaled_by(self.scale(segments), segments)
    }

    fn outline_scaled_by(&self, scale: f64, segments: usize) -> Vec<DVec2> {
        (0..segments)
            .map(|i| {
                let phi = TAU * i as f64 / segments as f64;
                let r = scale * self.radius(phi);
                DVec2::new(r * phi.cos(), self.center_z + r * phi.sin())
            })
            .collect()
    }
}

/// A keyframe of the loft: a section, and the tape-measure girth [m] it must
/// have, if any (none: the section is sized directly, and its girth is that
/// of its unscaled outline).
struct Key {
    section: Section,
    girth: Option<f64>,
}

/// Points per outline when keyframes are designed (not the mesh's count).
const DESIGN_SEGMENTS: usize = 256;

/// The keyframe sections from the base up to the top of the neck stub.
fn dress_form_keys(m: &DressFormMeasurements) -> Vec<Key> {
    let l = m.landmarks();
    let underbust_girth = (0.855 * m.bust_girth_m).max(m.waist_girth_m + 0.02);
    let chest_girth = 0.96 * m.bust_girth_m;
    let high_hip_girth = m.waist_girth_m + 0.68 * (m.hip_girth_m - m.waist_girth_m);
    let base_girth = 0.955 * m.hip_girth_m;
    let neck_radius = m.neck_girth_m / TAU;
    let half_shoulder = 0.5 * m.shoulder_width_m;
    // Depths above the arm plates grow with the bust (reference 88 cm).
    let depth_factor = m.bust_girth_m / 0.88;

    // A girth-controlled key: half-width, front and back depth as fractions
    // of the girth (only their ratios matter: the section is scaled to it).
    let sized = |y: f64, girth: f64, [width, front, back]: [f64; 3], shape: Section| Key {
        section: Section {
            y,
            half_width: width * girth,
            front_depth: front * girth,
            back_depth: back * girth,
            girth,
            ..shape
        },
        girth: Some(girth),
    };
    // A key sized directly [m].
    let direct = |y: f64, [width, front, back]: [f64; 3], shape: Section| Key {
        section: Section {
            y,
            half_width: width,
            front_depth: front,
            back_depth: back,
            ..shape
        },
        girth: None,
    };
    let exponents = |front_exponent: f64, back_exponent: f64| Section {
        front_exponent,
        back_exponent,
        ..Section::PLAIN
    };

    // Rounded edges on the base and the neck top: a ring inset by this much
    // [m] at the flat face, a full-size ring just inside.
    let base_bevel = 0.006;
    let neck_bevel = 0.005;
    let base_shape = exponents(2.3, 2.3);
    let base_ratios = [0.180, 0.112, 0.135];

    let underbust = sized(
        l.underbust_y,
        underbust_girth,
        [0.187, 0.127, 0.133],
        Section {
            bust: 0.008 * underbust_girth,
            blades: 0.002 * underbust_girth,
            ..exponents(2.2, 3.0)
        },
    );
    let chest = sized(
        l.armpit_y,
        chest_girth,
        [0.183, 0.118, 0.124],
        Section {
            bust: 0.012 * chest_girth,
            blades: 0.010 * chest_girth,
            ..exponents(2.4, 3.0)
        },
    );
    // The bust line: the sides and back continue those of the underbust and
    // the chest; the bust lobes are grown until the girth is the bust girth,
    // so the extra girth is all in front.
    let bust = {
        let (below, above) = (
            underbust.section.scaled(DESIGN_SEGMENTS),
            chest.section.scaled(DESIGN_SEGMENTS),
        );
        let mean = |f: fn(&Section) -> f64| 0.5 * (f(&below) + f(&above));
        let mut section = Section {
            y: l.bust_y,
            half_width: mean(|s| s.half_width),
            front_depth: mean(|s| s.front_depth),
            back_depth: mean(|s| s.back_depth),
            blades: mean(|s| s.blades),
            girth: m.bust_girth_m,
            ..exponents(2.3, 3.0)
        };
        // The girth grows monotonically with the lobes: bisect.
        let (mut low, mut high) = (0.0, 0.5 * m.bust_girth_m);
        for _ in 0..60 {
            section.bust = 0.5 * (low + high);
            if section.unscaled_girth(DESIGN_SEGMENTS) < m.bust_girth_m {
                low = section.bust;
            } else {
                high = section.bust;
            }
        }
        Key {
            section,
            girth: Some(m.bust_girth_m),
        }
    };

    let chest_half_width = chest.section.scaled(DESIGN_SEGMENTS).half_width;
    let upper_chest_width = (half_shoulder - 0.018).max(chest_half_width + 0.004);
    let shoulder_ball_width = (half_shoulder - 0.004).max(upper_chest_width + 0.008);
    let shoulder_width = half_shoulder.max(shoulder_ball_width + 0.003);
    let roof_width = neck_radius + 0.55 * (shoulder_width - neck_radius);
    let shoulder = |center_z: f64, mid_depth: f64, blades: f64| Section {
        center_z,
        mid_depth: mid_depth * depth_factor,
        blades,
        ..Section::PLAIN
    };
    let neck_ratios = [0.168, 0.155, 0.155];
    let neck_shape = Section {
        center_z: -0.015,
        ..Section::PLAIN
    };

    vec![
        sized(
            l.base_y,
            base_girth - TAU * base_bevel,
            base_ratios,
            base_shape,
        ),
        sized(l.base_y + base_bevel, base_girth, base_ratios, base_shape),
        sized(
            l.hip_y,
            m.hip_girth_m,
            [0.185, 0.110, 0.140],
            exponents(2.3, 2.4),
        ),
        sized(
            l.hip_y + 0.5 * m.waist_to_hip_m,
            high_hip_girth,
            [0.181, 0.113, 0.130],
            exponents(2.3, 2.6),
        ),
        sized(
            l.waist_y,
            m.waist_girth_m,
            [0.180, 0.132, 0.125],
            exponents(2.2, 2.8),
        ),
        underbust,
        bust,
        chest,
        direct(
            l.nape_y - 0.095,
            [
                upper_chest_width,
                0.088 * depth_factor,
                0.090 * depth_factor,
            ],
            shoulder(0.0, 0.0, 0.006),
        ),
        direct(
            l.nape_y - 0.065,
            [
                shoulder_ball_width,
                0.070 * depth_factor,
                0.074 * depth_factor,
            ],
            shoulder(-0.002, 0.010, 0.003),
        ),
        direct(
            l.shoulder_y,
            [shoulder_width, 0.058 * depth_factor, 0.062 * depth_factor],
            shoulder(-0.004, 0.018, 0.0),
        ),
        direct(
            l.nape_y - 0.022,
            [roof_width, 0.052 * depth_factor, 0.056 * depth_factor],
            shoulder(-0.006, 0.018, 0.0),
        ),
        direct(
            l.nape_y + 0.002,
            [
                neck_radius + 0.028,
                neck_radius + 0.010,
                neck_radius + 0.016,
            ],
            shoulder(-0.008, 0.0, 0.0),
        ),
        sized(l.nape_y + 0.03, m.neck_girth_m, neck_ratios, neck_shape),
        sized(
            l.neck_top_y - neck_bevel,
            m.neck_girth_m,
            neck_ratios,
            neck_shape,
        ),
        sized(
            l.neck_top_y,
            m.neck_girth_m - TAU * neck_bevel,
            neck_ratios,
            neck_shape,
        ),
    ]
}

/// Monotone piecewise-cubic Hermite interpolation of vector keyframes at the
/// knots 0, 1, …, K−1 (Fritsch–Butland slopes: the harmonic mean of the
/// neighbouring secants, zero at a local extremum). Each field stays between
/// its keyframe values, so heights keep increasing and nothing overshoots.
struct Loft {
    keys: Vec<[f64; FIELDS]>,
    slopes: Vec<[f64; FIELDS]>,
    /// Points per section outline.
    segments: usize,
}

impl Loft {
    fn new(keys: Vec<[f64; FIELDS]>, segments: usize) -> Loft {
        let n = keys.len();
        let secant = |k: usize, f: usize| keys[k + 1][f] - keys[k][f];
        let slopes = (0..n)
            .map(|k| {
                std::array::from_fn(|f| {
                    if k == 0 {
                        secant(0, f)
                    } else if k == n - 1 {
                        secant(n - 2, f)
                    } else {
                        let (d0, d1) = (secant(k - 1, f), secant(k, f));
                        if d0 * d1 > 0.0 {
                            2.0 * d0 * d1 / (d0 + d1)
                        } else {
                            0.0
                        }
                    }
                })
            })
            .collect();
        Loft {
            keys,
            slopes,
            segments,
        }
    }

    fn section(&self, u: f64) -> Section {
        Section::from_fields(self.eval(u))
    }

    fn eval(&self, u: f64) -> [f64; FIELDS] {
        let k = (u.floor() as usize).min(self.keys.len() - 2);
        let t = u - k as f64;
        if t == 0.0 {
            return self.keys[k];
        }
        if t == 1.0 {
            return self.keys[k + 1];
        }
        let (t2, t3) = (t * t, t * t * t);
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        let mut out = [0.0; FIELDS];
        for (f, value) in out.iter_mut().enumerate() {
            *value = h00 * self.keys[k][f]
                + h10 * self.slopes[k][f]
                + h01 * self.keys[k + 1][f]
                + h11 * self.slopes[k + 1][f];
        }
        out
    }

    /// A point of the side silhouette (height, half-width, mean half-depth)
    /// [m], whose arc length spaces the rings.
    fn silhouette(&self, u: f64) -> DVec3 {
        let s = self.section(u);
        let scale = s.scale(self.segments);
        DVec3::new(
            s.y,
            scale * s.half_width,
            scale * 0.5 * (s.front_depth + s.back_depth),
        )
    }
}

/// Samples per keyframe interval for arc lengths.
const ARC_SAMPLES: usize = 64;

/// A closed, watertight dress form (tailor's torso) built to `measurements`,
/// with a triangle count as close as the layout allows to `target_faces`
/// (within 1 % from a few thousand faces up; 4 800 gives exactly 4 800).
///
/// Front is +Z, +Y up, the flat base at
/// [`DressFormLandmarks::base_y`] (0.74 m for EU 38) and the neck stub capped
/// 8 cm above the nape. The surface is a loft of `rings` horizontal sections
/// of `segments` vertices (a multiple of 4, so centre front, back and sides
/// are vertices) with a fan cap at each end: `2 · segments · rings`
/// triangles.
///
/// Sections (see [`DressFormLandmarks`] for the heights) are superellipses
/// with separate front and back depths and exponents — rounder in front,
/// flatter behind (exponent up to 3) — plus two Gaussian bust lobes 38° either
/// side of the centre front and two shoulder-blade lobes 35° either side of
/// the centre back (lobes about 4–5 cm high at the bust line on EU 38).
/// Every ring is scaled so its tape-measure girth
/// (convex-hull perimeter of its polygon, as [`girth_at`] measures) is the
/// girth wanted there. Those are given at keyframes from the base to the arm
/// plates: base (95.5 % of hip), hip, high hip (halfway to the waist), waist,
/// underbust (85.5 % of bust), bust and chest at the armpits (96 % of bust).
/// The bust-line section takes its width and back from the mean of the
/// underbust and chest sections and its bust lobes are grown until it has
/// the bust girth, so the bust's extra girth is all in front;
/// the neck stub has the neck girth. Above the arm plates the keyframe
/// sections are sized directly: widening to the shoulder points (half the
/// shoulder width out, 4.5 cm below the nape), then narrowing over a sloped,
/// rounded shoulder line (about 22°) into the neck. Between keyframes every
/// parameter, girth included, is interpolated by monotone cubics (C¹, no
/// overshoot, so the waist is the narrowest and the hip line the fullest
/// level), and the rings are spread evenly along the silhouette's arc
/// length, every keyframe being a ring. Base and neck top are bevelled by
/// 6 mm and 5 mm.
pub fn dress_form(measurements: &DressFormMeasurements, target_faces: usize) -> TriMesh {
    let keys = dress_form_keys(measurements);
    let key_count = keys.len();

    // Layout from a fine reference outline: the loft's arc length and the
    // mean section perimeter set the segments/rings aspect.
    let reference = build_loft(&keys, DESIGN_SEGMENTS);
    let mut interval_length = vec![0.0; key_count - 1];
    let mut mean_perimeter = 0.0;
    for (k, length) in interval_length.iter_mut().enumerate() {
        let mut previous = reference.silhouette(k as f64);
        for s in 1..=ARC_SAMPLES {
            let u = k as f64 + s as f64 / ARC_SAMPLES as f64;
            let point = reference.silhouette(u);
            let step = (point - previous).length();
            // Ramanujan's ellipse perimeter for the (half-width, half-depth).
            let (a, b) = (point.y, point.z);
            let perimeter = PI * (3.0 * (a + b) - ((3.0 * a + b) * (a + 3.0 * b)).sqrt());
            mean_perimeter += perimeter * step;
            *length += step;
            previous = point;
        }
    }
    let total_length: f64 = interval_length.iter().sum();
    mean_perimeter /= total_length;
    let (segments, rings) = choose_layout(target_faces, key_count, total_length, mean_perimeter);

    let loft = build_loft(&keys, segments);
    let ring_params = ring_parameters(&loft, &interval_length, rings);
    let mut positions = Vec::with_capacity(segments * rings + 2);
    for &u in &ring_params {
        let section = loft.section(u);
        positions.extend(
            section
                .outline(segments)
                .into_iter()
                .map(|p| DVec3::new(p.x, section.y, p.y)),
        );
    }
    let first = loft.section(0.0);
    let last = loft.section((key_count - 1) as f64);
    let (bottom_center, top_center) = (positions.len() as u32, positions.len() as u32 + 1);
    positions.push(DVec3::new(0.0, first.y, first.center_z));
    positions.push(DVec3::new(0.0, last.y, last.center_z));

    let vertex = |ring: usize, i: usize| (ring * segments + i % segments) as u32;
    let mut triangles = Vec::with_capacity(2 * segments * rings);
    for i in 0..segments {
        triangles.push([bottom_center, vertex(0, i), vertex(0, i + 1)]);
    }
    for ring in 0..rings - 1 {
        for i in 0..segments {
            let (l0, l1) = (vertex(ring, i), vertex(ring, i + 1));
            let (u0, u1) = (vertex(ring + 1, i), vertex(ring + 1, i + 1));
            triangles.push([l0, u1, l1]);
            triangles.push([l0, u0, u1]);
        }
    }
    for i in 0..segments {
        triangles.push([top_center, vertex(rings - 1, i + 1), vertex(rings - 1, i)]);
    }
    TriMesh::new(positions, triangles)
}

/// The loft through `keys` with outlines of `segments` points; a key sized
/// directly gets the girth of its unscaled outline, so it is not rescaled.
fn build_loft(keys: &[Key], segments: usize) -> Loft {
    Loft::new(
        keys.iter()
            .map(|key| {
                let mut section = key.section;
                section.girth = match key.girth {
                    Some(girth) => girth,
                    None => section.unscaled_girth(segments),
                };
                section.to_fields()
            })
            .collect(),
        segments,
    )
}

/// Segments per ring (a multiple of 4) and ring count for `2 · segments ·
/// rings ≈ target_faces`: the count error, plus a small penalty when quads
/// are far from square (ring spacing against edge length along a ring).
fn choose_layout(
    target_faces: usize,
    min_rings: usize,
    length: f64,
    mean_perimeter: f64,
) -> (usize, usize) {
    let target = target_faces.max(8 * 3 * min_rings) as f64;
    let mut best = (f64::INFINITY, 12, min_rings);
    let mut quarter = 3;
    while 8 * quarter * min_rings <= target as usize {
        let segments = 4 * quarter;
        let rings = ((target / (2.0 * segments as f64)).round() as usize).max(min_rings);
        let error = ((2 * segments * rings) as f64 - target).abs() / target;
        let aspect = (length / (rings - 1) as f64) / (mean_perimeter / segments as f64);
        let cost = error + 0.02 * aspect.ln().abs();
        if cost < best.0 {
            best = (cost, segments, rings);
        }
        quarter += 1;
    }
    (best.1, best.2)
}

/// Loft parameters of `rings` rings: one at every keyframe, the rest shared
/// among the intervals by arc length (largest remainder) and spaced evenly in
/// arc length inside each.
fn ring_parameters(loft: &Loft, interval_length: &[f64], rings: usize) -> Vec<f64> {
    let intervals = interval_length.len();
    let total: f64 = interval_length.iter().sum();
    let gaps_total = rings - 1;
    let ideal: Vec<f64> = interval_length
        .iter()
        .map(|l| l / total * gaps_total as f64)
        .collect();
    let mut gaps: Vec<usize> = ideal.iter().map(|&g| (g.floor() as usize).max(1)).collect();
    // Hand out (or take back) gaps where the rounding was worst.
    loop {
        let assigned: usize = gaps.iter().sum();
        if assigned == gaps_total {
            break;
        }
        if assigned < gaps_total {
            let k = (0..intervals)
                .max_by(|&a, &b| {
                    (ideal[a] - gaps[a] as f64).total_cmp(&(ideal[b] - gaps[b] as f64))
                })
                .expect("at least one interval");
            gaps[k] += 1;
        } else {
            let k = (0..intervals)
                .filter(|&k| gaps[k] > 1)
                .min_by(|&a, &b| {
                    (ideal[a] - gaps[a] as f64).total_cmp(&(ideal[b] - gaps[b] as f64))
                })
                .expect("rings >= keyframes");
            gaps[k] -= 1;
        }
    }

    let mut params = Vec::with_capacity(rings);
    for (k, &gap_count) in gaps.iter().enumerate() {
        // Cumulative arc length over the interval, then invert it.
        let mut cumulative = Vec::with_capacity(ARC_SAMPLES + 1);
        cumulative.push(0.0);
        let mut previous = loft.silhouette(k as f64);
        for s in 1..=ARC_SAMPLES {
            let point = loft.silhouette(k as f64 + s as f64 / ARC_SAMPLES as f64);
            cumulative.push(cumulative[s - 1] + (point - previous).length());
            previous = point;
        }
        let length = cumulative[ARC_SAMPLES];
        params.push(k as f64);
        for g in 1..gap_count {
            let wanted = length * g as f64 / gap_count as f64;
            let s = cumulative
                .partition_point(|&c| c < wanted)
                .clamp(1, ARC_SAMPLES);
            let (c0, c1) = (cumulative[s - 1], cumulative[s]);
            let fraction = if c1 > c0 {
                (wanted - c0) / (c1 - c0)
            } else {
                0.0
            };
            params.push(k as f64 + (s as f64 - 1.0 + fraction) / ARC_SAMPLES as f64);
        }
    }
    params.push(intervals as f64);
    params
}
