//! Integration tests for roughtraj-newton: problems with known answers, failure handling,
//! option validation, allocation counts.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
mod failures;
mod lean;
mod least_squares;
mod min_norm;
mod refresh;
mod square;
