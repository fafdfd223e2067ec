//! SVG pattern sheets: every closed outline is a pattern panel.
//!
//! What counts as an outline: `<path>` (commands M L H V C S Q T A Z, absolute
//! and relative), `<polygon>` and `<rect>` (rounded corners too), with every
//! `transform` on the element and its ancestors applied. Units come from the
//! root's `width`/`height` and `viewBox` (mm, cm, in, pt, pc, px at 96 per
//! inch; no size means px). The sheet's y axis points down; panels are
//! flipped to v up and moved so that their bounding box starts at (0, 0).
//!
//! Grouping: the innermost `<g>` around an outline is its part (the document
//! for top-level shapes). In a part, an outline inside another is a hole of
//! it (a fish-eye dart drawn as an outline, a cut-out). Open paths are
//! internal lines (hems, fold lines): counted in [`Pattern::ignored`] when
//! their part has a closed outline, and an error ("open outline") when it
//! has none. Shapes whose class marks them as annotation (FreeSewing's
//! `mark`, `note`, `help`, `logo`, `dimension`, `hidden`, `text`, and `sa`
//! for a seam-allowance line) are counted and skipped, as are circles,
//! ellipses, text and images. `<defs>`, `<marker>`, `<symbol>`, `<clipPath>`,
//! `<mask>` and `<pattern>` are not drawn, so not read. A `<use>` that would
//! draw an outline is an error (inline it); other `<use>`s are counted.
//!
//! Naming: a part with one panel gives it the group's id (FreeSewing's
//! `fs-stack-<stack>-part-<name>` gives `<name>`), or its class; otherwise
//! the element's id, then `<group>.<k>`, then `outline<k>`. Edges: one per
//! drawing command, numbered from 0 at the outline's first point in drawing
//! order, zero-length segments left out; a closing `Z` that draws a line is
//! the last edge; an elliptical arc (or a circular one under a non-uniform
//! transform) becomes one cubic edge per quarter turn. Each edge's label is
//! `<panel>:<index>` (`<panel>:hole<h>:<index>` in holes); scene files name
//! seams with these. SVG has no stitches.

use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_2, TAU};
use std::path::Path;
use std::str::FromStr;

use glam::DVec2;
use muslin_core::pattern::{Curve, Edge, Panel, Pattern};
use roxmltree::{Document, Node, NodeId};
use svgtypes::{Length, LengthUnit, PathParser, PathSegment};

use crate::error::FormatError;

/// Reads an SVG pattern sheet.
pub fn read_svg(path: &Path) -> Result<Pattern, FormatError> {
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::io(path, e))?;
    parse_svg(&text, path)
}

/// Metres per CSS pixel (96 px per inch).
const METRES_PER_PX: f64 = 0.0254 / 96.0;

/// Segments shorter than this are dropped [m].
const MIN_EDGE_LENGTH: f64 = 1e-9;

/// Classes of shapes that are annotation, not cut lines (FreeSewing's
/// classes; `sa` is the seam-allowance line drawn beside the seam line).
const ANNOTATION_CLASSES: [&str; 9] = [
    "mark",
    "note",
    "help",
    "logo",
    "dimension",
    "hidden",
    "text",
    "sa",
    "scalebox",
];

/// Elements whose content is not drawn where it stands.
const NOT_DRAWN: [&str; 13] = [
    "defs",
    "marker",
    "symbol",
    "clipPath",
    "mask",
    "pattern",
    "style",
    "script",
    "metadata",
    "title",
    "desc",
    "linearGradient",
    "radialGradient",
];

/// Parses SVG text; `path` names the file in errors.
pub fn parse_svg(text: &str, path: &Path) -> Result<Pattern, FormatError> {
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = Document::parse_with_options(text, options).map_err(|e| {
        FormatError::at_line(path, e.pos().row as usize, format!("invalid XML: {e}"))
    })?;
    let root = doc.root_element();
    let mut reader = Reader {
        path,
        doc: &doc,
        pattern: Pattern::default(),
        parts: Vec::new(),
        part_of_group: HashMap::new(),
    };
    if root.tag_name().name() != "svg" {
        return Err(reader.error_at(
            root,
            format!(
                "expected an <svg> root element, found <{}>",
                root.tag_name().name()
            ),
        ));
    }
    let scale = reader.document_scale(root)?;
    // Sheet (x right, y down) to panel plane (u right, v up), in metres.
    let sheet = Affine([scale, 0.0, 0.0, -scale, 0.0, 0.0]);
    reader.walk(root, sheet, None)?;
    reader.pattern.name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    reader.build_panels()?;
    reader
        .pattern
        .validate()
        .map_err(|e| FormatError::whole(path, e.to_string()))?;
    Ok(reader.pattern)
}

/// A 2D affine map as SVG writes it: x' = a x + c y + e, y' = b x + d y + f.
#[derive(Clone, Copy, Debug)]
struct Affine([f64; 6]);

impl Affine {
    fn apply(&self, p: DVec2) -> DVec2 {
        let [a, b, c, d, e, f] = self.0;
        DVec2::new(a * p.x + c * p.y + e, b * p.x + d * p.y + f)
    }

    /// `self ∘ inner`: first `inner`, then `self`.
    fn then(&self, inner: &Affine) -> Affine {
        let [a, b, c, d, e, f] = self.0;
        let [a2, b2, c2, d2, e2, f2] = inner.0;
        Affine([
            a * a2 + c * b2,
            b * a2 + d * b2,
            a * c2 + c * d2,
            b * c2 + d * d2,
            a * e2 + c * f2 + e,
            b * e2 + d * f2 + f,
        ])
    }

    fn det(&self) -> f64 {
        let [a, b, c, d, ..] = self.0;
        a * d - b * c
    }

    /// Scale factor when the map is a similarity (rotation, uniform scale,
    /// maybe a reflection), which maps circles to circles.
    fn similarity_scale(&self) -> Option<f64> {
        let [a, b, c, d, ..] = self.0;
        let (u, v) = (DVec2::new(a, b), DVec2::new(c, d));
        let (lu, lv) = (u.length(), v.length());
        let tol = 1e-9 * lu.max(lv);
        ((lu - lv).abs() <= tol && u.dot(v).abs() <= tol * lu.max(lv)).then_some(lu)
    }
}

/// A drawing segment in user units, before the transform.
#[derive(Clone, Copy, Debug)]
enum Segment {
    Line(DVec2, DVec2),
    Quadratic(DVec2, DVec2, DVec2),
    Cubic(DVec2, DVec2, DVec2, DVec2),
    /// SVG endpoint arc: from, radii, x-axis rotation [rad], flags, to.
    Arc {
        from: DVec2,
        radii: DVec2,
        rotation: f64,
        large_arc: bool,
        sweep: bool,
        to: DVec2,
    },
}

/// One subpath: its segments and whether `Z` closed it.
struct Subpath {
    segments: Vec<Segment>,
    closed: bool,
}

/// Where a shape came from, for names and errors.
#[derive(Clone)]
struct Source {
    node: NodeId,
    id: Option<String>,
}

struct Outline {
    source: Source,
    edges: Vec<Edge>,
}

struct OpenLine {
    source: Source,
    /// Distance from its end back to its start [m].
    gap: f64,
}

/// The shapes of one part (innermost group).
struct Part {
    name: Option<String>,
    outlines: Vec<Outline>,
    open: Vec<OpenLine>,
}

struct Reader<'a, 'input> {
    path: &'a Path,
    doc: &'a Document<'input>,
    pattern: Pattern,
    parts: Vec<Part>,
    part_of_group: HashMap<Option<NodeId>, usize>,
}

impl<'input> Reader<'_, 'input> {
    fn line_of(&self, node: Node) -> usize {
        self.doc.text_pos_at(node.range().start).row as usize
    }

    fn describe(node: Node) -> String {
        match node.attribute("id") {
            Some(id) => format!("<{} id=\"{id}\">", node.tag_name().name()),
            None => format!("<{}>", node.tag_name().name()),
        }
    }

    fn error_at(&self, node: Node, message: impl Into<String>) -> FormatError {
        FormatError::at_line(
            self.path,
            self.line_of(node),
            format!("{}: {}", Reader::describe(node), message.into()),
        )
    }

    /// Metres per user unit, from width/height and viewBox.
    fn document_scale(&mut self, root: Node) -> Result<f64, FormatError> {
        let length_m = |name: &str| -> Result<Option<f64>, FormatError> {
            let Some(text) = root.attribute(name) else {
                return Ok(None);
            };
            let length = Length::from_str(text).map_err(|e| {
                self.error_at(root, format!("{name}=\"{text}\" is not a length: {e}"))
            })?;
            let per_unit = match length.unit {
                LengthUnit::None | LengthUnit::Px => METRES_PER_PX,
                LengthUnit::Mm => 1e-3,
                LengthUnit::Cm => 1e-2,
                LengthUnit::In => 0.0254,
                LengthUnit::Pt => 0.0254 / 72.0,
                LengthUnit::Pc => 0.0254 / 6.0,
                LengthUnit::Em | LengthUnit::Ex | LengthUnit::Percent => {
                    return Err(self.error_at(
                        root,
                        format!(
                            "unsupported unit in {name}=\"{text}\": a pattern sheet needs an absolute size in mm, cm, in, pt, pc or px"
                        ),
                    ))
                }
            };
            if !(length.number.is_finite() && length.number > 0.0) {
                return Err(
                    self.error_at(root, format!("{name}=\"{text}\" must be a positive length"))
                );
            }
            Ok(Some(length.number * per_unit))
        };
        let (width, height) = (length_m("width")?, length_m("height")?);
        let view_box = match root.attribute("viewBox") {
            None => None,
            Some(text) => {
                let vb = svgtypes::ViewBox::from_str(text).map_err(|e| {
                    self.error_at(root, format!("viewBox=\"{text}\" is not 4 numbers: {e:?}"))
                })?;
                if !(vb.w > 0.0 && vb.h > 0.0) {
                    return Err(self.error_at(
                        root,
                        format!("viewBox=\"{text}\" must have a positive width and height"),
                    ));
                }
                Some(vb)
            }
        };
        if width.is_none() && height.is_none() {
            self.pattern
                .warnings
                .push("the <svg> has no width or height: user units taken as px (1/96 in)".into());
        }
        let Some(vb) = view_box else {
            // Without a viewBox, user units are px whatever the size says.
            return Ok(METRES_PER_PX);
        };
        let scale = match (width, height) {
            (Some(w), Some(h)) => {
                let (sx, sy) = (w / vb.w, h / vb.h);
                if (sx / sy - 1.0).abs() > 1e-3 {
                    self.pattern.warnings.push(format!(
                        "width/height and viewBox differ in aspect ratio; using the smaller scale ({} m per unit)",
                        sx.min(sy)
                    ));
                }
                sx.min(sy)
            }
            (Some(w), None) => w / vb.w,
            (None, Some(h)) => h / vb.h,
            (None, None) => METRES_PER_PX,
        };
        Ok(scale)
    }

    fn transform_of(&self, node: Node) -> Result<Affine, FormatError> {
        match node.attribute("transform") {
            None => Ok(Affine([1.0, 0.0, 0.0, 1.0, 0.0, 0.0])),
            Some(text) => {
                let t = svgtypes::Transform::from_str(text).map_err(|e| {
                    self.error_at(
                        node,
                        format!("transform=\"{text}\" is not a transform list: {e}"),
                    )
                })?;
                Ok(Affine([t.a, t.b, t.c, t.d, t.e, t.f]))
            }
        }
    }

    fn is_hidden(node: Node) -> bool {
        node.attribute("display") == Some("none")
            || node.attribute("style").is_some_and(|s| {
                s.split(';').any(|decl| {
                    let mut kv = decl.splitn(2, ':');
                    kv.next().map(str::trim) == Some("display")
                        && kv.next().map(str::trim) == Some("none")
                })
            })
    }

    fn walk(
        &mut self,
        node: Node<'_, 'input>,
        parent: Affine,
        group: Option<Node<'_, 'input>>,
    ) -> Result<(), FormatError> {
        for child in node.children().filter(Node::is_element) {
            let tag = child.tag_name();
            if tag
                .namespace()
                .is_some_and(|ns| ns != "http://www.w3.org/2000/svg")
            {
                continue; // editor metadata (sodipodi:namedview…)
            }
            let name = tag.name();
            if NOT_DRAWN.contains(&name) {
                continue;
            }
            if Reader::is_hidden(child) {
                self.pattern.ignored.add("hidden elements", 1);
                continue;
            }
            let transform = parent.then(&self.transform_of(child)?);
            match name {
                "g" => self.walk(child, transform, Some(child))?,
                "a" | "switch" | "svg" => self.walk(child, transform, group)?,
                "path" | "polygon" | "rect" | "polyline" | "line" => {
                    self.shape(child, transform, group)?
                }
                "circle" | "ellipse" => self.pattern.ignored.add("circles and ellipses", 1),
                "text" => self.pattern.ignored.add("text elements", 1),
                "image" => self.pattern.ignored.add("images", 1),
                "use" => self.use_element(child)?,
                other => self.pattern.ignored.add(format!("<{other}> elements"), 1),
            }
        }
        Ok(())
    }

    /// A `<use>` that would draw an outline is an error; others are counted.
    fn use_element(&mut self, node: Node) -> Result<(), FormatError> {
        let href = node
            .attribute("href")
            .or_else(|| node.attribute(("http://www.w3.org/1999/xlink", "href")))
            .unwrap_or("");
        let target = href.strip_prefix('#').and_then(|id| {
            self.doc
                .descendants()
                .find(|n| n.attribute("id") == Some(id))
        });
        if let Some(target) = target {
            let draws_outline = target.descendants().any(|n| {
                matches!(n.tag_name().name(), "path" | "polygon" | "rect")
                    && !Reader::annotation_class(n)
            });
            if draws_outline {
                return Err(self.error_at(
                    node,
                    format!(
                        "<use> of {} draws an outline, which is not supported: copy the shape into the pattern instead of referencing it",
                        Reader::describe(target)
                    ),
                ));
            }
        }
        self.pattern.ignored.add("<use> elements (not outlines)", 1);
        Ok(())
    }

    fn annotation_class(node: Node) -> bool {
        node.attribute("class").is_some_and(|c| {
            c.split_whitespace()
                .any(|c| ANNOTATION_CLASSES.contains(&c))
        })
    }

    fn group_name(group: Node) -> Option<String> {
        if let Some(id) = group.attribute("id") {
            // FreeSewing: fs-stack-<stack>-part-<part>.
            if let Some(rest) = id.strip_prefix("fs-stack-") {
                if let Some(k) = rest.find("-part-") {
                    return Some(rest[k + "-part-".len()..].to_string());
                }
            }
            return Some(id.to_string());
        }
        group.attribute("class").map(str::to_string)
    }

    fn part_index(&mut self, group: Option<Node>) -> usize {
        let key = group.map(|g| g.id());
        if let Some(&i) = self.part_of_group.get(&key) {
            return i;
        }
        self.parts.push(Part {
            name: group.and_then(Reader::group_name),
            outlines: Vec::new(),
            open: Vec::new(),
        });
        self.part_of_group.insert(key, self.parts.len() - 1);
        self.parts.len() - 1
    }

    fn shape(
        &mut self,
        node: Node<'_, 'input>,
        transform: Affine,
        group: Option<Node<'_, 'input>>,
    ) -> Result<(), FormatError> {
        if Reader::annotation_class(node) {
            self.pattern
                .ignored
                .add("annotation shapes (mark, note, sa…)", 1);
            return Ok(());
        }
        let subpaths = match node.tag_name().name() {
            "path" => self.path_data(node)?,
            "polygon" | "polyline" => {
                let points = self.points(node)?;
                let closed = node.tag_name().name() == "polygon";
                vec![polyline(&points, closed)]
            }
            "line" => {
                let coordinate = |name| self.number_attribute(node, name, 0.0);
                let (a, b) = (
                    DVec2::new(coordinate("x1")?, coordinate("y1")?),
                    DVec2::new(coordinate("x2")?, coordinate("y2")?),
                );
                vec![polyline(&[a, b], false)]
            }
            _ => vec![self.rect(node)?],
        };
        let source = Source {
            node: node.id(),
            id: node.attribute("id").map(str::to_string),
        };
        let part = self.part_index(group);
        for subpath in subpaths {
            if subpath.segments.is_empty() {
                continue;
            }
            let (edges, gap) = convert_subpath(&subpath, &transform);
            if edges.is_empty() {
                self.pattern.ignored.add("zero-length paths", 1);
            } else if gap.is_none() {
                self.parts[part].outlines.push(Outline {
                    source: source.clone(),
                    edges,
                });
            } else {
                self.parts[part].open.push(OpenLine {
                    source: source.clone(),
                    gap: gap.unwrap_or(0.0),
                });
            }
        }
        Ok(())
    }

    fn number_attribute(&self, node: Node, name: &str, default: f64) -> Result<f64, FormatError> {
        match node.attribute(name) {
            None => Ok(default),
            Some(text) => Length::from_str(text)
                .ok()
                .filter(|l| {
                    matches!(l.unit, LengthUnit::None | LengthUnit::Px) && l.number.is_finite()
                })
                .map(|l| l.number)
                .ok_or_else(|| {
                    self.error_at(
                        node,
                        format!("{name}=\"{text}\": expected a number in user units"),
                    )
                }),
        }
    }

    fn points(&self, node: Node) -> Result<Vec<DVec2>, FormatError> {
        let text = node.attribute("points").unwrap_or("");
        let numbers: Vec<f64> = svgtypes::NumberListParser::from(text)
            .collect::<Result<_, _>>()
            .map_err(|e| {
                self.error_at(
                    node,
                    format!("points=\"{text}\" is not a list of numbers: {e}"),
                )
            })?;
        if !numbers.len().is_multiple_of(2) {
            return Err(self.error_at(
                node,
                format!("points has {} numbers; expected x y pairs", numbers.len()),
            ));
        }
        Ok(numbers.chunks(2).map(|c| DVec2::new(c[0], c[1])).collect())
    }

    fn rect(&self, node: Node) -> Result<Subpath, FormatError> {
        let value = |name| self.number_attribute(node, name, 0.0);
        let (x, y, w, h) = (value("x")?, value("y")?, value("width")?, value("height")?);
        if !(w > 0.0 && h > 0.0) {
            return Err(self.error_at(
                node,
                format!("a rect outline needs a positive width and height, found {w} × {h}"),
            ));
        }
        // SVG 1.1 §9.2: a missing rx/ry takes the other's value; each is at
        // most half the side.
        let (rx, ry) = match (node.attribute("rx"), node.attribute("ry")) {
            (None, None) => (0.0, 0.0),
            (Some(_), None) => (value("rx")?, value("rx")?),
            (None, Some(_)) => (value("ry")?, value("ry")?),
            _ => (value("rx")?, value("ry")?),
        };
        let (rx, ry) = (rx.clamp(0.0, w / 2.0), ry.clamp(0.0, h / 2.0));
        if rx == 0.0 || ry == 0.0 {
            let corners = [
                DVec2::new(x, y),
                DVec2::new(x + w, y),
                DVec2::new(x + w, y + h),
                DVec2::new(x, y + h),
            ];
            return Ok(polyline(&corners, true));
        }
        let p = |px: f64, py: f64| DVec2::new(px, py);
        let corner = |from: DVec2, to: DVec2| Segment::Arc {
            from,
            radii: DVec2::new(rx, ry),
            rotation: 0.0,
            large_arc: false,
            sweep: true,
            to,
        };
        let segments = vec![
            Segment::Line(p(x + rx, y), p(x + w - rx, y)),
            corner(p(x + w - rx, y), p(x + w, y + ry)),
            Segment::Line(p(x + w, y + ry), p(x + w, y + h - ry)),
            corner(p(x + w, y + h - ry), p(x + w - rx, y + h)),
            Segment::Line(p(x + w - rx, y + h), p(x + rx, y + h)),
            corner(p(x + rx, y + h), p(x, y + h - ry)),
            Segment::Line(p(x, y + h - ry), p(x, y + ry)),
            corner(p(x, y + ry), p(x + rx, y)),
        ];
        Ok(Subpath {
            segments: segments
                .into_iter()
                .filter(|s| !matches!(s, Segment::Line(a, b) if a == b))
                .collect(),
            closed: true,
        })
    }

    /// The subpaths of a `<path>`'s `d`, in absolute user coordinates.
    fn path_data(&self, node: Node) -> Result<Vec<Subpath>, FormatError> {
        let d = node.attribute("d").unwrap_or("");
        let mut subpaths: Vec<Subpath> = Vec::new();
        let mut current = DVec2::ZERO;
        let mut start = DVec2::ZERO;
        // The previous segment's last control point, for S and T.
        let mut last_cubic: Option<DVec2> = None;
        let mut last_quadratic: Option<DVec2> = None;
        for item in PathParser::from(d) {
            let segment = item.map_err(|e| self.path_error(node, d, &e))?;
            let abs = segment.is_abs();
            let at = |x: f64, y: f64| {
                if abs {
                    DVec2::new(x, y)
                } else {
                    current + DVec2::new(x, y)
                }
            };
            let push = |subpaths: &mut Vec<Subpath>, s: Segment| {
                if subpaths.last().is_none_or(|sp| sp.closed) {
                    // Drawing after Z (or with no M) starts a new subpath at
                    // the current point.
                    subpaths.push(Subpath {
                        segments: Vec::new(),
                        closed: false,
                    });
                }
                if let Some(sp) = subpaths.last_mut() {
                    sp.segments.push(s);
                }
            };
            let (mut next_cubic, mut next_quadratic) = (None, None);
            match segment {
                PathSegment::MoveTo { x, y, .. } => {
                    current = at(x, y);
                    start = current;
                    subpaths.push(Subpath {
                        segments: Vec::new(),
                        closed: false,
                    });
                }
                PathSegment::LineTo { x, y, .. } => {
                    let to = at(x, y);
                    push(&mut subpaths, Segment::Line(current, to));
                    current = to;
                }
                PathSegment::HorizontalLineTo { x, .. } => {
                    let to = DVec2::new(if abs { x } else { current.x + x }, current.y);
                    push(&mut subpaths, Segment::Line(current, to));
                    current = to;
                }
                PathSegment::VerticalLineTo { y, .. } => {
                    let to = DVec2::new(current.x, if abs { y } else { current.y + y });
                    push(&mut subpaths, Segment::Line(current, to));
                    current = to;
                }
                PathSegment::CurveTo {
                    x1,
                    y1,
                    x2,
                    y2,
                    x,
                    y,
                    ..
                } => {
                    let (c1, c2, to) = (at(x1, y1), at(x2, y2), at(x, y));
                    push(&mut subpaths, Segment::Cubic(current, c1, c2, to));
                    next_cubic = Some(c2);
                    current = to;
                }
                PathSegment::SmoothCurveTo { x2, y2, x, y, .. } => {
                    let c1 = last_cubic.map_or(current, |c| 2.0 * current - c);
                    let (c2, to) = (at(x2, y2), at(x, y));
                    push(&mut subpaths, Segment::Cubic(current, c1, c2, to));
                    next_cubic = Some(c2);
                    current = to;
                }
                PathSegment::Quadratic { x1, y1, x, y, .. } => {
                    let (c, to) = (at(x1, y1), at(x, y));
                    push(&mut subpaths, Segment::Quadratic(current, c, to));
                    next_quadratic = Some(c);
                    current = to;
                }
                PathSegment::SmoothQuadratic { x, y, .. } => {
                    let c = last_quadratic.map_or(current, |c| 2.0 * current - c);
                    let to = at(x, y);
                    push(&mut subpaths, Segment::Quadratic(current, c, to));
                    next_quadratic = Some(c);
                    current = to;
                }
                PathSegment::EllipticalArc {
                    rx,
                    ry,
                    x_axis_rotation,
                    large_arc,
                    sweep,
                    x,
                    y,
                    ..
                } => {
                    let to = at(x, y);
                    let segment = if rx == 0.0 || ry == 0.0 {
                        Segment::Line(current, to) // SVG F.6.2: radius 0 is a line
                    } else {
                        Segment::Arc {
                            from: current,
                            radii: DVec2::new(rx.abs(), ry.abs()),
                            rotation: x_axis_rotation.to_radians(),
                            large_arc,
                            sweep,
                            to,
                        }
                    };
                    push(&mut subpaths, segment);
                    current = to;
                }
                PathSegment::ClosePath { .. } => {
                    if let Some(sp) = subpaths.last_mut().filter(|sp| !sp.closed) {
                        if current != start {
                            sp.segments.push(Segment::Line(current, start));
                        }
                        sp.closed = true;
                    }
                    current = start;
                }
            }
            last_cubic = next_cubic;
            last_quadratic = next_quadratic;
        }
        Ok(subpaths)
    }

    fn path_error(&self, node: Node, d: &str, e: &svgtypes::Error) -> FormatError {
        let at_char = |pos: usize| d.chars().nth(pos.saturating_sub(1));
        let message = match *e {
            svgtypes::Error::UnexpectedData(pos) | svgtypes::Error::InvalidNumber(pos) => {
                match at_char(pos) {
                    Some(c)
                        if c.is_ascii_alphabetic()
                            && !"eE".contains(c)
                            && at_command_position(d, pos) =>
                    {
                        format!(
                        "unknown path command '{c}' at character {pos} of d; expected one of M L H V C S Q T A Z (or lower case)"
                        )
                    }
                    Some(c) => format!(
                        "malformed path data at character {pos} of d ('{c}'): expected a command letter or a number"
                    ),
                    None => format!("malformed path data at character {pos} of d: {e}"),
                }
            }
            svgtypes::Error::UnexpectedEndOfStream => {
                "malformed path data: d ends in the middle of a command (missing coordinates)"
                    .to_string()
            }
            _ => format!("malformed path data: {e}"),
        };
        self.error_at(node, message)
    }

    /// Turns each part's outlines into panels (with holes) and checks that
    /// every part with open lines has an outline.
    fn build_panels(&mut self) -> Result<(), FormatError> {
        let mut used_names: HashMap<String, usize> = HashMap::new();
        let mut unnamed = 0;
        let parts = std::mem::take(&mut self.parts);
        for part in parts {
            if part.outlines.is_empty() {
                if let Some(open) = part.open.first() {
                    let node = self
                        .doc
                        .get_node(open.source.node)
                        .unwrap_or(self.doc.root_element());
                    return Err(self.error_at(
                        node,
                        format!(
                            "open outline: the path ends {:.2} mm from where it starts, and its group has no closed outline; close it with Z or end it on its first point",
                            open.gap * 1e3
                        ),
                    ));
                }
                continue;
            }
            self.pattern
                .ignored
                .add("open paths (internal lines)", part.open.len());
            let rings: Vec<Vec<DVec2>> = part
                .outlines
                .iter()
                .map(|o| {
                    let perimeter: f64 = o.edges.iter().map(Edge::length).sum();
                    o.edges
                        .iter()
                        .flat_map(|e| e.sample(perimeter / 400.0))
                        .collect()
                })
                .collect();
            let areas: Vec<f64> = rings
                .iter()
                .map(|r| muslin_core::Contour::signed_area(r).abs())
                .collect();
            // containers[i]: the outlines that hold outline i inside.
            let containers: Vec<Vec<usize>> = (0..rings.len())
                .map(|i| {
                    (0..rings.len())
                        .filter(|&j| {
                            // Most of i's points inside j (points on j's
                            // boundary, e.g. a shared corner, count either way).
                            let inside = rings[i]
                                .iter()
                                .filter(|p| point_in_ring(&rings[j], **p))
                                .count();
                            j != i && areas[j] > areas[i] && 2 * inside > rings[i].len()
                        })
                        .collect()
                })
                .collect();
            let mut panel_of_outline: Vec<Option<usize>> = vec![None; rings.len()];
            let mut panels: Vec<Panel> = Vec::new();
            // Even nesting depth: a panel; odd: a hole.
            let is_panel = |i: usize| containers[i].len().is_multiple_of(2);
            let mut element_of_panel: Vec<usize> = Vec::new();
            for (i, slot) in panel_of_outline.iter_mut().enumerate() {
                if is_panel(i) {
                    *slot = Some(panels.len());
                    element_of_panel.push(i);
                    panels.push(Panel::new(String::new(), part.outlines[i].edges.clone()));
                }
            }
            for (i, around) in containers.iter().enumerate() {
                if is_panel(i) {
                    continue;
                }
                // Hole of the smallest panel outline around it.
                let owner = around
                    .iter()
                    .filter(|&&j| panel_of_outline[j].is_some())
                    .min_by(|&&a, &&b| areas[a].total_cmp(&areas[b]));
                if let Some(&j) = owner {
                    let p = panel_of_outline[j].unwrap_or(0);
                    panels[p].holes.push(part.outlines[i].edges.clone());
                }
            }
            let single = panels.len() == 1;
            for (k, panel) in panels.iter_mut().enumerate() {
                let outline = &part.outlines[element_of_panel[k]];
                let same_element = part
                    .outlines
                    .iter()
                    .filter(|o| o.source.node == outline.source.node)
                    .count();
                let base = match (&part.name, &outline.source.id) {
                    (Some(group), _) if single => group.clone(),
                    (_, Some(id)) if same_element == 1 => id.clone(),
                    (Some(group), _) => format!("{group}.{}", k + 1),
                    (None, Some(id)) => format!("{id}.{}", k + 1),
                    (None, None) => {
                        unnamed += 1;
                        format!("outline{unnamed}")
                    }
                };
                let count = used_names.entry(base.clone()).or_insert(0);
                *count += 1;
                panel.name = if *count == 1 {
                    base
                } else {
                    format!("{base}#{count}")
                };
                finish_panel(panel);
            }
            self.pattern.panels.extend(panels);
        }
        if self.pattern.panels.is_empty() {
            return Err(FormatError::whole(
                self.path,
                "no closed outline found: expected <path> (closed with Z or ending on its first point), <polygon> or <rect> elements",
            ));
        }
        Ok(())
    }
}

/// Whether character `pos` (from 1) of path data `d` is where a command
/// letter may stand: the numbers since the last command fill whole
/// argument groups of that command.
fn at_command_position(d: &str, pos: usize) -> bool {
    let prefix: String = d.chars().take(pos.saturating_sub(1)).collect();
    let Some((k, command)) = prefix
        .char_indices()
        .rev()
        .find(|(_, c)| "MLHVCSQTAZmlhvcsqtaz".contains(*c))
    else {
        return true;
    };
    let arity = match command.to_ascii_uppercase() {
        'M' | 'L' | 'T' => 2,
        'H' | 'V' => 1,
        'C' => 6,
        'S' | 'Q' => 4,
        'A' => 7,
        _ => 0,
    };
    let numbers = svgtypes::NumberListParser::from(&prefix[k + command.len_utf8()..])
        .take_while(Result::is_ok)
        .count();
    if arity == 0 {
        numbers == 0
    } else {
        numbers >= arity && numbers % arity == 0
    }
}

fn polyline(points: &[DVec2], closed: bool) -> Subpath {
    let mut segments: Vec<Segment> = points
        .windows(2)
        .map(|w| Segment::Line(w[0], w[1]))
        .collect();
    if closed && points.len() > 2 && points[0] != points[points.len() - 1] {
        segments.push(Segment::Line(points[points.len() - 1], points[0]));
    }
    Subpath { segments, closed }
}

/// Edges of a subpath in the panel plane [m], and `None` when it is closed
/// or `Some(gap)` [m] when it is open.
fn convert_subpath(subpath: &Subpath, transform: &Affine) -> (Vec<Edge>, Option<f64>) {
    let mut edges: Vec<Edge> = Vec::new();
    for segment in &subpath.segments {
        match *segment {
            Segment::Line(a, b) => {
                edges.push(Edge::straight(transform.apply(a), transform.apply(b)))
            }
            Segment::Quadratic(a, c, b) => edges.push(Edge::with_curve(
                transform.apply(a),
                transform.apply(b),
                Curve::Quadratic {
                    control: transform.apply(c),
                },
            )),
            Segment::Cubic(a, c1, c2, b) => edges.push(Edge::with_curve(
                transform.apply(a),
                transform.apply(b),
                Curve::Cubic {
                    control1: transform.apply(c1),
                    control2: transform.apply(c2),
                },
            )),
            Segment::Arc {
                from,
                radii,
                rotation,
                large_arc,
                sweep,
                to,
            } => edges.extend(arc_edges(
                from, radii, rotation, large_arc, sweep, to, transform,
            )),
        }
    }
    edges.retain(|e| e.length() >= MIN_EDGE_LENGTH);
    if edges.is_empty() {
        return (edges, Some(0.0));
    }
    // Make corners shared exactly (dropped zero-length pieces leave gaps of
    // under MIN_EDGE_LENGTH).
    for i in 1..edges.len() {
        edges[i].start = edges[i - 1].end;
    }
    let first = edges[0].start;
    let last = edges[edges.len() - 1].end;
    let size = edges
        .iter()
        .map(|e| (e.end - first).length())
        .fold(0.0, f64::max);
    let gap = (last - first).length();
    if subpath.closed || gap <= 1e-6 * size.max(MIN_EDGE_LENGTH) {
        let n = edges.len();
        edges[n - 1].end = first;
        (edges, None)
    } else {
        (edges, Some(gap))
    }
}

/// An SVG endpoint arc (in user units) as panel edges: one circular arc
/// when the transform keeps it a circle, else a cubic per quarter turn.
/// Centre parameterisation from SVG 1.1 implementation notes F.6.5–F.6.6.
fn arc_edges(
    from: DVec2,
    radii: DVec2,
    rotation: f64,
    large_arc: bool,
    sweep: bool,
    to: DVec2,
    transform: &Affine,
) -> Vec<Edge> {
    if from == to {
        return Vec::new(); // F.6.2: same end points, no arc
    }
    let (cos, sin) = (rotation.cos(), rotation.sin());
    let rotate = |v: DVec2| DVec2::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y);
    let unrotate = |v: DVec2| DVec2::new(cos * v.x + sin * v.y, -sin * v.x + cos * v.y);
    // F.6.5.1: the midpoint frame.
    let p = unrotate((from - to) / 2.0);
    let mut r = radii;
    // F.6.6.2: scale radii up when too small to reach.
    let lambda = (p.x / r.x).powi(2) + (p.y / r.y).powi(2);
    if lambda > 1.0 {
        r *= lambda.sqrt();
    }
    let (rx2, ry2, px2, py2) = (r.x * r.x, r.y * r.y, p.x * p.x, p.y * p.y);
    let numerator = (rx2 * ry2 - rx2 * py2 - ry2 * px2).max(0.0);
    let mut k = (numerator / (rx2 * py2 + ry2 * px2)).sqrt();
    if large_arc == sweep {
        k = -k;
    }
    let c_prime = DVec2::new(k * r.x * p.y / r.y, -k * r.y * p.x / r.x);
    let center = rotate(c_prime) + (from + to) / 2.0;
    let angle = |v: DVec2| v.y.atan2(v.x);
    let theta1 = angle(DVec2::new((p.x - c_prime.x) / r.x, (p.y - c_prime.y) / r.y));
    let theta2 = angle(DVec2::new(
        (-p.x - c_prime.x) / r.x,
        (-p.y - c_prime.y) / r.y,
    ));
    let mut delta = (theta2 - theta1).rem_euclid(TAU);
    if !sweep && delta > 0.0 {
        delta -= TAU;
    }
    let (start, end) = (transform.apply(from), transform.apply(to));
    if let (Some(scale), true) = (
        transform.similarity_scale(),
        (r.x - r.y).abs() <= 1e-9 * r.x,
    ) {
        let sign = transform.det().signum();
        return vec![Edge::with_curve(
            start,
            end,
            Curve::Arc {
                center: transform.apply(center),
                radius: r.x * scale,
                sweep: delta * sign,
            },
        )];
    }
    // Elliptical: cubic pieces of at most a quarter turn, each exact at its
    // ends; handle length 4/3 tan(Δ/4) (the standard circle fit).
    let pieces = (delta.abs() / FRAC_PI_2 - 1e-9).ceil().max(1.0) as usize;
    let step = delta / pieces as f64;
    let handle = 4.0 / 3.0 * (step / 4.0).tan();
    let at = |theta: f64| center + rotate(DVec2::new(r.x * theta.cos(), r.y * theta.sin()));
    let tangent = |theta: f64| rotate(DVec2::new(-r.x * theta.sin(), r.y * theta.cos()));
    (0..pieces)
        .map(|i| {
            let (t0, t1) = (theta1 + step * i as f64, theta1 + step * (i + 1) as f64);
            let (a, b) = (
                if i == 0 { from } else { at(t0) },
                if i + 1 == pieces { to } else { at(t1) },
            );
            Edge::with_curve(
                transform.apply(a),
                transform.apply(b),
                Curve::Cubic {
                    control1: transform.apply(a + tangent(t0) * handle),
                    control2: transform.apply(b - tangent(t1) * handle),
                },
            )
        })
        .collect()
}

fn point_in_ring(ring: &[DVec2], p: DVec2) -> bool {
    let mut inside = false;
    let n = ring.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (ring[i], ring[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Moves a panel so its bounding box starts at (0, 0) and labels its edges.
fn finish_panel(panel: &mut Panel) {
    let min = panel
        .edges
        .iter()
        .flat_map(|e| e.sample(e.length() / 64.0))
        .fold(DVec2::splat(f64::INFINITY), DVec2::min);
    let shift = |e: &mut Edge| {
        e.start -= min;
        e.end -= min;
        match &mut e.curve {
            Curve::Straight => {}
            Curve::Quadratic { control } => *control -= min,
            Curve::Cubic { control1, control2 } => {
                *control1 -= min;
                *control2 -= min;
            }
            Curve::Arc { center, .. } => *center -= min,
        }
    };
    let name = panel.name.clone();
    for (i, e) in panel.edges.iter_mut().enumerate() {
        shift(e);
        e.label = Some(format!("{name}:{i}"));
    }
    for (h, hole) in panel.holes.iter_mut().enumerate() {
        for (i, e) in hole.iter_mut().enumerate() {
            shift(e);
            e.label = Some(format!("{name}:hole{h}:{i}"));
        }
    }
}
