//! Where does Rocky 7 sit on a wavy terrain? Uses only roughtraj-suspension and roughtraj-terrain.
//!
//! Run: `cargo run -p roughtraj-suspension --example settle_alone`

use roughtraj_suspension::{
    ContactModel, PlanarPose, RockerBogie, SettleError, SettleOptions, Settler, Suspension,
};
use roughtraj_terrain::{Domain, Terrain, TerrainError, TerrainSample};

/// h(x, y) = 0.08·sin(1.3x + 0.5)·cos(0.9y − 0.2) + 0.04·cos(2.7y + 1.1), metres.
#[derive(Debug)]
struct Waves;

impl Terrain for Waves {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(TerrainError::NonFinite { x, y });
        }
        let (s1, c1) = (1.3 * x + 0.5).sin_cos();
        let (s2, c2) = (0.9 * y - 0.2).sin_cos();
        let (s3, c3) = (2.7 * y + 1.1).sin_cos();
        Ok(TerrainSample {
            height: 0.08 * s1 * c2 + 0.04 * c3,
            dz_dx: 0.08 * 1.3 * c1 * c2,
            dz_dy: -0.08 * 0.9 * s1 * s2 - 0.04 * 2.7 * s3,
        })
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

fn main() -> Result<(), SettleError> {
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )?;
    let names = settler.suspension().joint_names().to_vec();
    let wheels = settler.suspension().wheel_names().to_vec();
    let mut previous = None;
    println!("   x (m)    z (m)   roll (°)  pitch (°)  joints (°) {names:?}  iterations");
    for step in 0..=10 {
        let pose = PlanarPose {
            x: -1.0 + 0.2 * step as f64,
            y: 0.3,
            yaw: 0.4,
        };
        // Warm-started from the previous pose's configuration (0.2 m back: close enough).
        let c = settler.settle_next(&Waves, pose, &mut previous, &[])?;
        let joints: Vec<String> = c
            .joints()
            .iter()
            .map(|j| format!("{:7.3}", j.to_degrees()))
            .collect();
        println!(
            "{:8.3} {:8.5} {:9.3} {:10.3}  [{}]  {}",
            pose.x,
            c.z,
            c.roll.to_degrees(),
            c.pitch.to_degrees(),
            joints.join(", "),
            c.iterations
        );
    }
    if let Some(c) = previous {
        for (name, contact) in wheels.iter().zip(c.contacts()) {
            println!(
                "{name}: contact ({:.4}, {:.4}, {:.4}) m, normal ({:.3}, {:.3}, {:.3}), residual {:.1e} m",
                contact.point.x,
                contact.point.y,
                contact.point.z,
                contact.normal.x,
                contact.normal.y,
                contact.normal.z,
                contact.residual
            );
        }
    }
    Ok(())
}
