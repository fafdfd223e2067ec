//! Sewing patterns: panels bounded by curved edges, and the stitches that join
//! them. No I/O: the readers in muslin-formats (GarmentCode JSON, SVG,
//! DXF-AAMA) build these types; assembly samples them into [`Contour`]s.
//!
//! Every length is in metres, in the panel's own (u, v) plane. An edge runs
//! from `start` to `end`; a panel's edges form a closed loop
//! (`edges[i].end == edges[i + 1].start`, the last edge ending where the first
//! starts).
//!
//! Sampling (method.md stage 1, "particles lie on the contour itself"): each
//! edge gives the points from its start (inclusive) to its end (exclusive),
//! evenly spread by arc length, at most the particle spacing apart along the
//! curve. Joining the edges' samples in order gives the closed outline;
//! [`Panel::edge_ranges`] says which of its points came from which edge, so a
//! seam can pair the particles of its two edges.

use std::collections::BTreeMap;
use std::fmt;
use std::ops::Range;

use glam::DVec2;

use crate::piece::{Contour, Placement};

/// How far an edge's end may be from the next edge's start and still count as
/// the same point [m] (0.1 µm: readers snap shared corners, so real gaps are
/// far larger).
pub const CLOSURE_TOLERANCE: f64 = 1e-7;

/// The shape of an edge between its two end points. Control points and
/// centres are absolute positions in the panel plane [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Curve {
    Straight,
    /// Quadratic Bézier: B(t) = (1−t)² S + 2t(1−t) C + t² E.
    Quadratic {
        control: DVec2,
    },
    /// Cubic Bézier: B(t) = (1−t)³ S + 3t(1−t)² C1 + 3t²(1−t) C2 + t³ E.
    Cubic {
        control1: DVec2,
        control2: DVec2,
    },
    /// Circular arc about `center` [m] of `radius` [m], turning by `sweep`
    /// [rad] from the start (positive: counter-clockwise in the (u, v) plane).
    /// The start angle is that of `start − center`.
    Arc {
        center: DVec2,
        radius: f64,
        sweep: f64,
    },
}

/// One edge of a panel outline [m, panel plane].
#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    pub start: DVec2,
    pub end: DVec2,
    pub curve: Curve,
    /// A name for the edge: the format's own (GarmentCode `label`), or a
    /// stable `<panel>:<index>` where the format has none (SVG, DXF).
    pub label: Option<String>,
}

/// Gauss–Legendre nodes and weights on [0, 1], 5 points (exact for
/// polynomials of degree ≤ 9).
const GAUSS5: [(f64, f64); 5] = [
    (0.046_910_077_030_668, 0.118_463_442_528_095),
    (0.230_765_344_947_158, 0.239_314_335_249_683),
    (0.5, 0.284_444_444_444_444),
    (0.769_234_655_052_842, 0.239_314_335_249_683),
    (0.953_089_922_969_332, 0.118_463_442_528_095),
];

impl Edge {
    pub fn straight(start: DVec2, end: DVec2) -> Edge {
        Edge {
            start,
            end,
            curve: Curve::Straight,
            label: None,
        }
    }

    pub fn with_curve(start: DVec2, end: DVec2, curve: Curve) -> Edge {
        Edge {
            start,
            end,
            curve,
            label: None,
        }
    }

    /// The point at curve parameter `t` ∈ [0, 1] [m]. `t = 0` and `t = 1` give
    /// `start` and `end` exactly.
    pub fn point(&self, t: f64) -> DVec2 {
        if t <= 0.0 {
            return self.start;
        }
        if t >= 1.0 {
            return self.end;
        }
        let (s, e) = (self.start, self.end);
        match self.curve {
            // s + (e − s) t keeps a coordinate the two ends share exact.
            Curve::Straight => s + (e - s) * t,
            Curve::Quadratic { control } => {
                let u = 1.0 - t;
                s * (u * u) + control * (2.0 * t * u) + e * (t * t)
            }
            Curve::Cubic { control1, control2 } => {
                let u = 1.0 - t;
                s * (u * u * u)
                    + control1 * (3.0 * t * u * u)
                    + control2 * (3.0 * t * t * u)
                    + e * (t * t * t)
            }
            Curve::Arc {
                center,
                radius,
                sweep,
            } => {
                let a0 = (s - center).to_angle();
                center + DVec2::from_angle(a0 + sweep * t) * radius
            }
        }
    }

    /// dB/dt at `t` [m per unit parameter].
    pub fn derivative(&self, t: f64) -> DVec2 {
        let (s, e) = (self.start, self.end);
        match self.curve {
            Curve::Straight => e - s,
            Curve::Quadratic { control } => {
                (control - s) * (2.0 * (1.0 - t)) + (e - control) * (2.0 * t)
            }
            Curve::Cubic { control1, control2 } => {
                let u = 1.0 - t;
                (control1 - s) * (3.0 * u * u)
                    + (control2 - control1) * (6.0 * u * t)
                    + (e - control2) * (3.0 * t * t)
            }
            Curve::Arc {
                center,
                radius,
                sweep,
            } => {
                let a = (s - center).to_angle() + sweep * t;
                DVec2::from_angle(a).perp() * (radius * sweep)
            }
        }
    }

    /// Arc length of the parameter interval [a, b] by 5-point Gauss–Legendre.
    fn length_gauss(&self, a: f64, b: f64) -> f64 {
        GAUSS5
            .iter()
            .map(|&(x, w)| w * self.derivative(a + (b - a) * x).length())
            .sum::<f64>()
            * (b - a)
    }

    /// Breakpoints `(t, s)` of the parameter with the arc length `s` [m] up
    /// to `t`, from (0, 0) to (1, length), refined until each interval's
    /// Gauss–Legendre length agrees with that of its two halves to 1e-12
    /// relative to the control polygon's length (at least 1e-12 m).
    ///
    /// Relative, not absolute: with a control point 1e200 m away an absolute
    /// tolerance was never met and the table grew to 2²⁷ intervals (found by
    /// fuzzing, tests/malformed.rs).
    fn length_table(&self) -> Vec<(f64, f64)> {
        const INITIAL: usize = 8;
        const MAX_DEPTH: u32 = 16;
        let polygon = match self.curve {
            Curve::Quadratic { control } => {
                (control - self.start).length() + (self.end - control).length()
            }
            Curve::Cubic { control1, control2 } => {
                (control1 - self.start).length()
                    + (control2 - control1).length()
                    + (self.end - control2).length()
            }
            _ => (self.end - self.start).length(),
        };
        let tolerance = if polygon.is_finite() {
            (1e-12 * polygon).max(1e-12)
        } else {
            f64::INFINITY
        };
        let refine_to = |edge: &Edge, a: f64, b: f64, whole: f64, out: &mut Vec<(f64, f64)>| {
            refine(edge, a, b, whole, 0, tolerance, out)
        };
        fn refine(
            edge: &Edge,
            a: f64,
            b: f64,
            whole: f64,
            depth: u32,
            tolerance: f64,
            out: &mut Vec<(f64, f64)>,
        ) {
            let mid = 0.5 * (a + b);
            let (left, right) = (edge.length_gauss(a, mid), edge.length_gauss(mid, b));
            let error = (left + right - whole).abs();
            if depth >= MAX_DEPTH || error.is_nan() || error <= tolerance {
                let s0 = out.last().map_or(0.0, |p| p.1);
                out.push((mid, s0 + left));
                out.push((b, s0 + left + right));
            } else {
                refine(edge, a, mid, left, depth + 1, tolerance, out);
                refine(edge, mid, b, right, depth + 1, tolerance, out);
            }
        }
        let mut table = vec![(0.0, 0.0)];
        for k in 0..INITIAL {
            let (a, b) = (k as f64 / INITIAL as f64, (k + 1) as f64 / INITIAL as f64);
            refine_to(self, a, b, self.length_gauss(a, b), &mut table);
        }
        table
    }

    /// Length along the curve [m]: exact for straight edges and arcs,
    /// adaptive Gauss–Legendre quadrature of |B'(t)| for Béziers (error below
    /// 1e-12 m per refined interval).
    pub fn length(&self) -> f64 {
        match self.curve {
            Curve::Straight => (self.end - self.start).length(),
            Curve::Arc { radius, sweep, .. } => radius * sweep.abs(),
            _ => self.length_table().last().map_or(0.0, |p| p.1),
        }
    }

    /// How many points [`Edge::sample`] gives at `spacing` [m]: the fewest
    /// whose arc-length gaps are at most `spacing`, and at least one.
    pub fn sample_count(&self, spacing: f64) -> usize {
        segment_count(self.length(), spacing)
    }

    /// Points from the start (inclusive) to the end (exclusive), at most
    /// `spacing` [m] apart along the curve, evenly spread by arc length.
    pub fn sample(&self, spacing: f64) -> Vec<DVec2> {
        self.sample_n(self.sample_count(spacing))
    }

    /// `count` points from the start (inclusive) to the end (exclusive),
    /// evenly spread by arc length (`count` ≥ 1; 0 is taken as 1). Seams use
    /// this to give two edges the same number of particles.
    pub fn sample_n(&self, count: usize) -> Vec<DVec2> {
        let count = count.max(1);
        match self.curve {
            // Uniform in the parameter is uniform in arc length.
            Curve::Straight | Curve::Arc { .. } => (0..count)
                .map(|k| self.point(k as f64 / count as f64))
                .collect(),
            _ => {
                let table = self.length_table();
                let total = table.last().map_or(0.0, |p| p.1);
                (0..count)
                    .map(|k| {
                        let s = total * k as f64 / count as f64;
                        self.point(parameter_at_length(self, &table, s))
                    })
                    .collect()
            }
        }
    }

    /// The same curve, run from end to start.
    pub fn reversed(&self) -> Edge {
        let curve = match self.curve {
            Curve::Straight => Curve::Straight,
            Curve::Quadratic { control } => Curve::Quadratic { control },
            Curve::Cubic { control1, control2 } => Curve::Cubic {
                control1: control2,
                control2: control1,
            },
            Curve::Arc {
                center,
                radius,
                sweep,
            } => Curve::Arc {
                center,
                radius,
                sweep: -sweep,
            },
        };
        Edge {
            start: self.end,
            end: self.start,
            curve,
            label: self.label.clone(),
        }
    }

    /// ∫ (u dv − v du) / 2 along the edge [m²]: summed over a closed loop,
    /// the loop's signed area (Green's theorem).
    fn area_term(&self) -> f64 {
        const PIECES: usize = 16;
        let mut sum = 0.0;
        for k in 0..PIECES {
            let (a, b) = (k as f64 / PIECES as f64, (k + 1) as f64 / PIECES as f64);
            for &(x, w) in &GAUSS5 {
                let t = a + (b - a) * x;
                sum += w * (b - a) * self.point_unclamped(t).perp_dot(self.derivative(t));
            }
        }
        0.5 * sum
    }

    /// Like [`Edge::point`] but without snapping to the ends (for quadrature,
    /// where the curve formula must be used throughout).
    fn point_unclamped(&self, t: f64) -> DVec2 {
        match self.curve {
            Curve::Arc {
                center,
                radius,
                sweep,
            } => center + DVec2::from_angle((self.start - center).to_angle() + sweep * t) * radius,
            _ => self.point(t),
        }
    }

    fn is_finite(&self) -> bool {
        let curve_ok = match self.curve {
            Curve::Straight => true,
            Curve::Quadratic { control } => control.is_finite(),
            Curve::Cubic { control1, control2 } => control1.is_finite() && control2.is_finite(),
            Curve::Arc {
                center,
                radius,
                sweep,
            } => center.is_finite() && radius.is_finite() && sweep.is_finite(),
        };
        self.start.is_finite() && self.end.is_finite() && curve_ok
    }
}

/// Segments of at most `spacing` along a length (≥ 1). A length that is a
/// whole number of spacings up to rounding gives exactly that number.
fn segment_count(length: f64, spacing: f64) -> usize {
    if !(spacing > 0.0 && spacing.is_finite() && length.is_finite()) {
        return 1;
    }
    ((length / spacing) * (1.0 - 1e-12)).ceil().max(1.0) as usize
}

/// The parameter t where the arc length from the start is `s` [m], by a
/// safeguarded Newton iteration inside the table interval holding `s`.
fn parameter_at_length(edge: &Edge, table: &[(f64, f64)], s: f64) -> f64 {
    let i = table
        .partition_point(|p| p.1 <= s)
        .clamp(1, table.len() - 1);
    let ((ta, sa), (tb, sb)) = (table[i - 1], table[i]);
    if sb <= sa {
        return ta;
    }
    let target = s - sa;
    let (mut lo, mut hi) = (ta, tb);
    let mut t = ta + (tb - ta) * (target / (sb - sa));
    for _ in 0..50 {
        let f = edge.length_gauss(ta, t) - target;
        if f.abs() <= 1e-13 {
            break;
        }
        if f > 0.0 {
            hi = t;
        } else {
            lo = t;
        }
        let speed = edge.derivative(t).length();
        let newton = t - f / speed;
        t = if speed > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    t
}

/// A notch: a short cut into the seam allowance marking where seams match.
#[derive(Clone, Debug, PartialEq)]
pub struct Notch {
    /// Position on the outline [m].
    pub position: DVec2,
    /// Index of the outline edge it lies on, if it lies on one.
    pub edge: Option<usize>,
    /// Depth [m] (0 when the format gives none).
    pub depth: f64,
    /// Width [m] (0 = a slit).
    pub width: f64,
}

/// One pattern piece: a closed outline of edges, optional holes, and what the
/// format says about where it goes.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub name: String,
    /// The format's category, e.g. GarmentCode's `body`, `arm`, `leg`.
    pub label: Option<String>,
    /// The outline, a closed loop in drawing order.
    pub edges: Vec<Edge>,
    /// Closed loops cut out of the panel (e.g. a fish-eye dart drawn as an
    /// outline inside the piece, a DXF internal cutout).
    pub holes: Vec<Vec<Edge>>,
    /// Where the format puts the panel in 3D (GarmentCode), in metres:
    /// a point p of the plane goes to `rotation * (p.u, p.v, 0) + position`.
    pub placement: Option<Placement>,
    pub notches: Vec<Notch>,
    /// The grain line (warp direction), start and end [m].
    pub grain_line: Option<[DVec2; 2]>,
    /// Fold (mirror) lines, start and end [m]: the piece is cut on the fold.
    pub fold_lines: Vec<[DVec2; 2]>,
    /// The format's other piece attributes, as `(key, value)` text
    /// (DXF `Quantity`, `Category`, `Size`…).
    pub attributes: Vec<(String, String)>,
}

impl Panel {
    /// A `width` × `height` [m] rectangle of four straight edges, from the
    /// bottom side (from the origin along +u) counter-clockwise.
    pub fn rectangle(name: impl Into<String>, width: f64, height: f64) -> Panel {
        let p = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
            .map(|(x, y)| DVec2::new(x, y));
        Panel::new(
            name,
            (0..4)
                .map(|i| Edge::straight(p[i], p[(i + 1) % 4]))
                .collect(),
        )
    }

    pub fn new(name: impl Into<String>, edges: Vec<Edge>) -> Panel {
        Panel {
            name: name.into(),
            label: None,
            edges,
            holes: Vec::new(),
            placement: None,
            notches: Vec::new(),
            grain_line: None,
            fold_lines: Vec::new(),
            attributes: Vec::new(),
        }
    }

    /// Rings of edges: the outline first, then the holes.
    fn rings(&self) -> impl Iterator<Item = &Vec<Edge>> {
        std::iter::once(&self.edges).chain(self.holes.iter())
    }

    /// The closed outline sampled at `spacing` [m] (see the module doc), with
    /// the holes sampled the same way.
    pub fn contour(&self, spacing: f64) -> Contour {
        let sample_ring = |ring: &Vec<Edge>| -> Vec<DVec2> {
            ring.iter().flat_map(|e| e.sample(spacing)).collect()
        };
        Contour {
            outer: sample_ring(&self.edges),
            holes: self.holes.iter().map(sample_ring).collect(),
        }
    }

    /// For each outline edge, the indices of `contour(spacing).outer` that
    /// it gave. Edge i's end point is the first point of range i + 1 (for the
    /// last edge, point 0).
    pub fn edge_ranges(&self, spacing: f64) -> Vec<Range<usize>> {
        ring_ranges(&self.edges, spacing)
    }

    /// Like [`Panel::edge_ranges`], for each hole of `contour(spacing)`.
    pub fn hole_edge_ranges(&self, spacing: f64) -> Vec<Vec<Range<usize>>> {
        self.holes.iter().map(|h| ring_ranges(h, spacing)).collect()
    }

    /// Signed area of the outline [m²], positive when counter-clockwise,
    /// exact up to quadrature error (curves included).
    pub fn signed_area(&self) -> f64 {
        self.edges.iter().map(Edge::area_term).sum()
    }

    /// Area of the piece [m²]: outline minus holes.
    pub fn area(&self) -> f64 {
        let holes: f64 = self
            .holes
            .iter()
            .map(|h| h.iter().map(Edge::area_term).sum::<f64>().abs())
            .sum();
        self.signed_area().abs() - holes
    }

    /// Length of the outline [m].
    pub fn perimeter(&self) -> f64 {
        self.edges.iter().map(Edge::length).sum()
    }

    /// True when the outline runs counter-clockwise in the (u, v) plane.
    pub fn is_counter_clockwise(&self) -> bool {
        self.signed_area() > 0.0
    }

    /// The mirror image of this panel (the other piece of a "cut 2" pair),
    /// named `name`: reflected across the vertical line through the middle
    /// of its bounding box, the outline run backwards so it keeps its
    /// winding (the reflection's right side is the right side of the
    /// other half of the garment). Edge `i` of the copy is the mirror of
    /// edge `i` of this panel, labelled `<name>:<i>`, so the copy lists its
    /// edges in the reverse of the original's order. Holes, notches, the
    /// grain and fold lines are mirrored too.
    pub fn mirrored(&self, name: impl Into<String>) -> Panel {
        let name = name.into();
        let (lo, hi) = self.bounds();
        let axis_u = 0.5 * (lo.x + hi.x);
        let m = |p: DVec2| DVec2::new(2.0 * axis_u - p.x, p.y);
        let ring = |edges: &[Edge], label: &dyn Fn(usize) -> Option<String>| -> Vec<Edge> {
            (0..edges.len())
                .rev()
                .map(|i| {
                    let mut e = mirror_edge(&edges[i], &m).reversed();
                    e.label = label(i);
                    e
                })
                .collect()
        };
        let mut out = self.clone();
        out.edges = ring(&self.edges, &|i| Some(format!("{name}:{i}")));
        out.holes = self
            .holes
            .iter()
            .enumerate()
            .map(|(h, hole)| ring(hole, &|i| Some(format!("{name}:hole{h}:{i}"))))
            .collect();
        for n in &mut out.notches {
            n.position = m(n.position);
            n.edge = n.edge.map(|e| self.edges.len() - 1 - e);
        }
        out.grain_line = self.grain_line.map(|[a, b]| [m(a), m(b)]);
        out.fold_lines = self.fold_lines.iter().map(|&[a, b]| [m(a), m(b)]).collect();
        out.placement = None;
        out.name = name;
        out
    }

    /// This panel unfolded about outline edge `fold` (a piece cut on the
    /// fold, drafted as a half), which must be straight: the half and its
    /// mirror image across the fold line, joined there. The half's edges
    /// keep their labels (`<panel>:<i>` where they had none); the mirrored
    /// edges are labelled `<label>m` (`penelope.front:3m`); the fold edge
    /// itself is gone and kept in `fold_lines`. The outline starts at the
    /// edge after the fold and keeps its winding.
    pub fn unfolded(&self, fold: usize) -> Result<Panel, String> {
        let n = self.edges.len();
        let Some(f) = self.edges.get(fold) else {
            return Err(format!(
                "panel '{}' has {n} edges (0 to {}), edge {fold} does not exist",
                self.name,
                n.saturating_sub(1)
            ));
        };
        if f.curve != Curve::Straight && !edge_is_straight(f) {
            return Err(format!(
                "panel '{}': edge {fold} is curved; a fold line must be straight",
                self.name
            ));
        }
        let (a, b) = (f.start, f.end);
        let d = b - a;
        if d.length_squared() <= 0.0 {
            return Err(format!("panel '{}': edge {fold} has no length", self.name));
        }
        let dir = d.normalize();
        let m = |p: DVec2| {
            let r = p - a;
            a + dir * (2.0 * r.dot(dir)) - r
        };
        let label = |i: usize| {
            self.edges[i]
                .label
                .clone()
                .unwrap_or_else(|| format!("{}:{i}", self.name))
        };
        let mut edges = Vec::with_capacity(2 * n - 2);
        // The half, from the fold's end round to its start.
        for k in 1..n {
            let i = (fold + k) % n;
            let mut e = self.edges[i].clone();
            e.label = Some(label(i));
            edges.push(e);
        }
        // Its mirror image, run backwards from the fold's start to its end.
        for k in (1..n).rev() {
            let i = (fold + k) % n;
            let mut e = mirror_edge(&self.edges[i], &m).reversed();
            e.label = Some(format!("{}m", label(i)));
            edges.push(e);
        }
        let mut out = self.clone();
        out.edges = edges;
        let holes: Vec<Vec<Edge>> = self
            .holes
            .iter()
            .map(|hole| {
                hole.iter()
                    .rev()
                    .map(|e| mirror_edge(e, &m).reversed())
                    .collect()
            })
            .collect();
        out.holes.extend(holes);
        let notches: Vec<Notch> = self
            .notches
            .iter()
            .map(|n| Notch {
                position: m(n.position),
                edge: None,
                ..n.clone()
            })
            .collect();
        for n in &mut out.notches {
            n.edge = None;
        }
        out.notches.extend(notches);
        out.fold_lines.push([a, b]);
        Ok(out)
    }

    /// Bounding box of the outline's end and control points [m].
    pub fn bounds(&self) -> (DVec2, DVec2) {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for e in &self.edges {
            for k in 0..=8 {
                let p = e.point(k as f64 / 8.0);
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        (lo, hi)
    }

    /// Checks the outline and holes are non-empty, finite and closed.
    pub fn validate(&self) -> Result<(), PatternError> {
        for (ring_index, ring) in self.rings().enumerate() {
            let hole = ring_index.checked_sub(1);
            if ring.is_empty() {
                return Err(PatternError::EmptyOutline {
                    panel: self.name.clone(),
                    hole,
                });
            }
            if let Some(edge) = ring.iter().position(|e| !e.is_finite()) {
                return Err(PatternError::NotFinite {
                    panel: self.name.clone(),
                    hole,
                    edge,
                });
            }
            for (i, e) in ring.iter().enumerate() {
                let next = &ring[(i + 1) % ring.len()];
                let gap = (e.end - next.start).length();
                if gap > CLOSURE_TOLERANCE {
                    return Err(PatternError::OpenOutline {
                        panel: self.name.clone(),
                        hole,
                        edge: i,
                        next: (i + 1) % ring.len(),
                        end: e.end,
                        next_start: next.start,
                        gap,
                    });
                }
            }
        }
        Ok(())
    }
}

/// `e` reflected by `m` (an affine reflection), running the same way.
fn mirror_edge(e: &Edge, m: &dyn Fn(DVec2) -> DVec2) -> Edge {
    let curve = match e.curve {
        Curve::Straight => Curve::Straight,
        Curve::Quadratic { control } => Curve::Quadratic {
            control: m(control),
        },
        Curve::Cubic { control1, control2 } => Curve::Cubic {
            control1: m(control1),
            control2: m(control2),
        },
        Curve::Arc {
            center,
            radius,
            sweep,
        } => Curve::Arc {
            center: m(center),
            radius,
            sweep: -sweep,
        },
    };
    Edge {
        start: m(e.start),
        end: m(e.end),
        curve,
        label: e.label.clone(),
    }
}

/// A Bézier whose control points lie on its chord (within 1 µm) is straight.
fn edge_is_straight(e: &Edge) -> bool {
    let d = e.end - e.start;
    let len = d.length();
    if len <= 0.0 {
        return false;
    }
    let off = |p: DVec2| (p - e.start).perp_dot(d).abs() / len;
    match e.curve {
        Curve::Straight => true,
        Curve::Quadratic { control } => off(control) < 1e-6,
        Curve::Cubic { control1, control2 } => off(control1) < 1e-6 && off(control2) < 1e-6,
        Curve::Arc { .. } => false,
    }
}

fn ring_ranges(ring: &[Edge], spacing: f64) -> Vec<Range<usize>> {
    let mut start = 0;
    ring.iter()
        .map(|e| {
            let n = e.sample_count(spacing);
            start += n;
            start - n..start
        })
        .collect()
}

/// One edge of one panel: indices into [`Pattern::panels`] and
/// [`Panel::edges`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EdgeRef {
    pub panel: usize,
    pub edge: usize,
}

/// Two edges to be sewn together.
///
/// Orientation (GarmentCode's convention): by default the edges meet
/// reversed, the end of `a` at the start of `b` (right side to right side, as
/// two panels of one consistently wound garment meet). With `right_wrong`
/// the start of `a` meets the start of `b`.
#[derive(Clone, Debug, PartialEq)]
pub struct Stitch {
    pub name: String,
    pub a: EdgeRef,
    pub b: EdgeRef,
    pub right_wrong: bool,
}

impl Stitch {
    /// Edge `a.1` of panel `a.0` to edge `b.1` of panel `b.0`, meeting
    /// reversed (not `right_wrong`).
    pub fn new(name: impl Into<String>, a: (usize, usize), b: (usize, usize)) -> Stitch {
        let at = |(panel, edge)| EdgeRef { panel, edge };
        Stitch {
            name: name.into(),
            a: at(a),
            b: at(b),
            right_wrong: false,
        }
    }
}

/// What a reader skipped, by kind, with counts: e.g.
/// `"layer 8 internal lines" → 3`, `"open paths" → 2`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct IgnoredCounts(BTreeMap<String, usize>);

impl IgnoredCounts {
    pub fn add(&mut self, what: impl Into<String>, count: usize) {
        if count > 0 {
            *self.0.entry(what.into()).or_default() += count;
        }
    }

    /// How many of `what` were skipped (0 when none).
    pub fn get(&self, what: &str) -> usize {
        self.0.get(what).copied().unwrap_or(0)
    }

    pub fn total(&self) -> usize {
        self.0.values().sum()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn iter(&self) -> impl Iterator<Item = (&str, usize)> {
        self.0.iter().map(|(k, v)| (k.as_str(), *v))
    }
}

impl fmt::Display for IgnoredCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (what, count)) in self.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            write!(f, "{count} {what}")?;
        }
        Ok(())
    }
}

/// A sewing pattern: what a pattern file describes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Pattern {
    pub name: String,
    pub panels: Vec<Panel>,
    pub stitches: Vec<Stitch>,
    /// Content the reader skipped, counted by kind.
    pub ignored: IgnoredCounts,
    /// Things the reader assumed or doubted (e.g. "no unit given, assumed
    /// mm"), for the user to see.
    pub warnings: Vec<String>,
}

/// Why a pattern is unusable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PatternError {
    #[error("stitch '{stitch}' refers to panel {panel}, but the pattern has {panel_count} panels")]
    MissingPanel {
        stitch: String,
        panel: usize,
        panel_count: usize,
    },
    #[error(
        "stitch '{stitch}' refers to edge {edge} of panel '{panel}', which has {edge_count} edges"
    )]
    MissingEdge {
        stitch: String,
        panel: String,
        edge: usize,
        edge_count: usize,
    },
    #[error("stitch '{stitch}' sews edge {edge} of panel '{panel}' to itself")]
    SelfStitch {
        stitch: String,
        panel: String,
        edge: usize,
    },
    #[error("stitch '{stitch}' has no edges on one of its sides")]
    EmptySeam { stitch: String },
    #[error("edge {edge} of panel '{panel}' is in two stitches, '{first}' and '{second}'")]
    EdgeStitchedTwice {
        panel: String,
        edge: usize,
        first: String,
        second: String,
    },
    #[error("panel '{panel}'{}: outline has no edges", HoleSuffix(*.hole))]
    EmptyOutline { panel: String, hole: Option<usize> },
    #[error("panel '{panel}'{}: edge {edge} has a coordinate that is not a finite number", HoleSuffix(*.hole))]
    NotFinite {
        panel: String,
        hole: Option<usize>,
        edge: usize,
    },
    #[error(
        "panel '{panel}'{}: outline is open: edge {edge} ends at ({:.4}, {:.4}) m but edge {next} starts at ({:.4}, {:.4}) m, a gap of {:.3} mm",
        HoleSuffix(*.hole), .end.x, .end.y, .next_start.x, .next_start.y, .gap * 1e3
    )]
    OpenOutline {
        panel: String,
        hole: Option<usize>,
        edge: usize,
        next: usize,
        end: DVec2,
        next_start: DVec2,
        /// [m]
        gap: f64,
    },
}

struct HoleSuffix(Option<usize>);

impl fmt::Display for HoleSuffix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(h) => write!(f, " hole {h}"),
            None => Ok(()),
        }
    }
}

impl Pattern {
    /// Index of the panel called `name`.
    pub fn panel_index(&self, name: &str) -> Option<usize> {
        self.panels.iter().position(|p| p.name == name)
    }

    pub fn edge(&self, at: EdgeRef) -> Option<&Edge> {
        self.panels.get(at.panel)?.edges.get(at.edge)
    }

    /// Sum of the panels' areas [m²].
    pub fn total_area(&self) -> f64 {
        self.panels.iter().map(Panel::area).sum()
    }

    /// Checks every panel is closed and every stitch joins two existing,
    /// distinct edges, each edge in at most one stitch.
    pub fn validate(&self) -> Result<(), PatternError> {
        for panel in &self.panels {
            panel.validate()?;
        }
        let mut used: BTreeMap<EdgeRef, &str> = BTreeMap::new();
        for stitch in &self.stitches {
            for at in [stitch.a, stitch.b] {
                let panel =
                    self.panels
                        .get(at.panel)
                        .ok_or_else(|| PatternError::MissingPanel {
                            stitch: stitch.name.clone(),
                            panel: at.panel,
                            panel_count: self.panels.len(),
                        })?;
                if at.edge >= panel.edges.len() {
                    return Err(PatternError::MissingEdge {
                        stitch: stitch.name.clone(),
                        panel: panel.name.clone(),
                        edge: at.edge,
                        edge_count: panel.edges.len(),
                    });
                }
            }
            if stitch.a == stitch.b {
                return Err(PatternError::SelfStitch {
                    stitch: stitch.name.clone(),
                    panel: self.panels[stitch.a.panel].name.clone(),
                    edge: stitch.a.edge,
                });
            }
            for at in [stitch.a, stitch.b] {
                if let Some(first) = used.insert(at, &stitch.name) {
                    return Err(PatternError::EdgeStitchedTwice {
                        panel: self.panels[at.panel].name.clone(),
                        edge: at.edge,
                        first: first.to_string(),
                        second: stitch.name.clone(),
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn quarter_arc(radius: f64) -> Edge {
        Edge::with_curve(
            DVec2::new(radius, 0.0),
            DVec2::new(0.0, radius),
            Curve::Arc {
                center: DVec2::ZERO,
                radius,
                sweep: FRAC_PI_2,
            },
        )
    }

    #[test]
    fn quarter_circle_arc_length_and_points() {
        let e = quarter_arc(0.3);
        assert!((e.length() - 0.3 * FRAC_PI_2).abs() < 1e-15);
        assert!((e.point(0.5) - DVec2::splat(0.3 / 2f64.sqrt())).length() < 1e-15);
        // Arc length by quadrature agrees with the closed form.
        assert!((e.length_gauss(0.0, 1.0) - 0.3 * FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn quadratic_length_matches_closed_form() {
        // Parabola v = u² on u ∈ [0, 1]: S = (0,0), C = (0.5, 0), E = (1, 1).
        // Length = ∫₀¹ √(1 + 4u²) du = √5/2 + asinh(2)/4.
        let e = Edge::with_curve(
            DVec2::ZERO,
            DVec2::new(1.0, 1.0),
            Curve::Quadratic {
                control: DVec2::new(0.5, 0.0),
            },
        );
        let exact = 5f64.sqrt() / 2.0 + 2f64.asinh() / 4.0;
        assert!((e.length() - exact).abs() < 1e-11, "{}", e.length() - exact);
    }

    #[test]
    fn cubic_length_matches_closed_forms() {
        // Collinear, evenly spaced controls: a straight cubic of length 1.
        let line = Edge::with_curve(
            DVec2::ZERO,
            DVec2::new(1.0, 0.0),
            Curve::Cubic {
                control1: DVec2::new(1.0 / 3.0, 0.0),
                control2: DVec2::new(2.0 / 3.0, 0.0),
            },
        );
        assert!((line.length() - 1.0).abs() < 1e-13);
        // The standard cubic approximation of a quarter circle
        // (k = 4/3 (√2 − 1)) is within 0.03 % of the arc's length π/2.
        let k = 4.0 / 3.0 * (2f64.sqrt() - 1.0);
        let quarter = Edge::with_curve(
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 1.0),
            Curve::Cubic {
                control1: DVec2::new(1.0, k),
                control2: DVec2::new(k, 1.0),
            },
        );
        assert!((quarter.length() / FRAC_PI_2 - 1.0).abs() < 3e-4);
        // A cubic with a cusp still integrates: (0,0) (1,1) (0,1) (1,0).
        let cusp = Edge::with_curve(
            DVec2::ZERO,
            DVec2::new(1.0, 0.0),
            Curve::Cubic {
                control1: DVec2::new(1.0, 1.0),
                control2: DVec2::new(0.0, 1.0),
            },
        );
        let dense: f64 = (0..100_000)
            .map(|k| (cusp.point((k + 1) as f64 / 1e5) - cusp.point(k as f64 / 1e5)).length())
            .sum();
        assert!((cusp.length() - dense).abs() < 1e-8);
    }

    #[test]
    fn samples_are_at_most_one_spacing_apart_and_even() {
        let edges = [
            quarter_arc(0.25),
            Edge::straight(DVec2::ZERO, DVec2::new(0.1, 0.0)),
            Edge::with_curve(
                DVec2::ZERO,
                DVec2::new(0.4, 0.0),
                Curve::Cubic {
                    control1: DVec2::new(0.0, 0.3),
                    control2: DVec2::new(0.4, -0.2),
                },
            ),
        ];
        for e in &edges {
            for spacing in [0.01, 0.0137, 0.05] {
                let n = e.sample_count(spacing);
                let mut pts = e.sample(spacing);
                assert_eq!(pts.len(), n);
                assert_eq!(pts[0], e.start);
                pts.push(e.end);
                // Along the curve each gap is length / n ≤ spacing; the
                // chord is no longer than the arc between the samples.
                let step = e.length() / n as f64;
                assert!(step <= spacing * (1.0 + 1e-12));
                assert!(n == 1 || e.length() / (n - 1) as f64 > spacing);
                for w in pts.windows(2) {
                    let chord = (w[1] - w[0]).length();
                    assert!(chord <= step + 1e-12, "chord {chord} > step {step}");
                    assert!(chord > 0.9 * step, "chord {chord} ≪ step {step}");
                }
            }
        }
        // A whole number of spacings gives exactly that many points.
        assert_eq!(edges[1].sample_count(0.01), 10);
        assert_eq!(edges[1].sample(0.01)[3], DVec2::new(0.1 * 0.3, 0.0));
    }

    fn square_with_arc() -> Panel {
        // A 1 m square whose top edge bulges outwards as a half circle.
        let (a, b, c, d) = (
            DVec2::ZERO,
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        );
        Panel::new(
            "square",
            vec![
                Edge::straight(a, b),
                Edge::straight(b, c),
                Edge::with_curve(
                    c,
                    d,
                    Curve::Arc {
                        center: DVec2::new(0.5, 1.0),
                        radius: 0.5,
                        sweep: PI,
                    },
                ),
                Edge::straight(d, a),
            ],
        )
    }

    #[test]
    fn panel_contour_ranges_and_area() {
        let p = square_with_arc();
        p.validate().unwrap();
        assert!(p.is_counter_clockwise());
        let exact = 1.0 + PI * 0.25 / 2.0;
        assert!((p.area() - exact).abs() < 1e-12, "{}", p.area() - exact);
        let contour = p.contour(0.05);
        contour.validate().unwrap();
        let ranges = p.edge_ranges(0.05);
        assert_eq!(ranges.len(), 4);
        assert_eq!(ranges[0], 0..20);
        assert_eq!(ranges[3].end, contour.outer.len());
        for (edge, r) in p.edges.iter().zip(&ranges) {
            assert_eq!(contour.outer[r.start], edge.start);
        }
        // The polygon's area approaches the curved one.
        assert!((Contour::signed_area(&contour.outer) - exact).abs() < 2e-3);
    }

    #[test]
    fn open_outline_is_named_with_its_gap() {
        let mut p = square_with_arc();
        p.edges[1].end.y = 0.998;
        let err = p.validate().unwrap_err();
        let text = err.to_string();
        assert!(text.contains("panel 'square'"), "{text}");
        assert!(text.contains("edge 1 ends"), "{text}");
        assert!(text.contains("2.000 mm"), "{text}");
    }

    #[test]
    fn stitches_must_name_existing_distinct_edges() {
        let mut pattern = Pattern {
            name: "t".into(),
            panels: vec![square_with_arc(), square_with_arc()],
            ..Pattern::default()
        };
        pattern.panels[1].name = "other".into();
        let stitch = Stitch::new;
        pattern.stitches = vec![stitch("side", (0, 1), (1, 3))];
        pattern.validate().unwrap();
        pattern.stitches.push(stitch("bad", (0, 0), (2, 0)));
        let text = pattern.validate().unwrap_err().to_string();
        assert!(text.contains("'bad'") && text.contains("panel 2"), "{text}");
        pattern.stitches[1] = stitch("bad", (0, 0), (1, 7));
        let text = pattern.validate().unwrap_err().to_string();
        assert!(text.contains("edge 7 of panel 'other'"), "{text}");
        pattern.stitches[1] = stitch("again", (0, 0), (1, 3));
        let text = pattern.validate().unwrap_err().to_string();
        assert!(text.contains("'side' and 'again'"), "{text}");
    }

    #[test]
    fn reversed_edge_traces_the_same_points() {
        for e in [
            quarter_arc(1.0),
            Edge::with_curve(
                DVec2::ZERO,
                DVec2::new(1.0, 0.0),
                Curve::Cubic {
                    control1: DVec2::new(0.2, 0.5),
                    control2: DVec2::new(0.9, -0.3),
                },
            ),
        ] {
            let r = e.reversed();
            for k in 0..=10 {
                let t = k as f64 / 10.0;
                assert!((e.point(t) - r.point(1.0 - t)).length() < 1e-14);
            }
        }
    }

    /// A 0.2 × 0.3 m half with a quarter-circle corner, its fold on edge 0
    /// (the u = 0 side), counter-clockwise.
    fn half_panel() -> Panel {
        let p = [
            DVec2::new(0.0, 0.3),
            DVec2::new(0.0, 0.0),
            DVec2::new(0.2, 0.0),
            DVec2::new(0.2, 0.2),
            DVec2::new(0.1, 0.3),
        ];
        let mut edges: Vec<Edge> = (0..4).map(|i| Edge::straight(p[i], p[i + 1])).collect();
        edges.push(Edge::with_curve(
            p[4],
            p[0],
            Curve::Quadratic {
                control: DVec2::new(0.05, 0.32),
            },
        ));
        edges[3].curve = Curve::Arc {
            center: DVec2::new(0.1, 0.2),
            radius: 0.1,
            sweep: FRAC_PI_2,
        };
        Panel::new("half", edges)
    }

    #[test]
    fn unfolding_doubles_the_panel_and_keeps_it_closed_and_wound() {
        let half = half_panel();
        half.validate().unwrap();
        assert!(half.is_counter_clockwise());
        let full = half.unfolded(0).unwrap();
        full.validate().unwrap();
        assert!(full.is_counter_clockwise());
        assert_eq!(full.edges.len(), 2 * half.edges.len() - 2);
        assert!((full.area() - 2.0 * half.area()).abs() < 1e-9);
        let labels: Vec<&str> = full
            .edges
            .iter()
            .map(|e| e.label.as_deref().unwrap())
            .collect();
        assert_eq!(
            labels,
            ["half:1", "half:2", "half:3", "half:4", "half:4m", "half:3m", "half:2m", "half:1m"]
        );
        // Mirrored edges have the lengths of their originals.
        for i in 1..5 {
            let m = full
                .edges
                .iter()
                .find(|e| e.label.as_deref() == Some(&format!("half:{i}m")));
            assert!((m.unwrap().length() - half.edges[i].length()).abs() < 1e-12);
        }
        assert_eq!(full.fold_lines.len(), 1);
        assert!(half.unfolded(4).is_err(), "a curved fold");
        assert!(half.unfolded(9).is_err());
    }

    #[test]
    fn a_mirrored_copy_keeps_area_winding_and_edge_names() {
        let half = half_panel();
        let copy = half.mirrored("copy");
        copy.validate().unwrap();
        assert!(copy.is_counter_clockwise());
        assert!((copy.area() - half.area()).abs() < 1e-12);
        assert_eq!(copy.name, "copy");
        for (j, e) in copy.edges.iter().enumerate() {
            let i = half.edges.len() - 1 - j;
            assert_eq!(e.label.as_deref(), Some(format!("copy:{i}").as_str()));
            assert!((e.length() - half.edges[i].length()).abs() < 1e-12);
        }
        // Reflected across the middle of the bounding box.
        let (lo, hi) = half.bounds();
        let (clo, chi) = copy.bounds();
        assert!((lo - clo).length() < 1e-12 && (hi - chi).length() < 1e-12);
    }
}
