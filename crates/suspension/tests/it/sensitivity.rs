//! The implicit-function-theorem sensitivity against central finite differences of full
//! settles: a step study on the oracle's two-wave terrain, a crater wall, random rough terrains
//! (proptest), both contact models, Rocky 7 (with steered front wheels) and a three-wheeled
//! rigid chassis.

use nalgebra::Vector3;
use proptest::prelude::*;
use roughtraj_suspension::{
    Configuration, ContactModel, PlanarPose, RigidChassis, RockerBogie, SettleOptions, Settler,
    StateDerivative, Suspension,
};
use roughtraj_terrain::{Crater, Terrain};

use crate::common::Waves;

/// Options of the reference settles the finite differences are taken of: converged to near
/// rounding (residuals bottom out at ~1e-14 m).
fn exact() -> SettleOptions {
    SettleOptions {
        tolerance_m: 1e-12,
        contact_tolerance_m: 1e-12,
        max_iterations: 60,
        ..SettleOptions::default()
    }
}

/// The settled unknowns that the derivatives describe: z, roll, pitch, then the joints.
fn unknowns(c: &Configuration) -> Vec<f64> {
    [c.z, c.roll, c.pitch]
        .into_iter()
        .chain(c.joints().iter().copied())
        .collect()
}

fn analytic(d: &StateDerivative) -> Vec<f64> {
    [d.z, d.roll, d.pitch]
        .into_iter()
        .chain(d.joints().iter().copied())
        .collect()
}

/// The inputs: x, y, yaw, then the steering of each wheel listed in `steered`.
#[derive(Debug, Clone, Copy)]
enum Input {
    X,
    Y,
    Yaw,
    Steer(usize),
}

/// Central difference of the settled unknowns with respect to `input` at step `h`.
fn central<S: Suspension, T: Terrain>(
    reference: &mut Settler<S>,
    terrain: &T,
    base: &Configuration,
    steering: &[f64],
    input: Input,
    h: f64,
) -> Vec<f64> {
    let mut at = |d: f64| {
        let mut pose = base.pose();
        let mut steer = steering.to_vec();
        match input {
            Input::X => pose.x += d,
            Input::Y => pose.y += d,
            Input::Yaw => pose.yaw += d,
            Input::Steer(i) => steer[i] += d,
        }
        unknowns(&reference.settle(terrain, pose, Some(base), &steer).unwrap())
    };
    let (plus, minus) = (at(h), at(-h));
    plus.iter()
        .zip(&minus)
        .map(|(p, m)| (p - m) / (2.0 * h))
        .collect()
}

/// Largest |finite difference − analytic| over the unknowns, relative to the largest analytic
/// derivative of that input (floored at 1e-3 so that a near-zero column is judged absolutely).
fn relative_error(fd: &[f64], exact: &[f64]) -> f64 {
    let scale = exact.iter().fold(1e-3_f64, |m, v| m.max(v.abs()));
    fd.iter()
        .zip(exact)
        .fold(0.0_f64, |m, (f, a)| m.max((f - a).abs()))
        / scale
}

const STEPS: [f64; 7] = [1e-2, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6];

/// For each pose and input: the error of the central differences over [`STEPS`]; asserts the
/// best is ≤ `bound` and returns the error curves (per input, the worst over the poses).
#[allow(clippy::too_many_arguments)]
fn check<S: Suspension + Clone, T: Terrain>(
    suspension: S,
    model: ContactModel,
    terrain: &T,
    poses: &[PlanarPose],
    steering: &[f64],
    steered: &[usize],
    steps: &[f64],
    bound: f64,
) -> Vec<(String, Vec<f64>)> {
    let mut settler = Settler::new(suspension.clone(), model, SettleOptions::default()).unwrap();
    let mut reference = Settler::new(suspension, model, exact()).unwrap();
    let inputs: Vec<Input> = [Input::X, Input::Y, Input::Yaw]
        .into_iter()
        .chain(steered.iter().map(|&i| Input::Steer(i)))
        .collect();
    let mut curves: Vec<(String, Vec<f64>)> = inputs
        .iter()
        .map(|i| (format!("{i:?}"), vec![0.0; steps.len()]))
        .collect();
    for pose in poses {
        // The sensitivity of the default settle's answer, the differences of exact settles.
        let c = settler.settle(terrain, *pose, None, steering).unwrap();
        let s = settler.sensitivity(terrain, &c, steering).unwrap();
        assert!(s.max_residual <= 1e-9, "residual {:e}", s.max_residual);
        let base = reference
            .settle(terrain, *pose, Some(&c), steering)
            .unwrap();
        for (input, (_, curve)) in inputs.iter().zip(curves.iter_mut()) {
            let d = match input {
                Input::X => s.x,
                Input::Y => s.y,
                Input::Yaw => s.yaw,
                Input::Steer(i) => s.steering()[*i],
            };
            let a = analytic(&d);
            let errors: Vec<f64> = steps
                .iter()
                .map(|&h| {
                    relative_error(
                        &central(&mut reference, terrain, &base, steering, *input, h),
                        &a,
                    )
                })
                .collect();
            let best = errors.iter().copied().fold(f64::INFINITY, f64::min);
            assert!(
                best <= bound,
                "{model:?} {input:?} at {pose:?}: best relative error {best:e} (by step: {errors:?}); analytic {a:?}"
            );
            for (w, e) in curve.iter_mut().zip(errors) {
                *w = w.max(e);
            }
        }
    }
    curves
}

fn print_study(label: &str, steps: &[f64], curves: &[(String, Vec<f64>)]) {
    eprintln!("{label}: relative error of central differences by step h = {steps:?}");
    for (input, curve) in curves {
        let text: Vec<String> = curve.iter().map(|e| format!("{e:.1e}")).collect();
        eprintln!("  d/d{input:<9} {}", text.join("  "));
    }
}

fn oracle_poses() -> Vec<PlanarPose> {
    vec![
        PlanarPose {
            x: 0.3,
            y: -0.4,
            yaw: 0.8,
        },
        PlanarPose {
            x: -1.1,
            y: 0.9,
            yaw: -2.4,
        },
        PlanarPose {
            x: 1.2,
            y: 1.0,
            yaw: 2.9,
        },
    ]
}

#[test]
fn rocky7_sensitivity_matches_finite_differences_of_settles_on_the_two_wave_terrain() {
    let terrain = Waves::oracle();
    let steering = [0.3, 0.0, 0.0, -0.2, 0.0, 0.0];
    for model in [ContactModel::Disc, ContactModel::Vertical] {
        let curves = check(
            RockerBogie::rocky7(),
            model,
            &terrain,
            &oracle_poses(),
            &steering,
            &[0, 3],
            &STEPS,
            1e-6,
        );
        print_study(&format!("Rocky 7, {model:?}, two waves"), &STEPS, &curves);
    }
}

#[test]
fn rocky7_sensitivity_matches_finite_differences_on_a_crater_wall() {
    let crater = Crater::new(0.0, 0.0, 4.5, 1.5, 0.4, 1.0).unwrap();
    let poses = [
        PlanarPose {
            x: 3.0,
            y: 0.5,
            yaw: 0.3,
        },
        PlanarPose {
            x: -1.5,
            y: 2.8,
            yaw: 2.0,
        },
        PlanarPose {
            x: 4.4,
            y: -0.6,
            yaw: -1.2,
        },
    ];
    for model in [ContactModel::Disc, ContactModel::Vertical] {
        let curves = check(
            RockerBogie::rocky7(),
            model,
            &crater,
            &poses,
            &[],
            &[],
            &STEPS,
            1e-6,
        );
        print_study(&format!("Rocky 7, {model:?}, crater"), &STEPS, &curves);
    }
}

fn tricycle() -> RigidChassis {
    RigidChassis::new(&[
        ("front", Vector3::new(0.45, 0.0, -0.05), 0.12),
        ("left", Vector3::new(-0.3, 0.3, 0.0), 0.1),
        ("right", Vector3::new(-0.3, -0.3, 0.0), 0.1),
    ])
    .unwrap()
}

#[test]
fn rigid_chassis_sensitivity_matches_finite_differences_with_a_steered_wheel() {
    let terrain = Waves::oracle();
    let steering = [0.4, 0.0, 0.0];
    for model in [ContactModel::Disc, ContactModel::Vertical] {
        let curves = check(
            tricycle(),
            model,
            &terrain,
            &oracle_poses(),
            &steering,
            &[0],
            &STEPS,
            1e-6,
        );
        print_study(
            &format!("rigid tricycle, {model:?}, two waves"),
            &STEPS,
            &curves,
        );
    }
}

#[test]
fn vertical_contact_does_not_depend_on_steering() {
    let terrain = Waves::oracle();
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Vertical,
        SettleOptions::default(),
    )
    .unwrap();
    let steering = [0.3, 0.0, 0.0, -0.2, 0.0, 0.0];
    let c = settler
        .settle(&terrain, oracle_poses()[0], None, &steering)
        .unwrap();
    let s = settler.sensitivity(&terrain, &c, &steering).unwrap();
    assert_eq!(s.steering().len(), 6);
    for d in s.steering() {
        assert!(d.unknowns().all(|v| v == 0.0));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]
    #[test]
    fn rocky7_disc_sensitivity_matches_finite_differences_on_random_terrains(
        seed in 0u64..10_000,
        x in -2.0..2.0_f64,
        y in -2.0..2.0_f64,
        yaw in -3.1..3.1_f64,
    ) {
        let terrain = Waves::random(seed);
        let pose = PlanarPose { x, y, yaw };
        check(
            RockerBogie::rocky7(),
            ContactModel::Disc,
            &terrain,
            &[pose],
            &[],
            &[],
            &[1e-3, 1e-4, 1e-5],
            1e-6,
        );
    }
}

#[test]
fn a_hand_made_configuration_gets_its_contacts_found_and_the_same_sensitivity() {
    // Configuration::from_state carries no contacts (and the default pose, the origin): the
    // sensitivity finds its contacts on the terrain first.
    let terrain = Waves::oracle();
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let c = settler
        .settle_cold(&terrain, PlanarPose::default())
        .unwrap();
    let stored = settler.sensitivity(&terrain, &c, &[]).unwrap();
    let hand_made = Configuration::from_state(c.z, c.roll, c.pitch, c.joints()).unwrap();
    assert!(hand_made.contacts().is_empty());
    let found = settler.sensitivity(&terrain, &hand_made, &[]).unwrap();
    assert!(found.max_residual <= 1e-9);
    for (a, b) in [
        (stored.x, found.x),
        (stored.y, found.y),
        (stored.yaw, found.yaw),
    ] {
        for (u, v) in a.unknowns().zip(b.unknowns()) {
            assert!((u - v).abs() < 1e-8, "{u} vs {v}");
        }
    }
}
