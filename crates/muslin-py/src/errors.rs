//! Python exceptions: one class per kind of failure, each message the one
//! the CLI prints after `error: `.

use muslin_cli::CliError;
use muslin_core::ModelError;
use muslin_formats::FormatError;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use std::path::Path;

create_exception!(
    _muslin,
    MuslinError,
    PyException,
    "Base class of every muslin error."
);
create_exception!(
    _muslin,
    InputFormatError,
    MuslinError,
    "A mesh, pattern or other input file is missing or malformed (the CLI's exit code 2)."
);
create_exception!(
    _muslin,
    SceneError,
    MuslinError,
    "A scene is invalid: a scene file's content, a piece, seam, object or fabric parameter (exit code 2)."
);
create_exception!(
    _muslin,
    BlowUpError,
    MuslinError,
    "The simulation blew up (exit code 3); the state is the last good one and `report` holds the run's report."
);
create_exception!(
    _muslin,
    OutputError,
    MuslinError,
    "An output could not be written (exit code 1)."
);

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("MuslinError", py.get_type::<MuslinError>())?;
    m.add("InputFormatError", py.get_type::<InputFormatError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("BlowUpError", py.get_type::<BlowUpError>())?;
    m.add("OutputError", py.get_type::<OutputError>())?;
    Ok(())
}

fn error_path(e: &FormatError) -> &Path {
    match e {
        FormatError::Parse { path, .. } | FormatError::Io { path, .. } => path,
    }
}

/// An input file's error.
pub fn input(e: FormatError) -> PyErr {
    InputFormatError::new_err(e.to_string())
}

/// An error reading the scene file `scene`: about the scene file itself a
/// [`SceneError`], about a file it names (a mesh) an [`InputFormatError`].
pub fn scene_file(e: FormatError, scene: &Path) -> PyErr {
    if error_path(&e) == scene {
        SceneError::new_err(e.to_string())
    } else {
        input(e)
    }
}

pub fn model(e: ModelError) -> PyErr {
    SceneError::new_err(e.to_string())
}

pub fn scene(message: impl Into<String>) -> PyErr {
    SceneError::new_err(message.into())
}

/// A CLI error by its exit code: 2 bad input, 3 blow-up, else output.
pub fn cli(e: CliError) -> PyErr {
    match e.code {
        muslin_cli::error::exit::BAD_INPUT => InputFormatError::new_err(e.message),
        muslin_cli::error::exit::BLOW_UP => BlowUpError::new_err(e.message),
        _ => OutputError::new_err(e.message),
    }
}
