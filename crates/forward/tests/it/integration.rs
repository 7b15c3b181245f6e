//! The default forward model against closed forms and independent integrations, and the
//! convergence order of every integrator (docs/models.md, the integrator study).

use roughtraj_actuator::{Actuation, BodyVelocity, Hold, Rocky7Actuation, SlipSpec};
use roughtraj_forward::{
    Integrator, PolynomialControls, SimOptions, Simulator, StartState, VehicleState, wrap_angle,
};
use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};
use roughtraj_terrain::{Plane, Terrain, Wave};

/// A quarter of the default tolerances: the integration error the default model must beat.
const QUARTER_TOL_M: f64 = 0.25e-3;
const QUARTER_TOL_RAD: f64 = 2.5e-3;

fn sim(actuation: Actuation, options: SimOptions) -> Simulator<RockerBogie, Actuation> {
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    Simulator::new(settler, actuation, options).unwrap()
}

fn origin(v: f64) -> StartState {
    StartState::new(PlanarPose::default(), BodyVelocity::new(v, 0.0))
}

/// A curving plan: from 1 m/s to 0.6 m/s, ω = 0.25 t − 0.06 t² + 0.004 t³ over 6 s.
fn curving() -> PolynomialControls {
    PolynomialControls::cubic_linear(1.0, 0.0, [0.25, -0.06, 0.004, -0.4 / 6.0], 6.0).unwrap()
}

/// ∫₀ᵀ f by composite 8-point Gauss–Legendre over `panels` panels (independent of the
/// simulator's integrators).
fn gauss_legendre(f: impl Fn(f64) -> f64, t_f: f64, panels: usize) -> f64 {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let h = t_f / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let mid = (p as f64 + 0.5) * h;
        for (x, w) in X.iter().zip(W) {
            sum += w * (f(mid + 0.5 * h * x) + f(mid - 0.5 * h * x));
        }
    }
    0.5 * h * sum
}

fn distance(a: &VehicleState, x: f64, y: f64) -> f64 {
    (a.x - x).hypot(a.y - y)
}

#[test]
fn default_model_on_flat_ground_matches_the_fresnel_type_integrals() {
    // Flat ground, ideal actuators: ψ(t) = ∫ω is a polynomial and x = ∫ v cos ψ, y = ∫ v sin ψ
    // (generalised Fresnel integrals), evaluated by high-order quadrature. Rocky 7 sits
    // pitched by θ₀ = −7.5e-5 rad on flat ground, so the model's map speed is v cos θ₀.
    let c = curving();
    let mut s = sim(Actuation::rocky7_ideal(), SimOptions::default());
    let end = s
        .simulate_terminal(&Plane::FLAT, &origin(1.0), &c, None)
        .unwrap();
    let theta0 = end.pitch;
    assert!(theta0.abs() < 1e-4, "pitch on flat ground {theta0}");
    let psi = |t: f64| 0.25 * t * t / 2.0 - 0.06 * t.powi(3) / 3.0 + 0.004 * t.powi(4) / 4.0;
    let v = |t: f64| 1.0 - 0.4 / 6.0 * t;
    let scale = theta0.cos();
    let x = scale * gauss_legendre(|t| v(t) * psi(t).cos(), 6.0, 64);
    let y = scale * gauss_legendre(|t| v(t) * psi(t).sin(), 6.0, 64);
    let e = distance(&end, x, y);
    assert!(e < 1e-6, "position error {e:e} m");
    let yaw_exact = psi(6.0) * (end.roll.cos() / theta0.cos());
    assert!(wrap_angle(end.yaw - yaw_exact).abs() < 1e-9);
    assert!(e < QUARTER_TOL_M);
}

/// Roll and pitch of a body whose z axis is the unit normal `n`, at yaw `psi`
/// (R = Rz(ψ)·Ry(θ)·Rx(φ): R e_z = (cψ sθ cφ + sψ sφ, sψ sθ cφ − cψ sφ, cθ cφ)).
fn attitude_on_plane(n: [f64; 3], psi: f64) -> (f64, f64) {
    // Rotate n into the yaw frame: n' = Rz(−ψ) n = (sθ cφ, −sφ, cθ cφ).
    let (s, c) = psi.sin_cos();
    let (nx, ny) = (c * n[0] + s * n[1], -s * n[0] + c * n[1]);
    let roll = (-ny).asin();
    let pitch = nx.atan2(n[2]);
    (roll, pitch)
}

#[test]
fn default_model_on_a_constant_slope_matches_an_independent_integration() {
    // On a plane every wheel lies in one plane, so the body is parallel to it (verified here
    // against the settled attitude) and roll and pitch are functions of the heading alone.
    // The kinetic model x' = cψ cθ v, y' = sψ cθ v, ψ' = cφ/cθ ω is then an ODE in (x, y, ψ)
    // that this test integrates itself (RK4, 20 000 steps) without the suspension.
    let plane = Plane::new(0.2, 0.18, -0.11).unwrap();
    let n = {
        let (gx, gy) = (0.18, -0.11);
        let norm = (1.0_f64 + gx * gx + gy * gy).sqrt();
        [-gx / norm, -gy / norm, 1.0 / norm]
    };
    let c = curving();
    let mut s = sim(Actuation::rocky7_ideal(), SimOptions::default());
    let traj = s
        .simulate_trajectory(&plane, &origin(1.0), &c, None)
        .unwrap();
    // The settled body is parallel to the plane (up to Rocky 7's flat-ground pitch offset).
    let flat_pitch = {
        let mut f = sim(Actuation::rocky7_ideal(), SimOptions::default());
        f.simulate_terminal(&Plane::FLAT, &origin(1.0), &c, Some(1))
            .unwrap()
            .pitch
    };
    let mut worst: f64 = 0.0;
    for sample in &traj.samples {
        let (roll, pitch) = attitude_on_plane(n, sample.yaw_unwrapped);
        worst = worst
            .max((sample.roll - roll).abs())
            .max((sample.pitch - flat_pitch - pitch).abs());
    }
    assert!(worst < 2e-4, "attitude off the plane's by {worst}");
    let rate = |t: f64, q: [f64; 3]| -> [f64; 3] {
        let (roll, pitch) = attitude_on_plane(n, q[2]);
        let pitch = pitch + flat_pitch;
        let cmd = roughtraj_forward::Controls::command(&c, t);
        [
            q[2].cos() * pitch.cos() * cmd.v,
            q[2].sin() * pitch.cos() * cmd.v,
            roll.cos() / pitch.cos() * cmd.omega,
        ]
    };
    let (mut q, steps) = ([0.0; 3], 20_000);
    let h = 6.0 / steps as f64;
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = rate(t, q);
        let add =
            |q: [f64; 3], k: [f64; 3], f: f64| [q[0] + f * k[0], q[1] + f * k[1], q[2] + f * k[2]];
        let k2 = rate(t + h / 2.0, add(q, k1, h / 2.0));
        let k3 = rate(t + h / 2.0, add(q, k2, h / 2.0));
        let k4 = rate(t + h, add(q, k3, h));
        for i in 0..3 {
            q[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    let end = traj.terminal().unwrap();
    // The settled attitude differs from the ideal plane attitude by the settle tolerance and
    // Rocky 7's nominal offsets; the integration itself adds far less than ¼ tolerance.
    assert!(
        distance(end, q[0], q[1]) < QUARTER_TOL_M,
        "{:e}",
        distance(end, q[0], q[1])
    );
    assert!(wrap_angle(end.yaw - q[2]).abs() < QUARTER_TOL_RAD);
}

#[test]
fn straight_up_a_ramp_covers_v_t_cos_slope() {
    // Straight up a 15% ramp: the map distance is cos θ · ∫v dt with θ the ramp's pitch.
    let ramp = Plane::new(0.0, 0.15, 0.0).unwrap();
    let c = PolynomialControls::cubic_linear(0.8, 0.0, [0.0, 0.0, 0.0, 0.05], 5.0).unwrap();
    let mut s = sim(Actuation::rocky7_ideal(), SimOptions::default());
    let end = s.simulate_terminal(&ramp, &origin(0.8), &c, None).unwrap();
    let flat_pitch = s
        .simulate_terminal(&Plane::FLAT, &origin(0.8), &c, Some(1))
        .unwrap()
        .pitch;
    let theta = -(0.15_f64).atan() + flat_pitch;
    let travelled = 0.8 * 5.0 + 0.05 * 25.0 / 2.0;
    assert!(
        (end.x - theta.cos() * travelled).abs() < 1e-6,
        "{} vs {}",
        end.x,
        theta.cos() * travelled
    );
    assert!(end.y.abs() < 1e-9 && end.yaw.abs() < 1e-9);
}

/// Terminal posture of `curving()` on a two-wave terrain with `actuation`, `integrator` and
/// `steps` equal steps.
fn on_waves(actuation: &Actuation, integrator: Integrator, steps: usize) -> VehicleState {
    let options = SimOptions {
        integrator,
        ..SimOptions::default()
    };
    on_waves_with(actuation, options, steps)
}

fn on_waves_with(actuation: &Actuation, options: SimOptions, steps: usize) -> VehicleState {
    let terrain = roughtraj_terrain::Sum::new(vec![
        Box::new(Wave::new(0.12, 0.9, 0.4, 0.3, -0.2).unwrap()) as Box<dyn Terrain>,
        Box::new(Wave::new(0.05, -0.6, 1.3, 1.0, 0.5).unwrap()),
    ]);
    let mut s = sim(actuation.clone(), options);
    s.simulate_terminal(&terrain, &origin(1.0), &curving(), Some(steps))
        .unwrap()
}

fn observed_order(actuation: &Actuation, integrator: Integrator, coarse: usize) -> f64 {
    let reference = on_waves(actuation, Integrator::Rk4, 12_000);
    let e = |n| {
        let s = on_waves(actuation, integrator, n);
        distance(&s, reference.x, reference.y)
    };
    let (e1, e2) = (e(coarse), e(2 * coarse));
    (e1 / e2).log2()
}

#[test]
fn integrators_converge_at_their_orders_on_rough_terrain() {
    let ideal = Actuation::rocky7_ideal();
    let slip = Actuation::rocky7(&Rocky7Actuation {
        drive_tau_s: 0.0,
        steer_tau_s: 0.0,
        slip: SlipSpec::Constant { fraction: 0.05 },
        ..Rocky7Actuation::default()
    })
    .unwrap();
    let lag = Actuation::rocky7(&Rocky7Actuation::default()).unwrap();
    let linear_lag = Actuation::rocky7(&Rocky7Actuation {
        lag_hold: Hold::Linear,
        ..Rocky7Actuation::default()
    })
    .unwrap();
    for (name, actuation, integrator, coarse, order, tolerance) in [
        ("euler", &ideal, Integrator::Euler, 120, 1.0, 0.4),
        ("midpoint", &ideal, Integrator::Midpoint, 60, 2.0, 0.4),
        ("rk4", &ideal, Integrator::Rk4, 15, 4.0, 0.4),
        ("rk4 + slip", &slip, Integrator::Rk4, 15, 4.0, 0.4),
        // The lag's default cubic hold keeps RK4's fourth order, approached from below: the
        // error ratio per halving is 5.7, 9.6, 11.3, 12.4 from 80, 120, 160, 240 steps (order
        // 3.6 at 240 → 480), while the two start-up outputs before the hold's restart (linear,
        // quadratic) fade. The linear hold is second order.
        ("rk4 + lag", &lag, Integrator::Rk4, 240, 4.0, 0.6),
        (
            "rk4 + lag (linear hold)",
            &linear_lag,
            Integrator::Rk4,
            60,
            2.0,
            0.4,
        ),
    ] {
        let p = observed_order(actuation, integrator, coarse);
        assert!(
            (p - order).abs() < tolerance,
            "{name}: observed order {p:.2}, expected {order}"
        );
    }
}

/// RK4's third stage predicted from its second (the default) against every stage settled:
/// still fourth order towards the every-stage-settled reference, as accurate at the default's
/// step counts, and actually engaged (the two differ).
#[test]
fn the_predicted_third_stage_keeps_rk4_fourth_order_and_its_accuracy() {
    let ideal = Actuation::rocky7_ideal();
    let settled = SimOptions {
        predict_third_stage: false,
        ..SimOptions::default()
    };
    let predicted = SimOptions::default();
    assert!(predicted.predict_third_stage, "the default predicts");
    let reference = on_waves_with(&ideal, settled, 12_000);
    let error = |options: SimOptions, n: usize| {
        let s = on_waves_with(&ideal, options, n);
        distance(&s, reference.x, reference.y)
    };
    let (p15, p30) = (error(predicted, 15), error(predicted, 30));
    let (s15, s30) = (error(settled, 15), error(settled, 30));
    let order = (p15 / p30).log2();
    assert!(
        (order - 4.0).abs() < 0.4,
        "predicted third stage: observed order {order:.2} ({p15:.3e} m at 15 steps, {p30:.3e} m at 30)"
    );
    for (n, p, s) in [(15, p15, s15), (30, p30, s30)] {
        assert!(
            p <= 1.05 * s && p < QUARTER_TOL_M,
            "{n} steps: predicted {p:.3e} m, every stage settled {s:.3e} m"
        );
    }
    let (a, b) = (
        on_waves_with(&ideal, predicted, 30),
        on_waves_with(&ideal, settled, 30),
    );
    assert!(
        a.x != b.x || a.y != b.y,
        "the prediction changed nothing: is it engaged?"
    );
}

#[test]
fn default_step_rule_resolves_grid_cells_and_actuator_time_constants() {
    let c = curving();
    let ideal = sim(Actuation::rocky7_ideal(), SimOptions::default());
    // 6 s at ≤ 1 m/s: 20 cm steps → 30.
    assert_eq!(ideal.step_count(&Plane::FLAT, &c).unwrap(), 30);
    // A 4 cm grid: no step longer than half a cell (2 cm) → 300.
    let grid = roughtraj_terrain::GridTerrain::new(
        roughtraj_terrain::Grid::new(
            roughtraj_terrain::GridGeometry {
                origin_x: -1.0,
                origin_y: -1.0,
                spacing_x: 0.04,
                spacing_y: 0.05,
                ncols: 3,
                nrows: 3,
            },
            vec![0.0; 9],
        )
        .unwrap(),
        roughtraj_terrain::Interpolation::Bilinear,
    );
    assert_eq!(ideal.step_count(&grid, &c).unwrap(), 300);
    // A wave of wave number 10 rad/m: ℓ = 0.1 m, steps ≤ 5 cm → 120.
    let wave = Wave::new(0.01, 10.0, 0.0, 0.0, 0.0).unwrap();
    assert_eq!(ideal.step_count(&wave, &c).unwrap(), 120);
    // Lags of 0.1 s (drive) and 0.2 s (steering) with the default cubic hold: no bound from
    // τ, the ideal actuators' 30 steps.
    let lag = |settings: Rocky7Actuation| {
        sim(Actuation::rocky7(&settings).unwrap(), SimOptions::default())
            .step_count(&Plane::FLAT, &c)
            .unwrap()
    };
    assert_eq!(lag(Rocky7Actuation::default()), 30);
    // With the linear hold, or behind a delay: steps ≤ 0.4 × 0.1 s = 40 ms → 150.
    assert_eq!(
        lag(Rocky7Actuation {
            lag_hold: Hold::Linear,
            ..Rocky7Actuation::default()
        }),
        150
    );
    assert_eq!(
        lag(Rocky7Actuation {
            delay_s: 0.05,
            ..Rocky7Actuation::default()
        }),
        150
    );
}
