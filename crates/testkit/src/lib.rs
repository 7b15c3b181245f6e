//! Test data shared by roughtraj's tests, benchmarks and experiments — one definition each, so
//! they cannot drift apart (dev-only, never published: crates take it as a dev-dependency; see
//! its Cargo.toml).
//!
//! - [`SeededRng`]: a seedable, deterministic generator (SplitMix64 from `rand_xoshiro`), with
//!   independent per-trial [streams](SeededRng::stream) and the uniform draws the test data
//!   uses. Every random case depends only on its seed.
//! - [`rough_terrain`]: the roughness family of the §6.2 sweep (three waves and two Gaussian
//!   bumps with amplitudes proportional to the roughness ρ), and [`oracle_waves`], the smooth
//!   two-wave terrain the suspension oracles and benchmarks use.
//! - [`crater_example`]: the paper's §6.1 crater, its start and its goal, read from
//!   `examples/crater.toml` (compiled in), the scenario file the CLI's users run.
//!
//! ```
//! use roughtraj_terrain::Terrain;
//! use roughtraj_testkit::{SeededRng, crater_example, rough_terrain};
//!
//! let mut rng = SeededRng::stream(7, 3);
//! let hills = rough_terrain(&mut rng, 0.1)?;
//! assert!(hills.sample(2.0, 1.0)?.height.abs() < 0.1 * (3.0 + 2.0 * 1.5));
//!
//! let crater = crater_example()?;
//! assert_eq!((crater.goal.x, crater.goal.y), (3.0, 5.0));
//! assert!(crater.terrain.sample(1.0, 0.5)?.height < -1.0); // the floor, 1.5 m deep
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod crater;
mod rng;
mod terrain;

pub use crater::{
    CRATER_TOML, CraterExample, CraterExampleError, ExampleGoal, ExampleStart, crater_example,
};
pub use rng::SeededRng;
pub use terrain::{oracle_waves, rough_terrain};
