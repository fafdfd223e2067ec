//! Writers for the simulated cloth mesh, and atomic file output.
//!
//! Every writer goes through [`write_atomic`]: the content is written to a
//! temporary file in the destination's directory, flushed and synced, then
//! renamed over the destination, so a crash leaves either the old file or the
//! complete new one, never a half-written file.

use std::io::{BufWriter, Write};
use std::ops::Range;
use std::path::Path;

use glam::DVec3;

use crate::error::FormatError;

/// Writes `path` atomically with what `write` produces.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), FormatError>
where
    F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
{
    let io = |e: std::io::Error| FormatError::io(path, e);
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let mut temp = tempfile::NamedTempFile::new_in(dir).map_err(io)?;
    {
        let mut out = BufWriter::new(temp.as_file_mut());
        write(&mut out).map_err(io)?;
        out.flush().map_err(io)?;
    }
    // Temp files are created private (0600); an output is an ordinary file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        temp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))
            .map_err(io)?;
    }
    temp.as_file().sync_all().map_err(io)?;
    temp.persist(path).map_err(|e| io(e.error))?;
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic_bytes(path: &Path, bytes: &[u8]) -> Result<(), FormatError> {
    write_atomic(path, |out| out.write_all(bytes))
}

fn check_mesh(path: &Path, positions: &[DVec3], triangles: &[[u32; 3]]) -> Result<(), FormatError> {
    if let Some((t, tri)) = triangles
        .iter()
        .enumerate()
        .find(|(_, tri)| tri.iter().any(|&v| v as usize >= positions.len()))
    {
        return Err(FormatError::at_element(
            path,
            "triangle",
            t,
            format!(
                "expected vertex indices below {}, found {tri:?} (not written)",
                positions.len()
            ),
        ));
    }
    Ok(())
}

/// Writes an OBJ: `v` records (shortest text that reads back bit-exact), then
/// `f` records (1-based). `groups` names ranges of triangles, written as
/// `g <name>` before their first face; ranges must be sorted, disjoint and
/// within `triangles`.
pub fn write_obj(
    path: &Path,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    groups: &[(String, Range<usize>)],
) -> Result<(), FormatError> {
    check_mesh(path, positions, triangles)?;
    let mut end = 0;
    for (name, range) in groups {
        if range.start < end || range.end < range.start || range.end > triangles.len() {
            return Err(FormatError::whole(
                path,
                format!(
                    "expected sorted, disjoint triangle ranges within 0..{}, found group '{name}' {range:?} (not written)",
                    triangles.len()
                ),
            ));
        }
        if name.is_empty() || name.chars().any(char::is_whitespace) {
            return Err(FormatError::whole(
                path,
                format!("expected a group name without whitespace, found '{name}' (not written)"),
            ));
        }
        end = range.end;
    }
    write_atomic(path, |out| {
        writeln!(
            out,
            "# muslin cloth mesh: {} vertices, {} triangles",
            positions.len(),
            triangles.len()
        )?;
        for p in positions {
            writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
        }
        let mut groups = groups.iter().peekable();
        let mut open_until = None;
        for (t, [a, b, c]) in triangles.iter().enumerate() {
            if open_until == Some(t) {
                writeln!(out, "g")?; // back to the default group
                open_until = None;
            }
            while let Some((name, range)) = groups.peek() {
                if range.start != t {
                    break;
                }
                if !range.is_empty() {
                    writeln!(out, "g {name}")?;
                    open_until = Some(range.end);
                }
                groups.next();
            }
            writeln!(out, "f {} {} {}", a + 1, b + 1, c + 1)?;
        }
        Ok(())
    })
}

/// PLY encoding for [`write_ply_with`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlyEncoding {
    Ascii,
    #[default]
    BinaryLittleEndian,
}

/// Writes a binary little-endian PLY: `float x y z` (f32) per vertex and
/// `list uchar int vertex_indices` per face.
pub fn write_ply(
    path: &Path,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
) -> Result<(), FormatError> {
    write_ply_with(path, positions, triangles, PlyEncoding::BinaryLittleEndian)
}

/// Writes a PLY in the given encoding (ASCII writes f64 coordinates exactly).
pub fn write_ply_with(
    path: &Path,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    encoding: PlyEncoding,
) -> Result<(), FormatError> {
    check_mesh(path, positions, triangles)?;
    if i32::try_from(positions.len()).is_err() {
        return Err(FormatError::whole(
            path,
            format!(
                "expected at most 2^31 vertices for PLY 'int' indices, found {}",
                positions.len()
            ),
        ));
    }
    write_atomic(path, |out| {
        let (format, coordinate) = match encoding {
            PlyEncoding::Ascii => ("ascii", "double"),
            PlyEncoding::BinaryLittleEndian => ("binary_little_endian", "float"),
        };
        write!(
            out,
            "ply\nformat {format} 1.0\ncomment muslin cloth mesh\nelement vertex {}\n\
             property {coordinate} x\nproperty {coordinate} y\nproperty {coordinate} z\n\
             element face {}\nproperty list uchar int vertex_indices\nend_header\n",
            positions.len(),
            triangles.len()
        )?;
        match encoding {
            PlyEncoding::Ascii => {
                for p in positions {
                    writeln!(out, "{} {} {}", p.x, p.y, p.z)?;
                }
                for [a, b, c] in triangles {
                    writeln!(out, "3 {a} {b} {c}")?;
                }
            }
            PlyEncoding::BinaryLittleEndian => {
                for p in positions {
                    for c in [p.x, p.y, p.z] {
                        out.write_all(&(c as f32).to_le_bytes())?;
                    }
                }
                for tri in triangles {
                    out.write_all(&[3])?;
                    for &v in tri {
                        // Fits: checked against i32 above.
                        out.write_all(&(v as i32).to_le_bytes())?;
                    }
                }
            }
        }
        Ok(())
    })
}
