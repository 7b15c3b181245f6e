//! Lookup tables of solved goals: the file round trip, interpolation, the mirror symmetry
//! (checked against the forward simulator, independently of the solver), and the seeding's
//! effect on the iteration count.

use std::sync::OnceLock;

use roughtraj::actuator::BodyVelocity;
use roughtraj::forward::{Controls, PolynomialControls, SimOptions, Simulator, SpeedProfile};
use roughtraj::forward::{IdentityActuation, Integrator, StartState, TerrainMode};
use roughtraj::inverse::{Goal, TerminalError};
use roughtraj::suspension::PlanarPose;
use roughtraj::terrain::Plane;
use roughtraj_lattice::lut::{CellSource, LUT_SYMMETRY_TOLERANCE, Lut};
use roughtraj_lattice::{LatticeError, LatticeProblem, LatticeSpec, NoProgress};

use crate::common::{UNIFORM8, spec_text};

const LUT: &str = r#"
[lut]
x_m = { min = -2.0, max = 6.0, count = 17 }
y_m = { min = -4.0, max = 4.0, count = 17 }
yaw_rad = { min = -3.141592653589793, max = 3.141592653589793, count = 17 }
symmetry_checks = 40
"#;

fn problem(lut: &str) -> LatticeProblem {
    let text = spec_text(UNIFORM8, lut).replace("start_speed_m_s = 0.5", "start_speed_m_s = 1.0");
    let spec = LatticeSpec::from_toml_str(&text, "lut.toml".as_ref()).unwrap();
    LatticeProblem::new(spec, ".".as_ref()).unwrap()
}

/// The table of [`LUT`], built once for every test.
fn table() -> (LatticeProblem, Lut) {
    static TABLE: OnceLock<Lut> = OnceLock::new();
    let p = problem(LUT);
    let t = TABLE
        .get_or_init(|| Lut::build(&p, &NoProgress).unwrap())
        .clone();
    (p, t)
}

fn start(v0: f64, omega0: f64) -> StartState {
    StartState::new(
        PlanarPose {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        },
        BodyVelocity::new(v0, omega0),
    )
}

fn goal_of(values: [f64; 5]) -> Goal {
    Goal {
        x: values[0],
        y: values[1],
        yaw: values[2],
        v: values[3],
        omega: 0.0,
    }
}

#[test]
fn a_table_covers_all_four_quadrants_and_mostly_converges() {
    let (_, t) = table();
    let s = t.stats;
    assert_eq!(s.cells, 17 * 17 * 17);
    assert_eq!(s.solved + s.mirrored, s.cells);
    // The mirror plane y = 0 holds 17·17 nodes; of those, the yaw ≥ 0 ones are canonical.
    assert_eq!(s.solved, (17 * 17 * 17 - 17 * 17) / 2 + 17 * 9);
    assert!(s.from_neighbour > s.from_closed_form, "{s:?}");
    assert!(s.converged as f64 > 0.8 * s.cells as f64, "{s:?}");
    for quadrant in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let n = t
            .cells
            .iter()
            .enumerate()
            .filter(|(k, c)| {
                let v = t.axes.values(t.axes.node(*k));
                c.converged() && v[0] * quadrant.0 > 0.0 && v[1] * quadrant.1 > 0.0
            })
            .count();
        assert!(n > 100, "quadrant {quadrant:?}: {n} converged nodes");
    }
}

#[test]
fn the_table_file_round_trips_exactly() {
    let (_, t) = table();
    let json = t.to_json().unwrap();
    let back = Lut::from_json_str(&json, "t.json".as_ref()).unwrap();
    assert_eq!(back, t);
    let csv = t.to_csv().unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "cell,x_m,y_m,yaw_rad,start_speed_m_s,start_yaw_rate_rad_s,status,source,from,iterations,omega_1_rad_s2,omega_2_rad_s3,omega_3_rad_s4,t_f_s"
    );
    assert_eq!(lines.count(), t.cells.len());
    // A file of another shape is a typed error naming the problem.
    let mut bad = t.clone();
    bad.cells.pop();
    let e = Lut::from_json_str(&bad.to_json().unwrap(), "bad.json".as_ref()).unwrap_err();
    assert!(e.to_string().contains("cells"), "{e}");
    let e = Lut::from_json_str("{}", "empty.json".as_ref()).unwrap_err();
    assert!(matches!(e, LatticeError::Parse { .. }), "{e}");
}

#[test]
fn interpolation_is_exact_at_the_nodes_and_linear_along_an_edge() {
    let (_, t) = table();
    let mut checked_nodes = 0;
    let mut checked_edges = 0;
    for (k, c) in t.cells.iter().enumerate() {
        if !c.converged() {
            continue;
        }
        let node = t.axes.node(k);
        let v = t.axes.values(node);
        let seed = t.seed(&goal_of(v), BodyVelocity::new(v[3], v[4])).unwrap();
        assert_eq!(seed, c.params, "node {k}");
        checked_nodes += 1;
        // Along +x to the next node: the seed is the linear blend of the two ends.
        if node[0] + 1 < t.axes.x_m.count {
            let mut next = node;
            next[0] += 1;
            let d = &t.cells[t.axes.index(next)];
            if !d.converged() {
                continue;
            }
            let x1 = t.axes.values(next)[0];
            for f in [0.25, 0.5, 0.9] {
                let q = [v[0] + f * (x1 - v[0]), v[1], v[2], v[3], v[4]];
                let s = t.seed(&goal_of(q), BodyVelocity::new(v[3], v[4])).unwrap();
                for (i, got) in s.iter().enumerate() {
                    let want = (1.0 - f) * c.params[i] + f * d.params[i];
                    assert!(
                        (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                        "node {k}, f {f}, param {i}: {got} vs {want}"
                    );
                }
            }
            checked_edges += 1;
        }
    }
    assert!(checked_nodes > 4000 && checked_edges > 3500);
}

#[test]
fn mirrored_nodes_are_solved_too_and_equal_the_mirror_images() {
    let (p, t) = table();
    let s = t.stats;
    assert_eq!(s.symmetry_checked, 40);
    // Almost every checked node's own solve lands on the mirror image (a few hard goals may
    // take another Newton path: the yaw error's wrap is symmetric only to round-off).
    assert!(s.symmetry_mismatches <= 2, "{s:?}");
    assert!(
        s.max_symmetry_deviation <= LUT_SYMMETRY_TOLERANCE,
        "{}",
        s.max_symmetry_deviation
    );
    // Independently of the solver: every mirrored node's controls, driven through the flat
    // forward simulator, reach that node's goal within the flat tolerances.
    let mut sim = Simulator::new(
        p.vehicle().settler(),
        IdentityActuation,
        SimOptions {
            integrator: Integrator::Rk4,
            terrain_mode: TerrainMode::Flat,
            max_ds_m: 0.01,
            ..SimOptions::default()
        },
    )
    .unwrap();
    let o = p.flat_generator().options();
    let mut tol = o.tolerances;
    tol.x_m *= 20.0 * o.flat.tolerance_factor;
    tol.y_m *= 20.0 * o.flat.tolerance_factor;
    tol.yaw_rad *= 20.0 * o.flat.tolerance_factor;
    let mut mirrored = 0;
    for (k, c) in t.cells.iter().enumerate() {
        if c.source != CellSource::Mirror || !c.converged() {
            continue;
        }
        let v = t.axes.values(t.axes.node(k));
        let st = start(v[3], v[4]);
        let goal = goal_of(v);
        let mut controls = PolynomialControls::new(
            v[3],
            v[4],
            3,
            SpeedProfile::TerminalSpeed { v_f: goal.v },
            1.0,
        )
        .unwrap();
        controls.set_params(&c.params).unwrap();
        let traj = sim
            .simulate_trajectory(&Plane::FLAT, &st, &controls, None)
            .unwrap();
        let err = TerminalError::between(traj.terminal().unwrap(), st.pose, &goal);
        assert!(
            err.x.abs() < tol.x_m && err.y.abs() < tol.y_m && err.yaw.abs() < tol.yaw_rad,
            "node {k} {v:?}: {err:?}"
        );
        mirrored += 1;
    }
    assert!(mirrored > 2000, "{mirrored}");
}

#[test]
fn a_seeded_solve_needs_fewer_iterations_than_the_closed_form_guess() {
    let (p, t) = table();
    let mut g = p.flat_generator().clone();
    // 24 goals between the nodes, all around the vehicle (a deterministic scatter).
    let (mut cold, mut seeded, mut n_cold, mut n_seeded) = (0usize, 0usize, 0usize, 0usize);
    for i in 0..24 {
        let a = i as f64 * 2.399_963; // golden angle
        let r = 1.5 + 2.0 * ((i as f64 * 0.618_034) % 1.0);
        let goal = Goal {
            x: 1.5 + r * a.cos(),
            y: r * a.sin(),
            yaw: ((i as f64 * 1.3) % 4.0) - 2.0,
            v: 1.0,
            omega: 0.0,
        };
        let st = start(1.0, 0.0);
        if let Ok(s) = g.solve_flat(&st, &goal)
            && s.converged()
        {
            cold += s.iterations;
            n_cold += 1;
        }
        if let Ok(s) = t.solve_flat(&mut g, &st, &goal)
            && s.converged()
        {
            seeded += s.iterations;
            n_seeded += 1;
        }
    }
    assert!(
        n_seeded >= n_cold,
        "seeded {n_seeded}, cold {n_cold} converged"
    );
    let (mc, ms) = (cold as f64 / n_cold as f64, seeded as f64 / n_seeded as f64);
    assert!(ms < mc, "mean iterations seeded {ms:.2}, cold {mc:.2}");
}

#[test]
fn lut_specs_are_validated_with_the_field_named() {
    let bad = |lut: &str| {
        let text = spec_text(UNIFORM8, lut);
        LatticeSpec::from_toml_str(&text, "lut.toml".as_ref())
            .unwrap_err()
            .to_string()
    };
    let e = bad(
        "[lut]\nx_m = { min = 1.0, max = 5.0, count = 5 }\ny_m = { min = 0.0, max = 2.0, count = 3 }\nyaw_rad = { min = -1.0, max = 1.0, count = 3 }",
    );
    assert!(e.contains("lut.y_m") && e.contains("symmetric"), "{e}");
    let e = bad(
        "[lut]\nx_m = { min = 1.0, max = 5.0, count = 5 }\ny_m = { min = -2.0, max = 2.0, count = 3 }\nyaw_rad = { min = -4.0, max = 4.0, count = 3 }",
    );
    assert!(e.contains("lut.yaw_rad"), "{e}");
    let e = bad(
        "[lut]\nx_m = { min = 5.0, max = 1.0, count = 5 }\ny_m = { min = -2.0, max = 2.0, count = 3 }\nyaw_rad = { min = -1.0, max = 1.0, count = 3 }",
    );
    assert!(e.contains("lut.x_m"), "{e}");
    let e = bad(
        "[lut]\nx_m = { min = 1.0, max = 5.0, count = 5 }\ny_m = { min = -2.0, max = 2.0, count = 3 }\nyaw_rad = { min = -1.0, max = 1.0, count = 3 }\nstart_speed_m_s = { min = 0.0, max = 1.0, count = 2 }",
    );
    assert!(e.contains("lut.start_speed_m_s"), "{e}");
    let e = bad(
        "[lut]\nx_m = { min = 1.0, max = 5.0, count = 5 }\ny_m = { min = -2.0, max = 2.0, count = 3 }\nyaw_rad = { min = -1.0, max = 1.0, count = 3 }\ncolour = 3",
    );
    assert!(e.contains("colour"), "{e}");
}

#[test]
fn speed_and_yaw_rate_axes_seed_solves_from_moving_turning_starts() {
    let p = problem(
        r#"
[lut]
x_m = { min = 1.0, max = 5.0, count = 5 }
y_m = { min = -2.0, max = 2.0, count = 5 }
yaw_rad = { min = -1.5, max = 1.5, count = 5 }
start_speed_m_s = { min = 0.5, max = 1.5, count = 3 }
start_yaw_rate_rad_s = { min = -0.4, max = 0.4, count = 3 }
symmetry_checks = 20
"#,
    );
    let t = Lut::build(&p, &NoProgress).unwrap();
    assert_eq!(t.cells.len(), 5 * 5 * 5 * 3 * 3);
    assert_eq!(t.stats.symmetry_checked, 20);
    let mut g = p.flat_generator().clone();
    let st = start(0.8, -0.25);
    let goal = Goal {
        x: 3.3,
        y: -0.9,
        yaw: -0.7,
        v: 0.8,
        omega: 0.0,
    };
    let seeded = t.solve_flat(&mut g, &st, &goal).unwrap();
    assert!(seeded.converged());
    assert!(
        (seeded.controls.v0() - 0.8).abs() < 1e-15
            && (seeded.controls.omega0() + 0.25).abs() < 1e-15
    );
    assert!(seeded.controls.duration() > 0.0);
}
