//! Agreement with an independent implementation (wmrde's Rocky 7, see the CSV header).

use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};

use crate::common::{Waves, brute_force_contact, rocky7_world_wheels};

struct Row {
    x: f64,
    y: f64,
    yaw: f64,
    z: f64,
    roll: f64,
    pitch: f64,
    joints: [f64; 4],
    contacts: [[f64; 3]; 6],
}

fn oracle_rows() -> Vec<Row> {
    let text = include_str!("../data/oracle-rocky7-settle-A.csv");
    let mut lines = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty());
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header[0..10],
        [
            "x",
            "y",
            "yaw",
            "z",
            "roll",
            "pitch",
            "rocker_left",
            "rocker_right",
            "bogie_left",
            "bogie_right"
        ]
    );
    assert_eq!(header[10], "LF_cx");
    assert_eq!(header[27], "RR_cz");
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|f| f.trim().parse().unwrap()).collect();
            assert_eq!(v.len(), header.len());
            let mut contacts = [[0.0; 3]; 6];
            for (w, c) in contacts.iter_mut().enumerate() {
                c.copy_from_slice(&v[10 + 3 * w..13 + 3 * w]);
            }
            Row {
                x: v[0],
                y: v[1],
                yaw: v[2],
                z: v[3],
                roll: v[4],
                pitch: v[5],
                joints: [v[6], v[7], v[8], v[9]],
                contacts,
            }
        })
        .collect()
}

#[test]
fn disc_settle_matches_the_independent_rocky7_simulator_on_all_60_poses() {
    let rows = oracle_rows();
    assert_eq!(rows.len(), 60);
    let terrain = Waves::oracle();
    let mut settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let mut worst = [0.0_f64; 3];
    for row in &rows {
        let pose = PlanarPose {
            x: row.x,
            y: row.y,
            yaw: row.yaw,
        };
        let c = settler.settle_cold(&terrain, pose).unwrap();
        let d_state = [c.z - row.z, c.roll - row.roll, c.pitch - row.pitch]
            .into_iter()
            .chain(c.joints().iter().zip(row.joints).map(|(a, b)| a - b))
            .fold(0.0_f64, |m, d| m.max(d.abs()));
        let d_contact = c
            .contacts()
            .iter()
            .zip(row.contacts)
            .map(|(a, b)| (a.point - nalgebra::Vector3::from(b)).norm())
            .fold(0.0_f64, f64::max);
        worst[0] = worst[0].max(d_state);
        worst[1] = worst[1].max(d_contact);
        worst[2] = worst[2].max(c.max_residual);
        // The oracle converged to 1e-8 (state), the default settle to 1e-9 m residuals.
        assert!(
            d_state < 1e-7,
            "pose {pose:?}: state differs by {d_state:e}"
        );
        assert!(
            d_contact < 1e-7,
            "pose {pose:?}: contact point differs by {d_contact:e} m"
        );
    }
    eprintln!(
        "oracle: worst state diff {:e}, contact diff {:e} m, residual {:e} m",
        worst[0], worst[1], worst[2]
    );
}

#[test]
fn oracle_configurations_touch_the_ground_by_brute_force() {
    // Checks the fixture itself (and our reading of its frames and signs) independently of the
    // crate: with the oracle's joint angles, each wheel's rim touches the terrain.
    let terrain = Waves::oracle();
    for row in oracle_rows().iter().take(20) {
        let wheels = rocky7_world_wheels(
            (row.x, row.y, row.yaw),
            row.z,
            row.roll,
            row.pitch,
            &row.joints,
            [0.0; 6],
        );
        for (w, c) in wheels.iter().zip(row.contacts) {
            let (g, p) = brute_force_contact(&terrain, w);
            assert!(g.abs() < 1e-6, "clearance {g:e}");
            assert!((p - nalgebra::Vector3::from(c)).norm() < 1e-6);
        }
    }
}
