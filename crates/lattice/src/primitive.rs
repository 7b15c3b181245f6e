//! One motion primitive: its controls, its simulated motion resampled for planners, and the
//! numbers planners' files want (lengths, radius), defined for a cubic-ω primitive.

use roughtraj::actuator::Wheel;
use roughtraj::forward::{Controls, ForwardError, PolynomialControls, SpeedProfile, Trajectory};

use crate::headings::normalize_0_2pi;

/// Curvature below which a stretch of a primitive counts as straight, 1/m (radius above 1 km).
pub const STRAIGHT_CURVATURE: f64 = 1e-3;

/// The solved controls of a primitive, enough to rebuild and re-simulate them exactly.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlRecord {
    /// Start speed v0, m/s.
    pub v0: f64,
    /// Start yaw rate ω0, rad/s.
    pub omega0: f64,
    /// Degree of the ω polynomial.
    pub omega_degree: usize,
    /// The terminal speed when the speed slope is tied to it (d = (v_f − v0)/t_f), m/s;
    /// None when the speed coefficients are free parameters.
    pub tied_v_f: Option<f64>,
    /// The free parameters: ω coefficients (a, b, c, …), free speed coefficients (d), t_f.
    pub params: Vec<f64>,
}

impl ControlRecord {
    /// The record of `controls`.
    pub fn of(controls: &PolynomialControls) -> Self {
        Self {
            v0: controls.v0(),
            omega0: controls.omega0(),
            omega_degree: controls.omega_degree(),
            tied_v_f: match controls.speed_profile() {
                SpeedProfile::TerminalSpeed { v_f } => Some(v_f),
                SpeedProfile::Polynomial { .. } => None,
            },
            params: controls.params().to_vec(),
        }
    }

    /// The controls again.
    pub fn controls(&self) -> Result<PolynomialControls, ForwardError> {
        let speed = match self.tied_v_f {
            Some(v_f) => SpeedProfile::TerminalSpeed { v_f },
            None => SpeedProfile::Polynomial {
                degree: self.params.len().saturating_sub(self.omega_degree + 1),
            },
        };
        let t_f = self.params.last().copied().unwrap_or(f64::NAN);
        let mut c = PolynomialControls::new(self.v0, self.omega0, self.omega_degree, speed, t_f)?;
        c.set_params(&self.params)?;
        Ok(c)
    }

    /// The mirror image (y ↦ −y): every yaw-rate term changes sign, speeds do not.
    pub fn mirrored(&self) -> Self {
        let mut out = self.clone();
        out.omega0 = -out.omega0;
        for p in out.params.iter_mut().take(self.omega_degree) {
            *p = -*p;
        }
        out
    }

    /// The reverse counterpart: the same yaw-rate polynomial driven at the negated speeds
    /// (v0, a tied v_f and every free speed coefficient change sign; ω and t_f do not). It
    /// drives the point reflection (x, y, ψ) ↦ (−x, −y, ψ) of this motion in the start frame
    /// (docs/lattice.md, "Reverse primitives").
    pub fn reversed(&self) -> Self {
        let mut out = self.clone();
        out.v0 = -out.v0;
        out.tied_v_f = out.tied_v_f.map(|v| -v);
        let n = self.params.len();
        for p in out
            .params
            .iter_mut()
            .take(n.saturating_sub(1))
            .skip(self.omega_degree)
        {
            *p = -*p;
        }
        out
    }

    /// Duration t_f, s.
    pub fn duration(&self) -> f64 {
        self.params.last().copied().unwrap_or(f64::NAN)
    }
}

/// Lengths, radius and effort of a simulated motion (see docs/lattice.md for the definitions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Metrics {
    /// Arc length ∫|v| dt, m (Nav2's `trajectory_length`).
    pub length_m: f64,
    /// The part of the arc length along which |curvature| ≥ 1e-3 1/m, m (Nav2's `arc_length`).
    pub turning_length_m: f64,
    /// length − turning length, m (Nav2's `straight_length`).
    pub straight_length_m: f64,
    /// The tightest radius along the motion, 1 / max |ω/v|, m; 0 for a straight motion (as in
    /// Nav2's files).
    pub tightest_radius_m: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// ∫|ω| dt, rad (trapezoidal over the samples).
    pub yaw_effort_rad: f64,
    /// Largest |ω| (achieved), rad/s.
    pub max_yaw_rate_rad_s: f64,
    /// Largest |steering angle| any steered wheel needs for the achieved (v, ω), rad (in
    /// [0, π]: beyond π/2 the wheel would roll backwards).
    pub max_steer_rad: f64,
    /// Largest |roll|, rad (0 on flat ground).
    pub max_abs_roll_rad: f64,
    /// Largest |pitch|, rad (0 on flat ground).
    pub max_abs_pitch_rad: f64,
}

/// The steering angle a steered wheel at (x, y) needs for body velocity (v, ω), unfolded
/// relative to the direction of travel: atan2(ω·x, v − ω·y) in (−π, π] driving forward
/// (v ≥ 0), atan2(−ω·x, −(v − ω·y)) backing up (v < 0) — the wheel rolling backwards along
/// its steering direction, as the actuator's folded demand has it. Beyond π/2 the wheel would
/// roll against the direction of travel.
pub fn steer_angle(wheel: &Wheel, v: f64, omega: f64) -> f64 {
    if v < 0.0 {
        (-(omega * wheel.x_m)).atan2(-(v - omega * wheel.y_m))
    } else {
        (omega * wheel.x_m).atan2(v - omega * wheel.y_m)
    }
}

/// The vehicle's smallest turning radius for a steering limit, m: max over steered wheels of
/// |y| + |x| / tan(limit) (the inner wheel reaches the limit first); 0 without steered wheels
/// or with a limit ≥ π/2.
pub fn min_turning_radius(wheels: &[Wheel], max_steer_rad: f64) -> f64 {
    if max_steer_rad >= std::f64::consts::FRAC_PI_2 {
        return 0.0;
    }
    wheels
        .iter()
        .filter(|w| w.steered && w.x_m != 0.0)
        .map(|w| w.y_m.abs() + w.x_m.abs() / max_steer_rad.tan())
        .fold(0.0, f64::max)
}

impl Metrics {
    /// The metrics of `trajectory` (samples with the achieved v, ω), for `wheels`.
    pub fn of(trajectory: &Trajectory, wheels: &[Wheel]) -> Self {
        let s = &trajectory.samples;
        let length = trajectory.arc_length();
        let (mut turning, mut effort, mut max_k) = (0.0, 0.0, 0.0_f64);
        let (mut max_w, mut max_steer, mut max_roll, mut max_pitch) =
            (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        let curvature = |v: f64, w: f64| {
            if v.abs() > 1e-9 {
                (w / v).abs()
            } else {
                f64::INFINITY
            }
        };
        for (k, p) in s.iter().enumerate() {
            max_k = max_k.max(curvature(p.v, p.omega));
            max_w = max_w.max(p.omega.abs());
            max_roll = max_roll.max(p.roll.abs());
            max_pitch = max_pitch.max(p.pitch.abs());
            for w in wheels.iter().filter(|w| w.steered) {
                max_steer = max_steer.max(steer_angle(w, p.v, p.omega).abs());
            }
            if k > 0 {
                let q = &s[k - 1];
                let ds = p.arc_length - q.arc_length;
                let k_mid = 0.5 * (curvature(p.v, p.omega) + curvature(q.v, q.omega));
                if k_mid >= STRAIGHT_CURVATURE {
                    turning += ds;
                }
                effort += 0.5 * (p.omega.abs() + q.omega.abs()) * (p.t - q.t);
            }
        }
        let turning = turning.min(length);
        Self {
            length_m: length,
            turning_length_m: turning,
            straight_length_m: (length - turning).max(0.0),
            tightest_radius_m: if max_k >= STRAIGHT_CURVATURE {
                1.0 / max_k
            } else {
                0.0
            },
            duration_s: s.last().map_or(0.0, |p| p.t),
            yaw_effort_rad: effort,
            max_yaw_rate_rad_s: max_w,
            max_steer_rad: max_steer,
            max_abs_roll_rad: max_roll,
            max_abs_pitch_rad: max_pitch,
        }
    }
}

/// Poses along `trajectory` every `length / n` metres of arc (n = max(1, round(length /
/// spacing))), the start left out, positions relative to (x0, y0), yaw normalised to [0, 2π).
/// The last pose is the simulated end.
///
/// Between two samples the pose is interpolated by cubic Hermite polynomials in arc length,
/// with the slopes of the planar motion at both samples: d(x, y)/ds = ±(cos ψ, sin ψ) (minus
/// when backing up, v < 0) and dψ/ds = ω/|v| (exact for flat ground; on terrain, where the map distance is shorter, it is
/// still a smooth interpolant). The error is O(h⁴) in the sample spacing h — below 1e-7 m for
/// samples 2.5 cm apart — where linear interpolation's is h²κ/8.
pub fn resample(trajectory: &Trajectory, x0: f64, y0: f64, spacing_m: f64) -> Vec<[f64; 3]> {
    let s = &trajectory.samples;
    let length = trajectory.arc_length();
    let n = ((length / spacing_m).round() as usize).max(1);
    let mut out = Vec::with_capacity(n);
    let mut seg = 1usize;
    for k in 1..=n {
        if k == n || s.len() < 2 {
            if let Some(p) = s.last() {
                out.push([p.x - x0, p.y - y0, normalize_0_2pi(p.yaw_unwrapped)]);
            }
            break;
        }
        let target = length * k as f64 / n as f64;
        while seg + 1 < s.len() && s[seg].arc_length < target {
            seg += 1;
        }
        let (a, b) = (&s[seg - 1], &s[seg]);
        let h = b.arc_length - a.arc_length;
        if h <= 0.0 {
            out.push([b.x - x0, b.y - y0, normalize_0_2pi(b.yaw_unwrapped)]);
            continue;
        }
        let t = ((target - a.arc_length) / h).clamp(0.0, 1.0);
        let (t2, t3) = (t * t, t * t * t);
        let (h00, h10, h01, h11) = (
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            3.0 * t2 - 2.0 * t3,
            t3 - t2,
        );
        let hermite =
            |pa: f64, ma: f64, pb: f64, mb: f64| h00 * pa + h10 * h * ma + h01 * pb + h11 * h * mb;
        let kappa = |v: f64, w: f64| {
            if v.abs() > 1e-9 { w / v.abs() } else { 0.0 }
        };
        let dir = |v: f64| if v < 0.0 { -1.0 } else { 1.0 };
        let (ya, yb) = (a.yaw_unwrapped, b.yaw_unwrapped);
        let (da, db) = (dir(a.v), dir(b.v));
        out.push([
            hermite(a.x, da * ya.cos(), b.x, db * yb.cos()) - x0,
            hermite(a.y, da * ya.sin(), b.y, db * yb.sin()) - y0,
            normalize_0_2pi(hermite(ya, kappa(a.v, a.omega), yb, kappa(b.v, b.omega))),
        ]);
    }
    out
}

/// Which way a primitive drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Forward (v > 0).
    #[default]
    Forward,
    /// Backing up (v < 0).
    Reverse,
}

impl Direction {
    /// `forward` or `reverse` (the CSV column's value).
    pub fn name(self) -> &'static str {
        match self {
            Direction::Forward => "forward",
            Direction::Reverse => "reverse",
        }
    }

    /// +1 forward, −1 reverse: the sign of the speeds.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Forward => 1.0,
            Direction::Reverse => -1.0,
        }
    }
}

/// One primitive of a flat lattice.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Primitive {
    /// Index in the file (0…count−1, in file order).
    pub trajectory_id: usize,
    /// Start heading index.
    pub start_angle_index: usize,
    /// End heading index.
    pub end_angle_index: usize,
    /// End cell offset from the start cell, cells (world-aligned).
    pub end_cell: [i64; 2],
    /// Whether the heading change is positive (counter-clockwise).
    pub left_turn: bool,
    /// Lengths, radius and effort.
    pub metrics: Metrics,
    /// The controls.
    pub controls: ControlRecord,
    /// Poses relative to the start, about one cell apart, the start left out, the last one the
    /// end state on the grid exactly: [x m, y m, yaw rad in [0, 2π)].
    pub poses: Vec<[f64; 3]>,
    /// Where the simulation ended: [x m, y m, yaw rad in [0, 2π)] relative to the start (within
    /// the solver's tolerances of the last pose).
    pub simulated_end: [f64; 3],
    /// The start heading whose primitive this one is the image of.
    pub solved_for_heading: usize,
    /// The grid symmetry that maps it here (`identity` when solved for this heading).
    pub symmetry: String,
    /// Newton iterations of the solve (of the representative).
    pub iterations: usize,
    /// Forward, or the reverse counterpart of the forward primitive to (−dx, −dy) of the same
    /// start heading (whose `symmetry` and `solved_for_heading` it keeps).
    #[serde(default)]
    pub direction: Direction,
}
