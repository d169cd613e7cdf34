//! Mitsuba XML scenes through the importer and loader: the checks are
//! caustica::fuzzing::mitsuba_xml (shared with tests/fuzz_regressions.rs).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    caustica::fuzzing::mitsuba_xml(data);
});
