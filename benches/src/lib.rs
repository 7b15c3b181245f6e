//! Shared helpers for the roughtraj benchmarks and experiments.
