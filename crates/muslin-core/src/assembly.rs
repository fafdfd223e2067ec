//! Garment assembly: a [`Pattern`] becomes fabric pieces and seams.
//!
//! Each panel's outline is sampled edge by edge at the particle spacing,
//! except that the two edges of a stitch get the same number of samples,
//! the count of the longer one (GarmentCode's own rule), so their particles
//! pair one to one and a difference in length (ease, gathers) is spread
//! evenly along the seam — the model builder eases the longer edge in
//! ([`crate::seam::Sewing::gather`]). A stitch's pairs run over both edges' end points as well:
//! by default the end of edge `a` meets the start of edge `b` (right side to
//! right side); with `right_wrong` start meets start.
//!
//! Panels go where the pattern puts them ([`Panel::placement`]) or, without
//! one, where [`crate::placement`] arranges them around the body.
//!
//! Edges labelled as where the garment sits on the body ([`HELD_LABELS`]:
//! GarmentCode's `lower_interface`, the waist of a skirt or trousers, and
//! `strapless_top`) are held at the height they were placed at while the
//! garment is sewn ([`crate::seam::Sewing::hold`]), as GarmentCode's own
//! simulator holds them: the pieces sewn to a waist come to it, not it to
//! them, while the waist closes round the body. Only free edges are held:
//! a waist sewn to a bodice (a dress's skirt, a jumpsuit's trousers) hangs
//! from the bodice, which sits on the shoulders (held, GarmentCode's
//! dress_pencil pulled its bodice down off the shoulders to the skirt's
//! placed waist, and its jumpsuit hung 6 cm low).

use crate::pattern::{EdgeRef, Pattern, PatternError};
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
    /// The outline points of the edges labelled with one of
    /// [`HELD_LABELS`], in panel and outline order.
    pub held: Vec<OutlinePoint>,
}

/// Edge labels of the lines where a garment sits on the body: GarmentCode's
/// `lower_interface` (a skirt's or trousers' waist) and `strapless_top`.
pub const HELD_LABELS: [&str; 2] = ["lower_interface", "strapless_top"];

/// A seam between two runs of edges (several edges in a row per side,
/// e.g. a waist across darts). Each side runs through its edges in the
/// order given, which should be the order its outline runs; both sides are
/// spread over the same number of particle gaps in proportion to edge
/// length. Orientation as for [`crate::pattern::Stitch`]: by default the
/// end of side `a` meets the start of side `b`; with `right_wrong` start
/// meets start. Where one side jumps between two edges that do not touch
/// (across a dart), both ends pair with the other side's particle there.
#[derive(Clone, Debug, PartialEq)]
pub struct SeamChain {
    pub name: String,
    pub a: Vec<EdgeRef>,
    pub b: Vec<EdgeRef>,
    pub right_wrong: bool,
}

impl SeamChain {
    /// A pattern's own stitch: one edge a side.
    pub fn from_stitch(stitch: &crate::pattern::Stitch) -> SeamChain {
        SeamChain {
            name: stitch.name.clone(),
            a: vec![stitch.a],
            b: vec![stitch.b],
            right_wrong: stitch.right_wrong,
        }
    }
}

/// Samples the pattern at `spacing` [m] into pieces and seams (the
/// pattern's own stitches).
pub fn assemble(pattern: &Pattern, spacing: f64) -> Result<Assembly, PatternError> {
    pattern.validate()?;
    let chains: Vec<SeamChain> = pattern
        .stitches
        .iter()
        .map(SeamChain::from_stitch)
        .collect();
    assemble_with(pattern, &chains, spacing)
}

/// Gap counts for edges of lengths `lengths` [m] summing to `total`, in
/// proportion to length, each at least 1 (largest remainder; ties to the
/// first edge).
fn allocate(lengths: &[f64], total: usize) -> Vec<usize> {
    let sum: f64 = lengths.iter().sum();
    let ideal: Vec<f64> = lengths
        .iter()
        .map(|l| {
            if sum > 0.0 {
                total as f64 * l / sum
            } else {
                total as f64 / lengths.len() as f64
            }
        })
        .collect();
    let mut counts: Vec<usize> = ideal.iter().map(|x| (x.floor() as usize).max(1)).collect();
    let deficit = |c: &[usize], i: usize| ideal[i] - c[i] as f64;
    while counts.iter().sum::<usize>() < total {
        let i = (0..counts.len())
            .max_by(|&x, &y| {
                deficit(&counts, x)
                    .total_cmp(&deficit(&counts, y))
                    .then(y.cmp(&x))
            })
            .expect("a side has edges");
        counts[i] += 1;
    }
    while counts.iter().sum::<usize>() > total {
        let Some(i) = (0..counts.len())
            .filter(|&i| counts[i] > 1)
            .min_by(|&x, &y| {
                deficit(&counts, x)
                    .total_cmp(&deficit(&counts, y))
                    .then(x.cmp(&y))
            })
        else {
            break;
        };
        counts[i] -= 1;
    }
    counts
}

/// Checks a chain's edges exist and that no edge is sewn twice.
fn check_chains(pattern: &Pattern, chains: &[SeamChain]) -> Result<(), PatternError> {
    let mut used: BTreeMap<EdgeRef, &str> = BTreeMap::new();
    for chain in chains {
        if chain.a.is_empty() || chain.b.is_empty() {
            return Err(PatternError::EmptySeam {
                stitch: chain.name.clone(),
            });
        }
        for &at in chain.a.iter().chain(&chain.b) {
            let panel = pattern
                .panels
                .get(at.panel)
                .ok_or_else(|| PatternError::MissingPanel {
                    stitch: chain.name.clone(),
                    panel: at.panel,
                    panel_count: pattern.panels.len(),
                })?;
            if at.edge >= panel.edges.len() {
                return Err(PatternError::MissingEdge {
                    stitch: chain.name.clone(),
                    panel: panel.name.clone(),
                    edge: at.edge,
                    edge_count: panel.edges.len(),
                });
            }
            if let Some(first) = used.insert(at, &chain.name) {
                if first == chain.name {
                    return Err(PatternError::SelfStitch {
                        stitch: chain.name.clone(),
                        panel: panel.name.clone(),
                        edge: at.edge,
                    });
                }
                return Err(PatternError::EdgeStitchedTwice {
                    panel: panel.name.clone(),
                    edge: at.edge,
                    first: first.to_string(),
                    second: chain.name.clone(),
                });
            }
        }
    }
    Ok(())
}

/// Samples the pattern at `spacing` [m] into pieces, with the seams
/// `chains` (the pattern's own stitches are not added: pass them in
/// [`SeamChain::from_stitch`]).
pub fn assemble_with(
    pattern: &Pattern,
    chains: &[SeamChain],
    spacing: f64,
) -> Result<Assembly, PatternError> {
    for panel in &pattern.panels {
        panel.validate()?;
    }
    check_chains(pattern, chains)?;
    let edge = |at: EdgeRef| &pattern.panels[at.panel].edges[at.edge];
    // Gap counts of sewn edges: each side spread over the larger side's
    // count.
    let mut counts: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut totals = Vec::with_capacity(chains.len());
    for chain in chains {
        let side_count = |side: &[EdgeRef]| -> usize {
            side.iter().map(|&at| edge(at).sample_count(spacing)).sum()
        };
        let n = side_count(&chain.a)
            .max(side_count(&chain.b))
            .max(chain.a.len())
            .max(chain.b.len());
        for side in [&chain.a, &chain.b] {
            let lengths: Vec<f64> = side.iter().map(|&at| edge(at).length()).collect();
            for (&at, c) in side.iter().zip(allocate(&lengths, n)) {
                counts.insert((at.panel, at.edge), c);
            }
        }
        totals.push(n);
    }
    let mut pieces = Vec::with_capacity(pattern.panels.len());
    // Per panel, per edge: the index of its first outline point.
    let mut edge_starts: Vec<Vec<usize>> = Vec::with_capacity(pattern.panels.len());
    let mut unplaced = Vec::new();
    let mut held = Vec::new();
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
        let total = outer.len();
        for (e, edge) in panel.edges.iter().enumerate() {
            if edge
                .label
                .as_deref()
                .is_some_and(|l| HELD_LABELS.contains(&l))
                && !counts.contains_key(&(p, e))
            {
                // The edge's points and its end point (the next edge's first).
                for point in starts[e]..=starts[e + 1] {
                    let at = OutlinePoint {
                        piece: p,
                        point: point % total,
                    };
                    if !held.contains(&at) {
                        held.push(at);
                    }
                }
            }
        }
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
    let seams = chains
        .iter()
        .zip(totals)
        .map(|(chain, n)| {
            // Per gap index k = 0..=n along the side, its outline points
            // (two where the side jumps between edges that do not touch).
            let side_points = |side: &[EdgeRef]| -> Vec<Vec<OutlinePoint>> {
                let mut at_k: Vec<Vec<OutlinePoint>> = vec![Vec::new(); n + 1];
                let mut k0 = 0;
                for &at in side {
                    let starts = &edge_starts[at.panel];
                    let total = *starts.last().expect("a panel has edges");
                    let (first, last) = (starts[at.edge], starts[at.edge + 1]);
                    for (j, point) in (first..=last).enumerate() {
                        let p = OutlinePoint {
                            piece: at.panel,
                            point: point % total,
                        };
                        let slot = &mut at_k[(k0 + j).min(n)];
                        if slot.last() != Some(&p) {
                            slot.push(p);
                        }
                    }
                    k0 += last - first;
                }
                at_k
            };
            let a = side_points(&chain.a);
            let mut b = side_points(&chain.b);
            if !chain.right_wrong {
                b.reverse();
            }
            let mut pairs = Vec::new();
            for (pa, pb) in a.iter().zip(&b) {
                if pa.len() == pb.len() {
                    pairs.extend(pa.iter().zip(pb).map(|(x, y)| [*x, *y]));
                } else {
                    for x in pa {
                        for y in pb {
                            pairs.push([*x, *y]);
                        }
                    }
                }
            }
            let length = |side: &[EdgeRef]| side.iter().map(|&at| edge(at).length()).sum::<f64>();
            SeamSpec {
                name: chain.name.clone(),
                pairs,
                lengths: [length(&chain.a), length(&chain.b)],
            }
        })
        .collect();
    Ok(Assembly {
        pieces,
        seams,
        unplaced,
        held,
    })
}

/// For tests: rectangular panels `(name, width, height)` [m] at 2 cm
/// spacing, the first's right edge (1) sewn to the second's left edge (3)
/// as seam "middle", all placed at the origin.
#[cfg(test)]
pub(crate) fn sewn_rectangles(panels: &[(&str, f64, f64)]) -> Assembly {
    let pattern = Pattern {
        panels: (panels.iter())
            .map(|&(name, w, h)| crate::pattern::Panel::rectangle(name, w, h))
            .collect(),
        ..Pattern::default()
    };
    let chain = SeamChain {
        name: "middle".into(),
        a: vec![EdgeRef { panel: 0, edge: 1 }],
        b: vec![EdgeRef { panel: 1, edge: 3 }],
        right_wrong: false,
    };
    let mut a = assemble_with(&pattern, &[chain], 0.02).unwrap();
    for piece in &mut a.pieces {
        piece.placement = crate::piece::Placement::default();
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pattern::Panel;

    #[test]
    fn allocation_is_proportional_and_sums_to_the_total() {
        assert_eq!(allocate(&[1.0, 1.0], 4), [2, 2]);
        assert_eq!(allocate(&[3.0, 1.0], 8), [6, 2]);
        assert_eq!(allocate(&[1.0, 0.001, 1.0], 4).iter().sum::<usize>(), 4);
        assert!(allocate(&[1.0, 0.001, 1.0], 4).iter().all(|&c| c >= 1));
    }

    #[test]
    fn a_chain_of_two_edges_pairs_with_one_edge_end_to_end() {
        // a: the top of a 0.4 m wide panel; b: two edges of another panel
        // (its bottom and right side, 0.2 + 0.2 m) in outline order.
        let pattern = Pattern {
            panels: vec![
                Panel::rectangle("p", 0.4, 0.2),
                Panel::rectangle("q", 0.2, 0.2),
            ],
            ..Pattern::default()
        };
        let chain = SeamChain {
            name: "s".into(),
            a: vec![EdgeRef { panel: 0, edge: 2 }],
            b: vec![EdgeRef { panel: 1, edge: 0 }, EdgeRef { panel: 1, edge: 1 }],
            right_wrong: false,
        };
        let a = assemble_with(&pattern, std::slice::from_ref(&chain), 0.05).unwrap();
        let s = &a.seams[0];
        // 8 gaps each side: 9 pairs, the shared corner of b's edges once.
        assert_eq!(s.pairs.len(), 9);
        let pos = |p: &OutlinePoint| a.pieces[p.piece].contour.outer[p.point];
        // End of a (p's top-left corner) meets the start of b (q's origin).
        assert_eq!(pos(&s.pairs[8][0]), DVec2::new(0.0, 0.2));
        assert_eq!(pos(&s.pairs[8][1]), DVec2::ZERO);
        assert_eq!(
            pos(&s.pairs[4][1]),
            DVec2::new(0.2, 0.0),
            "b's corner at the middle"
        );
        assert!((s.lengths[0] - 0.4).abs() < 1e-12 && (s.lengths[1] - 0.4).abs() < 1e-12);
        // An edge in two seams, and an empty side, are errors.
        let twice = SeamChain {
            name: "t".into(),
            a: vec![EdgeRef { panel: 0, edge: 0 }],
            b: vec![EdgeRef { panel: 1, edge: 1 }],
            right_wrong: false,
        };
        assert!(matches!(
            assemble_with(&pattern, &[chain.clone(), twice], 0.05),
            Err(PatternError::EdgeStitchedTwice { .. })
        ));
        let empty = SeamChain { b: vec![], ..chain };
        assert!(matches!(
            assemble_with(&pattern, &[empty], 0.05),
            Err(PatternError::EmptySeam { .. })
        ));
    }
}
