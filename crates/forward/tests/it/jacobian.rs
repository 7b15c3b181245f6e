//! Exact derivatives (tangent propagation) of the terminal state against central differences
//! of the full model with the same step count, on the §6.1 crater and on rough terrain, with
//! every actuator variant, for Euler and the default RK4; and a step study showing the
//! central differences' error curve meeting the tangent.

use roughtraj_actuator::{Actuation, BodyVelocity, Rocky7Actuation, SlipSpec};
use roughtraj_forward::{
    Controls, Integrator, PolynomialControls, SimOptions, Simulator, StartState, TerminalJacobian,
};
use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};
use roughtraj_terrain::{Crater, Sum, Terrain, Wave};

fn sim(actuation: Actuation, integrator: Integrator) -> Simulator<RockerBogie, Actuation> {
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let options = SimOptions {
        integrator,
        ..SimOptions::default()
    };
    Simulator::new(settler, actuation, options).unwrap()
}

fn crater() -> Crater {
    Crater::new(1.0, 0.5, 4.5, 1.5, 0.4, 1.0).unwrap()
}

/// Three product waves A·sin(kx·x + φx)·sin(ky·y + φy) of 2–10 cm over 1.5–4 m.
fn rough() -> Sum<Wave> {
    let waves = [
        (0.10, 1.7, 0.9, 0.3, 1.2),
        (0.05, 2.9, 2.1, 1.1, -0.4),
        (0.02, 4.3, 3.7, -0.6, 0.8),
    ];
    Sum::new(
        waves
            .iter()
            .map(|&(a, kx, ky, px, py)| Wave::new(a, kx, ky, px, py).unwrap())
            .collect(),
    )
}

fn start() -> StartState {
    StartState::new(PlanarPose::default(), BodyVelocity::new(1.0, 0.0))
}

/// A plan near the §6.1 crater solution: ω cubic, v linear, 7 s.
fn controls() -> PolynomialControls {
    PolynomialControls::cubic_linear(1.0, 0.0, [0.45, -0.16, 0.013, 0.01], 7.0).unwrap()
}

fn components(s: &roughtraj_forward::VehicleState) -> [f64; 5] {
    [s.x, s.y, s.yaw_unwrapped, s.v, s.omega]
}

fn tangent_components(j: &TerminalJacobian, p: usize) -> [f64; 5] {
    [j.x[p], j.y[p], j.yaw[p], j.v[p], j.omega[p]]
}

/// Central difference of the terminal state along parameter `p` with step `h`, step count
/// `steps` held.
fn central<T: Terrain>(
    s: &mut Simulator<RockerBogie, Actuation>,
    terrain: &T,
    controls: &PolynomialControls,
    p: usize,
    h: f64,
    steps: usize,
) -> [f64; 5] {
    let mut plus = *controls;
    let mut minus = *controls;
    let mut params = controls.params().to_vec();
    params[p] += h;
    plus.set_params(&params).unwrap();
    params[p] -= 2.0 * h;
    minus.set_params(&params).unwrap();
    let a = components(
        &s.simulate_terminal(terrain, &start(), &plus, Some(steps))
            .unwrap(),
    );
    let b = components(
        &s.simulate_terminal(terrain, &start(), &minus, Some(steps))
            .unwrap(),
    );
    let mut out = [0.0; 5];
    for i in 0..5 {
        out[i] = (a[i] - b[i]) / (2.0 * h);
    }
    out
}

/// Steps per parameter: the coefficients' effects over 7 s differ by orders of magnitude, so
/// each step is scaled to move the end point by ~0.1 mm (on the rough terrain a 1 mm step
/// still leaves a truncation error of 5e-5 of the derivative: the step study below).
fn step_for(p: usize) -> f64 {
    [2e-5, 4e-6, 6e-7, 1e-5, 1e-5][p]
}

fn check<T: Terrain>(
    name: &str,
    terrain: &T,
    actuation: Actuation,
    integrator: Integrator,
    tol: f64,
) {
    let mut s = sim(actuation, integrator);
    let c = controls();
    let steps = s.step_count(terrain, &c).unwrap();
    let plain = s
        .simulate_terminal(terrain, &start(), &c, Some(steps))
        .unwrap();
    let jac = s
        .simulate_terminal_jacobian(terrain, &start(), &c, Some(steps))
        .unwrap();
    assert_eq!(
        jac.state, plain,
        "{name}: the tangent simulation changed the primal"
    );
    assert_eq!(jac.params, 5);
    for p in 0..5 {
        let fd = central(&mut s, terrain, &c, p, step_for(p), steps);
        let exact = tangent_components(&jac, p);
        let scale = fd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for i in 0..5 {
            let err = (exact[i] - fd[i]).abs();
            assert!(
                err <= tol * scale,
                "{name}: ∂{}/∂{}: exact {:e}, central difference {:e}, error {:.2e} of {:.2e}",
                ["x", "y", "yaw", "v", "omega"][i],
                c.param_name(p),
                exact[i],
                fd[i],
                err / scale,
                tol
            );
        }
    }
}

fn variants() -> Vec<(&'static str, Actuation)> {
    let lag = Rocky7Actuation::default();
    let slip = Rocky7Actuation {
        drive_tau_s: 0.0,
        steer_tau_s: 0.0,
        slip: SlipSpec::Slope {
            k: 8.0,
            n: 1.5,
            c: 0.02,
        },
        ..Rocky7Actuation::default()
    };
    let everything = Rocky7Actuation {
        delay_s: 0.07,
        slip: SlipSpec::Slope {
            k: 8.0,
            n: 1.5,
            c: 0.02,
        },
        ..Rocky7Actuation::default()
    };
    let linear_lag = Rocky7Actuation {
        lag_hold: roughtraj_actuator::Hold::Linear,
        ..Rocky7Actuation::default()
    };
    vec![
        ("ideal", Actuation::rocky7_ideal()),
        ("lag (cubic hold)", Actuation::rocky7(&lag).unwrap()),
        ("lag (linear hold)", Actuation::rocky7(&linear_lag).unwrap()),
        ("slip", Actuation::rocky7(&slip).unwrap()),
        (
            "lag + delay + slip",
            Actuation::rocky7(&everything).unwrap(),
        ),
    ]
}

#[test]
fn exact_derivatives_match_central_differences_on_the_crater() {
    for (name, actuation) in variants() {
        check(
            &format!("crater, RK4, {name}"),
            &crater(),
            actuation,
            Integrator::Rk4,
            1e-5,
        );
    }
}

#[test]
fn exact_derivatives_match_central_differences_on_rough_terrain_and_for_euler() {
    for (name, actuation) in variants() {
        check(
            &format!("rough, RK4, {name}"),
            &rough(),
            actuation.clone(),
            Integrator::Rk4,
            1e-5,
        );
        check(
            &format!("rough, Euler, {name}"),
            &rough(),
            actuation.clone(),
            Integrator::Euler,
            1e-5,
        );
        check(
            &format!("rough, midpoint, {name}"),
            &rough(),
            actuation,
            Integrator::Midpoint,
            1e-5,
        );
    }
}

/// The step study: the central differences' error against the tangent falls as h² (truncation)
/// until rounding (~ε/h) takes over; at its best it is far below the tolerance of the check
/// above, so the agreement is not an accident of one step size.
#[test]
fn the_central_difference_error_curve_meets_the_tangent() {
    let terrain = crater();
    let mut s = sim(
        Actuation::rocky7(&Rocky7Actuation::default()).unwrap(),
        Integrator::Rk4,
    );
    let c = controls();
    let steps = s.step_count(&terrain, &c).unwrap();
    let jac = s
        .simulate_terminal_jacobian(&terrain, &start(), &c, Some(steps))
        .unwrap();
    let p = 0; // ∂/∂a
    let exact = tangent_components(&jac, p);
    let mut errors = Vec::new();
    for e in 0..6 {
        let h = step_for(p) * 10f64.powi(3 - e);
        let fd = central(&mut s, &terrain, &c, p, h, steps);
        let err = (0..2).map(|i| (fd[i] - exact[i]).abs()).fold(0.0, f64::max)
            / exact[0].abs().max(exact[1].abs());
        errors.push((h, err));
    }
    // Truncation regime: ten times smaller steps, ~100 times smaller error.
    let (h0, e0) = errors[0];
    let (h1, e1) = errors[1];
    assert!(e1 < e0 / 30.0, "no h² fall-off: {errors:?} (h {h0} → {h1})");
    let best = errors.iter().map(|e| e.1).fold(f64::INFINITY, f64::min);
    assert!(best < 1e-7, "the curve never meets the tangent: {errors:?}");
}

#[test]
fn the_jacobian_simulation_hands_out_the_same_samples() {
    let terrain = crater();
    for integrator in [Integrator::Euler, Integrator::Midpoint, Integrator::Rk4] {
        let mut s = sim(
            Actuation::rocky7(&Rocky7Actuation::default()).unwrap(),
            integrator,
        );
        let c = controls();
        let plain = s.simulate_trajectory(&terrain, &start(), &c, None).unwrap();
        let mut samples = Vec::new();
        s.simulate_with_jacobian(&terrain, &start(), &c, None, &mut |v| samples.push(*v))
            .unwrap();
        assert_eq!(plain.samples, samples, "{integrator:?}");
    }
}

/// Forward differences along parameter `p` of a replay of the recorded simulation: frozen
/// (attitudes held) or linearised (attitudes corrected for the displaced path).
fn replay_difference(
    s: &mut Simulator<RockerBogie, Actuation>,
    controls: &PolynomialControls,
    p: usize,
    steps: usize,
    recorded: &roughtraj_forward::Trajectory,
    linear: bool,
) -> [f64; 5] {
    let points: Vec<roughtraj_forward::ReplayPoint> = recorded
        .samples
        .iter()
        .map(roughtraj_forward::ReplayPoint::of)
        .collect();
    let frozen: Vec<roughtraj_actuator::Attitude> = points.iter().map(|q| q.attitude).collect();
    let mut run = |c: &PolynomialControls| {
        components(&if linear {
            s.simulate_terminal_replaying_linear(&start(), c, Some(steps), &points)
                .unwrap()
        } else {
            s.simulate_terminal_replaying(&start(), c, Some(steps), &frozen)
                .unwrap()
        })
    };
    let h = step_for(p);
    let mut plus = *controls;
    let mut params = controls.params().to_vec();
    params[p] += h;
    plus.set_params(&params).unwrap();
    let (a, b) = (run(&plus), run(controls));
    let mut out = [0.0; 5];
    for i in 0..5 {
        out[i] = (a[i] - b[i]) / h;
    }
    out
}

#[test]
fn the_linearised_replay_differentiates_like_the_full_model() {
    // The inverse solver's surrogate Jacobian: differences of a replay of the last full
    // simulation. Holding the recorded attitudes (frozen) leaves out how the attitude follows
    // the displaced path; correcting them to first order with the settles' attitude rates
    // puts that term back, so the differences approach the exact (tangent) Jacobian.
    for (name, terrain) in [("crater", &crater() as &dyn Terrain), ("rough", &rough())] {
        let mut s = sim(Actuation::rocky7_ideal(), Integrator::Rk4);
        let c = controls();
        let steps = s.step_count(terrain, &c).unwrap();
        let recorded = s
            .simulate_trajectory(terrain, &start(), &c, Some(steps))
            .unwrap();
        assert!(
            recorded.samples.iter().skip(1).all(|q| q
                .configuration
                .as_ref()
                .is_some_and(|k| k.attitude_rates().is_some())),
            "{name}: every settled sample keeps its attitude rates"
        );
        let exact = s
            .simulate_terminal_jacobian(terrain, &start(), &c, Some(steps))
            .unwrap();
        let (mut worst_linear, mut worst_frozen) = (0.0_f64, 0.0_f64);
        for p in 0..5 {
            let e = tangent_components(&exact, p);
            let scale = e.iter().take(3).fold(0.0_f64, |m, v| m.max(v.abs()));
            let linear = replay_difference(&mut s, &c, p, steps, &recorded, true);
            let frozen = replay_difference(&mut s, &c, p, steps, &recorded, false);
            for i in 0..3 {
                worst_linear = worst_linear.max((linear[i] - e[i]).abs() / scale);
                worst_frozen = worst_frozen.max((frozen[i] - e[i]).abs() / scale);
            }
        }
        eprintln!(
            "{name}: surrogate Jacobian error, linearised {worst_linear:.2e}, frozen {worst_frozen:.2e}"
        );
        assert!(
            worst_linear < 0.1 * worst_frozen,
            "{name}: {worst_linear:e} vs {worst_frozen:e}"
        );
        assert!(worst_linear < 2e-3, "{name}: {worst_linear:e}");
    }
}
