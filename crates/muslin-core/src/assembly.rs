//! Garment assembly: a [`Pattern`] becomes fabric pieces and seams.
//!
//! Each panel's outline is sampled edge by edge at the particle spacing,
//! except that the two edges of a stitch get the same number of samples,
//! the count of the longer one (GarmentCode's own rule), so their particles
//! pair one to one and a difference in length (ease) is spread evenly along
//! the seam. A stitch's pairs run over both edges' end points as well:
//! by default the end of edge `a` meets the start of edge `b` (right side to
//! right side); with `right_wrong` start meets start.
//!
//! Panels go where the pattern puts them ([`Panel::placement`]) or, without
//! one, where [`crate::placement`] arranges them around the body.

use crate::pattern::{Pattern, PatternError};
use crate::piece::{Contour, Piece};
use crate::seam::{OutlinePoint, SeamSpec};
use glam::DVec2;
use std::collections::BTreeMap;

/// The pieces and seams of an assembled pattern.
#[derive(Clone, Debug)]
pub struct Assembly {
    /// One per panel, in the pattern's order.
    pub pieces: Vec<Piece>,
    pub seams: Vec<SeamSpec>,
    /// Panels without a placement of their own (the caller places them).
    pub unplaced: Vec<usize>,
}

/// Samples the pattern at `spacing` [m] into pieces and seams.
pub fn assemble(pattern: &Pattern, spacing: f64) -> Result<Assembly, PatternError> {
    pattern.validate()?;
    // Sample counts of stitched edges: the longer edge's.
    let mut counts: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for stitch in &pattern.stitches {
        let edge = |at: crate::pattern::EdgeRef| &pattern.panels[at.panel].edges[at.edge];
        let n = edge(stitch.a)
            .sample_count(spacing)
            .max(edge(stitch.b).sample_count(spacing));
        counts.insert((stitch.a.panel, stitch.a.edge), n);
        counts.insert((stitch.b.panel, stitch.b.edge), n);
    }
    let mut pieces = Vec::with_capacity(pattern.panels.len());
    // Per panel, per edge: the index of its first outline point.
    let mut edge_starts: Vec<Vec<usize>> = Vec::with_capacity(pattern.panels.len());
    let mut unplaced = Vec::new();
    for (p, panel) in pattern.panels.iter().enumerate() {
        let mut outer = Vec::new();
        let mut starts = Vec::with_capacity(panel.edges.len() + 1);
        for (e, edge) in panel.edges.iter().enumerate() {
            starts.push(outer.len());
            let n = counts
                .get(&(p, e))
                .copied()
                .unwrap_or_else(|| edge.sample_count(spacing));
            outer.extend(edge.sample_n(n));
        }
        starts.push(outer.len());
        let holes = panel
            .holes
            .iter()
            .map(|ring| ring.iter().flat_map(|e| e.sample(spacing)).collect())
            .collect();
        let mut piece = Piece::new(panel.name.clone(), Contour { outer, holes }, spacing);
        match panel.placement {
            Some(placement) => piece.placement = placement,
            None => unplaced.push(p),
        }
        if let Some([a, b]) = panel.grain_line {
            let d: DVec2 = b - a;
            if d.length_squared() > 0.0 {
                piece.grain_angle = d.y.atan2(d.x);
            }
        }
        pieces.push(piece);
        edge_starts.push(starts);
    }
    let seams = pattern
        .stitches
        .iter()
        .map(|stitch| {
            // Outline points of an edge, end point included.
            let points = |at: crate::pattern::EdgeRef| -> Vec<OutlinePoint> {
                let starts = &edge_starts[at.panel];
                let total = *starts.last().expect("a panel has edges");
                (starts[at.edge]..=starts[at.edge + 1])
                    .map(|k| OutlinePoint {
                        piece: at.panel,
                        point: k % total,
                    })
                    .collect()
            };
            let (a, mut b) = (points(stitch.a), points(stitch.b));
            if !stitch.right_wrong {
                b.reverse();
            }
            let length =
                |at: crate::pattern::EdgeRef| pattern.panels[at.panel].edges[at.edge].length();
            SeamSpec {
                name: stitch.name.clone(),
                pairs: a.into_iter().zip(b).map(|(a, b)| [a, b]).collect(),
                lengths: [length(stitch.a), length(stitch.b)],
            }
        })
        .collect();
    Ok(Assembly {
        pieces,
        seams,
        unplaced,
    })
}
