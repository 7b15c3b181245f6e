//! Serde-friendly settings (scenario files) and their validation into models.

use crate::{
    Actuation, ActuatorError, Delay, Dynamics, FirstOrderLag, Hold, RateLimit, Saturation, Slip,
    SlipTable, Stage, Wheel, WheelLayout,
};
use serde::{Deserialize, Serialize};

/// Default smallest time step a delay line is sized for (s).
pub const DEFAULT_MIN_DT_S: f64 = 1e-3;

fn default_min_dt_s() -> f64 {
    DEFAULT_MIN_DT_S
}

/// One stage of an actuator pipeline, as written in a settings file (`kind = "lag"`, …).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum StageSpec {
    /// Output = command.
    Ideal,
    /// First-order lag with time constant `tau_s` (s, > 0).
    Lag {
        /// Time constant (s).
        tau_s: f64,
        /// How the command is interpolated within a step (default `cubic`: the commands are
        /// smooth functions of time, and the cubic through the last four commands converges
        /// to the continuous lag at fourth order, with no bound on the step from τ; `linear`
        /// and `quadratic` are second and third order, `zero` the held-command
        /// discretisation, first order).
        #[serde(default = "default_hold")]
        hold: Hold,
    },
    /// Transport delay of `delay_s` (s, ≥ 0) for steps of at least `min_dt_s` (s; default 1 ms).
    Delay {
        /// Delay (s).
        delay_s: f64,
        /// Smallest step the delay line must support (s).
        #[serde(default = "default_min_dt_s")]
        min_dt_s: f64,
    },
    /// Rate and acceleration limits (units/s, units/s²); omitted = unlimited.
    RateLimit {
        /// Largest rate of change (units/s).
        #[serde(default)]
        max_rate: Option<f64>,
        /// Largest change of rate per second (units/s²).
        #[serde(default)]
        max_accel: Option<f64>,
    },
    /// Clamp to [min, max]; an omitted bound is unlimited.
    Saturation {
        /// Lower bound.
        #[serde(default)]
        min: Option<f64>,
        /// Upper bound.
        #[serde(default)]
        max: Option<f64>,
    },
}

/// The hold of a lag stage when a file names none.
fn default_hold() -> Hold {
    Hold::Cubic
}

impl StageSpec {
    /// Validate into a [`Stage`].
    ///
    /// # Errors
    /// The corresponding constructor's error.
    pub fn build(&self) -> Result<Stage, ActuatorError> {
        Ok(match *self {
            Self::Ideal => Stage::Ideal(crate::Ideal::new()),
            Self::Lag { tau_s, hold } => Stage::Lag(FirstOrderLag::new(tau_s)?.with_hold(hold)),
            Self::Delay { delay_s, min_dt_s } => Stage::Delay(Delay::new(delay_s, min_dt_s)?),
            Self::RateLimit {
                max_rate,
                max_accel,
            } => Stage::RateLimit(RateLimit::new(
                max_rate.unwrap_or(f64::INFINITY),
                max_accel.unwrap_or(f64::INFINITY),
            )?),
            Self::Saturation { min, max } => Stage::Saturation(Saturation::new(
                min.unwrap_or(f64::NEG_INFINITY),
                max.unwrap_or(f64::INFINITY),
            )?),
        })
    }
}

/// An actuator pipeline: stages applied in order, command entering the first. Empty = ideal.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct DynamicsSpec {
    /// The stages, command end first.
    pub stages: Vec<StageSpec>,
}

impl DynamicsSpec {
    /// Validate into [`Dynamics`].
    ///
    /// # Errors
    /// The first invalid stage's error.
    pub fn build(&self) -> Result<Dynamics, ActuatorError> {
        let stages = self
            .stages
            .iter()
            .map(StageSpec::build)
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Dynamics::new(stages))
    }
}

/// A slip model, as written in a settings file (`kind = "slope"`, …).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SlipSpec {
    /// No slip.
    #[default]
    None,
    /// Constant slip fraction in [0, 1).
    Constant {
        /// Slip fraction.
        fraction: f64,
    },
    /// s(α) = k·10⁻³·|α_deg|ⁿ + c, α the slope angle in degrees.
    Slope {
        /// Gain k.
        k: f64,
        /// Exponent n (≥ 0).
        n: f64,
        /// Offset c.
        c: f64,
    },
    /// Slip interpolated in a table of slope angles (rad, increasing) and slip fractions.
    Table {
        /// Slope angles (rad, ≥ 0, strictly increasing).
        slope_rad: Vec<f64>,
        /// Slip fraction at each slope angle.
        slip: Vec<f64>,
    },
}

impl SlipSpec {
    /// Validate into [`Slip`].
    ///
    /// # Errors
    /// [`ActuatorError::InvalidSlip`].
    pub fn build(&self) -> Result<Slip, ActuatorError> {
        match self {
            Self::None => Ok(Slip::None),
            Self::Constant { fraction } => Slip::constant(*fraction),
            Self::Slope { k, n, c } => Slip::slope(*k, *n, *c),
            Self::Table { slope_rad, slip } => Ok(Slip::Table(SlipTable::new(
                slope_rad.clone(),
                slip.clone(),
            )?)),
        }
    }
}

/// A whole actuation model for any vehicle: wheels, drive and steering pipelines, slip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuationSpec {
    /// Wheels in layout order.
    pub wheels: Vec<Wheel>,
    /// Drive-speed pipeline of every wheel (default ideal).
    #[serde(default)]
    pub drive: DynamicsSpec,
    /// Steering-angle pipeline of every steered wheel (default ideal).
    #[serde(default)]
    pub steer: DynamicsSpec,
    /// Slip model (default none).
    #[serde(default)]
    pub slip: SlipSpec,
}

impl ActuationSpec {
    /// Validate into an [`Actuation`] model at rest.
    ///
    /// # Errors
    /// Layout, stage or slip errors.
    pub fn build(&self) -> Result<Actuation, ActuatorError> {
        let layout = WheelLayout::new(self.wheels.clone())?;
        Ok(Actuation::new(
            layout,
            self.drive.build()?,
            self.steer.build()?,
            self.slip.build()?,
        ))
    }
}

/// Rocky 7 actuator settings (typical values by default; all fields optional in files).
///
/// Drive: delay then first-order lag on every wheel's speed. Steering (front wheels): delay,
/// then the ±limit on the commanded angle, then a first-order lag (so the angle never leaves
/// the limit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Rocky7Actuation {
    /// Drive-speed lag time constant (s); 0 = no lag. Default 0.1 s.
    pub drive_tau_s: f64,
    /// Steering lag time constant (s); 0 = no lag. Default 0.2 s.
    pub steer_tau_s: f64,
    /// Steering angle limit (rad, > 0); ≥ π/2 means no limit (demanded angles lie in
    /// (−π/2, π/2]). Default 60° = π/3.
    pub steer_limit_rad: f64,
    /// Transport delay on every actuator (s, ≥ 0). Default 0.
    pub delay_s: f64,
    /// How the lags interpolate their commands within a step (default `cubic`, for smooth
    /// commands; `zero` for piecewise-constant ones). See [`Hold`].
    pub lag_hold: Hold,
    /// Smallest time step the delay lines must support (s). Default 1 ms.
    pub min_dt_s: f64,
    /// Slip model. Default none.
    pub slip: SlipSpec,
}

impl Default for Rocky7Actuation {
    fn default() -> Self {
        Self {
            drive_tau_s: 0.1,
            steer_tau_s: 0.2,
            steer_limit_rad: std::f64::consts::FRAC_PI_3,
            delay_s: 0.0,
            lag_hold: default_hold(),
            min_dt_s: DEFAULT_MIN_DT_S,
            slip: SlipSpec::None,
        }
    }
}

impl Rocky7Actuation {
    /// The general [`ActuationSpec`] these settings stand for.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidSteeringLimit`] for a limit ≤ 0 or NaN; a negative or NaN time
    /// constant or delay is reported when the spec is built.
    pub fn spec(&self) -> Result<ActuationSpec, ActuatorError> {
        if self.steer_limit_rad.is_nan() || self.steer_limit_rad <= 0.0 {
            return Err(ActuatorError::InvalidSteeringLimit {
                limit_rad: self.steer_limit_rad,
            });
        }
        let delay = (self.delay_s != 0.0).then_some(StageSpec::Delay {
            delay_s: self.delay_s,
            min_dt_s: self.min_dt_s,
        });
        let lag = |tau_s: f64| {
            (tau_s != 0.0).then_some(StageSpec::Lag {
                tau_s,
                hold: self.lag_hold,
            })
        };
        let limit =
            (self.steer_limit_rad < std::f64::consts::FRAC_PI_2).then_some(StageSpec::Saturation {
                min: Some(-self.steer_limit_rad),
                max: Some(self.steer_limit_rad),
            });
        let drive = [delay.clone(), lag(self.drive_tau_s)]
            .into_iter()
            .flatten()
            .collect();
        let steer = [delay, limit, lag(self.steer_tau_s)]
            .into_iter()
            .flatten()
            .collect();
        Ok(ActuationSpec {
            wheels: WheelLayout::rocky7().wheels().to_vec(),
            drive: DynamicsSpec { stages: drive },
            steer: DynamicsSpec { stages: steer },
            slip: self.slip.clone(),
        })
    }
}

impl Actuation {
    /// The Rocky 7 model from `settings` (see [`Rocky7Actuation`]), at rest.
    ///
    /// # Errors
    /// Any invalid setting, as a typed error.
    pub fn rocky7(settings: &Rocky7Actuation) -> Result<Self, ActuatorError> {
        settings.spec()?.build()
    }

    /// The model described by `spec`, at rest (same as [`ActuationSpec::build`]).
    ///
    /// # Errors
    /// Layout, stage or slip errors.
    pub fn from_spec(spec: &ActuationSpec) -> Result<Self, ActuatorError> {
        spec.build()
    }
}
