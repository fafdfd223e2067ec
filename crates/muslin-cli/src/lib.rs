//! The `muslin` command's library: its subcommands, the output writer
//! (`output::write_results`: the files every run leaves, docs/cli.md) and
//! the page writer and renderer. The binary (`src/main.rs`) parses the
//! command line and dispatches here; the Python bindings (crates/muslin-py)
//! call the same output writer, so both write the same files.

pub mod bench;
pub mod commands;
pub mod error;
pub mod output;
pub mod progress;
pub mod render;

pub use error::CliError;
