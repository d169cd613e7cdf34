//! The state-file parser past its checksum: the fuzzer's bytes with their
//! last 32 replaced by the BLAKE3 hash of the rest, so mutations reach the
//! header, range and record checks instead of stopping at the checksum (the
//! plain `state` target). An error or a state, never a panic; an accepted
//! state writes back to the same bytes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.len() < 32 {
        return;
    }
    let mut sealed = data.to_vec();
    let body = sealed.len() - 32;
    let sum = blake3::hash(&sealed[..body]);
    sealed[body..].copy_from_slice(sum.as_bytes());
    if let Ok(state) = caustica::state::State::from_bytes(&sealed) {
        let mut out = Vec::new();
        state.write_to(&mut out).unwrap();
        assert_eq!(out, sealed, "a state does not round-trip");
    }
});
