//! `cargo xtask experiment [--quick]`: runs the paper's experiments and writes `docs/results/`
//! and `docs/results.md`. `experiment [--jacobian J] profile-crater [REPEATS] [VARIANT]` runs only the §6.1 crater solve
//! (ideal actuators), for profilers such as callgrind; `experiment profile-planar
//! [closed-form|simulated] [REPEATS]` solves only the 150-goal planar grid on one thread;
//! `experiment profile-settle [N] [cold|warm|chain|sensitivity]` repeats N Rocky 7 settles of
//! one pattern (for callgrind: run two N and divide the difference) and prints a hash of the
//! results, which a speed change must leave as it is.

use std::path::PathBuf;
use std::process::ExitCode;

use roughtraj_benches::run::{self, Config};
use roughtraj_benches::setup::{ActuatorVariant, ExperimentError};
use roughtraj_benches::suspension::SettlePattern;
use roughtraj_inverse::JacobianStrategy;

fn parse<T: std::str::FromStr>(flag: &str, value: Option<String>) -> Result<T, ExperimentError> {
    let v = value.ok_or_else(|| ExperimentError::Usage(format!("{flag} needs a value")))?;
    v.parse()
        .map_err(|_| ExperimentError::Usage(format!("{flag}: cannot parse `{v}`")))
}

fn main_inner() -> Result<(), ExperimentError> {
    let mut args = std::env::args().skip(1);
    let (mut quick, mut seed, mut trials, mut out, mut report) =
        (false, 20_240_601_u64, None, None, None);
    let mut levels: Option<Vec<f64>> = None;
    let mut jacobian = JacobianStrategy::default();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--seed" => seed = parse("--seed", args.next())?,
            "--levels" => {
                let v: String = parse("--levels", args.next())?;
                let l: Result<Vec<f64>, _> = v.split(',').map(str::parse).collect();
                levels = Some(l.map_err(|_| {
                    ExperimentError::Usage(format!("--levels: cannot parse `{v}`"))
                })?);
            }
            "--jacobian" => {
                let v: String = parse("--jacobian", args.next())?;
                jacobian = match v.as_str() {
                    "finite-difference" => JacobianStrategy::FiniteDifference,
                    "broyden" => JacobianStrategy::Broyden,
                    "surrogate" => JacobianStrategy::Surrogate,
                    "sensitivity" => JacobianStrategy::Sensitivity,
                    _ => {
                        return Err(ExperimentError::Usage(format!(
                            "--jacobian: `{v}` is not finite-difference, broyden, surrogate or sensitivity"
                        )));
                    }
                };
            }
            "--trials" => trials = Some(parse::<usize>("--trials", args.next())?),
            "--out" => out = Some(PathBuf::from(parse::<String>("--out", args.next())?)),
            "--report" => report = Some(PathBuf::from(parse::<String>("--report", args.next())?)),
            "integrators" => {
                let trials = match args.next() {
                    Some(r) => r.parse().map_err(|_| {
                        ExperimentError::Usage(format!("integrators: cannot parse `{r}`"))
                    })?,
                    None => 100,
                };
                let levels = levels
                    .clone()
                    .unwrap_or_else(|| roughtraj_benches::run::ROUGHNESS_LEVELS_M.to_vec());
                let study = roughtraj_benches::integrators::run(20, trials, seed, &levels)?;
                println!("{}", roughtraj_benches::integrators::markdown(&study));
                return Ok(());
            }
            "profile-crater" => {
                let (mut repeats, mut variant) = (1, ActuatorVariant::Ideal);
                for a in args.by_ref() {
                    match a.as_str() {
                        "ideal" => variant = ActuatorVariant::Ideal,
                        "lag" => variant = ActuatorVariant::Lag,
                        "slip" => variant = ActuatorVariant::Slip,
                        "lag-and-slip" => variant = ActuatorVariant::LagAndSlip,
                        r => repeats = parse("profile-crater", Some(r.to_string()))?,
                    }
                }
                let r = roughtraj_benches::crater::run(variant, jacobian, repeats)?;
                println!(
                    "crater ({variant:?}): 2D miss {:.3} m ({:.2}%), {} iterations, {} simulations, error {:.2e} m, median {:.1} ms",
                    r.miss_2d_m,
                    r.miss_2d_percent,
                    r.iterations,
                    r.simulations,
                    r.final_error_m,
                    1e3 * r.time_s.median
                );
                return Ok(());
            }
            "profile-settle" => {
                // For callgrind: N settles of one pattern (cold | warm | chain | sensitivity).
                let (mut calls, mut pattern) = (1000, SettlePattern::Warm);
                for a in args.by_ref() {
                    match a.as_str() {
                        "cold" => pattern = SettlePattern::Cold,
                        "warm" => pattern = SettlePattern::Warm,
                        "chain" => pattern = SettlePattern::Chain,
                        "sensitivity" => pattern = SettlePattern::Sensitivity,
                        r => calls = parse("profile-settle", Some(r.to_string()))?,
                    }
                }
                let hash = roughtraj_benches::suspension::profile(pattern, calls)?;
                println!("settle {pattern:?} x {calls}: result hash {hash:016x}");
                return Ok(());
            }
            "strategies" => {
                // The §6.1 crater with every actuator variant and Jacobian strategy.
                let repeats = match args.next() {
                    Some(r) => r.parse().map_err(|_| {
                        ExperimentError::Usage(format!("strategies: cannot parse `{r}`"))
                    })?,
                    None => 5,
                };
                println!(
                    "| actuators | Jacobian | converged | 3D iterations | full simulations | error (mm) | median time (ms) |"
                );
                println!("|---|---|---|---|---|---|---|");
                for variant in ActuatorVariant::ALL {
                    for strategy in [
                        JacobianStrategy::FiniteDifference,
                        JacobianStrategy::Broyden,
                        JacobianStrategy::Surrogate,
                        JacobianStrategy::Sensitivity,
                    ] {
                        let r = roughtraj_benches::crater::run(variant, strategy, repeats)?;
                        println!(
                            "| {variant:?} | {strategy:?} | {} | {} | {} | {:.3} | {:.2} |",
                            r.converged,
                            r.iterations,
                            r.simulations,
                            1e3 * r.final_error_m,
                            1e3 * r.time_s.median
                        );
                    }
                }
                return Ok(());
            }
            "profile-planar" => {
                let (mut model, mut repeats) = (roughtraj_inverse::FlatModel::ClosedForm, 1);
                for a in args.by_ref() {
                    match a.as_str() {
                        "closed-form" => model = roughtraj_inverse::FlatModel::ClosedForm,
                        "simulated" => model = roughtraj_inverse::FlatModel::Simulated,
                        r => repeats = parse("profile-planar", Some(r.to_string()))?,
                    }
                }
                let p = roughtraj_benches::planar::profile(model, repeats)?;
                let q = |q: Option<roughtraj_benches::stats::Quantiles>, scale: f64| {
                    q.map_or("-".to_string(), |q| {
                        format!(
                            "{:.1} / {:.1} / {:.1}",
                            scale * q.median,
                            scale * q.p90,
                            scale * q.max
                        )
                    })
                };
                println!(
                    "planar grid ({model:?}): {}/{} converged; per solve median / p90 / max: {} us, {} iterations, {} evaluations",
                    p.converged,
                    p.solves,
                    q(p.time_s, 1e6),
                    q(p.iterations, 1.0),
                    q(p.simulations, 1.0)
                );
                return Ok(());
            }
            "lut" => {
                // Lookup tables for initial guesses: both flat models; writes its section of
                // the report (`--report`, default docs/results.md).
                let studies = [
                    roughtraj_benches::lut::run(roughtraj_inverse::FlatModel::ClosedForm)?,
                    roughtraj_benches::lut::run(roughtraj_inverse::FlatModel::Simulated)?,
                ];
                let section = roughtraj_benches::lut::markdown(&studies);
                println!("{section}");
                let path = report
                    .clone()
                    .unwrap_or_else(|| Config::new(quick, seed).report);
                let old = std::fs::read_to_string(&path).unwrap_or_default();
                let text = roughtraj_benches::lut::replace_section(&old, &section);
                std::fs::write(&path, text).map_err(|source| ExperimentError::Io {
                    path: path.clone(),
                    source,
                })?;
                eprintln!("wrote {}", path.display());
                return Ok(());
            }
            "-h" | "--help" => return Err(ExperimentError::Usage("help".into())),
            other => {
                return Err(ExperimentError::Usage(format!(
                    "unknown argument `{other}`"
                )));
            }
        }
    }
    let mut config = Config::new(quick, seed);
    config.jacobian = jacobian;
    if let Some(n) = trials {
        config.sweep_trials_per_level = n;
        config.mode = "custom".into();
    }
    if let Some(l) = levels {
        config.levels_m = l;
        config.mode = "custom".into();
    }
    // `--out DIR` alone sends the report there too (DIR/results.md): a run pointed elsewhere
    // never overwrites docs/results.md.
    if let Some(o) = out {
        config.report = o.join("results.md");
        config.out_dir = o;
    }
    if let Some(r) = report {
        config.report = r;
    }
    eprintln!(
        "experiment: mode {}, seed {}, {} sweep trials per level, {} threads",
        config.mode,
        config.seed,
        config.sweep_trials_per_level,
        rayon::current_num_threads()
    );
    let results = run::run(config)?;
    for p in run::write_outputs(&results)? {
        eprintln!("wrote {}", p.display());
    }
    for c in &results.crater {
        eprintln!(
            "crater {:>14}: 2D miss {:.3} m = {:.2}% of arc; 3D {} iterations, error {:.2e} m, {}",
            c.variant.label(),
            c.miss_2d_m,
            c.miss_2d_percent,
            c.iterations,
            c.final_error_m,
            c.termination
        );
    }
    for l in &results.sweep {
        eprintln!(
            "sweep rho {:.2}: {}/{} converged, mean iterations {:.2}, median 2D miss {:.2}%",
            l.roughness_m,
            l.converged,
            l.with_goal,
            l.mean_iterations,
            l.miss_2d_percent.map_or(f64::NAN, |q| q.median)
        );
    }
    let planar_ok = results.planar.iter().filter(|t| t.converged).count();
    eprintln!(
        "planar grid: {planar_ok}/{} converged; total {:.1} s",
        results.planar.len(),
        results.wall_time_s
    );
    Ok(())
}

fn main() -> ExitCode {
    match main_inner() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("experiment: {e}");
            ExitCode::FAILURE
        }
    }
}
