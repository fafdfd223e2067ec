//! `muslin-fuzz`: the stable-toolchain fuzzer and the seed exporter used by
//! scripts/fuzz.sh (docs/fuzzing.md).
//!
//! ```text
//! muslin-fuzz list                          the target names
//! muslin-fuzz seeds DIR                     write DIR/<target>/<seed> for libFuzzer
//! muslin-fuzz run TARGET [--seconds S] [--iterations N] [--seed N] [--timeout S]
//! muslin-fuzz replay TARGET FILE...         run the target on saved inputs
//! ```
//!
//! A failing input is written to `fuzz/artifacts/<target>/crash-<hash>`
//! and the exit code is 1.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use muslin_fuzz::engine::{self, Budget, Failure};
use muslin_fuzz::{seeds, Target};

const USAGE: &str = "usage: muslin-fuzz list | seeds DIR | run TARGET [--seconds S] [--iterations N] [--seed N] [--timeout S] | replay TARGET FILE...";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}\n{USAGE}");
            ExitCode::from(2)
        }
    }
}

fn target_arg(name: Option<&String>) -> Result<Target, String> {
    let name = name.ok_or("expected a target name")?;
    Target::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Target::ALL.iter().map(|t| t.name()).collect();
        format!(
            "unknown target '{name}'; expected one of {}",
            names.join(", ")
        )
    })
}

fn run(args: &[String]) -> Result<ExitCode, String> {
    match args.first().map(String::as_str) {
        Some("list") => {
            for t in Target::ALL {
                println!("{}", t.name());
            }
            Ok(ExitCode::SUCCESS)
        }
        Some("seeds") => {
            let dir = PathBuf::from(args.get(1).ok_or("expected an output folder")?);
            for t in Target::ALL {
                let folder = dir.join(t.name());
                std::fs::create_dir_all(&folder)
                    .map_err(|e| format!("{}: {e}", folder.display()))?;
                let corpus = seeds::corpus(t);
                for (name, bytes) in &corpus {
                    let path = folder.join(format!("seed-{name}"));
                    std::fs::write(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
                }
                println!(
                    "{}: {} seeds in {}",
                    t.name(),
                    corpus.len(),
                    folder.display()
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Some("run") => {
            let target = target_arg(args.get(1))?;
            let mut budget = Budget {
                iterations: None,
                duration: None,
                input_timeout: Duration::from_secs(10),
            };
            let mut seed = 1u64;
            let mut rest = args[2..].iter();
            while let Some(flag) = rest.next() {
                let value = rest
                    .next()
                    .ok_or_else(|| format!("expected a value after {flag}"))?;
                let number = |v: &str| {
                    v.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite() && *x >= 0.0)
                        .ok_or_else(|| format!("expected a number after {flag}, found '{v}'"))
                };
                match flag.as_str() {
                    "--seconds" => budget.duration = Some(Duration::from_secs_f64(number(value)?)),
                    "--iterations" => budget.iterations = Some(number(value)? as u64),
                    "--seed" => seed = number(value)? as u64,
                    "--timeout" => budget.input_timeout = Duration::from_secs_f64(number(value)?),
                    _ => return Err(format!("unknown option '{flag}'")),
                }
            }
            if budget.duration.is_none() && budget.iterations.is_none() {
                budget.duration = Some(Duration::from_secs(60));
            }
            match engine::run(target, seed, budget) {
                Ok(stats) => {
                    println!(
                        "{}: {} inputs ({} seeds, {} accepted inputs added) in {:.1} s, {:.0}/s; slowest {:.3} s ({} bytes); no failure",
                        target.name(),
                        stats.inputs,
                        stats.seeds,
                        stats.pool_added,
                        stats.elapsed.as_secs_f64(),
                        stats.inputs as f64 / stats.elapsed.as_secs_f64().max(1e-9),
                        stats.slowest.as_secs_f64(),
                        stats.slowest_len,
                    );
                    Ok(ExitCode::SUCCESS)
                }
                Err(failure) => {
                    report(&failure);
                    Ok(ExitCode::from(1))
                }
            }
        }
        Some("replay") => {
            let target = target_arg(args.get(1))?;
            let mut failed = false;
            for file in &args[2..] {
                let bytes = std::fs::read(file).map_err(|e| format!("{file}: {e}"))?;
                match engine::run_one(target, &bytes, Duration::from_secs(10)) {
                    Ok(took) => println!("{file}: ok in {:.3} s", took.as_secs_f64()),
                    Err(failure) => {
                        println!("{file}: {}", failure.message);
                        failed = true;
                    }
                }
            }
            Ok(if failed {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            })
        }
        _ => Err("expected a command".into()),
    }
}

/// FNV-1a of the input, for the artifact's name.
fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

fn report(failure: &Failure) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("artifacts")
        .join(failure.target.name());
    let path = dir.join(format!("crash-{:016x}", fnv(&failure.input)));
    let saved = std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::write(&path, &failure.input))
        .is_ok();
    eprintln!(
        "{}: FAILED: {} ({} bytes{})",
        failure.target.name(),
        failure.message,
        failure.input.len(),
        if saved {
            format!(", saved to {}", path.display())
        } else {
            String::new()
        }
    );
}
