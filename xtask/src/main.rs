//! Project automation for roughtraj, run as `cargo xtask <task>` (see `cargo xtask help`).
//!
//! No shell scripts: every task is a sequence of cargo invocations written here, so it runs the
//! same on any machine that has the Rust toolchain.

use std::process::{Command, ExitCode};
use std::time::Instant;

const HELP: &str = "\
cargo xtask <task>

Tasks:
  test                 fmt check, clippy -D warnings (all targets), all tests, docs with -D warnings,
                       then the 3D view's browser test (headless Chromium; see `browser`)
  browser              only the browser test: build the demo's and a `roughtraj view` page and
                       drive them in headless Chromium (needs Debian's chromium and
                       `npm ci --prefix crates/view/web/test`; ROUGHTRAJ_SKIP_BROWSER=1 skips it
                       explicitly, never under CI)
  bench [FILTER]       run the criterion benchmarks (release), optionally filtered
  experiment [--quick] run the paper's experiments and write docs/results.md (release);
                       experiment integrators [TRIALS]: the integrator study (docs/models.md)
  help                 this text
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let task = args.first().map(String::as_str).unwrap_or("help");
    let rest = &args[args.len().min(1)..];
    let result = match task {
        "test" => test(),
        "browser" => browser(),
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
    browser()?;
    eprintln!("xtask: all checks passed (fmt, clippy, tests, doctests, docs, browser)");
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

/// The browser test's npm project (playwright-core), relative to the workspace root.
const BROWSER_TEST_DIR: &str = "crates/view/web/test";

/// Builds view pages with the CLI and drives them in headless Chromium
/// (`crates/view/web/test/browser.mjs`).
fn browser() -> Result<(), String> {
    let root = workspace_root()?;
    let skip = std::env::var("ROUGHTRAJ_SKIP_BROWSER").unwrap_or_default();
    if !skip.is_empty() && skip != "0" {
        if std::env::var_os("CI").is_some() {
            return Err("browser: ROUGHTRAJ_SKIP_BROWSER is set, but CI must run the browser test; .ci/run installs Chromium and playwright-core".to_string());
        }
        eprintln!(
            "xtask [browser]: SKIPPED: ROUGHTRAJ_SKIP_BROWSER={skip} declares Chromium absent; the 3D view pages were NOT tested in a browser"
        );
        return Ok(());
    }
    let chromium = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".to_string());
    if !std::path::Path::new(&chromium).exists() {
        return Err(format!(
            "browser: no Chromium at {chromium}: install Debian's chromium (`apt-get install chromium`), set CHROMIUM to one, or set ROUGHTRAJ_SKIP_BROWSER=1 to skip this test explicitly"
        ));
    }
    let test_dir = root.join(BROWSER_TEST_DIR);
    if !test_dir.join("node_modules/playwright-core").is_dir() {
        return Err(format!(
            "browser: playwright-core is not installed: run `npm ci --prefix {BROWSER_TEST_DIR}` (needs Node.js and npm), or set ROUGHTRAJ_SKIP_BROWSER=1 to skip this test explicitly"
        ));
    }
    let out = root.join("target/view-test");
    if out.exists() {
        std::fs::remove_dir_all(&out)
            .map_err(|e| format!("browser: cannot clear {}: {e}", out.display()))?;
    }
    std::fs::create_dir_all(&out)
        .map_err(|e| format!("browser: cannot create {}: {e}", out.display()))?;
    let path = |p: &str| out.join(p).display().to_string();
    let cli = |step: &str, args: &[&str]| {
        let mut all = vec![
            "run",
            "-q",
            "-p",
            "roughtraj-cli",
            "--bin",
            "roughtraj",
            "--",
        ];
        all.extend_from_slice(args);
        cargo(step, &all, &[])
    };
    // The demo's page (plan --view's code path), and a page from `roughtraj view PLAN.json` of a
    // grid (bounded map) scenario.
    cli("browser: demo", &["demo", "--out-dir", &path("demo")])?;
    let grid = root.join("examples/grid.toml").display().to_string();
    cli(
        "browser: plan",
        &["plan", &grid, "--out", &path("grid.json")],
    )?;
    cli(
        "browser: plan",
        &["plan", &grid, "--out", &path("grid.csv")],
    )?;
    cli(
        "browser: view",
        &["view", &path("grid.json"), "--out", &path("grid.html")],
    )?;
    let script = test_dir.join("browser.mjs").display().to_string();
    eprintln!("xtask [browser]: node {script}");
    let started = Instant::now();
    let status = Command::new("node")
        .arg(&script)
        .args(["--screenshots", &path("screenshots")])
        .args([&path("demo/crater.html"), &path("demo/trajectory-3d.csv")])
        .args([&path("grid.html"), &path("grid.csv")])
        .env("CHROMIUM", &chromium)
        .status()
        .map_err(|e| format!("browser: could not start node (install Node.js): {e}"))?;
    eprintln!("xtask [browser]: {:.1} s", started.elapsed().as_secs_f64());
    if status.success() {
        Ok(())
    } else {
        Err(format!("step `browser` failed ({status})"))
    }
}

/// The workspace root (xtask's manifest directory's parent).
fn workspace_root() -> Result<std::path::PathBuf, String> {
    let manifest = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest
        .parent()
        .map(std::path::Path::to_path_buf)
        .ok_or_else(|| "xtask: its manifest directory has no parent".to_string())
}
