//! Project automation for roughtraj, run as `cargo xtask <task>` (see `cargo xtask help`).
//!
//! No shell scripts: every task is a sequence of cargo invocations written here, so it runs the
//! same on any machine that has the Rust toolchain.

use std::process::{Command, ExitCode};
use std::time::Instant;

const HELP: &str = "\
cargo xtask <task>

Tasks:
  test                 fmt check, clippy -D warnings (all targets), all tests, docs with -D warnings
  bench [FILTER]       run the criterion benchmarks (release), optionally filtered
  experiment [--quick] run the paper's experiments and write docs/results.md (release)
  help                 this text
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let task = args.first().map(String::as_str).unwrap_or("help");
    let rest = &args[args.len().min(1)..];
    let result = match task {
        "test" => test(),
        "bench" => bench(rest),
        "experiment" => experiment(rest),
        "help" | "--help" | "-h" => {
            print!("{HELP}");
            Ok(())
        }
        other => Err(format!("unknown task `{other}`\n\n{HELP}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("xtask: {message}");
            ExitCode::FAILURE
        }
    }
}

/// Runs one cargo command, echoing it, and fails with a message naming the step.
fn cargo(step: &str, args: &[&str], envs: &[(&str, &str)]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    eprintln!("xtask [{step}]: cargo {}", args.join(" "));
    let started = Instant::now();
    let status = Command::new(&cargo)
        .args(args)
        .envs(envs.iter().copied())
        .status()
        .map_err(|e| format!("{step}: could not start cargo: {e}"))?;
    eprintln!("xtask [{step}]: {:.1} s", started.elapsed().as_secs_f64());
    if status.success() {
        Ok(())
    } else {
        Err(format!("step `{step}` failed ({status})"))
    }
}

fn test() -> Result<(), String> {
    cargo("fmt", &["fmt", "--all", "--", "--check"], &[])?;
    cargo(
        "clippy",
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ],
        &[],
    )?;
    cargo("test", &["test", "--workspace", "--all-targets"], &[])?;
    cargo("doctest", &["test", "--workspace", "--doc"], &[])?;
    cargo(
        "doc",
        &["doc", "--workspace", "--no-deps"],
        &[("RUSTDOCFLAGS", "-D warnings")],
    )?;
    eprintln!("xtask: all checks passed (fmt, clippy, tests, doctests, docs)");
    Ok(())
}

fn bench(rest: &[String]) -> Result<(), String> {
    let mut args = vec!["bench", "-p", "roughtraj-benches"];
    if let Some(filter) = rest.first() {
        args.push("--");
        args.push(filter);
    }
    cargo("bench", &args, &[])
}

fn experiment(rest: &[String]) -> Result<(), String> {
    let mut args = vec![
        "run",
        "--release",
        "-p",
        "roughtraj-benches",
        "--bin",
        "experiment",
        "--",
    ];
    args.extend(rest.iter().map(String::as_str));
    cargo("experiment", &args, &[])
}
