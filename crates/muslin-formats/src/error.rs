//! The one error type of every reader and writer in this crate.
//!
//! A parse error names the file, where in it (a line for text formats, an
//! element index or byte offset for binary ones) and what was expected and
//! found: `body.obj:12: expected 3 coordinates after 'v', found 2`.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file an error was found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// Line number, counted from 1 (text formats).
    Line(usize),
    /// Element of a binary file, e.g. `triangle 12`, `face 3`; counted from 0.
    Element { element: String, index: usize },
    /// Byte offset from the start of the file (binary headers).
    Byte(u64),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(line) => write!(f, "{line}"),
            Location::Element { element, index } => write!(f, "{element} {index}"),
            Location::Byte(offset) => write!(f, "byte {offset}"),
        }
    }
}

/// `:<location>` or nothing, for the error's display.
struct LocationSuffix<'a>(&'a Option<Location>);

impl fmt::Display for LocationSuffix<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(location) => write!(f, ":{location}"),
            None => Ok(()),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum FormatError {
    /// The content of the file is not what the format requires.
    #[error("{}{}: {}", .path.display(), LocationSuffix(.location), .message)]
    Parse {
        path: PathBuf,
        location: Option<Location>,
        /// What was expected and what was found.
        message: String,
    },
    /// The file could not be read or written.
    #[error("{}: {}", .path.display(), .source)]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl FormatError {
    /// An error about the file as a whole (no location).
    pub fn whole(path: &Path, message: impl Into<String>) -> FormatError {
        FormatError::Parse {
            path: path.to_path_buf(),
            location: None,
            message: message.into(),
        }
    }

    /// An error at line `line` (counted from 1).
    pub fn at_line(path: &Path, line: usize, message: impl Into<String>) -> FormatError {
        FormatError::at(path, Location::Line(line), message)
    }

    /// An error at element `index` (counted from 0) of kind `element`.
    pub fn at_element(
        path: &Path,
        element: &str,
        index: usize,
        message: impl Into<String>,
    ) -> FormatError {
        let location = Location::Element {
            element: element.to_string(),
            index,
        };
        FormatError::at(path, location, message)
    }

    pub fn at(path: &Path, location: Location, message: impl Into<String>) -> FormatError {
        FormatError::Parse {
            path: path.to_path_buf(),
            location: Some(location),
            message: message.into(),
        }
    }

    pub fn io(path: &Path, source: std::io::Error) -> FormatError {
        FormatError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// The location, for parse errors that have one.
    pub fn location(&self) -> Option<&Location> {
        match self {
            FormatError::Parse { location, .. } => location.as_ref(),
            FormatError::Io { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_file_line_and_message() {
        let e = FormatError::at_line(
            Path::new("path/to/file.obj"),
            12,
            "expected 3 coordinates after 'v', found 2",
        );
        assert_eq!(
            e.to_string(),
            "path/to/file.obj:12: expected 3 coordinates after 'v', found 2"
        );
        let e = FormatError::at_element(Path::new("a.stl"), "triangle", 3, "x");
        assert_eq!(e.to_string(), "a.stl:triangle 3: x");
        assert_eq!(
            FormatError::whole(Path::new("a.ply"), "y").to_string(),
            "a.ply: y"
        );
    }
}
