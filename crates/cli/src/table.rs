//! Trajectory tables: the CSV / JSON column layout shared by `plan` and `demo`.

use std::io::Write;
use std::path::Path;

use roughtraj::HazardReport;
use roughtraj::forward::{Trajectory, VehicleState};
use serde::ser::{SerializeMap, SerializeSeq};

use crate::CliError;
use crate::output::PendingFile;

/// The state columns every trajectory table starts with (SI units; angles in rad, world frame).
pub const STATE_COLUMNS: [&str; 11] = [
    "t",
    "x",
    "y",
    "z",
    "roll",
    "pitch",
    "yaw",
    "v_cmd",
    "omega_cmd",
    "v",
    "omega",
];

/// Column names of a trajectory table: [`STATE_COLUMNS`], the joints by name, then
/// `<wheel>_x, <wheel>_y, <wheel>_z` for each wheel's contact point (world frame, m).
pub fn trajectory_columns(joint_names: &[&str], wheel_names: &[&str]) -> Vec<String> {
    let mut columns: Vec<String> = STATE_COLUMNS.iter().map(|c| (*c).to_string()).collect();
    columns.extend(joint_names.iter().map(|j| (*j).to_string()));
    columns.extend(contact_columns(wheel_names));
    columns
}

/// `<wheel>_x, <wheel>_y, <wheel>_z` for each wheel (names lower-cased).
pub fn contact_columns(wheel_names: &[&str]) -> Vec<String> {
    wheel_names
        .iter()
        .flat_map(|w| {
            let w = w.to_ascii_lowercase();
            [format!("{w}_x"), format!("{w}_y"), format!("{w}_z")]
        })
        .collect()
}

/// The hazard columns a planned trajectory's table ends with (after [`trajectory_columns`]):
/// `stability_margin` (rad), `clearance` (m), `joint_margin` (rad), `lifted_wheels` (count),
/// `hazard_flags` (the violated limits' bits: roll 1, pitch 2, stability margin 4, clearance 8,
/// joint margin 16), then `<wheel>_gap` (m) for each wheel. See docs/hazards.md.
pub fn hazard_columns(wheel_names: &[&str]) -> Vec<String> {
    let mut columns: Vec<String> = HAZARD_COLUMNS.iter().map(|c| (*c).to_string()).collect();
    columns.extend(
        wheel_names
            .iter()
            .map(|w| format!("{}_gap", w.to_ascii_lowercase())),
    );
    columns
}

/// The fixed part of [`hazard_columns`].
pub const HAZARD_COLUMNS: [&str; 5] = [
    "stability_margin",
    "clearance",
    "joint_margin",
    "lifted_wheels",
    "hazard_flags",
];

/// Appends sample `index`'s hazard values in [`hazard_columns`] order (NaN for a sample without
/// measures; ±∞ where a measure has nothing to measure, e.g. no collision box).
pub fn push_hazards(report: &HazardReport, index: usize, wheels: usize, out: &mut Vec<f64>) {
    match report.samples.get(index) {
        Some(Some(h)) => {
            out.extend_from_slice(&[
                h.stability.angle_rad,
                h.clearance_m,
                h.joint_margin_rad,
                h.lifted_count() as f64,
                f64::from(report.flags(index)),
            ]);
            out.extend((0..wheels).map(|k| h.wheel_gaps_m().get(k).copied().unwrap_or(f64::NAN)));
        }
        _ => out.extend(std::iter::repeat_n(f64::NAN, HAZARD_COLUMNS.len() + wheels)),
    }
}

/// Appends one sample's values in [`trajectory_columns`] order; joints and contacts are NaN when
/// the sample has no settled configuration (flat-ground samples).
pub fn push_sample(s: &VehicleState, joints: usize, wheels: usize, out: &mut Vec<f64>) {
    out.extend_from_slice(&[
        s.t,
        s.x,
        s.y,
        s.z,
        s.roll,
        s.pitch,
        s.yaw,
        s.v_cmd,
        s.omega_cmd,
        s.v,
        s.omega,
    ]);
    match &s.configuration {
        Some(c) => {
            out.extend((0..joints).map(|k| c.joints().get(k).copied().unwrap_or(f64::NAN)));
            for k in 0..wheels {
                match c.contacts().get(k) {
                    Some(w) => out.extend_from_slice(&[w.point.x, w.point.y, w.point.z]),
                    None => out.extend_from_slice(&[f64::NAN; 3]),
                }
            }
        }
        None => out.extend(std::iter::repeat_n(f64::NAN, joints + 3 * wheels)),
    }
}

/// Writes `trajectory` as CSV (header + one row per sample) to `writer`, with the
/// [`hazard_columns`] at the end when `hazards` is given.
pub fn write_csv<W: Write>(
    trajectory: &Trajectory,
    hazards: Option<&HazardReport>,
    writer: W,
) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(writer);
    let (nj, nw) = (trajectory.joint_names.len(), trajectory.wheel_names.len());
    w.write_record(columns(trajectory, hazards.is_some()))?;
    let mut row = Vec::with_capacity(STATE_COLUMNS.len() + nj + 4 * nw + HAZARD_COLUMNS.len());
    let mut text = Vec::with_capacity(row.capacity());
    for (i, s) in trajectory.samples.iter().enumerate() {
        row.clear();
        push_sample(s, nj, nw, &mut row);
        if let Some(h) = hazards {
            push_hazards(h, i, nw, &mut row);
        }
        text.clear();
        text.extend(row.iter().map(|v| v.to_string()));
        w.write_record(&text)?;
    }
    w.flush()?;
    Ok(())
}

/// The columns of `trajectory`'s table, with the hazard columns when `hazards`.
pub fn columns(trajectory: &Trajectory, hazards: bool) -> Vec<String> {
    let mut c = trajectory_columns(&trajectory.joint_names, &trajectory.wheel_names);
    if hazards {
        c.extend(hazard_columns(&trajectory.wheel_names));
    }
    c
}

/// Writes `trajectory` as a CSV file (atomically: see [`PendingFile`]).
pub fn write_csv_file(
    trajectory: &Trajectory,
    hazards: Option<&HazardReport>,
    path: &Path,
) -> Result<(), CliError> {
    prepare_csv_file(trajectory, hazards, path)?.commit()
}

/// Writes `trajectory` as CSV into a temporary file for `path`, to be committed by the caller.
pub fn prepare_csv_file(
    trajectory: &Trajectory,
    hazards: Option<&HazardReport>,
    path: &Path,
) -> Result<PendingFile, CliError> {
    let mut pending = PendingFile::create(path)?;
    write_csv(trajectory, hazards, std::io::BufWriter::new(pending.file()))
        .map_err(|e| CliError::output(path, e))?;
    Ok(pending)
}

/// The samples of a trajectory as a JSON array of objects keyed by the CSV's column names, in
/// column order, with the hazard columns when the report is given (NaN, for samples without a
/// configuration, and ±∞ become `null`).
pub struct JsonSamples<'a>(pub &'a Trajectory, pub Option<&'a HazardReport>);

impl serde::Serialize for JsonSamples<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let t = self.0;
        let (nj, nw) = (t.joint_names.len(), t.wheel_names.len());
        let columns = columns(t, self.1.is_some());
        let mut seq = serializer.serialize_seq(Some(t.samples.len()))?;
        let mut row = Vec::with_capacity(columns.len());
        for (i, s) in t.samples.iter().enumerate() {
            row.clear();
            push_sample(s, nj, nw, &mut row);
            if let Some(h) = self.1 {
                push_hazards(h, i, nw, &mut row);
            }
            seq.serialize_element(&JsonRow {
                columns: &columns,
                values: &row,
            })?;
        }
        seq.end()
    }
}

struct JsonRow<'a> {
    columns: &'a [String],
    values: &'a [f64],
}

impl serde::Serialize for JsonRow<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.columns.len()))?;
        for (c, v) in self.columns.iter().zip(self.values) {
            if v.is_finite() {
                map.serialize_entry(c, v)?;
            } else {
                map.serialize_entry(c, &None::<f64>)?;
            }
        }
        map.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rocky7_columns_are_state_then_joints_then_contacts() {
        let columns = trajectory_columns(
            &["rocker_left", "rocker_right", "bogie_left", "bogie_right"],
            &["LF", "lm", "lr", "rf", "rm", "rr"],
        );
        assert_eq!(columns.len(), 11 + 4 + 18);
        assert_eq!(
            columns[..11].join(","),
            "t,x,y,z,roll,pitch,yaw,v_cmd,omega_cmd,v,omega"
        );
        assert_eq!(columns[11], "rocker_left");
        assert_eq!(columns[14], "bogie_right");
        assert_eq!(&columns[15..18], ["lf_x", "lf_y", "lf_z"]);
        assert_eq!(columns.last().map(String::as_str), Some("rr_z"));
    }
}
