//! The produced Nav2 and SBPL files meet every assumption of their loaders, and the poses are
//! the vehicle's motion (checked against an integration written here, not the simulator).

use std::f64::consts::TAU;

use roughtraj_lattice::{Lattice, LatticeError, output};
use serde_json::Value;

use crate::common::{NAV2_16, UNIFORM8, lattice, spec};

/// Nav2's `getClosestAngularBin` for a (possibly non-uniform) heading set.
fn closest_bin(angles: &[f64], yaw: f64) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (i, a) in angles.iter().enumerate() {
        let d = (yaw - a).rem_euclid(TAU);
        let d = d.min(TAU - d);
        if d < best.0 {
            best = (d, i);
        }
    }
    best.1
}

/// Checks a Nav2 lattice file the way `fromJsonToMetaData` / `fromJsonToMotionPrimitive` and
/// `LatticeMotionTable::initMotionModel` read it.
fn check_nav2(text: &str) -> Value {
    let v: Value = serde_json::from_str(text).unwrap();
    assert_eq!(v["version"].as_f64(), Some(1.0));
    let date = v["date_generated"].as_str().unwrap();
    assert_eq!(date.len(), 10);
    assert_eq!(&date[4..5], "-");
    let meta = &v["lattice_metadata"];
    for key in [
        "motion_model",
        "turning_radius",
        "grid_resolution",
        "stopping_threshold",
        "num_of_headings",
        "heading_angles",
        "number_of_trajectories",
    ] {
        assert!(!meta[key].is_null(), "lattice_metadata.{key} missing");
    }
    let res = meta["grid_resolution"].as_f64().unwrap();
    let n = meta["num_of_headings"].as_u64().unwrap() as usize;
    let angles: Vec<f64> = meta["heading_angles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect();
    assert_eq!(angles.len(), n);
    assert!(angles.iter().all(|a| (0.0..TAU).contains(a)));
    // symmetric under π: Nav2's reverse bin is theta − N/2
    for i in 0..n / 2 {
        let d = (angles[i + n / 2] - angles[i] - std::f64::consts::PI).abs();
        assert!(d < 1e-12, "heading {i} + π is not heading {}", i + n / 2);
    }
    let prims = v["primitives"].as_array().unwrap();
    assert_eq!(
        meta["number_of_trajectories"].as_u64().unwrap() as usize,
        prims.len()
    );
    let mut last_start = 0usize;
    let mut per_heading = vec![0usize; n];
    for (k, p) in prims.iter().enumerate() {
        for key in [
            "trajectory_id",
            "start_angle_index",
            "end_angle_index",
            "left_turn",
            "trajectory_radius",
            "trajectory_length",
            "arc_length",
            "straight_length",
            "poses",
        ] {
            assert!(!p[key].is_null(), "primitive {k}: {key} missing");
        }
        assert_eq!(p["trajectory_id"].as_u64().unwrap() as usize, k);
        let start = p["start_angle_index"].as_u64().unwrap() as usize;
        let end = p["end_angle_index"].as_u64().unwrap() as usize;
        assert!(
            start >= last_start,
            "primitive {k}: not sorted by start_angle_index"
        );
        assert!(start < n && end < n);
        last_start = start;
        per_heading[start] += 1;
        let length = p["trajectory_length"].as_f64().unwrap();
        let arc = p["arc_length"].as_f64().unwrap();
        let straight = p["straight_length"].as_f64().unwrap();
        assert!(length > 0.0 && arc >= 0.0 && straight >= 0.0);
        assert!((arc + straight - length).abs() < 1e-9);
        let poses: Vec<[f64; 3]> = p["poses"]
            .as_array()
            .unwrap()
            .iter()
            .map(|q| {
                let q = q.as_array().unwrap();
                assert_eq!(q.len(), 3);
                [
                    q[0].as_f64().unwrap(),
                    q[1].as_f64().unwrap(),
                    q[2].as_f64().unwrap(),
                ]
            })
            .collect();
        // the start pose is left out: the first pose lies about one cell along the path
        let first = poses[0];
        let d0 = first[0].hypot(first[1]);
        assert!(
            d0 > 0.5 * res && d0 < 1.5 * res,
            "primitive {k}: first pose {d0} m from the start"
        );
        // spaced about one cell
        let mut prev = [0.0, 0.0];
        for q in &poses {
            let d = (q[0] - prev[0]).hypot(q[1] - prev[1]);
            assert!(
                d > 0.5 * res && d < 1.5 * res,
                "primitive {k}: poses {d} m apart"
            );
            assert!(
                (0.0..TAU).contains(&q[2]),
                "primitive {k}: yaw {} not in [0, 2π)",
                q[2]
            );
            prev = [q[0], q[1]];
        }
        // the last pose is the end state on the grid, exactly
        let last = poses[poses.len() - 1];
        for c in [last[0] / res, last[1] / res] {
            assert!(
                (c - c.round()).abs() < 1e-9,
                "primitive {k}: last pose off the grid"
            );
        }
        assert_eq!(
            last[2], angles[end],
            "primitive {k}: last yaw is not the end heading"
        );
        assert_eq!(closest_bin(&angles, last[2]), end);
        // the trajectory length is at least the chord and about the poses' polyline
        let chord = last[0].hypot(last[1]);
        assert!(length >= chord - 1e-9);
        assert!(poses.len() as f64 >= (length / res).round() - 1e-9);
    }
    assert!(
        per_heading.iter().all(|c| *c >= 1),
        "a heading has no primitive: {per_heading:?}"
    );
    v
}

/// The ω and v polynomials of a primitive's `controls` record, integrated here by RK4 with
/// 4000 steps: x' = v cos ψ, y' = v sin ψ, ψ' = ω, s' = |v| (ideal actuators, flat ground).
/// Returns samples (s, x, y, ψ).
fn integrate(controls: &Value, start_yaw: f64) -> Vec<[f64; 4]> {
    let params: Vec<f64> = controls["params"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_f64().unwrap())
        .collect();
    let degree = controls["omega_degree"].as_u64().unwrap() as usize;
    let v0 = controls["v0"].as_f64().unwrap();
    let w0 = controls["omega0"].as_f64().unwrap();
    let t_f = *params.last().unwrap();
    let tied = controls["tied_v_f"].as_f64();
    let omega = |t: f64| {
        let mut w = w0;
        for (k, c) in params[..degree].iter().enumerate() {
            w += c * t.powi(k as i32 + 1);
        }
        w
    };
    let speed = |t: f64| match tied {
        Some(v_f) => v0 + (v_f - v0) * t / t_f,
        None => {
            let mut v = v0;
            for (k, c) in params[degree..params.len() - 1].iter().enumerate() {
                v += c * t.powi(k as i32 + 1);
            }
            v
        }
    };
    let f = |t: f64, s: [f64; 4]| {
        let v = speed(t);
        [v.abs(), v * s[3].cos(), v * s[3].sin(), omega(t)]
    };
    let n = 4000;
    let h = t_f / n as f64;
    let mut s = [0.0, 0.0, 0.0, start_yaw];
    let mut out = vec![s];
    for i in 0..n {
        let t = i as f64 * h;
        let k1 = f(t, s);
        let add = |a: [f64; 4], b: [f64; 4], w: f64| {
            [
                a[0] + w * b[0],
                a[1] + w * b[1],
                a[2] + w * b[2],
                a[3] + w * b[3],
            ]
        };
        let k2 = f(t + h / 2.0, add(s, k1, h / 2.0));
        let k3 = f(t + h / 2.0, add(s, k2, h / 2.0));
        let k4 = f(t + h, add(s, k3, h));
        for j in 0..4 {
            s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        out.push(s);
    }
    out
}

/// The integrated state at arc length `s` (linear between the fine samples).
fn at_arc(samples: &[[f64; 4]], s: f64) -> [f64; 3] {
    let k = samples
        .partition_point(|p| p[0] < s)
        .clamp(1, samples.len() - 1);
    let (a, b) = (samples[k - 1], samples[k]);
    let w = if b[0] > a[0] {
        ((s - a[0]) / (b[0] - a[0])).clamp(0.0, 1.0)
    } else {
        1.0
    };
    [
        a[1] + w * (b[1] - a[1]),
        a[2] + w * (b[2] - a[2]),
        a[3] + w * (b[3] - a[3]),
    ]
}

pub(crate) fn check_poses_are_the_motion(v: &Value) {
    let angles: Vec<f64> = v["lattice_metadata"]["heading_angles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_f64().unwrap())
        .collect();
    for p in v["primitives"].as_array().unwrap() {
        let start = angles[p["start_angle_index"].as_u64().unwrap() as usize];
        let samples = integrate(&p["controls"], start);
        let length = samples.last().unwrap()[0];
        assert!((length - p["trajectory_length"].as_f64().unwrap()).abs() < 1e-6);
        let poses = p["poses"].as_array().unwrap();
        let n = poses.len();
        for (k, q) in poses.iter().enumerate() {
            let q: Vec<f64> = q
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let want = at_arc(&samples, length * (k + 1) as f64 / n as f64);
            // interior poses: the simulation (RK4) interpolated between samples ≤ 2.5 cm apart;
            // the last: the exact grid state, within the solver's tolerances (1 mm, 0.01 rad)
            let (tol_xy, tol_yaw) = if k + 1 == n {
                (1.1e-3, 0.011)
            } else {
                (1e-5, 1e-5)
            };
            assert!(
                (q[0] - want[0]).abs() < tol_xy && (q[1] - want[1]).abs() < tol_xy,
                "pose {k}: {q:?} vs integrated {want:?}"
            );
            let dyaw = (q[2] - want[2]).rem_euclid(TAU);
            assert!(
                dyaw.min(TAU - dyaw) < tol_yaw,
                "pose {k}: yaw {} vs {}",
                q[2],
                want[2]
            );
        }
    }
}

#[test]
fn nav2_file_meets_every_loader_assumption_uniform_headings() {
    let (_, l) = lattice(spec(UNIFORM8, ""));
    let v = check_nav2(&output::nav2_json(&l, "2026-12-16").unwrap());
    assert_eq!(v["lattice_metadata"]["num_of_headings"], 8);
    check_poses_are_the_motion(&v);
}

#[test]
fn nav2_file_meets_every_loader_assumption_nav2_sixteen_headings() {
    let (_, l) = lattice(spec(NAV2_16, ""));
    let v = check_nav2(&output::nav2_json(&l, "2026-12-16").unwrap());
    let a = v["lattice_metadata"]["heading_angles"].as_array().unwrap();
    assert!((a[1].as_f64().unwrap() - 0.5_f64.atan()).abs() < 1e-12); // atan2(1, 2)
    check_poses_are_the_motion(&v);
    // the file records the vehicle and its speed
    assert_eq!(v["lattice_metadata"]["vehicle"], "rocky7");
    assert_eq!(v["lattice_metadata"]["start_speed_m_s"], 0.5);
}

#[test]
fn every_primitive_is_within_the_steering_limit_and_a_tighter_limit_drops_some() {
    let (_, wide) = lattice(spec(UNIFORM8, ""));
    let limit = 60_f64.to_radians();
    assert!(
        wide.primitives
            .iter()
            .all(|p| p.metrics.max_steer_rad <= limit + 1e-9)
    );
    // the vehicle's turning radius at 60°: 0.2 + 0.40875 / tan 60°
    assert!((wide.turning_radius_m - (0.2 + 0.40875 / limit.tan())).abs() < 1e-12);
    let (_, tight) = lattice(spec(UNIFORM8, "[limits]\nmax_steer_rad = 0.45\n"));
    assert!(
        tight
            .primitives
            .iter()
            .all(|p| p.metrics.max_steer_rad <= 0.45 + 1e-9)
    );
    assert!(
        tight.stats.feasible < wide.stats.feasible,
        "{:?} vs {:?}",
        tight.stats,
        wide.stats
    );
}

#[test]
fn images_under_symmetries_are_re_simulated_and_match() {
    let (problem, l) = lattice(spec(UNIFORM8, ""));
    // 8 uniform headings: 0 and 45° are the representatives, the other six images
    let reps: std::collections::BTreeSet<usize> = problem
        .assignments()
        .iter()
        .map(|a| a.representative)
        .collect();
    assert_eq!(reps.into_iter().collect::<Vec<_>>(), vec![0, 1]);
    assert!(l.stats.mirrored > 0);
    assert!(
        l.stats.max_mirror_deviation < 1e-9,
        "{}",
        l.stats.max_mirror_deviation
    );
    // heading 2 (90°) holds heading 0's primitives turned by a quarter: (dx, dy) -> (-dy, dx)
    let of = |h: usize| -> Vec<[i64; 3]> {
        let mut v: Vec<[i64; 3]> = l
            .primitives
            .iter()
            .filter(|p| p.start_angle_index == h)
            .map(|p| [p.end_cell[0], p.end_cell[1], p.end_angle_index as i64])
            .collect();
        v.sort_unstable();
        v
    };
    let mut turned: Vec<[i64; 3]> = of(0)
        .iter()
        .map(|e| [-e[1], e[0], (e[2] + 2) % 8])
        .collect();
    turned.sort_unstable();
    assert_eq!(turned, of(2));
    // heading 0 is mirror symmetric itself: (dx, dy, e) -> (dx, -dy, -e)
    let mut mirrored: Vec<[i64; 3]> = of(0)
        .iter()
        .map(|e| [e[0], -e[1], (8 - e[2]) % 8])
        .collect();
    mirrored.sort_unstable();
    assert_eq!(mirrored, of(0));
}

#[test]
fn distinct_lattices_have_no_primitive_through_a_shorter_ones_end() {
    let (_, all) = lattice(spec(UNIFORM8, "[filters]\ndistinct = false\n"));
    let (_, distinct) = lattice(spec(UNIFORM8, ""));
    assert!(distinct.primitives.len() < all.primitives.len());
    let res = distinct.resolution_m;
    for h in 0..8 {
        let prims: Vec<_> = distinct
            .primitives
            .iter()
            .filter(|p| p.start_angle_index == h)
            .collect();
        for a in &prims {
            for b in &prims {
                if b.metrics.length_m >= a.metrics.length_m {
                    continue;
                }
                let end = b.poses.last().unwrap();
                let n = a.poses.len();
                for q in &a.poses[..n - 1] {
                    let close = (q[0] - end[0]).hypot(q[1] - end[1]) < 0.25 * res;
                    let dyaw = (q[2] - end[2]).rem_euclid(TAU);
                    assert!(
                        !(close && dyaw.min(TAU - dyaw) < 0.1),
                        "heading {h}: a primitive passes through another's end"
                    );
                }
            }
        }
    }
}

/// SBPL's CONTXY2DISC.
fn cont_to_disc(x: f64, cell: f64) -> i64 {
    if x >= 0.0 {
        (x / cell) as i64
    } else {
        (x / cell) as i64 - 1
    }
}

/// SBPL's ContTheta2Disc for uniform headings.
fn theta_to_disc(theta: f64, n: usize) -> usize {
    let bin = TAU / n as f64;
    ((theta + bin / 2.0).rem_euclid(TAU) / TAU * n as f64) as usize % n
}

/// Reads an .mprim as SBPL's `ReadMotionPrimitives` does (token by token) and checks its
/// rules; returns (numberofangles, primitives per heading).
pub(crate) fn check_sbpl(text: &str, res: f64) -> (usize, Vec<usize>) {
    let mut t2 = text.split_whitespace();
    assert_eq!(t2.next(), Some("resolution_m:"));
    let r: f64 = t2.next().unwrap().parse().unwrap();
    assert!(
        (r - res).abs() < 1e-7,
        "resolution_m must equal the cell size"
    );
    assert_eq!(t2.next(), Some("numberofangles:"));
    let n: usize = t2.next().unwrap().parse().unwrap();
    assert_eq!(t2.next(), Some("totalnumberofprimitives:"));
    let total: usize = t2.next().unwrap().parse().unwrap();
    assert_eq!(
        total % n,
        0,
        "motion primitives must be uniform across actions"
    );
    let mut counts = vec![0usize; n];
    for _ in 0..total {
        assert_eq!(t2.next(), Some("primID:"));
        let _id: usize = t2.next().unwrap().parse().unwrap();
        assert_eq!(t2.next(), Some("startangle_c:"));
        let start: usize = t2.next().unwrap().parse().unwrap();
        assert_eq!(t2.next(), Some("endpose_c:"));
        let ex: i64 = t2.next().unwrap().parse().unwrap();
        let ey: i64 = t2.next().unwrap().parse().unwrap();
        let et: i64 = t2.next().unwrap().parse().unwrap();
        let et = et.rem_euclid(n as i64) as usize;
        assert_eq!(t2.next(), Some("additionalactioncostmult:"));
        let _mult: i64 = t2.next().unwrap().parse().unwrap();
        assert_eq!(t2.next(), Some("intermediateposes:"));
        let m: usize = t2.next().unwrap().parse().unwrap();
        let mut poses = Vec::with_capacity(m);
        for _ in 0..m {
            let x: f64 = t2.next().unwrap().parse().unwrap();
            let y: f64 = t2.next().unwrap().parse().unwrap();
            let th: f64 = t2.next().unwrap().parse().unwrap();
            poses.push([x, y, th]);
        }
        // the start pose is included
        assert_eq!(&poses[0][..2], &[0.0, 0.0]);
        assert_eq!(theta_to_disc(poses[0][2], n), start);
        // the last pose, from the start cell's centre, discretises back to endpose_c
        let last = poses[m - 1];
        let centre = 0.5 * res; // DISCXY2CONT(0)
        assert_eq!(cont_to_disc(centre + last[0], res), ex);
        assert_eq!(cont_to_disc(centre + last[1], res), ey);
        assert_eq!(theta_to_disc(last[2], n), et);
        counts[start] += 1;
    }
    assert_eq!(t2.next(), None, "trailing tokens");
    (n, counts)
}

#[test]
fn sbpl_file_meets_every_loader_assumption() {
    let (_, l) = lattice(spec(UNIFORM8, "[filters]\nmax_per_heading = 6\n"));
    let text = output::sbpl_mprim(&l).unwrap();
    let (n, counts) = check_sbpl(&text, 0.25);
    assert_eq!(n, 8);
    assert!(counts.iter().all(|c| *c == 6), "{counts:?}");
}

#[test]
fn sbpl_refuses_unequal_counts_with_advice() {
    let (_, l): (_, Lattice) = lattice(spec(UNIFORM8, ""));
    let counts = l.counts_per_heading();
    if counts.iter().all(|c| *c == counts[0]) {
        return; // nothing to refuse for this set
    }
    let err = output::sbpl_mprim(&l).unwrap_err();
    assert!(matches!(err, LatticeError::SbplCounts { .. }));
    assert!(err.to_string().contains("max_per_heading"));
}

#[test]
fn csv_has_one_row_per_primitive_and_documented_columns() {
    let (_, l) = lattice(spec(UNIFORM8, ""));
    let text = output::flat_csv(&l).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), output::FLAT_CSV_COLUMNS.join(","));
    assert_eq!(lines.count(), l.primitives.len());
}
