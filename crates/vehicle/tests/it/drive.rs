//! Which wheels drive: an undriven wheel rolls freely and imposes nothing on the body velocity;
//! the files are validated (a driven wheel at all, one per side for skid steering, no free
//! steered wheel).

use std::path::Path;

use roughtraj_actuator::{ActuationModel, Attitude, BodyVelocity, WheelMotion};
use roughtraj_vehicle::{Format, VehicleModel, from_text, preset};

/// A rigid four-wheel skid-steer cart: front wheels at y = ±0.2 m, rear wheels at ±0.3 m;
/// `drive` is the `[actuators]` drive pipeline, `front` the front wheels' extra keys.
fn skid_cart(front: &str, rear: &str, drive: &str) -> String {
    format!(
        r#"
name = "cart"
[suspension]
kind = "rigid"
wheel_radius_m = 0.1
wheels = [
    {{ name = "lf", centre_m = [0.3, 0.2, 0.0]{front} }},
    {{ name = "rf", centre_m = [0.3, -0.2, 0.0]{front} }},
    {{ name = "lr", centre_m = [-0.3, 0.3, 0.0]{rear} }},
    {{ name = "rr", centre_m = [-0.3, -0.3, 0.0]{rear} }},
]
[steering]
kind = "skid"
[actuators]
drive = {drive}
[body]
mass_kg = 20.0
com_m = [0.0, 0.0, 0.1]
"#
    )
}

fn build(text: &str) -> Result<VehicleModel, String> {
    from_text(text, Format::Toml, Path::new("cart.toml")).map_err(|e| e.to_string())
}

#[test]
fn wheels_drive_by_default_and_the_presets_drive_every_wheel() {
    let cart = build(&skid_cart("", "", "[]")).unwrap();
    assert!(cart.wheels.iter().all(|w| w.driven));
    assert!(cart.layout().wheels().iter().all(|w| w.driven));
    for name in ["rocky7", "osr", "curiosity", "husky"] {
        let v = preset(name).unwrap();
        assert!(v.wheels.iter().all(|w| w.driven), "{name}");
    }
    // an explicit all-driven flag list changes nothing
    let rocky = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../vehicles/rocky7.toml"),
    )
    .unwrap();
    let flagged = rocky.replacen(
        "[suspension]\n",
        "[suspension]\ndriven = [true, true, true, true, true, true]\n",
        1,
    );
    assert_ne!(flagged, rocky);
    let a = build(&rocky).unwrap();
    let b = build(&flagged).unwrap();
    assert_eq!(a.layout().wheels(), b.layout().wheels());
}

#[test]
fn skid_steer_yaw_comes_from_the_driven_wheels_track() {
    // Drives saturated at ±0.62 m/s: at v = 0.5 m/s, ω = 0.5 rad/s each wheel's demand is
    // v ∓ ω·|y|; the outer rear wheel (0.65) is clipped, the outer front one (0.6) is not.
    // With only the rear wheels driven (track 0.6 m), ω = (s_rr − s_lr) / 0.6 and
    // v = (s_lr + s_rr) / 2 exactly; with the front wheels driven too, least squares over all
    // four gives another answer.
    let drive = r#"[{ kind = "saturation", min = -0.62, max = 0.62 }]"#;
    let command = BodyVelocity::new(0.5, 0.5);
    let achieved = |text: &str| {
        let v = build(text).unwrap();
        let mut act = v.actuation.clone();
        act.reset(BodyVelocity::new(0.0, 0.0)).unwrap();
        act.step(0.01, command, Attitude::default()).unwrap()
    };
    let rear_only = achieved(&skid_cart(", driven = false", "", drive));
    let (s_lr, s_rr) = (0.5 - 0.5 * 0.3, (0.5_f64 + 0.5 * 0.3).min(0.62));
    assert!(
        (rear_only.omega - (s_rr - s_lr) / 0.6).abs() < 1e-12,
        "{rear_only:?}"
    );
    assert!(
        (rear_only.v - 0.5 * (s_lr + s_rr)).abs() < 1e-12,
        "{rear_only:?}"
    );
    let all = achieved(&skid_cart("", "", drive));
    assert!(
        (all.omega - rear_only.omega).abs() > 1e-3,
        "{all:?} vs {rear_only:?}"
    );
    // front only: track 0.4 m, s = 0.5 ∓ 0.1 = 0.4, 0.6 (unclipped): the command exactly
    let front_only = achieved(&skid_cart("", ", driven = false", drive));
    assert!(
        (front_only.omega - (0.6 - 0.4) / 0.4).abs() < 1e-12,
        "{front_only:?}"
    );
    assert!((front_only.omega - rear_only.omega).abs() > 1e-3);
}

#[test]
fn an_undriven_wheels_motion_does_not_enter_the_inverse_rate_kinematics() {
    let cart = build(&skid_cart(", driven = false", "", "[]")).unwrap();
    let layout = cart.layout();
    let motions = |front: f64| {
        [
            WheelMotion {
                speed_mps: front,
                steer_rad: 0.0,
            },
            WheelMotion {
                speed_mps: -front,
                steer_rad: 0.0,
            },
            WheelMotion {
                speed_mps: 0.4,
                steer_rad: 0.0,
            },
            WheelMotion {
                speed_mps: 0.7,
                steer_rad: 0.0,
            },
        ]
    };
    let a = layout.inverse(&motions(0.0)).unwrap();
    let b = layout.inverse(&motions(123.0)).unwrap();
    assert_eq!(a, b);
    assert!((a.velocity.v - 0.55).abs() < 1e-12 && (a.velocity.omega - 0.5).abs() < 1e-12);
    assert!(a.residual_mps < 1e-12);
}

#[test]
fn drive_rules_are_checked_with_clear_messages() {
    let none = build(&skid_cart(", driven = false", ", driven = false", "[]")).unwrap_err();
    assert!(none.contains("no wheel drives"), "{none}");
    let one_side = skid_cart("", "", "[]")
        .replace(
            "{ name = \"lf\", centre_m = [0.3, 0.2, 0.0] }",
            "{ name = \"lf\", centre_m = [0.3, 0.2, 0.0], driven = false }",
        )
        .replace(
            "{ name = \"lr\", centre_m = [-0.3, 0.3, 0.0] }",
            "{ name = \"lr\", centre_m = [-0.3, 0.3, 0.0], driven = false }",
        );
    let e = build(&one_side).unwrap_err();
    assert!(
        e.contains("a driven wheel on each side: none on the left"),
        "{e}"
    );
    // a rear-drive rocker-bogie whose steered front wheels roll freely: not modelled
    let rocky = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../vehicles/rocky7.toml"),
    )
    .unwrap()
    .replacen(
        "[suspension]\n",
        "[suspension]\ndriven = [false, true, true, true, true, true]\n",
        1,
    );
    let e = build(&rocky).unwrap_err();
    assert!(e.contains("wheel lf steers but does not drive"), "{e}");
    assert!(e.contains("`suspension.driven`"), "{e}");
    // undriven middle wheels are fine
    let middle = rocky.replace(
        "driven = [false, true, true, true, true, true]",
        "driven = [true, false, true, true, false, true]",
    );
    let v = build(&middle).unwrap();
    let flags: Vec<bool> = v.wheels.iter().map(|w| w.driven).collect();
    assert_eq!(flags, [true, false, true, true, false, true]);
}
