//! STL reader, ASCII and binary.
//!
//! Binary: 80-byte header, u32 triangle count, then 50 bytes per triangle
//! (normal, 3 vertices as f32 little endian, u16 attribute). Many binary files
//! start with "solid" too, so the kind is decided by size: a file is binary
//! when `84 + 50·count == length`. STL stores every triangle's corners
//! separately; bitwise-equal positions are welded so the mesh has
//! connectivity (and boundary edges mean real holes).

use std::path::Path;

use crate::error::{FormatError, Location};
use crate::solid::{ExactWelder, Limits, Parsed};
use crate::text;

const HEADER_BYTES: usize = 80;
const RECORD_BYTES: usize = 50;

pub(crate) fn parse(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Parsed, FormatError> {
    let declared = declared_count(bytes);
    let expected_len = declared.map(|n| HEADER_BYTES as u64 + 4 + RECORD_BYTES as u64 * n as u64);
    if let (Some(n), Some(len)) = (declared, expected_len) {
        if len == bytes.len() as u64 {
            return parse_binary(path, bytes, n as usize, limits);
        }
    }
    let trimmed = bytes.trim_ascii_start();
    if trimmed.len() >= 5 && trimmed[..5].eq_ignore_ascii_case(b"solid") {
        return parse_ascii(path, bytes, limits).map_err(|e| match (e, declared, expected_len) {
            (FormatError::Parse { path, location, message }, Some(n), Some(len)) => {
                FormatError::Parse {
                    path,
                    location,
                    message: format!(
                        "{message} (read as ASCII STL; as binary, its count {n} would need {len} bytes, the file has {})",
                        bytes.len()
                    ),
                }
            }
            (e, _, _) => e,
        });
    }
    match (declared, expected_len) {
        (Some(n), Some(len)) => Err(FormatError::at(
            path,
            Location::Byte(HEADER_BYTES as u64),
            format!(
                "binary STL declares {n} triangles, which need 84 + 50 × {n} = {len} bytes, found {} bytes (truncated, or not an STL file)",
                bytes.len()
            ),
        )),
        _ => Err(FormatError::whole(
            path,
            format!(
                "expected an ASCII STL starting with 'solid' or a binary STL of at least 84 bytes, found {} bytes",
                bytes.len()
            ),
        )),
    }
}

fn declared_count(bytes: &[u8]) -> Option<u32> {
    let count: [u8; 4] = bytes.get(HEADER_BYTES..HEADER_BYTES + 4)?.try_into().ok()?;
    Some(u32::from_le_bytes(count))
}

fn parse_binary(
    path: &Path,
    bytes: &[u8],
    count: usize,
    limits: &Limits,
) -> Result<Parsed, FormatError> {
    limits
        .check_triangles(count)
        .map_err(|m| FormatError::at(path, Location::Byte(HEADER_BYTES as u64), m))?;
    if count == 0 {
        return Err(FormatError::at(
            path,
            Location::Byte(HEADER_BYTES as u64),
            "expected at least one triangle, found a count of 0",
        ));
    }
    let mut parsed = Parsed::default();
    parsed.mesh.triangles.reserve(count);
    let mut welder = ExactWelder::default();
    let records = bytes
        .get(HEADER_BYTES + 4..)
        .unwrap_or(&[])
        .chunks_exact(RECORD_BYTES);
    for (t, record) in records.enumerate() {
        let float = |offset: usize| {
            let mut b = [0u8; 4];
            b.copy_from_slice(&record[offset..offset + 4]);
            f64::from(f32::from_le_bytes(b))
        };
        let mut corners = [0u32; 3];
        for (k, corner) in corners.iter_mut().enumerate() {
            let base = 12 + 12 * k;
            let p = [float(base), float(base + 4), float(base + 8)];
            if !p.iter().all(|c| c.is_finite()) {
                return Err(FormatError::at_element(
                    path,
                    "triangle",
                    t,
                    format!(
                        "expected finite coordinates for vertex {k}, found ({}, {}, {}) at byte {}",
                        p[0],
                        p[1],
                        p[2],
                        HEADER_BYTES + 4 + t * RECORD_BYTES + base
                    ),
                ));
            }
            *corner = welder
                .vertex(&mut parsed, p)
                .map_err(|m| FormatError::at_element(path, "triangle", t, m))?;
        }
        parsed
            .push_polygon(&corners, limits)
            .map_err(|m| FormatError::at_element(path, "triangle", t, m))?;
    }
    Ok(parsed)
}

/// What the ASCII reader expects next.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Expect {
    Solid,
    FacetOrEndsolid,
    OuterLoop,
    Vertex(usize),
    EndLoop,
    EndFacet,
}

impl Expect {
    fn describe(self) -> &'static str {
        match self {
            Expect::Solid => "'solid'",
            Expect::FacetOrEndsolid => "'facet' or 'endsolid'",
            Expect::OuterLoop => "'outer loop'",
            Expect::Vertex(_) => "'vertex'",
            Expect::EndLoop => "'endloop' (a facet has 3 vertices)",
            Expect::EndFacet => "'endfacet'",
        }
    }
}

fn parse_ascii(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Parsed, FormatError> {
    let mut parsed = Parsed::default();
    let mut welder = ExactWelder::default();
    let mut expect = Expect::Solid;
    let mut corners = [0u32; 3];
    let mut last_line = 0;
    for item in text::lines(path, bytes, 1) {
        let (line_no, line) = item?;
        last_line = line_no;
        let mut tokens = line.split_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let keyword_is = |k: &str| keyword.eq_ignore_ascii_case(k);
        let error = |m: String| FormatError::at_line(path, line_no, m);
        expect = match expect {
            Expect::Solid if keyword_is("solid") => Expect::FacetOrEndsolid,
            Expect::FacetOrEndsolid if keyword_is("facet") => Expect::OuterLoop,
            Expect::FacetOrEndsolid if keyword_is("endsolid") => Expect::Solid,
            Expect::OuterLoop if keyword_is("outer") => Expect::Vertex(0),
            Expect::Vertex(k) if keyword_is("vertex") => {
                let p = text::parse_xyz(tokens, "vertex").map_err(error)?;
                corners[k] = welder.vertex(&mut parsed, p).map_err(error)?;
                if k == 2 {
                    Expect::EndLoop
                } else {
                    Expect::Vertex(k + 1)
                }
            }
            Expect::EndLoop if keyword_is("endloop") => Expect::EndFacet,
            Expect::EndFacet if keyword_is("endfacet") => {
                parsed.push_polygon(&corners, limits).map_err(error)?;
                Expect::FacetOrEndsolid
            }
            other => {
                return Err(error(format!(
                    "expected {}, found '{keyword}'",
                    other.describe()
                )))
            }
        };
    }
    // A missing final 'endsolid' is tolerated.
    if !matches!(expect, Expect::Solid | Expect::FacetOrEndsolid) {
        return Err(FormatError::at_line(
            path,
            last_line,
            format!("expected {}, found end of file", expect.describe()),
        ));
    }
    if parsed.faces_read == 0 {
        return Err(FormatError::whole(
            path,
            "expected at least one facet, found none",
        ));
    }
    Ok(parsed)
}
