//! Slip models.

use roughtraj_actuator::{
    ActuatorError, Attitude, MAX_SLIP_FRACTION, Slip, SlipModel, SlipTable, clip_slip,
};

#[test]
fn slope_angle_is_the_tilt_of_body_z() {
    let deg = f64::to_radians;
    assert!((Attitude::new(0.0, deg(12.0)).slope_angle() - deg(12.0)).abs() < 1e-15);
    assert!((Attitude::new(deg(-20.0), 0.0).slope_angle() - deg(20.0)).abs() < 1e-15);
    // Combined: cos α = cos φ · cos θ (body z's world-z component).
    let (roll, pitch) = (deg(15.0), deg(-25.0));
    let alpha = Attitude::new(roll, pitch).slope_angle();
    assert!((alpha.cos() - roll.cos() * pitch.cos()).abs() < 1e-15);
    assert_eq!(Attitude::default().slope_angle(), 0.0);
}

#[test]
fn slope_angle_matches_the_tilt_of_body_z_at_any_attitude() {
    // Independent: the angle between body z = R·e_z and world z, by acos of their dot product
    // (well conditioned away from 0 and π, which the sweep avoids by its offsets).
    for i in 0..=120 {
        for j in 0..=120 {
            let roll = -3.0 + 6.0 * f64::from(i) / 120.0 + 1e-3;
            let pitch = -3.0 + 6.0 * f64::from(j) / 120.0 + 2e-3;
            let expected = (roll.cos() * pitch.cos()).clamp(-1.0, 1.0).acos();
            let alpha = Attitude::new(roll, pitch).slope_angle();
            assert!(
                (alpha - expected).abs() < 1e-9,
                "roll {roll}, pitch {pitch}: {alpha} vs {expected}"
            );
        }
    }
}

#[test]
fn parametric_slope_slip_follows_its_formula() {
    let slip = Slip::slope(1.0, 2.0, 0.1).unwrap();
    // 10° of pitch: 1e-3 · 10² + 0.1 = 0.2.
    let s = slip.slip_fraction(Attitude::new(0.0, 10f64.to_radians()));
    assert!((s - 0.2).abs() < 1e-12);
    assert!((slip.slip_fraction(Attitude::default()) - 0.1).abs() < 1e-15);
    // Uphill and downhill are treated alike (|α|).
    let up = slip.slip_fraction(Attitude::new(0.0, -0.3));
    let down = slip.slip_fraction(Attitude::new(0.0, 0.3));
    assert!((up - down).abs() < 1e-15);
}

#[test]
fn table_slip_interpolates_linearly_and_holds_beyond_the_ends() {
    let table = SlipTable::new(vec![0.0, 0.2, 0.4], vec![0.05, 0.15, 0.55]).unwrap();
    assert!((table.eval(0.1) - 0.10).abs() < 1e-15);
    assert!((table.eval(0.3) - 0.35).abs() < 1e-15);
    assert_eq!(table.eval(0.2), 0.15);
    assert_eq!(table.eval(1.0), 0.55);
    let slip = Slip::Table(table);
    assert!((slip.slip_fraction(Attitude::new(0.0, 0.1)) - 0.10).abs() < 1e-15);
}

#[test]
fn slip_is_clipped_to_zero_one() {
    assert_eq!(clip_slip(-0.2), 0.0);
    assert_eq!(clip_slip(3.0), MAX_SLIP_FRACTION);
    assert!(1.0 - clip_slip(f64::INFINITY) > 0.0);
    assert_eq!(clip_slip(0.4), 0.4);
}

#[test]
fn invalid_slip_parameters_are_typed_errors() {
    for s in [1.0, -0.1, f64::NAN] {
        assert!(matches!(
            Slip::constant(s),
            Err(ActuatorError::InvalidSlip { .. })
        ));
    }
    assert!(matches!(
        Slip::slope(1.0, -1.0, 0.1),
        Err(ActuatorError::InvalidSlip { .. })
    ));
    assert!(SlipTable::new(vec![0.0, 0.0], vec![0.1, 0.2]).is_err());
    assert!(SlipTable::new(vec![0.0], vec![0.1, 0.2]).is_err());
    assert!(SlipTable::new(vec![], vec![]).is_err());
    assert!(SlipTable::new(vec![-0.1, 0.2], vec![0.1, 0.2]).is_err());
    assert!(Slip::None.is_none() && !Slip::constant(0.3).unwrap().is_none());
}
