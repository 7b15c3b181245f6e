//! The vehicle's body as hazards see it (mass, centre of mass, collision boxes) and the limits
//! that turn hazard measures into violations.
//!
//! These are data types only: the vehicle description (a vehicle file's `[body]` and
//! `[limits]` tables) fills them, and the hazard evaluation along a trajectory reads them.

use crate::error::GeometryError;

/// An axis-aligned box in the body frame (x forward, y left, z up; metres), e.g. the chassis
/// underside, for the belly clearance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionBox {
    /// Centre of the box, body frame, m.
    pub centre_m: [f64; 3],
    /// Half of the box's extent along the body's x, y and z axes, m (each > 0).
    pub half_extents_m: [f64; 3],
}

/// The rigid body carried by the suspension: its mass, centre of mass and collision boxes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyGeometry {
    /// Total mass, kg (> 0).
    pub mass_kg: f64,
    /// Centre of mass, body frame, m.
    pub com_m: [f64; 3],
    /// Collision boxes of the chassis (at least one for a belly clearance).
    #[serde(default)]
    pub collision_boxes: Vec<CollisionBox>,
}

impl BodyGeometry {
    /// Rocky 7: 14 kg (11 kg body and six 0.5 kg wheels, `shared/reference/rocky7.md`). The
    /// centre of mass and the chassis box are *assumptions* (no source gives them): the centre
    /// of mass midway between the rocker pivots and the reference point, over the middle of the
    /// wheelbase, (0.12, 0, 0.05); one box 0.40 × 0.30 × 0.10 m whose underside is 0.09 m above
    /// the reference point (0.175 m above flat ground).
    pub fn rocky7() -> Self {
        Self {
            mass_kg: 14.0,
            com_m: [0.12, 0.0, 0.05],
            collision_boxes: vec![CollisionBox {
                centre_m: [0.12, 0.0, 0.14],
                half_extents_m: [0.20, 0.15, 0.05],
            }],
        }
    }

    /// Checks that every number is finite, the mass positive and every half extent positive.
    ///
    /// # Errors
    /// [`GeometryError::NonFinite`] or [`GeometryError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), GeometryError> {
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(GeometryError::Invalid {
                field: "body.mass_kg",
                reason: "must be a positive number of kilograms",
            });
        }
        if !self.com_m.iter().all(|v| v.is_finite()) {
            return Err(GeometryError::NonFinite { what: "body.com_m" });
        }
        for b in &self.collision_boxes {
            if !b.centre_m.iter().all(|v| v.is_finite()) {
                return Err(GeometryError::NonFinite {
                    what: "body.collision_boxes.centre_m",
                });
            }
            if !b.half_extents_m.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(GeometryError::Invalid {
                    field: "body.collision_boxes.half_extents_m",
                    reason: "every half extent must be a positive number of metres",
                });
            }
        }
        Ok(())
    }
}

/// Limits that make a hazard measure a violation; `None` means "not limited".
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HazardLimits {
    /// Largest allowed |roll|, rad.
    pub max_roll_rad: Option<f64>,
    /// Largest allowed |pitch|, rad.
    pub max_pitch_rad: Option<f64>,
    /// Smallest allowed tip-over stability margin (the force-angle measure, rad).
    pub min_stability_margin_rad: Option<f64>,
    /// Smallest allowed belly clearance (collision boxes to terrain), m.
    pub min_clearance_m: Option<f64>,
    /// Smallest allowed distance of any suspension joint from its limit, rad.
    pub min_joint_margin_rad: Option<f64>,
}

impl HazardLimits {
    /// Checks that every given limit is finite and non-negative.
    ///
    /// # Errors
    /// [`GeometryError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), GeometryError> {
        for (field, value) in [
            ("limits.max_roll_rad", self.max_roll_rad),
            ("limits.max_pitch_rad", self.max_pitch_rad),
            (
                "limits.min_stability_margin_rad",
                self.min_stability_margin_rad,
            ),
            ("limits.min_clearance_m", self.min_clearance_m),
            ("limits.min_joint_margin_rad", self.min_joint_margin_rad),
        ] {
            if let Some(v) = value
                && !(v.is_finite() && v >= 0.0)
            {
                return Err(GeometryError::Invalid {
                    field,
                    reason: "must be a finite, non-negative number",
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rocky7_body_is_valid_and_bad_values_are_named() {
        BodyGeometry::rocky7().validate().unwrap();
        let mut body = BodyGeometry::rocky7();
        body.mass_kg = -1.0;
        assert!(body.validate().unwrap_err().to_string().contains("mass_kg"));
        let mut body = BodyGeometry::rocky7();
        body.collision_boxes[0].half_extents_m[2] = 0.0;
        assert!(
            body.validate()
                .unwrap_err()
                .to_string()
                .contains("half_extents")
        );
        let limits = HazardLimits {
            max_roll_rad: Some(f64::NAN),
            ..HazardLimits::default()
        };
        assert!(
            limits
                .validate()
                .unwrap_err()
                .to_string()
                .contains("max_roll")
        );
        HazardLimits::default().validate().unwrap();
    }
}
