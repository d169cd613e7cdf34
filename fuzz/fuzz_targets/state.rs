//! The state-file parser on arbitrary bytes: an error or a state, never a
//! panic; a state it accepts writes back to the same bytes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(state) = caustica::state::State::from_bytes(data) {
        let mut out = Vec::new();
        state.write_to(&mut out).unwrap();
        assert_eq!(out, data, "a state does not round-trip");
    }
});
