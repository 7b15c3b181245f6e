//! Writers: Nav2 Smac State Lattice JSON, SBPL `.mprim`, and roughtraj's own CSV and JSON.

use std::fmt::Write as _;

use crate::LatticeError;
use crate::headings::normalize_0_2pi;
use crate::lattice::Lattice;
use crate::spec::LatticeSpec;
use crate::terrain::TerrainSet;

/// Serde helpers: NaN (no value) written as JSON `null` and read back as NaN.
pub mod nan_as_null {
    /// Writes NaN as `null`.
    pub fn serialize<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_nan() {
            s.serialize_none()
        } else {
            s.serialize_f64(*v)
        }
    }

    /// Reads `null` as NaN.
    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        let v: Option<f64> = serde::Deserialize::deserialize(d)?;
        Ok(v.unwrap_or(f64::NAN))
    }
}

/// Nav2's `lattice_metadata` (the keys its loader reads, and ours).
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Nav2Metadata {
    motion_model: String,
    turning_radius: f64,
    grid_resolution: f64,
    stopping_threshold: u32,
    num_of_headings: usize,
    heading_angles: Vec<f64>,
    number_of_trajectories: usize,
    // Ours (ignored by Nav2's loader):
    generator: String,
    vehicle: String,
    start_speed_m_s: f64,
    end_speed_m_s: f64,
    start_yaw_rate_rad_s: f64,
    end_yaw_rate_rad_s: f64,
    max_steer_rad: f64,
}

#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Nav2Primitive {
    trajectory_id: usize,
    start_angle_index: usize,
    end_angle_index: usize,
    left_turn: bool,
    trajectory_radius: f64,
    trajectory_length: f64,
    arc_length: f64,
    straight_length: f64,
    poses: Vec<[f64; 3]>,
    // Ours (ignored by Nav2's loader):
    duration_s: f64,
    yaw_effort_rad: f64,
    max_steer_rad: f64,
    controls: crate::ControlRecord,
    symmetry: String,
}

/// Why Nav2 gets no reverse primitives.
pub const NAV2_REVERSE_MESSAGE: &str = "Nav2's lattice file holds forward primitives only: the Smac State Lattice planner drives them backwards itself when `allow_reverse_expansion: true` is set in its parameters (the heading set is symmetric under π, as it assumes); drop `motion.reverse` for --format nav2, or write SBPL, CSV or JSON";

#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Nav2File {
    version: f64,
    date_generated: String,
    lattice_metadata: Nav2Metadata,
    primitives: Vec<Nav2Primitive>,
}

/// The Nav2 Smac State Lattice file (`lattice_filepath`) for `lattice`; `date` is
/// `YYYY-MM-DD`.
///
/// # Errors
/// [`LatticeError::Invalid`] (field `motion.reverse`) when the lattice holds reverse
/// primitives ([`NAV2_REVERSE_MESSAGE`]).
pub fn nav2_json(lattice: &Lattice, date: &str) -> Result<String, LatticeError> {
    if lattice.has_reverse() {
        return Err(LatticeError::invalid(
            "motion.reverse",
            NAV2_REVERSE_MESSAGE.to_string(),
        ));
    }
    let file = Nav2File {
        version: 1.0,
        date_generated: date.to_string(),
        lattice_metadata: Nav2Metadata {
            // Rocky 7 steers its front wheels and has no turn-in-place primitives here.
            motion_model: "ackermann".to_string(),
            turning_radius: lattice.turning_radius_m,
            grid_resolution: lattice.resolution_m,
            stopping_threshold: 0,
            num_of_headings: lattice.heading_angles.len(),
            heading_angles: lattice.heading_angles.clone(),
            number_of_trajectories: lattice.primitives.len(),
            generator: format!("roughtraj-lattice {}", env!("CARGO_PKG_VERSION")),
            vehicle: lattice.vehicle.clone(),
            start_speed_m_s: lattice.speed_m_s[0],
            end_speed_m_s: lattice.speed_m_s[1],
            start_yaw_rate_rad_s: lattice.yaw_rate_rad_s[0],
            end_yaw_rate_rad_s: lattice.yaw_rate_rad_s[1],
            max_steer_rad: lattice.limits.max_steer_rad,
        },
        primitives: lattice
            .primitives
            .iter()
            .map(|p| Nav2Primitive {
                trajectory_id: p.trajectory_id,
                start_angle_index: p.start_angle_index,
                end_angle_index: p.end_angle_index,
                left_turn: p.left_turn,
                trajectory_radius: p.metrics.tightest_radius_m,
                trajectory_length: p.metrics.length_m,
                arc_length: p.metrics.turning_length_m,
                straight_length: p.metrics.straight_length_m,
                poses: p.poses.clone(),
                duration_s: p.metrics.duration_s,
                yaw_effort_rad: p.metrics.yaw_effort_rad,
                max_steer_rad: p.metrics.max_steer_rad,
                controls: p.controls.clone(),
                symmetry: p.symmetry.clone(),
            })
            .collect(),
    };
    serde_json::to_string_pretty(&file).map_err(|e| LatticeError::Output {
        message: e.to_string(),
    })
}

/// The SBPL `.mprim` text for `lattice`: uniform headings give the classic format, non-uniform
/// ones the variant with `min_turning_radius_m`, `angle:i` lines and a `turning_radius` per
/// primitive. Intermediate poses include the start pose; x, y relative to the start, θ absolute
/// in [0, 2π).
///
/// # Errors
/// [`LatticeError::SbplCounts`] unless every heading has the same number of primitives (SBPL
/// indexes actions by heading up to the largest count); set `filters.max_per_heading`.
pub fn sbpl_mprim(lattice: &Lattice) -> Result<String, LatticeError> {
    let counts = lattice.counts_per_heading();
    if counts.iter().any(|c| *c != counts[0]) {
        return Err(LatticeError::SbplCounts { counts });
    }
    let mut s = String::new();
    let w = |s: &mut String, args: std::fmt::Arguments<'_>| {
        let _ = s.write_fmt(args);
    };
    w(
        &mut s,
        format_args!("resolution_m: {:.6}\n", lattice.resolution_m),
    );
    if !lattice.uniform_headings {
        w(
            &mut s,
            format_args!("min_turning_radius_m: {:.6}\n", lattice.turning_radius_m),
        );
    }
    w(
        &mut s,
        format_args!("numberofangles: {}\n", lattice.heading_angles.len()),
    );
    if !lattice.uniform_headings {
        for (i, a) in lattice.heading_angles.iter().enumerate() {
            w(&mut s, format_args!("angle:{i} {a:.8}\n"));
        }
    }
    w(
        &mut s,
        format_args!("totalnumberofprimitives: {}\n", lattice.primitives.len()),
    );
    let mut id_in_heading = 0usize;
    let mut last_heading = None;
    for p in &lattice.primitives {
        if last_heading != Some(p.start_angle_index) {
            id_in_heading = 0;
            last_heading = Some(p.start_angle_index);
        }
        w(&mut s, format_args!("primID: {id_in_heading}\n"));
        w(
            &mut s,
            format_args!("startangle_c: {}\n", p.start_angle_index),
        );
        w(
            &mut s,
            format_args!(
                "endpose_c: {} {} {}\n",
                p.end_cell[0], p.end_cell[1], p.end_angle_index
            ),
        );
        let cost_mult = match p.direction {
            crate::Direction::Forward => 1,
            crate::Direction::Reverse => lattice.reverse_cost_multiplier,
        };
        w(
            &mut s,
            format_args!("additionalactioncostmult: {cost_mult}\n"),
        );
        if !lattice.uniform_headings {
            w(
                &mut s,
                format_args!("turning_radius: {:.4}\n", p.metrics.tightest_radius_m),
            );
        }
        w(
            &mut s,
            format_args!("intermediateposes: {}\n", p.poses.len() + 1),
        );
        let start = normalize_0_2pi(lattice.heading_angles[p.start_angle_index]);
        w(&mut s, format_args!("{:.6} {:.6} {:.6}\n", 0.0, 0.0, start));
        for q in &p.poses {
            w(
                &mut s,
                format_args!("{:.6} {:.6} {:.6}\n", q[0], q[1], q[2]),
            );
        }
        id_in_heading += 1;
    }
    Ok(s)
}

/// CSV of a flat lattice: one row per primitive (poses in the JSON formats).
pub const FLAT_CSV_COLUMNS: [&str; 28] = [
    "trajectory_id",
    "start_angle_index",
    "end_angle_index",
    "end_dx_cells",
    "end_dy_cells",
    "start_yaw",
    "end_yaw",
    "left_turn",
    "trajectory_length",
    "arc_length",
    "straight_length",
    "trajectory_radius",
    "duration_s",
    "yaw_effort_rad",
    "max_yaw_rate_rad_s",
    "max_steer_rad",
    "v0",
    "omega0",
    "a",
    "b",
    "c",
    "d",
    "t_f",
    "sim_end_x",
    "sim_end_y",
    "solved_for_heading",
    "symmetry",
    "direction",
];

fn csv_error(e: impl std::fmt::Display) -> LatticeError {
    LatticeError::Output {
        message: e.to_string(),
    }
}

fn finish(w: csv::Writer<Vec<u8>>) -> Result<String, LatticeError> {
    let bytes = w.into_inner().map_err(csv_error)?;
    String::from_utf8(bytes).map_err(csv_error)
}

fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}

/// The ω coefficients a, b, c and the speed slope d (tied slopes computed) of a record.
fn abcd(c: &crate::ControlRecord) -> [f64; 4] {
    let g = |i: usize| if i < c.omega_degree { c.params[i] } else { 0.0 };
    let t_f = c.duration();
    let d = match c.tied_v_f {
        Some(v_f) => (v_f - c.v0) / t_f,
        None => c.params.get(c.omega_degree).copied().unwrap_or(0.0),
    };
    [g(0), g(1), g(2), d]
}

/// Our CSV of a flat lattice ([`FLAT_CSV_COLUMNS`]).
pub fn flat_csv(lattice: &Lattice) -> Result<String, LatticeError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(FLAT_CSV_COLUMNS).map_err(csv_error)?;
    for p in &lattice.primitives {
        let m = &p.metrics;
        let [a, b, c, d] = abcd(&p.controls);
        let rec = [
            p.trajectory_id.to_string(),
            p.start_angle_index.to_string(),
            p.end_angle_index.to_string(),
            p.end_cell[0].to_string(),
            p.end_cell[1].to_string(),
            num(lattice.heading_angles[p.start_angle_index]),
            num(lattice.heading_angles[p.end_angle_index]),
            p.left_turn.to_string(),
            num(m.length_m),
            num(m.turning_length_m),
            num(m.straight_length_m),
            num(m.tightest_radius_m),
            num(m.duration_s),
            num(m.yaw_effort_rad),
            num(m.max_yaw_rate_rad_s),
            num(m.max_steer_rad),
            num(p.controls.v0),
            num(p.controls.omega0),
            num(a),
            num(b),
            num(c),
            num(d),
            num(p.controls.duration()),
            num(p.simulated_end[0]),
            num(p.simulated_end[1]),
            p.solved_for_heading.to_string(),
            p.symmetry.clone(),
            p.direction.name().to_string(),
        ];
        w.write_record(&rec).map_err(csv_error)?;
    }
    finish(w)
}

/// CSV of a terrain set: one row per (start cell, primitive).
pub const TERRAIN_CSV_COLUMNS: [&str; 36] = [
    "job",
    "start_i",
    "start_j",
    "start_x",
    "start_y",
    "start_angle_index",
    "trajectory_id",
    "end_i",
    "end_j",
    "end_angle_index",
    "status",
    "feasible",
    "iterations",
    "duration_s",
    "length_m",
    "yaw_effort_rad",
    "max_abs_roll_rad",
    "max_abs_pitch_rad",
    "max_steer_rad",
    "end_x",
    "end_y",
    "end_z",
    "end_roll",
    "end_pitch",
    "end_yaw",
    "error_m",
    "error_yaw_rad",
    "flat_miss_m",
    "a",
    "b",
    "c",
    "d",
    "t_f",
    "reason",
    "path_points",
    "direction",
];

/// Our CSV of a terrain set ([`TERRAIN_CSV_COLUMNS`]).
pub fn terrain_csv(set: &TerrainSet) -> Result<String, LatticeError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(TERRAIN_CSV_COLUMNS).map_err(csv_error)?;
    for r in &set.rows {
        let [a, b, c, d] = r.controls.as_ref().map_or([f64::NAN; 4], abcd);
        let t_f = r
            .controls
            .as_ref()
            .map_or(f64::NAN, crate::ControlRecord::duration);
        let status = serde_json::to_value(r.status)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let rec = [
            r.job.to_string(),
            r.start_i.to_string(),
            r.start_j.to_string(),
            num(r.start_x),
            num(r.start_y),
            r.start_angle_index.to_string(),
            r.trajectory_id.to_string(),
            r.end_i.to_string(),
            r.end_j.to_string(),
            r.end_angle_index.to_string(),
            status,
            r.feasible.to_string(),
            r.iterations.to_string(),
            num(r.duration_s),
            num(r.length_m),
            num(r.yaw_effort_rad),
            num(r.max_abs_roll_rad),
            num(r.max_abs_pitch_rad),
            num(r.max_steer_rad),
            num(r.end_x),
            num(r.end_y),
            num(r.end_z),
            num(r.end_roll),
            num(r.end_pitch),
            num(r.end_yaw),
            num(r.error_m),
            num(r.error_yaw_rad),
            num(r.flat_miss_m),
            num(a),
            num(b),
            num(c),
            num(d),
            num(t_f),
            r.reason.clone(),
            r.path.len().to_string(),
            r.direction.name().to_string(),
        ];
        w.write_record(&rec).map_err(csv_error)?;
    }
    finish(w)
}

/// Our JSON document: the spec and the result.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct JsonDocument {
    /// `roughtraj-lattice`.
    pub format: String,
    /// Format version (1).
    pub version: u32,
    /// The spec it was made from.
    pub spec: LatticeSpec,
    /// The flat lattice.
    pub lattice: Lattice,
    /// The terrain rows (terrain mode only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terrain: Option<Vec<crate::TerrainRow>>,
}

/// Our JSON of a flat lattice or a terrain set.
pub fn json(
    spec: &LatticeSpec,
    lattice: &Lattice,
    terrain: Option<&TerrainSet>,
) -> Result<String, LatticeError> {
    let doc = JsonDocument {
        format: "roughtraj-lattice".to_string(),
        version: 1,
        spec: spec.clone(),
        lattice: lattice.clone(),
        terrain: terrain.map(|t| t.rows.clone()),
    };
    serde_json::to_string_pretty(&doc).map_err(|e| LatticeError::Output {
        message: e.to_string(),
    })
}
