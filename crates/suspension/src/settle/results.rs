//! The public results of the settler besides [`Configuration`]: the unknowns, one evaluation
//! of the contact system, and the sensitivities.

use nalgebra::{SMatrix, SVector};

use super::MAX_UNKNOWNS;
use crate::suspension::Suspension;
use crate::{Configuration, MAX_JOINTS, MAX_WHEELS, WheelContact};

/// The solver's unknowns: reference point altitude, attitude and suspension coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuspensionState {
    /// Altitude of the reference point, world frame, m.
    pub z: f64,
    /// Roll, rad (+ = left side up).
    pub roll: f64,
    /// Pitch, rad (+ = nose down).
    pub pitch: f64,
    /// Suspension coordinates ([`Suspension::coordinate_count`] used; the rest zero).
    pub coordinates: [f64; MAX_JOINTS],
}

impl SuspensionState {
    /// The state of a configuration (its joints mapped to coordinates by `suspension`).
    pub fn from_configuration<S: Suspension + ?Sized>(
        configuration: &Configuration,
        suspension: &S,
    ) -> Self {
        let mut joints = [0.0; MAX_JOINTS];
        for (j, v) in joints.iter_mut().zip(configuration.joints()) {
            *j = *v;
        }
        Self {
            z: configuration.z,
            roll: configuration.roll,
            pitch: configuration.pitch,
            coordinates: suspension.coordinates_from_joints(&joints),
        }
    }

    /// The first NaN or infinite unknown (z, roll, pitch, then the coordinates), if any.
    pub(super) fn non_finite(&self) -> Option<f64> {
        [self.z, self.roll, self.pitch]
            .into_iter()
            .chain(self.coordinates)
            .find(|v| !v.is_finite())
    }
}

/// Contact residuals and their analytic Jacobian at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Contact residual of each wheel (rows `0..wheel_count`), m.
    pub residuals_m: SVector<f64, MAX_WHEELS>,
    /// ∂residual_i/∂unknown_j; columns are z (m), roll, pitch (rad), then the coordinates.
    pub jacobian: SMatrix<f64, MAX_WHEELS, MAX_UNKNOWNS>,
    /// Each wheel's contact (world frame).
    pub contacts: [WheelContact; MAX_WHEELS],
    /// Rim angle of each contact, rad (disc model; 0 for vertical).
    pub contact_angles_rad: [f64; MAX_WHEELS],
    /// Number of residuals (wheels).
    pub rows: usize,
    /// Number of unknowns (3 + coordinates).
    pub cols: usize,
}

pub(super) const EMPTY_EVALUATION: Evaluation = Evaluation {
    residuals_m: SVector::<f64, MAX_WHEELS>::from_array_storage(nalgebra::ArrayStorage(
        [[0.0; MAX_WHEELS]; 1],
    )),
    jacobian: SMatrix::<f64, MAX_WHEELS, MAX_UNKNOWNS>::from_array_storage(nalgebra::ArrayStorage(
        [[0.0; MAX_WHEELS]; MAX_UNKNOWNS],
    )),
    contacts: [WheelContact::NONE; MAX_WHEELS],
    contact_angles_rad: [0.0; MAX_WHEELS],
    rows: 0,
    cols: 0,
};

/// Derivatives of the settled unknowns with respect to one input (a pose component or one
/// wheel's steering angle), at a converged configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateDerivative {
    /// ∂z, m per unit of the input (m for x and y, rad for yaw and steering).
    pub z: f64,
    /// ∂roll, rad per unit of the input.
    pub roll: f64,
    /// ∂pitch, rad per unit of the input.
    pub pitch: f64,
    pub(super) coordinates: [f64; MAX_JOINTS],
    pub(super) joints: [f64; MAX_JOINTS],
    pub(super) coordinate_count: usize,
    pub(super) joint_count: usize,
}

impl StateDerivative {
    pub(super) const ZERO: StateDerivative = StateDerivative {
        z: 0.0,
        roll: 0.0,
        pitch: 0.0,
        coordinates: [0.0; MAX_JOINTS],
        joints: [0.0; MAX_JOINTS],
        coordinate_count: 0,
        joint_count: 0,
    };

    /// ∂ of the suspension coordinates (the solver's unknowns after z, roll, pitch), in the
    /// suspension's coordinate order, per unit of the input.
    pub fn coordinates(&self) -> &[f64] {
        &self.coordinates[..self.coordinate_count]
    }

    /// ∂ of the reported joint angles ([`Configuration::joints`] order), rad per unit of the
    /// input.
    pub fn joints(&self) -> &[f64] {
        &self.joints[..self.joint_count]
    }

    /// ∂ of the solver's unknowns `(z, roll, pitch, coordinates…)` in that order.
    pub fn unknowns(&self) -> impl Iterator<Item = f64> + '_ {
        [self.z, self.roll, self.pitch]
            .into_iter()
            .chain(self.coordinates().iter().copied())
    }
}

/// How a settled configuration moves with its pose and steering angles: the implicit function
/// theorem on the converged contact system `e(u, pose, δ) = 0`,
/// `du/dpose = −(∂e/∂u)⁻¹ ∂e/∂pose` (see [`Settler::sensitivity`](super::Settler::sensitivity)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivity {
    /// ∂/∂x (world x of the reference point), per m.
    pub x: StateDerivative,
    /// ∂/∂y (world y of the reference point), per m.
    pub y: StateDerivative,
    /// ∂/∂yaw, per rad.
    pub yaw: StateDerivative,
    /// Largest |contact residual| at the configuration the derivatives were taken at, m.
    pub max_residual: f64,
    pub(super) steering: [StateDerivative; MAX_WHEELS],
    pub(super) wheel_count: usize,
}

impl Sensitivity {
    /// ∂/∂δ_i for each wheel's steering angle δ_i ([`Suspension::wheel_names`] order), per
    /// rad. Zero for every wheel with the vertical contact model (its contact point stays a
    /// radius below the wheel centre, which steering does not move).
    pub fn steering(&self) -> &[StateDerivative] {
        &self.steering[..self.wheel_count]
    }
}
