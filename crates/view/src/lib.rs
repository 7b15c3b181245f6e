//! roughtraj-view: see the rover drive. Builds one self-contained HTML file — three.js, the
//! page's script and style, and the data all inlined, so it opens offline in any browser without
//! a single network request — that shows a rough-terrain plan in 3D:
//!
//! - the terrain as a lit, height-shaded mesh with contour lines, sampled on a regular grid of at
//!   most [`ViewOptions::max_mesh_side`] cells a side over the region the plan covers and a
//!   margin around it;
//! - the rover as its real geometry (a [`Rover`]: a rocker-bogie's body, rockers, bogies and
//!   wheels, with the bogie behind or ahead of the rocker pivot, or a rigid chassis' wheels; the
//!   body's collision boxes), posed at every sample of the trajectory from the sample's settled
//!   configuration — world pose (x, y, z), attitude R = Rz(yaw)·Ry(pitch)·Rx(roll) and joint
//!   angles — and animated along it (play/pause, a time slider, a speed choice); lifted wheels
//!   are highlighted;
//! - the hazards of each sample ([`PathHazards`]): the 3D path coloured by the stability margin,
//!   red where a limit is violated, and the values in the readout;
//! - the 3D path, the 2D (flat-ground) solution's path draped on the terrain, that solution
//!   driven on the real terrain, and the start and goal postures;
//! - orbit / pan / zoom with the mouse, a reset-view button, and a readout of t, x, y, z, roll,
//!   pitch, yaw and the joint angles of the sample at the slider.
//!
//! [`render_lattice_html`] draws a lattice instead ([`LatticeScene`]): its primitives over the
//! terrain, chosen by start heading, feasible and infeasible ones in two colours.
//!
//! # How the rover is posed
//! The page builds the rover as a scene-graph hierarchy that mirrors the suspension model: the
//! body at p = (x, y, z) with rotation Rz(ψ)·Ry(θ)·Rx(φ) (three.js Euler order `ZYX`); each
//! rocker at its pivot P_s (body frame) rotated by Ry(rocker_s); the front wheel at f_s and the
//! bogie pivot at b_s in the rocker frame; the bogie rotated by Ry(bogie_s) about its pivot,
//! carrying the middle and rear wheels at m_s and r_s. A positive joint angle puts the front end
//! of its link down, as in the suspension crate. Each wheel centre in the world is therefore
//! c_i = p + R·b_i(joints), the same chain the contact solver uses, and the browser test checks
//! that every drawn wheel centre lies one wheel radius from the contact point the solver found.
//!
//! # Terrain encoding
//! Heights are quantised to 16 bits over the sampled range, h ≈ z_min + k·z_step with
//! z_step = (z_max − z_min)/65534 (a 2 m range is stored to 31 µm), and k = 65535 marks a
//! no-data point; the page draws no triangle touching one. Samples of the trajectory are stored
//! as JSON numbers that round-trip exactly, so the readout shows the solver's own values.
//!
//! # Example
//! ```
//! use roughtraj_actuator::{Actuation, BodyVelocity};
//! use roughtraj_forward::{PolynomialControls, SimOptions, Simulator, StartState};
//! use roughtraj_suspension::{
//!     ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler,
//! };
//! use roughtraj_terrain::Wave;
//! use roughtraj_view::{Rover, Scene, ViewOptions, render_html};
//!
//! let ground = Wave::new(0.05, 1.5, 0.0, 0.0, 0.0)?;
//! let settler = Settler::new(RockerBogie::rocky7(), ContactModel::Disc, SettleOptions::default())?;
//! let mut sim = Simulator::new(settler, Actuation::rocky7_ideal(), SimOptions::default())?;
//! let start = StartState::new(PlanarPose::default(), BodyVelocity::new(0.5, 0.0));
//! let controls = PolynomialControls::cubic_linear(0.5, 0.0, [0.0; 4], 2.0)?;
//! let trajectory = sim.simulate_trajectory(&ground, &start, &controls, None)?;
//!
//! let rover = Rover::rocky7();
//! let scene = Scene {
//!     title: "Rocky 7 over a wave",
//!     terrain: &ground,
//!     rover: &rover,
//!     trajectory: &trajectory,
//!     flat_solution: None,
//!     flat_on_terrain: None,
//!     start: PlanarPose { x: 0.0, y: 0.0, yaw: 0.0 },
//!     goal: PlanarPose { x: 1.0, y: 0.0, yaw: 0.0 },
//!     hazards: None,
//! };
//! let html = render_html(&scene, &ViewOptions::default())?;
//! assert!(html.starts_with("<!DOCTYPE html>"));
//! assert!(!html.contains("<script src"), "everything is inlined");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod hazards;
mod lattice;
mod mesh;
mod page;
mod rover;

pub use hazards::{FLAG_BITS, PathHazards};
pub use lattice::{LatticePath, LatticeScene};
pub use mesh::{HeightMesh, Region, nice_contour_interval};
pub use page::THREE_VERSION;
pub use rover::{RigidWheel, Rover, RoverShape};

use roughtraj_forward::Trajectory;
use roughtraj_suspension::PlanarPose;
use roughtraj_terrain::Terrain;

/// Everything a view shows.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The page's title and heading.
    pub title: &'a str,
    /// The terrain, sampled into the mesh.
    pub terrain: &'a dyn Terrain,
    /// The vehicle drawn: a rocker-bogie (either bogie position) or a rigid chassis.
    pub rover: &'a Rover,
    /// The trajectory the rover drives (the 3D solution); every sample must carry its settled
    /// configuration (joint angles).
    pub trajectory: &'a Trajectory,
    /// The 2D (flat-ground, ideal-actuator) solution as the flat planner predicts it; drawn
    /// draped on the terrain.
    pub flat_solution: Option<&'a Trajectory>,
    /// The 2D solution's controls driven on the real terrain (the "2D miss" motion).
    pub flat_on_terrain: Option<&'a Trajectory>,
    /// The start posture (world frame).
    pub start: PlanarPose,
    /// The goal posture (world frame).
    pub goal: PlanarPose,
    /// The hazards of each sample of `trajectory` (the path is coloured by them, the readout
    /// shows them, lifted wheels are highlighted); None draws the path in one colour.
    pub hazards: Option<&'a PathHazards>,
}

/// How finely the view samples the terrain, and how much of it it shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewOptions {
    /// Most cells along either side of the terrain mesh (the page size grows with its square:
    /// 256 gives ~66 000 heights, ~175 kB).
    pub max_mesh_side: usize,
    /// Finest mesh cell, m: an analytic terrain is sampled at this spacing unless the region
    /// needs more than `max_mesh_side` cells; a grid terrain should pass its own cell size.
    pub finest_cell_m: f64,
    /// Least terrain shown around the paths, start and goal, m (clipped to a bounded terrain).
    pub margin_m: f64,
    /// Terrain shown around them as a fraction of the longer side of their bounding box, when
    /// that is more than `margin_m`.
    pub margin_fraction: f64,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            max_mesh_side: 256,
            finest_cell_m: 0.05,
            margin_m: 1.5,
            margin_fraction: 0.5,
        }
    }
}

/// Why a view could not be built. Each message says what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ViewError {
    /// The trajectory has no samples.
    #[error("the trajectory to view has no samples; simulate or plan it first")]
    EmptyTrajectory,
    /// A sample of the animated trajectory has no settled configuration (it was simulated in
    /// flat mode), so the rover's joints are unknown.
    #[error(
        "sample {index} of the trajectory has no settled suspension configuration (a flat-mode simulation?); view a trajectory simulated on the terrain"
    )]
    MissingConfiguration {
        /// 0-based sample index.
        index: usize,
    },
    /// A value that the view needs is NaN or infinite.
    #[error("{what} is not finite ({value}); the plan or geometry holds a NaN or infinity")]
    NonFinite {
        /// What the value is.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A lattice view with no primitive to draw.
    #[error("the lattice has no primitives to view; build one with `roughtraj lattice SPEC`")]
    EmptyLattice,
    /// A primitive's heading index is not one of the lattice's headings.
    #[error(
        "primitive {trajectory_id} names a heading beyond the lattice's {headings}; the lattice file is inconsistent"
    )]
    HeadingIndex {
        /// The primitive.
        trajectory_id: usize,
        /// How many headings the lattice has.
        headings: usize,
    },
    /// A hazard column does not have one value per trajectory sample.
    #[error(
        "the hazards' `{field}` has {len} values but the trajectory {samples}; give one per sample (and one gap per wheel)"
    )]
    HazardColumns {
        /// The column of [`PathHazards`].
        field: &'static str,
        /// Its length.
        len: usize,
        /// The number expected.
        samples: usize,
    },
    /// An option is out of range.
    #[error("view option `{field}`: {reason}")]
    InvalidOption {
        /// The field of [`ViewOptions`].
        field: &'static str,
        /// What is wrong and what is accepted.
        reason: &'static str,
    },
    /// No terrain could be sampled in the region to show (e.g. the paths lie off a bounded
    /// map, or every sampled point is a no-data cell).
    #[error(
        "the terrain has no data in the region to show (x ∈ [{x_min:.3}, {x_max:.3}] m, y ∈ [{y_min:.3}, {y_max:.3}] m); check that the plan lies on the map"
    )]
    NoTerrain {
        /// Region, m.
        x_min: f64,
        /// Region, m.
        x_max: f64,
        /// Region, m.
        y_min: f64,
        /// Region, m.
        y_max: f64,
    },
}

/// Builds the page: one HTML document with everything inlined.
///
/// # Errors
/// [`ViewError`] for an empty trajectory, a sample without a configuration, non-finite values,
/// bad options, or a region with no terrain data.
pub fn render_html(scene: &Scene<'_>, options: &ViewOptions) -> Result<String, ViewError> {
    let data = page::ViewData::new(scene, options)?;
    page::assemble(scene.title, &data)
}

/// Builds the page of a lattice: its primitives over the terrain, a start-heading control.
///
/// # Errors
/// [`ViewError`] for a lattice without primitives, a heading index out of range, non-finite
/// points, bad options, or a region with no terrain data.
pub fn render_lattice_html(
    scene: &LatticeScene<'_>,
    options: &ViewOptions,
) -> Result<String, ViewError> {
    let data = lattice::LatticeViewData::new(scene, options)?;
    page::assemble(scene.title, &data)
}
