//! Line and number helpers shared by the text formats (OBJ, ASCII STL, ASCII
//! PLY, face list).

use std::path::Path;

use crate::error::FormatError;

/// Lines of `bytes` with their numbers (from `first_line`), without the line
/// break (`\n` or `\r\n`). A line that is not UTF-8 gives an error naming the
/// line and the byte, so binary garbage never panics.
pub(crate) fn lines<'a>(
    path: &'a Path,
    bytes: &'a [u8],
    first_line: usize,
) -> impl Iterator<Item = Result<(usize, &'a str), FormatError>> + 'a {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let ends_with_newline = bytes.last() == Some(&b'\n');
    // The empty piece after a final newline is not a line.
    let mut split = bytes.split(|&b| b == b'\n').peekable();
    let mut number = first_line;
    std::iter::from_fn(move || {
        let piece = split.next()?;
        if split.peek().is_none() && ends_with_newline && piece.is_empty() {
            return None;
        }
        let line_no = number;
        number += 1;
        let piece = piece.strip_suffix(b"\r").unwrap_or(piece);
        Some(match std::str::from_utf8(piece) {
            Ok(text) => Ok((line_no, text)),
            Err(e) => {
                let column = e.valid_up_to();
                let byte = piece.get(column).copied().unwrap_or(0);
                Err(FormatError::at_line(
                    path,
                    line_no,
                    format!(
                        "expected UTF-8 text, found byte 0x{byte:02x} at column {} (binary file with a text extension?)",
                        column + 1
                    ),
                ))
            }
        })
    })
}

/// Parses a finite number; `what` names it in the message ("x coordinate").
pub(crate) fn parse_coordinate(token: &str, what: &str) -> Result<f64, String> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("expected a finite {what}, found '{token}'")),
        Err(_) => Err(format!("expected a number for the {what}, found '{token}'")),
    }
}

/// Parses three coordinates from `tokens`, after the keyword `keyword`.
pub(crate) fn parse_xyz<'a>(
    tokens: impl Iterator<Item = &'a str>,
    keyword: &str,
) -> Result<[f64; 3], String> {
    let mut xyz = [0.0; 3];
    let mut found = 0;
    for (slot, token) in xyz.iter_mut().zip(tokens) {
        *slot = parse_coordinate(
            token,
            ["x coordinate", "y coordinate", "z coordinate"][found],
        )?;
        found += 1;
    }
    if found < 3 {
        return Err(format!(
            "expected 3 coordinates after '{keyword}', found {found}"
        ));
    }
    Ok(xyz)
}
