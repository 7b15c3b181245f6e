//! Actuator models: lag, delay, limits, saturation, composition, bad input.

use proptest::prelude::*;
use roughtraj_actuator::{
    Actuator, ActuatorError, Chain, Delay, Dynamics, FirstOrderLag, Hold, Ideal, RateLimit,
    Saturation, Stage,
};

fn run<A: Actuator>(a: &mut A, dt: f64, inputs: &[f64]) -> Vec<f64> {
    inputs.iter().map(|&u| a.step(dt, u).unwrap()).collect()
}

#[test]
fn lag_step_response_matches_exponential() {
    let tau = 0.2;
    // dt much smaller than τ, comparable, and much larger.
    for &dt in &[tau / 500.0, tau / 3.0, 7.0 * tau] {
        let mut lag = FirstOrderLag::new(tau).unwrap();
        lag.reset(0.0);
        let mut worst: f64 = 0.0;
        for k in 1..=2000 {
            let y = lag.step(dt, 1.0).unwrap();
            let t = f64::from(k) * dt;
            let exact = -(-t / tau).exp_m1(); // 1 − e^(−t/τ)
            worst = worst.max((y - exact).abs());
        }
        assert!(worst < 1e-14, "dt = {dt}: worst error {worst:e}");
    }
}

#[test]
fn lag_from_a_moving_state_decays_toward_the_new_command() {
    let (tau, dt, y0, u) = (0.1, 0.003, 0.8, -0.4);
    let mut lag = FirstOrderLag::new(tau).unwrap();
    lag.reset(y0);
    for k in 1..=300 {
        let y = lag.step(dt, u).unwrap();
        let t = f64::from(k) * dt;
        assert!((y - (u + (y0 - u) * (-t / tau).exp())).abs() < 1e-14);
    }
}

proptest! {
    #[test]
    fn lag_two_half_steps_equal_one_full_step(tau in 0.01..2.0f64, dt in 1e-4..5.0f64,
                                              y0 in -5.0..5.0f64, u in -5.0..5.0f64) {
        // The exact discretisation has the semigroup property (constant input).
        let mut a = FirstOrderLag::new(tau).unwrap();
        let mut b = a;
        a.reset(y0);
        b.reset(y0);
        let one = a.step(dt, u).unwrap();
        b.step(dt / 2.0, u).unwrap();
        let two = b.step(dt / 2.0, u).unwrap();
        prop_assert!((one - two).abs() < 1e-14 * (1.0 + y0.abs() + u.abs()));
        // And it never overshoots, however large dt is.
        prop_assert!((one - u).abs() <= (y0 - u).abs());
    }
}

#[test]
fn delay_by_whole_steps_is_an_exact_shift() {
    let dt = 0.01;
    let inputs: Vec<f64> = (0..50)
        .map(|k| (f64::from(k) * 0.37).sin() + 0.1 * f64::from(k))
        .collect();
    for m in 0..5_u32 {
        let mut d = Delay::new(f64::from(m) * dt, dt).unwrap();
        d.reset(-2.0);
        let out = run(&mut d, dt, &inputs);
        for (k, &y) in out.iter().enumerate() {
            let expected = if k >= m as usize {
                inputs[k - m as usize]
            } else {
                -2.0
            };
            assert_eq!(y.to_bits(), expected.to_bits(), "m = {m}, k = {k}");
        }
    }
}

#[test]
fn fractional_delay_interpolates_between_neighbouring_samples() {
    let dt = 0.02;
    let inputs: Vec<f64> = (0..40).map(|k| f64::from(k * k % 7) - 3.0).collect();
    for &(steps, frac) in &[(2_usize, 0.5), (0, 0.25), (3, 0.8)] {
        let mut d = Delay::new((steps as f64 + frac) * dt, dt).unwrap();
        d.reset(0.0);
        let out = run(&mut d, dt, &inputs);
        let at = |j: isize| if j >= 0 { inputs[j as usize] } else { 0.0 };
        for (k, &y) in out.iter().enumerate() {
            let j = k as isize - steps as isize;
            let expected = (1.0 - frac) * at(j) + frac * at(j - 1);
            assert!((y - expected).abs() < 1e-12, "k = {k}: {y} vs {expected}");
        }
    }
}

#[test]
fn delay_with_varying_steps_shifts_a_ramp_exactly() {
    // Linear interpolation reproduces a linear signal, so u(t) = t comes out as t − d.
    let delay = 0.05;
    let mut d = Delay::new(delay, 0.004).unwrap();
    d.reset(0.0);
    let mut t = 0.0;
    for k in 0..200 {
        let dt = [0.004, 0.011, 0.0065, 0.02][k % 4];
        t += dt;
        let y = d.step(dt, t).unwrap();
        if t >= delay + 0.02 {
            assert!((y - (t - delay)).abs() < 1e-12, "t = {t}: {y}");
        }
    }
}

#[test]
fn delay_shifts_a_ramp_exactly_across_long_runs_of_equal_steps() {
    // Runs long enough to fill the buffer with one step length (the steady state), switching
    // between lengths that read whole steps back, interpolate, or reach past the oldest retained
    // sample (7.5 ms and 50/7 ms with a buffer sized for 10 ms steps).
    for delay in [0.05, 0.043] {
        let mut d = Delay::new(delay, 0.01).unwrap();
        d.reset(0.0);
        let mut t = 0.0;
        for dt in [0.01, 0.0075, 0.01, 0.05 / 7.0, 0.03, 0.01, 0.0075] {
            for k in 0..40 {
                t += dt;
                let y = d.step(dt, t).unwrap();
                if k >= 10 {
                    assert!(
                        (y - (t - delay)).abs() < 1e-12,
                        "delay {delay}, dt {dt}, t = {t}: {y}"
                    );
                }
            }
        }
    }
}

#[test]
fn delay_shorter_steps_than_sized_for_exhaust_the_history() {
    let mut d = Delay::new(0.1, 0.01).unwrap();
    d.reset(0.0);
    let result: Result<Vec<f64>, _> = (0..100).map(|_| d.step(0.001, 1.0)).collect();
    assert!(matches!(
        result,
        Err(ActuatorError::DelayHistoryExhausted { .. })
    ));
}

#[test]
fn zero_delay_and_ideal_are_the_identity() {
    let mut d = Delay::new(0.0, 0.01).unwrap();
    let mut i = Ideal::new();
    assert!(d.is_identity() && i.is_identity());
    for k in 0..10 {
        let u = f64::from(k).sqrt();
        assert_eq!(d.step(0.01, u).unwrap(), u);
        assert_eq!(i.step(0.01, u).unwrap(), u);
    }
}

#[test]
fn rate_limit_ramps_at_the_limit_and_lands_on_the_command() {
    let mut r = RateLimit::new(2.0, f64::INFINITY).unwrap();
    r.reset(0.0);
    let out = run(&mut r, 0.01, &[1.0; 60]);
    for (k, y) in out.iter().enumerate().take(49) {
        assert!((y - 0.02 * (k as f64 + 1.0)).abs() < 1e-12);
    }
    assert_eq!(out[59], 1.0);
}

#[test]
fn acceleration_limit_bounds_rate_changes_and_settles_without_overshoot() {
    let (max_rate, max_accel, dt) = (1.5, 4.0, 0.01);
    let mut r = RateLimit::new(max_rate, max_accel).unwrap();
    r.reset(0.0);
    let mut prev_y = 0.0;
    let mut prev_rate = 0.0;
    for _ in 0..400 {
        let y = r.step(dt, 2.0).unwrap();
        let rate = (y - prev_y) / dt;
        assert!(rate <= max_rate + 1e-9);
        assert!(
            (rate - prev_rate).abs() <= max_accel * dt + 1e-9,
            "rate jump {rate} {prev_rate}"
        );
        assert!(y <= 2.0 + 1e-12, "overshoot {y}");
        prev_y = y;
        prev_rate = rate;
    }
    assert!((prev_y - 2.0).abs() < 1e-9, "settled at {prev_y}");
}

#[test]
fn saturation_clamps_commands_and_reset() {
    let limit = std::f64::consts::FRAC_PI_3;
    let mut s = Saturation::symmetric(limit).unwrap();
    s.reset(2.0);
    assert_eq!(s.output(), limit);
    assert_eq!(s.step(0.01, -1.5).unwrap(), -limit);
    assert_eq!(s.step(0.01, 0.3).unwrap(), 0.3);
    assert!(!s.is_identity());
}

#[test]
fn delay_then_lag_is_the_lag_of_the_delayed_command() {
    let (dt, tau, delay) = (0.01, 0.05, 0.03);
    let mut chain = Chain::new(
        Delay::new(delay, dt).unwrap(),
        FirstOrderLag::new(tau).unwrap(),
    );
    let mut pipeline = Dynamics::new(vec![
        Stage::Delay(Delay::new(delay, dt).unwrap()),
        Stage::Lag(FirstOrderLag::new(tau).unwrap()),
    ]);
    chain.reset(0.0);
    pipeline.reset(0.0);
    // Closed form for a unit step: zero until the delay, then 1 − e^(−(t − d)/τ) at the samples.
    for k in 1..=100 {
        let y = chain.step(dt, 1.0).unwrap();
        assert_eq!(pipeline.step(dt, 1.0).unwrap(), y);
        let t = f64::from(k) * dt;
        let expected = if t < delay + dt / 2.0 {
            0.0
        } else {
            -(-(t - delay) / tau).exp_m1()
        };
        assert!((y - expected).abs() < 1e-13, "t = {t}: {y} vs {expected}");
    }
}

#[test]
fn pipeline_reset_puts_every_stage_in_steady_state() {
    let mut p = Dynamics::new(vec![
        Stage::Delay(Delay::new(0.05, 0.01).unwrap()),
        Stage::Saturation(Saturation::symmetric(1.0).unwrap()),
        Stage::Lag(FirstOrderLag::new(0.2).unwrap()),
    ]);
    p.reset(0.7);
    for _ in 0..20 {
        assert_eq!(p.step(0.01, 0.7).unwrap(), 0.7);
    }
    assert!(Dynamics::ideal().is_identity() && !p.is_identity());
}

#[test]
fn bad_parameters_and_inputs_are_typed_errors() {
    for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            FirstOrderLag::new(tau),
            Err(ActuatorError::InvalidTimeConstant { .. })
        ));
    }
    for d in [-0.1, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Delay::new(d, 0.01),
            Err(ActuatorError::InvalidDelay { .. })
        ));
    }
    assert!(matches!(
        Delay::new(0.1, 0.0),
        Err(ActuatorError::InvalidMinTimeStep { .. })
    ));
    assert!(matches!(
        RateLimit::new(0.0, 1.0),
        Err(ActuatorError::InvalidLimit { .. })
    ));
    assert!(matches!(
        RateLimit::new(1.0, f64::NAN),
        Err(ActuatorError::InvalidLimit { .. })
    ));
    assert!(matches!(
        Saturation::new(1.0, -1.0),
        Err(ActuatorError::InvalidSaturation { .. })
    ));

    let mut lag = FirstOrderLag::new(0.1).unwrap();
    for dt in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            lag.step(dt, 1.0),
            Err(ActuatorError::InvalidTimeStep { .. })
        ));
    }
    assert!(matches!(
        lag.step(0.01, f64::NAN),
        Err(ActuatorError::NonFiniteCommand { .. })
    ));
    let mut ideal = Dynamics::ideal();
    assert!(matches!(
        ideal.step(0.0, 1.0),
        Err(ActuatorError::InvalidTimeStep { .. })
    ));
    // Messages say how to fix the cause.
    let msg = FirstOrderLag::new(-1.0).unwrap_err().to_string();
    assert!(msg.contains("> 0"), "{msg}");
}
proptest! {
    #[test]
    fn rate_limits_hold_for_any_command_sequence(
        commands in proptest::collection::vec(-3.0..3.0f64, 1..80), dt in 0.001..0.1f64,
    ) {
        let (max_rate, max_accel) = (2.0, 5.0);
        let mut r = RateLimit::new(max_rate, max_accel).unwrap();
        r.reset(0.0);
        let (mut prev_y, mut prev_rate) = (0.0, 0.0);
        for &u in &commands {
            let y = r.step(dt, u).unwrap();
            let rate = (y - prev_y) / dt;
            prop_assert!(rate.abs() <= max_rate * (1.0 + 1e-9));
            prop_assert!((rate - prev_rate).abs() <= max_accel * dt * (1.0 + 1e-6) + 1e-9);
            prev_y = y;
            prev_rate = rate;
        }
    }
}

#[test]
fn linear_hold_lag_follows_a_ramp_exactly() {
    // u(t) = r·t from rest: y(t) = r·(t − τ(1 − e^(−t/τ))), for any step size.
    let (tau, r) = (0.15, 0.7);
    for &dt in &[tau / 400.0, tau / 2.0, 3.0 * tau] {
        let mut lag = FirstOrderLag::new(tau).unwrap().with_hold(Hold::Linear);
        lag.reset(0.0);
        for k in 1..=200 {
            let t = f64::from(k) * dt;
            let y = lag.step(dt, r * t).unwrap();
            let exact = r * (t + tau * (-t / tau).exp_m1());
            assert!(
                (y - exact).abs() < 1e-12 * (1.0 + exact.abs()),
                "dt {dt}, t {t}: {y} vs {exact}"
            );
        }
    }
}

/// Error at t = 2 s of a lag driven by u = sin(3t), against the exact solution.
fn sine_error(hold: Hold, dt: f64) -> f64 {
    let (tau, w) = (0.1, 3.0);
    let mut lag = FirstOrderLag::new(tau).unwrap().with_hold(hold);
    lag.reset(0.0);
    let n = (2.0 / dt).round() as u32;
    let mut y = 0.0;
    for k in 1..=n {
        y = lag.step(dt, (w * f64::from(k) * dt).sin()).unwrap();
    }
    // y' = (sin wt − y)/τ, y(0) = 0: y = (sin wt − wτ cos wt + wτ e^(−t/τ)) / (1 + w²τ²).
    let t = f64::from(n) * dt;
    let wt = w * tau;
    let exact = ((w * t).sin() - wt * (w * t).cos() + wt * (-t / tau).exp()) / (1.0 + wt * wt);
    (y - exact).abs()
}

#[test]
fn zero_hold_is_first_order_and_linear_hold_second_order_for_smooth_commands() {
    for (hold, order) in [(Hold::Zero, 1.0), (Hold::Linear, 2.0)] {
        let (e1, e2) = (sine_error(hold, 0.02), sine_error(hold, 0.01));
        let observed = (e1 / e2).log2();
        assert!(
            (observed - order).abs() < 0.15,
            "{hold:?}: errors {e1:e}, {e2:e}, order {observed}"
        );
    }
}
