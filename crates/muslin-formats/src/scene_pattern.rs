//! `[[pattern]]` and `[[seam]]` tables of scene files: sewing patterns read
//! from their files (SVG, DXF-AAMA, GarmentCode), their panels edited
//! (skipped, unfolded about a fold edge, cut twice as a mirrored pair,
//! placed by hand or given a side and height), seams named by edge labels,
//! then assembled ([`muslin_core::assembly::assemble_with`]) and placed
//! around the body ([`muslin_core::placement`]) where neither the scene
//! nor the format places them. See docs/scene-format.md.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::DVec3;
use muslin_core::assembly::{assemble_with, SeamChain};
use muslin_core::pattern::{EdgeRef, Panel, Pattern};
use muslin_core::placement::{self, Anchor, PieceHint, PlaceOptions, Side};
use muslin_core::{ModelBuilder, Placement};
use serde::Deserialize;
use toml::Spanned;

use crate::error::FormatError;
use crate::scene::{euler_deg, finite3, Context};

/// Default particle spacing of a pattern's pieces [m] (`muslin sew`'s).
const DEFAULT_SPACING: f64 = 0.01;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PatternSpec {
    file: PathBuf,
    /// Particle spacing [m].
    spacing: Option<f64>,
    /// The object panels are placed around (default: the first object).
    body: Option<String>,
    /// Where the panels' top edges go: "waist", "shoulder" or a height [m].
    top: Option<AnchorSpec>,
    /// The body's waist height [m] (default: found from the body's shape).
    waist_height: Option<f64>,
    /// Distance kept from the body when placing [m].
    clearance: Option<f64>,
    #[serde(default)]
    layer: i32,
    #[serde(default, rename = "panel")]
    panels: Vec<Spanned<PanelSpec>>,
}

#[derive(Deserialize, Clone)]
#[serde(untagged)]
enum AnchorSpec {
    Height(f64),
    Named(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PanelSpec {
    name: String,
    #[serde(default)]
    skip: bool,
    /// Unfold about this edge (index or label): a piece cut on the fold.
    unfold: Option<EdgeKey>,
    /// 2: add the mirror image `<name>.mirror` (cut two, a left and a right).
    cut: Option<u32>,
    side: Option<String>,
    top: Option<AnchorSpec>,
    band: Option<bool>,
    /// Degrees round +Y from the front.
    angle: Option<f64>,
    /// [m]
    position: Option<[f64; 3]>,
    /// Degrees about x, y, z.
    rotation: Option<[f64; 3]>,
    layer: Option<i32>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum EdgeKey {
    Index(usize),
    Label(String),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SeamTable {
    name: Option<String>,
    a: Edges,
    b: Edges,
    #[serde(default)]
    right_wrong: bool,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum Edges {
    One(String),
    Many(Vec<String>),
}

impl Edges {
    fn list(&self) -> Vec<&str> {
        match self {
            Edges::One(s) => vec![s.as_str()],
            Edges::Many(v) => v.iter().map(String::as_str).collect(),
        }
    }
}

/// A panel on its way to a piece.
struct Entry {
    panel: Panel,
    hint: PieceHint,
    /// The mirror partner's name.
    pair: Option<String>,
    manual: Option<Placement>,
    layer: i32,
    /// Index into the [[pattern]] tables, and the span to report at.
    pattern: usize,
    span: Range<usize>,
    /// Unfolded, mirrored or copied: the pattern's own stitches no longer
    /// fit it.
    edited: bool,
}

fn anchor(spec: &AnchorSpec, err: &dyn Fn(String) -> FormatError) -> Result<Anchor, FormatError> {
    match spec {
        AnchorSpec::Height(y) if y.is_finite() => Ok(Anchor::Height(*y)),
        AnchorSpec::Named(s) if s == "waist" => Ok(Anchor::Waist),
        AnchorSpec::Named(s) if s == "shoulder" => Ok(Anchor::Shoulder),
        AnchorSpec::Height(y) => Err(err(format!("top must be a finite height [m], got {y}"))),
        AnchorSpec::Named(s) => Err(err(format!(
            "top: expected \"waist\", \"shoulder\" or a height [m], found \"{s}\""
        ))),
    }
}

/// Reads the `[[pattern]]` tables and their `[[seam]]`s into `builder`'s
/// pieces and seams; returns, per added piece, the span to report its
/// meshing errors at.
pub(crate) fn add_patterns(
    ctx: &Context,
    base_dir: &Path,
    patterns: Vec<Spanned<PatternSpec>>,
    seams: Vec<Spanned<SeamTable>>,
    builder: &mut ModelBuilder,
) -> Result<Vec<Range<usize>>, FormatError> {
    let mut entries: Vec<Entry> = Vec::new();
    let mut skipped: HashMap<String, usize> = HashMap::new();
    let mut own_stitches: Vec<(usize, Pattern, Vec<String>)> = Vec::new();
    let mut spacing: Option<f64> = None;
    let mut specs = Vec::new();
    for (k, spanned) in patterns.into_iter().enumerate() {
        let span = spanned.span();
        let spec = spanned.into_inner();
        let label = format!("pattern[{k}]");
        let err = |m: String| ctx.at(&span, format!("{label}: {m}"));
        let path = base_dir.join(&spec.file);
        if !path.is_file() {
            return Err(err(format!(
                "pattern file not found: {} (relative paths are read from the scene file's folder)",
                path.display()
            )));
        }
        let mut pattern = crate::read_pattern(&path)?;
        let s = spec.spacing.unwrap_or(DEFAULT_SPACING);
        if !(s.is_finite() && s > 0.0) {
            return Err(err(format!(
                "spacing must be a positive length [m], got {s}"
            )));
        }
        match spacing {
            Some(first) if first != s => {
                return Err(err(format!(
                    "spacing {s} m differs from the first [[pattern]]'s {first} m; patterns sewn together share one spacing"
                )))
            }
            _ => spacing = Some(s),
        }
        for (name, v) in [
            ("clearance", spec.clearance),
            ("waist_height", spec.waist_height),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(err(format!(
                        "{name} must be a length of 0 m or more, got {v}"
                    )));
                }
            }
        }
        let top = spec.top.as_ref().map(|t| anchor(t, &err)).transpose()?;
        let first = entries.len();
        let drawn: Vec<String> = pattern.panels.iter().map(|p| p.name.clone()).collect();
        for panel in std::mem::take(&mut pattern.panels) {
            entries.push(Entry {
                panel,
                hint: PieceHint {
                    top,
                    ..PieceHint::default()
                },
                pair: None,
                manual: None,
                layer: spec.layer,
                pattern: k,
                span: span.clone(),
                edited: false,
            });
        }
        for (j, panel_spanned) in spec.panels.iter().enumerate() {
            let pspan = panel_spanned.span();
            let p = panel_spanned.get_ref();
            let err = |m: String| ctx.at(&pspan, format!("{label} panel[{j}] '{}': {m}", p.name));
            let Some(at) = entries[first..]
                .iter()
                .position(|e| e.panel.name == p.name)
                .map(|i| first + i)
            else {
                let names: Vec<&str> = entries[first..]
                    .iter()
                    .map(|e| e.panel.name.as_str())
                    .collect();
                return Err(err(format!(
                    "no such panel in {}; its panels are: {}",
                    spec.file.display(),
                    names.join(", ")
                )));
            };
            entries[at].span = pspan.clone();
            if p.skip {
                let e = entries.remove(at);
                skipped.insert(e.panel.name, j);
                continue;
            }
            if let Some(key) = &p.unfold {
                let panel = &entries[at].panel;
                let index = match key {
                    EdgeKey::Index(i) => *i,
                    EdgeKey::Label(l) => edge_by_key(panel, l).ok_or_else(|| {
                        err(format!(
                            "unfold: no edge '{l}'; its edges are {}",
                            edge_keys(panel)
                        ))
                    })?,
                };
                entries[at].panel = panel
                    .unfolded(index)
                    .map_err(|m| err(format!("unfold: {m}")))?;
                entries[at].edited = true;
            }
            let e = &mut entries[at];
            if let Some(side) = &p.side {
                e.hint.side = Some(Side::parse(side).ok_or_else(|| {
                    err(format!(
                        "side: expected \"front\", \"back\", \"left\" or \"right\", found \"{side}\""
                    ))
                })?);
            }
            if let Some(t) = &p.top {
                e.hint.top = Some(anchor(t, &err)?);
            }
            if let Some(b) = p.band {
                e.hint.band = Some(b);
            }
            if let Some(a) = p.angle {
                if !a.is_finite() {
                    return Err(err(format!("angle must be finite degrees, got {a}")));
                }
                e.hint.angle = Some(a.to_radians());
            }
            if p.position.is_some() || p.rotation.is_some() {
                let position = p.position.unwrap_or_default();
                let rotation = p.rotation.unwrap_or_default();
                if !finite3(position) || !finite3(rotation) {
                    return Err(err("position and rotation must be finite numbers".into()));
                }
                e.manual = Some(Placement {
                    position: DVec3::from_array(position),
                    rotation: euler_deg(rotation),
                });
            }
            if let Some(layer) = p.layer {
                e.layer = layer;
            }
            match p.cut {
                None | Some(1) => {}
                Some(2) => {
                    let name = format!("{}.mirror", p.name);
                    if entries.iter().any(|e| e.panel.name == name) {
                        return Err(err(format!("cut = 2 makes '{name}', which already exists")));
                    }
                    let e = &mut entries[at];
                    e.pair = Some(name.clone());
                    let copy = Entry {
                        panel: e.panel.mirrored(name),
                        hint: e.hint,
                        pair: Some(p.name.clone()),
                        manual: None,
                        layer: e.layer,
                        pattern: k,
                        span: pspan.clone(),
                        edited: true,
                    };
                    e.edited = true;
                    entries.insert(at + 1, copy);
                }
                Some(n) => {
                    return Err(err(format!(
                        "cut: expected 1 or 2 (a mirrored pair), found {n}"
                    )))
                }
            }
        }
        if !pattern.stitches.is_empty() {
            own_stitches.push((k, pattern, drawn));
        }
        specs.push((span, spec.body, spec.clearance, spec.waist_height));
    }
    let spacing = spacing.unwrap_or(DEFAULT_SPACING);

    // One pattern of every panel, names unique.
    let mut index_of: HashMap<String, usize> = HashMap::new();
    for (i, e) in entries.iter().enumerate() {
        if index_of.insert(e.panel.name.clone(), i).is_some() {
            return Err(ctx.at(
                &e.span,
                format!(
                    "pattern[{}]: a panel named '{}' is already in an earlier [[pattern]]",
                    e.pattern, e.panel.name
                ),
            ));
        }
    }
    let mut chains = Vec::new();
    // The patterns' own stitches (GarmentCode), where their panels are as
    // drawn.
    for (k, pattern, drawn) in &own_stitches {
        for stitch in &pattern.stitches {
            let mut ends = [EdgeRef { panel: 0, edge: 0 }; 2];
            for (end, at) in ends.iter_mut().zip([stitch.a, stitch.b]) {
                let name = drawn.get(at.panel);
                let Some(&i) = name.and_then(|n| index_of.get(n)) else {
                    return Err(ctx.at(
                        &specs[*k].0,
                        format!(
                            "pattern[{k}]: the pattern's stitch '{}' sews a panel this table skips; name the remaining seams in [[seam]] tables",
                            stitch.name
                        ),
                    ));
                };
                if entries[i].edited {
                    return Err(ctx.at(
                        &entries[i].span,
                        format!(
                            "pattern[{k}]: the pattern's stitch '{}' sews panel '{}', which this scene unfolds or cuts twice; its edges are renumbered, so name its seams in [[seam]] tables",
                            stitch.name, entries[i].panel.name
                        ),
                    ));
                }
                *end = EdgeRef {
                    panel: i,
                    edge: at.edge,
                };
            }
            chains.push((
                None,
                SeamChain {
                    name: stitch.name.clone(),
                    a: vec![ends[0]],
                    b: vec![ends[1]],
                    right_wrong: stitch.right_wrong,
                },
            ));
        }
    }
    // [[seam]] tables.
    let mut used: BTreeMap<EdgeRef, (usize, String)> = BTreeMap::new();
    for (k, spanned) in seams.iter().enumerate() {
        let span = spanned.span();
        let seam = spanned.get_ref();
        let name = seam.name.clone().unwrap_or_else(|| format!("seam{k}"));
        let err = |m: String| ctx.at(&span, format!("seam[{k}] '{name}': {m}"));
        let mut sides: [Vec<EdgeRef>; 2] = [Vec::new(), Vec::new()];
        for (side, edges) in sides.iter_mut().zip([&seam.a, &seam.b]) {
            let list = edges.list();
            if list.is_empty() {
                return Err(err("a and b each need at least one edge".into()));
            }
            for r in list {
                let at = resolve(r, &entries, &index_of, &skipped).map_err(&err)?;
                if let Some((first, first_name)) = used.get(&at) {
                    return Err(err(format!(
                        "edge '{r}' is already sewn by seam[{first}] '{first_name}' (line {})",
                        ctx.line_of(seams[*first].span().start)
                    )));
                }
                used.insert(at, (k, name.clone()));
                side.push(at);
            }
        }
        let [a, b] = sides;
        chains.push((
            Some(span.clone()),
            SeamChain {
                name,
                a,
                b,
                right_wrong: seam.right_wrong,
            },
        ));
    }
    let merged = Pattern {
        name: String::new(),
        panels: entries.iter().map(|e| e.panel.clone()).collect(),
        ..Pattern::default()
    };
    let chain_list: Vec<SeamChain> = chains.iter().map(|(_, c)| c.clone()).collect();
    let mut assembly = assemble_with(&merged, &chain_list, spacing).map_err(|e| {
        let span = specs.first().map(|s| s.0.clone()).unwrap_or(0..0);
        ctx.at(&span, format!("pattern: {e}"))
    })?;
    for (piece, e) in assembly.pieces.iter_mut().zip(&entries) {
        piece.layer = e.layer;
        if let Some(m) = e.manual {
            piece.placement = m;
        }
    }
    // Automatic placement of what neither the scene nor the format placed,
    // per body.
    let auto: Vec<usize> = assembly
        .unplaced
        .iter()
        .copied()
        .filter(|&i| entries[i].manual.is_none())
        .collect();
    let hints: Vec<PieceHint> = entries
        .iter()
        .map(|e| PieceHint {
            pair: e.pair.as_ref().and_then(|n| index_of.get(n).copied()),
            ..e.hint
        })
        .collect();
    let mut bodies: Vec<(Option<String>, Vec<usize>)> = Vec::new();
    for &i in &auto {
        let body = specs[entries[i].pattern].1.clone();
        match bodies.iter_mut().find(|(b, _)| *b == body) {
            Some((_, list)) => list.push(i),
            None => bodies.push((body, vec![i])),
        }
    }
    for (body, which) in bodies {
        let k = entries[which[0]].pattern;
        let (span, _, clearance, waist) = &specs[k];
        let err = |m: String| ctx.at(span, format!("pattern[{k}]: {m}"));
        let mesh = match &body {
            Some(name) => builder
                .objects
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, m)| m)
                .ok_or_else(|| {
                    let names: Vec<&str> = builder.objects.iter().map(|(n, _)| n.as_str()).collect();
                    err(format!(
                        "body: no object '{name}'; the objects are: {}",
                        names.join(", ")
                    ))
                })?,
            None => builder.objects.first().map(|(_, m)| m).ok_or_else(|| {
                let names: Vec<&str> = which
                    .iter()
                    .map(|&i| entries[i].panel.name.as_str())
                    .collect();
                err(format!(
                    "panels {} have no placement: give each a position, or add an [[object]] to place them around",
                    names.join(", ")
                ))
            })?,
        };
        let defaults = PlaceOptions::default();
        let options = PlaceOptions {
            clearance: clearance.unwrap_or(defaults.clearance),
            waist_y: *waist,
            ..defaults
        };
        placement::place(
            &mut assembly.pieces,
            &which,
            &hints,
            mesh,
            &assembly.seams,
            &options,
        )
        .map_err(|e| err(format!("automatic placement: {e}")))?;
    }
    let spans = entries.iter().map(|e| e.span.clone()).collect();
    crate::sew::add_assembly(builder, assembly);
    Ok(spans)
}

/// The index of the edge of `panel` named by `key`: its label (`key` or
/// `<panel>:<key>`), else the index of an unlabelled edge.
fn edge_by_key(panel: &Panel, key: &str) -> Option<usize> {
    let full = format!("{}:{key}", panel.name);
    panel
        .edges
        .iter()
        .position(|e| e.label.as_deref() == Some(&full) || e.label.as_deref() == Some(key))
        .or_else(|| {
            // An index only names an edge without a label of its own (an
            // unfolded panel's labels are not its indices).
            key.parse::<usize>()
                .ok()
                .filter(|&i| panel.edges.get(i).is_some_and(|e| e.label.is_none()))
        })
}

/// The keys of a panel's edges, for messages: `0, 1, 2, …`.
fn edge_keys(panel: &Panel) -> String {
    let prefix = format!("{}:", panel.name);
    panel
        .edges
        .iter()
        .enumerate()
        .map(|(i, e)| match &e.label {
            Some(l) => l.strip_prefix(&prefix).unwrap_or(l).to_string(),
            None => i.to_string(),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `panel:edge` to an edge of the merged pattern.
fn resolve(
    reference: &str,
    entries: &[Entry],
    index_of: &HashMap<String, usize>,
    skipped: &HashMap<String, usize>,
) -> Result<EdgeRef, String> {
    // The longest panel name followed by ':'.
    let mut best: Option<(usize, &str)> = None;
    for (name, &i) in index_of {
        if let Some(rest) = reference
            .strip_prefix(name.as_str())
            .and_then(|r| r.strip_prefix(':'))
        {
            if best.is_none_or(|(b, _)| entries[b].panel.name.len() < name.len()) {
                best = Some((i, rest));
            }
        }
    }
    let Some((panel, key)) = best else {
        if let Some((name, _)) = skipped
            .iter()
            .find(|(n, _)| reference.starts_with(&format!("{n}:")))
        {
            return Err(format!(
                "'{reference}': panel '{name}' is skipped (skip = true)"
            ));
        }
        if !reference.contains(':') {
            return Err(format!(
                "expected an edge as 'panel:edge' (e.g. 'penelope.front:3'), found '{reference}'"
            ));
        }
        let mut names: Vec<&str> = entries.iter().map(|e| e.panel.name.as_str()).collect();
        names.sort_unstable();
        return Err(format!(
            "no panel for '{reference}'; the panels are: {}",
            names.join(", ")
        ));
    };
    let p = &entries[panel].panel;
    let edge = edge_by_key(p, key).ok_or_else(|| {
        format!(
            "panel '{}' has no edge '{key}' (in '{reference}'); its edges are {}",
            p.name,
            edge_keys(p)
        )
    })?;
    Ok(EdgeRef { panel, edge })
}
