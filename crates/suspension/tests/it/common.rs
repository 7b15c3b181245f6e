//! Shared test fixtures: analytic terrains, an independent Rocky 7 model and a brute-force rim
//! contact search. Nothing here calls the crate's geometry or contact code.

use nalgebra::{Matrix3, Rotation3, Vector3};
use roughtraj_terrain::{Domain, Terrain, TerrainError, TerrainSample};
use roughtraj_testkit::SeededRng;

/// One `A·sin(kx·x + px)·cos(ky·y + py)` term.
#[derive(Debug, Clone, Copy)]
pub struct Wave {
    pub amplitude: f64,
    pub kx: f64,
    pub px: f64,
    pub ky: f64,
    pub py: f64,
}

/// A sum of up to four wave terms (the oracle's terrain is two of them), optionally bounded.
#[derive(Debug, Clone)]
pub struct Waves {
    pub terms: Vec<Wave>,
    pub domain: Domain,
}

impl Waves {
    /// The oracle's terrain: (0.08, 1.3, 0.5, 0.9, −0.2) + (0.04, 0, π/2, 2.7, 1.1).
    pub fn oracle() -> Self {
        Self {
            terms: vec![
                Wave {
                    amplitude: 0.08,
                    kx: 1.3,
                    px: 0.5,
                    ky: 0.9,
                    py: -0.2,
                },
                Wave {
                    amplitude: 0.04,
                    kx: 0.0,
                    px: std::f64::consts::FRAC_PI_2,
                    ky: 2.7,
                    py: 1.1,
                },
            ],
            domain: Domain::Unbounded,
        }
    }

    /// Random smooth waves from a seed: amplitudes up to 6 cm, wavenumbers up to 3 rad/m
    /// (curvature well below 1/radius).
    pub fn random(seed: u64) -> Self {
        let mut rng = SeededRng::new(seed);
        let terms = (0..3)
            .map(|_| Wave {
                amplitude: 0.06 * rng.next_f64(),
                kx: 3.0 * rng.next_f64(),
                px: 6.3 * rng.next_f64(),
                ky: 3.0 * rng.next_f64(),
                py: 6.3 * rng.next_f64(),
            })
            .collect();
        Self {
            terms,
            domain: Domain::Unbounded,
        }
    }

    pub fn eval(&self, x: f64, y: f64) -> (f64, f64, f64) {
        let (mut h, mut hx, mut hy) = (0.0, 0.0, 0.0);
        for t in &self.terms {
            let (sx, cx) = (t.kx * x + t.px).sin_cos();
            let (sy, cy) = (t.ky * y + t.py).sin_cos();
            h += t.amplitude * sx * cy;
            hx += t.amplitude * t.kx * cx * cy;
            hy -= t.amplitude * t.ky * sx * sy;
        }
        (h, hx, hy)
    }
}

impl Terrain for Waves {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(TerrainError::NonFinite { x, y });
        }
        if !self.domain.contains(x, y) {
            return Err(TerrainError::OutOfBounds {
                x,
                y,
                domain: self.domain,
            });
        }
        let (height, dz_dx, dz_dy) = self.eval(x, y);
        Ok(TerrainSample {
            height,
            dz_dx,
            dz_dy,
        })
    }
    fn domain(&self) -> Domain {
        self.domain
    }
}

fn ry(a: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::y_axis(), a).matrix()
}
fn rx(a: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::x_axis(), a).matrix()
}
fn rz(a: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Vector3::z_axis(), a).matrix()
}

/// Body-to-world rotation Rz(yaw)·Ry(pitch)·Rx(roll), built from axis-angle rotations.
pub fn attitude(yaw: f64, pitch: f64, roll: f64) -> Matrix3<f64> {
    rz(yaw) * ry(pitch) * rx(roll)
}

/// A wheel in the world: centre and the world directions of its frame's x (forward) and z (up)
/// axes, which span the wheel plane.
#[derive(Debug, Clone, Copy)]
pub struct WorldWheel {
    pub centre: Vector3<f64>,
    pub forward: Vector3<f64>,
    pub up: Vector3<f64>,
    pub radius: f64,
}

pub const ROCKY7_RADIUS: f64 = 0.065;

/// Rocky 7 wheels (LF, LM, LR, RF, RM, RR) in the world, straight from rocky7.md's table:
/// joints are (rocker_left, rocker_right, bogie_left, bogie_right); steering per wheel about the
/// steer frame's z (front wheels: steer frame = rocker frame shifted).
pub fn rocky7_world_wheels(
    pose: (f64, f64, f64),
    z: f64,
    roll: f64,
    pitch: f64,
    joints: &[f64],
    steering: [f64; 6],
) -> [WorldWheel; 6] {
    let (x, y, yaw) = pose;
    let r_body = attitude(yaw, pitch, roll);
    let origin = Vector3::new(x, y, z);
    let bogie_offset = Vector3::new(
        -0.16 * 49f64.to_radians().sin(),
        0.0,
        -0.16 * 49f64.to_radians().cos(),
    );
    let mut out = [WorldWheel {
        centre: Vector3::zeros(),
        forward: Vector3::x(),
        up: Vector3::z(),
        radius: 0.0,
    }; 6];
    for (side, sy) in [(0usize, 0.20f64), (1, -0.20)] {
        let rocker_angle = joints[side];
        let bogie_angle = joints[2 + side];
        // Homogeneous chain: body -> rocker -> (steer -> front wheel | bogie -> wheels).
        let rocker_r = r_body * ry(rocker_angle);
        let rocker_p = origin + r_body * Vector3::new(0.12075, sy, 0.105);
        let steer_r = rocker_r * rz(steering[3 * side]);
        let steer_p = rocker_p + rocker_r * Vector3::new(0.288, 0.0, 0.0);
        let front = steer_p + steer_r * Vector3::new(0.0, 0.0, -0.125);
        let bogie_r = rocker_r * ry(bogie_angle);
        let bogie_p = rocker_p + rocker_r * bogie_offset;
        let wheels = [
            (front, steer_r),
            (
                bogie_p + bogie_r * Vector3::new(0.069, 0.0, -0.02),
                bogie_r * rz(steering[3 * side + 1]),
            ),
            (
                bogie_p + bogie_r * Vector3::new(-0.069, 0.0, -0.02),
                bogie_r * rz(steering[3 * side + 2]),
            ),
        ];
        for (k, (c, r)) in wheels.into_iter().enumerate() {
            out[3 * side + k] = WorldWheel {
                centre: c,
                forward: r.column(0).into(),
                up: r.column(2).into(),
                radius: ROCKY7_RADIUS,
            };
        }
    }
    out
}

/// Brute force: the minimum over the rim of the vertical clearance p_z − h(p_x, p_y), by a scan
/// of 2000 angles and a golden-section polish. Returns (clearance, point).
pub fn brute_force_contact(terrain: &impl Terrain, wheel: &WorldWheel) -> (f64, Vector3<f64>) {
    let point =
        |a: f64| wheel.centre + wheel.radius * (a.sin() * wheel.forward - a.cos() * wheel.up);
    let clearance = |a: f64| {
        let p = point(a);
        p.z - terrain.height(p.x, p.y).unwrap()
    };
    let n = 2000;
    let step = std::f64::consts::TAU / n as f64;
    let mut best = (f64::INFINITY, 0.0);
    for i in 0..n {
        let a = -std::f64::consts::PI + i as f64 * step;
        let g = clearance(a);
        if g < best.0 {
            best = (g, a);
        }
    }
    let (mut lo, mut hi) = (best.1 - 2.0 * step, best.1 + 2.0 * step);
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..80 {
        let (m1, m2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
        if clearance(m1) < clearance(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let a = 0.5 * (lo + hi);
    (clearance(a), point(a))
}
