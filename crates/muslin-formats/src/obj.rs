//! Wavefront OBJ reader (geometry only).
//!
//! Reads `v x y z [w | r g b]` and `f` records whose corners are `i`, `i/t`,
//! `i/t/n` or `i//n`, with 1-based or negative (relative) indices. Polygons
//! are fan-triangulated. Lines ending in `\` continue on the next line. All
//! other records (`o g s usemtl mtllib vt vn l p`, …) are ignored.

use std::path::Path;

use glam::DVec3;

use crate::error::FormatError;
use crate::solid::{Limits, Parsed};
use crate::text;

pub(crate) fn parse(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Parsed, FormatError> {
    let mut reader = ObjReader {
        parsed: Parsed::default(),
        corners: Vec::new(),
        forward_reference: None,
    };
    let mut record = String::new();
    let mut record_line = 0;
    for item in text::lines(path, bytes, 1) {
        let (line_no, line) = item?;
        let line = line.split('#').next().unwrap_or("");
        if record.is_empty() {
            record_line = line_no;
        }
        match line.trim_end().strip_suffix('\\') {
            Some(head) => {
                record.push_str(head);
                record.push(' ');
            }
            None => {
                record.push_str(line);
                reader
                    .record(&record, record_line, limits)
                    .map_err(|m| FormatError::at_line(path, record_line, m))?;
                record.clear();
            }
        }
    }
    if !record.is_empty() {
        reader
            .record(&record, record_line, limits)
            .map_err(|m| FormatError::at_line(path, record_line, m))?;
    }
    let vertex_count = reader.parsed.mesh.positions.len();
    if let Some((line, index)) = reader.forward_reference {
        if index > vertex_count {
            return Err(FormatError::at_line(
                path,
                line,
                format!(
                    "expected a vertex index from 1 to {vertex_count} (the file's vertex count), found {index}"
                ),
            ));
        }
    }
    if reader.parsed.faces_read == 0 {
        return Err(FormatError::whole(
            path,
            format!(
                "expected at least one face ('f' record), found none ({vertex_count} vertices)"
            ),
        ));
    }
    Ok(reader.parsed)
}

struct ObjReader {
    parsed: Parsed,
    /// Scratch: the corners of the face being read.
    corners: Vec<u32>,
    /// Largest positive index seen that pointed past the vertices read so far
    /// (line, 1-based index): checked against the final count at the end.
    forward_reference: Option<(usize, usize)>,
}

impl ObjReader {
    fn record(&mut self, record: &str, line: usize, limits: &Limits) -> Result<(), String> {
        let mut tokens = record.split_whitespace();
        match tokens.next() {
            Some("v") => {
                let [x, y, z] = text::parse_xyz(tokens, "v")?;
                self.parsed.push_vertex(DVec3::new(x, y, z))?;
            }
            Some("f") => {
                self.corners.clear();
                for token in tokens {
                    let corner = self.vertex_index(token, line)?;
                    self.corners.push(corner);
                }
                if self.corners.len() < 3 {
                    return Err(format!(
                        "expected at least 3 vertices after 'f', found {}",
                        self.corners.len()
                    ));
                }
                self.parsed.push_polygon(&self.corners, limits)?;
            }
            _ => {}
        }
        Ok(())
    }

    /// The 0-based vertex index of a face corner `i[/t[/n]]`.
    fn vertex_index(&mut self, token: &str, line: usize) -> Result<u32, String> {
        let field = token.split('/').next().unwrap_or("");
        let index: i64 = field.parse().map_err(|_| {
            format!("expected a vertex index (integer) in face corner, found '{token}'")
        })?;
        let count = self.parsed.mesh.positions.len();
        let zero_based = if index > 0 {
            let index = usize::try_from(index).unwrap_or(usize::MAX);
            if index > count {
                // OBJ requires vertices before use, but tolerate forward
                // references: check them once the whole file is read.
                match self.forward_reference {
                    Some((_, largest)) if largest >= index => {}
                    _ => self.forward_reference = Some((line, index)),
                }
            }
            index - 1
        } else if index < 0 {
            let back = usize::try_from(index.unsigned_abs()).unwrap_or(usize::MAX);
            if back > count {
                return Err(format!(
                    "expected a relative vertex index from -1 to -{count} ({count} vertices defined so far), found {index}"
                ));
            }
            count - back
        } else {
            return Err("expected a vertex index of 1 or more (OBJ counts from 1) or a negative relative index, found 0".to_string());
        };
        u32::try_from(zero_based)
            .map_err(|_| format!("expected a vertex index below 2^32, found {index}"))
    }
}
