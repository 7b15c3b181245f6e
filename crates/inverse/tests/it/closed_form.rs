//! The closed-form flat model: against a fine-step RK4 simulation, closed forms (straight line,
//! circular arcs, clothoids by Fresnel series), central differences of its Jacobian, and the
//! flat solve on it over the standard planar grid.

use std::f64::consts::PI;

use proptest::prelude::*;
use roughtraj_actuator::{Actuation, BodyVelocity};
use roughtraj_forward::{
    Controls, Integrator, PolynomialControls, SimOptions, Simulator, SpeedProfile, StartState,
    TerrainMode,
};
use roughtraj_inverse::planar::{PlanarError, PlanarJacobian, PlanarModel, Quadrature};
use roughtraj_inverse::{
    Component, Constraints, FlatModel, Generator, GeneratorOptions, Goal, TerminalError,
};
use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};
use roughtraj_terrain::Plane;

use crate::common::origin;

/// The forward simulator in flat mode with ideal actuators, RK4 at steps of `step_m` / 1 m/s.
fn rk4_flat(step_m: f64) -> Simulator<RockerBogie, Actuation> {
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let options = SimOptions {
        integrator: Integrator::Rk4,
        max_ds_m: step_m,
        max_dt_s: step_m,
        terrain_mode: TerrainMode::Flat,
        ..SimOptions::default()
    };
    Simulator::new(settler, Actuation::rocky7_ideal(), options).unwrap()
}

/// The start state the controls begin from (the simulator starts at the commanded v0, ω0).
fn start_of(controls: &PolynomialControls) -> StartState {
    StartState::new(
        PlanarPose::default(),
        BodyVelocity::new(controls.v0(), controls.omega0()),
    )
}

/// Controls over the solver's range: turns, S-curves, speed ramps, 5–46 s.
fn sample_controls() -> Vec<PolynomialControls> {
    let tied = |v0, w0, vf, abc, t| PolynomialControls::cubic_to_speed(v0, w0, vf, abc, t).unwrap();
    vec![
        tied(1.0, 0.0, 1.0, [0.02, -0.002, 4e-5], 20.0),
        tied(1.0, 0.1, 0.5, [0.05, -0.01, 0.0004], 20.0),
        tied(1.0, 0.0, 1.0, [0.0834, -0.00367, -1.077e-4], 31.2),
        tied(0.5, -0.2, 1.5, [0.1, 0.0, -0.001], 12.0),
        tied(1.0, 0.0, 1.0, [-0.01, 0.0012, -2.5e-5], 46.0),
        PolynomialControls::cubic_linear(1.0, 0.05, [0.03, -0.004, 1e-4, 0.02], 25.0).unwrap(),
    ]
}

#[test]
fn the_closed_form_model_matches_a_fine_step_rk4_simulation_to_a_nanometre() {
    let model = PlanarModel::default();
    let (mut fine, mut finer) = (rk4_flat(2e-3), rk4_flat(1e-3));
    for controls in sample_controls() {
        let start = start_of(&controls);
        let a = fine
            .simulate_terminal(&Plane::FLAT, &start, &controls, None)
            .unwrap();
        let b = finer
            .simulate_terminal(&Plane::FLAT, &start, &controls, None)
            .unwrap();
        // The reference converges: halving RK4's step changes it by far less than 1e-9 m.
        assert!((a.x - b.x).hypot(a.y - b.y) < 2e-10, "{controls:?}");
        let end = model.terminal(&controls).unwrap();
        let miss = (end.x_m - b.x).hypot(end.y_m - b.y);
        assert!(miss < 1e-9, "{controls:?}: {miss:e} m");
        assert!(end.error_bound_m <= 1e-10);
        assert!((end.yaw_rad - b.yaw_unwrapped).abs() < 1e-10);
        assert!((end.omega_rad_s - b.omega).abs() < 1e-12);
        assert!((end.v_m_s - b.v).abs() < 1e-12);
    }
}

#[test]
fn a_straight_line_covers_the_mean_speed_times_the_duration() {
    let controls = PolynomialControls::cubic_to_speed(0.5, 0.0, 1.5, [0.0; 3], 4.0).unwrap();
    let end = PlanarModel::default().terminal(&controls).unwrap();
    assert!(
        (end.x_m - 4.0).abs() < 1e-14 && end.y_m.abs() < 1e-14,
        "{end:?}"
    );
    assert_eq!(end.yaw_rad, 0.0);
    assert_eq!(end.v_m_s, 1.5);
}

/// ∫₀ᵀ (v0 + d t) e^{iωt} dt in closed form (integration by parts), as (x, y).
fn arc(v0: f64, d: f64, w: f64, t: f64) -> (f64, f64) {
    let (s, c) = (w * t).sin_cos();
    // (e^{iwT} − 1)/(iw) = (sin wT − i (cos wT − 1))/w;  T e^{iwT}/(iw) = T (sin wT − i cos wT)/w
    let ex = (s / w, (1.0 - c) / w);
    let te = (t * s / w, -t * c / w);
    let e2 = ((c - 1.0) / (w * w), s / (w * w));
    (v0 * ex.0 + d * (te.0 + e2.0), v0 * ex.1 + d * (te.1 + e2.1))
}

#[test]
fn circular_arcs_match_their_closed_form() {
    let model = PlanarModel::default();
    for (v0, vf, w, t) in [
        (1.0, 1.0, 0.25, 2.0 * PI), // a quarter of a 4 m circle
        (1.0, 1.0, -0.3, 5.0 * PI), // three quarters and more, turning right
        (0.5, 2.0, 0.4, 10.0),      // speeding up: a spiral
        (2.0, 0.2, 1.0, 3.0 * PI),  // slowing down through 1.5 turns
    ] {
        let controls = PolynomialControls::cubic_to_speed(v0, w, vf, [0.0; 3], t).unwrap();
        let end = model.terminal(&controls).unwrap();
        let (x, y) = arc(v0, (vf - v0) / t, w, t);
        assert!(
            (end.x_m - x).hypot(end.y_m - y) < 1e-10,
            "{v0} {vf} {w} {t}: ({}, {}) vs ({x}, {y})",
            end.x_m,
            end.y_m
        );
        assert!((end.yaw_rad - w * t).abs() < 1e-13);
    }
}

/// Fresnel integrals C(z) = ∫₀ᶻ cos(πu²/2) du and S(z) by their power series (|z| ≤ 2.5: the
/// terms stay below ~2e4, so the sums keep ~12 digits).
fn fresnel(z: f64) -> (f64, f64) {
    // C + iS = Σ (iπ/2)ⁿ z^(2n+1) / (n! (2n + 1)): term_n = xⁿ/n! · z with x = πz²/2, and iⁿ
    // sends n ≡ 0, 1, 2, 3 (mod 4) to +C, +S, −C, −S
    let x = PI / 2.0 * z * z;
    let (mut c, mut s) = (0.0, 0.0);
    let mut term = z;
    for n in 0..200 {
        let value = term / (2 * n + 1) as f64;
        match n % 4 {
            0 => c += value,
            1 => s += value,
            2 => c -= value,
            _ => s -= value,
        }
        term *= x / (n + 1) as f64;
        if term < 1e-30 {
            break;
        }
    }
    (c, s)
}

#[test]
fn the_fresnel_series_reproduces_known_values() {
    // C(1) = 0.7798934003768228, S(1) = 0.4382591473903548 (tables)
    let (c, s) = fresnel(1.0);
    assert!((c - 0.779_893_400_376_822_8).abs() < 1e-14, "{c}");
    assert!((s - 0.438_259_147_390_354_8).abs() < 1e-14, "{s}");
}

#[test]
fn clothoids_match_the_fresnel_integrals() {
    let model = PlanarModel::default();
    for (a, t) in [(0.1, 8.0), (0.05, 12.0), (-0.2, 5.0), (0.02, 25.0)] {
        // ψ = a t²/2: x + iy = √(π/|a|) (C(z) ± i S(z)), z = T √(|a|/π)
        let controls = PolynomialControls::cubic_to_speed(1.0, 0.0, 1.0, [a, 0.0, 0.0], t).unwrap();
        let end = model.terminal(&controls).unwrap();
        let scale = (PI / f64::abs(a)).sqrt();
        let (c, s) = fresnel(t / scale);
        let (x, y) = (scale * c, scale * s * a.signum());
        assert!(
            (end.x_m - x).hypot(end.y_m - y) < 1e-10,
            "a {a}, T {t}: ({}, {}) vs ({x}, {y})",
            end.x_m,
            end.y_m
        );
    }
}

/// The Jacobian of `controls` by 4-point central differences (error O(h⁴)) of a model with a
/// fixed panel count (smooth in the parameters), with steps that move the end by ~1e-3.
fn central_differences(model: &PlanarModel, controls: &PolynomialControls) -> Vec<[f64; 5]> {
    let p = controls.params().to_vec();
    let t = controls.duration();
    let n_omega = controls.omega_degree();
    let eval = |q: &[f64]| {
        let mut c = *controls;
        c.set_params(q).unwrap();
        let e = model.terminal(&c).unwrap();
        [e.x_m, e.y_m, e.yaw_rad, e.omega_rad_s, e.v_m_s]
    };
    (0..p.len())
        .map(|j| {
            let power = if j + 1 == p.len() {
                0
            } else if j < n_omega {
                j + 2
            } else {
                j - n_omega + 1
            } as i32;
            let h = 1e-3 / t.powi(power).max(1e-12);
            let at = |k: f64| {
                let mut q = p.clone();
                q[j] += k * h;
                eval(&q)
            };
            let (p2, p1, m1, m2) = (at(2.0), at(1.0), at(-1.0), at(-2.0));
            let mut col = [0.0; 5];
            for i in 0..5 {
                col[i] = (-p2[i] + 8.0 * p1[i] - 8.0 * m1[i] + m2[i]) / (12.0 * h);
            }
            col
        })
        .collect()
}

/// Largest |J − FD| relative to the larger of |J_ij| and 1e-3 × the column's norm (an entry that
/// is zero analytically is compared with its column: its difference is pure rounding), and where
/// (row, column, analytic, difference).
fn jacobian_mismatch(
    model: &PlanarModel,
    controls: &PolynomialControls,
) -> (f64, (usize, usize, f64, f64)) {
    let mut jac = PlanarJacobian::default();
    model.terminal_with_jacobian(controls, &mut jac).unwrap();
    let fd = central_differences(model, controls);
    let rows = [
        Component::X,
        Component::Y,
        Component::Yaw,
        Component::Omega,
        Component::V,
    ];
    let mut worst = (0.0, (0, 0, 0.0, 0.0));
    for (j, col) in fd.iter().enumerate() {
        let norm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
        for (i, c) in rows.iter().enumerate() {
            let analytic = jac.row(*c)[j];
            let scale = analytic.abs().max(1e-3 * norm).max(1e-300);
            let relative = (analytic - col[i]).abs() / scale;
            if relative > worst.0 {
                worst = (relative, (i, j, analytic, col[i]));
            }
        }
    }
    worst
}

#[test]
fn the_analytic_jacobian_matches_central_differences() {
    let model = PlanarModel::new(Quadrature::Panels(8), 8).unwrap();
    let mut controls = sample_controls();
    controls.push(
        PolynomialControls::new(1.0, 0.1, 5, SpeedProfile::TerminalSpeed { v_f: 0.6 }, 15.0)
            .and_then(|mut c| {
                c.set_params(&[0.05, -0.01, 0.001, -5e-5, 1e-6, 15.0])?;
                Ok(c)
            })
            .unwrap(),
    );
    controls.push(
        PolynomialControls::new(0.8, 0.0, 3, SpeedProfile::Polynomial { degree: 2 }, 10.0)
            .and_then(|mut c| {
                c.set_params(&[0.1, -0.02, 0.001, 0.05, -0.003, 10.0])?;
                Ok(c)
            })
            .unwrap(),
    );
    for c in &controls {
        let (worst, at) = jacobian_mismatch(&model, c);
        assert!(worst < 1e-7, "{c:?}: relative mismatch {worst:e} at {at:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn the_analytic_jacobian_matches_central_differences_anywhere(
        v0 in 0.2..2.0_f64, vf in 0.2..2.0_f64, w0 in -0.3..0.3_f64,
        a in -1.0..1.0_f64, b in -1.0..1.0_f64, c in -1.0..1.0_f64, t in 2.0..40.0_f64,
    ) {
        // coefficients scaled so each turns the heading by ≲ 1 rad over the duration
        let abc = [a / (t * t), b / t.powi(3), c / t.powi(4)];
        let controls = PolynomialControls::cubic_to_speed(v0, w0 / t.max(1.0), vf, abc, t).unwrap();
        let model = PlanarModel::new(Quadrature::Panels(6), 6).unwrap();
        let (worst, at) = jacobian_mismatch(&model, &controls);
        prop_assert!(worst < 1e-7, "relative mismatch {:e} at {:?}", worst, at);
    }
}

fn closed_form_generator() -> Generator<RockerBogie, Actuation> {
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    Generator::new(
        settler,
        Actuation::rocky7_ideal(),
        SimOptions::default(),
        GeneratorOptions::fast_flat(),
    )
    .unwrap()
}

#[test]
fn fast_flat_solves_on_the_closed_form_model_and_the_default_on_the_simulator() {
    assert_eq!(
        GeneratorOptions::fast_flat().flat.model,
        FlatModel::ClosedForm
    );
    assert_eq!(GeneratorOptions::default().flat.model, FlatModel::Simulated);
}

#[test]
fn the_closed_form_flat_solve_converges_on_the_whole_grid_and_its_answers_hold_in_rk4() {
    let mut generator = closed_form_generator();
    let mut reference = rk4_flat(0.01);
    let start = origin(1.0);
    let mut failures = Vec::new();
    let mut max_iterations = 0;
    let mut panels = [0usize; 4];
    for x in [5.0, 10.0, 15.0, 20.0, 25.0, 30.0] {
        for y in [-10.0, -5.0, 0.0, 5.0, 10.0] {
            for yaw_deg in [-60.0_f64, -30.0, 0.0, 30.0, 60.0] {
                let goal = Goal {
                    x,
                    y,
                    yaw: yaw_deg.to_radians(),
                    v: 1.0,
                    omega: 0.0,
                };
                let stage = match generator.solve_flat(&start, &goal) {
                    Ok(s) if s.converged() => s,
                    other => {
                        failures.push((x, y, yaw_deg, format!("{other:?}")));
                        continue;
                    }
                };
                max_iterations = max_iterations.max(stage.iterations);
                let end = PlanarModel::default().terminal(&stage.controls).unwrap();
                panels[end.panels.min(4) - 1] += 1;
                // the same fields as the simulated flat stage
                assert_eq!(stage.history.len(), stage.iterations + 1);
                assert_eq!(stage.history[0].iteration, 0);
                assert!(stage.history.last().unwrap().max_scaled_error <= 1.0);
                assert!(stage.simulations > stage.iterations);
                assert_eq!(stage.surrogate_simulations, 0);
                // independently: the controls driven by RK4 at 1 cm steps reach the goal within
                // the flat tolerances (0.1 mm, 0.001 rad, 0.001 rad/s)
                let end = reference
                    .simulate_terminal(&Plane::FLAT, &start, &stage.controls, None)
                    .unwrap();
                let e = TerminalError::between(&end, start.pose, &goal);
                assert!(
                    e.x.abs() <= 1e-4 && e.y.abs() <= 1e-4 && e.yaw.abs() <= 1e-3,
                    "({x}, {y}, {yaw_deg}°): {e:?}"
                );
                assert!(e.omega.abs() <= 1e-3);
                assert!((e.x - stage.error.x).abs() < 1e-8 && (e.y - stage.error.y).abs() < 1e-8);
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of 150 failed: {failures:#?}",
        failures.len()
    );
    assert!(max_iterations <= 8, "max iterations {max_iterations}");
    // the solutions need 1–3 panels of 16 nodes (counts of 1, 2, 3, ≥ 4 panels)
    assert_eq!(panels[3], 0, "panels {panels:?}");
    eprintln!(
        "grid solutions by panel count (1, 2, 3, >= 4): {panels:?}; max iterations {max_iterations}"
    );
}

#[test]
fn closed_form_and_simulated_flat_solves_agree_to_the_simulators_error() {
    // Both solve the same flat problem; the RK4 20 cm model's own error is ~1e-6 m here.
    let goal = Goal {
        x: 8.0,
        y: 3.0,
        yaw: 0.5,
        v: 1.0,
        omega: 0.0,
    };
    let mut closed = closed_form_generator();
    let mut simulated = closed_form_generator();
    simulated
        .set_options({
            let mut o = GeneratorOptions::fast_flat();
            o.flat.model = FlatModel::Simulated;
            o
        })
        .unwrap();
    let a = closed.solve_flat(&origin(1.0), &goal).unwrap();
    let b = simulated.solve_flat(&origin(1.0), &goal).unwrap();
    assert!(a.converged() && b.converged());
    // the analytic Jacobian costs no extra evaluations
    assert!(
        a.simulations < b.simulations,
        "{} vs {}",
        a.simulations,
        b.simulations
    );
    let t_a = a.controls.duration();
    let t_b = b.controls.duration();
    assert!((t_a - t_b).abs() < 1e-3 * t_a, "{t_a} vs {t_b}");
}

#[test]
fn other_constraint_sets_and_degrees_converge_on_the_closed_form_model() {
    let goal = Goal {
        x: 12.0,
        y: -4.0,
        yaw: -0.7,
        v: 1.0,
        omega: 0.05,
    };
    let cases = [
        // x, y, yaw only: 3 × 4, minimum-norm steps on the dense solver
        (
            Constraints {
                omega: false,
                ..Constraints::default()
            },
            3,
        ),
        // x, y, yaw, ω with a quintic ω: 4 × 6
        (Constraints::default(), 5),
        // a constrained speed is not a flat-stage residual (v_f is tied): 4 × 4
        (
            Constraints {
                v: true,
                ..Constraints::default()
            },
            3,
        ),
    ];
    for (constraints, degree) in cases {
        let mut generator = closed_form_generator();
        generator
            .set_options(GeneratorOptions {
                constraints,
                omega_degree: degree,
                ..GeneratorOptions::fast_flat()
            })
            .unwrap();
        let stage = generator.solve_flat(&origin(1.0), &goal).unwrap();
        assert!(
            stage.converged(),
            "{constraints:?} degree {degree}: {stage:?}"
        );
        assert_eq!(stage.controls.omega_degree(), degree);
        assert!(stage.error.x.abs() <= 1e-4 && stage.error.y.abs() <= 1e-4);
    }
}

#[test]
fn a_generate_on_the_closed_form_flat_model_seeds_the_3d_solve() {
    let goal = Goal {
        x: 4.0,
        y: 2.0,
        yaw: 0.6,
        v: 1.0,
        omega: 0.0,
    };
    let hill = Plane {
        height: 0.0,
        slope_x: 0.05,
        slope_y: 0.1,
    };
    let solution = closed_form_generator()
        .generate(&hill, &origin(1.0), &goal)
        .unwrap();
    assert!(solution.converged());
    assert!(solution.flat.converged());
    assert!(solution.flat_miss.is_some());
}

#[test]
fn invalid_quadratures_and_runaway_headings_are_typed_errors() {
    assert!(matches!(
        PlanarModel::new(Quadrature::Adaptive { tolerance_m: 0.0 }, 16),
        Err(PlanarError::InvalidQuadrature { .. })
    ));
    assert!(matches!(
        PlanarModel::new(Quadrature::Panels(0), 16),
        Err(PlanarError::InvalidQuadrature { .. })
    ));
    assert!(matches!(
        PlanarModel::new(Quadrature::default(), 0),
        Err(PlanarError::InvalidQuadrature { .. })
    ));
    // ω reaching 27 000 rad/s: ~10⁸ rad of heading in 30 s
    let wild = PolynomialControls::cubic_to_speed(1.0, 0.0, 1.0, [0.0, 0.0, 1.0], 30.0).unwrap();
    let err = PlanarModel::default().terminal(&wild).unwrap_err();
    assert!(
        matches!(err, PlanarError::TooManyPanels { panels: 256, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("FlatModel::Simulated"));
}
