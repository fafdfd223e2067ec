//! Basic blocks drafted from dress-form measurements: the built-in garment
//! of `muslin demo`, a sleeveless dress of a bodice and a skirt joined at
//! the waist, made with no external files.
//!
//! Four panels (bodice front and back, skirt front and back), drafted flat
//! in metres with the centre front (or back) on v's axis and the waist at
//! v = 0, u to the wearer's left on the front (so the panels are seen from
//! outside). Girths get wearing ease, split evenly between front and back:
//! bust + 6 cm, waist + 4 cm, hip + 4 cm; the skirt flares 6 cm per side
//! from the hip to the hem. No darts: the bodice's fit over the bust shows
//! in the fit report as strain.
//!
//! Seams (GarmentCode's rule, [`crate::assembly`]): shoulders, bodice sides,
//! skirt sides (two edges each: waist to hip, hip to hem) and the waist
//! seams joining bodice and skirt. Placement is the pattern's own, as a
//! garment CAD's arrangement points: fronts flat in front of the form, backs
//! behind it (turned half a turn about the vertical), `clearance` [m] off
//! the form's bounding box, raised 3 cm so the garment settles onto the
//! shoulders.

use crate::mesh::TriMesh;
use crate::pattern::{Curve, Edge, Panel, Pattern, Stitch};
use crate::piece::Placement;
use crate::shapes::DressFormMeasurements;
use glam::{DQuat, DVec2, DVec3};

/// Options of the dress [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DressOptions {
    /// Skirt length from the waist [m].
    pub skirt_length: f64,
    /// Front neckline depth below the neck points [m].
    pub front_neck_drop: f64,
    /// Back neckline depth below the neck points [m].
    pub back_neck_drop: f64,
    /// Distance from the form's bounding box to the flat panels [m].
    pub clearance: f64,
}

impl Default for DressOptions {
    /// A knee-length skirt (55 cm), a 7 cm front and 2 cm back neckline,
    /// panels 5 cm off the form.
    fn default() -> Self {
        DressOptions {
            skirt_length: 0.55,
            front_neck_drop: 0.07,
            back_neck_drop: 0.02,
            clearance: 0.05,
        }
    }
}

/// Indices of the bodice's edges (counter-clockwise from the waist).
mod bodice {
    pub const WAIST: usize = 0;
    pub const RIGHT_SIDE: usize = 1;
    pub const RIGHT_SHOULDER: usize = 3;
    pub const LEFT_SHOULDER: usize = 5;
    pub const LEFT_SIDE: usize = 7;
}

/// Indices of the skirt's edges (counter-clockwise from the hem).
mod skirt {
    pub const RIGHT_LOWER: usize = 1;
    pub const RIGHT_UPPER: usize = 2;
    pub const WAIST: usize = 3;
    pub const LEFT_UPPER: usize = 4;
    pub const LEFT_LOWER: usize = 5;
}

fn v(x: f64, y: f64) -> DVec2 {
    DVec2::new(x, y)
}

/// Closes `points` into straight edges, with `curves[k]` for edge k if set.
fn outline(points: &[DVec2], curves: &[(usize, Curve)]) -> Vec<Edge> {
    (0..points.len())
        .map(|k| {
            let (s, e) = (points[k], points[(k + 1) % points.len()]);
            match curves.iter().find(|(i, _)| *i == k) {
                Some(&(_, curve)) => Edge::with_curve(s, e, curve),
                None => Edge::straight(s, e),
            }
        })
        .collect()
}

/// A bodice panel: waist, side, armhole, shoulder, neckline, shoulder,
/// armhole, side.
/// Ease in the bodice's length [m], added above the side seams.
const LENGTH_EASE: f64 = 0.015;

/// Half the neck opening's width [m]: the neck's radius and 3.5 cm, so
/// the neckline clears the form's neck stub and the rise of the shoulders
/// to it (at 1 cm, and at 2.5 cm, the front and back stayed 2 cm apart on
/// either side of that rise: the shoulder seams' neck ends never closed).
fn half_neck_width(m: &DressFormMeasurements) -> f64 {
    m.neck_girth_m / std::f64::consts::TAU + 0.035
}

/// The bodice is lengthened above the side seams by `lift` [m] (the front
/// over the bust: see [`profile_length`]).
fn bodice_panel(name: &str, m: &DressFormMeasurements, neck_drop: f64, lift: f64) -> Panel {
    let l = m.landmarks();
    let half_waist = 0.25 * (m.waist_girth_m + 0.04);
    let half_bust = 0.25 * (m.bust_girth_m + 0.06);
    let half_shoulder = 0.5 * m.shoulder_width_m;
    let half_neck = half_neck_width(m);
    // Heights above the waist [m]: the side seam stops 2.5 cm under the
    // arm plates; the shoulder and neck points are the form's.
    let side = l.armpit_y - l.waist_y - 0.025;
    let shoulder = l.shoulder_y - l.waist_y + lift;
    let neck = l.nape_y - l.waist_y - 0.005 + lift;
    let points = [
        v(-half_waist, 0.0),
        v(half_waist, 0.0),
        v(half_bust, side),
        v(half_shoulder, shoulder),
        v(half_neck, neck),
        v(-half_neck, neck),
        v(-half_shoulder, shoulder),
        v(-half_bust, side),
    ];
    // Armholes scoop in towards the shoulder; the neckline's lowest point
    // is `neck_drop` under the neck points (a quadratic's middle is halfway
    // between its chord and its control point).
    let armhole = |sign: f64| Curve::Quadratic {
        control: v(sign * (half_shoulder - 0.01), side + 0.02),
    };
    let curves = [
        (2, armhole(1.0)),
        (
            4,
            Curve::Quadratic {
                control: v(0.0, neck - 2.0 * neck_drop),
            },
        ),
        (6, armhole(-1.0)),
    ];
    Panel::new(name, outline(&points, &curves))
}

/// A skirt panel: hem, side (hip to hem), side (waist to hip), waist, side,
/// side.
fn skirt_panel(name: &str, m: &DressFormMeasurements, length: f64) -> Panel {
    let half_waist = 0.25 * (m.waist_girth_m + 0.04);
    let half_hip = 0.25 * (m.hip_girth_m + 0.04);
    let half_hem = half_hip + 0.06;
    let hip = -m.waist_to_hip_m;
    let points = [
        v(-half_hem, -length),
        v(half_hem, -length),
        v(half_hip, hip),
        v(half_waist, 0.0),
        v(-half_waist, 0.0),
        v(-half_hip, hip),
    ];
    // The hip curve: vertical at the hip line, as the body.
    let hip_curve = |sign: f64| Curve::Quadratic {
        control: v(sign * half_hip, 0.4 * hip),
    };
    Panel::new(
        name,
        outline(&points, &[(2, hip_curve(1.0)), (4, hip_curve(-1.0))]),
    )
}

/// Length [m] of the form's surface from height `y0` up to `y1` [m] along
/// its front (`front`) or back profile in the vertical plane at `x` [m]:
/// the extreme z of the surface at 64 heights, joined by straight lines.
/// A flat pattern piece must be this long to reach over the bust (or the
/// shoulder blades); where the plane misses the form the height is skipped.
pub fn profile_length(form: &TriMesh, x: f64, y0: f64, y1: f64, front: bool) -> f64 {
    const LEVELS: usize = 64;
    let extreme = |y: f64| -> Option<f64> {
        let mut best: Option<f64> = None;
        for t in 0..form.triangles.len() {
            let [a, b, c] = form.triangle(t);
            // Barycentric coordinates of (x, y) in the triangle's xy shadow.
            let det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
            if det.abs() < 1e-18 {
                continue;
            }
            let u = ((x - a.x) * (c.y - a.y) - (c.x - a.x) * (y - a.y)) / det;
            let w = ((b.x - a.x) * (y - a.y) - (x - a.x) * (b.y - a.y)) / det;
            if u < 0.0 || w < 0.0 || u + w > 1.0 {
                continue;
            }
            let z = a.z + u * (b.z - a.z) + w * (c.z - a.z);
            best = Some(match best {
                Some(o) if front => o.max(z),
                Some(o) => o.min(z),
                None => z,
            });
        }
        best
    };
    let points: Vec<DVec2> = (0..=LEVELS)
        .map(|k| y0 + (y1 - y0) * k as f64 / LEVELS as f64)
        .filter_map(|y| extreme(y).map(|z| DVec2::new(y, z)))
        .collect();
    points.windows(2).map(|w| (w[1] - w[0]).length()).sum()
}

/// The demo's dress for a form of `measurements` (its mesh `form`, facing
/// +Z), its panels placed around it.
pub fn bodice_and_skirt(
    measurements: &DressFormMeasurements,
    form: &TriMesh,
    options: &DressOptions,
) -> Pattern {
    let l = measurements.landmarks();
    // Over the bust and the shoulder blades the form is longer than its
    // height: measured through the bust points (a tenth of the bust girth
    // off the centre, inside the waist's width).
    let x = 0.1 * measurements.bust_girth_m;
    let lift = |front: bool| {
        let length = profile_length(form, x, l.waist_y, l.shoulder_y, front);
        (length - (l.shoulder_y - l.waist_y)).max(0.0) + LENGTH_EASE
    };
    let bounds = form.bounds();
    let waist_y = l.waist_y + 0.03;
    let front = Placement {
        position: DVec3::new(0.0, waist_y, bounds.max.z + options.clearance),
        rotation: DQuat::IDENTITY,
    };
    let back = Placement {
        position: DVec3::new(0.0, waist_y, bounds.min.z - options.clearance),
        rotation: DQuat::from_rotation_y(std::f64::consts::PI),
    };
    let mut panels = vec![
        bodice_panel(
            "bodice_front",
            measurements,
            options.front_neck_drop,
            lift(true),
        ),
        bodice_panel(
            "bodice_back",
            measurements,
            options.back_neck_drop,
            lift(false),
        ),
        skirt_panel("skirt_front", measurements, options.skirt_length),
        skirt_panel("skirt_back", measurements, options.skirt_length),
    ];
    for (panel, placement) in panels.iter_mut().zip([front, back, front, back]) {
        panel.placement = Some(placement);
        panel.label = Some("body".into());
        panel.grain_line = Some([DVec2::ZERO, DVec2::Y]);
    }
    // The front's right side (u > 0) meets the back's left (u < 0): the
    // back is turned half a turn.
    let (bf, bb, sf, sb) = (0, 1, 2, 3);
    let mut stitches = Vec::new();
    // Named by the wearer's side: the front's u > 0 edge is on her left.
    for (name, [front, back], [right, left]) in [
        (
            "shoulder",
            [bf, bb],
            [bodice::RIGHT_SHOULDER, bodice::LEFT_SHOULDER],
        ),
        ("side", [bf, bb], [bodice::RIGHT_SIDE, bodice::LEFT_SIDE]),
        ("hip", [sf, sb], [skirt::RIGHT_UPPER, skirt::LEFT_UPPER]),
        (
            "skirt_side",
            [sf, sb],
            [skirt::RIGHT_LOWER, skirt::LEFT_LOWER],
        ),
    ] {
        stitches.push(Stitch::new(
            format!("left_{name}"),
            (front, right),
            (back, left),
        ));
        stitches.push(Stitch::new(
            format!("right_{name}"),
            (front, left),
            (back, right),
        ));
    }
    stitches.push(Stitch::new(
        "front_waist",
        (bf, bodice::WAIST),
        (sf, skirt::WAIST),
    ));
    stitches.push(Stitch::new(
        "back_waist",
        (bb, bodice::WAIST),
        (sb, skirt::WAIST),
    ));
    Pattern {
        name: "bodice_and_skirt".into(),
        panels,
        stitches,
        ..Pattern::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::dress_form;

    fn dress() -> Pattern {
        let m = DressFormMeasurements::default();
        let form = dress_form(&m, 4800);
        bodice_and_skirt(&m, &form, &DressOptions::default())
    }

    #[test]
    fn the_dress_is_a_valid_pattern_with_counter_clockwise_panels() {
        let pattern = dress();
        pattern.validate().unwrap();
        assert!(pattern.panels.iter().all(Panel::is_counter_clockwise));
    }

    #[test]
    fn seamed_edges_have_equal_lengths_and_the_girths_have_their_ease() {
        let m = DressFormMeasurements::default();
        let pattern = dress();
        for s in &pattern.stitches {
            let (a, b) = (pattern.edge(s.a).unwrap(), pattern.edge(s.b).unwrap());
            assert!(
                (a.length() - b.length()).abs() < 1e-9,
                "{}: {} vs {}",
                s.name,
                a.length(),
                b.length()
            );
        }
        // Waist girth of the sewn dress: the two waist edges.
        let waist: f64 = [0, 1]
            .iter()
            .map(|&p| pattern.panels[p].edges[bodice::WAIST].length())
            .sum();
        assert!((waist - (m.waist_girth_m + 0.04)).abs() < 1e-9);
    }

    #[test]
    fn the_front_is_longer_than_the_back_over_the_bust() {
        let m = DressFormMeasurements::default();
        let form = dress_form(&m, 4800);
        let l = m.landmarks();
        let height = l.shoulder_y - l.waist_y;
        let front = profile_length(&form, 0.09, l.waist_y, l.shoulder_y, true);
        let back = profile_length(&form, 0.09, l.waist_y, l.shoulder_y, false);
        assert!(front > back && back > height, "{front} {back} {height}");
        // A surface as long as its height would be a flat wall: the bust
        // adds centimetres, not metres.
        assert!(front < height + 0.15, "{front}");
    }
}
