//! Typed errors: invalid geometry, and why a settle failed.

use roughtraj_terrain::TerrainError;

use crate::Configuration;

/// An invalid suspension geometry.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A link offset or wheel centre is NaN or infinite.
    #[error("{what} is not finite; give every offset in metres as a finite number")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
    },
    /// A wheel radius is not a positive finite number.
    #[error("wheel {wheel}: radius {radius_m} m must be positive and finite")]
    BadRadius {
        /// Wheel name ("all" when one radius serves every wheel).
        wheel: &'static str,
        /// The radius given, m.
        radius_m: f64,
    },
    /// A joint limit has min > max (or is NaN).
    #[error("{joint} limit [{min_rad}, {max_rad}] rad is empty; give min_rad ≤ max_rad")]
    BadLimit {
        /// Which joint.
        joint: &'static str,
        /// Lower limit given, rad.
        min_rad: f64,
        /// Upper limit given, rad.
        max_rad: f64,
    },
    /// Too few or too many wheels.
    #[error("{count} wheels given; this suspension needs between {min} and {max}")]
    WheelCount {
        /// Wheels given.
        count: usize,
        /// Fewest allowed.
        min: usize,
        /// Most allowed.
        max: usize,
    },
    /// All wheel centres lie on one line seen from above: roll or pitch would be undetermined.
    #[error(
        "the wheel centres are collinear seen from above; place at least three wheels on a triangle"
    )]
    Collinear,
    /// A body or limit field has an invalid value.
    #[error("{field} {reason}")]
    Invalid {
        /// Which field (e.g. `body.mass_kg`).
        field: &'static str,
        /// What it must be.
        reason: &'static str,
    },
}

/// Why the solver stopped without meeting the tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum StopReason {
    /// The iteration budget ran out.
    MaxIterations,
    /// No step along the Newton direction reduced the residual (the configuration is a local
    /// minimum of the residual norm, or the terrain is not smooth enough there).
    LineSearchFailed,
    /// The contact Jacobian is singular (e.g. wheels that cannot move the residuals).
    SingularJacobian,
    /// The residual norm reached a local minimum that is not a solution (some wheel cannot
    /// reach the ground, e.g. a leg over a hole deeper than its travel).
    LocalMinimum,
    /// A residual or Jacobian entry became NaN or infinite.
    NonFinite,
}

/// Why a settle failed. Every variant says which input to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettleError {
    /// A wheel's contact search left the terrain's domain (or met a no-data cell).
    #[error("wheel {wheel} is off the terrain")]
    OffTerrain {
        /// The wheel's name.
        wheel: &'static str,
        /// The terrain's error.
        #[source]
        source: TerrainError,
    },
    /// A joint must pass its limit and no wheel can lift to let it stop there (no release of
    /// the active set meets the joint's bound with every gap opening): the rover cannot stand
    /// on this pose within its joint travel.
    #[error(
        "joint {joint} would be at {angle_rad:.6} rad, outside its limit [{min_rad}, {max_rad}] rad, and no wheel can lift to let it stop at the limit; the rover cannot stand on this pose (or disable SettleOptions::check_joint_limits)"
    )]
    JointLimit {
        /// The joint's name.
        joint: &'static str,
        /// Its angle in the solved configuration, rad.
        angle_rad: f64,
        /// Lower limit, rad.
        min_rad: f64,
        /// Upper limit, rad.
        max_rad: f64,
        /// The solved configuration (every wheel touching).
        configuration: Box<Configuration>,
    },
    /// The solver did not bring every contact residual under the tolerance.
    #[error(
        "settle did not converge ({reason:?}): best max |residual| {max_residual:.3e} m; seed it closer (e.g. the previous pose's configuration), raise max_iterations, or check that the terrain is smooth at the wheel scale"
    )]
    NotConverged {
        /// The configuration with the smallest max |residual| seen.
        best: Box<Configuration>,
        /// Its max |residual|, m.
        max_residual: f64,
        /// Why the solver stopped.
        reason: StopReason,
    },
    /// The active set (touching wheels, locked joints) kept changing: after
    /// [`crate::MAX_ACTIVE_SET_CHANGES`] changes (or with no change left that opens every gap) a
    /// wheel was still below the terrain or a joint past its limit.
    #[error(
        "the wheels touching and the joints at their limits did not settle after {changes} changes; the terrain is too rough at the wheel scale here (smooth it, or seed closer, e.g. with the previous pose's configuration)"
    )]
    ActiveSetNotSettled {
        /// Set changes made.
        changes: usize,
        /// The last configuration solved (its active set's equations met).
        best: Box<Configuration>,
    },
    /// The contact point search on one wheel's rim did not converge (terrain curvature larger
    /// than the wheel's, or a discontinuous gradient).
    #[error(
        "wheel {wheel}: rim contact search did not converge; the terrain is rougher than the wheel at this point (use the vertical contact model or a smoother map)"
    )]
    ContactSearchFailed {
        /// The wheel's name.
        wheel: &'static str,
    },
    /// An input (pose, steering angle, seed) or a terrain sample is NaN or infinite.
    #[error("{what} is not finite ({value}); pass finite numbers")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The steering slice has the wrong length.
    #[error(
        "{got} steering angles given for {wheels} wheels; give one per wheel or an empty slice"
    )]
    SteeringLength {
        /// Angles given.
        got: usize,
        /// Wheels of the suspension.
        wheels: usize,
    },
    /// The suspension does not fit the solver's fixed capacities or is under-determined.
    #[error("unusable suspension: {reason}")]
    InvalidSuspension {
        /// What is wrong and how to fix it.
        reason: &'static str,
    },
    /// The contact Jacobian is singular at the configuration whose sensitivity was asked for
    /// ([`crate::Settler::sensitivity`]): the settled unknowns do not depend smoothly on the pose
    /// there.
    #[error(
        "the contact Jacobian is singular at this configuration, so its sensitivity is undefined; settle it first (a converged configuration of this suspension on this terrain) or move the pose off the degenerate spot"
    )]
    SingularContactJacobian,
    /// A settle option is out of range.
    #[error("invalid SettleOptions::{field} = {value}; {hint}")]
    InvalidOptions {
        /// The option's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        hint: &'static str,
    },
}
