use roughtraj_forward::{Controls, ForwardError, PolynomialControls, SpeedProfile};

#[test]
fn cubic_linear_commands_match_the_polynomials() {
    let c = PolynomialControls::cubic_linear(0.5, 0.1, [0.2, -0.03, 0.004, 0.25], 4.0).unwrap();
    for &t in &[0.0, 0.7, 2.0, 4.0] {
        let cmd = c.command(t);
        let omega = 0.1 + 0.2 * t - 0.03 * t * t + 0.004 * t * t * t;
        assert!((cmd.omega - omega).abs() < 1e-14, "omega at {t}");
        assert!((cmd.v - (0.5 + 0.25 * t)).abs() < 1e-14, "v at {t}");
    }
    let names: Vec<String> = (0..c.params().len()).map(|i| c.param_name(i)).collect();
    assert_eq!(names, ["a", "b", "c", "d", "t_f"]);
    assert_eq!(c.duration_index(), Some(4));
}

#[test]
fn terminal_speed_profile_ties_the_slope_to_v_f() {
    let c = PolynomialControls::cubic_to_speed(1.0, 0.0, 0.4, [0.1, 0.0, 0.0], 3.0).unwrap();
    assert_eq!(c.params().len(), 4);
    assert!((c.command(3.0).v - 0.4).abs() < 1e-15);
    assert!((c.command(1.5).v - 0.7).abs() < 1e-15);
    // switching to a free slope keeps the commands
    let free = c
        .with_speed_profile(SpeedProfile::Polynomial { degree: 1 })
        .unwrap();
    assert_eq!(free.params().len(), 5);
    for &t in &[0.0, 1.0, 2.9] {
        assert!((free.command(t).v - c.command(t).v).abs() < 1e-15);
        assert!((free.command(t).omega - c.command(t).omega).abs() < 1e-15);
    }
}

#[test]
fn higher_degree_parameters_are_named_and_evaluated() {
    let mut c =
        PolynomialControls::new(0.0, 0.0, 5, SpeedProfile::Polynomial { degree: 2 }, 1.0).unwrap();
    assert_eq!(c.params().len(), 8);
    c.set_params(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.5, 0.25, 2.0])
        .unwrap();
    let cmd = c.command(2.0);
    assert!((cmd.omega - (2.0 + 32.0)).abs() < 1e-12);
    assert!((cmd.v - (1.0 + 1.0)).abs() < 1e-12);
    assert_eq!(c.param_name(4), "omega_5");
    assert_eq!(c.param_name(6), "v_2");
    assert_eq!(c.param_name(7), "t_f");
}

#[test]
fn bad_parameters_are_typed_errors() {
    assert!(matches!(
        PolynomialControls::cubic_linear(1.0, 0.0, [0.0; 4], 0.0),
        Err(ForwardError::InvalidDuration { .. })
    ));
    assert!(matches!(
        PolynomialControls::cubic_linear(1.0, 0.0, [0.0; 4], -1.0),
        Err(ForwardError::InvalidDuration { .. })
    ));
    let mut c = PolynomialControls::cubic_linear(1.0, 0.0, [0.0; 4], 1.0).unwrap();
    assert!(matches!(
        c.set_params(&[f64::NAN, 0.0, 0.0, 0.0, 1.0]),
        Err(ForwardError::NonFiniteParameter { .. })
    ));
    assert!(matches!(
        c.set_params(&[0.0; 3]),
        Err(ForwardError::ParameterCount { .. })
    ));
    assert!(matches!(
        PolynomialControls::new(0.0, 0.0, 99, SpeedProfile::Polynomial { degree: 1 }, 1.0),
        Err(ForwardError::DegreeTooHigh { .. })
    ));
    // a failed set_params leaves the controls unchanged
    assert_eq!(c.params(), &[0.0, 0.0, 0.0, 0.0, 1.0]);
}
