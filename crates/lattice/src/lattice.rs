//! Building a flat lattice: candidates per representative heading → solves (parallel,
//! shardable) → filters → images under the grid's symmetries, each re-simulated and checked.

use std::sync::Arc;

use rayon::prelude::*;

use roughtraj::actuator::{Actuation, BodyVelocity, Wheel};
use roughtraj::forward::{Integrator, SimOptions, Simulator, StartState, TerrainMode, Trajectory};
use roughtraj::inverse::{Generator, GeneratorOptions, Goal, InverseError, TerminalError};
use roughtraj::suspension::PlanarPose;
use roughtraj::terrain::{Plane, Terrain};
use roughtraj::{SharedSuspension, Vehicle};

use crate::headings::{Assignment, GridSymmetry, HeadingSet, angle_diff, assign, normalize_0_2pi};
use crate::primitive::{
    ControlRecord, Direction, Metrics, Primitive, min_turning_radius, resample,
};
use crate::spec::{EndsSpec, HeadingSpec, LatticeSpec};
use crate::{LatticeError, Progress, Shard};

/// Largest deviation (m, rad) between a primitive's image under a grid symmetry and the
/// re-simulation of the transformed controls; more is a symmetry failure of the model.
pub const MIRROR_TOLERANCE: f64 = 1e-6;

/// One solve of a flat lattice: a representative start heading and an end state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FlatJob {
    /// The representative start heading.
    pub start_heading: usize,
    /// End cell offset (dx, dy) in cells and end heading index.
    pub end: [i64; 3],
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "status", rename_all = "snake_case", deny_unknown_fields)]
pub enum SolveOutcome {
    /// Converged: the controls.
    Converged {
        /// The solved controls.
        controls: ControlRecord,
        /// Newton iterations (flat seed + final stage).
        iterations: usize,
    },
    /// Did not converge, or the model failed.
    Failed {
        /// Why.
        reason: String,
    },
}

/// The result of one flat job (what a shard file holds).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlatResult {
    /// Index into [`LatticeProblem::flat_jobs`].
    pub job: usize,
    /// The outcome.
    pub outcome: SolveOutcome,
}

/// Feasibility limits, resolved against the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Limits {
    /// Largest steering angle, rad.
    pub max_steer_rad: f64,
    /// Largest |ω|, rad/s (∞ = unlimited).
    pub max_yaw_rate_rad_s: f64,
    /// Largest |roll|, rad.
    pub max_roll_rad: f64,
    /// Largest |pitch|, rad.
    pub max_pitch_rad: f64,
}

impl Limits {
    /// Why `m` violates the limits, if it does.
    pub fn violation(&self, m: &Metrics) -> Option<String> {
        const SLACK: f64 = 1e-9;
        if m.max_steer_rad > self.max_steer_rad + SLACK {
            return Some(format!(
                "steering angle {:.4} rad exceeds the limit {:.4} rad",
                m.max_steer_rad, self.max_steer_rad
            ));
        }
        if m.max_yaw_rate_rad_s > self.max_yaw_rate_rad_s + SLACK {
            return Some(format!(
                "yaw rate {:.4} rad/s exceeds the limit {:.4} rad/s",
                m.max_yaw_rate_rad_s, self.max_yaw_rate_rad_s
            ));
        }
        if m.max_abs_roll_rad > self.max_roll_rad + SLACK {
            return Some(format!(
                "roll {:.4} rad exceeds the limit {:.4} rad",
                m.max_abs_roll_rad, self.max_roll_rad
            ));
        }
        if m.max_abs_pitch_rad > self.max_pitch_rad + SLACK {
            return Some(format!(
                "pitch {:.4} rad exceeds the limit {:.4} rad",
                m.max_abs_pitch_rad, self.max_pitch_rad
            ));
        }
        None
    }
}

/// Counts of a lattice build.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct LatticeStats {
    /// Solves run (candidates of the representative headings).
    pub solved: usize,
    /// Of those, converged.
    pub converged: usize,
    /// Of those, feasible for the vehicle and long enough.
    pub feasible: usize,
    /// Kept after the distinctness and count filters (representatives only).
    pub kept: usize,
    /// Primitives obtained by a symmetry and checked by re-simulation.
    pub mirrored: usize,
    /// Largest deviation of a mirrored primitive from its re-simulation, m or rad.
    pub max_mirror_deviation: f64,
    /// Reverse primitives (`motion.reverse`), each re-simulated and checked against the point
    /// reflection of its forward counterpart.
    #[serde(default)]
    pub reversed: usize,
    /// Largest deviation of a reverse primitive from the reflection of its forward one, m or
    /// rad.
    #[serde(default)]
    pub max_reverse_deviation: f64,
}

/// A finished flat lattice.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Lattice {
    /// Cell size, m.
    pub resolution_m: f64,
    /// Heading angles, rad, in [0, 2π).
    pub heading_angles: Vec<f64>,
    /// Whether the headings are uniform.
    pub uniform_headings: bool,
    /// Vehicle name.
    pub vehicle: String,
    /// Start and end speed, m/s.
    pub speed_m_s: [f64; 2],
    /// Start and end yaw rate, rad/s.
    pub yaw_rate_rad_s: [f64; 2],
    /// The vehicle's smallest turning radius at its steering limit, m.
    pub turning_radius_m: f64,
    /// The limits every primitive meets.
    pub limits: Limits,
    /// SBPL `additionalactioncostmult` of the reverse primitives (1 without any).
    #[serde(default = "one")]
    pub reverse_cost_multiplier: u32,
    /// The primitives, sorted by start heading (per heading the forward ones, then their
    /// reverse counterparts in the same order).
    pub primitives: Vec<Primitive>,
    /// Counts.
    pub stats: LatticeStats,
}

fn one() -> u32 {
    1
}

impl Lattice {
    /// Whether the lattice holds reverse primitives.
    pub fn has_reverse(&self) -> bool {
        self.primitives
            .iter()
            .any(|p| p.direction == Direction::Reverse)
    }

    /// Number of primitives per start heading.
    pub fn counts_per_heading(&self) -> Vec<usize> {
        let mut counts = vec![0; self.heading_angles.len()];
        for p in &self.primitives {
            counts[p.start_angle_index] += 1;
        }
        counts
    }
}

/// A validated lattice problem: the heading set, its symmetries, the vehicle and its models.
#[derive(Debug, Clone)]
pub struct LatticeProblem {
    spec: LatticeSpec,
    headings: HeadingSet,
    assignments: Vec<Assignment>,
    vehicle: Vehicle,
    flat_generator: Generator<SharedSuspension, Actuation>,
    check_options: SimOptions,
    limits: Limits,
    flat_jobs: Vec<FlatJob>,
    pub(crate) terrain: Option<Arc<dyn Terrain>>,
}

impl LatticeProblem {
    /// Builds the problem from a validated spec; terrain files are resolved against `base_dir`.
    pub fn new(spec: LatticeSpec, base_dir: &std::path::Path) -> Result<Self, LatticeError> {
        spec.validate()?;
        let headings = match spec.headings {
            HeadingSpec::Uniform { count } => HeadingSet::uniform(count)?,
            HeadingSpec::SquarePerimeter { count } => HeadingSet::square_perimeter(count)?,
        };
        let m = spec.motion;
        let reflections = m.start_yaw_rate_rad_s == 0.0 && m.end_yaw_rate_rad_s == 0.0;
        let assignments = match &spec.ends {
            EndsSpec::Band { .. } => assign(&headings, &[], true, reflections),
            EndsSpec::List { starts } => {
                let listed: Vec<usize> = starts.iter().map(|s| s.heading).collect();
                assign(&headings, &listed, false, reflections)
            }
        }
        .map_err(|h| {
            LatticeError::invalid(
                "ends.starts",
                format!(
                    "heading {h} is neither listed nor the image of a listed heading under a grid symmetry{}; list it",
                    if reflections { "" } else { " (rotations only: the yaw rates are not zero)" }
                ),
            )
        })?;
        let vehicle = spec
            .vehicle
            .build_in(base_dir)
            .map_err(|e| LatticeError::invalid("vehicle", roughtraj::error_report(&e)))?;
        let res = spec.grid.resolution_m;
        // The flat lattice's model: the vehicle's actuation on flat ground, RK4 with steps of at
        // most a quarter cell (poses are resampled from its samples).
        let check_options = SimOptions {
            integrator: Integrator::Rk4,
            max_ds_m: vehicle.simulation.max_ds_m.min(0.25 * res),
            terrain_mode: TerrainMode::Flat,
            ..vehicle.simulation
        };
        let flat_generator = Generator::new(
            vehicle.settler(),
            vehicle.actuation.clone(),
            check_options,
            spec.solver.clone(),
        )
        .map_err(|e| LatticeError::invalid("solver", roughtraj::error_report(&e)))?;
        let default_steer = match &spec.vehicle.actuation {
            Some(a) if a.steer_limit_rad < std::f64::consts::FRAC_PI_2 => a.steer_limit_rad,
            _ => std::f64::consts::FRAC_PI_3,
        };
        let l = spec.limits;
        let limits = Limits {
            max_steer_rad: l.max_steer_rad.unwrap_or(default_steer),
            max_yaw_rate_rad_s: l.max_yaw_rate_rad_s.unwrap_or(f64::INFINITY),
            max_roll_rad: l.max_roll_rad.unwrap_or(f64::INFINITY),
            max_pitch_rad: l.max_pitch_rad.unwrap_or(f64::INFINITY),
        };
        let terrain = match &spec.terrain {
            Some(t) => Some(t.build(base_dir).map_err(LatticeError::Terrain)?),
            None => None,
        };
        let mut problem = Self {
            spec,
            headings,
            assignments,
            vehicle,
            flat_generator,
            check_options,
            limits,
            flat_jobs: Vec::new(),
            terrain,
        };
        problem.flat_jobs = problem.enumerate_flat_jobs();
        Ok(problem)
    }

    /// The spec.
    pub fn spec(&self) -> &LatticeSpec {
        &self.spec
    }

    /// The heading set.
    pub fn headings(&self) -> &HeadingSet {
        &self.headings
    }

    /// How each heading's primitives are obtained.
    pub fn assignments(&self) -> &[Assignment] {
        &self.assignments
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The resolved feasibility limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The flat generator: the vehicle's actuation on flat ground, the spec's `[solver]`
    /// settings (what the flat solves and [`crate::lut::Lut::build`] use).
    pub fn flat_generator(&self) -> &Generator<SharedSuspension, Actuation> {
        &self.flat_generator
    }

    /// The flat model's simulation settings (RK4, flat, steps ≤ a quarter cell).
    pub fn check_options(&self) -> &SimOptions {
        &self.check_options
    }

    /// The solves of the flat lattice, in a fixed order.
    pub fn flat_jobs(&self) -> &[FlatJob] {
        &self.flat_jobs
    }

    fn wheels(&self) -> &[Wheel] {
        self.vehicle.actuation.layout().wheels()
    }

    fn representatives(&self) -> Vec<usize> {
        let mut reps: Vec<usize> = self.assignments.iter().map(|a| a.representative).collect();
        reps.sort_unstable();
        reps.dedup();
        reps
    }

    fn enumerate_flat_jobs(&self) -> Vec<FlatJob> {
        let mut jobs = Vec::new();
        let res = self.spec.grid.resolution_m;
        for r in self.representatives() {
            let theta = self.headings.angle(r);
            match &self.spec.ends {
                EndsSpec::Band {
                    min_radius_m,
                    max_radius_m,
                    max_heading_change_rad,
                    max_bearing_rad,
                } => {
                    let reach = (max_radius_m / res).ceil() as i64;
                    for (e, angle) in self.headings.angles().iter().enumerate() {
                        if angle_diff(*angle, theta).abs() > max_heading_change_rad + 1e-9 {
                            continue;
                        }
                        for dx in -reach..=reach {
                            for dy in -reach..=reach {
                                let d = (dx as f64).hypot(dy as f64) * res;
                                if d < min_radius_m - 1e-9 || d > max_radius_m + 1e-9 || d == 0.0 {
                                    continue;
                                }
                                let bearing = (dy as f64).atan2(dx as f64);
                                if angle_diff(bearing, theta).abs() > max_bearing_rad + 1e-9 {
                                    continue;
                                }
                                jobs.push(FlatJob {
                                    start_heading: r,
                                    end: [dx, dy, e as i64],
                                });
                            }
                        }
                    }
                }
                EndsSpec::List { starts } => {
                    if let Some(s) = starts.iter().find(|s| s.heading == r) {
                        jobs.extend(s.ends.iter().map(|e| FlatJob {
                            start_heading: r,
                            end: *e,
                        }));
                    }
                }
            }
        }
        jobs
    }

    /// The start state of a flat primitive from heading `h` at the origin.
    fn flat_start(&self, h: usize) -> StartState {
        self.flat_start_in(h, Direction::Forward)
    }

    /// The start state of a flat primitive from heading `h` at the origin driving `direction`.
    fn flat_start_in(&self, h: usize, direction: Direction) -> StartState {
        StartState::new(
            PlanarPose {
                x: 0.0,
                y: 0.0,
                yaw: self.headings.angle(h),
            },
            self.start_velocity(direction),
        )
    }

    /// The start velocity of a primitive driving `direction`: (±v0, ω0).
    pub fn start_velocity(&self, direction: Direction) -> BodyVelocity {
        let m = self.spec.motion;
        BodyVelocity::new(direction.sign() * m.start_speed_m_s, m.start_yaw_rate_rad_s)
    }

    /// The goal, relative to a start at heading `h`, of end state `end` (cells, heading index)
    /// reached driving `direction` (terminal speed ±v_f).
    pub fn relative_goal_in(&self, h: usize, end: [i64; 3], direction: Direction) -> Goal {
        let mut goal = self.relative_goal(h, end);
        goal.v *= direction.sign();
        goal
    }

    /// The goal, relative to a start at heading `h`, of end state `end` (cells, heading index),
    /// driving forward.
    pub fn relative_goal(&self, h: usize, end: [i64; 3]) -> Goal {
        let res = self.spec.grid.resolution_m;
        let theta = self.headings.angle(h);
        let (s, c) = theta.sin_cos();
        let (wx, wy) = (end[0] as f64 * res, end[1] as f64 * res);
        let m = self.spec.motion;
        Goal {
            x: c * wx + s * wy,
            y: -s * wx + c * wy,
            yaw: angle_diff(self.headings.angle(end[2] as usize), theta),
            v: m.end_speed(),
            omega: m.end_yaw_rate_rad_s,
        }
    }

    /// Runs the flat jobs of `shard` (all with [`Shard::ALL`]) in parallel on the current rayon
    /// pool. Every job runs on a fresh copy of the generator, so the results do not depend on
    /// the thread count or the sharding. `progress` is called once per finished job.
    pub fn solve_flat(&self, shard: Shard, progress: &dyn Progress) -> Vec<FlatResult> {
        let jobs: Vec<usize> = shard.select(self.flat_jobs.len());
        jobs.par_iter()
            .map(|&k| {
                let job = self.flat_jobs[k];
                let mut generator = self.flat_generator.clone();
                let start = self.flat_start(job.start_heading);
                let goal = self.relative_goal(job.start_heading, job.end);
                let outcome = match generator.generate(&Plane::FLAT, &start, &goal) {
                    Ok(sol) => SolveOutcome::Converged {
                        controls: ControlRecord::of(sol.controls()),
                        iterations: sol.flat.iterations + sol.stage.iterations,
                    },
                    Err(e) => SolveOutcome::Failed {
                        reason: failure_reason(&e),
                    },
                };
                progress.tick();
                FlatResult { job: k, outcome }
            })
            .collect()
    }

    fn flat_simulator(&self) -> Result<Simulator<SharedSuspension, Actuation>, LatticeError> {
        Simulator::new(
            self.vehicle.settler(),
            self.vehicle.actuation.clone(),
            self.check_options,
        )
        .map_err(|e| LatticeError::invalid("vehicle.simulation", roughtraj::error_report(&e)))
    }

    /// Assembles the lattice from the results of every flat job (from one run or merged shards):
    /// re-simulates each converged primitive, checks feasibility, filters, and builds every
    /// heading's primitives from its representative's by the grid symmetry — each image
    /// re-simulated from its own start heading and checked against the transformed motion.
    pub fn assemble(&self, results: &[FlatResult]) -> Result<Lattice, LatticeError> {
        check_coverage(results.iter().map(|r| r.job), self.flat_jobs.len())?;
        let mut by_job: Vec<Option<&FlatResult>> = vec![None; self.flat_jobs.len()];
        for r in results {
            by_job[r.job] = Some(r);
        }
        let res = self.spec.grid.resolution_m;
        let mut stats = LatticeStats::default();
        let reps = self.representatives();
        // Per representative: (job, controls, trajectory, metrics, iterations), kept ones only.
        let per_rep: Vec<Result<RepOutcome, LatticeError>> = reps
            .par_iter()
            .map(|&r| {
                let mut sim = self.flat_simulator()?;
                let mut solved = Vec::new();
                let (mut total, mut converged, mut feasible) = (0, 0, 0);
                for (k, job) in self.flat_jobs.iter().enumerate() {
                    if job.start_heading != r {
                        continue;
                    }
                    total += 1;
                    let Some(FlatResult {
                        outcome:
                            SolveOutcome::Converged {
                                controls,
                                iterations,
                            },
                        ..
                    }) = by_job[k]
                    else {
                        continue;
                    };
                    let c = controls.controls().map_err(|e| LatticeError::Shard {
                        message: format!("job {k}: stored controls are invalid: {e}"),
                    })?;
                    let start = self.flat_start(r);
                    let Ok(traj) = sim.simulate_trajectory(&Plane::FLAT, &start, &c, None) else {
                        continue;
                    };
                    let goal = self.relative_goal(r, job.end);
                    let Some(end) = traj.terminal() else { continue };
                    let err = TerminalError::between(end, start.pose, &goal);
                    if !err.within(&self.spec.solver.constraints, &loose(&self.spec.solver)) {
                        continue;
                    }
                    converged += 1;
                    let metrics = Metrics::of(&traj, self.wheels());
                    if self.limits.violation(&metrics).is_some()
                        || metrics.length_m < self.spec.filters.min_length_m
                    {
                        continue;
                    }
                    feasible += 1;
                    solved.push(Solved {
                        job: k,
                        end: job.end,
                        controls: controls.clone(),
                        trajectory: traj,
                        metrics,
                        iterations: *iterations,
                    });
                }
                solved.sort_by(|a, b| {
                    a.metrics
                        .length_m
                        .total_cmp(&b.metrics.length_m)
                        .then(a.job.cmp(&b.job))
                });
                let kept = self.filter(solved, res);
                Ok((r, kept, [total, converged, feasible]))
            })
            .collect();
        let mut kept_by_rep: Vec<Option<Vec<Solved>>> = vec![None; self.headings.len()];
        for item in per_rep {
            let (r, kept, [t, c, f]) = item?;
            stats.solved += t;
            stats.converged += c;
            stats.feasible += f;
            stats.kept += kept.len();
            kept_by_rep[r] = Some(kept);
        }
        // Every heading from its representative, in heading order.
        let per_heading: Vec<Result<HeadingOutcome, LatticeError>> = (0..self
            .headings
            .len())
            .into_par_iter()
            .map(|h| {
                let a = &self.assignments[h];
                let kept = kept_by_rep[a.representative]
                    .as_deref()
                    .expect("invariant: every representative heading was solved above");
                let mut sim = self.flat_simulator()?;
                let mut out = Vec::with_capacity(kept.len());
                // The forward motions, kept for the reverse primitives' check.
                let reverse = self.spec.motion.reverse;
                let mut forward_motions: Vec<Trajectory> = Vec::new();
                let (mut mirrored, mut deviation) = (0usize, 0.0_f64);
                for s in kept {
                    let (p, motion) = if a.symmetry == GridSymmetry::IDENTITY {
                        (
                            self.primitive(h, s.end, &s.controls, &s.trajectory, a, s.iterations),
                            reverse.then(|| s.trajectory.clone()),
                        )
                    } else {
                        let (dx, dy) = a.symmetry.cell(s.end[0], s.end[1]);
                        let end = [dx, dy, a.heading_map[s.end[2] as usize] as i64];
                        let controls = if a.symmetry.is_reflection() {
                            s.controls.mirrored()
                        } else {
                            s.controls.clone()
                        };
                        let c = controls.controls().map_err(|e| LatticeError::Shard {
                            message: format!("mirrored controls are invalid: {e}"),
                        })?;
                        let start = self.flat_start(h);
                        let traj = sim
                            .simulate_trajectory(&Plane::FLAT, &start, &c, None)
                            .map_err(|e| LatticeError::SymmetryCheck {
                                heading: h,
                                end,
                                message: format!("re-simulation failed: {}", roughtraj::error_report(&e)),
                            })?;
                        let dev = image_deviation(&s.trajectory, &traj, a.symmetry);
                        deviation = deviation.max(dev);
                        if dev > MIRROR_TOLERANCE {
                            return Err(LatticeError::SymmetryCheck {
                                heading: h,
                                end,
                                message: format!(
                                    "the {} image of heading {}'s primitive deviates {dev:.3e} from its re-simulation",
                                    a.symmetry.name(),
                                    a.representative
                                ),
                            });
                        }
                        let goal = self.relative_goal(h, end);
                        let err = traj
                            .terminal()
                            .map(|e| TerminalError::between(e, start.pose, &goal));
                        if !err.is_some_and(|e| {
                            e.within(&self.spec.solver.constraints, &loose(&self.spec.solver))
                        }) {
                            return Err(LatticeError::SymmetryCheck {
                                heading: h,
                                end,
                                message: format!("the re-simulated end misses the end state: {err:?}"),
                            });
                        }
                        mirrored += 1;
                        let p = self.primitive(h, end, &controls, &traj, a, s.iterations);
                        (p, reverse.then_some(traj))
                    };
                    if let Some(why) = self.limits.violation(&p.metrics) {
                        return Err(LatticeError::SymmetryCheck {
                            heading: h,
                            end: [p.end_cell[0], p.end_cell[1], p.end_angle_index as i64],
                            message: format!("the image is infeasible: {why}"),
                        });
                    }
                    out.push(p);
                    forward_motions.extend(motion);
                }
                let (backward, reverse_deviation) = if reverse {
                    self.reverse_primitives(h, &out, &forward_motions, a, &mut sim)?
                } else {
                    (Vec::new(), 0.0)
                };
                let reversed = backward.len();
                out.extend(backward);
                Ok(HeadingOutcome {
                    primitives: out,
                    mirrored,
                    deviation,
                    reversed,
                    reverse_deviation,
                })
            })
            .collect();
        let mut primitives = Vec::new();
        for item in per_heading {
            let mut o = item?;
            stats.mirrored += o.mirrored;
            stats.max_mirror_deviation = stats.max_mirror_deviation.max(o.deviation);
            stats.reversed += o.reversed;
            stats.max_reverse_deviation = stats.max_reverse_deviation.max(o.reverse_deviation);
            primitives.append(&mut o.primitives);
        }
        for (id, p) in primitives.iter_mut().enumerate() {
            p.trajectory_id = id;
        }
        let lattice = Lattice {
            resolution_m: res,
            heading_angles: self.headings.angles().to_vec(),
            uniform_headings: self.headings.is_uniform(),
            vehicle: self.vehicle.name.clone(),
            speed_m_s: [
                self.spec.motion.start_speed_m_s,
                self.spec.motion.end_speed(),
            ],
            yaw_rate_rad_s: [
                self.spec.motion.start_yaw_rate_rad_s,
                self.spec.motion.end_yaw_rate_rad_s,
            ],
            turning_radius_m: min_turning_radius(self.wheels(), self.limits.max_steer_rad),
            limits: self.limits,
            reverse_cost_multiplier: if self.spec.motion.reverse {
                self.spec.motion.reverse_cost_multiplier()
            } else {
                1
            },
            primitives,
            stats,
        };
        let counts = lattice.counts_per_heading();
        if let Some(h) = counts.iter().position(|c| *c == 0) {
            return Err(LatticeError::EmptyHeading {
                heading: h,
                angle_rad: lattice.heading_angles[h],
                stats,
            });
        }
        Ok(lattice)
    }

    /// The reverse counterparts of heading `h`'s forward primitives `forward` (with their
    /// simulated motions): controls [`ControlRecord::reversed`], end cell (−dx, −dy), the same
    /// end heading. Each is re-simulated from its own (backward) start; the motion must be the
    /// point reflection of the forward one within [`MIRROR_TOLERANCE`], end on its end state
    /// within the tolerances, and be feasible. Returns them and the largest deviation.
    fn reverse_primitives(
        &self,
        h: usize,
        forward: &[Primitive],
        motions: &[Trajectory],
        a: &Assignment,
        sim: &mut Simulator<SharedSuspension, Actuation>,
    ) -> Result<(Vec<Primitive>, f64), LatticeError> {
        let mut out = Vec::with_capacity(forward.len());
        let mut deviation = 0.0_f64;
        let start = self.flat_start_in(h, Direction::Reverse);
        for (p, motion) in forward.iter().zip(motions) {
            let end = [-p.end_cell[0], -p.end_cell[1], p.end_angle_index as i64];
            let fail = |message: String| LatticeError::SymmetryCheck {
                heading: h,
                end,
                message,
            };
            let controls = p.controls.reversed();
            let c = controls.controls().map_err(|e| {
                fail(format!(
                    "reverse controls are invalid: {}",
                    roughtraj::error_report(&e)
                ))
            })?;
            let traj = sim
                .simulate_trajectory(&Plane::FLAT, &start, &c, None)
                .map_err(|e| {
                    fail(format!(
                        "reverse re-simulation failed: {}",
                        roughtraj::error_report(&e)
                    ))
                })?;
            let dev = reflection_deviation(motion, &traj);
            deviation = deviation.max(dev);
            if dev > MIRROR_TOLERANCE {
                return Err(fail(format!(
                    "the reverse primitive deviates {dev:.3e} from the point reflection of the forward one: the vehicle model does not drive backwards as it drives forwards (is it left-right asymmetric?)"
                )));
            }
            let goal = self.relative_goal_in(h, end, Direction::Reverse);
            let err = traj
                .terminal()
                .map(|e| TerminalError::between(e, start.pose, &goal));
            if !err
                .is_some_and(|e| e.within(&self.spec.solver.constraints, &loose(&self.spec.solver)))
            {
                return Err(fail(format!(
                    "the reverse primitive's end misses its end state: {err:?}"
                )));
            }
            let mut r = self.primitive(h, end, &controls, &traj, a, p.iterations);
            r.direction = Direction::Reverse;
            if let Some(why) = self.limits.violation(&r.metrics) {
                return Err(fail(format!("the reverse primitive is infeasible: {why}")));
            }
            out.push(r);
        }
        Ok((out, deviation))
    }

    /// The distinctness and count filters over one representative's candidates (sorted by
    /// length).
    fn filter(&self, solved: Vec<Solved>, res: f64) -> Vec<Solved> {
        let f = &self.spec.filters;
        let within = f.pass_through_m.unwrap_or(0.5 * res);
        let heading_tol = 0.5 * self.headings.min_gap();
        let mut kept: Vec<Solved> = Vec::new();
        for s in solved {
            if f.max_per_heading.is_some_and(|m| kept.len() >= m) {
                break;
            }
            if f.distinct {
                let redundant = kept.iter().any(|k| {
                    let Some(ke) = k.trajectory.terminal() else {
                        return false;
                    };
                    // Does s pass through k's end state before its own end?
                    let own_end = s.metrics.length_m - 0.5 * res;
                    s.trajectory.samples.iter().any(|p| {
                        p.arc_length < own_end
                            && (p.x - ke.x).hypot(p.y - ke.y) <= within
                            && angle_diff(p.yaw_unwrapped, ke.yaw_unwrapped).abs() <= heading_tol
                    })
                });
                if redundant {
                    continue;
                }
            }
            kept.push(s);
        }
        kept
    }

    fn primitive(
        &self,
        h: usize,
        end: [i64; 3],
        controls: &ControlRecord,
        traj: &Trajectory,
        a: &Assignment,
        iterations: usize,
    ) -> Primitive {
        let res = self.spec.grid.resolution_m;
        let e = end[2] as usize;
        let mut poses = resample(traj, 0.0, 0.0, res);
        let exact = [
            end[0] as f64 * res,
            end[1] as f64 * res,
            self.headings.angle(e),
        ];
        let simulated_end = poses.last().copied().unwrap_or(exact);
        if let Some(last) = poses.last_mut() {
            *last = exact;
        }
        let change = angle_diff(self.headings.angle(e), self.headings.angle(h));
        Primitive {
            trajectory_id: 0,
            start_angle_index: h,
            end_angle_index: e,
            end_cell: [end[0], end[1]],
            left_turn: change > 1e-12,
            metrics: Metrics::of(traj, self.wheels()),
            controls: controls.clone(),
            poses,
            simulated_end: [
                simulated_end[0],
                simulated_end[1],
                normalize_0_2pi(simulated_end[2]),
            ],
            solved_for_heading: a.representative,
            symmetry: a.symmetry.name().to_string(),
            iterations,
            direction: Direction::Forward,
        }
    }
}

/// One representative's kept candidates and its counts (solved, converged, feasible).
type RepOutcome = (usize, Vec<Solved>, [usize; 3]);

/// One heading's primitives (forward, then reverse), how many are images, their largest
/// deviation, how many are reverse and their largest deviation from the reflection.
struct HeadingOutcome {
    primitives: Vec<Primitive>,
    mirrored: usize,
    deviation: f64,
    reversed: usize,
    reverse_deviation: f64,
}

/// A converged, feasible candidate of a representative heading.
#[derive(Debug, Clone)]
struct Solved {
    job: usize,
    end: [i64; 3],
    controls: ControlRecord,
    trajectory: Trajectory,
    metrics: Metrics,
    iterations: usize,
}

/// The solver's tolerances with a hair of slack for re-simulation round-off.
fn loose(o: &GeneratorOptions) -> roughtraj::inverse::Tolerances {
    let mut t = o.tolerances;
    for v in [
        &mut t.x_m,
        &mut t.y_m,
        &mut t.yaw_rad,
        &mut t.omega_rad_s,
        &mut t.v_m_s,
    ] {
        *v *= 1.0 + 1e-6;
    }
    t
}

/// Largest difference between the image of `rep` under `g` and `image`, over matching samples
/// (m for positions, rad for headings); ∞ if their sample counts differ.
fn image_deviation(rep: &Trajectory, image: &Trajectory, g: GridSymmetry) -> f64 {
    if rep.samples.len() != image.samples.len() {
        return f64::INFINITY;
    }
    rep.samples
        .iter()
        .zip(&image.samples)
        .map(|(a, b)| {
            let (x, y) = g.point(a.x, a.y);
            let yaw = g.heading(a.yaw_unwrapped);
            (x - b.x)
                .abs()
                .max((y - b.y).abs())
                .max(angle_diff(yaw, b.yaw_unwrapped).abs())
        })
        .fold(0.0, f64::max)
}

/// Largest difference between the point reflection (x, y, ψ) ↦ (−x, −y, ψ) about the start
/// of `forward` and `reverse`, over matching samples (m, rad); ∞ if the counts differ.
fn reflection_deviation(forward: &Trajectory, reverse: &Trajectory) -> f64 {
    if forward.samples.len() != reverse.samples.len() {
        return f64::INFINITY;
    }
    let (Some(f0), Some(r0)) = (forward.samples.first(), reverse.samples.first()) else {
        return f64::INFINITY;
    };
    forward
        .samples
        .iter()
        .zip(&reverse.samples)
        .map(|(a, b)| {
            let (x, y) = (2.0 * f0.x - a.x, 2.0 * f0.y - a.y);
            (x - b.x)
                .abs()
                .max((y - b.y).abs())
                .max((a.yaw_unwrapped - b.yaw_unwrapped).abs())
                .max((a.t - b.t).abs())
                .max((a.v + b.v).abs())
                .max((a.omega - b.omega).abs())
                .max((r0.x - f0.x).abs() + (r0.y - f0.y).abs())
        })
        .fold(0.0, f64::max)
}

/// A short reason for a failed solve.
pub(crate) fn failure_reason(e: &InverseError) -> String {
    match e {
        InverseError::NotConverged {
            stage,
            termination,
            iterations,
            ..
        } => format!(
            "the {stage} solve did not converge ({termination:?} after {iterations} iterations)"
        ),
        other => other.to_string(),
    }
}

/// Checks that `jobs` holds every index below `count` exactly once.
pub(crate) fn check_coverage(
    jobs: impl Iterator<Item = usize>,
    count: usize,
) -> Result<(), LatticeError> {
    let mut seen = vec![false; count];
    for j in jobs {
        match seen.get_mut(j) {
            None => {
                return Err(LatticeError::Shard {
                    message: format!(
                        "job {j} does not exist (the spec has {count} jobs): was the shard made from another spec?"
                    ),
                });
            }
            Some(true) => {
                return Err(LatticeError::Shard {
                    message: format!("job {j} appears twice: a shard was given twice"),
                });
            }
            Some(s) => *s = true,
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        return Err(LatticeError::Shard {
            message: format!(
                "job {missing} of {count} has no result: merge every shard of the run"
            ),
        });
    }
    Ok(())
}
