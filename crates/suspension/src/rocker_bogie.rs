//! Rocker-bogie suspension with a differential (JPL's Rocky 7, Sojourner, MER, MSL family).

use nalgebra::Vector3;
use roughtraj_terrain::analytic::sin_cos;

use crate::error::GeometryError;
use crate::suspension::{JointLimit, Suspension, WheelFrame, rot_y, rot_y_sin_cos, rot_z};
use crate::{MAX_JOINTS, MAX_WHEELS};

/// One side of a rocker-bogie: positions in metres, each in its parent's frame, with every
/// link's rotation the identity at zero joint angle.
///
/// The rocker pivots on the body about the body's +y axis; it carries the front wheel and the
/// bogie pivot. The bogie pivots on the rocker about the rocker's +y axis and carries the middle
/// and rear wheels. A positive joint angle puts the front end of its link down.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RockerBogieSide {
    /// Rocker pivot, body frame, m.
    pub rocker_pivot_m: [f64; 3],
    /// Front wheel centre, rocker frame, m. A steered front wheel turns about the rocker's +z
    /// axis through this point.
    pub front_wheel_m: [f64; 3],
    /// Bogie pivot, rocker frame, m.
    pub bogie_pivot_m: [f64; 3],
    /// Middle wheel centre, bogie frame, m.
    pub middle_wheel_m: [f64; 3],
    /// Rear wheel centre, bogie frame, m.
    pub rear_wheel_m: [f64; 3],
}

/// General rocker-bogie geometry: both sides, the wheel radius and the joint limits.
///
/// The differential couples the rockers: rocker_left = +ρ, rocker_right = −ρ.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RockerBogieGeometry {
    /// The left (+y) side.
    pub left: RockerBogieSide,
    /// The right (−y) side.
    pub right: RockerBogieSide,
    /// Radius of all six wheels, m.
    pub wheel_radius_m: f64,
    /// Limit of each rocker angle, rad.
    pub rocker_limit: JointLimit,
    /// Limit of each bogie angle (relative to its rocker), rad.
    pub bogie_limit: JointLimit,
}

impl RockerBogieGeometry {
    /// JPL Rocky 7 (see `shared/reference/rocky7.md`): rocker pivots at (0.12075, ±0.20, 0.105)
    /// from the reference point, front wheel at (0.288, 0, −0.125) in the rocker, bogie pivot at
    /// (−0.16·sin 49°, 0, −0.16·cos 49°) in the rocker, bogie wheels at (±0.069, 0, −0.02) in the
    /// bogie, wheel radius 0.065 m. Joint limits ±45° (rocker) and ±60° (bogie) are generous
    /// placeholders, not measured Rocky 7 stops.
    pub fn rocky7() -> Self {
        let (s49, c49) = 49.0_f64.to_radians().sin_cos();
        let side = |y: f64| RockerBogieSide {
            rocker_pivot_m: [0.12075, y, 0.105],
            front_wheel_m: [0.288, 0.0, -0.125],
            bogie_pivot_m: [-0.16 * s49, 0.0, -0.16 * c49],
            middle_wheel_m: [0.069, 0.0, -0.02],
            rear_wheel_m: [-0.069, 0.0, -0.02],
        };
        Self {
            left: side(0.20),
            right: side(-0.20),
            wheel_radius_m: 0.065,
            rocker_limit: JointLimit::symmetric(std::f64::consts::FRAC_PI_4),
            bogie_limit: JointLimit::symmetric(std::f64::consts::FRAC_PI_3),
        }
    }
}

/// A rocker-bogie suspension with a differential: six wheels `lf, lm, lr, rf, rm, rr`, joints
/// `rocker_left, rocker_right, bogie_left, bogie_right`, and three coordinates (ρ, β_left,
/// β_right) with rocker_left = +ρ, rocker_right = −ρ.
///
/// Wheel centres (body frame), for side s with rocker angle ρ_s and bogie angle β_s:
/// `front = P_s + Ry(ρ_s)·f_s`, `bogie pivot B_s = P_s + Ry(ρ_s)·b_s`,
/// `middle = B_s + Ry(ρ_s + β_s)·m_s`, `rear = B_s + Ry(ρ_s + β_s)·r_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct RockerBogie {
    geometry: RockerBogieGeometry,
    limits: [JointLimit; 4],
}

const ROCKER_BOGIE_JOINTS: [&str; 4] = ["rocker_left", "rocker_right", "bogie_left", "bogie_right"];
const ROCKER_BOGIE_WHEELS: [&str; 6] = ["lf", "lm", "lr", "rf", "rm", "rr"];

impl RockerBogie {
    /// A rocker-bogie of the given geometry.
    ///
    /// # Errors
    /// [`GeometryError`] if a number is not finite, the wheel radius is not positive, or a joint
    /// limit has `min_rad > max_rad`.
    pub fn new(geometry: RockerBogieGeometry) -> Result<Self, GeometryError> {
        for side in [&geometry.left, &geometry.right] {
            let all = [
                side.rocker_pivot_m,
                side.front_wheel_m,
                side.bogie_pivot_m,
                side.middle_wheel_m,
                side.rear_wheel_m,
            ];
            if all.iter().flatten().any(|v| !v.is_finite()) {
                return Err(GeometryError::NonFinite {
                    what: "rocker-bogie link offset",
                });
            }
        }
        if !(geometry.wheel_radius_m.is_finite() && geometry.wheel_radius_m > 0.0) {
            return Err(GeometryError::BadRadius {
                wheel: "all",
                radius_m: geometry.wheel_radius_m,
            });
        }
        for (name, l) in [
            ("rocker", geometry.rocker_limit),
            ("bogie", geometry.bogie_limit),
        ] {
            if l.min_rad.is_nan() || l.max_rad.is_nan() || l.min_rad > l.max_rad {
                return Err(GeometryError::BadLimit {
                    joint: name,
                    min_rad: l.min_rad,
                    max_rad: l.max_rad,
                });
            }
        }
        Ok(Self::from_checked(geometry))
    }

    /// JPL Rocky 7 ([`RockerBogieGeometry::rocky7`]). Its reference point is the body origin,
    /// 0.0849694 m above flat ground when settled.
    pub fn rocky7() -> Self {
        Self::from_checked(RockerBogieGeometry::rocky7())
    }

    fn from_checked(geometry: RockerBogieGeometry) -> Self {
        let limits = [
            geometry.rocker_limit,
            geometry.rocker_limit,
            geometry.bogie_limit,
            geometry.bogie_limit,
        ];
        Self { geometry, limits }
    }

    /// The geometry this suspension was built from.
    pub fn geometry(&self) -> &RockerBogieGeometry {
        &self.geometry
    }
}

/// Writes one side's three wheel frames. `rho_sign` is +1 (left) or −1 (right): the side's
/// rocker angle is `rho_sign·ρ`; `beta_index` is the bogie coordinate's index.
#[allow(clippy::too_many_arguments)]
fn side_frames(
    side: &RockerBogieSide,
    radius_m: f64,
    rho: f64,
    (sin_rho, cos_rho): (f64, f64),
    rho_sign: f64,
    beta: f64,
    beta_index: usize,
    steering_rad: [f64; 3],
    out: &mut [WheelFrame],
) {
    let v = |a: [f64; 3]| Vector3::new(a[0], a[1], a[2]);
    let pivot = v(side.rocker_pivot_m);
    // rot_y(rho_sign·ρ) from the shared sin ρ, cos ρ (one sin_cos for both sides).
    let rocker = rot_y_sin_cos(rho_sign * sin_rho, cos_rho);
    let bogie_rot = rot_y(rho_sign * rho + beta);
    let bogie_pivot = pivot + rocker * v(side.bogie_pivot_m);
    let y = Vector3::y();
    let centres = [
        pivot + rocker * v(side.front_wheel_m),
        bogie_pivot + bogie_rot * v(side.middle_wheel_m),
        bogie_pivot + bogie_rot * v(side.rear_wheel_m),
    ];
    for (i, (frame, centre)) in out.iter_mut().zip(centres).enumerate() {
        let link = if i == 0 { rocker } else { bogie_rot };
        let steer = steering_rad[i];
        // Written in place, field by field: the frames are reused between calls, and only the
        // first three derivative entries (ρ, β_left, β_right) can be non-zero.
        frame.centre_m = centre;
        frame.rotation = if steer == 0.0 {
            link
        } else {
            link * rot_z(steer)
        };
        frame.radius_m = radius_m;
        // coordinate 0: ρ, rotating the whole side about the rocker pivot's +y axis (written
        // straight into the frame: no temporaries to copy).
        let rho_axis = y * rho_sign;
        frame.d_rotation[0] = rho_axis;
        frame.d_centre[0] = rho_axis.cross(&(centre - pivot));
        for k in 1..3 {
            frame.d_rotation[k] = Vector3::zeros();
            frame.d_centre[k] = Vector3::zeros();
        }
        if i > 0 {
            // the side's bogie coordinate rotates the bogie about its pivot's +y axis.
            if let (Some(dw), Some(dc)) = (
                frame.d_rotation.get_mut(beta_index),
                frame.d_centre.get_mut(beta_index),
            ) {
                *dw = y;
                *dc = y.cross(&(centre - bogie_pivot));
            }
        }
    }
}

impl Suspension for RockerBogie {
    fn joint_names(&self) -> &[&'static str] {
        &ROCKER_BOGIE_JOINTS
    }
    fn wheel_names(&self) -> &[&'static str] {
        &ROCKER_BOGIE_WHEELS
    }
    fn wheel_count(&self) -> usize {
        6
    }
    fn coordinate_count(&self) -> usize {
        3
    }
    fn joint_limits(&self) -> &[JointLimit] {
        &self.limits
    }
    fn joints_from_coordinates(&self, q: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
        let mut j = [0.0; MAX_JOINTS];
        j[0] = q[0];
        j[1] = -q[0];
        j[2] = q[1];
        j[3] = q[2];
        j
    }
    fn coordinates_from_joints(&self, j: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
        let mut q = [0.0; MAX_JOINTS];
        q[0] = 0.5 * (j[0] - j[1]);
        q[1] = j[2];
        q[2] = j[3];
        q
    }
    fn wheel_frames(
        &self,
        q: &[f64; MAX_JOINTS],
        steering_rad: &[f64; MAX_WHEELS],
        frames: &mut [WheelFrame; MAX_WHEELS],
    ) {
        let g = &self.geometry;
        let r = g.wheel_radius_m;
        let (left, rest) = frames.split_at_mut(3);
        let rho_sin_cos = sin_cos(q[0]);
        side_frames(
            &g.left,
            r,
            q[0],
            rho_sin_cos,
            1.0,
            q[1],
            1,
            [steering_rad[0], steering_rad[1], steering_rad[2]],
            left,
        );
        side_frames(
            &g.right,
            r,
            q[0],
            rho_sin_cos,
            -1.0,
            q[2],
            2,
            [steering_rad[3], steering_rad[4], steering_rad[5]],
            rest,
        );
    }
}
