//! GarmentCode / GarmentCodeData pattern specification JSON
//! (`*_specification.json`), read into a [`Pattern`] in metres.
//!
//! Schema: shared/assets/patterns/garmentcode/SCHEMA.md (from pygarment). What
//! this reader takes from it:
//! - `properties.units_in_meter` (100 = cm) scales every length to metres.
//! - Each panel: `vertices` (panel plane), `edges` (closed loop of
//!   `endpoints` index pairs with optional `curvature`), `translation` and
//!   `rotation` (Euler XYZ in degrees, R = Rz·Ry·Rx) as the panel's
//!   [`Placement`], and the optional panel and edge `label`s.
//! - Curvature with `curvature_coords: "relative"` (all real files): for an
//!   edge from S to E, d = E − S, perp = (−d.y, d.x), a control point
//!   `[cx, cy]` is S + cx·d + cy·perp. `quadratic` has one, `cubic` two, the
//!   legacy `[cx, cy]` form is quadratic. `circle` is `[radius, large_arc,
//!   right]`, an SVG-style arc: `right` = 1 puts the arc to the right of the
//!   direction S → E, which in the (u, v) plane (v up) turns
//!   counter-clockwise about the centre.
//! - `stitches`: pairs of `{"panel", "edge"}` with an optional third entry
//!   `"right_wrong"`.
//!
//! Syntax and type errors keep serde_json's line and column; errors about
//! content name the panel edge or stitch they are in.

use std::path::Path;

use glam::{DVec2, DVec3};
use muslin_core::pattern::{Curve, Edge, EdgeRef, Panel, Pattern, Stitch};
use muslin_core::Placement;
use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer};
use serde_json::Value;

use crate::error::FormatError;

/// Reads a GarmentCode specification file.
pub fn read_garmentcode(path: &Path) -> Result<Pattern, FormatError> {
    let text = std::fs::read_to_string(path).map_err(|e| FormatError::io(path, e))?;
    parse_garmentcode(&text, path)
}

/// Parses GarmentCode specification JSON; `path` names the file in errors.
pub fn parse_garmentcode(text: &str, path: &Path) -> Result<Pattern, FormatError> {
    let spec: SpecFile = serde_json::from_str(text).map_err(|e| json_error(path, &e))?;
    let mut warnings = Vec::new();
    let units_in_meter = match spec.properties.units_in_meter {
        Some(u) if u.is_finite() && u > 0.0 => u,
        Some(u) => {
            return Err(FormatError::whole(
                path,
                format!("properties.units_in_meter must be a positive number, found {u}"),
            ))
        }
        None => {
            warnings.push("properties.units_in_meter missing: assumed 100 (cm)".to_string());
            100.0
        }
    };
    let scale = 1.0 / units_in_meter;
    let relative = match spec.properties.curvature_coords.as_deref() {
        None | Some("relative") => true,
        Some("absolute") => false,
        Some(other) => {
            return Err(FormatError::whole(
                path,
                format!(
                    "properties.curvature_coords must be 'relative' or 'absolute', found '{other}'"
                ),
            ))
        }
    };

    let mut panels = Vec::with_capacity(spec.pattern.panels.0.len());
    for (name, raw) in &spec.pattern.panels.0 {
        panels.push(convert_panel(path, name, raw, scale, relative)?);
    }

    let mut stitches = Vec::with_capacity(spec.pattern.stitches.len());
    for (i, raw) in spec.pattern.stitches.iter().enumerate() {
        stitches.push(convert_stitch(path, i, raw, &panels)?);
    }

    let name = path
        .file_stem()
        .map(|s| {
            s.to_string_lossy()
                .trim_end_matches("_specification")
                .to_string()
        })
        .unwrap_or_default();
    let pattern = Pattern {
        name,
        panels,
        stitches,
        warnings,
        ..Pattern::default()
    };
    pattern
        .validate()
        .map_err(|e| FormatError::whole(path, e.to_string()))?;
    Ok(pattern)
}

/// serde_json's error as ours: its line, its message without the position
/// (which the location already gives), the column appended.
fn json_error(path: &Path, e: &serde_json::Error) -> FormatError {
    let text = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    let message = text.strip_suffix(&suffix).unwrap_or(&text);
    let message = match e.classify() {
        serde_json::error::Category::Eof => {
            format!("file ends early (unterminated JSON): {message}")
        }
        serde_json::error::Category::Syntax => format!("invalid JSON: {message}"),
        _ => message.to_string(),
    };
    FormatError::at_line(
        path,
        e.line().max(1),
        format!("{message} (column {})", e.column()),
    )
}

fn convert_panel(
    path: &Path,
    name: &str,
    raw: &RawPanel,
    scale: f64,
    relative: bool,
) -> Result<Panel, FormatError> {
    let vertices: Vec<DVec2> = raw
        .vertices
        .iter()
        .map(|v| DVec2::new(v[0], v[1]) * scale)
        .collect();
    let edge_error = |i: usize, message: String| {
        FormatError::at_element(path, &format!("panel '{name}' edge"), i, message)
    };
    if raw.edges.is_empty() {
        return Err(FormatError::whole(
            path,
            format!("panel '{name}' has no edges; expected a closed loop of edges"),
        ));
    }
    let mut edges = Vec::with_capacity(raw.edges.len());
    for (i, raw_edge) in raw.edges.iter().enumerate() {
        let vertex = |k: usize| {
            vertices.get(k).copied().ok_or_else(|| {
                edge_error(
                    i,
                    format!(
                        "endpoint {k} does not exist: the panel has {} vertices",
                        vertices.len()
                    ),
                )
            })
        };
        let (start, end) = (
            vertex(raw_edge.endpoints[0])?,
            vertex(raw_edge.endpoints[1])?,
        );
        let curve = match &raw_edge.curvature {
            None | Some(Value::Null) => Curve::Straight,
            Some(value) => convert_curvature(value, start, end, scale, relative)
                .map_err(|message| edge_error(i, message))?,
        };
        let mut edge = Edge::with_curve(start, end, curve);
        edge.label = raw_edge.label.clone();
        edges.push(edge);
    }
    let mut panel = Panel::new(name, edges);
    panel.label = raw.label.clone();
    panel.placement = Some(Placement::from_euler_deg(
        DVec3::from_array(raw.translation) * scale,
        DVec3::from_array(raw.rotation),
    ));
    Ok(panel)
}

/// The curve of an edge from its `curvature` value (see the module doc).
fn convert_curvature(
    value: &Value,
    start: DVec2,
    end: DVec2,
    scale: f64,
    relative: bool,
) -> Result<Curve, String> {
    let d = end - start;
    let control = |p: &Value| -> Result<DVec2, String> {
        let c = point(p)?;
        Ok(if relative {
            start + d * c.x + d.perp() * c.y
        } else {
            c * scale
        })
    };
    if let Value::Array(_) = value {
        // Legacy form: the single control point of a quadratic.
        return Ok(Curve::Quadratic {
            control: control(value)?,
        });
    }
    let object = value
        .as_object()
        .ok_or_else(|| format!("curvature must be an object or [cx, cy], found {value}"))?;
    let kind = object
        .get("type")
        .and_then(Value::as_str)
        .ok_or("curvature needs a \"type\": \"quadratic\", \"cubic\" or \"circle\"")?;
    let params = object
        .get("params")
        .and_then(Value::as_array)
        .ok_or_else(|| format!("{kind} curvature needs a \"params\" array"))?;
    let expect = |n: usize| {
        if params.len() == n {
            Ok(())
        } else {
            Err(format!(
                "{kind} curvature expects {n} params, found {}",
                params.len()
            ))
        }
    };
    match kind {
        "quadratic" => {
            expect(1)?;
            Ok(Curve::Quadratic {
                control: control(&params[0])?,
            })
        }
        "cubic" => {
            expect(2)?;
            Ok(Curve::Cubic {
                control1: control(&params[0])?,
                control2: control(&params[1])?,
            })
        }
        "circle" => {
            expect(3)?;
            let number = |k: usize, what: &str| {
                params[k].as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                    format!(
                        "circle param {k} ({what}) must be a number, found {}",
                        params[k]
                    )
                })
            };
            let radius = number(0, "radius")? * scale;
            let large_arc = number(1, "large_arc flag")? != 0.0;
            let right = number(2, "right flag")? != 0.0;
            arc_from_radius_flags(start, end, radius, large_arc, right)
        }
        other => Err(format!(
            "unknown curvature type '{other}'; expected quadratic, cubic or circle"
        )),
    }
}

/// A circular arc from S to E of `radius` [m] with SVG-style flags (pygarment
/// `CircleEdgeFactory.from_points_radius`): the arc lies right of S → E when
/// `right`, and spans more than half a turn when `large_arc`.
fn arc_from_radius_flags(
    start: DVec2,
    end: DVec2,
    radius: f64,
    large_arc: bool,
    right: bool,
) -> Result<Curve, String> {
    let d = end - start;
    let chord = d.length();
    if chord == 0.0 || radius <= 0.0 {
        return Err(format!(
            "circle arc needs distinct end points and a positive radius, found chord {chord} m, radius {radius} m"
        ));
    }
    // pygarment treats a radius within rounding of half the chord as exactly
    // half (a half circle).
    let radius = radius.max(0.5 * chord);
    let half_angle = (0.5 * chord / radius).clamp(-1.0, 1.0).asin();
    // Centre on the perpendicular bisector, h from the chord's middle: on the
    // side away from the arc for a small arc, on the arc's side for a large.
    let h = (radius * radius - 0.25 * chord * chord).max(0.0).sqrt();
    let left = d.perp() / chord;
    let bulge = if right { -left } else { left };
    let center = start + 0.5 * d + bulge * if large_arc { h } else { -h };
    let magnitude = if large_arc {
        std::f64::consts::TAU - 2.0 * half_angle
    } else {
        2.0 * half_angle
    };
    Ok(Curve::Arc {
        center,
        radius,
        sweep: if right { magnitude } else { -magnitude },
    })
}

fn point(value: &Value) -> Result<DVec2, String> {
    match value.as_array().map(Vec::as_slice) {
        Some([x, y]) => match (x.as_f64(), y.as_f64()) {
            (Some(x), Some(y)) if x.is_finite() && y.is_finite() => Ok(DVec2::new(x, y)),
            _ => Err(format!("expected a point [x, y] of numbers, found {value}")),
        },
        _ => Err(format!("expected a point [x, y], found {value}")),
    }
}

fn convert_stitch(
    path: &Path,
    index: usize,
    raw: &[Value],
    panels: &[Panel],
) -> Result<Stitch, FormatError> {
    let error = |message: String| FormatError::at_element(path, "stitch", index, message);
    let right_wrong = match raw {
        [_, _] => false,
        [_, _, Value::String(flag)] if flag == "right_wrong" => true,
        [_, _, other] => {
            return Err(error(format!(
                "the third entry of a stitch must be \"right_wrong\", found {other}"
            )))
        }
        _ => {
            return Err(error(format!(
                "a stitch is [{{\"panel\", \"edge\"}}, {{\"panel\", \"edge\"}}] with an optional \"right_wrong\", found {} entries",
                raw.len()
            )))
        }
    };
    let side = |value: &Value| -> Result<(EdgeRef, String), FormatError> {
        let panel_name = value.get("panel").and_then(Value::as_str).ok_or_else(|| {
            error(format!(
                "expected {{\"panel\": name, \"edge\": index}}, found {value}"
            ))
        })?;
        let edge = value
            .get("edge")
            .and_then(Value::as_u64)
            .ok_or_else(|| error(format!("expected an edge index (0 or more) in {value}")))?
            as usize;
        let panel = panels
            .iter()
            .position(|p| p.name == panel_name)
            .ok_or_else(|| {
                let names: Vec<&str> = panels.iter().map(|p| p.name.as_str()).collect();
                error(format!(
                    "panel '{panel_name}' does not exist; the panels are {}",
                    names.join(", ")
                ))
            })?;
        let count = panels[panel].edges.len();
        if edge >= count {
            return Err(error(format!(
                "panel '{panel_name}' has {count} edges (0 to {}), edge {edge} does not exist",
                count - 1
            )));
        }
        Ok((EdgeRef { panel, edge }, format!("{panel_name}:{edge}")))
    };
    let (a, a_name) = side(&raw[0])?;
    let (b, b_name) = side(&raw[1])?;
    Ok(Stitch {
        name: format!("{a_name}/{b_name}"),
        a,
        b,
        right_wrong,
    })
}

#[derive(Deserialize)]
struct SpecFile {
    pattern: RawPattern,
    #[serde(default)]
    properties: Properties,
}

#[derive(Default, Deserialize)]
struct Properties {
    units_in_meter: Option<f64>,
    curvature_coords: Option<String>,
}

#[derive(Deserialize)]
struct RawPattern {
    panels: OrderedPanels,
    #[serde(default)]
    stitches: Vec<Vec<Value>>,
}

#[derive(Deserialize)]
struct RawPanel {
    #[serde(default)]
    translation: [f64; 3],
    #[serde(default)]
    rotation: [f64; 3],
    vertices: Vec<[f64; 2]>,
    edges: Vec<RawEdge>,
    #[serde(default)]
    label: Option<String>,
}

#[derive(Deserialize)]
struct RawEdge {
    endpoints: [usize; 2],
    #[serde(default)]
    curvature: Option<Value>,
    #[serde(default)]
    label: Option<String>,
}

/// The `panels` object in file order (serde_json's map would sort the names).
struct OrderedPanels(Vec<(String, RawPanel)>);

impl<'de> Deserialize<'de> for OrderedPanels {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<OrderedPanels, D::Error> {
        struct PanelsVisitor;
        impl<'de> Visitor<'de> for PanelsVisitor {
            type Value = OrderedPanels;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object of panels by name")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<OrderedPanels, A::Error> {
                let mut panels: Vec<(String, RawPanel)> = Vec::new();
                while let Some((name, panel)) = map.next_entry::<String, RawPanel>()? {
                    if panels.iter().any(|(n, _)| *n == name) {
                        return Err(serde::de::Error::custom(format!(
                            "panel '{name}' is defined twice"
                        )));
                    }
                    panels.push((name, panel));
                }
                Ok(OrderedPanels(panels))
            }
        }
        deserializer.deserialize_map(PanelsVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_flags_put_the_arc_on_the_named_side() {
        let (s, e) = (DVec2::new(-1.0, 0.0), DVec2::new(1.0, 0.0));
        for (large, right) in [(false, false), (false, true), (true, false), (true, true)] {
            let curve = arc_from_radius_flags(s, e, 1.25, large, right).unwrap();
            let edge = Edge::with_curve(s, e, curve);
            let mid = edge.point(0.5);
            // Right of +x is −y.
            assert_eq!(mid.y < 0.0, right, "large {large} right {right}");
            // Large arcs reach further from the chord than the radius.
            assert_eq!(mid.y.abs() > 1.25, large);
            if let Curve::Arc { center, radius, .. } = curve {
                assert!(((s - center).length() - radius).abs() < 1e-12);
                assert!(((e - center).length() - radius).abs() < 1e-12);
            }
            assert!((edge.point(1.0 - 1e-12) - e).length() < 1e-9);
        }
    }

    #[test]
    fn rotation_is_rz_ry_rx_in_degrees() {
        let p = Placement::from_euler_deg(DVec3::ZERO, DVec3::new(30.0, 45.0, 60.0));
        let r = |axis: DVec3, deg: f64| glam::DQuat::from_axis_angle(axis, deg.to_radians());
        let expected = r(DVec3::Z, 60.0) * r(DVec3::Y, 45.0) * r(DVec3::X, 30.0);
        let v = DVec3::new(0.3, -0.2, 0.9);
        assert!((p.rotation * v - expected * v).length() < 1e-12);
    }
}
