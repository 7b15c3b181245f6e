//! Tangent (exact derivative) propagation against central differences of the same model.
//!
//! One scalar parameter p moves every input of a step sequence: the commands (v, ω), the step
//! length (dt scales by 1 + σ·p, as every step of the forward model scales with the duration)
//! and the attitude. The derivative of the final achieved velocity (and of the steering
//! angles) that `step_tangent` propagates must match (f(p + ε) − f(p − ε))/2ε.

use roughtraj_actuator::{
    Actuation, ActuationModel, Actuator, Attitude, BodyVelocity, Delay, Dynamics, FirstOrderLag,
    Hold, InputTangents, RateLimit, Saturation, Slip, SlipTable, Stage, WheelLayout,
};

const STEPS: usize = 40;

fn inputs(k: usize, p: f64) -> (f64, BodyVelocity, Attitude) {
    let t = k as f64 * 0.05;
    let dt = 0.05 * (1.0 + 0.3 * p);
    let cmd = BodyVelocity::new(
        0.6 + 0.4 * (1.3 * t).sin() + p * (0.2 + 0.1 * t),
        0.3 * (0.7 * t).cos() - 0.1 + p * (0.05 - 0.08 * t * t),
    );
    let att = Attitude::new(
        0.12 + 0.08 * (0.9 * t).sin() + 0.03 * p,
        -0.15 + 0.1 * (0.4 * t).cos() - 0.02 * p * t,
    );
    (dt, cmd, att)
}

fn derivative_inputs(k: usize, p: f64) -> (f64, BodyVelocity, Attitude) {
    let h = 1e-7;
    let (d1, c1, a1) = inputs(k, p + h);
    let (d0, c0, a0) = inputs(k, p - h);
    let s = 0.5 / h;
    (
        (d1 - d0) * s,
        BodyVelocity::new((c1.v - c0.v) * s, (c1.omega - c0.omega) * s),
        Attitude::new((a1.roll - a0.roll) * s, (a1.pitch - a0.pitch) * s),
    )
}

/// Runs the sequence at p; returns the final velocity and steering angles.
fn run<M: ActuationModel>(model: &M, p: f64) -> (BodyVelocity, Vec<f64>) {
    let mut m = model.clone();
    m.reset(BodyVelocity::new(0.5, 0.0)).unwrap();
    let mut u = BodyVelocity::default();
    for k in 0..STEPS {
        let (dt, cmd, att) = inputs(k, p);
        u = m.step(dt, cmd, att).unwrap();
    }
    let mut steering = vec![0.0; m.wheel_count()];
    m.steering_angles(&mut steering);
    (u, steering)
}

fn run_tangent<M: ActuationModel>(model: &M, p: f64) -> (BodyVelocity, BodyVelocity, Vec<f64>) {
    let mut m = model.clone();
    assert!(m.supports_tangents());
    m.reset_tangent(BodyVelocity::new(0.5, 0.0), 1).unwrap();
    let mut u = BodyVelocity::default();
    let mut u_dot = [BodyVelocity::default()];
    for k in 0..STEPS {
        let (dt, cmd, att) = inputs(k, p);
        let (dt_dot, cmd_dot, att_dot) = derivative_inputs(k, p);
        u = m
            .step_tangent(
                dt,
                cmd,
                att,
                InputTangents {
                    dt: &[dt_dot],
                    command: &[cmd_dot],
                    attitude: &[att_dot],
                },
                &mut u_dot,
            )
            .unwrap();
    }
    let mut steering = vec![0.0; m.wheel_count()];
    m.steering_tangents(0, &mut steering);
    (u, u_dot[0], steering)
}

fn check<M: ActuationModel>(name: &str, model: &M) {
    let p = 0.1;
    let (u, steering) = run(model, p);
    let (u_t, u_dot, steering_dot) = run_tangent(model, p);
    // The primal is bit for bit that of step().
    assert_eq!(u, u_t, "{name}: step_tangent changed the primal");
    let eps = 1e-6;
    let (up, sp) = run(model, p + eps);
    let (um, sm) = run(model, p - eps);
    let fd = BodyVelocity::new(
        (up.v - um.v) / (2.0 * eps),
        (up.omega - um.omega) / (2.0 * eps),
    );
    let scale = 1.0 + fd.v.abs().max(fd.omega.abs());
    let err = (u_dot.v - fd.v).abs().max((u_dot.omega - fd.omega).abs());
    assert!(
        err <= 1e-6 * scale,
        "{name}: tangent ({}, {}) vs central difference ({}, {}): {err:e}",
        u_dot.v,
        u_dot.omega,
        fd.v,
        fd.omega
    );
    for (i, (d, (a, b))) in steering_dot.iter().zip(sp.iter().zip(&sm)).enumerate() {
        let fd = (a - b) / (2.0 * eps);
        assert!(
            (d - fd).abs() <= 1e-6 * (1.0 + fd.abs()),
            "{name}: steering {i}: tangent {d} vs {fd}"
        );
    }
    assert_eq!(steering.len(), steering_dot.len());
}

fn model(drive: Dynamics, steer: Dynamics, slip: Slip) -> Actuation {
    Actuation::new(WheelLayout::rocky7(), drive, steer, slip)
}

fn lag(tau: f64, hold: Hold) -> Stage {
    Stage::Lag(FirstOrderLag::new(tau).unwrap().with_hold(hold))
}

#[test]
fn ideal_and_lags_propagate_exact_derivatives() {
    check(
        "ideal",
        &model(Dynamics::ideal(), Dynamics::ideal(), Slip::None),
    );
    for hold in [Hold::Zero, Hold::Linear, Hold::Quadratic, Hold::Cubic] {
        check(
            &format!("lags ({hold:?} hold)"),
            &model(
                Dynamics::new(vec![lag(0.1, hold)]),
                Dynamics::new(vec![lag(0.2, hold)]),
                Slip::None,
            ),
        );
    }
}

#[test]
fn delays_propagate_exact_derivatives_between_samples() {
    // A delay that is not a whole number of steps (interpolated between samples), before a lag.
    let delay = || Stage::Delay(Delay::new(0.13, 0.01).unwrap());
    for hold in [Hold::Linear, Hold::Cubic] {
        check(
            &format!("delay + lag ({hold:?} hold)"),
            &model(
                Dynamics::new(vec![delay(), lag(0.1, hold)]),
                Dynamics::new(vec![delay(), lag(0.2, hold)]),
                Slip::None,
            ),
        );
    }
}

#[test]
fn saturation_and_rate_limits_propagate_the_branch_they_take() {
    // Steering saturated part of the time (the one-sided derivative is 0 there), drives rate-
    // and acceleration-limited.
    check(
        "saturation + rate limit",
        &model(
            Dynamics::new(vec![
                Stage::RateLimit(RateLimit::new(0.8, 1.5).unwrap()),
                lag(0.1, Hold::Linear),
            ]),
            Dynamics::new(vec![
                Stage::Saturation(Saturation::symmetric(0.3).unwrap()),
                Stage::RateLimit(RateLimit::new(2.0, f64::INFINITY).unwrap()),
            ]),
            Slip::None,
        ),
    );
}

#[test]
fn slope_dependent_slip_propagates_through_the_attitude() {
    check(
        "slope slip",
        &model(
            Dynamics::new(vec![lag(0.1, Hold::Linear)]),
            Dynamics::ideal(),
            Slip::slope(6.0, 1.3, 0.02).unwrap(),
        ),
    );
    let table = SlipTable::new(vec![0.0, 0.1, 0.2, 0.4], vec![0.0, 0.05, 0.2, 0.5]).unwrap();
    check(
        "table slip",
        &model(Dynamics::ideal(), Dynamics::ideal(), Slip::Table(table)),
    );
}

#[test]
fn the_slope_angle_gradient_matches_central_differences() {
    for (roll, pitch) in [(0.1, 0.2), (-0.3, 0.05), (0.7, -0.6), (0.0, 0.4)] {
        let a = Attitude::new(roll, pitch);
        let (dr, dp) = a.slope_angle_gradient();
        let h = 1e-6;
        let fr = (Attitude::new(roll + h, pitch).slope_angle()
            - Attitude::new(roll - h, pitch).slope_angle())
            / (2.0 * h);
        let fp = (Attitude::new(roll, pitch + h).slope_angle()
            - Attitude::new(roll, pitch - h).slope_angle())
            / (2.0 * h);
        assert!(
            (dr - fr).abs() < 1e-8 && (dp - fp).abs() < 1e-8,
            "{roll} {pitch}"
        );
    }
}

#[test]
fn a_stage_alone_matches_central_differences_at_its_output() {
    // The stage-level contract, on the rate limiter whose branches are the most intricate.
    let mut stage = RateLimit::new(1.0, 4.0).unwrap();
    let run = |mut s: RateLimit, p: f64| {
        s.reset(0.0);
        let mut y = 0.0;
        for k in 0..30 {
            y = s
                .step(0.02 * (1.0 + p), (k as f64 * 0.3).sin() * (1.0 + p))
                .unwrap();
        }
        y
    };
    stage.reset(0.0);
    let mut state = [0.0; 2];
    let mut y_dot = [0.0];
    for k in 0..30 {
        let c = (k as f64 * 0.3).sin();
        stage
            .step_tangent(0.02, c, &[0.02], &[c], &mut state, &mut y_dot)
            .unwrap();
    }
    let fd = (run(stage, 1e-6) - run(stage, -1e-6)) / 2e-6;
    assert!((y_dot[0] - fd).abs() < 1e-6, "{} vs {fd}", y_dot[0]);
}

#[test]
fn polynomial_holds_propagate_exact_derivatives_through_uneven_steps() {
    // Step lengths that vary and scale unevenly with p, so the older commands' normalised
    // times move (the hold's node-motion terms), at h/τ from ~0.1 to ~5.
    let dt = |k: usize, p: f64| {
        let k = k as f64;
        0.03 * (1.0 + 0.5 * (1.7 * k).sin())
            * (1.0 + p * (0.3 + 0.2 * (0.9 * k).cos()))
            * if (k as usize) % 7 == 6 { 15.0 } else { 1.0 }
    };
    let command = |t: f64, p: f64| (2.0 * t).sin() * (1.0 + p) + p * t * t;
    for hold in [Hold::Zero, Hold::Linear, Hold::Quadratic, Hold::Cubic] {
        let lag = FirstOrderLag::new(0.1).unwrap().with_hold(hold);
        let run = |p: f64| {
            let mut s = lag;
            s.reset(0.2);
            let (mut t, mut y) = (0.0, 0.0);
            for k in 0..30 {
                let h = dt(k, p);
                t += h;
                y = s.step(h, command(t, p)).unwrap();
            }
            y
        };
        let mut s = lag;
        s.reset(0.2);
        let len = s.tangent_len().unwrap();
        let mut state = vec![0.0; len];
        let mut y_dot = [0.0];
        let (mut t, mut t_dot, mut y) = (0.0, 0.0, 0.0);
        let e = 1e-7;
        for k in 0..30 {
            let h = dt(k, 0.0);
            let h_dot = (dt(k, e) - dt(k, -e)) / (2.0 * e);
            t += h;
            t_dot += h_dot;
            // dc/dp = ∂c/∂p + ∂c/∂t·ṫ
            let c_dot = (command(t, e) - command(t, -e)) / (2.0 * e)
                + (command(t + e, 0.0) - command(t - e, 0.0)) / (2.0 * e) * t_dot;
            y = s
                .step_tangent(
                    h,
                    command(t, 0.0),
                    &[h_dot],
                    &[c_dot],
                    &mut state,
                    &mut y_dot,
                )
                .unwrap();
        }
        assert_eq!(y, run(0.0), "{hold:?}: step_tangent changed the primal");
        let fd = (run(1e-6) - run(-1e-6)) / 2e-6;
        assert!(
            (y_dot[0] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
            "{hold:?}: tangent {} vs central difference {fd}",
            y_dot[0]
        );
    }
}
