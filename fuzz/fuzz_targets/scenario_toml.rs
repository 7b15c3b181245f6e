//! Fuzz target `scenario_toml`: see `roughtraj_cli::fuzzing`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    roughtraj_cli::fuzzing::run("scenario_toml", data);
});
