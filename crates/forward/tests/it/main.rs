//! Integration tests of roughtraj-forward: closed-form motions, integrator order, slopes, lags.
#![allow(clippy::unwrap_used, clippy::panic)]

mod controls;
mod integration;
mod jacobian;
mod simulate;
