//! Terrain-aware primitive sets: every primitive of the flat lattice solved again with the full
//! 3D model from each start cell and heading of a region.

use rayon::prelude::*;

use roughtraj::forward::{ForwardError, StartState};
use roughtraj::inverse::{Generator, InverseError, Plan};
use roughtraj::suspension::PlanarPose;

use crate::lattice::{Lattice, LatticeProblem, check_coverage};
use crate::primitive::{ControlRecord, Direction, Metrics};
use crate::{LatticeError, Progress, Shard};

/// One 3D solve: a start cell, a start heading, a primitive of the flat lattice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TerrainJob {
    /// Start cell (i, j).
    pub cell: [i64; 2],
    /// The flat primitive (its `trajectory_id`).
    pub trajectory_id: usize,
}

/// Why a terrain primitive is or is not usable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerrainStatus {
    /// Converged, on the map, within every limit.
    Feasible,
    /// Converged but violates a limit (steering, yaw rate, roll, pitch).
    OverLimit,
    /// The 3D solve did not converge.
    NotConverged,
    /// The motion (or the start) leaves the map.
    OffMap,
    /// The model failed otherwise (e.g. the suspension could not be settled).
    Failed,
}

/// One row of a terrain-aware set (a CSV row; the JSON adds the path).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainRow {
    /// Index into the job list.
    pub job: usize,
    /// Start cell i.
    pub start_i: i64,
    /// Start cell j.
    pub start_j: i64,
    /// Start x, m (world).
    pub start_x: f64,
    /// Start y, m (world).
    pub start_y: f64,
    /// Start heading index.
    pub start_angle_index: usize,
    /// The flat primitive's id.
    pub trajectory_id: usize,
    /// End cell i (absolute).
    pub end_i: i64,
    /// End cell j (absolute).
    pub end_j: i64,
    /// End heading index.
    pub end_angle_index: usize,
    /// Feasible, over a limit, not converged, off the map, failed.
    pub status: TerrainStatus,
    /// Whether the primitive is usable (status feasible).
    pub feasible: bool,
    /// Why not, when not.
    pub reason: String,
    /// Newton iterations of the 3D solve.
    pub iterations: usize,
    /// Duration, s.
    #[serde(with = "crate::output::nan_as_null")]
    pub duration_s: f64,
    /// ∫|v| dt, m.
    #[serde(with = "crate::output::nan_as_null")]
    pub length_m: f64,
    /// ∫|ω| dt, rad.
    #[serde(with = "crate::output::nan_as_null")]
    pub yaw_effort_rad: f64,
    /// Worst |roll|, rad.
    #[serde(with = "crate::output::nan_as_null")]
    pub max_abs_roll_rad: f64,
    /// Worst |pitch|, rad.
    #[serde(with = "crate::output::nan_as_null")]
    pub max_abs_pitch_rad: f64,
    /// Largest steering angle, rad.
    #[serde(with = "crate::output::nan_as_null")]
    pub max_steer_rad: f64,
    /// Terminal posture: x, m.
    #[serde(with = "crate::output::nan_as_null")]
    pub end_x: f64,
    /// Terminal y, m.
    #[serde(with = "crate::output::nan_as_null")]
    pub end_y: f64,
    /// Terminal z, m.
    #[serde(with = "crate::output::nan_as_null")]
    pub end_z: f64,
    /// Terminal roll, rad.
    #[serde(with = "crate::output::nan_as_null")]
    pub end_roll: f64,
    /// Terminal pitch, rad.
    #[serde(with = "crate::output::nan_as_null")]
    pub end_pitch: f64,
    /// Terminal yaw, rad, in (−π, π].
    #[serde(with = "crate::output::nan_as_null")]
    pub end_yaw: f64,
    /// Terminal position miss, m.
    #[serde(with = "crate::output::nan_as_null")]
    pub error_m: f64,
    /// Terminal yaw miss, rad.
    #[serde(with = "crate::output::nan_as_null")]
    pub error_yaw_rad: f64,
    /// Where the flat lattice's controls would take the vehicle on this terrain: miss, m.
    #[serde(with = "crate::output::nan_as_null")]
    pub flat_miss_m: f64,
    /// The controls (NaN-free only for converged solves).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub controls: Option<ControlRecord>,
    /// The path [x, y, z] about one cell apart, start included (JSON only).
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub path: Vec<[f64; 3]>,
    /// The flat primitive's direction (reverse primitives are solved backing up).
    #[serde(default)]
    pub direction: Direction,
}

/// A finished terrain-aware set.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TerrainSet {
    /// The flat lattice whose primitives were solved.
    pub lattice: Lattice,
    /// One row per (start cell, primitive), in job order.
    pub rows: Vec<TerrainRow>,
}

impl LatticeProblem {
    /// The 3D jobs for `lattice`: start cells in region order, then the primitives of every
    /// region heading in lattice order.
    pub fn terrain_jobs(&self, lattice: &Lattice) -> Vec<TerrainJob> {
        let Some(region) = &self.spec().region else {
            return Vec::new();
        };
        let headings: Vec<usize> = region
            .headings
            .clone()
            .unwrap_or_else(|| (0..self.headings().len()).collect());
        let mut jobs = Vec::new();
        for cell in region.start_cells() {
            for p in &lattice.primitives {
                if headings.contains(&p.start_angle_index) {
                    jobs.push(TerrainJob {
                        cell,
                        trajectory_id: p.trajectory_id,
                    });
                }
            }
        }
        jobs
    }

    /// Solves the terrain jobs of `shard` with the full 3D model (rayon, a fresh generator per
    /// job: results do not depend on the thread count or the sharding).
    pub fn solve_terrain(
        &self,
        lattice: &Lattice,
        shard: Shard,
        progress: &dyn Progress,
    ) -> Result<Vec<TerrainRow>, LatticeError> {
        let Some(terrain) = self.terrain.clone() else {
            return Ok(Vec::new());
        };
        let vehicle = self.vehicle();
        let generator = Generator::new(
            vehicle.settler(),
            vehicle.actuation.clone(),
            vehicle.simulation,
            self.spec().solver.clone(),
        )
        .map_err(|e| LatticeError::invalid("solver", roughtraj::error_report(&e)))?;
        let jobs = self.terrain_jobs(lattice);
        let selected = shard.select(jobs.len());
        let res = self.spec().grid.resolution_m;
        let origin = self.spec().region.as_ref().map_or([0.0; 2], |r| r.origin_m);
        let rows = selected
            .par_iter()
            .map(|&k| {
                let job = jobs[k];
                let p = &lattice.primitives[job.trajectory_id];
                let h = p.start_angle_index;
                let start = StartState::new(
                    PlanarPose {
                        x: origin[0] + job.cell[0] as f64 * res,
                        y: origin[1] + job.cell[1] as f64 * res,
                        yaw: self.headings().angle(h),
                    },
                    self.start_velocity(p.direction),
                );
                let goal = self.relative_goal_in(
                    h,
                    [p.end_cell[0], p.end_cell[1], p.end_angle_index as i64],
                    p.direction,
                );
                let mut g = generator.clone();
                let result = g.generate(terrain.as_ref(), &start, &goal);
                let row = self.row(k, job, p, &start, result, res);
                progress.tick();
                row
            })
            .collect();
        Ok(rows)
    }

    fn row(
        &self,
        k: usize,
        job: TerrainJob,
        p: &crate::Primitive,
        start: &StartState,
        result: Result<Plan, InverseError>,
        res: f64,
    ) -> TerrainRow {
        let mut row = TerrainRow {
            job: k,
            start_i: job.cell[0],
            start_j: job.cell[1],
            start_x: start.pose.x,
            start_y: start.pose.y,
            start_angle_index: p.start_angle_index,
            trajectory_id: p.trajectory_id,
            end_i: job.cell[0] + p.end_cell[0],
            end_j: job.cell[1] + p.end_cell[1],
            end_angle_index: p.end_angle_index,
            status: TerrainStatus::Failed,
            feasible: false,
            reason: String::new(),
            iterations: 0,
            duration_s: f64::NAN,
            length_m: f64::NAN,
            yaw_effort_rad: f64::NAN,
            max_abs_roll_rad: f64::NAN,
            max_abs_pitch_rad: f64::NAN,
            max_steer_rad: f64::NAN,
            end_x: f64::NAN,
            end_y: f64::NAN,
            end_z: f64::NAN,
            end_roll: f64::NAN,
            end_pitch: f64::NAN,
            end_yaw: f64::NAN,
            error_m: f64::NAN,
            error_yaw_rad: f64::NAN,
            flat_miss_m: f64::NAN,
            controls: None,
            path: Vec::new(),
            direction: p.direction,
        };
        let (solution, status, reason) = match result {
            Ok(s) => (Some(s), TerrainStatus::Feasible, String::new()),
            Err(InverseError::NotConverged {
                best,
                termination,
                iterations,
                stage,
                ..
            }) => (
                Some(*best),
                TerrainStatus::NotConverged,
                format!(
                    "the {stage} solve did not converge ({termination:?} after {iterations} iterations)"
                ),
            ),
            Err(InverseError::Start { source, .. })
                if matches!(*source, ForwardError::LeftTerrain { .. }) =>
            {
                (
                    None,
                    TerrainStatus::OffMap,
                    roughtraj::error_report(&source),
                )
            }
            Err(e) => (None, TerrainStatus::Failed, roughtraj::error_report(&e)),
        };
        row.status = status;
        row.reason = reason;
        let Some(sol) = solution else { return row };
        let traj = &sol.trajectory;
        let m = Metrics::of(traj, self.vehicle().actuation.layout().wheels());
        row.iterations = sol.stage.iterations;
        row.duration_s = m.duration_s;
        row.length_m = m.length_m;
        row.yaw_effort_rad = m.yaw_effort_rad;
        row.max_abs_roll_rad = m.max_abs_roll_rad;
        row.max_abs_pitch_rad = m.max_abs_pitch_rad;
        row.max_steer_rad = m.max_steer_rad;
        if let Some(e) = traj.terminal() {
            row.end_x = e.x;
            row.end_y = e.y;
            row.end_z = e.z;
            row.end_roll = e.roll;
            row.end_pitch = e.pitch;
            row.end_yaw = e.yaw;
        }
        row.error_m = sol.error().distance();
        row.error_yaw_rad = sol.error().yaw;
        row.flat_miss_m = sol.flat_miss.as_ref().map_or(f64::NAN, |f| f.distance_m);
        row.controls = Some(ControlRecord::of(sol.controls()));
        let mut last: Option<(f64, f64)> = None;
        for (n, s) in traj.samples.iter().enumerate() {
            let far = last.is_none_or(|(x, y)| (s.x - x).hypot(s.y - y) >= res);
            if far || n + 1 == traj.samples.len() {
                row.path.push([s.x, s.y, s.z]);
                last = Some((s.x, s.y));
            }
        }
        if status == TerrainStatus::Feasible
            && let Some(why) = self.limits().violation(&m)
        {
            row.status = TerrainStatus::OverLimit;
            row.reason = why;
        }
        row.feasible = row.status == TerrainStatus::Feasible;
        row
    }

    /// Assembles a terrain set from the rows of every job (one run or merged shards).
    pub fn assemble_terrain(
        &self,
        lattice: Lattice,
        mut rows: Vec<TerrainRow>,
    ) -> Result<TerrainSet, LatticeError> {
        let count = self.terrain_jobs(&lattice).len();
        check_coverage(rows.iter().map(|r| r.job), count)?;
        rows.sort_by_key(|r| r.job);
        Ok(TerrainSet { lattice, rows })
    }
}
