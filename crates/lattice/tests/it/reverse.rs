//! Reverse primitives (`[motion] reverse = true`): each is the point reflection of a forward
//! primitive of the same start heading, its poses are the motion it drives, and the planners'
//! loader assumptions still hold.

use roughtraj::forward::{Simulator, StartState};
use roughtraj::inverse::Goal;
use roughtraj::suspension::PlanarPose;
use roughtraj::terrain::Plane;
use roughtraj_lattice::{
    Direction, Lattice, LatticeError, LatticeProblem, LatticeSpec, NoProgress, RunOutput, Shard,
    TerrainStatus, output, run,
};

use crate::common::{NAV2_16, UNIFORM8, lattice, spec_text};
use crate::formats::{check_poses_are_the_motion, check_sbpl};

/// The small spec of `common` with `motion` lines added to its `[motion]` table.
fn reverse_text(headings: &str, motion: &str, extra: &str) -> String {
    spec_text(headings, extra).replace(
        "start_speed_m_s = 0.5\n",
        &format!("start_speed_m_s = 0.5\n{motion}\n"),
    )
}

fn reverse_spec(headings: &str, motion: &str, extra: &str) -> LatticeSpec {
    LatticeSpec::from_toml_str(&reverse_text(headings, motion, extra), "test.toml".as_ref())
        .unwrap()
}

/// Per heading: the forward primitives, then the reverse ones, in the same order.
fn split(
    l: &Lattice,
    h: usize,
) -> (
    Vec<&roughtraj_lattice::Primitive>,
    Vec<&roughtraj_lattice::Primitive>,
) {
    let of: Vec<_> = l
        .primitives
        .iter()
        .filter(|p| p.start_angle_index == h)
        .collect();
    let n = of.len() / 2;
    assert_eq!(
        2 * n,
        of.len(),
        "heading {h}: as many reverse as forward primitives"
    );
    assert!(of[..n].iter().all(|p| p.direction == Direction::Forward));
    assert!(of[n..].iter().all(|p| p.direction == Direction::Reverse));
    (of[..n].to_vec(), of[n..].to_vec())
}

#[test]
fn reverse_primitives_are_the_point_reflection_of_the_forward_ones() {
    // Derivation: with v ↦ −v and ω kept, ψ(t) = ψ0 + ∫ω is unchanged and
    // (x', y') = v (cos ψ, sin ψ) changes sign, so the motion relative to the start is
    // (x, y, ψ) ↦ (−x, −y, ψ): the end cell (dx, dy) ↦ (−dx, −dy), the end heading kept.
    let (_, forward_only) = lattice(reverse_spec(UNIFORM8, "", ""));
    let (_, l) = lattice(reverse_spec(UNIFORM8, "reverse = true", ""));
    assert_eq!(l.primitives.len(), 2 * forward_only.primitives.len());
    assert_eq!(l.stats.reversed, forward_only.primitives.len());
    assert!(
        l.stats.max_reverse_deviation < 1e-12,
        "{}",
        l.stats.max_reverse_deviation
    );
    for (k, p) in l.primitives.iter().enumerate() {
        assert_eq!(p.trajectory_id, k);
    }
    let mut fwd_iter = forward_only.primitives.iter();
    for h in 0..l.heading_angles.len() {
        let (fwd, rev) = split(&l, h);
        for (f, r) in fwd.iter().zip(&rev) {
            // the forward primitives are those of a lattice without reverse, bit for bit
            let alone = fwd_iter.next().unwrap();
            assert_eq!(f.poses, alone.poses);
            assert_eq!(f.controls, alone.controls);
            assert_eq!(r.end_cell, [-f.end_cell[0], -f.end_cell[1]]);
            assert_eq!(r.end_angle_index, f.end_angle_index);
            assert_eq!(r.left_turn, f.left_turn);
            assert_eq!(r.controls, f.controls.reversed());
            assert!(r.controls.v0 < 0.0 && r.controls.tied_v_f.unwrap() < 0.0);
            assert_eq!(r.poses.len(), f.poses.len());
            for (a, b) in f.poses.iter().zip(&r.poses) {
                assert!(
                    (a[0] + b[0]).abs() < 1e-9 && (a[1] + b[1]).abs() < 1e-9,
                    "{a:?} {b:?}"
                );
                let d = (a[2] - b[2]).rem_euclid(std::f64::consts::TAU);
                assert!(d.min(std::f64::consts::TAU - d) < 1e-9, "{a:?} {b:?}");
            }
            let (mf, mr) = (&f.metrics, &r.metrics);
            assert!((mf.length_m - mr.length_m).abs() < 1e-12);
            assert!((mf.tightest_radius_m - mr.tightest_radius_m).abs() < 1e-9);
            // backing up, the inner and outer front wheels swap: the largest angle is the same
            assert!((mf.max_steer_rad - mr.max_steer_rad).abs() < 1e-12);
            assert!(mr.max_steer_rad < std::f64::consts::FRAC_PI_2);
        }
    }
    assert!(fwd_iter.next().is_none());
}

#[test]
fn reverse_poses_are_the_motion_integrated_independently() {
    // Nav2-shaped document of our lattice, checked by the independent RK4 of formats.rs.
    let (_, l) = lattice(reverse_spec(NAV2_16, "reverse = true", ""));
    let doc = serde_json::json!({
        "lattice_metadata": { "heading_angles": l.heading_angles },
        "primitives": l.primitives.iter().map(|p| serde_json::json!({
            "start_angle_index": p.start_angle_index,
            "controls": p.controls,
            "poses": p.poses,
            "trajectory_length": p.metrics.length_m,
        })).collect::<Vec<_>>(),
    });
    check_poses_are_the_motion(&doc);
    // and a reverse primitive does drive backwards: its first pose lies behind the start
    for p in l
        .primitives
        .iter()
        .filter(|p| p.direction == Direction::Reverse)
    {
        let h = l.heading_angles[p.start_angle_index];
        let q = p.poses[0];
        assert!(
            q[0] * h.cos() + q[1] * h.sin() < 0.0,
            "{q:?} from heading {h}"
        );
    }
}

#[test]
fn the_lateral_mirror_of_a_reverse_primitive_is_x_and_yaw_negated() {
    // Reversal R: (x, y, ψ) ↦ (−x, −y, ψ) with (v, ω) ↦ (−v, ω). The lateral mirror M:
    // (x, y, ψ) ↦ (x, −y, −ψ) with ω ↦ −ω. Their composition: (x, y, ψ) ↦ (−x, y, −ψ) with
    // (v, ω) ↦ (−v, −ω) — a forward goal (x, y, ψ) is reached backwards at (−x, y, −ψ).
    // Checked with Rocky 7's drive and steering lags (the actuators must be symmetric too).
    let actuation = "[vehicle.actuation]\ndrive_tau_s = 0.1\nsteer_tau_s = 0.2\n";
    let (problem, l) = lattice(reverse_spec(UNIFORM8, "reverse = true", actuation));
    assert!(
        l.stats.max_reverse_deviation < 1e-9,
        "{}",
        l.stats.max_reverse_deviation
    );
    let vehicle = problem.vehicle();
    let mut sim = Simulator::new(
        vehicle.settler(),
        vehicle.actuation.clone(),
        *problem.check_options(),
    )
    .unwrap();
    let mut checked = 0;
    for f in l.primitives.iter().filter(|p| {
        p.start_angle_index == 0 && p.direction == Direction::Forward && p.end_cell[1] != 0
    }) {
        let run = |record: &roughtraj_lattice::ControlRecord, v: f64, sim: &mut Simulator<_, _>| {
            let start = StartState::new(
                PlanarPose {
                    x: 0.0,
                    y: 0.0,
                    yaw: 0.0,
                },
                roughtraj::actuator::BodyVelocity::new(v, record.omega0),
            );
            let c = record.controls().unwrap();
            *sim.simulate_trajectory(&Plane::FLAT, &start, &c, None)
                .unwrap()
                .terminal()
                .unwrap()
        };
        let e = run(&f.controls, 0.5, &mut sim);
        let m = run(&f.controls.reversed().mirrored(), -0.5, &mut sim);
        assert!(
            (m.x + e.x).abs() < 1e-9 && (m.y - e.y).abs() < 1e-9,
            "{e:?} {m:?}"
        );
        assert!((m.yaw + e.yaw).abs() < 1e-9, "{e:?} {m:?}");
        // and the goal (−x, y, −ψ) solved backwards from scratch lands on the same controls
        let goal = Goal {
            x: -e.x,
            y: e.y,
            yaw: -e.yaw,
            v: -0.5,
            omega: 0.0,
        };
        let mut g = problem.flat_generator().clone();
        let start = StartState::new(
            PlanarPose {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            },
            roughtraj::actuator::BodyVelocity::new(-0.5, 0.0),
        );
        let sol = g.generate(&Plane::FLAT, &start, &goal).unwrap();
        let want = f.controls.reversed().mirrored();
        let got = roughtraj_lattice::ControlRecord::of(sol.controls());
        let t_f = want.duration();
        assert!(
            (got.duration() - t_f).abs() < 1e-2 * t_f,
            "{got:?} vs {want:?}"
        );
        checked += 1;
    }
    assert!(checked > 0);
}

#[test]
fn sbpl_with_reverse_meets_the_loader_assumptions_and_costs_backing_up() {
    let (_, l) = lattice(reverse_spec(
        UNIFORM8,
        "reverse = true\nreverse_cost_multiplier = 3",
        "[filters]\nmax_per_heading = 4\n",
    ));
    let text = output::sbpl_mprim(&l).unwrap();
    let (n, counts) = check_sbpl(&text, 0.25);
    assert_eq!(n, 8);
    assert!(counts.iter().all(|c| *c == 8), "{counts:?}");
    let mults: Vec<&str> = text
        .lines()
        .filter_map(|s| s.strip_prefix("additionalactioncostmult: "))
        .collect();
    assert_eq!(mults.len(), l.primitives.len());
    for (p, m) in l.primitives.iter().zip(&mults) {
        let want = if p.direction == Direction::Reverse {
            "3"
        } else {
            "1"
        };
        assert_eq!(*m, want);
    }
    // the default multiplier is SBPL's own generator's backwardcostmult
    let (_, d) = lattice(reverse_spec(
        UNIFORM8,
        "reverse = true",
        "[filters]\nmax_per_heading = 4\n",
    ));
    assert_eq!(d.reverse_cost_multiplier, 5);
    assert!(
        output::sbpl_mprim(&d)
            .unwrap()
            .contains("additionalactioncostmult: 5\n")
    );
}

#[test]
fn nav2_refuses_reverse_primitives_and_says_how_nav2_backs_up() {
    let (_, l) = lattice(reverse_spec(UNIFORM8, "reverse = true", ""));
    let err = output::nav2_json(&l, "2026-12-16").unwrap_err();
    assert!(matches!(
        err,
        LatticeError::Invalid {
            field: "motion.reverse",
            ..
        }
    ));
    assert!(err.to_string().contains("allow_reverse_expansion"), "{err}");
}

#[test]
fn csv_and_json_carry_the_direction() {
    let (problem, l) = lattice(reverse_spec(UNIFORM8, "reverse = true", ""));
    let text = output::flat_csv(&l).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"direction"));
    let dirs: Vec<String> = lines
        .map(|r| r.rsplit(',').next().unwrap().to_string())
        .collect();
    assert_eq!(dirs.len(), l.primitives.len());
    let reverse = dirs.iter().filter(|d| *d == "reverse").count();
    assert_eq!(2 * reverse, dirs.len());
    assert!(dirs.iter().all(|d| d == "reverse" || d == "forward"));
    let json = output::json(problem.spec(), &l, None).unwrap();
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(
        v["lattice"]["primitives"]
            .as_array()
            .unwrap()
            .last()
            .unwrap()["direction"],
        "reverse"
    );
    assert_eq!(v["spec"]["motion"]["reverse"], true);
}

#[test]
fn reverse_specs_are_validated() {
    let bad = |motion: &str, extra: &str| {
        LatticeSpec::from_toml_str(&reverse_text(UNIFORM8, motion, extra), "t.toml".as_ref())
            .unwrap_err()
            .to_string()
    };
    assert!(bad("reverse_cost_multiplier = 2", "").contains("without `motion.reverse = true`"));
    assert!(bad("reverse = true\nreverse_cost_multiplier = 0", "").contains("≥ 1"));
    let lut = "[lut]\nx_m = { min = 1.0, max = 2.0, count = 2 }\ny_m = { min = -1.0, max = 1.0, count = 3 }\nyaw_rad = { min = -0.5, max = 0.5, count = 3 }\n";
    assert!(bad("reverse = true", lut).contains("forward goals only"));
    // negative speeds are refused with the way to get reverse primitives
    let text = spec_text(UNIFORM8, "").replace("start_speed_m_s = 0.5", "start_speed_m_s = -0.5");
    let err = LatticeSpec::from_toml_str(&text, "t.toml".as_ref()).unwrap_err();
    assert!(err.to_string().contains("motion.reverse = true"), "{err}");
}

#[test]
fn terrain_sets_solve_reverse_primitives_in_3d() {
    // On a plane rising along +x, backing up from heading 0 drives downhill with the nose
    // still uphill: the pitch is nose-up (negative) like the forward primitives', and the
    // straight reverse primitive ends one band radius behind the start.
    let text = reverse_text(
        UNIFORM8,
        "reverse = true",
        "[filters]\nmax_per_heading = 3\n\n[terrain]\nkind = \"plane\"\nslope_x = 0.1\n\n[region]\ncells = [[0, 0]]\nheadings = [0]\n",
    );
    let spec = LatticeSpec::from_toml_str(&text, "t.toml".as_ref()).unwrap();
    let problem = LatticeProblem::new(spec, ".".as_ref()).unwrap();
    let RunOutput::Terrain(set) = run(&problem, Shard::ALL, &NoProgress).unwrap() else {
        panic!("expected a terrain set");
    };
    assert_eq!(set.rows.len(), 6);
    let slope = 0.1_f64.atan();
    let mut straight_back = 0;
    for r in &set.rows {
        let p = &set.lattice.primitives[r.trajectory_id];
        assert_eq!(r.direction, p.direction);
        assert_eq!(r.status, TerrainStatus::Feasible, "{}", r.reason);
        assert!(r.error_m < 1.5e-3);
        let c = r.controls.as_ref().unwrap();
        assert_eq!(c.v0 < 0.0, p.direction == Direction::Reverse);
        assert!(r.end_pitch < 0.0 && r.max_abs_pitch_rad <= 1.01 * slope);
        // the 3D end lies on the end cell (the map distance shrinks by cos(slope) only in
        // the arc length, not in the goal)
        assert!((r.end_x - r.end_i as f64 * 0.25).abs() < 1.5e-3);
        assert!((r.end_y - r.end_j as f64 * 0.25).abs() < 1.5e-3);
        if p.direction == Direction::Reverse && p.end_cell[1] == 0 && p.end_angle_index == 0 {
            assert!(r.end_i < 0);
            assert!((r.max_abs_pitch_rad - slope).abs() < 1e-4);
            straight_back += 1;
        }
    }
    assert_eq!(straight_back, 1);
}
