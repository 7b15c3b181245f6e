//! The `roughtraj` command: plan trajectories on rough terrain, settle a rover on a map, run the
//! paper's crater demo. See `roughtraj --help` and the `roughtraj_cli` library docs.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = roughtraj_cli::Cli::parse();
    match roughtraj_cli::run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            roughtraj_cli::output::warn(&format!("error: {}", error.report()));
            ExitCode::from(error.exit_code())
        }
    }
}
