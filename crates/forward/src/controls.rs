//! Control primitives: closed-form command profiles with a parameter vector the inverse solver
//! can read and perturb.

use roughtraj_actuator::BodyVelocity;

use crate::ForwardError;

/// Highest polynomial degree supported for either command profile.
pub const MAX_DEGREE: usize = 7;

/// Largest number of free parameters a [`PolynomialControls`] can have
/// (ω coefficients, v coefficients, and the duration).
pub const MAX_PARAMS: usize = 2 * MAX_DEGREE + 1;

/// A command profile over a finite duration, with a vector of named free parameters.
///
/// Commands are evaluated in closed form at any time in `[0, duration]`. The parameter vector is
/// what the inverse solver perturbs; the quantities fixed by the start state (ω0, v0) are not in
/// it.
pub trait Controls: Clone + Send + Sync + std::fmt::Debug {
    /// Duration t_f of the profile, seconds.
    fn duration(&self) -> f64;
    /// Commanded body velocity (v m/s, ω rad/s) at time `t` seconds after the start.
    fn command(&self, t: f64) -> BodyVelocity;
    /// The free parameters, in the order of [`Controls::param_name`].
    fn params(&self) -> &[f64];
    /// Replaces the free parameters. Errors when the length is wrong, a value is not finite, or
    /// the duration would not be positive.
    fn set_params(&mut self, params: &[f64]) -> Result<(), ForwardError>;
    /// Name of parameter `index` (e.g. `a`, `b`, `c`, `d`, `t_f`).
    fn param_name(&self, index: usize) -> String;
    /// Index of the duration parameter in [`Controls::params`], if the duration is free.
    fn duration_index(&self) -> Option<usize>;

    /// The partial derivatives ∂command(t)/∂p_j at a fixed time `t` for every free parameter
    /// (the duration's explicit effect only: the forward model adds the effect of the time
    /// grid stretching with it), into `out` (`out.len() ≥ params().len()`); false when the
    /// profile cannot give them (exact derivatives are then unavailable). False by default.
    fn command_partials(&self, t: f64, out: &mut [BodyVelocity]) -> bool {
        let _ = (t, out);
        false
    }

    /// The time derivative d command/dt at `t` (zero by default, which is right only for
    /// constant profiles: implement it with [`Controls::command_partials`]).
    fn command_rate(&self, t: f64) -> BodyVelocity {
        let _ = t;
        BodyVelocity::default()
    }
}

/// How the commanded speed v(t) is parameterised.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpeedProfile {
    /// v(t) = v0 + d₁ t + … + d_n tⁿ with free coefficients d₁…d_n (n = `degree`, 0 = constant).
    Polynomial {
        /// Degree n of the speed polynomial (0..=MAX_DEGREE).
        degree: usize,
    },
    /// v(t) = v0 + (v_f − v0)·t/t_f: the slope d is tied to a terminal speed, so it is not a free
    /// parameter (the paper's ideal-actuator case).
    TerminalSpeed {
        /// Terminal commanded speed v_f, m/s.
        v_f: f64,
    },
}

/// The paper's controls, generalised: ω(t) = ω0 + a t + b t² + c t³ + … (degree `omega_degree`)
/// and v(t) from a [`SpeedProfile`], over a free duration t_f.
///
/// The free parameter vector is `[ω₁ … ω_n, v₁ … v_m, t_f]`; for the paper's cubic ω and linear v
/// the names are `a, b, c, d, t_f` (or `a, b, c, t_f` with [`SpeedProfile::TerminalSpeed`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolynomialControls {
    omega0: f64,
    v0: f64,
    omega_degree: usize,
    speed: SpeedProfile,
    params: [f64; MAX_PARAMS],
    n_params: usize,
}

impl PolynomialControls {
    /// Controls starting at (v0 m/s, ω0 rad/s), with ω of degree `omega_degree` (≥ 0), the given
    /// speed profile, all free coefficients zero and the given duration (s, > 0).
    pub fn new(
        v0: f64,
        omega0: f64,
        omega_degree: usize,
        speed: SpeedProfile,
        duration: f64,
    ) -> Result<Self, ForwardError> {
        if !(v0.is_finite() && omega0.is_finite()) {
            return Err(ForwardError::NonFiniteParameter {
                name: "v0/omega0".to_string(),
            });
        }
        if omega_degree > MAX_DEGREE {
            return Err(ForwardError::DegreeTooHigh {
                degree: omega_degree,
                max: MAX_DEGREE,
            });
        }
        let v_free = match speed {
            SpeedProfile::Polynomial { degree } => {
                if degree > MAX_DEGREE {
                    return Err(ForwardError::DegreeTooHigh {
                        degree,
                        max: MAX_DEGREE,
                    });
                }
                degree
            }
            SpeedProfile::TerminalSpeed { v_f } => {
                if !v_f.is_finite() {
                    return Err(ForwardError::NonFiniteParameter {
                        name: "v_f".to_string(),
                    });
                }
                0
            }
        };
        check_duration(duration)?;
        let n_params = omega_degree + v_free + 1;
        let mut params = [0.0; MAX_PARAMS];
        params[n_params - 1] = duration;
        Ok(Self {
            omega0,
            v0,
            omega_degree,
            speed,
            params,
            n_params,
        })
    }

    /// The paper's primitive: ω = ω0 + a t + b t² + c t³, v = v0 + d t, duration t_f
    /// (free parameters a, b, c, d, t_f).
    pub fn cubic_linear(
        v0: f64,
        omega0: f64,
        [a, b, c, d]: [f64; 4],
        t_f: f64,
    ) -> Result<Self, ForwardError> {
        let mut controls = Self::new(v0, omega0, 3, SpeedProfile::Polynomial { degree: 1 }, t_f)?;
        controls.set_params(&[a, b, c, d, t_f])?;
        Ok(controls)
    }

    /// The paper's ideal-actuator primitive: ω cubic (a, b, c), v ramping linearly from v0 to
    /// v_f over t_f (free parameters a, b, c, t_f).
    pub fn cubic_to_speed(
        v0: f64,
        omega0: f64,
        v_f: f64,
        [a, b, c]: [f64; 3],
        t_f: f64,
    ) -> Result<Self, ForwardError> {
        let mut controls = Self::new(v0, omega0, 3, SpeedProfile::TerminalSpeed { v_f }, t_f)?;
        controls.set_params(&[a, b, c, t_f])?;
        Ok(controls)
    }

    /// Initial commanded speed v0, m/s.
    pub fn v0(&self) -> f64 {
        self.v0
    }

    /// Initial commanded yaw rate ω0, rad/s.
    pub fn omega0(&self) -> f64 {
        self.omega0
    }

    /// Degree of the ω polynomial.
    pub fn omega_degree(&self) -> usize {
        self.omega_degree
    }

    /// The speed profile.
    pub fn speed_profile(&self) -> SpeedProfile {
        self.speed
    }

    /// ω polynomial coefficients ω₁…ω_n (rad/s^(k+1)), without ω0.
    pub fn omega_coefficients(&self) -> &[f64] {
        &self.params[..self.omega_degree]
    }

    /// Free speed coefficients v₁…v_m (empty for [`SpeedProfile::TerminalSpeed`]).
    pub fn speed_coefficients(&self) -> &[f64] {
        &self.params[self.omega_degree..self.n_params - 1]
    }

    /// The same controls with another speed profile: free speed coefficients are dropped or
    /// zero-filled; for a `TerminalSpeed → Polynomial{1}` switch the tied slope becomes the free
    /// `d`, so the commands are unchanged.
    pub fn with_speed_profile(&self, speed: SpeedProfile) -> Result<Self, ForwardError> {
        let mut out = Self::new(
            self.v0,
            self.omega0,
            self.omega_degree,
            speed,
            self.duration(),
        )?;
        let mut p = [0.0; MAX_PARAMS];
        p[..self.omega_degree].copy_from_slice(self.omega_coefficients());
        let n_out = out.n_params;
        match (self.speed, speed) {
            (SpeedProfile::TerminalSpeed { v_f }, SpeedProfile::Polynomial { degree })
                if degree >= 1 =>
            {
                p[self.omega_degree] = (v_f - self.v0) / self.duration();
            }
            (SpeedProfile::Polynomial { .. }, SpeedProfile::Polynomial { degree }) => {
                let src = self.speed_coefficients();
                for (k, value) in src.iter().take(degree).enumerate() {
                    p[self.omega_degree + k] = *value;
                }
            }
            _ => {}
        }
        p[n_out - 1] = self.duration();
        out.set_params(&p[..n_out])?;
        Ok(out)
    }
}

fn check_duration(duration: f64) -> Result<(), ForwardError> {
    if !duration.is_finite() || duration <= 0.0 {
        return Err(ForwardError::InvalidDuration { duration });
    }
    Ok(())
}

/// Horner evaluation of c0 + t·(c1 + t·(c2 + …)) with c0 given separately.
#[inline]
fn horner(c0: f64, coefficients: &[f64], t: f64) -> f64 {
    let mut acc = 0.0;
    for &c in coefficients.iter().rev() {
        acc = acc * t + c;
    }
    c0 + acc * t
}

impl Controls for PolynomialControls {
    #[inline]
    fn duration(&self) -> f64 {
        self.params[self.n_params - 1]
    }

    #[inline]
    fn command(&self, t: f64) -> BodyVelocity {
        let omega = horner(self.omega0, self.omega_coefficients(), t);
        let v = match self.speed {
            SpeedProfile::Polynomial { .. } => horner(self.v0, self.speed_coefficients(), t),
            SpeedProfile::TerminalSpeed { v_f } => self.v0 + (v_f - self.v0) * t / self.duration(),
        };
        BodyVelocity { v, omega }
    }

    fn params(&self) -> &[f64] {
        &self.params[..self.n_params]
    }

    fn set_params(&mut self, params: &[f64]) -> Result<(), ForwardError> {
        if params.len() != self.n_params {
            return Err(ForwardError::ParameterCount {
                expected: self.n_params,
                got: params.len(),
            });
        }
        for (i, p) in params.iter().enumerate() {
            if !p.is_finite() {
                return Err(ForwardError::NonFiniteParameter {
                    name: self.param_name(i),
                });
            }
        }
        check_duration(params[self.n_params - 1])?;
        self.params[..self.n_params].copy_from_slice(params);
        Ok(())
    }

    fn param_name(&self, index: usize) -> String {
        const OMEGA: [&str; 3] = ["a", "b", "c"];
        if index + 1 == self.n_params {
            return "t_f".to_string();
        }
        if index < self.omega_degree {
            return if self.omega_degree <= 3 {
                OMEGA[index].to_string()
            } else {
                format!("omega_{}", index + 1)
            };
        }
        let k = index - self.omega_degree;
        if self.speed_coefficients().len() == 1 {
            "d".to_string()
        } else {
            format!("v_{}", k + 1)
        }
    }

    fn duration_index(&self) -> Option<usize> {
        Some(self.n_params - 1)
    }

    fn command_partials(&self, t: f64, out: &mut [BodyVelocity]) -> bool {
        let n = self.n_params;
        let Some(out) = out.get_mut(..n) else {
            return false;
        };
        out.fill(BodyVelocity::default());
        // ω = ω0 + Σ a_k t^k (k = 1…): ∂ω/∂a_k = t^k; likewise v's coefficients.
        let mut power = t;
        for o in &mut out[..self.omega_degree] {
            o.omega = power;
            power *= t;
        }
        let mut power = t;
        for o in &mut out[self.omega_degree..n - 1] {
            o.v = power;
            power *= t;
        }
        if let SpeedProfile::TerminalSpeed { v_f } = self.speed {
            // v = v0 + (v_f − v0)·t/t_f.
            let t_f = self.duration();
            out[n - 1].v = -(v_f - self.v0) * t / (t_f * t_f);
        }
        true
    }

    fn command_rate(&self, t: f64) -> BodyVelocity {
        let derivative = |coefficients: &[f64]| {
            // d/dt Σ c_k t^k = Σ k c_k t^(k−1), by Horner.
            let mut acc = 0.0;
            for (k, &c) in coefficients.iter().enumerate().rev() {
                acc = acc * t + (k + 1) as f64 * c;
            }
            acc
        };
        let omega = derivative(self.omega_coefficients());
        let v = match self.speed {
            SpeedProfile::Polynomial { .. } => derivative(self.speed_coefficients()),
            SpeedProfile::TerminalSpeed { v_f } => (v_f - self.v0) / self.duration(),
        };
        BodyVelocity { v, omega }
    }
}
