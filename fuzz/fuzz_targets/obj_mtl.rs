//! An OBJ and its MTL library through the scene loader: the checks are
//! caustica::fuzzing::obj_mtl (shared with tests/fuzz_regressions.rs).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    caustica::fuzzing::obj_mtl(data);
});
