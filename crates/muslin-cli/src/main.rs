//! `muslin`: the command-line tool (docs/cli.md).
//!
//! Errors are printed as `error: <message>` on stderr, never as a panic;
//! exit codes: 0 success, 1 an output could not be written, 2 bad input or
//! usage, 3 the simulation blew up (outputs still written).

mod bench;
mod commands;
mod error;
mod output;
mod progress;

pub use error::CliError;

use clap::{Parser, Subcommand};
use std::io::Write;

#[derive(Parser)]
#[command(
    name = "muslin",
    version,
    about = "Cloth and garment simulation: drape fabric over solid objects"
)]
struct Cli {
    /// Worker threads (default: one per core).
    #[arg(long, global = true, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    threads: Option<u32>,
    /// Print nothing but errors (no progress, no summary).
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene file and write its outputs.
    Run(commands::run::RunArgs),
    /// Drape a square of fabric over a mesh file.
    Drop(commands::drop::DropArgs),
    /// Run the built-in demo (fabric over a dress form).
    Demo(commands::demo::DemoArgs),
    /// Benchmark the built-in scenes.
    Bench(bench::BenchArgs),
}

fn main() {
    std::process::exit(run_cli());
}

fn run_cli() -> i32 {
    install_panic_message();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with status 0; usage errors to
            // stderr as `error: …` with status 2.
            let _ = e.print();
            return if e.use_stderr() {
                error::exit::BAD_INPUT
            } else {
                error::exit::OK
            };
        }
    };
    match dispatch(&cli) {
        Ok(()) => error::exit::OK,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            e.code
        }
    }
}

fn dispatch(cli: &Cli) -> Result<(), CliError> {
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build_global()
            .map_err(|e| CliError::failure(format!("cannot start {n} threads: {e}")))?;
    }
    match &cli.command {
        Command::Run(args) => commands::run::run(args, cli.quiet),
        Command::Drop(args) => commands::drop::run(args, cli.quiet),
        Command::Demo(args) => commands::demo::run(args, cli.quiet),
        Command::Bench(args) => bench::run(args),
    }
}

/// A bug should still read as an error, not a backtrace.
fn install_panic_message() {
    std::panic::set_hook(Box::new(|info| {
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown cause".into());
        let place = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        let _ = writeln!(
            std::io::stderr(),
            "error: internal error{place}: {what} (this is a bug in muslin; please report it)"
        );
    }));
}
