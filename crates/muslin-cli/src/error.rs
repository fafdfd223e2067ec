//! The CLI's one error type: a message for `error: <message>` on stderr and
//! the process exit code.

use muslin_core::ModelError;
use muslin_formats::FormatError;
use std::fmt;

/// Exit codes (docs/cli.md).
pub mod exit {
    /// Success.
    pub const OK: i32 = 0;
    /// An output could not be written, or another failure not caused by the input.
    pub const FAILURE: i32 = 1;
    /// Bad input or usage: a missing or malformed file, a bad option.
    pub const BAD_INPUT: i32 = 2;
    /// The simulation blew up; outputs hold the last good state.
    pub const BLOW_UP: i32 = 3;
}

#[derive(Debug)]
pub struct CliError {
    pub message: String,
    pub code: i32,
}

impl CliError {
    /// Bad input or usage (exit code 2).
    pub fn input(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: exit::BAD_INPUT,
        }
    }

    /// A failure not caused by the input, e.g. an output that cannot be
    /// written (exit code 1).
    pub fn failure(message: impl Into<String>) -> CliError {
        CliError {
            message: message.into(),
            code: exit::FAILURE,
        }
    }

    /// Writing an output failed (exit code 1).
    pub fn output(e: FormatError) -> CliError {
        CliError::failure(e.to_string())
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

/// Reading an input: bad input.
impl From<FormatError> for CliError {
    fn from(e: FormatError) -> CliError {
        CliError::input(e.to_string())
    }
}

impl From<ModelError> for CliError {
    fn from(e: ModelError) -> CliError {
        CliError::input(e.to_string())
    }
}
