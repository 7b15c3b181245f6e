//! Integration tests of the vehicle files: the presets, the derived layout, the checks.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod checks;
mod drive;
mod presets;
mod steering;
