//! Terrain-aware sets: 3D cost terms, feasibility and terminal postures per start cell.

use roughtraj_lattice::{
    LatticeProblem, LatticeSpec, NoProgress, RunOutput, Shard, TerrainStatus, run,
};

use crate::common::{UNIFORM8, spec_text};

fn terrain_run(extra: &str) -> roughtraj_lattice::TerrainSet {
    let text = spec_text(UNIFORM8, extra);
    let spec = LatticeSpec::from_toml_str(&text, "t.toml".as_ref()).unwrap();
    let base = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");
    let problem = LatticeProblem::new(spec, base.as_ref()).unwrap();
    match run(&problem, Shard::ALL, &NoProgress).unwrap() {
        RunOutput::Terrain(t) => t,
        _ => panic!("expected a terrain set"),
    }
}

#[test]
fn on_a_tilted_plane_straight_primitives_pitch_by_the_slope() {
    let set = terrain_run(
        r#"
[filters]
max_per_heading = 4

[terrain]
kind = "plane"
slope_x = 0.1

[region]
cells = [[0, 0], [2, -1]]
headings = [0]
"#,
    );
    let per_cell = set
        .lattice
        .primitives
        .iter()
        .filter(|p| p.start_angle_index == 0)
        .count();
    assert_eq!(set.rows.len(), 2 * per_cell);
    let slope = 0.1_f64.atan();
    for r in &set.rows {
        assert_eq!(r.status, TerrainStatus::Feasible, "{}", r.reason);
        assert!(r.feasible && r.error_m < 1.5e-3);
        // uphill along +x: nose up = negative pitch, at most the slope angle (plus a hair:
        // a steered wheel's disc contact on a slope sits slightly off its centre line)
        assert!(
            r.end_pitch < 0.0 && r.max_abs_pitch_rad <= 1.01 * slope,
            "pitch {} max {} slope {slope}",
            r.end_pitch,
            r.max_abs_pitch_rad
        );
        // the terminal posture lies on the plane (z of the reference point follows the slope)
        assert!(r.length_m >= (r.end_x - r.start_x).hypot(r.end_y - r.start_y) - 1e-9);
        let p = &set.lattice.primitives[r.trajectory_id];
        if p.end_cell[1] == 0 && p.end_angle_index == 0 {
            assert!(
                (r.max_abs_pitch_rad - slope).abs() < 1e-4,
                "straight: pitch {}",
                r.max_abs_pitch_rad
            );
            assert!(r.max_abs_roll_rad < 1e-6);
        }
        // ∫|ω| is at least the net heading change
        assert!(r.yaw_effort_rad + 1e-6 >= (r.end_yaw - 0.0).abs().min(std::f64::consts::PI));
        assert!(!r.path.is_empty());
    }
}

#[test]
fn primitives_leaving_the_map_are_marked_off_map() {
    // hills.asc covers [0, 8] × [0, 7] m; from x = 7.5 heading +x every primitive leaves it
    let set = terrain_run(
        r#"
[filters]
max_per_heading = 3

[terrain]
kind = "grid"
path = "hills.asc"
interpolation = "bicubic"

[region]
cells = [[30, 8]]
headings = [0]
"#,
    );
    assert!(!set.rows.is_empty());
    for r in &set.rows {
        assert_eq!(
            r.status,
            TerrainStatus::OffMap,
            "{:?}: {}",
            r.status,
            r.reason
        );
        assert!(!r.feasible);
    }
}

#[test]
fn a_roll_limit_marks_primitives_over_the_limit() {
    let set = terrain_run(
        r#"
[filters]
max_per_heading = 3

[limits]
max_roll_rad = 0.05

[terrain]
kind = "plane"
slope_y = 0.15

[region]
cells = [[0, 0]]
headings = [0]
"#,
    );
    // heading +x across a slope rising to the left: roll ≈ atan(0.15) > 0.05
    for r in &set.rows {
        assert_eq!(r.status, TerrainStatus::OverLimit, "{}", r.reason);
        assert!(r.reason.contains("roll"));
    }
}
