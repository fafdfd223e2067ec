//! `muslin`: the command-line tool (docs/cli.md).
//!
//! Errors are printed as `error: <message>` on stderr, never as a panic;
//! exit codes: 0 success, 1 an output could not be written, 2 bad input or
//! usage, 3 the simulation blew up (outputs still written).

use muslin_cli::{bench, commands, error, CliError};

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
    /// Save the run's state every N steps to DIR/checkpoint.bin, so that
    /// `muslin resume DIR` can continue it after a kill (0: only on Ctrl-C).
    #[arg(long, global = true, value_name = "N", default_value_t = 0)]
    checkpoint_every: u64,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene file and write its outputs.
    Run(commands::run::RunArgs),
    /// Drape a square of fabric over a mesh file.
    Drop(commands::drop::DropArgs),
    /// Assemble a sewing pattern on a body and drape it.
    Sew(commands::sew::SewArgs),
    /// Run the built-in demo (fabric over a dress form).
    Demo(commands::demo::DemoArgs),
    /// Benchmark the built-in scenes.
    Bench(bench::BenchArgs),
    /// Continue a stopped run from DIR/checkpoint.bin, to the same result as
    /// if it had never stopped.
    Resume(commands::resume::ResumeArgs),
    /// Serve an output folder's viewer page (DIR/index.html) on 127.0.0.1.
    View(commands::view::ViewArgs),
    /// Render a picture of an output folder without GPU or browser.
    Render(commands::render::RenderArgs),
    /// Run the validation scenes (cantilever, Cusick drape, hanging sheet)
    /// and print simulated vs reference values.
    Validate(commands::validate::ValidateArgs),
    /// List the fabric library, or show one fabric's parameters and sources.
    Fabrics(commands::fabrics::FabricsArgs),
}

fn main() {
    std::process::exit(run_cli());
}

fn run_cli() -> i32 {
    install_panic_message();
    commands::resume::install_interrupt_handler();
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
    let result = match &cli.command {
        Command::Resume(args) => resume(args),
        _ => {
            commands::resume::configure(cli.checkpoint_every, std::env::args().skip(1).collect());
            dispatch(&cli)
        }
    };
    match result {
        Ok(()) => error::exit::OK,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            e.code
        }
    }
}

/// Runs the stopped run's own command line again, from its checkpoint.
fn resume(args: &commands::resume::ResumeArgs) -> Result<(), CliError> {
    let argv = commands::resume::prepare(args)?;
    let original =
        Cli::try_parse_from(std::iter::once("muslin".to_string()).chain(argv.iter().cloned()))
            .map_err(|e| {
                CliError::input(format!("the checkpoint's command line is not valid: {e}"))
            })?;
    if matches!(original.command, Command::Resume(_)) {
        return Err(CliError::input(
            "the checkpoint's command line is itself a resume",
        ));
    }
    commands::resume::configure(original.checkpoint_every, argv);
    dispatch(&original)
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
        Command::Sew(args) => commands::sew::run(args, cli.quiet),
        Command::Demo(args) => commands::demo::run(args, cli.quiet),
        Command::Bench(args) => bench::run(args),
        Command::Resume(args) => resume(args),
        Command::View(args) => commands::view::run(args, cli.quiet),
        Command::Render(args) => commands::render::run(args, cli.quiet),
        Command::Validate(args) => commands::validate::run(args, cli.quiet),
        Command::Fabrics(args) => commands::fabrics::run(args, cli.quiet),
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
