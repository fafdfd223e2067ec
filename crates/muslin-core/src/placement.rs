//! Automatic placement of pattern pieces around a body, like the
//! arrangement points of garment CAD: each piece is given a side of the
//! body (front, back, left, right — from its name or the caller's hint), a
//! height (its top edge at the waist or the shoulders, or a given height),
//! and is bent onto a vertical cylinder around the body at that height
//! ([`Wrap`]), facing outwards with its right side (the pattern's +z) out.
//!
//! The cylinder's radius is the body's largest distance from its axis over
//! the piece's heights plus a clearance, so no particle starts inside the
//! body. Pieces whose extents on the cylinder overlap (the same heights,
//! overlapping angles) are put on cylinders one layer gap apart, so no two
//! start interpenetrating. The two pieces of a "cut 2" pair on one side sit
//! side by side; which goes left is chosen so the seams named between the
//! pieces start shortest.
//!
//! Lengths in metres, angles in radians round the vertical (+Y) axis from
//! the front (+Z) towards +X (the wearer's left on a body facing +Z).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::{DQuat, DVec2, DVec3};

use crate::mesh::TriMesh;
use crate::piece::{Piece, Placement, Wrap};
use crate::seam::SeamSpec;

/// Which side of the body a piece goes on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Front,
    Back,
    /// The wearer's left (+X on a body facing +Z).
    Left,
    Right,
}

impl Side {
    /// Angle of the side's centre [rad] round +Y from +Z.
    pub fn angle(self) -> f64 {
        match self {
            Side::Front => 0.0,
            Side::Back => PI,
            Side::Left => FRAC_PI_2,
            Side::Right => -FRAC_PI_2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Side::Front => "front",
            Side::Back => "back",
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    pub fn parse(text: &str) -> Option<Side> {
        match text {
            "front" => Some(Side::Front),
            "back" => Some(Side::Back),
            "left" => Some(Side::Left),
            "right" => Some(Side::Right),
            _ => None,
        }
    }
}

/// Where a piece's top edge goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Anchor {
    /// The body's waist (skirts, trousers; a band's lower edge).
    Waist,
    /// The body's shoulders (bodices, sleeves).
    Shoulder,
    /// This height above the floor [m].
    Height(f64),
}

/// What the caller knows about a piece; None: from its name.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PieceHint {
    pub side: Option<Side>,
    pub top: Option<Anchor>,
    /// A band (waistband, belt): its long side goes round the body.
    pub band: Option<bool>,
    /// The centre's angle [rad] round +Y from +Z, overriding the side's.
    pub angle: Option<f64>,
    /// The other piece of its "cut 2" pair (a mirror image): the two sit
    /// side by side.
    pub pair: Option<usize>,
}

/// Distances of the arrangement [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaceOptions {
    /// Between the body and the nearest cylinder.
    pub clearance: f64,
    /// Between neighbouring pieces along the circumference.
    pub gap: f64,
    /// Between the cylinders of pieces that would overlap.
    pub layer_gap: f64,
    /// The body's waist and shoulder heights; None: found from the mesh
    /// ([`body_levels`]).
    pub waist_y: Option<f64>,
    pub shoulder_y: Option<f64>,
}

impl Default for PlaceOptions {
    /// 3 cm clearance, 2 cm gaps, 1.5 cm between layers.
    fn default() -> Self {
        PlaceOptions {
            clearance: 0.03,
            gap: 0.02,
            layer_gap: 0.015,
            waist_y: None,
            shoulder_y: None,
        }
    }
}

/// Heights and axis of a body, from its horizontal sections.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyLevels {
    /// The vertical axis pieces are bent round: (x, z) [m].
    pub axis: DVec2,
    /// [m] above the floor.
    pub hip_y: f64,
    pub waist_y: f64,
    pub chest_y: f64,
    pub shoulder_y: f64,
}

/// Where one piece was put.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedPiece {
    pub piece: usize,
    pub side: Side,
    pub band: bool,
    /// Centre angle [rad].
    pub angle: f64,
    /// Cylinder radius [m].
    pub radius: f64,
    /// Height of the piece's top [m].
    pub top_y: f64,
}

/// Why pieces could not be placed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlacementError {
    #[error("the body has no vertices to place pieces around")]
    EmptyBody,
    #[error("piece '{0}' has no outline")]
    EmptyPiece(String),
    #[error("{0}")]
    Bad(String),
}

/// The side, anchor and band-ness a piece's name suggests: FreeSewing
/// (`penelope.front`, `simon.frontRight`, `library.sleeve`), DXF
/// (`FRONT`, `BACK_L`), GarmentCode (`left_ftorso`, `wb_back`) naming.
pub fn classify(name: &str) -> (Side, Anchor, bool) {
    let n = name.to_ascii_lowercase();
    let has = |words: &[&str]| words.iter().any(|w| n.contains(w));
    let band = has(&["waistband", "belt", "wb_", "_wb", "band"]) && !has(&["binding"]);
    let lower = band || has(&["skirt", "pant", "trouser", "short", "leg", "waist", "hip"]);
    let left = has(&["left", "_l", ".l", "-l"]) && !has(&["_leg", ".leg"]) || n.ends_with("_l");
    let right = has(&["right", "_r", ".r", "-r"]) || n.ends_with("_r");
    let sleeve = has(&["sleeve", "arm", "cuff"]);
    let side = if band {
        Side::Front
    } else if sleeve {
        if right && !left {
            Side::Right
        } else {
            Side::Left
        }
    } else if has(&["back", "bk", "btorso", "rear"]) {
        Side::Back
    } else {
        Side::Front
    };
    let anchor = if lower {
        Anchor::Waist
    } else {
        Anchor::Shoulder
    };
    (side, anchor, band)
}

/// A width proxy (x extent + z extent) of each of `bins` horizontal slices.
fn slices(body: &TriMesh, lo: f64, hi: f64, bins: usize) -> Vec<Option<(DVec2, DVec2)>> {
    let mut out: Vec<Option<(DVec2, DVec2)>> = vec![None; bins];
    for p in &body.positions {
        let k = (((p.y - lo) / (hi - lo)) * bins as f64).floor();
        if !(0.0..bins as f64).contains(&k) {
            continue;
        }
        let q = DVec2::new(p.x, p.z);
        let slot = &mut out[k as usize];
        *slot = Some(match *slot {
            None => (q, q),
            Some((a, b)) => (a.min(q), b.max(q)),
        });
    }
    out
}

/// The body's hip, waist, chest and shoulder heights and its axis, from
/// the extents of 100 horizontal slices: on a torso (a dress form, under
/// 1.3 m tall) the hip is the widest slice of the lower 45 %, the chest the
/// widest of 45–85 %, the waist the narrowest between; on a whole body the
/// same in 45–60 % and 65–80 % of its height. The shoulders are the highest
/// slice still 60 % as wide as the chest; the axis is the centre of the
/// slices from hip to chest.
pub fn body_levels(body: &TriMesh) -> Result<BodyLevels, PlacementError> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &body.positions {
        lo = lo.min(p.y);
        hi = hi.max(p.y);
    }
    if hi.is_nan() || lo.is_nan() || hi <= lo {
        return Err(PlacementError::EmptyBody);
    }
    const BINS: usize = 100;
    let s = slices(body, lo, hi + 1e-9, BINS);
    let y_of = |k: usize| lo + (k as f64 + 0.5) * (hi - lo) / BINS as f64;
    let width = |k: usize| s[k].map_or(0.0, |(a, b)| (b.x - a.x) + (b.y - a.y));
    let height = hi - lo;
    let (hip_range, chest_range) = if height < 1.3 {
        (0..45, 45..85)
    } else {
        (45..60, 65..80)
    };
    let argmax = |r: std::ops::Range<usize>| {
        r.max_by(|&a, &b| width(a).total_cmp(&width(b)).then(b.cmp(&a)))
            .unwrap_or(0)
    };
    let hip = argmax(hip_range);
    let chest = argmax(chest_range);
    let waist = (hip..=chest)
        .filter(|&k| width(k) > 0.0)
        .min_by(|&a, &b| width(a).total_cmp(&width(b)).then(a.cmp(&b)))
        .unwrap_or((hip + chest) / 2);
    let shoulder = (chest..BINS)
        .rev()
        .find(|&k| width(k) >= 0.6 * width(chest))
        .unwrap_or(chest);
    let (mut a, mut b) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for (x, y) in s[hip..=chest].iter().flatten() {
        a = a.min(*x);
        b = b.max(*y);
    }
    Ok(BodyLevels {
        axis: 0.5 * (a + b),
        hip_y: y_of(hip),
        waist_y: y_of(waist),
        chest_y: y_of(chest),
        shoulder_y: y_of(shoulder),
    })
}

/// The body's largest distance from `axis` (x, z) over heights `y0..y1` [m]
/// (0 when no vertex is there).
fn reach(body: &TriMesh, axis: DVec2, y0: f64, y1: f64) -> f64 {
    body.positions
        .iter()
        .filter(|p| p.y >= y0 && p.y <= y1)
        .map(|p| (DVec2::new(p.x, p.z) - axis).length())
        .fold(0.0, f64::max)
}

/// One piece's frame before its angle and radius are known.
struct Frame {
    /// Rotation in the piece's plane before turning to its side: a band
    /// drawn upright is turned so its long side runs round the body.
    local: DQuat,
    /// Horizontal centre and top of the piece in the turned frame [m].
    centre: f64,
    top: f64,
    width: f64,
    height: f64,
}

fn frame(piece: &Piece, band: bool) -> Result<Frame, PlacementError> {
    let pts = &piece.contour.outer;
    if pts.is_empty() {
        return Err(PlacementError::EmptyPiece(piece.name.clone()));
    }
    let extent = |q: DQuat| {
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for p in pts {
            let r = q * DVec3::new(p.x, p.y, 0.0);
            lo = lo.min(DVec2::new(r.x, r.y));
            hi = hi.max(DVec2::new(r.x, r.y));
        }
        (lo, hi)
    };
    let (lo, hi) = extent(DQuat::IDENTITY);
    let local = if band && hi.y - lo.y > hi.x - lo.x {
        DQuat::from_rotation_z(FRAC_PI_2)
    } else {
        DQuat::IDENTITY
    };
    let (lo, hi) = extent(local);
    Ok(Frame {
        local,
        centre: 0.5 * (lo.x + hi.x),
        top: hi.y,
        width: hi.x - lo.x,
        height: hi.y - lo.y,
    })
}

/// Sets `placement` and `wrap` of each piece in `which` (indices into
/// `pieces`) around `body`; `hints[i]` is piece i's (missing entries: from
/// the name); `seams` choose the order within pairs.
pub fn place(
    pieces: &mut [Piece],
    which: &[usize],
    hints: &[PieceHint],
    body: &TriMesh,
    seams: &[SeamSpec],
    options: &PlaceOptions,
) -> Result<Vec<PlacedPiece>, PlacementError> {
    if which.is_empty() {
        return Ok(Vec::new());
    }
    let levels = body_levels(body)?;
    let waist_y = options.waist_y.unwrap_or(levels.waist_y);
    let shoulder_y = options.shoulder_y.unwrap_or(levels.shoulder_y);
    let axis = levels.axis;
    let hint = |i: usize| hints.get(i).copied().unwrap_or_default();
    struct Plan {
        piece: usize,
        frame: Frame,
        side: Side,
        band: bool,
        angle: f64,
        top_y: f64,
        radius: f64,
    }
    let mut plans = Vec::with_capacity(which.len());
    for &i in which {
        let h = hint(i);
        let (side, anchor, band) = classify(&pieces[i].name);
        let side = h.side.unwrap_or(side);
        let band = h.band.unwrap_or(band);
        let anchor = h.top.unwrap_or(anchor);
        let frame = frame(&pieces[i], band)?;
        let top_y = match anchor {
            // A band sits on the waist; a skirt's top is at it.
            Anchor::Waist if band => waist_y + options.gap + frame.height,
            Anchor::Waist => waist_y,
            Anchor::Shoulder => shoulder_y,
            Anchor::Height(y) => y,
        };
        let r = reach(
            body,
            axis,
            top_y - frame.height - options.clearance,
            top_y + options.clearance,
        );
        let mut radius = r + options.clearance;
        if band {
            // Room for the band's length round the circumference.
            radius = radius.max((frame.width + options.gap) / TAU);
        }
        plans.push(Plan {
            piece: i,
            side,
            band,
            angle: h.angle.unwrap_or(side.angle()),
            top_y,
            radius,
            frame,
        });
    }
    // Pairs on one side: side by side, in the order that brings the seams
    // between the pieces closest.
    let index_of = |p: usize| which.iter().position(|&w| w == p);
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (k, &i) in which.iter().enumerate() {
        if let Some(j) = hint(i).pair.and_then(index_of) {
            let (a, b) = (k.min(j), k.max(j));
            if a != b
                && plans[a].side == plans[b].side
                && hint(which[a]).angle.is_none()
                && hint(which[b]).angle.is_none()
                && !pairs.contains(&(a, b))
            {
                pairs.push((a, b));
            }
        }
    }
    for &(a, b) in &pairs {
        let radius = plans[a].radius.max(plans[b].radius);
        plans[a].radius = radius;
        plans[b].radius = radius;
    }
    let apply = |plan: &Plan, piece: &mut Piece| {
        let turn = DQuat::from_rotation_y(plan.angle);
        let rotation = turn * plan.frame.local;
        let out = DVec3::new(plan.angle.sin(), 0.0, plan.angle.cos());
        let target = DVec3::new(axis.x, plan.top_y, axis.y) + out * plan.radius;
        let position = target - turn * DVec3::new(plan.frame.centre, plan.frame.top, 0.0);
        piece.placement = Placement { position, rotation };
        piece.wrap = Some(Wrap {
            axis: DVec3::new(axis.x, 0.0, axis.y),
            radius: plan.radius,
        });
    };
    let base_angles: Vec<f64> = plans.iter().map(|p| p.angle).collect();
    let spread = |plans: &mut [Plan], signs: usize| {
        for (k, &(a, b)) in pairs.iter().enumerate() {
            let s = if signs >> k & 1 == 1 { -1.0 } else { 1.0 };
            let r = plans[a].radius;
            plans[a].angle =
                base_angles[a] + s * (0.5 * plans[a].frame.width + 0.5 * options.gap) / r;
            plans[b].angle =
                base_angles[b] - s * (0.5 * plans[b].frame.width + 0.5 * options.gap) / r;
        }
    };
    if !pairs.is_empty() {
        // Up to 2⁸ orders tried; more pairs keep the first order.
        let choices = if pairs.len() <= 8 {
            1usize << pairs.len()
        } else {
            1
        };
        let mut best = (f64::INFINITY, 0usize);
        for signs in 0..choices {
            spread(&mut plans, signs);
            for plan in &plans {
                apply(plan, &mut pieces[plan.piece]);
            }
            let gap = seam_gaps(pieces, seams);
            if gap < best.0 {
                best = (gap, signs);
            }
        }
        spread(&mut plans, best.1);
    }
    // Layers: a piece overlapping an earlier one (heights and angles) goes
    // on a cylinder a layer gap outside it. Bands go last (outermost where
    // they overlap).
    let mut order: Vec<usize> = (0..plans.len()).collect();
    order.sort_by_key(|&k| plans[k].band);
    let mut done: Vec<usize> = Vec::new();
    for &k in &order {
        for _ in 0..2 {
            let mut radius = plans[k].radius;
            for &j in &done {
                if overlaps(&plans[k], &plans[j], radius, options.gap) {
                    radius = radius.max(plans[j].radius + options.layer_gap);
                }
            }
            plans[k].radius = radius;
        }
        done.push(k);
    }
    fn overlaps(a: &Plan, b: &Plan, ra: f64, gap: f64) -> bool {
        let (a0, a1) = (a.top_y - a.frame.height, a.top_y);
        let (b0, b1) = (b.top_y - b.frame.height, b.top_y);
        if a1 < b0 || b1 < a0 {
            return false;
        }
        let half_a = 0.5 * (a.frame.width + gap) / ra;
        let half_b = 0.5 * (b.frame.width + gap) / b.radius;
        let d = ((a.angle - b.angle + PI).rem_euclid(TAU) - PI).abs();
        d < half_a + half_b
    }
    let mut placed = Vec::with_capacity(plans.len());
    for plan in &plans {
        apply(plan, &mut pieces[plan.piece]);
        placed.push(PlacedPiece {
            piece: plan.piece,
            side: plan.side,
            band: plan.band,
            angle: plan.angle,
            radius: plan.radius,
            top_y: plan.top_y,
        });
    }
    Ok(placed)
}

/// Sum over the seams of the mean distance between paired particles at
/// the pieces' initial positions [m] (seams naming pieces or points that
/// do not exist are left out).
pub fn seam_gaps(pieces: &[Piece], seams: &[SeamSpec]) -> f64 {
    let at = |p: &crate::seam::OutlinePoint| {
        let piece = pieces.get(p.piece)?;
        let uv = piece.contour.outer.get(p.point)?;
        Some(piece.initial_position(*uv))
    };
    seams
        .iter()
        .map(|s| {
            let d: Vec<f64> = s
                .pairs
                .iter()
                .filter_map(|[a, b]| Some((at(a)? - at(b)?).length()))
                .collect();
            if d.is_empty() {
                0.0
            } else {
                d.iter().sum::<f64>() / d.len() as f64
            }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{dress_form, DressFormMeasurements};
    use crate::Contour;

    #[test]
    fn names_give_sides() {
        assert_eq!(classify("penelope.front").0, Side::Front);
        assert_eq!(classify("penelope.back").0, Side::Back);
        assert_eq!(classify("BACK").0, Side::Back);
        assert_eq!(classify("library.sleeve").0, Side::Left);
        assert_eq!(classify("sleeve_r").0, Side::Right);
        assert!(classify("penelope.waistband").2);
        assert_eq!(classify("skirt_front").1, Anchor::Waist);
        assert_eq!(classify("bodice_front").1, Anchor::Shoulder);
    }

    #[test]
    fn dress_form_levels_match_its_measurements() {
        let m = DressFormMeasurements::default();
        let l = body_levels(&dress_form(&m, 4800)).unwrap();
        let want = m.landmarks();
        assert!((l.waist_y - want.waist_y).abs() < 0.03, "{l:?} {want:?}");
        assert!((l.hip_y - want.hip_y).abs() < 0.04, "{l:?} {want:?}");
    }

    #[test]
    fn wrapped_pieces_start_outside_the_form_facing_out() {
        let form = dress_form(&DressFormMeasurements::default(), 4800);
        let mut pieces = vec![
            Piece::new("front", Contour::rectangle(0.5, 0.6), 0.02),
            Piece::new("back", Contour::rectangle(0.5, 0.6), 0.02),
        ];
        let placed = place(
            &mut pieces,
            &[0, 1],
            &[PieceHint {
                top: Some(Anchor::Waist),
                ..Default::default()
            }; 2],
            &form,
            &[],
            &PlaceOptions::default(),
        )
        .unwrap();
        assert_eq!(placed[0].side, Side::Front);
        assert_eq!(placed[1].side, Side::Back);
        let levels = body_levels(&form).unwrap();
        for (piece, p) in pieces.iter().zip(&placed) {
            for uv in &piece.contour.outer {
                let x = piece.initial_position(*uv);
                let r = (DVec2::new(x.x, x.z) - levels.axis).length();
                assert!((r - p.radius).abs() < 1e-9, "on the cylinder");
            }
            let c = piece.initial_position(DVec2::new(0.25, 0.3));
            let toward = if p.side == Side::Front { 1.0 } else { -1.0 };
            assert!(c.z * toward > 0.0, "{} on its side", piece.name);
            let n = piece.placement.rotation * DVec3::Z;
            assert!(n.z * toward > 0.9, "{} faces out", piece.name);
        }
    }
}
