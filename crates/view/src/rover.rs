//! The vehicle the view draws: a rocker-bogie (its kinematic chain, either bogie position) or a
//! rigid chassis (wheels fixed to the body), with the body's collision boxes.

use roughtraj_suspension::hazard::CollisionBox;
use roughtraj_suspension::{RockerBogie, RockerBogieGeometry};
use serde::Serialize;

use crate::ViewError;

/// One wheel of a rigid chassis, body frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidWheel {
    /// The suspension's wheel name (the CSV's `<name>_x` contact columns).
    pub name: String,
    /// Centre, body frame, m.
    pub centre_m: [f64; 3],
    /// Radius, m.
    pub radius_m: f64,
}

/// The suspension the view draws.
#[derive(Debug, Clone, PartialEq)]
pub enum RoverShape {
    /// A rocker per side (rotated by `rocker_left` / `rocker_right`) carrying one wheel and a
    /// bogie (rotated by `bogie_left` / `bogie_right`) with two.
    RockerBogie {
        /// The geometry in [`RockerBogie`]'s own terms (its "front wheel" is the rocker's).
        geometry: Box<RockerBogieGeometry>,
        /// The bogie is ahead of the rocker pivot (JPL's Open Source Rover): the rocker's wheel
        /// is then the rear one and the bogie's carry the front and middle names.
        bogie_front: bool,
    },
    /// Wheels fixed to the body (no joints): 3 to 8 of them.
    Rigid {
        /// The wheels, in the suspension's order.
        wheels: Vec<RigidWheel>,
    },
}

/// The vehicle drawn: its suspension, wheel width and body.
#[derive(Debug, Clone, PartialEq)]
pub struct Rover {
    /// The vehicle's name (shown in the status line).
    pub name: String,
    /// The suspension.
    pub shape: RoverShape,
    /// Width of the wheels, m (None: 0.9 of the radius).
    pub wheel_width_m: Option<f64>,
    /// The body's collision boxes, body frame (drawn as the body; none: a schematic box between
    /// the wheels).
    pub body_boxes: Vec<CollisionBox>,
}

impl Rover {
    /// Rocky 7 as `RockerBogieGeometry::rocky7`, with its body box
    /// (`BodyGeometry::rocky7`).
    pub fn rocky7() -> Self {
        Self {
            name: "rocky7".to_string(),
            shape: RoverShape::RockerBogie {
                geometry: Box::new(RockerBogieGeometry::rocky7()),
                bogie_front: false,
            },
            wheel_width_m: None,
            body_boxes: roughtraj_suspension::hazard::BodyGeometry::rocky7().collision_boxes,
        }
    }

    /// Checks the geometry (finite, positive sizes).
    pub(crate) fn validate(&self) -> Result<(), ViewError> {
        match &self.shape {
            RoverShape::RockerBogie { geometry, .. } => {
                RockerBogie::new(**geometry)?;
            }
            RoverShape::Rigid { wheels } => {
                if wheels.is_empty() {
                    return Err(ViewError::InvalidOption {
                        field: "rover",
                        reason: "a rigid chassis needs at least one wheel",
                    });
                }
                for w in wheels {
                    for v in w.centre_m {
                        crate::page::finite("a wheel centre", v)?;
                    }
                    positive("a wheel radius (or it is not positive)", w.radius_m)?;
                }
            }
        }
        if let Some(w) = self.wheel_width_m {
            positive("the wheel width (or it is not positive)", w)?;
        }
        for b in &self.body_boxes {
            for v in b.centre_m {
                crate::page::finite("a body box centre", v)?;
            }
            for v in b.half_extents_m {
                positive("a body box half extent (or it is not positive)", v)?;
            }
        }
        Ok(())
    }

    /// The page's description of the rover.
    pub(crate) fn data(&self) -> RoverData<'_> {
        let (kind, geometry, wheel_names, wheels, radius) = match &self.shape {
            RoverShape::RockerBogie {
                geometry,
                bogie_front,
            } => {
                // Per side: the rocker's wheel, the bogie's first and second wheel
                // (`front_wheel_m`, `middle_wheel_m`, `rear_wheel_m`) — named front to back.
                let order = if *bogie_front {
                    ["r", "f", "m"]
                } else {
                    ["f", "m", "r"]
                };
                (
                    "rocker_bogie",
                    Some(&**geometry),
                    Some(order),
                    None,
                    geometry.wheel_radius_m,
                )
            }
            RoverShape::Rigid { wheels } => (
                "rigid",
                None,
                None,
                Some(wheels.as_slice()),
                wheels.iter().map(|w| w.radius_m).fold(0.0, f64::max),
            ),
        };
        RoverData {
            kind,
            name: &self.name,
            geometry,
            wheel_order: wheel_names,
            wheels,
            wheel_width_m: self.wheel_width_m.unwrap_or(0.9 * radius),
            body_boxes: &self.body_boxes,
        }
    }
}

fn positive(what: &'static str, v: f64) -> Result<f64, ViewError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(ViewError::NonFinite { what, value: v })
    }
}

/// The rover as the page reads it.
#[derive(Debug, Serialize)]
pub(crate) struct RoverData<'a> {
    kind: &'static str,
    name: &'a str,
    /// Rocker-bogie geometry.
    #[serde(skip_serializing_if = "Option::is_none")]
    geometry: Option<&'a RockerBogieGeometry>,
    /// Rocker-bogie: the name suffixes of the rocker's wheel and the bogie's two wheels.
    #[serde(skip_serializing_if = "Option::is_none")]
    wheel_order: Option<[&'static str; 3]>,
    /// Rigid chassis: its wheels.
    #[serde(skip_serializing_if = "Option::is_none")]
    wheels: Option<&'a [RigidWheel]>,
    wheel_width_m: f64,
    body_boxes: &'a [CollisionBox],
}
