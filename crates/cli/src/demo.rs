//! `roughtraj demo`: the paper's crater example with built-in defaults.

use std::path::{Path, PathBuf};

use roughtraj::Scenario;

use crate::cli::{DemoArgs, DemoName};
use crate::plan::{self, PlanRun};
use crate::{CliError, plot, table};

/// The files a demo writes, relative to its output directory.
pub const DEMO_FILES: [&str; 7] = [
    "crater.toml",
    "trajectory-2d.csv",
    "trajectory-3d.csv",
    "report.json",
    "crater.svg",
    "crater.png",
    "crater.html",
];

/// Runs the demo into `out_dir`; returns the run and the files written.
pub fn run_demo(name: DemoName, out_dir: &Path) -> Result<(PlanRun, Vec<PathBuf>), CliError> {
    let scenario = match name {
        DemoName::Crater => Scenario::crater_demo(),
    };
    std::fs::create_dir_all(out_dir).map_err(|e| CliError::output(out_dir, e))?;
    let scenario_path = out_dir.join("crater.toml");
    let text = scenario
        .to_toml_string()
        .map_err(|e| CliError::output(&scenario_path, e))?;
    let text = format!(
        "# The paper's crater example (Howard & Kelly §6.1), written by `roughtraj demo`.\n\
         # Reproduce with: roughtraj plan crater.toml --out traj.csv --plot traj.svg\n\n{text}"
    );
    let mut pending = crate::output::PendingFile::create(&scenario_path)?;
    std::io::Write::write_all(pending.file(), text.as_bytes())
        .map_err(|e| CliError::output(&scenario_path, e))?;
    pending.commit()?;
    let run = plan::solve(scenario, &scenario_path, out_dir)?;
    let report = run.report();
    let mut written = vec![scenario_path];
    if let Some(miss) = &run.solution.flat_miss {
        let p = out_dir.join("trajectory-2d.csv");
        table::write_csv_file(&miss.trajectory, None, &p)?;
        written.push(p);
    }
    let p = out_dir.join("trajectory-3d.csv");
    let hazards = run.hazards().and_then(Result::ok);
    table::write_csv_file(&run.solution.trajectory, hazards.as_ref(), &p)?;
    written.push(p);
    let p = out_dir.join("report.json");
    let json = serde_json::to_string_pretty(&report).map_err(|e| CliError::output(&p, e))?;
    let mut pending = crate::output::PendingFile::create(&p)?;
    std::io::Write::write_all(pending.file(), json.as_bytes())
        .map_err(|e| CliError::output(&p, e))?;
    pending.commit()?;
    written.push(p);
    let mut figure = run.figure();
    figure.hazards = hazards.as_ref();
    for name in ["crater.svg", "crater.png"] {
        let p = out_dir.join(name);
        plot::draw(&figure, &p)?;
        written.push(p);
    }
    let p = out_dir.join("crater.html");
    crate::view::write_plan_view(&run, &p)?;
    written.push(p);
    Ok((run, written))
}

/// Runs `roughtraj demo`.
pub fn run(args: &DemoArgs) -> Result<(), CliError> {
    let (run, written) = run_demo(args.name, &args.out_dir)?;
    let mut text = String::from(
        "The paper's crater (Howard & Kelly §6.1): Rocky 7 from inside a crater to a goal just over its lip,\n\
         relative goal x 3.0 m, y 5.0 m, yaw 1.0 rad, v0 = v_f = 1 m/s.\n\n",
    );
    text.push_str(&run.report().summary());
    text.push_str("\nwrote:\n");
    for p in &written {
        text.push_str(&format!("  {}\n", p.display()));
    }
    crate::output::print(&text)?;
    match run.failure {
        None => Ok(()),
        Some(failure) => Err(CliError::NotConverged {
            path: run.source,
            source: Box::new(failure),
        }),
    }
}
