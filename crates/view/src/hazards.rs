//! The hazards along the animated trajectory, as the page colours the path and fills the
//! readout: one value per sample of each measure of docs/hazards.md.

use roughtraj_suspension::hazard::HazardLimits;
use serde::{Serialize, Serializer};

use crate::ViewError;

/// Each sample's hazard measures (the CSV's hazard columns: `stability_margin, clearance,
/// joint_margin, lifted_wheels, hazard_flags, <wheel>_gap`). Non-finite values are kept (a
/// margin of −∞ with fewer than two support points, a clearance of +∞ without collision boxes,
/// a joint margin of +∞ without joints, NaN for a sample without measures).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PathHazards {
    /// Tip-over stability margin (force-angle), rad.
    pub stability_margin_rad: Vec<f64>,
    /// Belly clearance, m.
    pub clearance_m: Vec<f64>,
    /// Least joint-limit margin, rad.
    pub joint_margin_rad: Vec<f64>,
    /// Number of lifted wheels.
    pub lifted_wheels: Vec<f64>,
    /// The violated limits' bits (roll 1, pitch 2, stability margin 4, clearance 8, joint
    /// margin 16); 0 when none.
    pub flags: Vec<u32>,
    /// Each wheel's gap above the terrain, m, per sample (in `wheel_names` order).
    pub wheel_gaps_m: Vec<Vec<f64>>,
    /// The wheels of `wheel_gaps_m` (the suspension's names).
    pub wheel_names: Vec<String>,
    /// A wheel whose gap exceeds this is lifted, m.
    pub lift_tolerance_m: f64,
    /// The vehicle's limits (shown in the legend).
    pub limits: HazardLimits,
}

/// The hazard flags' bits and their measures, in order.
pub const FLAG_BITS: [(u32, &str); 5] = [
    (1, "roll"),
    (2, "pitch"),
    (4, "stability margin"),
    (8, "clearance"),
    (16, "joint margin"),
];

impl PathHazards {
    /// Checks that every column has one value per sample (of `samples`).
    pub(crate) fn check(&self, samples: usize) -> Result<(), ViewError> {
        let lengths = [
            ("stability_margin_rad", self.stability_margin_rad.len()),
            ("clearance_m", self.clearance_m.len()),
            ("joint_margin_rad", self.joint_margin_rad.len()),
            ("lifted_wheels", self.lifted_wheels.len()),
            ("flags", self.flags.len()),
            ("wheel_gaps_m", self.wheel_gaps_m.len()),
        ];
        for (field, n) in lengths {
            if n != samples {
                return Err(ViewError::HazardColumns {
                    field,
                    len: n,
                    samples,
                });
            }
        }
        if let Some(row) = self
            .wheel_gaps_m
            .iter()
            .position(|g| g.len() != self.wheel_names.len())
        {
            return Err(ViewError::HazardColumns {
                field: "wheel_gaps_m (a row's wheel count)",
                len: self.wheel_gaps_m[row].len(),
                samples: self.wheel_names.len(),
            });
        }
        if !(self.lift_tolerance_m.is_finite() && self.lift_tolerance_m >= 0.0) {
            return Err(ViewError::NonFinite {
                what: "the lift tolerance (or it is negative)",
                value: self.lift_tolerance_m,
            });
        }
        Ok(())
    }
}

/// A number for the page: finite values as JSON numbers (exact round trip), the others as the
/// strings `"Infinity"`, `"-Infinity"`, `"NaN"` (JavaScript's `Number()` reads them back).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Num(pub f64);

impl Serialize for Num {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v = self.0;
        if v.is_finite() {
            s.serialize_f64(v)
        } else if v.is_nan() {
            s.serialize_str("NaN")
        } else if v > 0.0 {
            s.serialize_str("Infinity")
        } else {
            s.serialize_str("-Infinity")
        }
    }
}

fn nums(v: &[f64]) -> Vec<Num> {
    v.iter().copied().map(Num).collect()
}

/// The hazards as the page reads them.
#[derive(Debug, Serialize)]
pub(crate) struct HazardData<'a> {
    stability_margin: Vec<Num>,
    clearance: Vec<Num>,
    joint_margin: Vec<Num>,
    lifted_wheels: Vec<Num>,
    hazard_flags: &'a [u32],
    wheel_names: &'a [String],
    wheel_gaps: Vec<Vec<Num>>,
    lift_tolerance_m: f64,
    limits: &'a HazardLimits,
    flag_bits: [(u32, &'static str); 5],
}

impl<'a> HazardData<'a> {
    pub(crate) fn new(h: &'a PathHazards) -> Self {
        Self {
            stability_margin: nums(&h.stability_margin_rad),
            clearance: nums(&h.clearance_m),
            joint_margin: nums(&h.joint_margin_rad),
            lifted_wheels: nums(&h.lifted_wheels),
            hazard_flags: &h.flags,
            wheel_names: &h.wheel_names,
            wheel_gaps: h.wheel_gaps_m.iter().map(|g| nums(g)).collect(),
            lift_tolerance_m: h.lift_tolerance_m,
            limits: &h.limits,
            flag_bits: FLAG_BITS,
        }
    }
}
