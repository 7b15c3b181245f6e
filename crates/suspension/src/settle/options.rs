//! The settle's options and their validation.

use crate::error::SettleError;

/// Solver options. Every field has a default (serde too: a table may give any subset of them);
/// [`SettleOptions::validate`] checks them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SettleOptions {
    /// Converged when every contact residual is at most this, m. Default 1e-9: Newton
    /// converges quadratically, so the step from a micrometre residual to this one costs one
    /// Jacobian solve and, with the contacts then moving by micrometres, no terrain sample (the
    /// last evaluation measures the clearances to the terrain's last sampled tangent planes,
    /// see `contact_tolerance_m`).
    pub tolerance_m: f64,
    /// Newton iterations allowed. Default 30.
    pub max_iterations: usize,
    /// Disc model: the rim search stops when its next move along the rim is at most this, m,
    /// and makes that last move on the terrain's last sampled tangent plane (exact on a plane;
    /// on a surface of curvature κ the clearance is off by about `κ·contact_tolerance_m²/2`,
    /// 5e-13 m at the default on a 1 m⁻¹ surface). Likewise, within one settle a contact point
    /// that moved at most this (horizontally) from the terrain's last sample under that wheel
    /// is measured against that sample's tangent plane without sampling again (both contact
    /// models; same bound). Default 1e-6.
    pub contact_tolerance_m: f64,
    /// Disc model: rim search steps allowed per wheel and evaluation. Default 40.
    pub max_contact_iterations: usize,
    /// Step halvings allowed in the line search. Default 12.
    pub max_step_halvings: usize,
    /// Whether the joint limits are physical stops. Default true: a joint that would pass its
    /// limit is locked there and a wheel lifts instead (the active set, see
    /// [`Settler::settle`](super::Settler::settle)). False: the limits are ignored (joints may end beyond them).
    pub check_joint_limits: bool,
}

impl SettleOptions {
    /// Checks the options: both tolerances positive and finite, at least one Newton and one
    /// rim-search iteration.
    ///
    /// # Errors
    /// [`SettleError::InvalidOptions`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SettleError> {
        let length = "give a positive finite length in metres";
        let count = "give at least 1";
        for (field, value, good, hint) in [
            (
                "tolerance_m",
                self.tolerance_m,
                self.tolerance_m > 0.0 && self.tolerance_m.is_finite(),
                length,
            ),
            (
                "max_iterations",
                self.max_iterations as f64,
                self.max_iterations >= 1,
                count,
            ),
            (
                "contact_tolerance_m",
                self.contact_tolerance_m,
                self.contact_tolerance_m > 0.0 && self.contact_tolerance_m.is_finite(),
                length,
            ),
            (
                "max_contact_iterations",
                self.max_contact_iterations as f64,
                self.max_contact_iterations >= 1,
                count,
            ),
        ] {
            if !good {
                return Err(SettleError::InvalidOptions { field, value, hint });
            }
        }
        Ok(())
    }
}

impl Default for SettleOptions {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-9,
            max_iterations: 30,
            contact_tolerance_m: 1e-6,
            max_contact_iterations: 40,
            max_step_halvings: 12,
            check_joint_limits: true,
        }
    }
}
