//! The closed-form initial guess for the flat problem, from the goal geometry alone.
//!
//! The heading ψ(t) = ω0 t + a t²/2 + b t³/3 + c t⁴/4 of the cubic-ω primitive is linear in
//! (a, b, c). Three linear conditions fix them for a given duration T:
//! - the terminal heading ψ(T) = ψ_f,
//! - the terminal rate ω(T) = ω_f,
//! - the mean heading (1/T)∫ψ dt equals the chord angle β = atan2(y_f, x_f) — exact to first
//!   order in the heading's deviation from its mean, since (x_f + i y_f) = ∫ v e^{iψ} dt.
//!
//! The duration starts from Nagy & Kelly's arc-length heuristic
//! s ≈ d·(Δψ²/5 + 1) + 2|Δψ|/5 (d the chord length, Δψ the heading change) and is then refined by
//! a few fixed-point steps that rescale T until the predicted chord length (by Gauss–Legendre
//! quadrature of v e^{iψ}) equals d.

/// The guess: ω coefficients (a, b, c) and duration T, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatGuess {
    /// (a, b, c) of ω(t) = ω0 + a t + b t² + c t³.
    pub abc: [f64; 3],
    /// Duration, s.
    pub t_f: f64,
}

/// Nagy & Kelly's arc-length heuristic s ≈ d·(Δψ²/5 + 1) + 2|Δψ|/5, m.
pub fn arc_length_heuristic(distance: f64, heading_change: f64) -> f64 {
    distance * (heading_change * heading_change / 5.0 + 1.0) + 2.0 * heading_change.abs() / 5.0
}

/// Solves the 3×3 system for (a, b, c) at duration `t` (see the module docs).
fn coefficients(t: f64, omega0: f64, omega_f: f64, yaw_f: f64, chord_angle: f64) -> [f64; 3] {
    // rows: ψ(T), mean ψ, ω(T); unknowns a, b, c
    let m = [
        [t * t / 2.0, t.powi(3) / 3.0, t.powi(4) / 4.0],
        [t * t / 6.0, t.powi(3) / 12.0, t.powi(4) / 20.0],
        [t, t * t, t.powi(3)],
    ];
    let rhs = [
        yaw_f - omega0 * t,
        chord_angle - omega0 * t / 2.0,
        omega_f - omega0,
    ];
    solve3(m, rhs).unwrap_or([0.0; 3])
}

/// Cramer's rule for a 3×3 system (None when singular).
fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    if !d.is_finite() || d.abs() < 1e-300 {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut mk = m;
        for (row, bi) in mk.iter_mut().zip(b) {
            row[k] = bi;
        }
        *o = det(&mk) / d;
    }
    out.iter().all(|x| x.is_finite()).then_some(out)
}

/// Chord length ∫ v e^{iψ} dt predicted for coefficients `abc` over `t`, with v(t) linear from
/// v0 to v_f (16-point Gauss–Legendre on [0, t]).
fn predicted_chord(t: f64, v0: f64, v_f: f64, omega0: f64, abc: [f64; 3]) -> f64 {
    const NODES: [f64; 8] = [
        0.0950125098376374,
        0.2816035507792589,
        0.4580167776572274,
        0.6178762444026438,
        0.755404408355003,
        0.8656312023878318,
        0.9445750230732326,
        0.9894009349916499,
    ];
    const WEIGHTS: [f64; 8] = [
        0.1894506104550685,
        0.1826034150449236,
        0.1691565193950025,
        0.1495959888165767,
        0.1246289712555339,
        0.0951585116824928,
        0.0622535239386479,
        0.0271524594117541,
    ];
    let [a, b, c] = abc;
    let (mut sx, mut sy) = (0.0, 0.0);
    for (node, w) in NODES.iter().zip(WEIGHTS) {
        for s in [-node, *node] {
            let tau = 0.5 * t * (s + 1.0);
            let psi =
                omega0 * tau + a * tau * tau / 2.0 + b * tau.powi(3) / 3.0 + c * tau.powi(4) / 4.0;
            let v = v0 + (v_f - v0) * tau / t;
            sx += w * v * psi.cos();
            sy += w * v * psi.sin();
        }
    }
    0.5 * t * sx.hypot(sy)
}

/// The closed-form guess for a goal (x_f, y_f, ψ_f, ω_f) relative to the start, with the speed
/// ramping linearly from v0 to v_f.
///
/// Reverse motion (v0, v_f ≤ 0, not both 0) is the mirror of forward motion: with v = −v′ the
/// kinematics ẋ = v cos ψ, ẏ = v sin ψ, ψ̇ = ω become those of (−x, −y) driven forward at v′ with
/// the same heading and yaw rate, so the reverse guess is the forward guess for the goal
/// (−x_f, −y_f, ψ_f, ω_f) at speeds (−v0, −v_f), its ω coefficients and duration unchanged.
///
/// Returns None when the goal is at the start, when the speeds change sign (a cusp: v = 0
/// inside the trajectory, where the steering is undetermined; plan the legs separately), or when
/// the mean speed is zero.
pub fn flat_guess(
    x_f: f64,
    y_f: f64,
    yaw_f: f64,
    omega_f: f64,
    v0: f64,
    v_f: f64,
    omega0: f64,
) -> Option<FlatGuess> {
    if v0 * v_f < 0.0 {
        return None;
    }
    let v_mean = 0.5 * (v0 + v_f);
    if v_mean < -1e-6 {
        return flat_guess(-x_f, -y_f, yaw_f, omega_f, -v0, -v_f, omega0);
    }
    let d = x_f.hypot(y_f);
    if !(v_mean > 1e-6 && d.is_finite() && d > 0.0) {
        return None;
    }
    let beta = y_f.atan2(x_f);
    let s = arc_length_heuristic(d, yaw_f);
    let mut t = s / v_mean;
    let mut abc = coefficients(t, omega0, omega_f, yaw_f, beta);
    for _ in 0..6 {
        let chord = predicted_chord(t, v0, v_f, omega0, abc);
        if !(chord.is_finite() && chord > 1e-9) {
            break;
        }
        let t_new = (t * d / chord).clamp(0.5 * t, 2.0 * t);
        let converged = (t_new - t).abs() < 1e-6 * t;
        t = t_new;
        abc = coefficients(t, omega0, omega_f, yaw_f, beta);
        if converged {
            break;
        }
    }
    (t.is_finite() && t > 0.0).then_some(FlatGuess { abc, t_f: t })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_goal_gives_zero_curvature_and_distance_over_speed() {
        let g = flat_guess(5.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0).unwrap();
        assert!(g.abc.iter().all(|c| c.abs() < 1e-12));
        assert!((g.t_f - 5.0).abs() < 1e-9);
    }

    #[test]
    fn guess_meets_its_three_linear_conditions() {
        let (yaw_f, omega_f, omega0) = (1.0, 0.1, 0.05);
        let g = flat_guess(3.0, 5.0, yaw_f, omega_f, 1.0, 1.0, omega0).unwrap();
        let [a, b, c] = g.abc;
        let t = g.t_f;
        let psi = |t: f64| omega0 * t + a * t * t / 2.0 + b * t.powi(3) / 3.0 + c * t.powi(4) / 4.0;
        assert!((psi(t) - yaw_f).abs() < 1e-9);
        assert!((omega0 + a * t + b * t * t + c * t.powi(3) - omega_f).abs() < 1e-9);
        // mean heading by Simpson's rule vs the chord angle
        let n = 2000;
        let h = t / n as f64;
        let mut sum = psi(0.0) + psi(t);
        for i in 1..n {
            sum += psi(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        let mean = sum * h / 3.0 / t;
        assert!((mean - 5.0_f64.atan2(3.0)).abs() < 1e-9);
        // the predicted chord matches the goal distance
        let chord = predicted_chord(t, 1.0, 1.0, omega0, g.abc);
        assert!((chord - 34.0_f64.sqrt()).abs() < 1e-3, "chord {chord}");
    }

    #[test]
    fn no_guess_without_speed_or_across_a_cusp() {
        assert!(flat_guess(5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).is_none());
        assert!(flat_guess(0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0).is_none());
        assert!(flat_guess(5.0, 0.0, 0.0, 0.0, 1.0, -0.5, 0.0).is_none());
    }

    #[test]
    fn the_reverse_guess_is_the_mirrored_forward_one() {
        let forward = flat_guess(3.0, 1.5, 0.4, 0.0, 1.0, 0.8, 0.1).unwrap();
        let reverse = flat_guess(-3.0, -1.5, 0.4, 0.0, -1.0, -0.8, 0.1).unwrap();
        assert_eq!(forward, reverse);
    }
}
