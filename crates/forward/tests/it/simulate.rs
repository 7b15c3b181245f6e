use roughtraj_actuator::{Actuation, ActuationModel, BodyVelocity, Rocky7Actuation};
use roughtraj_forward::{
    ForwardError, IdentityActuation, Integrator, PolynomialControls, SimOptions, Simulator,
    StartState, TerrainMode, wrap_angle,
};
use roughtraj_suspension::{
    ContactModel, PlanarPose, RigidChassis, RockerBogie, SettleOptions, Settler, Suspension,
};
use roughtraj_terrain::{Domain, Plane, Terrain, TerrainError, TerrainSample};

fn rocky7_sim<A: ActuationModel>(actuation: A, options: SimOptions) -> Simulator<RockerBogie, A> {
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    Simulator::new(settler, actuation, options).unwrap()
}

fn start(v: f64, omega: f64) -> StartState {
    StartState::new(PlanarPose::default(), BodyVelocity::new(v, omega))
}

/// Terminal error of a constant-(v, ω) arc against the closed-form circle.
fn arc_error(integrator: Integrator, steps: usize) -> f64 {
    let (v, omega, t_f) = (1.0, 0.4, 5.0);
    let options = SimOptions {
        integrator,
        terrain_mode: TerrainMode::Flat,
        ..Default::default()
    };
    let mut sim = rocky7_sim(Actuation::rocky7_ideal(), options);
    let c = PolynomialControls::cubic_linear(v, omega, [0.0; 4], t_f).unwrap();
    let end = sim
        .simulate_terminal(&Plane::FLAT, &start(v, omega), &c, Some(steps))
        .unwrap();
    let r = v / omega;
    let (x, y) = (r * (omega * t_f).sin(), r * (1.0 - (omega * t_f).cos()));
    assert!(
        (wrap_angle(end.yaw - omega * t_f)).abs() < 1e-12,
        "yaw is exact for constant ω"
    );
    (end.x - x).hypot(end.y - y)
}

#[test]
fn flat_arc_matches_the_circle_and_euler_is_first_order() {
    let e1 = arc_error(Integrator::Euler, 100);
    let e2 = arc_error(Integrator::Euler, 200);
    let e3 = arc_error(Integrator::Euler, 400);
    assert!(e1 < 0.05, "Euler error {e1}");
    let (r1, r2) = (e1 / e2, e2 / e3);
    assert!(
        (r1 - 2.0).abs() < 0.1 && (r2 - 2.0).abs() < 0.1,
        "ratios {r1} {r2}"
    );
}

#[test]
fn midpoint_is_second_order_and_rk4_fourth_order_on_the_arc() {
    let (m1, m2) = (
        arc_error(Integrator::Midpoint, 50),
        arc_error(Integrator::Midpoint, 100),
    );
    assert!((m1 / m2 - 4.0).abs() < 0.3, "midpoint ratio {}", m1 / m2);
    let (k1, k2) = (
        arc_error(Integrator::Rk4, 10),
        arc_error(Integrator::Rk4, 20),
    );
    assert!((k1 / k2 - 16.0).abs() < 2.0, "rk4 ratio {}", k1 / k2);
    assert!(k2 < 1e-6, "rk4 error {k2}");
}

#[test]
fn full_model_on_flat_ground_agrees_with_flat_mode() {
    let c = PolynomialControls::cubic_linear(1.0, 0.0, [0.2, -0.05, 0.003, 0.1], 4.0).unwrap();
    let mut full = rocky7_sim(Actuation::rocky7_ideal(), SimOptions::default());
    let flat_opts = SimOptions {
        terrain_mode: TerrainMode::Flat,
        ..Default::default()
    };
    let mut flat = rocky7_sim(Actuation::rocky7_ideal(), flat_opts);
    let a = full
        .simulate_terminal(&Plane::FLAT, &start(1.0, 0.0), &c, None)
        .unwrap();
    let b = flat
        .simulate_terminal(&Plane::FLAT, &start(1.0, 0.0), &c, None)
        .unwrap();
    // Rocky 7 on flat ground pitches by −7.5e-5 rad: cos θ differs from 1 by 3e-9.
    assert!((a.x - b.x).abs() < 1e-6 && (a.y - b.y).abs() < 1e-6);
    assert!((a.z - 0.0849694).abs() < 1e-6, "z {}", a.z);
    assert!(b.configuration.is_none() && a.configuration.is_some());
}

#[test]
fn terminal_only_and_full_trajectory_are_bit_identical() {
    let hill = Plane {
        height: 0.3,
        slope_x: 0.08,
        slope_y: -0.05,
    };
    let c = PolynomialControls::cubic_linear(0.8, 0.1, [0.1, -0.02, 0.001, 0.05], 3.0).unwrap();
    for integrator in [Integrator::Euler, Integrator::Midpoint, Integrator::Rk4] {
        let options = SimOptions {
            integrator,
            ..Default::default()
        };
        let mut sim = rocky7_sim(
            Actuation::rocky7(&Rocky7Actuation::default()).unwrap(),
            options,
        );
        let s = start(0.8, 0.1);
        let end = sim.simulate_terminal(&hill, &s, &c, None).unwrap();
        let traj = sim.simulate_trajectory(&hill, &s, &c, None).unwrap();
        assert_eq!(traj.terminal(), Some(&end), "{integrator:?}");
        let mut streamed = Vec::new();
        let last = sim
            .simulate_with(&hill, &s, &c, None, &mut |x| streamed.push(*x))
            .unwrap();
        assert_eq!(last, end);
        assert_eq!(streamed, traj.samples, "{integrator:?}");
        assert_eq!(traj.samples.len(), sim.step_count(&hill, &c).unwrap() + 1);
        assert_eq!(traj.samples[0].t, 0.0);
        assert_eq!(end.t, 3.0, "the last step lands exactly on t_f");
        assert_eq!(
            traj.joint_names,
            ["rocker_left", "rocker_right", "bogie_left", "bogie_right"]
        );
        assert_eq!(traj.wheel_names.len(), 6);
    }
}

#[test]
fn distance_step_bounds_every_step() {
    let options = SimOptions {
        max_dt_s: 10.0,
        max_ds_m: 0.02,
        ..Default::default()
    };
    let mut sim = rocky7_sim(Actuation::rocky7_ideal(), options);
    let c = PolynomialControls::cubic_linear(0.5, 0.0, [0.0, 0.0, 0.0, 0.5], 2.0).unwrap();
    let traj = sim
        .simulate_trajectory(&Plane::FLAT, &start(0.5, 0.0), &c, None)
        .unwrap();
    for w in traj.samples.windows(2) {
        let ds = (w[1].x - w[0].x).hypot(w[1].y - w[0].y);
        assert!(ds <= 0.02 + 1e-12, "step of {ds} m");
    }
    // arc length ∫|v| dt of v = 0.5 + 0.5 t over 2 s is 2 m (Euler: left Riemann sum, O(dt))
    assert!(
        (traj.arc_length() - 2.0).abs() < 0.01,
        "arc {}",
        traj.arc_length()
    );
}

fn rigid_four_wheel() -> RigidChassis {
    RigidChassis::new(&[
        ("lf", nalgebra::Vector3::new(0.3, 0.2, 0.0), 0.065),
        ("rf", nalgebra::Vector3::new(0.3, -0.2, 0.0), 0.065),
        ("lr", nalgebra::Vector3::new(-0.3, 0.2, 0.0), 0.065),
        ("rr", nalgebra::Vector3::new(-0.3, -0.2, 0.0), 0.065),
    ])
    .unwrap()
}

#[test]
fn straight_drive_up_a_constant_slope() {
    let slope: f64 = 0.15; // rad
    let hill = Plane {
        height: 0.0,
        slope_x: slope.tan(),
        slope_y: 0.0,
    };
    let (v, t_f) = (1.0, 3.0);
    let c = PolynomialControls::cubic_linear(v, 0.0, [0.0; 4], t_f).unwrap();
    // Rigid chassis: the attitude is exactly the slope's.
    let settler = Settler::new(
        rigid_four_wheel(),
        ContactModel::Vertical,
        SettleOptions::default(),
    )
    .unwrap();
    let mut sim = Simulator::new(settler, IdentityActuation, SimOptions::default()).unwrap();
    let end = sim
        .simulate_terminal(&hill, &start(v, 0.0), &c, None)
        .unwrap();
    assert!(
        (end.pitch + slope).abs() < 1e-9,
        "pitch {} vs −{slope}",
        end.pitch
    );
    assert!(end.roll.abs() < 1e-9);
    assert!((end.x - v * t_f * slope.cos()).abs() < 1e-9, "x {}", end.x);
    assert!(end.y.abs() < 1e-12);
    let h0 = sim
        .simulate_trajectory(&hill, &start(v, 0.0), &c, None)
        .unwrap()
        .samples[0]
        .z;
    assert!(
        (end.z - h0 - v * t_f * slope.sin()).abs() < 1e-9,
        "z rises along the slope"
    );
    // Rocky 7: close to the slope's attitude (its suspension is not a rigid plane).
    let mut rocky = rocky7_sim(Actuation::rocky7_ideal(), SimOptions::default());
    let end = rocky
        .simulate_terminal(&hill, &start(v, 0.0), &c, None)
        .unwrap();
    assert!(
        (end.pitch + slope).abs() < 0.01,
        "Rocky 7 pitch {}",
        end.pitch
    );
    assert!((end.x - v * t_f * end.pitch.cos()).abs() < 1e-9);
    for contact in end.configuration.unwrap().contacts() {
        let ground = hill.height(contact.point.x, contact.point.y).unwrap();
        assert!(
            (contact.point.z - ground).abs() < 1e-5,
            "wheel off the plane"
        );
    }
}

#[test]
fn actuator_lag_delays_the_response_like_a_first_order_lag() {
    let tau = 0.2;
    // (A jump in the command: the linear hold's response has the closed form below.)
    let settings = Rocky7Actuation {
        drive_tau_s: tau,
        lag_hold: roughtraj_actuator::Hold::Linear,
        ..Rocky7Actuation::default()
    };
    let options = SimOptions {
        terrain_mode: TerrainMode::Flat,
        ..Default::default()
    };
    let mut lagged = rocky7_sim(Actuation::rocky7(&settings).unwrap(), options);
    let mut ideal = rocky7_sim(Actuation::rocky7_ideal(), options);
    // From rest, a step to 1 m/s straight ahead. RK4 steps the actuators by half steps, and
    // the lag's linear hold sees the jump as a ramp over the first half step (0.01 s), then
    // a held command: y(d) = 1 − (τ/d)(1 − e^(−d/τ)), y(t) = 1 − (1 − y(d)) e^(−(t − d)/τ).
    let c = PolynomialControls::cubic_linear(1.0, 0.0, [0.0; 4], 1.0).unwrap();
    let rest = start(0.0, 0.0);
    let traj = lagged
        .simulate_trajectory(&Plane::FLAT, &rest, &c, Some(50))
        .unwrap();
    let d = 0.01;
    let y_d = 1.0 + (tau / d) * (-d / tau).exp_m1();
    for s in traj.samples.iter().skip(1) {
        let expected = 1.0 - (1.0 - y_d) * (-(s.t - d) / tau).exp();
        assert!(
            (s.v - expected).abs() < 1e-9,
            "t {} v {} vs {expected}",
            s.t,
            s.v
        );
    }
    let a = ideal
        .simulate_terminal(&Plane::FLAT, &rest, &c, Some(50))
        .unwrap();
    let b = traj.terminal().unwrap();
    assert!(
        b.x < a.x - 0.15,
        "the lag loses ~τ·v of distance: {} vs {}",
        b.x,
        a.x
    );
}

/// A plane defined only on a rectangle, to test leaving the map.
#[derive(Debug)]
struct Tabletop;

impl Terrain for Tabletop {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        if self.domain().contains(x, y) {
            Ok(TerrainSample::default())
        } else {
            Err(TerrainError::OutOfBounds {
                x,
                y,
                domain: self.domain(),
            })
        }
    }
    fn domain(&self) -> Domain {
        Domain::Rect {
            x_min: -2.0,
            x_max: 2.0,
            y_min: -2.0,
            y_max: 2.0,
        }
    }
}

#[test]
fn leaving_the_map_reports_where_and_when() {
    let mut sim = rocky7_sim(Actuation::rocky7_ideal(), SimOptions::default());
    let c = PolynomialControls::cubic_linear(1.0, 0.0, [0.0; 4], 5.0).unwrap();
    match sim.simulate_terminal(&Tabletop, &start(1.0, 0.0), &c, None) {
        Err(e @ ForwardError::LeftTerrain { t, x, .. }) => {
            assert!(e.is_off_terrain());
            // the front wheels (0.41 m ahead, radius 0.065) cross x = 2 m first
            assert!(x > 1.4 && x < 1.7, "x {x}");
            assert!(t > 1.4 && t < 1.7, "t {t}");
        }
        other => panic!("expected LeftTerrain, got {other:?}"),
    }
}

#[test]
fn invalid_inputs_are_typed_errors() {
    let mut sim = rocky7_sim(Actuation::rocky7_ideal(), SimOptions::default());
    let c = PolynomialControls::cubic_linear(1.0, 0.0, [0.0; 4], 1.0).unwrap();
    let bad = StartState::new(
        PlanarPose {
            x: f64::NAN,
            y: 0.0,
            yaw: 0.0,
        },
        BodyVelocity::default(),
    );
    assert!(matches!(
        sim.simulate_terminal(&Plane::FLAT, &bad, &c, None),
        Err(ForwardError::NonFiniteStart { .. })
    ));
    let options = SimOptions {
        max_ds_m: 0.0,
        ..Default::default()
    };
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    assert!(matches!(
        Simulator::new(settler, Actuation::rocky7_ideal(), options),
        Err(ForwardError::InvalidOption {
            field: "max_ds_m",
            ..
        })
    ));
    let huge = PolynomialControls::cubic_linear(1.0, 0.0, [0.0; 4], 1e9).unwrap();
    assert!(matches!(
        sim.step_count(&roughtraj_terrain::Plane::FLAT, &huge),
        Err(ForwardError::TooManySteps { .. })
    ));
    let _ = RockerBogie::rocky7().wheel_count();
}

#[test]
fn replaying_the_recorded_attitudes_reproduces_the_full_euler_motion() {
    use roughtraj_actuator::Attitude;
    use roughtraj_forward::Controls;
    // On a wavy terrain with slope-dependent slip (the actuation sees the attitude too), the
    // frozen-attitude model fed the attitudes a full Euler simulation recorded moves exactly
    // as that simulation did, and for perturbed controls it tracks the full model's change far
    // better than the flat model does.
    let waves = roughtraj_terrain::Wave::new(0.15, 1.6, 1.1, 0.3, 0.7).unwrap();
    let actuation = Actuation::rocky7(&Rocky7Actuation {
        slip: roughtraj_actuator::SlipSpec::Slope {
            k: 1.0,
            n: 2.0,
            c: 0.02,
        },
        ..Default::default()
    })
    .unwrap();
    let mut sim = rocky7_sim(actuation, SimOptions::paper());
    let c = PolynomialControls::cubic_linear(0.8, 0.1, [0.1, -0.02, 0.001, 0.0], 4.0).unwrap();
    let s = start(0.8, 0.1);
    let full = sim.simulate_trajectory(&waves, &s, &c, None).unwrap();
    let attitudes: Vec<Attitude> = full
        .samples
        .iter()
        .map(|x| Attitude::new(x.roll, x.pitch))
        .collect();
    assert!(
        attitudes.iter().any(|a| a.pitch.abs() > 0.05),
        "the terrain tilts the rover"
    );
    let n = full.samples.len() - 1;
    let replay = sim
        .simulate_terminal_replaying(&s, &c, Some(n), &attitudes)
        .unwrap();
    let end = full.terminal().unwrap();
    assert_eq!((replay.x, replay.y, replay.yaw), (end.x, end.y, end.yaw));
    assert!(replay.configuration.is_none());
    let level = [Attitude::default()];
    let flat = sim
        .simulate_terminal_replaying(&s, &c, Some(n), &level)
        .unwrap();
    let terrain_effect = (flat.x - end.x).hypot(flat.y - end.y);
    assert!(terrain_effect > 0.01, "{terrain_effect}");
    let mut perturbed = c;
    let mut p = c.params().to_vec();
    p[0] += 0.01;
    perturbed.set_params(&p).unwrap();
    let full_p = sim
        .simulate_terminal(&waves, &s, &perturbed, Some(n))
        .unwrap();
    let replay_p = sim
        .simulate_terminal_replaying(&s, &perturbed, Some(n), &attitudes)
        .unwrap();
    let flat_p = sim
        .simulate_terminal_replaying(&s, &perturbed, Some(n), &level)
        .unwrap();
    let d_full = (full_p.x - end.x, full_p.y - end.y);
    let miss = |a: &roughtraj_forward::VehicleState, b: &roughtraj_forward::VehicleState| {
        ((a.x - b.x) - d_full.0).hypot((a.y - b.y) - d_full.1)
    };
    let (m_replay, m_flat) = (miss(&replay_p, &replay), miss(&flat_p, &flat));
    assert!(m_replay < 0.5 * m_flat, "{m_replay} vs {m_flat}");
    assert!(matches!(
        sim.simulate_terminal_replaying(&s, &c, Some(n), &[]),
        Err(ForwardError::NoAttitudes)
    ));
}
