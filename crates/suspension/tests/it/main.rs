//! Integration tests of roughtraj-suspension: closed forms, finite differences, brute-force
//! contacts, an independent simulator's results, and error handling.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
mod errors;
mod hazards;
mod jacobian;
mod limits;
mod oracle;
mod path;
mod planes;
mod random_terrain;
mod sensitivity;
mod warm_start;
