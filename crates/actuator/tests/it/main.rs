//! Integration tests for roughtraj-actuator: kinematics, dynamics, slip, the whole model, specs.
#![allow(clippy::unwrap_used, clippy::panic)]

mod dynamics;
mod kinematics;
mod lag;
mod model;
mod reference;
mod slip;
mod spec;
mod tangent;
