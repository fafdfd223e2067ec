//! Checkpoint files: a run's exact state, to resume it later
//! (`--checkpoint-every N`, `muslin resume DIR`).
//!
//! Layout: the 8 bytes `MUSLINCK`, a little-endian u32 format version, then
//! the [`CheckpointFile`] in postcard (serde, compact, f64 stored as their
//! bits so a resumed run is bit-identical). Written atomically.

use crate::{write_atomic_bytes, FormatError};
use muslin_core::sim::Checkpoint;
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8; 8] = b"MUSLINCK";
const VERSION: u32 = 3;

/// What a checkpoint file holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointFile {
    /// The command line that started the run (without the program name),
    /// to rebuild its scene on resume.
    pub argv: Vec<String>,
    /// The working directory it ran in (relative paths in `argv`).
    pub cwd: String,
    /// Steps the run was to take in all (its plan's count).
    pub planned_steps: u64,
    /// Frames saved so far: (file, step, time [s]).
    pub frames: Vec<(String, u64, f64)>,
    pub checkpoint: Checkpoint,
}

pub fn write_checkpoint(path: &Path, file: &CheckpointFile) -> Result<(), FormatError> {
    let body = postcard::to_stdvec(file)
        .map_err(|e| FormatError::whole(path, format!("cannot encode the checkpoint: {e}")))?;
    let mut bytes = Vec::with_capacity(12 + body.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&VERSION.to_le_bytes());
    bytes.extend_from_slice(&body);
    write_atomic_bytes(path, &bytes)
}

pub fn read_checkpoint(path: &Path) -> Result<CheckpointFile, FormatError> {
    let bytes = std::fs::read(path).map_err(|e| FormatError::io(path, e))?;
    if bytes.len() < 12 || &bytes[..8] != MAGIC {
        return Err(FormatError::whole(
            path,
            "not a muslin checkpoint (expected the 8 bytes MUSLINCK at the start)",
        ));
    }
    let version = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]);
    if version != VERSION {
        return Err(FormatError::whole(
            path,
            format!("checkpoint format version {version}, this muslin reads version {VERSION}"),
        ));
    }
    postcard::from_bytes(&bytes[12..])
        .map_err(|e| FormatError::whole(path, format!("damaged or truncated checkpoint: {e}")))
}
