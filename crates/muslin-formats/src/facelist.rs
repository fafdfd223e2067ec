//! The method's plain face list (AutoCAD export; shared/method.md, "Object
//! import").
//!
//! Each non-empty line that is not a `#` comment is one face record of 9 or
//! 12 numbers, separated by whitespace and/or commas: 3 or 4 vertices `x y z`.
//! A quad `r1 r2 r3 r4` becomes `(r1, r2, r3)` and `(r3, r4, r1)`, as the
//! method prescribes. Bitwise-equal vertices are welded.

use std::path::Path;

use crate::error::FormatError;
use crate::solid::{ExactWelder, Limits, Parsed};
use crate::text;

const AXES: [&str; 3] = ["x", "y", "z"];

pub(crate) fn parse(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Parsed, FormatError> {
    let mut parsed = Parsed::default();
    let mut welder = ExactWelder::default();
    let mut numbers: Vec<f64> = Vec::with_capacity(12);
    for item in text::lines(path, bytes, 1) {
        let (line_no, line) = item?;
        let error = |m: String| FormatError::at_line(path, line_no, m);
        let line = line.split('#').next().unwrap_or("");
        numbers.clear();
        let tokens = line
            .split(|c: char| c.is_whitespace() || c == ',')
            .filter(|t| !t.is_empty());
        for (i, token) in tokens.enumerate() {
            if i >= 12 {
                numbers.push(0.0); // only counted, for the message below
                continue;
            }
            let what = format!("{} coordinate of vertex {}", AXES[i % 3], i / 3 + 1);
            numbers.push(text::parse_coordinate(token, &what).map_err(error)?);
        }
        if numbers.is_empty() {
            continue;
        }
        if numbers.len() != 9 && numbers.len() != 12 {
            return Err(error(format!(
                "expected 9 or 12 numbers (3 or 4 vertices of x y z), found {}",
                numbers.len()
            )));
        }
        let mut corners = [0u32; 4];
        for (corner, p) in corners.iter_mut().zip(numbers.chunks_exact(3)) {
            *corner = welder
                .vertex(&mut parsed, [p[0], p[1], p[2]])
                .map_err(error)?;
        }
        let [r1, r2, r3, r4] = corners;
        if numbers.len() == 9 {
            parsed.push_polygon(&[r1, r2, r3], limits).map_err(error)?;
        } else {
            // Push the method's diagonal split directly (same triangles as a
            // fan from r1, kept in the paper's vertex order).
            limits
                .check_triangles(parsed.mesh.triangles.len() + 2)
                .map_err(error)?;
            parsed.mesh.triangles.push([r1, r2, r3]);
            parsed.mesh.triangles.push([r3, r4, r1]);
            parsed.faces_read += 1;
            parsed.quads_split += 1;
        }
    }
    if parsed.faces_read == 0 {
        return Err(FormatError::whole(
            path,
            "expected at least one face record (9 or 12 numbers), found none",
        ));
    }
    Ok(parsed)
}
