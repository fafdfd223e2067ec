//! DXF-AAMA / ASTM D6673 pattern files (the pattern-industry exchange
//! format), one size, into a [`Pattern`] in metres.
//!
//! Structure (shared/formats/dxf_aama.md): each piece of each size is a
//! BLOCK, placed by an INSERT in ENTITIES. Read here:
//! - the boundary, from the block's layer-1 POLYLINE/LWPOLYLINE entities:
//!   Gerber's chain of open segments or CLO's one closed polyline, joined in
//!   file order, closed by the flag or by coinciding ends (never by an
//!   invented edge), duplicate vertices dropped, turned counter-clockwise;
//!   one edge per boundary segment (a straight line, or a circular arc where
//!   the vertex has a bulge, group 42);
//! - internal cutouts (layer 11, closed) as holes, notches (layer 4 POINTs
//!   or short LINEs), the grain line (layer 7) and mirror lines (layer 6:
//!   the stored half is unfolded across the line, which is kept as a fold
//!   line);
//! - piece text `Key: value` on layer 1: `Piece Name` names the panel, the
//!   rest (`Size`, `Quantity`, `Category`…) become attributes;
//! - units from the style text `Units: METRIC|ENGLISH` (mm or inch), else
//!   `$INSUNITS` (1 in, 4 mm, 5 cm, 6 m), else millimetres with a warning;
//! - one size: the one asked for, else the style's `Sample Size`, else the
//!   first inserted block's. Blocks of other sizes are counted as ignored.
//!
//! Everything else is counted in [`Pattern::ignored`] by layer and meaning
//! (e.g. `layer 8 internal lines`). Each panel is moved so its bounding box
//! starts at (0, 0); edges are labelled `<piece>:<index>` from the first
//! vertex of the counter-clockwise boundary.
//!
//! The reader is a small group-code parser rather than the `dxf` crate: it
//! keeps the line number of every value for errors, accepts the exporters'
//! oddities (floats in integer groups, SEQEND without a layer, missing
//! TABLES) and needs only the R12 subset real pattern files use.

use std::collections::HashMap;
use std::path::Path;

use glam::DVec2;
use muslin_core::pattern::{Curve, Edge, Notch, Panel, Pattern};

use crate::error::FormatError;

/// Reads a DXF-AAMA/ASTM file, the sample size (see the module doc).
pub fn read_dxf_aama(path: &Path) -> Result<Pattern, FormatError> {
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, e))?;
    parse_dxf_aama(&String::from_utf8_lossy(&bytes), path, None)
}

/// Parses DXF-AAMA/ASTM text; `size` picks the size to read (`None`: the
/// sample size); `path` names the file in errors.
pub fn parse_dxf_aama(text: &str, path: &Path, size: Option<&str>) -> Result<Pattern, FormatError> {
    let pairs = read_pairs(text, path)?;
    let file = Sections::read(&pairs, path)?;
    build_pattern(&file, path, size)
}

/// One group: its code, its value and the line of the code.
#[derive(Clone, Copy, Debug)]
struct Pair<'a> {
    code: i32,
    value: &'a str,
    line: usize,
}

fn read_pairs<'a>(text: &'a str, path: &Path) -> Result<Vec<Pair<'a>>, FormatError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines: Vec<&str> = text.lines().collect();
    let mut pairs = Vec::with_capacity(lines.len() / 2);
    let mut i = 0;
    while i < lines.len() {
        let code_text = lines[i].trim();
        if code_text.is_empty() && lines[i..].iter().all(|l| l.trim().is_empty()) {
            break; // trailing blank lines
        }
        let code = code_text.parse::<i32>().map_err(|_| {
            FormatError::at_line(
                path,
                i + 1,
                format!("expected an integer group code, found '{code_text}'"),
            )
        })?;
        let value = lines.get(i + 1).ok_or_else(|| {
            FormatError::at_line(
                path,
                i + 1,
                format!("group code {code} has no value line: the file is truncated"),
            )
        })?;
        pairs.push(Pair {
            code,
            value: value.trim(),
            line: i + 1,
        });
        i += 2;
    }
    Ok(pairs)
}

/// An entity: its type (the value of its group 0) and its other groups.
#[derive(Debug)]
struct Entity<'a> {
    kind: &'a str,
    line: usize,
    groups: &'a [Pair<'a>],
}

impl<'a> Entity<'a> {
    fn get(&self, code: i32) -> Option<&'a Pair<'a>> {
        self.groups.iter().find(|p| p.code == code)
    }

    fn string(&self, code: i32) -> Option<&'a str> {
        self.get(code).map(|p| p.value)
    }

    fn layer(&self) -> &'a str {
        self.string(8).unwrap_or("0")
    }

    fn number(&self, code: i32, path: &Path) -> Result<Option<f64>, FormatError> {
        self.get(code).map(|p| number(p, path)).transpose()
    }

    fn number_or(&self, code: i32, default: f64, path: &Path) -> Result<f64, FormatError> {
        Ok(self.number(code, path)?.unwrap_or(default))
    }

    fn point(&self, x: i32, y: i32, path: &Path) -> Result<DVec2, FormatError> {
        Ok(DVec2::new(
            self.number_or(x, 0.0, path)?,
            self.number_or(y, 0.0, path)?,
        ))
    }

    /// An integer flag; exporters write some as floats (`0.000000`).
    fn flags(&self, code: i32, path: &Path) -> Result<i64, FormatError> {
        Ok(self.number(code, path)?.map_or(0, |v| v as i64))
    }
}

fn number(pair: &Pair, path: &Path) -> Result<f64, FormatError> {
    pair.value
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            FormatError::at_line(
                path,
                pair.line + 1,
                format!(
                    "group {} expects a number, found '{}'",
                    pair.code, pair.value
                ),
            )
        })
}

/// Splits pairs into entities at each group 0.
fn entities<'a>(pairs: &'a [Pair<'a>]) -> Vec<Entity<'a>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < pairs.len() {
        let start = i;
        i += 1;
        while i < pairs.len() && pairs[i].code != 0 {
            i += 1;
        }
        out.push(Entity {
            kind: pairs[start].value,
            line: pairs[start].line,
            groups: &pairs[start + 1..i],
        });
    }
    out
}

/// The file's HEADER variables and the entities of BLOCKS and ENTITIES.
struct Sections<'a> {
    header: HashMap<&'a str, &'a Pair<'a>>,
    blocks: Vec<Entity<'a>>,
    entities: Vec<Entity<'a>>,
}

impl<'a> Sections<'a> {
    fn read(pairs: &'a [Pair<'a>], path: &Path) -> Result<Sections<'a>, FormatError> {
        let mut sections = Sections {
            header: HashMap::new(),
            blocks: Vec::new(),
            entities: Vec::new(),
        };
        let all = entities(pairs);
        let last_line = pairs.last().map_or(1, |p| p.line + 1);
        let mut i = 0;
        loop {
            let Some(entity) = all.get(i) else {
                return Err(FormatError::at_line(
                    path,
                    last_line,
                    "file ends without 0/EOF: the file is truncated",
                ));
            };
            match entity.kind {
                "EOF" => return Ok(sections),
                "SECTION" => {}
                other => {
                    return Err(FormatError::at_line(
                        path,
                        entity.line,
                        format!("expected 0/SECTION or 0/EOF, found 0/{other}"),
                    ))
                }
            }
            let name = entity.string(2).unwrap_or("");
            let section_line = entity.line;
            // HEADER: 9/$NAME followed by its value groups, all in one
            // "entity" (no group 0 inside).
            if name == "HEADER" {
                let mut variable = None;
                for pair in entity.groups {
                    match pair.code {
                        9 => variable = Some(pair.value),
                        2 => {}
                        _ => {
                            if let Some(v) = variable.take() {
                                sections.header.insert(v, pair);
                            }
                        }
                    }
                }
            }
            i += 1;
            let body_start = i;
            while all.get(i).is_some_and(|e| e.kind != "ENDSEC") {
                if all[i].kind == "EOF" || all[i].kind == "SECTION" {
                    break;
                }
                i += 1;
            }
            if all.get(i).is_none_or(|e| e.kind != "ENDSEC") {
                let at = all.get(i).map_or(last_line, |e| e.line);
                return Err(FormatError::at_line(
                    path,
                    at,
                    format!(
                        "the {name} section (line {section_line}) has no 0/ENDSEC: the file is truncated"
                    ),
                ));
            }
            let body: Vec<Entity<'a>> = all[body_start..i]
                .iter()
                .map(|e| Entity {
                    kind: e.kind,
                    line: e.line,
                    groups: e.groups,
                })
                .collect();
            match name {
                "BLOCKS" => sections.blocks = body,
                "ENTITIES" => sections.entities = body,
                _ => {}
            }
            i += 1;
        }
    }
}

/// A vertex with the bulge of the segment that leaves it (tan(θ/4), θ the
/// arc's signed angle; 0 = straight).
#[derive(Clone, Copy, Debug)]
struct Vertex {
    at: DVec2,
    bulge: f64,
}

#[derive(Debug)]
struct Polyline {
    layer: String,
    line: usize,
    vertices: Vec<Vertex>,
    closed: bool,
}

struct Block<'a> {
    name: &'a str,
    line: usize,
    base: DVec2,
    polylines: Vec<Polyline>,
    texts: Vec<(&'a str, &'a str, usize)>,
    items: Vec<&'a Entity<'a>>,
}

/// Parses the BLOCKS section into blocks, joining POLYLINE/VERTEX/SEQEND.
fn read_blocks<'a>(entities: &'a [Entity<'a>], path: &Path) -> Result<Vec<Block<'a>>, FormatError> {
    let mut blocks: Vec<Block> = Vec::new();
    let mut current: Option<Block> = None;
    let mut open_polyline: Option<Polyline> = None;
    for entity in entities {
        if let Some(pl) = open_polyline.as_mut() {
            match entity.kind {
                "VERTEX" => {
                    pl.vertices.push(Vertex {
                        at: entity.point(10, 20, path)?,
                        bulge: entity.number_or(42, 0.0, path)?,
                    });
                    continue;
                }
                "SEQEND" => {
                    let pl = open_polyline.take();
                    if let (Some(block), Some(pl)) = (current.as_mut(), pl) {
                        block.polylines.push(pl);
                    }
                    continue;
                }
                other => {
                    return Err(FormatError::at_line(
                        path,
                        entity.line,
                        format!(
                        "expected VERTEX or SEQEND after the POLYLINE at line {}, found {other}",
                        pl.line
                    ),
                    ))
                }
            }
        }
        match entity.kind {
            "BLOCK" => {
                if let Some(block) = &current {
                    return Err(FormatError::at_line(
                        path,
                        entity.line,
                        format!(
                            "BLOCK inside block '{}' (line {}): expected ENDBLK first",
                            block.name, block.line
                        ),
                    ));
                }
                current = Some(Block {
                    name: entity.string(2).unwrap_or(""),
                    line: entity.line,
                    base: entity.point(10, 20, path)?,
                    polylines: Vec::new(),
                    texts: Vec::new(),
                    items: Vec::new(),
                });
            }
            "ENDBLK" => match current.take() {
                Some(block) => blocks.push(block),
                None => {
                    return Err(FormatError::at_line(
                        path,
                        entity.line,
                        "ENDBLK without a BLOCK",
                    ))
                }
            },
            _ => {
                let Some(block) = current.as_mut() else {
                    return Err(FormatError::at_line(
                        path,
                        entity.line,
                        format!(
                            "expected BLOCK in the BLOCKS section, found {}",
                            entity.kind
                        ),
                    ));
                };
                match entity.kind {
                    "POLYLINE" => {
                        open_polyline = Some(Polyline {
                            layer: entity.layer().to_string(),
                            line: entity.line,
                            vertices: Vec::new(),
                            closed: entity.flags(70, path)? & 1 == 1,
                        })
                    }
                    "LWPOLYLINE" => block.polylines.push(lwpolyline(entity, path)?),
                    "TEXT" if entity.layer() == "1" => block.texts.push((
                        entity.layer(),
                        entity.string(1).unwrap_or(""),
                        entity.line,
                    )),
                    _ => block.items.push(entity),
                }
            }
        }
    }
    if let Some(pl) = open_polyline {
        return Err(FormatError::at_line(
            path,
            pl.line,
            "POLYLINE without SEQEND at the end of BLOCKS",
        ));
    }
    if let Some(block) = current {
        return Err(FormatError::at_line(
            path,
            block.line,
            format!("block '{}' has no ENDBLK", block.name),
        ));
    }
    Ok(blocks)
}

fn lwpolyline(entity: &Entity, path: &Path) -> Result<Polyline, FormatError> {
    let mut vertices: Vec<Vertex> = Vec::new();
    let mut x = None;
    for pair in entity.groups {
        match pair.code {
            10 => x = Some(number(pair, path)?),
            20 => {
                let y = number(pair, path)?;
                let x = x.take().ok_or_else(|| {
                    FormatError::at_line(
                        path,
                        pair.line,
                        "LWPOLYLINE group 20 without a group 10 before it",
                    )
                })?;
                vertices.push(Vertex {
                    at: DVec2::new(x, y),
                    bulge: 0.0,
                });
            }
            42 => {
                if let Some(v) = vertices.last_mut() {
                    v.bulge = number(pair, path)?;
                }
            }
            _ => {}
        }
    }
    Ok(Polyline {
        layer: entity.layer().to_string(),
        line: entity.line,
        vertices,
        closed: entity.flags(70, path)? & 1 == 1,
    })
}

/// `Key: value` split at the first colon, key lower-cased and trimmed.
fn key_value(text: &str) -> Option<(String, &str)> {
    let (key, value) = text.split_once(':')?;
    Some((key.trim().to_ascii_lowercase(), value.trim()))
}

fn layer_meaning(layer: &str) -> &'static str {
    match layer {
        "1" => "boundary layer extras",
        "2" => "turn points",
        "3" => "curve points",
        "4" => "notches",
        "5" => "grade reference lines",
        "6" => "mirror lines",
        "7" => "grain lines",
        "8" => "internal lines",
        "9" => "stripe references",
        "10" => "plaid references",
        "11" => "internal cutouts",
        "12" => "cutter instructions",
        "13" => "drill holes",
        "14" => "sew lines",
        "15" => "annotation text",
        "80" | "81" | "82" | "83" => "ASTM notches",
        "84" | "85" | "86" | "87" => "quality validation curves",
        _ => "entities",
    }
}

/// The INSERT transform, then file units to metres.
struct Placement2 {
    base: DVec2,
    position: DVec2,
    scale: DVec2,
    rotation: f64,
    metres: f64,
}

impl Placement2 {
    fn apply(&self, p: DVec2) -> DVec2 {
        let q = (p - self.base) * self.scale;
        (DVec2::from_angle(self.rotation).rotate(q) + self.position) * self.metres
    }

    /// Whether arcs stay circular, and whether the map mirrors.
    fn uniform(&self) -> bool {
        (self.scale.x.abs() - self.scale.y.abs()).abs() <= 1e-12 * self.scale.x.abs()
    }

    fn mirrors(&self) -> bool {
        self.scale.x * self.scale.y < 0.0
    }
}

fn build_pattern(file: &Sections, path: &Path, size: Option<&str>) -> Result<Pattern, FormatError> {
    let mut pattern = Pattern {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        ..Pattern::default()
    };
    // Style text and inserts.
    let mut text_units: Option<(f64, &str)> = None;
    let mut sample_size: Option<&str> = None;
    let mut inserts = Vec::new();
    for entity in &file.entities {
        match entity.kind {
            "TEXT" => {
                let Some((key, value)) = entity.string(1).and_then(key_value) else {
                    continue;
                };
                match key.as_str() {
                    "units" => match value.to_ascii_uppercase().as_str() {
                        "METRIC" => text_units = Some((1e-3, "METRIC (mm)")),
                        "ENGLISH" => text_units = Some((0.0254, "ENGLISH (inch)")),
                        other => {
                            return Err(FormatError::at_line(
                                path,
                                entity.line,
                                format!("expected 'Units: METRIC' or 'Units: ENGLISH', found 'Units: {other}'"),
                            ))
                        }
                    },
                    "sample size" => sample_size = Some(value),
                    "style name" => pattern.name = value.to_string(),
                    _ => {}
                }
            }
            "INSERT" => inserts.push(entity),
            other => pattern
                .ignored
                .add(format!("{other} entities outside blocks"), 1),
        }
    }
    let header_units = match file.header.get("$INSUNITS") {
        None => None,
        Some(pair) => match number(pair, path)? as i64 {
            0 => None,
            1 => Some(0.0254),
            4 => Some(1e-3),
            5 => Some(1e-2),
            6 => Some(1.0),
            other => {
                return Err(FormatError::at_line(
                    path,
                    pair.line,
                    format!("$INSUNITS {other} is not a pattern unit; expected 1 (inch), 4 (mm), 5 (cm) or 6 (m)"),
                ))
            }
        },
    };
    let metres = match (text_units, header_units) {
        (Some((t, name)), Some(h)) => {
            if (t - h).abs() > 1e-12 {
                pattern.warnings.push(format!(
                    "$INSUNITS and the style text disagree; using the text's Units: {name}"
                ));
            }
            t
        }
        (Some((t, _)), None) => t,
        (None, Some(h)) => h,
        (None, None) => {
            pattern
                .warnings
                .push("no Units text and no $INSUNITS: assumed millimetres".to_string());
            1e-3
        }
    };

    let blocks = read_blocks(&file.blocks, path)?;
    let by_name: HashMap<&str, &Block> = blocks.iter().map(|b| (b.name, b)).collect();
    // Inserted piece blocks with their size.
    let mut pieces: Vec<(&Block, &Entity, Option<&str>)> = Vec::new();
    for insert in inserts {
        let name = insert.string(2).unwrap_or("");
        if name.starts_with('*') || name.starts_with('$') {
            continue; // layout blocks
        }
        let block = by_name.get(name).ok_or_else(|| {
            FormatError::at_line(
                path,
                insert.line,
                format!(
                    "INSERT refers to block '{name}', which the BLOCKS section does not define"
                ),
            )
        })?;
        let size = block
            .texts
            .iter()
            .find_map(|(_, text, _)| key_value(text).and_then(|(k, v)| (k == "size").then_some(v)));
        pieces.push((block, insert, size));
    }
    let chosen = size
        .or(sample_size)
        .or_else(|| pieces.iter().find_map(|p| p.2));
    let mut used_names: HashMap<String, usize> = HashMap::new();
    for (block, insert, block_size) in &pieces {
        if let (Some(want), Some(have)) = (chosen, block_size) {
            if !want.eq_ignore_ascii_case(have) {
                pattern.ignored.add("blocks of other sizes", 1);
                continue;
            }
        }
        let placement = Placement2 {
            base: block.base,
            position: insert.point(10, 20, path)?,
            scale: DVec2::new(
                insert.number_or(41, 1.0, path)?,
                insert.number_or(42, 1.0, path)?,
            ),
            rotation: insert.number_or(50, 0.0, path)?.to_radians(),
            metres,
        };
        let mut panel = build_panel(block, &placement, path, &mut pattern)?;
        let count = used_names.entry(panel.name.clone()).or_insert(0);
        *count += 1;
        if *count > 1 {
            panel.name = format!("{}#{count}", panel.name);
        }
        let name = panel.name.clone();
        for (i, e) in panel.edges.iter_mut().enumerate() {
            e.label = Some(format!("{name}:{i}"));
        }
        pattern.panels.push(panel);
    }
    if pattern.panels.is_empty() {
        let sizes: Vec<&str> = pieces.iter().filter_map(|p| p.2).collect();
        return Err(FormatError::whole(
            path,
            match (chosen, pieces.is_empty()) {
                (_, true) => {
                    "no piece: expected INSERTs in ENTITIES referring to piece BLOCKs".to_string()
                }
                (Some(want), false) => format!(
                    "no piece of size '{want}'; the file has sizes {}",
                    sizes.join(", ")
                ),
                (None, false) => "no piece found".to_string(),
            },
        ));
    }
    pattern
        .validate()
        .map_err(|e| FormatError::whole(path, e.to_string()))?;
    Ok(pattern)
}

fn build_panel(
    block: &Block,
    placement: &Placement2,
    path: &Path,
    pattern: &mut Pattern,
) -> Result<Panel, FormatError> {
    let block_error = |line: usize, message: String| {
        FormatError::at_line(path, line, format!("block '{}': {message}", block.name))
    };
    // Piece text.
    let mut name = None;
    let mut attributes = Vec::new();
    for (_, text, _) in &block.texts {
        match key_value(text) {
            Some((key, value)) if key == "piece name" => name = Some(value.to_string()),
            Some((key, value)) => attributes.push((key, value.to_string())),
            None => attributes.push((String::new(), text.to_string())),
        }
    }
    let size = attributes
        .iter()
        .find(|(k, _)| k == "size")
        .map(|(_, v)| v.clone());
    let name = name.unwrap_or_else(|| {
        let base = block.name;
        match &size {
            Some(s) => base
                .strip_suffix(&format!("_{s}"))
                .unwrap_or(base)
                .to_string(),
            None => base.to_string(),
        }
    });

    // Boundary.
    let boundary: Vec<&Polyline> = block.polylines.iter().filter(|p| p.layer == "1").collect();
    if boundary.is_empty() {
        return Err(block_error(
            block.line,
            "no boundary: expected a POLYLINE or LWPOLYLINE on layer 1".to_string(),
        ));
    }
    let mut ring = chain_ring(&boundary).map_err(|(line, m)| block_error(line, m))?;
    if ring_area(&ring) < 0.0 {
        ring = reverse_ring(&ring);
    }

    // Holes (internal cutouts), markings.
    let mut holes = Vec::new();
    for pl in block.polylines.iter().filter(|p| p.layer != "1") {
        if pl.layer == "11" {
            if let Ok(mut hole) = chain_ring(&[pl]) {
                if ring_area(&hole) < 0.0 {
                    hole = reverse_ring(&hole);
                }
                holes.push(hole);
                continue;
            }
        }
        pattern.ignored.add(
            format!("layer {} {}", pl.layer, layer_meaning(&pl.layer)),
            1,
        );
    }
    let mut notches = Vec::new();
    let mut grain = None;
    let mut mirrors = Vec::new();
    for item in &block.items {
        let layer = item.layer();
        match (item.kind, layer) {
            ("POINT", "4") => notches.push((
                item.point(10, 20, path)?,
                item.number_or(30, 0.0, path)?.abs(),
                item.number_or(39, 0.0, path)?.abs(),
            )),
            ("LINE", "4") => {
                notches.push((item.point(10, 20, path)?, 0.0, 0.0));
            }
            ("LINE", "7") if grain.is_none() => {
                grain = Some([item.point(10, 20, path)?, item.point(11, 21, path)?])
            }
            ("LINE", "6") => mirrors.push((item.point(10, 20, path)?, item.point(11, 21, path)?)),
            _ => pattern
                .ignored
                .add(format!("layer {layer} {}", layer_meaning(layer)), 1),
        }
    }
    let mut fold_lines = Vec::new();
    for (a, b) in mirrors {
        match unfold(&ring, a, b) {
            Some(full) => {
                ring = full;
                fold_lines.push([a, b]);
            }
            None => {
                pattern.warnings.push(format!(
                    "block '{}': mirror line ({}, {})–({}, {}) is not a boundary edge; the piece was not unfolded",
                    block.name, a.x, a.y, b.x, b.y
                ));
                fold_lines.push([a, b]);
            }
        }
    }

    // To the panel plane [m], bounding box at the origin.
    let edges = ring_edges(&ring, placement).map_err(|m| block_error(block.line, m))?;
    let hole_edges: Vec<Vec<Edge>> = holes
        .iter()
        .map(|h| ring_edges(h, placement))
        .collect::<Result<_, _>>()
        .map_err(|m| block_error(block.line, m))?;
    let min = ring
        .iter()
        .map(|v| placement.apply(v.at))
        .fold(DVec2::splat(f64::INFINITY), DVec2::min);
    let shift = |e: &mut Edge| {
        e.start -= min;
        e.end -= min;
        if let Curve::Arc { center, .. } = &mut e.curve {
            *center -= min;
        }
    };
    let mut panel = Panel::new(name, edges);
    panel.edges.iter_mut().for_each(shift);
    panel.holes = hole_edges;
    panel.holes.iter_mut().flatten().for_each(shift);
    let to_panel = |p: DVec2| placement.apply(p) - min;
    for (at, depth, width) in notches {
        let position = to_panel(at);
        let edge = nearest_edge(&panel.edges, position);
        panel.notches.push(Notch {
            position,
            edge,
            depth: depth * placement.metres,
            width: width * placement.metres,
        });
    }
    panel.grain_line = grain.map(|[a, b]| [to_panel(a), to_panel(b)]);
    panel.fold_lines = fold_lines
        .into_iter()
        .map(|[a, b]| [to_panel(a), to_panel(b)])
        .collect();
    panel.attributes = attributes;
    Ok(panel)
}

/// Joins boundary polylines in file order into one closed ring (see the
/// module doc); errors give the line and what is wrong.
fn chain_ring(polylines: &[&Polyline]) -> Result<Vec<Vertex>, (usize, String)> {
    let extent = polylines
        .iter()
        .flat_map(|p| p.vertices.iter())
        .map(|v| v.at.abs().max_element())
        .fold(1.0, f64::max);
    let tol = 1e-6 * extent;
    let same = |a: DVec2, b: DVec2| (a - b).length() <= tol;
    let mut chain: Vec<Vertex> = Vec::new();
    let mut flagged_closed = false;
    for pl in polylines {
        if pl.vertices.is_empty() {
            continue;
        }
        if flagged_closed {
            return Err((
                pl.line,
                "a second boundary polyline on layer 1 after a closed one; expected one boundary per block"
                    .to_string(),
            ));
        }
        let mut vertices = pl.vertices.clone();
        if let Some(last) = chain.last().copied() {
            if same(last.at, vertices[0].at) {
            } else if same(last.at, vertices[vertices.len() - 1].at) {
                vertices = reverse_open(&vertices);
            } else if chain.len() > 1 && same(chain[0].at, last.at) {
                return Err((
                    pl.line,
                    "a second boundary ring on layer 1; expected one boundary per block"
                        .to_string(),
                ));
            } else {
                return Err((
                    pl.line,
                    format!(
                        "boundary polyline does not start where the previous one ends: gap of {:.3} file units",
                        (last.at - vertices[0].at).length()
                    ),
                ));
            }
            let n = chain.len();
            chain[n - 1].bulge = vertices[0].bulge;
            chain.extend_from_slice(&vertices[1..]);
        } else {
            chain = vertices;
        }
        flagged_closed = pl.closed;
    }
    // Duplicate consecutive vertices.
    chain.dedup_by(|b, a| {
        let dup = same(a.at, b.at);
        if dup {
            a.bulge = b.bulge;
        }
        dup
    });
    let line = polylines.first().map_or(0, |p| p.line);
    if chain.len() > 2 && same(chain[0].at, chain[chain.len() - 1].at) {
        chain.pop();
    } else if !flagged_closed {
        let gap = chain
            .first()
            .zip(chain.last())
            .map_or(0.0, |(a, b)| (a.at - b.at).length());
        return Err((
            line,
            format!(
                "boundary on layer 1 is open: it ends {gap:.3} file units from its start and is not flagged closed (70=1)"
            ),
        ));
    }
    if chain.len() < 3 && chain.iter().all(|v| v.bulge == 0.0) {
        return Err((
            line,
            format!(
                "boundary has {} distinct vertices; a piece needs at least 3",
                chain.len()
            ),
        ));
    }
    Ok(chain)
}

/// An open polyline run backwards: each segment's bulge moves to its new
/// start vertex and changes sign.
fn reverse_open(vertices: &[Vertex]) -> Vec<Vertex> {
    let n = vertices.len();
    (0..n)
        .map(|i| Vertex {
            at: vertices[n - 1 - i].at,
            bulge: if i + 1 < n {
                -vertices[n - 2 - i].bulge
            } else {
                0.0
            },
        })
        .collect()
}

/// A closed ring run backwards (segment i → i+1 becomes i+1 → i).
fn reverse_ring(ring: &[Vertex]) -> Vec<Vertex> {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let at = ring[(n - i) % n].at;
            // The new segment from this vertex is the old segment ending here.
            let old_segment = (2 * n - i - 1) % n;
            Vertex {
                at,
                bulge: -ring[old_segment].bulge,
            }
        })
        .collect()
}

/// Signed area of the ring's polygon (bulges ignored: orientation only).
fn ring_area(ring: &[Vertex]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| ring[i].at.perp_dot(ring[(i + 1) % n].at))
        .sum::<f64>()
        * 0.5
}

/// The full piece from a half stored against a mirror line a–b, which must
/// be a boundary segment: the ring from the line's far end round to its near
/// end, then the same path reflected and reversed.
fn unfold(ring: &[Vertex], a: DVec2, b: DVec2) -> Option<Vec<Vertex>> {
    let n = ring.len();
    let scale = ring
        .iter()
        .map(|v| v.at.abs().max_element())
        .fold(1.0, f64::max);
    let same = |p: DVec2, q: DVec2| (p - q).length() <= 1e-6 * scale;
    let k = (0..n).find(|&k| {
        let (p, q) = (ring[k].at, ring[(k + 1) % n].at);
        (same(p, a) && same(q, b)) || (same(p, b) && same(q, a))
    })?;
    let half: Vec<Vertex> = (0..n).map(|j| ring[(k + 1 + j) % n]).collect();
    let axis = (b - a).normalize();
    let reflect = |p: DVec2| {
        let d = p - a;
        a + 2.0 * axis * d.dot(axis) - d
    };
    let m = n - 1;
    let mut full: Vec<Vertex> = half[..m].to_vec();
    // The half's last vertex (on the line) starts the reflected return; the
    // reflected segment q[j+1] → q[j] has the bulge of p[j] → p[j+1].
    full.push(Vertex {
        at: half[m].at,
        bulge: half[m - 1].bulge,
    });
    for j in (1..m).rev() {
        full.push(Vertex {
            at: reflect(half[j].at),
            bulge: half[j - 1].bulge,
        });
    }
    Some(full)
}

/// Edges of a ring under the placement: straight, or a circular arc where
/// the segment has a bulge.
fn ring_edges(ring: &[Vertex], placement: &Placement2) -> Result<Vec<Edge>, String> {
    let n = ring.len();
    let mut edges = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (ring[i], ring[(i + 1) % n]);
        let (start, end) = (placement.apply(a.at), placement.apply(b.at));
        if a.bulge.abs() < 1e-12 {
            edges.push(Edge::straight(start, end));
            continue;
        }
        if !placement.uniform() {
            return Err(
                "an arc segment (bulge) under a non-uniform INSERT scale is not supported".into(),
            );
        }
        // Bulge β = tan(θ/4), θ the signed sweep (positive counter-
        // clockwise). Centre from the chord middle along the left normal by
        // (c/4)(1 − β²)/β; radius c / (2 sin(θ/2)).
        let mut sweep = 4.0 * a.bulge.atan();
        let d = end - start;
        let chord = d.length();
        if placement.mirrors() {
            sweep = -sweep;
        }
        let beta = (sweep / 4.0).tan();
        let center =
            start + 0.5 * d + d.perp() / chord * (chord / 4.0 * (1.0 - beta * beta) / beta);
        let radius = chord / (2.0 * (sweep / 2.0).sin().abs());
        edges.push(Edge::with_curve(
            start,
            end,
            Curve::Arc {
                center,
                radius,
                sweep,
            },
        ));
    }
    Ok(edges)
}

/// The edge a notch lies on: the nearest, if within 0.5 mm.
fn nearest_edge(edges: &[Edge], p: DVec2) -> Option<usize> {
    edges
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let points = e.sample(e.length() / 32.0);
            let d = points
                .iter()
                .chain(std::iter::once(&e.end))
                .collect::<Vec<_>>()
                .windows(2)
                .map(|w| distance_point_segment(p, *w[0], *w[1]))
                .fold(f64::INFINITY, f64::min);
            (i, d)
        })
        .filter(|&(_, d)| d <= 5e-4)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

fn distance_point_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    (a + t * ab - p).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f64, y: f64, bulge: f64) -> Vertex {
        Vertex {
            at: DVec2::new(x, y),
            bulge,
        }
    }

    #[test]
    fn reversing_a_ring_keeps_its_arcs() {
        // Square with its top edge (2 → 3) a half circle bulging outwards.
        let ring = vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(1.0, 1.0, 1.0),
            v(0.0, 1.0, 0.0),
        ];
        let reversed = reverse_ring(&ring);
        assert_eq!(reversed[0].at, ring[0].at);
        assert_eq!(reversed[1].at, ring[3].at);
        // Segment 3 → 2 reversed carries bulge −1.
        assert_eq!(reversed[1].bulge, -1.0);
        let place = Placement2 {
            base: DVec2::ZERO,
            position: DVec2::ZERO,
            scale: DVec2::ONE,
            rotation: 0.0,
            metres: 1.0,
        };
        let area = |r: &[Vertex]| Panel::new("p", ring_edges(r, &place).unwrap()).signed_area();
        let exact = 1.0 + std::f64::consts::PI / 8.0;
        assert!((area(&ring) - exact).abs() < 1e-12, "{}", area(&ring));
        assert!((area(&reversed) + exact).abs() < 1e-12);
    }

    #[test]
    fn unfolding_mirrors_the_half_across_the_fold() {
        // Right half of a 2 × 1 rectangle, fold along x = 0 (edge 3 → 0).
        let ring = vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(1.0, 1.0, 0.0),
            v(0.0, 1.0, 0.0),
        ];
        let full = unfold(&ring, DVec2::new(0.0, 1.0), DVec2::new(0.0, 0.0)).unwrap();
        let points: Vec<DVec2> = full.iter().map(|v| v.at).collect();
        assert_eq!(
            points,
            vec![
                DVec2::new(0.0, 0.0),
                DVec2::new(1.0, 0.0),
                DVec2::new(1.0, 1.0),
                DVec2::new(0.0, 1.0),
                DVec2::new(-1.0, 1.0),
                DVec2::new(-1.0, 0.0),
            ]
        );
        assert!((ring_area(&full) - 2.0).abs() < 1e-12);
    }
}
