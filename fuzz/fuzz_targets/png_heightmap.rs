//! Fuzz target `png_heightmap`: see `roughtraj_cli::fuzzing`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    roughtraj_cli::fuzzing::run("png_heightmap", data);
});
