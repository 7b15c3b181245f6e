//! Fuzz target `poses_csv`: see `roughtraj_cli::fuzzing`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    roughtraj_cli::fuzzing::run("poses_csv", data);
});
