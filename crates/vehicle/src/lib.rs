//! roughtraj-vehicle: vehicle description files — a rover's suspension geometry, steering and
//! drive, actuators, body and hazard limits in TOML or JSON — validated and built into the
//! models the planner runs: the suspension ([`roughtraj_suspension::Suspension`]), the rate
//! kinematics and actuation ([`roughtraj_actuator::Actuation`]), the body
//! ([`roughtraj_suspension::hazard::BodyGeometry`]) and the limits
//! ([`roughtraj_suspension::hazard::HazardLimits`]). The shipped presets (`rocky7`, `osr`,
//! `curiosity`, `husky`) are files in the repository's `vehicles/` directory, embedded here.
//!
//! # The model
//! Body frame: x forward, y left, z up, origin at the reference point a pose names. A
//! `rocker_bogie` suspension has a rocker per side pivoting on the body about +y and a bogie
//! pivoting on each rocker; a differential makes rocker_left = +ρ, rocker_right = −ρ. A `rigid`
//! chassis has 3 to 8 wheels fixed to the body. The rate kinematics place each wheel at its
//! centre's (x, y) at zero joint angles (derived from the suspension, not typed twice) and, with
//! the body velocity (v, ω) having no lateral component at the reference point, demand
//!
//! ```text
//! wheel i moves at (v − ω·yᵢ, ω·xᵢ);  a steered wheel points along it: δᵢ = atan2(ω·xᵢ, v − ω·yᵢ)
//! ```
//!
//! * **explicit** steering: every steered wheel has its own actuator and follows δᵢ;
//! * **Ackermann**: the same δᵢ for two front wheels at x = L, y = ±w when the fixed axle passes
//!   through the reference point (checked): with R = v/ω, δ = atan(L / (R ∓ w));
//! * **skid**: no wheel steers; each side's wheels roll at v − ω·yᵢ with yᵢ scaled by the
//!   track multiplier m, so ω = (v_right − v_left) / (m·track) (ROS diff_drive_controller's
//!   `wheel_separation_multiplier`; m > 1 accounts for the wheels' lateral skid).
//!
//! Actuators: without an `[actuators]` table the model is ideal (the achieved velocity is the
//! command); with one, each wheel's drive and each steering angle follow their pipelines of
//! stages (lag, delay, rate limit, saturation), the steering limits wrapped around the steering
//! pipeline, and slip scales the wheel speeds. docs/vehicles.md documents every field.
//!
//! # Example
//! ```
//! use roughtraj_vehicle::{Format, from_text, preset};
//!
//! // A preset: its models are those of the file in vehicles/.
//! let rocky7 = preset("rocky7").unwrap();
//! assert_eq!(rocky7.suspension.wheel_names(), ["lf", "lm", "lr", "rf", "rm", "rr"]);
//! assert!(rocky7.wheels[0].steered && !rocky7.wheels[1].steered);
//!
//! // A file of your own: a three-wheeled rigid cart whose front wheel steers.
//! let text = r#"
//! name = "cart"
//! [suspension]
//! kind = "rigid"
//! wheel_radius_m = 0.1
//! wheels = [
//!     { name = "front", centre_m = [0.5, 0.0, 0.0] },
//!     { name = "left", centre_m = [0.0, 0.2, 0.0] },
//!     { name = "right", centre_m = [0.0, -0.2, 0.0] },
//! ]
//! [steering]
//! kind = "explicit"
//! steered = ["front"]
//! [body]
//! mass_kg = 5.0
//! com_m = [0.2, 0.0, 0.05]
//! "#;
//! let cart = from_text(text, Format::Toml, std::path::Path::new("cart.toml")).unwrap();
//! assert_eq!(cart.layout().wheels()[0].x_m, 0.5);
//!
//! // Mistakes are reported with the file, the line and the field.
//! let bad = text.replace("[0.2, 0.0, 0.05]", "[0.9, 0.0, 0.05]");
//! let err = from_text(&bad, Format::Toml, std::path::Path::new("cart.toml")).unwrap_err();
//! assert!(err.to_string().starts_with("cart.toml:16: `body.com_m`"), "{err}");
//! ```

mod build;
mod error;
mod front_bogie;
mod load;
pub mod presets;
mod spec;

pub use build::{
    ACKERMANN_AXLE_TOLERANCE_M, LAYOUT_TOLERANCE_M, MAX_NAME_LEN, SteeringKind, VehicleModel,
    WheelInfo,
};
pub use error::{Issue, VehicleError};
pub use front_bogie::FrontBogie;
pub use load::{
    Format, MAX_FILE_BYTES, from_path, from_text, locate, preset, preset_origin, toml_line,
};
pub use spec::{
    ActuatorsSpec, BogiePosition, Differential, LayoutSpec, RigidSpec, RigidWheelSpec,
    RockerBogieSpec, SideSpec, SkidSpec, SteeredWheels, SteeringSpec, SuspensionSpec, VehicleFile,
};
