//! PLY reader: `ascii`, `binary_little_endian` and `binary_big_endian`.
//!
//! Uses `element vertex` (scalar properties `x y z` of any type, in any order
//! among others) and `element face` (list property `vertex_indices` or
//! `vertex_index`). Every other element and property, lists included, is read
//! past. Header counts are checked against the bytes that follow the header
//! before anything is reserved, so a forged count cannot exhaust memory.

use std::path::Path;

use glam::DVec3;

use crate::error::{FormatError, Location};
use crate::solid::{Limits, Parsed};
use crate::text;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Size in a binary file [bytes].
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
    /// Header line that declared it.
    line: usize,
}

impl Element {
    /// Smallest size of one entry in a binary file (lists empty) [bytes].
    fn min_binary_size(&self) -> usize {
        self.properties
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { count, .. } => count.size(),
            })
            .sum()
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Offset of the first byte after `end_header`.
    body_offset: usize,
    /// Number of the first line after `end_header`.
    body_line: usize,
}

fn parse_header(path: &Path, bytes: &[u8]) -> Result<Header, FormatError> {
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut offset = 0;
    let mut line_no = 0;
    loop {
        let rest = bytes.get(offset..).unwrap_or(&[]);
        if rest.is_empty() {
            return Err(FormatError::at_line(
                path,
                line_no.max(1),
                if line_no == 0 {
                    "expected 'ply' on the first line, found an empty file".to_string()
                } else {
                    "expected 'end_header', found end of file".to_string()
                },
            ));
        }
        let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let raw = &rest[..len];
        offset += (len + 1).min(rest.len());
        line_no += 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        let line = std::str::from_utf8(raw).map_err(|_| {
            FormatError::at_line(
                path,
                line_no,
                "expected an ASCII header line, found non-text bytes",
            )
        })?;
        let error = |m: String| FormatError::at_line(path, line_no, m);
        let mut tokens = line.split_whitespace();
        let keyword = tokens.next().unwrap_or("");
        if line_no == 1 {
            if keyword != "ply" {
                return Err(error(format!(
                    "expected 'ply' on the first line, found '{line}'"
                )));
            }
            continue;
        }
        match keyword {
            "format" => {
                let name = tokens.next().unwrap_or("");
                encoding = Some(match name {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::LittleEndian,
                    "binary_big_endian" => Encoding::BigEndian,
                    _ => {
                        return Err(error(format!(
                            "expected format 'ascii', 'binary_little_endian' or 'binary_big_endian', found '{name}'"
                        )))
                    }
                });
            }
            "element" => {
                let (Some(name), Some(count)) = (tokens.next(), tokens.next()) else {
                    return Err(error(format!(
                        "expected 'element <name> <count>', found '{line}'"
                    )));
                };
                let count = count.parse::<usize>().map_err(|_| {
                    error(format!(
                        "expected a non-negative integer count for element '{name}', found '{count}'"
                    ))
                })?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    line: line_no,
                });
            }
            "property" => {
                let words: Vec<&str> = tokens.collect();
                let scalar = |w: &str| {
                    Scalar::parse(w).ok_or_else(|| {
                        error(format!(
                            "expected a property type (char uchar short ushort int uint float double or int8…float64), found '{w}'"
                        ))
                    })
                };
                let (kind, name) = match words.as_slice() {
                    ["list", count, item, name] => {
                        let count = scalar(count)?;
                        if !count.is_integer() {
                            return Err(error(format!(
                                "expected an integer type for the count of list '{name}', found a floating-point type"
                            )));
                        }
                        (Kind::List { count, item: scalar(item)? }, *name)
                    }
                    [ty, name] if *ty != "list" => (Kind::Scalar(scalar(ty)?), *name),
                    _ => {
                        return Err(error(format!(
                            "expected 'property <type> <name>' or 'property list <count type> <item type> <name>', found '{line}'"
                        )))
                    }
                };
                let Some(element) = elements.last_mut() else {
                    return Err(error(format!(
                        "expected 'element' before 'property {name}', found no element"
                    )));
                };
                element.properties.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            "end_header" => break,
            "comment" | "obj_info" | "" => {}
            other => {
                return Err(error(format!(
                    "expected a header line (format, element, property, comment, end_header), found '{other}'"
                )))
            }
        }
    }
    let Some(encoding) = encoding else {
        return Err(FormatError::at_line(
            path,
            line_no,
            "expected a 'format' line before 'end_header', found none",
        ));
    };
    Ok(Header {
        encoding,
        elements,
        body_offset: offset,
        body_line: line_no + 1,
    })
}

/// Where the values of the body come from.
trait Values {
    /// Reads one value of type `scalar` (as f64: every PLY integer type fits
    /// exactly).
    fn next(&mut self, scalar: Scalar, property: &str) -> Result<f64, String>;
    /// Location for an error in entry `index` of `element`.
    fn location(&self, element: &str, index: usize) -> Location;
    /// Message prefix for that error.
    fn prefix(&self, element: &str, index: usize) -> String;
}

struct BinaryValues<'a> {
    bytes: &'a [u8],
    offset: usize,
    big_endian: bool,
}

impl Values for BinaryValues<'_> {
    fn next(&mut self, scalar: Scalar, property: &str) -> Result<f64, String> {
        let size = scalar.size();
        let Some(raw) = self.bytes.get(self.offset..self.offset + size) else {
            return Err(format!(
                "expected {size} bytes for property '{property}' at byte {}, found end of file",
                self.offset
            ));
        };
        self.offset += size;
        let mut b = [0u8; 8];
        if self.big_endian {
            b[8 - size..].copy_from_slice(raw);
            b[..8 - size].fill(0);
            b.reverse();
        } else {
            b[..size].copy_from_slice(raw);
        }
        // `b` now holds the value little endian in its first `size` bytes.
        let [b0, b1, b2, b3, ..] = b;
        Ok(match scalar {
            Scalar::I8 => f64::from(b0 as i8),
            Scalar::U8 => f64::from(b0),
            Scalar::I16 => f64::from(i16::from_le_bytes([b0, b1])),
            Scalar::U16 => f64::from(u16::from_le_bytes([b0, b1])),
            Scalar::I32 => f64::from(i32::from_le_bytes([b0, b1, b2, b3])),
            Scalar::U32 => f64::from(u32::from_le_bytes([b0, b1, b2, b3])),
            Scalar::F32 => f64::from(f32::from_le_bytes([b0, b1, b2, b3])),
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }

    fn location(&self, element: &str, index: usize) -> Location {
        Location::Element {
            element: element.to_string(),
            index,
        }
    }

    fn prefix(&self, _element: &str, _index: usize) -> String {
        String::new()
    }
}

struct AsciiValues<'a, I: Iterator<Item = Result<(usize, &'a str), FormatError>>> {
    lines: I,
    tokens: std::str::SplitWhitespace<'a>,
    line: usize,
    /// A non-UTF-8 line met while reading (reported as is).
    pending_error: Option<FormatError>,
}

impl<'a, I: Iterator<Item = Result<(usize, &'a str), FormatError>>> Values for AsciiValues<'a, I> {
    fn next(&mut self, scalar: Scalar, property: &str) -> Result<f64, String> {
        let token = loop {
            if let Some(token) = self.tokens.next() {
                break token;
            }
            match self.lines.next() {
                Some(Ok((line_no, text))) => {
                    self.line = line_no;
                    self.tokens = text.split_whitespace();
                }
                Some(Err(e)) => {
                    let message = e.to_string();
                    self.pending_error = Some(e);
                    return Err(message);
                }
                None => {
                    return Err(format!(
                        "expected a value for property '{property}', found end of file"
                    ))
                }
            }
        };
        let value = token
            .parse::<f64>()
            .map_err(|_| format!("expected a number for property '{property}', found '{token}'"))?;
        if scalar.is_integer() && value.fract() != 0.0 {
            return Err(format!(
                "expected an integer for property '{property}', found '{token}'"
            ));
        }
        Ok(value)
    }

    fn location(&self, _element: &str, _index: usize) -> Location {
        Location::Line(self.line)
    }

    fn prefix(&self, element: &str, index: usize) -> String {
        format!("{element} {index}: ")
    }
}

pub(crate) fn parse(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Parsed, FormatError> {
    let header = parse_header(path, bytes)?;
    let body = bytes.get(header.body_offset..).unwrap_or(&[]);
    let header_error = |e: &Element, m: String| FormatError::at_line(path, e.line, m);

    let vertex_element = header.elements.iter().position(|e| e.name == "vertex");
    let face_element = header.elements.iter().position(|e| e.name == "face");
    let Some(vertex_element) = vertex_element else {
        return Err(FormatError::whole(
            path,
            "expected an 'element vertex' in the header, found none",
        ));
    };
    let Some(face_element) = face_element else {
        return Err(FormatError::whole(
            path,
            "expected an 'element face' in the header, found none (a point cloud cannot be a solid)",
        ));
    };
    let vertices = &header.elements[vertex_element];
    let mut xyz = [usize::MAX; 3];
    for (slot, axis) in xyz.iter_mut().zip(["x", "y", "z"]) {
        match vertices.properties.iter().position(|p| p.name == axis) {
            Some(i) if matches!(vertices.properties[i].kind, Kind::Scalar(_)) => *slot = i,
            _ => {
                let found: Vec<&str> = vertices
                    .properties
                    .iter()
                    .map(|p| p.name.as_str())
                    .collect();
                return Err(header_error(
                    vertices,
                    format!(
                        "expected scalar properties x, y and z in element 'vertex', found [{}]",
                        found.join(", ")
                    ),
                ));
            }
        }
    }
    let faces = &header.elements[face_element];
    let Some(index_list) = faces.properties.iter().position(|p| {
        matches!(p.kind, Kind::List { .. })
            && (p.name == "vertex_indices" || p.name == "vertex_index")
    }) else {
        return Err(header_error(
            faces,
            "expected a list property 'vertex_indices' or 'vertex_index' in element 'face', found none"
                .to_string(),
        ));
    };
    if let Kind::List { item, .. } = faces.properties[index_list].kind {
        if !item.is_integer() {
            return Err(header_error(
                faces,
                "expected an integer item type for 'vertex_indices', found a floating-point type"
                    .to_string(),
            ));
        }
    }
    let vertex_count = vertices.count;
    if u32::try_from(vertex_count).is_err() {
        return Err(header_error(
            vertices,
            format!("expected at most 2^32 vertices, found {vertex_count}"),
        ));
    }
    limits
        .check_triangles(faces.count)
        .map_err(|m| header_error(faces, m))?;

    // Counts against the bytes that remain: a binary entry takes at least its
    // fixed-size part, an ASCII one at least one character and a separator.
    let mut needed: u128 = 0;
    for element in &header.elements {
        let per_entry = match header.encoding {
            Encoding::Ascii if element.properties.is_empty() => 0,
            Encoding::Ascii => 2 * element.properties.len(),
            _ => element.min_binary_size(),
        };
        needed += element.count as u128 * per_entry as u128;
        if needed > body.len() as u128 + 1 {
            return Err(header_error(
                element,
                format!(
                    "element '{}' declares {} entries of at least {per_entry} bytes, but only {} bytes follow the header (truncated file or wrong count)",
                    element.name,
                    element.count,
                    body.len()
                ),
            ));
        }
    }

    let mut parsed = Parsed::default();
    parsed.mesh.positions.reserve(vertex_count);
    parsed.mesh.triangles.reserve(faces.count);
    let roles = Roles {
        vertex_element,
        face_element,
        xyz,
        index_list,
        vertex_count,
    };
    match header.encoding {
        Encoding::Ascii => {
            let mut values = AsciiValues {
                lines: text::lines(path, body, header.body_line),
                tokens: "".split_whitespace(),
                line: header.body_line,
                pending_error: None,
            };
            let result = read_body(
                path,
                &header.elements,
                &roles,
                &mut values,
                &mut parsed,
                limits,
            );
            if let Some(e) = values.pending_error {
                return Err(e);
            }
            result?;
        }
        encoding => {
            let mut values = BinaryValues {
                bytes,
                offset: header.body_offset,
                big_endian: encoding == Encoding::BigEndian,
            };
            read_body(
                path,
                &header.elements,
                &roles,
                &mut values,
                &mut parsed,
                limits,
            )?;
        }
    }
    if parsed.faces_read == 0 {
        return Err(header_error(
            faces,
            "expected at least one face, found a count of 0".to_string(),
        ));
    }
    Ok(parsed)
}

/// Which element and properties hold the geometry.
struct Roles {
    vertex_element: usize,
    face_element: usize,
    xyz: [usize; 3],
    index_list: usize,
    vertex_count: usize,
}

fn read_body(
    path: &Path,
    elements: &[Element],
    roles: &Roles,
    values: &mut impl Values,
    parsed: &mut Parsed,
    limits: &Limits,
) -> Result<(), FormatError> {
    let mut corners: Vec<u32> = Vec::new();
    for (e, element) in elements.iter().enumerate() {
        if element.properties.is_empty() {
            // Its entries hold no bytes: nothing to read, however large the
            // declared count (looping over it would hang on a forged one).
            continue;
        }
        for index in 0..element.count {
            let fail = |values: &dyn Values, m: String| {
                FormatError::at(
                    path,
                    values.location(&element.name, index),
                    format!("{}{m}", values.prefix(&element.name, index)),
                )
            };
            let mut position = [0.0; 3];
            corners.clear();
            for (p, property) in element.properties.iter().enumerate() {
                match property.kind {
                    Kind::Scalar(scalar) => {
                        let v = values
                            .next(scalar, &property.name)
                            .map_err(|m| fail(values, m))?;
                        if e == roles.vertex_element {
                            if let Some(axis) = roles.xyz.iter().position(|&i| i == p) {
                                if !v.is_finite() {
                                    return Err(fail(
                                        values,
                                        format!(
                                            "expected a finite '{}' coordinate, found {v}",
                                            property.name
                                        ),
                                    ));
                                }
                                position[axis] = v;
                            }
                        }
                    }
                    Kind::List { count, item } => {
                        let n = values
                            .next(count, &property.name)
                            .map_err(|m| fail(values, m))?;
                        if n < 0.0 {
                            return Err(fail(
                                values,
                                format!(
                                    "expected a non-negative list length for '{}', found {n}",
                                    property.name
                                ),
                            ));
                        }
                        let is_indices = e == roles.face_element && p == roles.index_list;
                        for _ in 0..(n as u64) {
                            let v = values
                                .next(item, &property.name)
                                .map_err(|m| fail(values, m))?;
                            if is_indices {
                                if v < 0.0 || v >= roles.vertex_count as f64 {
                                    return Err(fail(
                                        values,
                                        format!(
                                            "expected vertex indices from 0 to {}, found {v}",
                                            roles.vertex_count as i64 - 1
                                        ),
                                    ));
                                }
                                corners.push(v as u32);
                            }
                        }
                    }
                }
            }
            if e == roles.vertex_element {
                parsed
                    .push_vertex(DVec3::from_array(position))
                    .map_err(|m| fail(values, m))?;
            } else if e == roles.face_element {
                parsed
                    .push_polygon(&corners, limits)
                    .map_err(|m| fail(values, m))?;
            }
        }
    }
    Ok(())
}
