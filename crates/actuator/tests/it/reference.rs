//! The optimised `Actuation::step` against a straightforward reference evaluation of the model:
//! libm atan2/sin/cos, actuators stepped stage by stage from their defining formulas, a full
//! delay history interpolated in absolute time, and an explicit 2×2 least-squares solve — over
//! random command sequences for the Rocky 7 preset variants (ideal, lags, delays, slip).

use proptest::prelude::*;
use roughtraj_actuator::{
    Actuation, ActuationModel, Attitude, BodyVelocity, Hold, Rocky7Actuation, SlipModel, SlipSpec,
    WheelLayout, clip_slip,
};
use std::f64::consts::{FRAC_PI_2, PI};

/// One reference actuator: optional delay, then optional clamp, then optional lag.
#[derive(Clone, Debug)]
struct RefActuator {
    delay_s: Option<f64>,
    limit_rad: Option<f64>,
    tau_s: Option<f64>,
    /// The lag's input hold.
    hold: Hold,
    /// The lag's inputs since the reset: (time (s), input); (0, reset value) first.
    lag_inputs: Vec<(f64, f64)>,
    /// Delay history: (end time of the step (s), command held over it); (0, reset value) first.
    history: Vec<(f64, f64)>,
    time_s: f64,
    lag: f64,
    /// The lag's previous input (its linear hold ramps from it).
    lag_input: f64,
    output: f64,
}

impl RefActuator {
    fn new(delay_s: Option<f64>, limit_rad: Option<f64>, tau_s: Option<f64>, hold: Hold) -> Self {
        Self {
            delay_s,
            limit_rad,
            tau_s,
            hold,
            lag_inputs: Vec::new(),
            history: Vec::new(),
            time_s: 0.0,
            lag: 0.0,
            lag_input: 0.0,
            output: 0.0,
        }
    }

    fn clamp(&self, x: f64) -> f64 {
        self.limit_rad.map_or(x, |l| x.clamp(-l, l))
    }

    fn reset(&mut self, value: f64) {
        self.history = vec![(0.0, value)];
        self.time_s = 0.0;
        self.lag = self.clamp(value);
        self.lag_input = self.lag;
        self.lag_inputs = vec![(0.0, self.lag)];
        self.output = self.lag;
    }

    /// Value of the delayed command at absolute time `t` (linear between samples; the reset
    /// value before the first).
    fn delayed(&self, t: f64) -> f64 {
        let h = &self.history;
        if t <= h[0].0 {
            return h[0].1;
        }
        for w in h.windows(2) {
            let ((t0, v0), (t1, v1)) = (w[0], w[1]);
            if t <= t1 {
                return v0 + (t - t0) / (t1 - t0) * (v1 - v0);
            }
        }
        h[h.len() - 1].1
    }

    fn step(&mut self, dt: f64, command: f64) -> f64 {
        self.time_s += dt;
        let mut u = command;
        if let Some(d) = self.delay_s {
            self.history.push((self.time_s, command));
            u = self.delayed(self.time_s - d);
        }
        u = self.clamp(u);
        // The lag with linear hold: the input ramps from the previous one, u0, to u over the
        // step; the exact solution of y' = (u(s) − y)/τ for that ramp is
        // y(h) = u − (u − u0) τ/h + e^(−h/τ) (y0 − u0 + (u − u0) τ/h).
        self.lag = match self.tau_s {
            Some(tau) if self.hold != Hold::Linear => self.polynomial_hold_lag(tau, dt, u),
            Some(tau) => {
                let (u0, slope) = (self.lag_input, (u - self.lag_input) * tau / dt);
                u - slope + (-dt / tau).exp() * (self.lag - u0 + slope)
            }
            None => u,
        };
        self.lag_input = u;
        self.lag_inputs.push((self.time_s, u));
        self.output = self.lag;
        self.output
    }

    /// The lag's step for the zero, quadratic and cubic holds, by quadrature of the variation
    /// of constants formula y(h) = e^(−h/τ)·y₀ + ∫₀ʰ e^(−(h−s)/τ)·p(s) ds/τ, with p the
    /// polynomial through the last commands (Newton's divided differences in absolute time,
    /// evaluated in Newton form) and 8-point Gauss–Legendre on panels of at most τ/2. The
    /// step that first has the hold's full history integrates from the reset instead (from the
    /// reset value, through every command since).
    fn polynomial_hold_lag(&self, tau: f64, dt: f64, u: f64) -> f64 {
        let degree = match self.hold {
            Hold::Zero => 0,
            Hold::Linear => 1,
            Hold::Quadratic => 2,
            Hold::Cubic => 3,
        };
        let restart = degree >= 2 && self.lag_inputs.len() == degree;
        let (t0, y0) = if restart {
            (0.0, self.lag_inputs[0].1)
        } else {
            (self.time_s - dt, self.lag)
        };
        let dt = self.time_s - t0;
        let previous = degree.min(self.lag_inputs.len());
        let mut points: Vec<(f64, f64)> = self.lag_inputs[self.lag_inputs.len() - previous..]
            .iter()
            .map(|&(t, v)| (t - t0, v))
            .collect();
        points.push((dt, u));
        let n = points.len();
        let mut dd: Vec<f64> = points.iter().map(|p| p.1).collect();
        for level in 1..n {
            for i in (level..n).rev() {
                dd[i] = (dd[i] - dd[i - 1]) / (points[i].0 - points[i - level].0);
            }
        }
        let p = |s: f64| {
            let mut v = dd[n - 1];
            for i in (0..n - 1).rev() {
                v = dd[i] + (s - points[i].0) * v;
            }
            v
        };
        let (nodes, weights) = gauss_legendre_8();
        let panels = (2.0 * dt / tau).ceil().max(1.0);
        let width = dt / panels;
        let mut integral = 0.0;
        for j in 0..panels as usize {
            let mid = (j as f64 + 0.5) * width;
            for (x, w) in nodes.iter().zip(&weights) {
                let s = mid + 0.5 * width * x;
                integral += 0.5 * width * w * (-(dt - s) / tau).exp() * p(s) / tau;
            }
        }
        (-dt / tau).exp() * y0 + integral
    }
}

/// The 8-point Gauss–Legendre rule on [−1, 1] (Newton's iteration on P₈).
fn gauss_legendre_8() -> ([f64; 8], [f64; 8]) {
    const N: usize = 8;
    let (mut nodes, mut weights) = ([0.0; N], [0.0; N]);
    for i in 0..N {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (N as f64 + 0.5)).cos();
        let mut derivative = 0.0;
        for _ in 0..100 {
            // P_N(x) and P_N'(x) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=N {
                let k = k as f64;
                (p0, p1) = (p1, ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k);
            }
            derivative = N as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / derivative;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        nodes[i] = x;
        weights[i] = 2.0 / ((1.0 - x * x) * derivative * derivative);
    }
    (nodes, weights)
}

/// The whole model, evaluated the slow, obvious way.
struct Reference {
    layout: WheelLayout,
    drives: Vec<RefActuator>,
    steers: Vec<Option<RefActuator>>,
    steer_command: Vec<f64>,
    settings: Rocky7Actuation,
    identity: bool,
}

/// atan2-based demand of a steered wheel, folded into (−π/2, π/2].
fn steered_demand(vx: f64, vy: f64) -> (f64, f64) {
    if vx == 0.0 && vy == 0.0 {
        return (0.0, 0.0);
    }
    let m = vx.hypot(vy);
    let a = vy.atan2(vx);
    if a > FRAC_PI_2 {
        (-m, a - PI)
    } else if a <= -FRAC_PI_2 {
        (-m, a + PI)
    } else {
        (m, a)
    }
}

impl Reference {
    fn new(s: &Rocky7Actuation) -> Self {
        let nz = |x: f64| (x != 0.0).then_some(x);
        let limit = (s.steer_limit_rad < FRAC_PI_2).then_some(s.steer_limit_rad);
        let layout = WheelLayout::rocky7();
        let drives = layout
            .wheels()
            .iter()
            .map(|_| RefActuator::new(nz(s.delay_s), None, nz(s.drive_tau_s), s.lag_hold))
            .collect();
        let steers = layout
            .wheels()
            .iter()
            .map(|w| {
                w.steered
                    .then(|| RefActuator::new(nz(s.delay_s), limit, nz(s.steer_tau_s), s.lag_hold))
            })
            .collect();
        let identity = s.delay_s == 0.0
            && s.drive_tau_s == 0.0
            && s.steer_tau_s == 0.0
            && limit.is_none()
            && matches!(s.slip, SlipSpec::None);
        Self {
            steer_command: vec![0.0; layout.len()],
            layout,
            drives,
            steers,
            settings: s.clone(),
            identity,
        }
    }

    fn reset(&mut self, body: BodyVelocity) {
        for (i, w) in self.layout.wheels().iter().enumerate() {
            let vx = body.v - body.omega * w.y_m;
            let vy = body.omega * w.x_m;
            let (speed, angle) = if w.steered {
                steered_demand(vx, vy)
            } else {
                (vx, 0.0)
            };
            self.drives[i].reset(speed);
            self.steer_command[i] = angle;
            if let Some(s) = &mut self.steers[i] {
                s.reset(angle);
            }
        }
    }

    /// Returns the achieved velocity, the residual, and per wheel (speed, steering angle).
    fn step(
        &mut self,
        dt: f64,
        body: BodyVelocity,
        attitude: Attitude,
    ) -> (BodyVelocity, f64, Vec<(f64, f64)>) {
        let slip = self.settings.slip.build().unwrap().slip_fraction(attitude);
        let keep = 1.0 - clip_slip(slip);
        let mut motions = Vec::new();
        for (i, w) in self.layout.wheels().iter().enumerate() {
            let vx = body.v - body.omega * w.y_m;
            let vy = body.omega * w.x_m;
            if w.steered {
                let (speed, angle) = steered_demand(vx, vy);
                let s = keep * self.drives[i].step(dt, speed);
                if vx != 0.0 || vy != 0.0 {
                    self.steer_command[i] = angle;
                }
                let a = self.steers[i]
                    .as_mut()
                    .unwrap()
                    .step(dt, self.steer_command[i]);
                motions.push((s, a));
            } else {
                motions.push((keep * self.drives[i].step(dt, vx), 0.0));
            }
        }
        // Rows a and right-hand sides b of every wheel equation, solved by normal equations.
        let mut rows = Vec::new();
        for (w, &(s, a)) in self.layout.wheels().iter().zip(&motions) {
            if w.steered {
                rows.push(([1.0, -w.y_m], s * a.cos()));
                rows.push(([0.0, w.x_m], s * a.sin()));
            } else {
                rows.push(([1.0, -w.y_m], s));
            }
        }
        let (mut n11, mut n12, mut n22, mut r1, mut r2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for ([a1, a2], b) in &rows {
            n11 += a1 * a1;
            n12 += a1 * a2;
            n22 += a2 * a2;
            r1 += a1 * b;
            r2 += a2 * b;
        }
        let det = n11 * n22 - n12 * n12;
        let solved = BodyVelocity::new((n22 * r1 - n12 * r2) / det, (n11 * r2 - n12 * r1) / det);
        let velocity = if self.identity { body } else { solved };
        let residual = rows
            .iter()
            .map(|([a1, a2], b)| (a1 * velocity.v + a2 * velocity.omega - b).powi(2))
            .sum::<f64>()
            .sqrt();
        // The full round trip of an identity model reproduces the command to rounding.
        if self.identity {
            let scale = 1.0 + body.v.abs() + body.omega.abs();
            assert!((solved.v - body.v).abs() <= 1e-13 * scale);
            assert!((solved.omega - body.omega).abs() <= 1e-13 * scale);
        }
        (velocity, residual, motions)
    }
}

fn settings(variant: u8) -> Rocky7Actuation {
    let slope = SlipSpec::Slope {
        k: 1.0,
        n: 2.0,
        c: 0.1,
    };
    let ideal = Rocky7Actuation {
        drive_tau_s: 0.0,
        steer_tau_s: 0.0,
        steer_limit_rad: f64::INFINITY,
        ..Default::default()
    };
    match variant {
        0 => ideal,
        1 => Rocky7Actuation::default(),
        2 => Rocky7Actuation {
            delay_s: 0.05,
            slip: slope,
            ..Default::default()
        },
        // A delay that is not a whole number of 10 ms steps (interpolated).
        3 => Rocky7Actuation {
            delay_s: 0.037,
            ..Default::default()
        },
        // Ideal steering through a ±60° limit with lagged drives and constant slip: the
        // steering's (sin, cos) come from the contact velocity when the limit is not hit.
        4 => Rocky7Actuation {
            steer_tau_s: 0.0,
            slip: SlipSpec::Constant { fraction: 0.2 },
            ..Default::default()
        },
        // The linear and zero holds, with a delay.
        6 => Rocky7Actuation {
            delay_s: 0.05,
            lag_hold: Hold::Linear,
            ..Default::default()
        },
        7 => Rocky7Actuation {
            lag_hold: Hold::Zero,
            ..Default::default()
        },
        8 => Rocky7Actuation {
            lag_hold: Hold::Quadratic,
            ..Default::default()
        },
        // Ideal actuators, slope slip only.
        _ => Rocky7Actuation {
            slip: slope,
            ..ideal
        },
    }
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * (scale + a.abs().max(b.abs()))
}

/// Runs both on the same commands; `dts` index into a few step lengths (repeats exercise the
/// cached step-dependent constants), attitudes likewise (repeats exercise the slip cache).
fn compare(variant: u8, v0: f64, w0: f64, steps: &[(f64, f64, usize, usize)]) {
    compare_with(
        &settings(variant),
        variant,
        &[0.01, 0.01, 0.004],
        v0,
        w0,
        steps,
    );
}

/// [`compare`] for any settings and step lengths (`variant` only labels failures).
fn compare_with(
    s: &Rocky7Actuation,
    variant: u8,
    dts: &[f64],
    v0: f64,
    w0: f64,
    steps: &[(f64, f64, usize, usize)],
) {
    const ATTITUDES: [(f64, f64); 3] = [(0.05, -0.1), (0.05, -0.1), (-0.2, 0.15)];
    let mut model = Actuation::rocky7(s).unwrap();
    let mut reference = Reference::new(s);
    assert_eq!(model.is_identity(), reference.identity, "variant {variant}");
    model.reset(BodyVelocity::new(v0, w0)).unwrap();
    reference.reset(BodyVelocity::new(v0, w0));
    let (mut speeds, mut angles) = ([0.0; 6], [0.0; 6]);
    for (k, &(v, omega, dt, att)) in steps.iter().enumerate() {
        let (roll, pitch) = ATTITUDES[att];
        let (dt, attitude, command) = (
            dts[dt],
            Attitude::new(roll, pitch),
            BodyVelocity::new(v, omega),
        );
        let got = model.step(dt, command, attitude).unwrap();
        let (want, residual, motions) = reference.step(dt, command, attitude);
        let scale = 1.0 + v.abs() + omega.abs();
        assert!(
            close(got.v, want.v, scale) && close(got.omega, want.omega, scale),
            "variant {variant} step {k}: {got:?} vs reference {want:?}"
        );
        let sol = model.last_solution();
        assert_eq!(sol.velocity, got);
        assert!(
            (sol.residual_mps - residual).abs() <= 1e-12 * scale,
            "variant {variant} step {k}: residual {} vs {residual}",
            sol.residual_mps
        );
        model.wheel_speeds(&mut speeds);
        model.steering_angles(&mut angles);
        for (i, &(s_ref, a_ref)) in motions.iter().enumerate() {
            assert!(
                close(speeds[i], s_ref, scale),
                "variant {variant} step {k} wheel {i} speed {} vs {s_ref}",
                speeds[i]
            );
            assert!(
                close(angles[i], a_ref, 1.0),
                "variant {variant} wheel {i} angle"
            );
        }
    }
}

fn steps_strategy() -> impl Strategy<Value = Vec<(f64, f64, usize, usize)>> {
    // Runs of repeated commands let the lags settle and the steering cache engage.
    proptest::collection::vec(
        (
            (-1.0..1.0f64, -1.5..1.5f64, 0..3usize, 0..3usize),
            1..6usize,
        ),
        1..25,
    )
    .prop_map(|runs| {
        runs.into_iter()
            .flat_map(|(step, n)| std::iter::repeat_n(step, n))
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn fast_step_matches_the_reference_evaluation(
        variant in 0..9u8, v0 in -1.0..1.0f64, w0 in -1.5..1.5f64, steps in steps_strategy(),
    ) {
        compare(variant, v0, w0, &steps);
    }
}

#[test]
fn bench_command_sequences_match_the_reference() {
    // The criterion bench's inputs: v = 0.5, ω sweeping 0..0.5 rad/s, dt = 10 ms.
    let steps: Vec<_> = (1..400_u32)
        .map(|k| (0.5, 0.5 * f64::from(k % 64) / 64.0, 0, 0))
        .collect();
    for variant in 0..9 {
        compare(variant, 0.5, 0.0, &steps);
    }
}

#[test]
fn stopping_reversing_and_zero_crossings_match_the_reference() {
    // Zero commands (held steering), pure rotation, reversing: the folding and hold logic.
    let steps = [
        (0.0, 0.0, 0, 0),
        (0.0, 0.0, 0, 0),
        (0.0, 0.8, 0, 0),
        (-0.5, 0.3, 0, 2),
        (-0.5, -0.3, 2, 2),
        (0.0, 0.0, 0, 0),
        (0.08, 0.4, 0, 1),
        (0.3, 0.0, 1, 1),
        (0.0, 0.0, 1, 1),
    ];
    for variant in 0..9 {
        compare(variant, 0.0, 0.0, &steps);
        compare(variant, -0.3, 0.2, &steps);
    }
}

#[test]
fn long_runs_of_equal_steps_match_the_reference_at_every_delay_position() {
    // Long runs of one step length fill the delay lines (their steady state), then the step
    // length changes and returns. With a 50 ms delay and a 10 ms minimum step the buffer holds
    // 7 samples: 10 ms reads 5 steps back, 7.5 ms interpolates between the oldest retained
    // sample and the evicted one, 50/7 ms reads exactly the evicted one, 30 ms interpolates
    // 1 to 2 steps back; a 43 ms delay interpolates at every step length.
    let dts = [0.01, 0.0075, 0.05 / 7.0, 0.03];
    let mut steps = Vec::new();
    for (run, &dt) in [0_usize, 1, 0, 2, 3, 0, 2, 1].iter().enumerate() {
        for k in 0..30_u32 {
            let phase = f64::from((k + 7 * u32::try_from(run).unwrap()) % 16) / 16.0;
            steps.push((0.4 - 0.6 * phase, 0.8 * phase - 0.3, dt, k as usize % 3));
        }
    }
    for delay_s in [0.05, 0.043] {
        let s = Rocky7Actuation {
            delay_s,
            min_dt_s: 0.01,
            slip: SlipSpec::Slope {
                k: 1.0,
                n: 2.0,
                c: 0.1,
            },
            ..Default::default()
        };
        compare_with(&s, 6, &dts, 0.2, -0.1, &steps);
        let s = Rocky7Actuation {
            delay_s,
            min_dt_s: 0.01,
            drive_tau_s: 0.0,
            steer_tau_s: 0.0,
            ..Default::default()
        };
        compare_with(&s, 7, &dts, 0.2, -0.1, &steps);
    }
}
