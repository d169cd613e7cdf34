//! The scene loader on arbitrary text: the checks are caustica::fuzzing::scene_toml
//! (shared with tests/fuzz_regressions.rs, which replays what was found).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    caustica::fuzzing::scene_toml(data);
});
