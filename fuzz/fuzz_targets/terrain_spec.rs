//! Fuzz target `terrain_spec`: see `roughtraj_cli::fuzzing`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    roughtraj_cli::fuzzing::run("terrain_spec", data);
});
