//! The state-file parser past its checksum: the checks are caustica::fuzzing::state_sealed
//! (shared with tests/fuzz_regressions.rs, which replays what was found).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    caustica::fuzzing::state_sealed(data);
});
