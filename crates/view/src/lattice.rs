//! The view of a lattice: its motion primitives over the terrain (flat ground for a flat
//! lattice), selectable by start heading, feasible and infeasible ones distinguished for a
//! terrain-aware set.

use roughtraj_terrain::Terrain;
use serde::Serialize;

use crate::ViewError;
use crate::mesh::{HeightMesh, Region};
use crate::page::{TerrainData, finite, terrain_data};

/// One drawn primitive: a polyline in the world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LatticePath {
    /// The flat lattice's primitive id (`trajectory_id`).
    pub trajectory_id: usize,
    /// Index of the start heading (into [`LatticeScene::heading_angles`]).
    pub start_heading: usize,
    /// Index of the end heading.
    pub end_heading: usize,
    /// For a terrain-aware set: whether the 3D solve is usable (status `feasible`); None for a
    /// flat lattice.
    pub feasible: Option<bool>,
    /// For a terrain-aware set: its status (`feasible`, `over_limit`, `not_converged`, …).
    pub status: Option<String>,
    /// The points (world x, y, z, m), start included.
    pub points: Vec<[f64; 3]>,
}

/// Everything a lattice view shows.
#[derive(Debug, Clone, Copy)]
pub struct LatticeScene<'a> {
    /// The page's title and heading.
    pub title: &'a str,
    /// The terrain (`Plane::FLAT` for a flat lattice).
    pub terrain: &'a dyn Terrain,
    /// Whether the primitives were solved on the terrain (feasibility is then drawn).
    pub terrain_aware: bool,
    /// The lattice's headings, rad.
    pub heading_angles: &'a [f64],
    /// The primitives.
    pub primitives: &'a [LatticePath],
}

#[derive(Debug, Serialize)]
pub(crate) struct LatticeData<'a> {
    terrain_aware: bool,
    heading_angles: &'a [f64],
    primitives: &'a [LatticePath],
}

/// The whole page's data for a lattice.
#[derive(Debug, Serialize)]
pub(crate) struct LatticeViewData<'a> {
    format: &'static str,
    kind: &'static str,
    title: &'a str,
    terrain: TerrainData,
    lattice: LatticeData<'a>,
}

impl<'a> LatticeViewData<'a> {
    pub(crate) fn new(
        scene: &LatticeScene<'a>,
        options: &crate::ViewOptions,
    ) -> Result<Self, ViewError> {
        if scene.primitives.is_empty() {
            return Err(ViewError::EmptyLattice);
        }
        for a in scene.heading_angles {
            finite("a heading angle", *a)?;
        }
        let mut points = Vec::new();
        for p in scene.primitives {
            if p.start_heading >= scene.heading_angles.len()
                || p.end_heading >= scene.heading_angles.len()
            {
                return Err(ViewError::HeadingIndex {
                    trajectory_id: p.trajectory_id,
                    headings: scene.heading_angles.len(),
                });
            }
            for q in &p.points {
                for v in q {
                    finite("a primitive's point", *v)?;
                }
                points.push((q[0], q[1]));
            }
        }
        let domain = scene.terrain.domain();
        let region = Region::around(
            points.iter().copied(),
            options.margin_m,
            options.margin_fraction,
            &domain,
        )
        .ok_or_else(|| {
            let (x, y) = points.first().copied().unwrap_or((0.0, 0.0));
            ViewError::NoTerrain {
                x_min: x,
                x_max: x,
                y_min: y,
                y_max: y,
            }
        })?;
        let mesh = HeightMesh::sample(scene.terrain, region, options)?;
        Ok(Self {
            format: "roughtraj-view/1",
            kind: "lattice",
            title: scene.title,
            terrain: terrain_data(&mesh),
            lattice: LatticeData {
                terrain_aware: scene.terrain_aware,
                heading_angles: scene.heading_angles,
                primitives: scene.primitives,
            },
        })
    }
}
