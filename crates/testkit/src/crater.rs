//! The paper's §6.1 crater, read from `examples/crater.toml`.

use roughtraj_terrain::{Crater, ParameterError, TerrainSpec};

/// The text of `examples/crater.toml`, compiled in: the one definition of the crater demo's
/// terrain, start and goal that tests and benchmarks read.
pub const CRATER_TOML: &str = include_str!("../../../examples/crater.toml");

/// The start of the example: world pose (m, rad) and current speed (m/s) and yaw rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExampleStart {
    /// World x, m.
    pub x: f64,
    /// World y, m.
    pub y: f64,
    /// Heading, rad.
    pub yaw: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Yaw rate, rad/s.
    pub omega: f64,
}

/// The goal of the example, relative to the start (x ahead, y to the left, yaw change; terminal
/// speed and yaw rate), as the inverse crate's `Goal` takes it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExampleGoal {
    /// Ahead of the start, m.
    pub x: f64,
    /// Left of the start, m.
    pub y: f64,
    /// Heading change, rad.
    pub yaw: f64,
    /// Terminal speed, m/s.
    pub v: f64,
    /// Terminal yaw rate, rad/s.
    pub omega: f64,
}

/// `examples/crater.toml` parsed: the crater terrain (concrete, so benchmarks measure it without
/// dynamic dispatch), the start and the goal. The `[vehicle]` table is the facade's business
/// (`roughtraj::Scenario`) and is not read here.
#[derive(Debug, Clone, PartialEq)]
pub struct CraterExample {
    /// The crater (rim radius 4.5 m centred at (1.0, 0.5), 1.5 m deep, rim 0.4 m high and
    /// 1.0 m wide, as the file says).
    pub terrain: Crater,
    /// The start.
    pub start: ExampleStart,
    /// The goal, relative to the start.
    pub goal: ExampleGoal,
}

/// Why `examples/crater.toml` could not be read as the crater example.
#[derive(Debug, thiserror::Error)]
pub enum CraterExampleError {
    /// The file is not TOML of the expected shape.
    #[error("examples/crater.toml does not parse as a scenario with a crater")]
    Toml(#[from] toml::de::Error),
    /// Its `[terrain]` is not a crater.
    #[error(
        "examples/crater.toml's [terrain] is a {found:?}, not a crater; restore `kind = \"crater\"`"
    )]
    NotACrater {
        /// The terrain the file describes instead.
        found: Box<TerrainSpec>,
    },
    /// A crater parameter is invalid.
    #[error("examples/crater.toml's [terrain] has an invalid parameter")]
    Parameter(#[from] ParameterError),
}

#[derive(serde::Deserialize)]
struct File {
    terrain: TerrainSpec,
    start: ExampleStart,
    goal: ExampleGoal,
    #[serde(rename = "vehicle")]
    _vehicle: toml::Value,
}

/// Parses [`CRATER_TOML`] (through the scenario files' own [`TerrainSpec`] for the terrain).
///
/// # Errors
/// [`CraterExampleError`] when the file no longer describes a crater scenario.
pub fn crater_example() -> Result<CraterExample, CraterExampleError> {
    let file: File = toml::from_str(CRATER_TOML)?;
    let TerrainSpec::Crater {
        cx,
        cy,
        radius,
        depth,
        rim_height,
        rim_width,
    } = file.terrain
    else {
        return Err(CraterExampleError::NotACrater {
            found: Box::new(file.terrain),
        });
    };
    Ok(CraterExample {
        terrain: Crater::new(cx, cy, radius, depth, rim_height, rim_width)?,
        start: file.start,
        goal: file.goal,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use roughtraj_terrain::Terrain;

    #[test]
    fn the_example_is_the_papers_crater() {
        let c = crater_example().unwrap();
        // The paper's §6.1 set-up: start at rest pose at 1 m/s, goal (3, 5) m, 1 rad, 1 m/s.
        assert_eq!(
            c.start,
            ExampleStart {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
                v: 1.0,
                omega: 0.0
            }
        );
        assert_eq!(
            c.goal,
            ExampleGoal {
                x: 3.0,
                y: 5.0,
                yaw: 1.0,
                v: 1.0,
                omega: 0.0
            }
        );
        // Floor 1.5 m deep at the centre, flat far away.
        assert!((c.terrain.sample(1.0, 0.5).unwrap().height + 1.5).abs() < 1e-12);
        assert_eq!(c.terrain.sample(40.0, 0.5).unwrap().height, 0.0);
        assert_eq!(
            c.terrain,
            Crater::new(1.0, 0.5, 4.5, 1.5, 0.4, 1.0).unwrap()
        );
    }
}
