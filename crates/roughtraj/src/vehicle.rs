//! Vehicles: a suspension, a contact model, an actuation model and simulation settings.

use std::sync::Arc;

use roughtraj_actuator::{Actuation, ActuatorError, Rocky7Actuation};
use roughtraj_forward::SimOptions;
use roughtraj_suspension::hazard::{BodyGeometry, HazardLimits};
use roughtraj_suspension::{ContactModel, RockerBogie, SettleOptions, Settler, Suspension};

/// A shared, type-erased suspension (cheap to clone into per-thread solvers).
pub type SharedSuspension = Arc<dyn Suspension>;

/// A vehicle model: everything the forward model needs besides the terrain.
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// A short name ("rocky7").
    pub name: String,
    /// The suspension kinematics.
    pub suspension: SharedSuspension,
    /// How wheels touch the ground.
    pub contact: ContactModel,
    /// Suspension solver settings.
    pub settle: SettleOptions,
    /// Rate kinematics, actuator dynamics and slip.
    pub actuation: Actuation,
    /// Forward simulation settings (integrator, step sizes).
    pub simulation: SimOptions,
    /// Mass, centre of mass and collision boxes (for the hazard measures).
    pub body: BodyGeometry,
    /// Limits that make hazard measures violations.
    pub limits: HazardLimits,
}

impl Vehicle {
    /// JPL's Rocky 7 with ideal actuators and no slip (the paper's §6.1 set-up), disc contact,
    /// the default forward model (RK4, steps of at most 20 cm, half a grid cell, 0.4 of the
    /// shortest actuator time constant: `SimOptions::default`).
    pub fn rocky7() -> Self {
        Self {
            name: "rocky7".to_string(),
            suspension: Arc::new(RockerBogie::rocky7()),
            contact: ContactModel::Disc,
            settle: SettleOptions::default(),
            actuation: Actuation::rocky7_ideal(),
            simulation: SimOptions::default(),
            body: BodyGeometry::rocky7(),
            limits: HazardLimits::default(),
        }
    }

    /// Rocky 7 with the given actuator dynamics and slip.
    pub fn rocky7_with(actuation: &Rocky7Actuation) -> Result<Self, ActuatorError> {
        Ok(Self {
            actuation: Actuation::rocky7(actuation)?,
            ..Self::rocky7()
        })
    }

    /// The same vehicle with another contact model.
    pub fn with_contact(mut self, contact: ContactModel) -> Self {
        self.contact = contact;
        self
    }

    /// A suspension solver for this vehicle.
    pub fn settler(&self) -> Settler<SharedSuspension> {
        Settler::new(self.suspension.clone(), self.contact, self.settle)
    }
}
