//! Integration tests of the `roughtraj` binary: run it, then check its outputs against the
//! terrain built independently from the same spec.
#![allow(clippy::unwrap_used, clippy::panic)]

mod common;
mod demo;
mod errors;
mod figures;
mod fuzz_corpus;
mod lattice;
mod plan;
mod reliability;
mod settle;
mod vehicle;
mod view;
