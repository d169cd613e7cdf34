//! The state-file parser on arbitrary bytes: the checks are caustica::fuzzing::state
//! (shared with tests/fuzz_regressions.rs, which replays what was found).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    caustica::fuzzing::state(data);
});
