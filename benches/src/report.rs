//! The generated report (`docs/results.md`) and figures, from a [`Results`].

use plotters::style::{BLACK, RGBColor};
use roughtraj_inverse::JacobianStrategy;
use std::fmt::Write as _;

use crate::crater::CraterRun;
use crate::run::Results;
use crate::setup::ExperimentError;
use crate::stats::Quantiles;
use crate::svg::{Plot, Series};
use crate::sweep::LevelSummary;
use roughtraj_terrain::Crater;

const COLORS: [RGBColor; 6] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x8c, 0x56, 0x4b),
];
/// Grey of the flat plan and the tolerance line.
const GREY: RGBColor = RGBColor(0x7f, 0x7f, 0x7f);

/// Today's date, UTC, as YYYY-MM-DD (from the system clock; civil-from-days conversion).
pub fn today_utc() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    format!("{y:04}-{m:02}-{d:02}")
}

/// Gregorian (year, month, day) of a day count since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// Top view of the crater solves on `crater`.
pub fn crater_paths_svg(crater: &Crater, runs: &[CraterRun]) -> Result<String, ExperimentError> {
    let mut plot = Plot::new("§6.1 crater, top view", "world x (m)", "world y (m)");
    plot.equal_aspect = true;
    plot.size_px = (760, 560);
    let ((cx, cy), radius) = (crater.centre(), crater.radius());
    plot.circles
        .push((cx, cy, radius, RGBColor(0x8c, 0x56, 0x4b)));
    // the wall's half-height contour: smoothstep 3u² − 2u³ = 1/2 at u = 1/2
    plot.circles
        .push((cx, cy, 0.5 * radius, RGBColor(0xc7, 0xa5, 0x8f)));
    if let Some(p) = runs.first().and_then(|r| r.paths.as_ref()) {
        plot.series.push(Series {
            label: "2D plan (flat)".into(),
            points: p.flat_plan.clone(),
            color: GREY,
            dashed: true,
            markers: false,
        });
        plot.series.push(Series {
            label: "2D controls on crater".into(),
            points: p.flat_on_terrain.clone(),
            color: COLORS[1],
            dashed: false,
            markers: false,
        });
    }
    for (i, r) in runs.iter().enumerate() {
        if let Some(p) = &r.paths {
            plot.series.push(Series {
                label: format!("3D, {}", r.variant.label()),
                points: p.solution.clone(),
                color: COLORS[(i + 2) % COLORS.len()],
                dashed: i > 0,
                markers: false,
            });
        }
    }
    plot.series.push(Series {
        label: "start / goal".into(),
        points: vec![(0.0, 0.0), (3.0, 5.0)],
        color: BLACK,
        dashed: false,
        markers: true,
    });
    plot.to_svg()
        .map_err(|message| ExperimentError::Figure { message })
}

/// Position error per 3D iteration, log scale.
pub fn crater_convergence_svg(runs: &[CraterRun]) -> Result<String, ExperimentError> {
    let mut plot = Plot::new(
        "§6.1 crater: 3D solve convergence",
        "iteration (0 = 2D seed)",
        "position error (m, log)",
    );
    plot.log_y = true;
    for (i, r) in runs.iter().enumerate() {
        let points = r
            .error_per_iteration_m
            .iter()
            .enumerate()
            .map(|(k, e)| (k as f64, e.max(1e-9)))
            .collect();
        plot.series.push(Series {
            label: r.variant.label().into(),
            points,
            color: COLORS[i % COLORS.len()],
            dashed: false,
            markers: true,
        });
    }
    plot.series.push(Series {
        label: "1 mm tolerance".into(),
        points: vec![
            (0.0, 1e-3),
            (
                runs.iter()
                    .map(|r| r.error_per_iteration_m.len())
                    .max()
                    .unwrap_or(2)
                    .max(2) as f64
                    - 1.0,
                1e-3,
            ),
        ],
        color: GREY,
        dashed: true,
        markers: false,
    });
    plot.to_svg()
        .map_err(|message| ExperimentError::Figure { message })
}

/// Sweep: median iterations and median 2D miss (%) against roughness.
pub fn sweep_svg(levels: &[LevelSummary]) -> Result<String, ExperimentError> {
    let mut plot = Plot::new(
        "§6.2 roughness sweep",
        "roughness ρ (m)",
        "iterations / 2D miss (% of arc)",
    );
    let pick =
        |f: fn(&LevelSummary) -> Option<Quantiles>, g: fn(&Quantiles) -> f64| -> Vec<(f64, f64)> {
            levels
                .iter()
                .filter_map(|l| f(l).map(|q| (l.roughness_m, g(&q))))
                .collect()
        };
    plot.series.push(Series {
        label: "iterations, median".into(),
        points: pick(|l| l.iterations, |q| q.median),
        color: COLORS[0],
        dashed: false,
        markers: true,
    });
    plot.series.push(Series {
        label: "iterations, p90".into(),
        points: pick(|l| l.iterations, |q| q.p90),
        color: COLORS[0],
        dashed: true,
        markers: true,
    });
    plot.series.push(Series {
        label: "2D miss %, median".into(),
        points: pick(|l| l.miss_2d_percent, |q| q.median),
        color: COLORS[1],
        dashed: false,
        markers: true,
    });
    plot.series.push(Series {
        label: "2D miss %, p90".into(),
        points: pick(|l| l.miss_2d_percent, |q| q.p90),
        color: COLORS[1],
        dashed: true,
        markers: true,
    });
    plot.to_svg()
        .map_err(|message| ExperimentError::Figure { message })
}

fn q3(q: &Option<Quantiles>, scale: f64, digits: usize) -> String {
    match q {
        Some(q) => format!(
            "{:.d$} / {:.d$} / {:.d$}",
            q.median * scale,
            q.p90 * scale,
            q.max * scale,
            d = digits
        ),
        None => "–".into(),
    }
}

fn q2(q: &Option<Quantiles>, scale: f64, digits: usize) -> String {
    match q {
        Some(q) => format!(
            "{:.d$} / {:.d$}",
            q.median * scale,
            q.p90 * scale,
            d = digits
        ),
        None => "–".into(),
    }
}

/// How the report at `report` links to the data files in `out_dir`: the relative path when the
/// data sit below the report's directory (`results/` for the defaults, nothing when they share
/// it), else the data directory's path as given.
fn data_prefix(report: &std::path::Path, out_dir: &std::path::Path) -> String {
    let base = report.parent().unwrap_or(std::path::Path::new(""));
    let rel = out_dir.strip_prefix(base).unwrap_or(out_dir);
    let rel = rel.to_string_lossy().replace('\\', "/");
    if rel.is_empty() {
        String::new()
    } else {
        format!("{}/", rel.trim_end_matches('/'))
    }
}

/// The Markdown report.
pub fn markdown(r: &Results) -> String {
    let c = &r.config;
    let mut s = String::new();
    let total_sweep: usize = r.sweep.iter().map(|l| l.trials).sum();
    let _ = writeln!(s, "# Results: the paper's experiments\n");
    let d = data_prefix(&c.report, &c.out_dir);
    let _ = writeln!(
        s,
        "Generated by `cargo xtask experiment{}` on {} (mode **{}**, seed {}, {} rayon workers on {} logical CPUs, wall time {:.1} s). \
         Do not edit by hand: rerun the command. Raw data: [`{d}summary.json`]({d}summary.json), \
         [`{d}sweep_trials.csv`]({d}sweep_trials.csv) (one row per trial, failures included), \
         [`{d}planar_grid.csv`]({d}planar_grid.csv).\n",
        if c.mode == "quick" { " --quick" } else { "" },
        r.date,
        c.mode,
        c.seed,
        r.threads,
        r.cpus,
        r.wall_time_s
    );
    let _ = writeln!(
        s,
        "Vehicle: Rocky 7 (rocker-bogie, disc contact), the default forward model (RK4, steps ≤ 20 cm / 0.4 s, ≤ ½ grid cell, ≤ 0.4 of the shortest actuator time constant; every solution's integration error estimated by a re-simulation with half the steps), generator defaults \
         (tolerances 1 mm, 1 mm, 0.01 rad, 0.01 rad/s; ≤ 25 3D iterations); 3D Jacobians by **{}** (`--jacobian`). \
         **Timings** are wall time measured inside each worker with `Instant`; with {} workers on {} cores they are per-core \
         wall times, and other work may have shared the machine, so treat them as upper bounds.\n",
        match c.jacobian {
            JacobianStrategy::FiniteDifference =>
                "finite differences of the full model at every iteration (the paper's method)",
            JacobianStrategy::Broyden => "Broyden updates after one finite-difference Jacobian",
            JacobianStrategy::Surrogate =>
                "forward differences of the linearised-attitude surrogate (the last full simulation's attitudes replayed, corrected to first order for the displaced path; the default)",
            JacobianStrategy::Sensitivity =>
                "exact derivatives by tangent propagation (one simulation per iteration yields residual and Jacobian)",
        },
        r.threads,
        r.cpus
    );

    let _ = writeln!(s, "## 1. §6.1 crater\n");
    let _ = writeln!(
        s,
        "Crater of rim radius 4.5 m centred at (1.0, 0.5) m, floor 1.5 m deep, rim 0.4 m high, rim width 1.0 m; start at the \
         origin heading +x at 1 m/s; goal (3.0, 5.0) m, yaw 1.0 rad, v_f = 1 m/s, ω_f = 0. The 2D solution (flat ground, ideal \
         actuators) is driven over the crater with the full model of each variant; its miss seeds the 3D solve. The paper: \
         6.2% of the arc (45.3 cm), 3 iterations to millimetre accuracy.\n"
    );
    let _ = writeln!(
        s,
        "| actuators | 2D miss (m) | 2D miss (% of arc) | arc (m) | 3D iterations | simulations | params | final error x, y (mm), yaw (mrad), ω (mrad/s) | converged | solve time median (ms, {} runs) |",
        c.crater_repeats
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for run in &r.crater {
        let e = run.final_error;
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.2} | {:.2} | {} | {} | {} | {:.3}, {:.3}, {:.3}, {:.3} | {} ({}) | {:.1} |",
            run.variant.label(),
            run.miss_2d_m,
            run.miss_2d_percent,
            run.miss_2d_arc_m,
            run.iterations,
            run.simulations,
            run.parameters,
            1e3 * e[0],
            1e3 * e[1],
            1e3 * e[2],
            1e3 * e[3],
            if run.converged { "yes" } else { "no" },
            run.termination,
            1e3 * run.time_s.median
        );
    }
    let _ = writeln!(
        s,
        "\nPosition error per 3D iteration (m; iteration 0 is the 2D seed on the terrain):\n"
    );
    for run in &r.crater {
        let errs: Vec<String> = run
            .error_per_iteration_m
            .iter()
            .map(|e| format!("{e:.2e}"))
            .collect();
        let _ = writeln!(s, "- {}: {}", run.variant.label(), errs.join(" → "));
    }
    let _ = writeln!(
        s,
        "\n![crater top view](results/crater_paths.svg)\n\n![crater convergence](results/crater_convergence.svg)\n"
    );

    let _ = writeln!(s, "## 2. §6.2 roughness sweep\n");
    let _ = writeln!(
        s,
        "{} trials ({} per level × {} levels). Every trial draws its own terrain and goal from stream (level, trial) of the seed.\n",
        total_sweep,
        c.sweep_trials_per_level,
        r.sweep.len()
    );
    let _ = writeln!(
        s,
        "**Terrain family** (roughness ρ in m): h(x, y) = Σ_{{i=1..3}} A_i sin(k_i cos α_i x + φ_i) cos(k_i sin α_i y + χ_i) + \
         Σ_{{j=1..2}} B_j exp(−((x − x_j)² + (y − y_j)²) / (2σ_j²)), with A_i ~ ρ·U(0.5, 1), wavelength 2π/k_i ~ U(3, 12) m, \
         α_i ~ U(0, π), φ_i, χ_i ~ U(0, 2π); B_j ~ ρ·U(−1.5, 1.5), x_j ~ U(0, 9) m, y_j ~ U(−4, 4) m, σ_j ~ U(0.8, 2) m \
         (`roughtraj_terrain::{{Wave, Bump, Sum}}`; |h| ≤ 6ρ).\n"
    );
    let _ = writeln!(
        s,
        "**Goals** (reachable by construction): from the origin heading +x at 1 m/s, ideal-actuator controls with t_f ~ U(2.5, 10.5) s, \
         v ≡ 1 m/s, ω(t) = a t + b t² + c t³, a = 2κ₁/t_f², b = 3κ₂/t_f³, c = 4κ₃/t_f⁴, κ ~ U(−0.7, 0.7) rad, are simulated with \
         the full model on the trial's terrain; the terminal (x, y, yaw, ω) is the goal. Draws whose goal is not 2–10 m away, or \
         whose simulation fails, are redrawn (≤ 50 draws; otherwise the trial is recorded as `no_goal`). Ideal actuators, as in the \
         paper's §6.1 set-up.\n"
    );
    let _ = writeln!(
        s,
        "| ρ (m) | trials | with goal | converged | rate | iterations median / p90 / max | mean iter. | mean 3D sims | 2D miss (m) median / p90 | 2D miss (% arc) median / p90 | solve time (ms) median / p90 |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for l in &r.sweep {
        let _ = writeln!(
            s,
            "| {:.2} | {} | {} | {} | {:.1}% | {} | {:.2} | {:.1} | {} | {} | {} |",
            l.roughness_m,
            l.trials,
            l.with_goal,
            l.converged,
            100.0 * l.convergence_rate,
            q3(&l.iterations, 1.0, 0),
            l.mean_iterations,
            l.mean_simulations,
            q2(&l.miss_2d_m, 1.0, 3),
            q2(&l.miss_2d_percent, 1.0, 2),
            q2(&l.time_ms, 1.0, 1)
        );
    }
    let _ = writeln!(
        s,
        "\nIterations are over the converged trials; 2D miss and times over every trial with a goal.\n"
    );
    let first = r.sweep.first();
    let last = r.sweep.last();
    if let (Some(a), Some(b)) = (first, last) {
        let med = |q: &Option<Quantiles>| q.map_or(f64::NAN, |q| q.median);
        let _ = writeln!(
            s,
            "**The paper's claim** (iterations flat while the 2D error grows): from ρ = {:.2} m to ρ = {:.2} m the median 2D miss \
             goes from {:.2}% to {:.2}% of the arc ({:.1}×), while the mean iteration count goes from {:.2} to {:.2} and the median from \
             {:.0} to {:.0}; the convergence rate goes from {:.1}% to {:.1}%. (An iteration's cost depends on the Jacobian strategy: \
             with finite differences, the paper's method, each costs n + 1 simulations and fewer are needed; the secant methods \
             take more, cheaper iterations — compare the mean simulations, and see docs/performance.md for both.)\n",
            a.roughness_m,
            b.roughness_m,
            med(&a.miss_2d_percent),
            med(&b.miss_2d_percent),
            med(&b.miss_2d_percent) / med(&a.miss_2d_percent),
            a.mean_iterations,
            b.mean_iterations,
            med(&a.iterations),
            med(&b.iterations),
            100.0 * a.convergence_rate,
            100.0 * b.convergence_rate
        );
    }
    let _ = writeln!(s, "Failures by level (outcome: reason × count):\n");
    for l in &r.sweep {
        if l.failures.is_empty() {
            let _ = writeln!(s, "- ρ = {:.2}: none", l.roughness_m);
        } else {
            let f: Vec<String> = l
                .failures
                .iter()
                .map(|(k, n)| format!("`{k}` × {n}"))
                .collect();
            let _ = writeln!(s, "- ρ = {:.2}: {}", l.roughness_m, f.join("; "));
        }
    }
    let _ = writeln!(s, "\n![sweep](results/sweep.svg)\n");

    let _ = writeln!(s, "## 3. Planar solver on the standard target grid\n");
    let n = r.planar.len();
    let conv: Vec<_> = r.planar.iter().filter(|t| t.converged).collect();
    let it = Quantiles::of(conv.iter().map(|t| t.iterations as f64));
    let sims = Quantiles::of(conv.iter().map(|t| t.simulations as f64));
    let tm = Quantiles::of(r.planar.iter().map(|t| 1e3 * t.time_s));
    let err = Quantiles::of(conv.iter().map(|t| t.error_m));
    let _ = writeln!(
        s,
        "Start at the origin at 1 m/s; goals x ∈ {{5, 10, …, 30}} m × y ∈ {{−10, −5, 0, 5, 10}} m × yaw ∈ {{−60°, −30°, 0°, 30°, 60°}}, \
         v_f = 1 m/s, ω_f = 0; flat terrain, ideal actuators, `Generator::solve_flat` from the closed-form guess, flat solve on the closed-form flat model (`GeneratorOptions::fast_flat`: continuous time, Gauss–Legendre quadrature, analytic Jacobian) (flat tolerances \
         are 0.1× the 3D ones: 0.1 mm, 0.001 rad). A widely used interpreted implementation converges on 139 of these 150 from \
         its default guess.\n"
    );
    let _ = writeln!(
        s,
        "| goals | converged | iterations median / p90 / max | simulations median / p90 / max | final position error (mm) median / p90 / max | time (µs) median / p90 / max |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    let _ = writeln!(
        s,
        "| {} | **{}** | {} | {} | {} | {} |\n",
        n,
        conv.len(),
        q3(&it, 1.0, 0),
        q3(&sims, 1.0, 0),
        q3(&err, 1e3, 4),
        q3(&tm, 1e3, 1)
    );
    let failed: Vec<String> = r
        .planar
        .iter()
        .filter(|t| !t.converged)
        .map(|t| {
            format!(
                "({}, {}, {}°): {}",
                t.goal_x_m, t.goal_y_m, t.goal_yaw_deg, t.reason
            )
        })
        .collect();
    if failed.is_empty() {
        let _ = writeln!(s, "No goal failed.\n");
    } else {
        let _ = writeln!(s, "Failed goals: {}\n", failed.join("; "));
    }

    let _ = writeln!(s, "## 4. Suspension\n");
    let _ = writeln!(
        s,
        "Rocky 7 with disc contact, settled at random poses (x ~ U(0, 9) m, y ~ U(−4, 4) m, yaw ~ U(−π, π)) on terrains of the \
         sweep family: {} terrains × {} poses per level. Cold: no seed (best-fit-plane guess); warm: seeded by the configuration \
         settled 2 cm behind along the heading (the forward simulator's case). Rates are attempts per second per core (failed \
         settles included), measured in the worker over the whole batch.\n",
        c.settle_terrains_per_level, c.settle_poses_per_terrain
    );
    let _ = writeln!(
        s,
        "| ρ (m) | poses | cold ok | warm ok / tried | cold settles/s | warm settles/s | cold max residual (m) median / p90 / max | warm max residual (m) median / p90 / max | cold iterations median / p90 / max | warm iterations median / p90 / max | cold failures |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for l in &r.suspension {
        let res = |q: &Option<Quantiles>| match q {
            Some(q) => format!("{:.1e} / {:.1e} / {:.1e}", q.median, q.p90, q.max),
            None => "–".into(),
        };
        let f: Vec<String> = l
            .failures
            .iter()
            .map(|(k, n)| format!("{k} × {n}"))
            .collect();
        let _ = writeln!(
            s,
            "| {:.2} | {} | {} | {} / {} | {:.0} | {:.0} | {} | {} | {} | {} | {} |",
            l.roughness_m,
            l.poses,
            l.cold_ok,
            l.warm_ok,
            l.warm_tried,
            l.cold_per_s,
            l.warm_per_s,
            res(&l.cold_residual_m),
            res(&l.warm_residual_m),
            q3(&l.cold_iterations, 1.0, 0),
            q3(&l.warm_iterations, 1.0, 0),
            if f.is_empty() {
                "none".into()
            } else {
                f.join(", ")
            }
        );
    }
    // The figure the statistics ran with (the experiment settles with the default options).
    let tolerance = roughtraj_suspension::SettleOptions::default().tolerance_m;
    let _ = writeln!(
        s,
        "\nThe settle tolerance is {tolerance:.0e} m: a successful settle has every contact residual below it."
    );
    s
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_report_links_to_where_the_data_went() {
        use std::path::Path;
        let p = |r: &str, o: &str| super::data_prefix(Path::new(r), Path::new(o));
        assert_eq!(p("/repo/docs/results.md", "/repo/docs/results"), "results/");
        assert_eq!(p("/tmp/run/results.md", "/tmp/run"), "");
        assert_eq!(p("/repo/docs/results.md", "/tmp/run"), "/tmp/run/");
    }

    #[test]
    fn civil_from_days_matches_known_dates() {
        assert_eq!(super::civil_from_days(0), (1970, 1, 1));
        assert_eq!(super::civil_from_days(11_016), (2000, 2, 29));
        assert_eq!(super::civil_from_days(19_723), (2024, 1, 1));
    }
}
