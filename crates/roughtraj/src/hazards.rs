//! Hazards along a trajectory: every settled sample's measures (roll, pitch, tip-over stability
//! margin, belly clearance, joint-limit margins, lifted wheels), the worst of each and where,
//! and the violations of the vehicle's [`HazardLimits`] (first and worst sample).
//!
//! The per-sample measures are [`roughtraj_suspension::hazard::evaluate`]'s (docs/hazards.md
//! states the formulas); this module walks a [`Trajectory`] and summarises them.
//! [`Planner::plan_checked`](crate::Planner::plan_checked) applies `[solver] reject_hazards`.
//!
//! # Example
//! ```
//! use std::path::Path;
//! use roughtraj::hazards::HazardMeasure;
//! use roughtraj::suspension::hazard::HazardLimits;
//! use roughtraj::{PlanError, Planner, Scenario};
//!
//! let mut scenario = Scenario::crater_demo();
//! scenario.solver.reject_hazards = true;
//! // Rocky 7 has no limits: the plan is the plain one, with its hazards.
//! let mut planner = scenario.planner(Path::new(".")).unwrap();
//! let plan = planner.plan_checked(&scenario.request()).unwrap();
//! let pitch = plan.hazards.summary(HazardMeasure::Pitch).unwrap().worst.unwrap();
//! println!("largest |pitch| {:.3} rad at t = {:.2} s", pitch.value, pitch.t_s);
//! assert!(plan.hazards.violations.is_empty());
//! // At most 0.2 rad of pitch: the crater wall is too steep, and the plan is refused.
//! let mut vehicle = scenario.vehicle.build().unwrap();
//! vehicle.limits = HazardLimits { max_pitch_rad: Some(0.2), ..HazardLimits::default() };
//! let terrain = scenario.terrain.build(Path::new(".")).unwrap();
//! let mut strict = Planner::new(terrain, vehicle, scenario.solver.clone()).unwrap();
//! match strict.plan_checked(&scenario.request()) {
//!     Err(PlanError::HazardLimit(r)) => {
//!         assert_eq!(r.measure, HazardMeasure::Pitch);
//!         assert!(r.value > 0.2 && r.limit == 0.2);
//!         println!("refused: {r}");
//!     }
//!     other => panic!("expected a hazard rejection, got {other:?}"),
//! }
//! ```

use roughtraj_forward::Trajectory;
use roughtraj_inverse::Plan;
use roughtraj_suspension::Suspension;
use roughtraj_suspension::hazard::{
    self, BodyGeometry, HazardError, HazardLimits, HazardOptions, HazardSample,
};
use roughtraj_terrain::Terrain;

/// One hazard measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HazardMeasure {
    /// |roll|, rad; limited by `max_roll_rad`.
    Roll,
    /// |pitch|, rad; limited by `max_pitch_rad`.
    Pitch,
    /// Tip-over stability margin, rad; limited by `min_stability_margin_rad`.
    StabilityMargin,
    /// Belly clearance, m; limited by `min_clearance_m`.
    Clearance,
    /// Least joint-limit margin, rad; limited by `min_joint_margin_rad`.
    JointMargin,
    /// Number of lifted wheels (reported; no limit).
    LiftedWheels,
}

impl HazardMeasure {
    /// Every measure, in report order.
    pub const ALL: [HazardMeasure; 6] = [
        HazardMeasure::Roll,
        HazardMeasure::Pitch,
        HazardMeasure::StabilityMargin,
        HazardMeasure::Clearance,
        HazardMeasure::JointMargin,
        HazardMeasure::LiftedWheels,
    ];

    /// The measure's name in reports (`roll`, `stability_margin`, …).
    pub fn name(self) -> &'static str {
        match self {
            HazardMeasure::Roll => "roll",
            HazardMeasure::Pitch => "pitch",
            HazardMeasure::StabilityMargin => "stability_margin",
            HazardMeasure::Clearance => "clearance",
            HazardMeasure::JointMargin => "joint_margin",
            HazardMeasure::LiftedWheels => "lifted_wheels",
        }
    }

    /// The unit of its values.
    pub fn unit(self) -> &'static str {
        match self {
            HazardMeasure::Clearance => "m",
            HazardMeasure::LiftedWheels => "wheels",
            _ => "rad",
        }
    }

    /// Bit of the measure in a sample's violation flags (`hazard_flags` CSV column): roll 1,
    /// pitch 2, stability margin 4, clearance 8, joint margin 16 (lifted wheels have no limit).
    pub fn flag(self) -> u32 {
        match self {
            HazardMeasure::Roll => 1,
            HazardMeasure::Pitch => 2,
            HazardMeasure::StabilityMargin => 4,
            HazardMeasure::Clearance => 8,
            HazardMeasure::JointMargin => 16,
            HazardMeasure::LiftedWheels => 0,
        }
    }

    /// The vehicle's limit on this measure, if any.
    pub fn limit(self, limits: &HazardLimits) -> Option<f64> {
        match self {
            HazardMeasure::Roll => limits.max_roll_rad,
            HazardMeasure::Pitch => limits.max_pitch_rad,
            HazardMeasure::StabilityMargin => limits.min_stability_margin_rad,
            HazardMeasure::Clearance => limits.min_clearance_m,
            HazardMeasure::JointMargin => limits.min_joint_margin_rad,
            HazardMeasure::LiftedWheels => None,
        }
    }

    /// Whether larger values are worse (roll, pitch, lifted wheels) rather than smaller ones.
    pub fn larger_is_worse(self) -> bool {
        matches!(
            self,
            HazardMeasure::Roll | HazardMeasure::Pitch | HazardMeasure::LiftedWheels
        )
    }

    /// The measure's value in `sample` (roll and pitch as magnitudes).
    pub fn value(self, sample: &HazardSample) -> f64 {
        match self {
            HazardMeasure::Roll => sample.roll_rad.abs(),
            HazardMeasure::Pitch => sample.pitch_rad.abs(),
            HazardMeasure::StabilityMargin => sample.stability.angle_rad,
            HazardMeasure::Clearance => sample.clearance_m,
            HazardMeasure::JointMargin => sample.joint_margin_rad,
            HazardMeasure::LiftedWheels => sample.lifted_count() as f64,
        }
    }

    /// Whether `value` violates `limit` (beyond it; equal is allowed). NaN always violates.
    pub fn violates(self, value: f64, limit: f64) -> bool {
        value.is_nan()
            || if self.larger_is_worse() {
                value > limit
            } else {
                value < limit
            }
    }

    /// Whether `a` is worse than `b` (NaN is worse than any number).
    fn worse(self, a: f64, b: f64) -> bool {
        match (a.is_nan(), b.is_nan()) {
            (true, false) => true,
            (_, true) => false,
            _ if self.larger_is_worse() => a > b,
            _ => a < b,
        }
    }
}

impl std::fmt::Display for HazardMeasure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A measure's value at one trajectory sample, and where the sample is.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HazardPoint {
    /// Sample index in the trajectory (0 = the start).
    pub sample: usize,
    /// Time of the sample, s.
    pub t_s: f64,
    /// World x of the reference point, m.
    pub x_m: f64,
    /// World y of the reference point, m.
    pub y_m: f64,
    /// The measure's value there (unit of the measure; roll and pitch as magnitudes).
    pub value: f64,
}

/// The worst value of one measure along a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MeasureSummary {
    /// The measure.
    pub measure: HazardMeasure,
    /// Its unit.
    pub unit: &'static str,
    /// The worst sample (None when no sample has a settled configuration).
    pub worst: Option<HazardPoint>,
    /// The vehicle's limit on it, if any.
    pub limit: Option<f64>,
}

/// A limit the trajectory violates.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Violation {
    /// The measure.
    pub measure: HazardMeasure,
    /// The limit (a maximum for roll and pitch, a minimum otherwise).
    pub limit: f64,
    /// The first violating sample.
    pub first: HazardPoint,
    /// The worst violating sample.
    pub worst: HazardPoint,
    /// How many samples violate it.
    pub samples: usize,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (unit, bound) = (
            self.measure.unit(),
            if self.measure.larger_is_worse() {
                "max"
            } else {
                "min"
            },
        );
        write!(
            f,
            "{} {:.4} {unit} at sample {} (t {:.3} s, x {:.3} m, y {:.3} m), {bound} allowed {:.4} {unit}; first at sample {} (t {:.3} s), {} samples in all",
            self.measure,
            self.worst.value,
            self.worst.sample,
            self.worst.t_s,
            self.worst.x_m,
            self.worst.y_m,
            self.limit,
            self.first.sample,
            self.first.t_s,
            self.samples
        )
    }
}

/// The hazards of a whole trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct HazardReport {
    /// One entry per trajectory sample: its measures, or None for a sample without a settled
    /// configuration (flat-ground samples).
    pub samples: Vec<Option<HazardSample>>,
    /// The worst value of each measure ([`HazardMeasure::ALL`] order).
    pub worst: Vec<MeasureSummary>,
    /// The limits violated, in [`HazardMeasure::ALL`] order.
    pub violations: Vec<Violation>,
    /// The limits applied.
    pub limits: HazardLimits,
}

impl HazardReport {
    /// The summary of `measure`.
    pub fn summary(&self, measure: HazardMeasure) -> Option<&MeasureSummary> {
        self.worst.iter().find(|s| s.measure == measure)
    }

    /// Bit flags ([`HazardMeasure::flag`]) of the limits sample `index` violates (0 when none,
    /// or when the sample has no measures).
    pub fn flags(&self, index: usize) -> u32 {
        let Some(Some(s)) = self.samples.get(index) else {
            return 0;
        };
        HazardMeasure::ALL
            .iter()
            .filter(|m| {
                m.limit(&self.limits)
                    .is_some_and(|limit| m.violates(m.value(s), limit))
            })
            .fold(0, |acc, m| acc | m.flag())
    }

    /// The violation that happens first along the trajectory (the earliest first sample; ties
    /// in [`HazardMeasure::ALL`] order).
    pub fn first_violation(&self) -> Option<&Violation> {
        self.violations.iter().min_by_key(|v| v.first.sample)
    }
}

/// Evaluates the hazards of every settled sample of `trajectory` (simulated with `suspension`
/// on `terrain`) for the vehicle body `body`, and summarises them against `limits`.
///
/// # Errors
/// [`HazardError`] when a sample's measures cannot be computed (the terrain cannot be sampled
/// under a box, an invalid body).
pub fn evaluate_trajectory<S: Suspension + ?Sized, T: Terrain + ?Sized>(
    suspension: &S,
    terrain: &T,
    body: &BodyGeometry,
    limits: &HazardLimits,
    trajectory: &Trajectory,
    options: &HazardOptions,
) -> Result<HazardReport, HazardError> {
    limits.validate()?;
    let mut samples = Vec::with_capacity(trajectory.samples.len());
    for s in &trajectory.samples {
        samples.push(match &s.configuration {
            Some(c) => Some(hazard::evaluate(suspension, terrain, body, c, options)?),
            None => None,
        });
    }
    let point = |index: usize, value: f64| {
        let s = trajectory.samples.get(index);
        HazardPoint {
            sample: index,
            t_s: s.map_or(f64::NAN, |s| s.t),
            x_m: s.map_or(f64::NAN, |s| s.x),
            y_m: s.map_or(f64::NAN, |s| s.y),
            value,
        }
    };
    let mut worst = Vec::with_capacity(HazardMeasure::ALL.len());
    let mut violations = Vec::new();
    for measure in HazardMeasure::ALL {
        let limit = measure.limit(limits);
        let mut w: Option<HazardPoint> = None;
        let mut violation: Option<Violation> = None;
        for (i, s) in samples.iter().enumerate() {
            let Some(s) = s else { continue };
            let value = measure.value(s);
            if w.is_none_or(|w| measure.worse(value, w.value)) {
                w = Some(point(i, value));
            }
            if let Some(limit) = limit
                && measure.violates(value, limit)
            {
                match &mut violation {
                    None => {
                        violation = Some(Violation {
                            measure,
                            limit,
                            first: point(i, value),
                            worst: point(i, value),
                            samples: 1,
                        });
                    }
                    Some(v) => {
                        v.samples += 1;
                        if measure.worse(value, v.worst.value) {
                            v.worst = point(i, value);
                        }
                    }
                }
            }
        }
        worst.push(MeasureSummary {
            measure,
            unit: measure.unit(),
            worst: w,
            limit,
        });
        violations.extend(violation);
    }
    Ok(HazardReport {
        samples,
        worst,
        violations,
        limits: *limits,
    })
}

/// A plan refused by `[solver] reject_hazards`: the first violation along the trajectory (the
/// offending sample, the measure, its value and the limit), with the solution and its hazards.
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "the plan violates the vehicle's hazard limits: at sample {sample} (t {t_s:.3} s, x {x_m:.3} m, y {y_m:.3} m) the {measure} is {value:.4} {unit}, {bound} allowed {limit:.4} {unit}{more}; choose another goal or path, or relax `[limits]` (`reject_hazards = false` reports the violations without refusing the plan)",
    unit = measure.unit(),
    bound = if measure.larger_is_worse() { "max" } else { "min" },
    more = if report.violations.len() > 1 { format!(" ({} limits violated in all)", report.violations.len()) } else { String::new() }
)]
pub struct HazardRejection {
    /// Index of the first violating sample.
    pub sample: usize,
    /// Its time, s.
    pub t_s: f64,
    /// Its world x, m.
    pub x_m: f64,
    /// Its world y, m.
    pub y_m: f64,
    /// The violated measure.
    pub measure: HazardMeasure,
    /// Its value at the sample (unit of the measure).
    pub value: f64,
    /// The limit.
    pub limit: f64,
    /// The solution (converged; its trajectory is the one that violates the limit).
    pub solution: Box<Plan>,
    /// The trajectory's hazards.
    pub report: Box<HazardReport>,
}

/// `Ok` with the solution and its hazards when `report` has no violation, otherwise the
/// rejection by its first violation along the trajectory.
///
/// # Errors
/// [`HazardRejection`] when a limit is violated.
pub fn reject_violations(
    solution: Plan,
    report: HazardReport,
) -> Result<(Plan, HazardReport), Box<HazardRejection>> {
    match report.first_violation().copied() {
        Some(v) => Err(Box::new(HazardRejection {
            sample: v.first.sample,
            t_s: v.first.t_s,
            x_m: v.first.x_m,
            y_m: v.first.y_m,
            measure: v.measure,
            value: v.first.value,
            limit: v.limit,
            solution: Box::new(solution),
            report: Box::new(report),
        })),
        None => Ok((solution, report)),
    }
}
