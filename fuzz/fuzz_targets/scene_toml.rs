//! The scene loader on arbitrary text: an error or a scene, never a panic,
//! and a scene it accepts flattens (BVHs, emitters) without one.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(scene) = caustica::scene::parse(text, "<fuzz>") {
            let _ = caustica::flatten::flatten(&scene);
        }
    }
});
