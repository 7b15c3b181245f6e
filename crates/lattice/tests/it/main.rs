//! Integration tests of roughtraj-lattice: the planners' loader assumptions on the produced
//! files, the poses against an independent integration, symmetry, determinism and shards.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
mod determinism;
mod formats;
mod lut;
mod resume;
mod reverse;
mod spec;
mod terrain;
