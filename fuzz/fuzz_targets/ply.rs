//! The PLY reader on arbitrary bytes (written to a file of this process,
//! as the loader reads paths): an error or a mesh, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("caustica-fuzz-{}.ply", std::process::id()));
    std::fs::write(&path, data).unwrap();
    let _ = caustica::scene::mesh::read(&path);
});
