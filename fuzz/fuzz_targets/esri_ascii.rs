//! Fuzz target `esri_ascii`: see `roughtraj_cli::fuzzing`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    roughtraj_cli::fuzzing::run("esri_ascii", data);
});
