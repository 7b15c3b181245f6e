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
                       then the 3D view's browser test (headless Chromium; see `browser`), then the
                       Python package: staged from the workspace build, pytest in target/python-venv,
                       `maturin sdist` (the packaging metadata)
                       (ROUGHTRAJ_SKIP_PYTHON=1 skips that part; ROUGHTRAJ_PYTHON picks the interpreter)
  browser              only the browser test: write the view pages (plans of every vehicle preset,
                       lattices: crates/view/web/test/suite.mjs) and drive them in headless Chromium (needs Debian's chromium and
                       `npm ci --prefix crates/view/web/test`; ROUGHTRAJ_SKIP_BROWSER=1 skips it
                       explicitly, never under CI)
  python               the Python part of `test` alone (venv, staged package, pytest, sdist)
  bench [FILTER]       run the criterion benchmarks (release), optionally filtered
  experiment [--quick] run the paper's experiments and write docs/results.md (release);
                       experiment integrators [TRIALS]: the integrator study (docs/models.md)
  fuzz [--seconds N] [TARGET...]
                       run the cargo-fuzz targets in fuzz/ for N seconds each (default 60):
                       needs the nightly toolchain and `cargo install cargo-fuzz`; prints the
                       executions per target; crashes land in fuzz/artifacts/<target>/
  help                 this text
";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let task = args.first().map(String::as_str).unwrap_or("help");
    let rest = &args[args.len().min(1)..];
    let result = match task {
        "test" => test(),
        "browser" => browser(),
        "python" => python(),
        "bench" => bench(rest),
        "experiment" => experiment(rest),
        "fuzz" => fuzz(rest),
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
    if std::env::var_os("ROUGHTRAJ_SKIP_PYTHON").is_some() {
        eprintln!("xtask: ROUGHTRAJ_SKIP_PYTHON is set: the Python package is NOT tested");
        eprintln!("xtask: all checks passed (fmt, clippy, tests, doctests, docs, browser)");
        return Ok(());
    }
    python()?;
    eprintln!(
        "xtask: all checks passed (fmt, clippy, tests, doctests, docs, browser, Python package)"
    );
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

/// The workspace's debug artifacts that the browser and Python steps use: the CLI binary and
/// the Python extension (a cdylib), built with the same feature set as `cargo test --workspace
/// --all-targets` so that nothing is compiled twice. (`cargo run -p roughtraj-cli` or `maturin
/// develop` select one package, which resolves other features and recompiles the dependency
/// tree: 3 and 4.5 minutes on CI's 2 cores.)
fn workspace_artifacts() -> Result<PathBuf, String> {
    cargo(
        "build",
        &["build", "--quiet", "--workspace", "--all-targets"],
        &[],
    )?;
    let target = target_dir()?;
    Ok(target.join("debug"))
}

/// The target directory (`CARGO_TARGET_DIR` or the workspace's `target/`).
fn target_dir() -> Result<PathBuf, String> {
    Ok(std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or(workspace_root()?.join("target")))
}

/// The Python package: a virtual environment under target/ with the test tools, the package
/// staged in `target/python-package` (its pure-Python part and the extension module that the
/// workspace build made; `.cargo/config.toml` sets `PYO3_BUILD_EXTENSION_MODULE`, so that
/// cdylib does not link libpython, as maturin's would not), pytest on it (comparing it with the
/// CLI binary), and `maturin sdist`, which checks the packaging metadata (pyproject.toml, the
/// crate's manifest) without compiling again. `pip install ./crates/python` builds the same
/// crate with maturin in release.
fn python() -> Result<(), String> {
    let root = workspace_root()?;
    let target = target_dir()?;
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
    let debug = workspace_artifacts()?;
    let cli = debug.join("roughtraj");
    let staged = stage_python_package(&root, &target, &debug)?;
    // The staged package must be the one imported (not one a `pip install` left in the venv).
    let expected = staged.join("roughtraj").join("_roughtraj.abi3.so");
    let probe = Command::new(&python)
        .args([
            "-c",
            "import roughtraj._roughtraj as m, os; print(os.path.realpath(m.__file__))",
        ])
        .env("PYTHONPATH", &staged)
        .output()
        .map_err(|e| format!("python: could not start {}: {e}", python.display()))?;
    let imported = String::from_utf8_lossy(&probe.stdout).trim().to_string();
    let expected_real = std::fs::canonicalize(&expected)
        .map_err(|e| format!("python: {}: {e}", expected.display()))?;
    if !probe.status.success() || Path::new(&imported) != expected_real {
        return Err(format!(
            "python: `import roughtraj` loads {imported:?}, not the staged {}: {}",
            expected_real.display(),
            String::from_utf8_lossy(&probe.stderr).trim()
        ));
    }
    let tests = root.join("crates/python/tests");
    let tests = tests.to_string_lossy().into_owned();
    run(
        "pytest",
        &python,
        &["-m", "pytest", "-q", "-p", "no:cacheprovider", &tests],
        &[
            ("ROUGHTRAJ_CLI", cli.as_path()),
            ("PYTHONPATH", staged.as_path()),
        ],
    )?;
    let manifest = root.join("crates/python/Cargo.toml");
    let manifest = manifest.to_string_lossy().into_owned();
    let sdist = target.join("python-sdist");
    let sdist_arg = sdist.to_string_lossy().into_owned();
    run(
        "maturin sdist",
        &bin.join("maturin"),
        &["sdist", "--manifest-path", &manifest, "--out", &sdist_arg],
        &[("VIRTUAL_ENV", venv.as_path())],
    )
}

/// Copies the package's pure-Python files (crates/python/python/roughtraj, without a `.so` a
/// `maturin develop` may have left there) and the workspace's extension module into
/// `target/python-package/roughtraj`; returns `target/python-package`.
fn stage_python_package(root: &Path, target: &Path, debug: &Path) -> Result<PathBuf, String> {
    let source = root.join("crates/python/python/roughtraj");
    let stage = target.join("python-package");
    let package = stage.join("roughtraj");
    if stage.exists() {
        std::fs::remove_dir_all(&stage)
            .map_err(|e| format!("python: cannot clear {}: {e}", stage.display()))?;
    }
    std::fs::create_dir_all(&package)
        .map_err(|e| format!("python: cannot create {}: {e}", package.display()))?;
    let entries = std::fs::read_dir(&source)
        .map_err(|e| format!("python: cannot list {}: {e}", source.display()))?;
    for entry in entries {
        let path = entry
            .map_err(|e| format!("python: cannot list {}: {e}", source.display()))?
            .path();
        let keep = path.is_file()
            && path
                .extension()
                .is_some_and(|e| e == "py" || e == "pyi" || e == "typed");
        if let (true, Some(name)) = (keep, path.file_name()) {
            std::fs::copy(&path, package.join(name))
                .map_err(|e| format!("python: cannot copy {}: {e}", path.display()))?;
        }
    }
    let extension = debug.join("lib_roughtraj.so");
    std::fs::copy(&extension, package.join("_roughtraj.abi3.so")).map_err(|e| {
        format!(
            "python: cannot copy the extension module {}: {e}",
            extension.display()
        )
    })?;
    Ok(stage)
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
    let roughtraj = workspace_artifacts()?.join("roughtraj");
    // The test writes its pages with the CLI (crates/view/web/test/suite.mjs: the demo's page,
    // `roughtraj view` of plans and lattices, every vehicle preset) and drives them.
    let script = test_dir.join("browser.mjs").display().to_string();
    eprintln!("xtask [browser]: node {script}");
    let started = Instant::now();
    let status = Command::new("node")
        .arg(&script)
        .args(["--screenshots", &path("screenshots")])
        .args(["--roughtraj", &roughtraj.display().to_string()])
        .args(["--work", &path("pages")])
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

/// The workspace root, as cargo sees it from the current directory (`cargo locate-project
/// --workspace`): not xtask's compile-time manifest directory, which a target directory copied
/// from another checkout (a git worktree seeded with main's build) would still point at.
fn workspace_root() -> Result<std::path::PathBuf, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let out = Command::new(&cargo)
        .args(["locate-project", "--workspace", "--message-format", "plain"])
        .output()
        .map_err(|e| format!("xtask: could not start cargo locate-project: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "xtask: cargo locate-project failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let manifest = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    manifest
        .parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| format!("xtask: {} has no parent", manifest.display()))
}

/// The fuzz targets: the file stems of fuzz/fuzz_targets/*.rs.
fn fuzz_targets(root: &std::path::Path) -> Result<Vec<String>, String> {
    let dir = root.join("fuzz").join("fuzz_targets");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|e| format!("cannot list {}: {e}", dir.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let p = e.path();
            (p.extension()? == "rs").then(|| p.file_stem()?.to_str().map(str::to_string))?
        })
        .collect();
    names.sort();
    Ok(names)
}

fn fuzz(rest: &[String]) -> Result<(), String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .ok_or("xtask has no parent directory")?
        .to_path_buf();
    let mut seconds: u64 = 60;
    let mut chosen = Vec::new();
    let mut args = rest.iter();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seconds" => {
                seconds = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or("--seconds needs a whole number of seconds")?;
            }
            other => chosen.push(other.to_string()),
        }
    }
    let all = fuzz_targets(&root)?;
    if let Some(bad) = chosen.iter().find(|c| !all.contains(c)) {
        return Err(format!(
            "unknown fuzz target `{bad}`; targets: {}",
            all.join(", ")
        ));
    }
    let targets = if chosen.is_empty() { all } else { chosen };
    let mut summary = Vec::new();
    for t in &targets {
        // New inputs go to a scratch directory; the committed corpus is only read.
        let scratch = std::env::temp_dir().join(format!("roughtraj-fuzz-{t}"));
        std::fs::create_dir_all(&scratch).map_err(|e| format!("{}: {e}", scratch.display()))?;
        let corpus = root.join("fuzz").join("corpus").join(t);
        eprintln!("xtask [fuzz]: {t} for {seconds} s");
        let started = Instant::now();
        let out = Command::new("cargo")
            .current_dir(&root)
            .env_remove("RUSTUP_TOOLCHAIN")
            .args(["+nightly", "fuzz", "run", "--fuzz-dir", "fuzz", t])
            .arg(&scratch)
            .arg(&corpus)
            .args([
                "--",
                &format!("-max_total_time={seconds}"),
                "-timeout=20",
                "-rss_limit_mb=2048",
                "-max_len=65536",
            ])
            .output()
            .map_err(|e| format!("could not start `cargo +nightly fuzz`: {e} (install it with `cargo install cargo-fuzz`)"))?;
        let log = String::from_utf8_lossy(&out.stderr);
        let runs = log
            .lines()
            .rev()
            .find_map(|l| l.strip_prefix("Done ").and_then(|r| r.split(' ').next()))
            .unwrap_or("?")
            .to_string();
        let elapsed = started.elapsed().as_secs_f64();
        if !out.status.success() {
            let tail: Vec<&str> = log.lines().rev().take(40).collect();
            for l in tail.iter().rev() {
                eprintln!("{l}");
            }
            return Err(format!(
                "fuzz target `{t}` failed ({}); the crashing input is in fuzz/artifacts/{t}/: copy it to fuzz/regressions/{t}/ and fix",
                out.status
            ));
        }
        summary.push(format!("  {t:<14} {runs:>10} executions in {elapsed:.0} s"));
    }
    eprintln!("xtask [fuzz]: all targets ran clean:");
    for line in summary {
        eprintln!("{line}");
    }
    Ok(())
}
