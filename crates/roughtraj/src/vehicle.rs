//! Vehicles: a suspension, a contact model, an actuation model and simulation settings.

use std::path::Path;
use std::sync::Arc;

use roughtraj_actuator::{Actuation, ActuationSpec, ActuatorError, Rocky7Actuation};
use roughtraj_forward::SimOptions;
use roughtraj_suspension::hazard::{BodyGeometry, HazardLimits};
use roughtraj_suspension::{ContactModel, SettleOptions, Settler, Suspension};
use roughtraj_vehicle::{Format, VehicleError, VehicleModel};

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
    /// Suspension solver settings: valid by construction ([`settle_options`](Self::settle_options),
    /// [`set_settle_options`](Self::set_settle_options)), so [`settler`](Self::settler) cannot
    /// fail.
    settle: SettleOptions,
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
    /// JPL's Rocky 7 (the `rocky7` preset, `vehicles/rocky7.toml`) with ideal actuators and no
    /// slip (the paper's §6.1 set-up), disc contact, the default forward model (RK4, steps of
    /// at most 20 cm, half a grid cell, 0.4 of the shortest actuator time constant:
    /// `SimOptions::default`).
    pub fn rocky7() -> Self {
        // The embedded file is tested to build (and to equal the built-in geometry).
        Self::preset("rocky7").expect("invariant: the embedded rocky7 preset is valid")
    }

    /// Rocky 7 with the given actuator dynamics and slip.
    pub fn rocky7_with(actuation: &Rocky7Actuation) -> Result<Self, ActuatorError> {
        Self::rocky7().with_actuation(actuation)
    }

    /// A shipped preset (`rocky7`, `osr`, `curiosity`, `husky`: see docs/vehicles.md), with
    /// disc contact and the default settle and simulation settings.
    ///
    /// # Errors
    /// [`VehicleError::UnknownPreset`] naming the presets.
    pub fn preset(name: &str) -> Result<Self, VehicleError> {
        roughtraj_vehicle::preset(name).map(Self::from_model)
    }

    /// A vehicle file (`.toml` or `.json`, see docs/vehicles.md).
    ///
    /// # Errors
    /// The file cannot be read or parsed, or a value is invalid (file, line and field named).
    pub fn from_file(path: &Path) -> Result<Self, VehicleError> {
        roughtraj_vehicle::from_path(path).map(Self::from_model)
    }

    /// A vehicle description in `format` (`origin` names it in error messages).
    ///
    /// # Errors
    /// As [`Vehicle::from_file`].
    pub fn from_text(text: &str, format: Format, origin: &Path) -> Result<Self, VehicleError> {
        roughtraj_vehicle::from_text(text, format, origin).map(Self::from_model)
    }

    /// A built vehicle description, with disc contact and the default settle and simulation
    /// settings.
    pub fn from_model(model: VehicleModel) -> Self {
        Self {
            name: model.file.name,
            suspension: model.suspension,
            contact: ContactModel::Disc,
            settle: SettleOptions::default(),
            actuation: model.actuation,
            simulation: SimOptions::default(),
            body: model.file.body,
            limits: model.file.limits,
        }
    }

    /// The same vehicle with the actuator dynamics and slip of a scenario's
    /// `[vehicle.actuation]` table, on its own wheel layout (they replace the file's
    /// `[actuators]`, and its `steer_limit_rad` the file's steering limit).
    ///
    /// # Errors
    /// Any invalid setting, as a typed error.
    pub fn with_actuation(mut self, settings: &Rocky7Actuation) -> Result<Self, ActuatorError> {
        let spec = ActuationSpec {
            wheels: self.actuation.layout().wheels().to_vec(),
            ..settings.spec()?
        };
        self.actuation = spec.build()?;
        Ok(self)
    }

    /// The same vehicle with another contact model.
    pub fn with_contact(mut self, contact: ContactModel) -> Self {
        self.contact = contact;
        self
    }

    /// A suspension solver for this vehicle.
    ///
    /// The body's centre of mass is the settle's load point: it decides which wheel lifts when
    /// a joint reaches its stop or a rigid chassis rests on three of its wheels (a centre that
    /// is not finite, which the vehicle's validation reports, leaves the wheels' centroid).
    ///
    /// # Panics
    /// Never: the settle options are validated when they are set, and the suspension when the
    /// vehicle is built.
    pub fn settler(&self) -> Settler<SharedSuspension> {
        self.try_settler().expect(
            "invariant: a vehicle's settle options are validated when set (set_settle_options)",
        )
    }

    /// The suspension solver's settings.
    pub fn settle_options(&self) -> &SettleOptions {
        &self.settle
    }

    /// Replaces the suspension solver's settings, after checking them.
    ///
    /// # Errors
    /// [`SettleError::InvalidOptions`](roughtraj_suspension::SettleError::InvalidOptions)
    /// naming the bad field; the vehicle keeps its settings.
    pub fn set_settle_options(
        &mut self,
        options: SettleOptions,
    ) -> Result<(), roughtraj_suspension::SettleError> {
        options.validate()?;
        self.settle = options;
        Ok(())
    }

    /// [`settler`](Self::settler), with a settler the suspension solver refuses as an error.
    ///
    /// # Errors
    /// [`SettleError`](roughtraj_suspension::SettleError) from `Settler::new`.
    pub fn try_settler(
        &self,
    ) -> Result<Settler<SharedSuspension>, roughtraj_suspension::SettleError> {
        let mut settler = Settler::new(self.suspension.clone(), self.contact, self.settle)?;
        let [x, y, z] = self.body.com_m;
        let _ = settler.set_load_point_m(nalgebra::Vector3::new(x, y, z));
        Ok(settler)
    }
}

/// A vehicle description in TOML: `"...".parse::<Vehicle>()` or `Vehicle::from_str(text)`.
impl std::str::FromStr for Vehicle {
    type Err = VehicleError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Self::from_text(text, Format::Toml, Path::new("<vehicle text>"))
    }
}
