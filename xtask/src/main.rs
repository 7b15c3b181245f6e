//! Project automation for roughtraj, run as `cargo xtask <task>` (see `cargo xtask help`).
//!
//! No shell scripts: every task is a sequence of cargo invocations written here, so it runs the
//! same on any machine that has the Rust toolchain.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

const HELP: &str = "\
cargo xtask <task>

Tasks:
  test                 fmt check, clippy -D warnings (all targets), all tests, docs with -D warnings,
                       then the Python package: built into target/python-venv, pytest
                       (ROUGHTRAJ_SKIP_PYTHON=1 skips that part; ROUGHTRAJ_PYTHON picks the interpreter)
  python               the Python part of `test` alone (venv, maturin develop, pytest)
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
        "python" => python(),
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
    if std::env::var_os("ROUGHTRAJ_SKIP_PYTHON").is_some() {
        eprintln!("xtask: ROUGHTRAJ_SKIP_PYTHON is set: the Python package is NOT tested");
        eprintln!("xtask: all checks passed (fmt, clippy, tests, doctests, docs)");
        return Ok(());
    }
    python()?;
    eprintln!("xtask: all checks passed (fmt, clippy, tests, doctests, docs, Python package)");
    Ok(())
}

/// What the Python step needs in its virtual environment (also what `.ci/run` installs).
const PYTHON_REQUIREMENTS: &str = "crates/python/requirements-test.txt";

/// Runs a program, echoing it, and fails with a message naming the step.
fn run(step: &str, program: &Path, args: &[&str], envs: &[(&str, &Path)]) -> Result<(), String> {
    eprintln!("xtask [{step}]: {} {}", program.display(), args.join(" "));
    let started = Instant::now();
    let status = Command::new(program)
        .args(args)
        .envs(envs.iter().map(|(k, v)| (*k, v.as_os_str())))
        .status()
        .map_err(|e| format!("{step}: could not start {}: {e}", program.display()))?;
    eprintln!("xtask [{step}]: {:.1} s", started.elapsed().as_secs_f64());
    if status.success() {
        Ok(())
    } else {
        Err(format!("step `{step}` failed ({status})"))
    }
}

/// The workspace root (xtask lives in `<root>/xtask`).
fn workspace_root() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    here.parent().unwrap_or(here).to_path_buf()
}

/// The Python package: a virtual environment under target/, the extension built into it by
/// `maturin develop --release` (what `pip install` builds; the dev profile would rebuild the
/// dependencies anyway, as maturin builds this crate alone and so unifies other features), then
/// pytest (which compares the package with the CLI binary that `cargo test` built).
fn python() -> Result<(), String> {
    let root = workspace_root();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let venv = target.join("python-venv");
    let bin = venv.join("bin");
    let python = bin.join("python");
    if !python.exists() {
        let base = std::env::var_os("ROUGHTRAJ_PYTHON")
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("python3"));
        let venv_arg = venv.to_string_lossy().into_owned();
        run("python venv", &base, &["-m", "venv", &venv_arg], &[]).map_err(|e| {
            format!("{e}: the Python package needs Python >= 3.10 with venv (set ROUGHTRAJ_PYTHON, or ROUGHTRAJ_SKIP_PYTHON=1 to skip it)")
        })?;
    }
    let ready = Command::new(&python)
        .args(["-c", "import numpy, pytest, dask.distributed, matplotlib"])
        .status()
        .is_ok_and(|s| s.success())
        && bin.join("maturin").exists();
    if !ready {
        let requirements = root.join(PYTHON_REQUIREMENTS);
        let requirements = requirements.to_string_lossy().into_owned();
        run(
            "python deps",
            &python,
            &["-m", "pip", "install", "--quiet", "-r", &requirements],
            &[],
        )?;
    }
    // The CLI binary that `cargo test` built (pytest compares the package with it).
    let cli = target.join("debug").join("roughtraj");
    if !cli.exists() {
        cargo("cli", &["build", "--quiet", "-p", "roughtraj-cli"], &[])?;
    }
    let manifest = root.join("crates/python/Cargo.toml");
    let manifest = manifest.to_string_lossy().into_owned();
    let envs = [
        ("VIRTUAL_ENV", venv.as_path()),
        ("CARGO_TARGET_DIR", target.as_path()),
    ];
    run(
        "maturin develop",
        &bin.join("maturin"),
        &[
            "develop",
            "--quiet",
            "--release",
            "--manifest-path",
            &manifest,
        ],
        &envs,
    )?;
    let tests = root.join("crates/python/tests");
    let tests = tests.to_string_lossy().into_owned();
    run(
        "pytest",
        &python,
        &["-m", "pytest", "-q", "-p", "no:cacheprovider", &tests],
        &[("ROUGHTRAJ_CLI", cli.as_path())],
    )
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
