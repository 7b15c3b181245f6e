//! The lag's holds against closed forms: y' = (u − y)/τ with a polynomial input u has the exact
//! solution y(t) = y_p(t) + (y(t₀) − y_p(t₀))·e^(−(t − t₀)/τ), y_p = u − τu' + τ²u'' − τ³u'''
//! (for degree ≤ 3); with u = sin(ωt + φ), y_p = (sin(ωt + φ) − ωτ·cos(ωt + φ))/(1 + ω²τ²).

use proptest::prelude::*;
use roughtraj_actuator::{Actuator, FirstOrderLag, Hold};

const HOLDS: [Hold; 4] = [Hold::Zero, Hold::Linear, Hold::Quadratic, Hold::Cubic];

/// u(t) = Σ cₖ tᵏ (degree ≤ 3) and its particular solution y_p.
#[derive(Clone, Copy)]
struct Cubic([f64; 4]);

impl Cubic {
    fn u(&self, t: f64) -> f64 {
        let c = self.0;
        c[0] + t * (c[1] + t * (c[2] + t * c[3]))
    }
    fn particular(&self, t: f64, tau: f64) -> f64 {
        let c = self.0;
        let d1 = c[1] + t * (2.0 * c[2] + t * 3.0 * c[3]);
        let d2 = 2.0 * c[2] + 6.0 * c[3] * t;
        let d3 = 6.0 * c[3];
        self.u(t) - tau * d1 + tau * tau * d2 - tau * tau * tau * d3
    }
    /// The exact lag output at t₁ from y₀ at t₀.
    fn propagate(&self, tau: f64, y0: f64, t0: f64, t1: f64) -> f64 {
        self.particular(t1, tau) + (y0 - self.particular(t0, tau)) * (-(t1 - t0) / tau).exp()
    }
}

/// Uneven step lengths (× the nominal step), repeating.
const STEP_SCALES: [f64; 5] = [1.0, 0.7, 1.3, 1.0, 0.45];

/// The largest error of one step of `hold` from its own previous output, once its history
/// holds as many commands as its degree needs (after `hold.degree()` steps), relative to the
/// input's size.
fn worst_step_error(hold: Hold, input: Cubic, tau: f64, h_over_tau: f64, uneven: bool) -> f64 {
    let mut lag = FirstOrderLag::new(tau).unwrap().with_hold(hold);
    lag.reset(input.u(0.0));
    let (mut t, mut y) = (0.0, input.u(0.0));
    let mut worst: f64 = 0.0;
    for k in 0..40 {
        let scale = if uneven {
            STEP_SCALES[k % STEP_SCALES.len()]
        } else {
            1.0
        };
        let t1 = t + scale * h_over_tau * tau;
        let next = lag.step(t1 - t, input.u(t1)).unwrap();
        if k >= hold.degree() {
            let exact = input.propagate(tau, y, t, t1);
            let size = 1.0 + input.u(t1).abs() + input.u(t).abs();
            worst = worst.max((next - exact).abs() / size);
        }
        (t, y) = (t1, next);
    }
    worst
}

#[test]
fn each_hold_steps_exactly_for_polynomials_up_to_its_degree() {
    let inputs = [
        Cubic([0.4, 0.0, 0.0, 0.0]),
        Cubic([0.3, 0.7, 0.0, 0.0]),
        Cubic([0.3, 0.7, -0.4, 0.0]),
        Cubic([0.3, 0.7, -0.4, 0.2]),
    ];
    let tau = 0.2;
    for hold in HOLDS {
        for (degree, input) in inputs.iter().enumerate() {
            for h_over_tau in [0.1, 0.3, 1.0, 3.0, 10.0] {
                for uneven in [false, true] {
                    let e = worst_step_error(hold, *input, tau, h_over_tau, uneven);
                    if degree <= hold.degree() {
                        assert!(
                            e < 1e-13,
                            "{hold:?}, degree {degree}, h/τ {h_over_tau}, uneven {uneven}: {e:e}"
                        );
                    } else if degree == hold.degree() + 1 {
                        // The next degree is not exact: the check can fail.
                        assert!(
                            e > 1e-9,
                            "{hold:?}, degree {degree}, h/τ {h_over_tau}: {e:e}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn every_hold_follows_a_ramp_from_steady_state_exactly() {
    // Right after a reset only the reset value is known: the first steps interpolate through
    // fewer commands, which a ramp from the reset value still satisfies exactly.
    let (tau, r) = (0.15, 0.7);
    for hold in [Hold::Linear, Hold::Quadratic, Hold::Cubic] {
        for dt in [tau / 10.0, tau, 10.0 * tau] {
            let mut lag = FirstOrderLag::new(tau).unwrap().with_hold(hold);
            lag.reset(0.0);
            for k in 1..=100 {
                let t = f64::from(k) * dt;
                let y = lag.step(dt, r * t).unwrap();
                let exact = r * (t + tau * (-t / tau).exp_m1());
                assert!(
                    (y - exact).abs() < 1e-12 * (1.0 + exact.abs()),
                    "{hold:?}, dt {dt}, t {t}: {y} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn from_a_steady_state_each_hold_is_exact_once_it_has_its_full_history() {
    // The reset state is steady at u(0); the step that first has degree + 1 commands restarts
    // from the reset over all of them, so from there on the output is the closed form
    // y(t) = y_p(t) + (u(0) − y_p(0))·e^(−t/τ), whatever the start-up steps returned.
    let tau = 0.2;
    let inputs = [
        (Hold::Quadratic, Cubic([0.3, 0.7, -0.4, 0.0])),
        (Hold::Cubic, Cubic([0.3, 0.7, -0.4, 0.2])),
    ];
    for (hold, input) in inputs {
        for h_over_tau in [0.1, 0.3, 1.0, 3.0, 10.0] {
            for uneven in [false, true] {
                let mut lag = FirstOrderLag::new(tau).unwrap().with_hold(hold);
                lag.reset(input.u(0.0));
                let mut t = 0.0;
                for k in 0..40 {
                    let scale = if uneven {
                        STEP_SCALES[k % STEP_SCALES.len()]
                    } else {
                        1.0
                    };
                    t += scale * h_over_tau * tau;
                    let y = lag.step(scale * h_over_tau * tau, input.u(t)).unwrap();
                    let exact = input.propagate(tau, input.u(0.0), 0.0, t);
                    let e = (y - exact).abs() / (1.0 + input.u(t).abs());
                    if k + 1 >= hold.degree() {
                        assert!(
                            e < 1e-13,
                            "{hold:?}, h/τ {h_over_tau}, uneven {uneven}, step {k}: {e:e}"
                        );
                    } else if h_over_tau <= 1.0 {
                        // The start-up steps before it are not exact (the check can fail).
                        assert!(e > 1e-9, "{hold:?}, h/τ {h_over_tau}, step {k}: {e:e}");
                    }
                }
            }
        }
    }
}

/// Error at t = 2 s of a lag in steady state at u(0), driven by u = sin(3t + 0.5).
fn sine_error(hold: Hold, dt: f64) -> f64 {
    let (tau, w, phase) = (0.1, 3.0, 0.5);
    let u = |t: f64| (w * t + phase).sin();
    let particular = |t: f64| {
        ((w * t + phase).sin() - w * tau * (w * t + phase).cos()) / (1.0 + w * w * tau * tau)
    };
    let mut lag = FirstOrderLag::new(tau).unwrap().with_hold(hold);
    lag.reset(u(0.0));
    let n = (2.0 / dt).round() as u32;
    let mut y = 0.0;
    for k in 1..=n {
        y = lag.step(dt, u(f64::from(k) * dt)).unwrap();
    }
    let t = f64::from(n) * dt;
    let exact = particular(t) + (u(0.0) - particular(0.0)) * (-t / tau).exp();
    (y - exact).abs()
}

#[test]
fn a_hold_of_degree_d_converges_at_order_d_plus_one_on_a_sine() {
    for hold in HOLDS {
        let order = hold.degree() as f64 + 1.0;
        for dt in [0.01, 0.005] {
            let (e1, e2) = (sine_error(hold, dt), sine_error(hold, dt / 2.0));
            let observed = (e1 / e2).log2();
            // (The cubic's ratio still carries an h⁵ term at h = τ/10: 4.2 here, → 4.)
            assert!(
                observed > order - 0.15 && observed < order + 0.3,
                "{hold:?} at dt {dt}: errors {e1:e}, {e2:e}, order {observed}"
            );
        }
    }
}

proptest! {
    #[test]
    fn every_hold_keeps_a_steady_state_and_stays_bounded(
        tau in 0.01..2.0f64, dt in 1e-4..5.0f64, y0 in -5.0..5.0f64,
        commands in proptest::collection::vec(-5.0..5.0f64, 1..30),
    ) {
        for hold in HOLDS {
            // A constant command keeps the output exactly at it.
            let mut lag = FirstOrderLag::new(tau).unwrap().with_hold(hold);
            lag.reset(y0);
            for _ in 0..5 {
                prop_assert_eq!(lag.step(dt, y0).unwrap(), y0);
            }
            // Any bounded command sequence gives a bounded output (the homogeneous part is
            // exact; a cubic through commands within ±5 stays within a few times that).
            lag.reset(y0);
            for &u in &commands {
                let y = lag.step(dt, u).unwrap();
                prop_assert!(y.is_finite() && y.abs() < 100.0, "{:?}: {}", hold, y);
            }
        }
    }
}

#[test]
fn discretisation_orders_follow_the_hold_and_the_slowest_stage() {
    use roughtraj_actuator::{Actuation, ActuationModel, Chain, Delay, Rocky7Actuation};
    // The hold's degree + 1: the order the sine test above measures.
    for (hold, order) in HOLDS.into_iter().zip([1, 2, 3, 4]) {
        let lag = FirstOrderLag::new(0.1).unwrap().with_hold(hold);
        assert_eq!(lag.discretisation_order(), Some(order), "{hold:?}");
    }
    // A delay interpolates its samples linearly: a cubic lag behind it is second order.
    let delayed = Chain::new(
        Delay::new(0.05, 1e-3).unwrap(),
        FirstOrderLag::new(0.1).unwrap().with_hold(Hold::Cubic),
    );
    assert_eq!(delayed.discretisation_order(), Some(2));
    // Rocky 7: the default cubic-hold lags, the linear hold, ideal actuators.
    let default = Actuation::rocky7(&Rocky7Actuation::default()).unwrap();
    assert_eq!(default.discretisation_order(), Some(4));
    let linear = Actuation::rocky7(&Rocky7Actuation {
        lag_hold: Hold::Linear,
        ..Rocky7Actuation::default()
    })
    .unwrap();
    assert_eq!(linear.discretisation_order(), Some(2));
    assert_eq!(Actuation::rocky7_ideal().discretisation_order(), None);
}
