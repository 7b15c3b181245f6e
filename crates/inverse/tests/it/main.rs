//! Integration tests of roughtraj-inverse: the paper's crater, planar goals, reachable random
//! goals on rough terrain, and failures that must be typed errors.
#![allow(clippy::unwrap_used, clippy::panic)]

mod closed_form;
mod common;
mod crater;
mod failures;
mod integration;
mod planar;
mod reverse;
mod robustness;
mod rough;
