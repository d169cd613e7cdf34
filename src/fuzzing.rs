//! What each fuzz target checks (fuzz/fuzz_targets/), written once so the
//! fuzzers and the plain `cargo test` replay of their findings
//! (tests/fuzz_regressions.rs, inputs under fuzz/regressions/) run the same
//! code on stable Rust. Each check returns whether the parser accepted the
//! input, and panics where the fuzzer should report a crash.

use std::path::PathBuf;

/// Scene TOML: an error or a scene, never a panic; a scene it accepts
/// flattens (BVHs, emitters, alias tables) without one.
pub fn scene_toml(data: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(data) else {
        return false;
    };
    match crate::scene::parse(text, "<fuzz>") {
        Ok(scene) => {
            let _ = crate::flatten::flatten(&scene);
            true
        }
        Err(_) => false,
    }
}

/// A mesh file's bytes, through the loader (which reads paths: written to
/// a file of this process named by `extension`, `obj` or `ply`).
fn mesh(data: &[u8], extension: &str) -> bool {
    let path: PathBuf = std::env::temp_dir().join(format!(
        "caustica-fuzz-{}-{:?}.{extension}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&path, data).expect("the fuzz input's file is written");
    let accepted = crate::scene::mesh::read(&path).is_ok();
    let _ = std::fs::remove_file(&path);
    accepted
}

/// OBJ bytes (tobj, MTL, the loader's checks): a mesh or an error.
pub fn obj(data: &[u8]) -> bool {
    mesh(data, "obj")
}

/// PLY bytes (ASCII or binary): a mesh or an error.
pub fn ply(data: &[u8]) -> bool {
    mesh(data, "ply")
}

/// An OBJ and its MTL library through the scene loader (the MTL's
/// materials, colours, emissions and texture references become scene
/// materials): the first two bytes give the OBJ part's length (little
/// endian, modulo the rest's), the remainder is the MTL; the OBJ is read
/// with `mtllib fuzz.mtl` before it, in a `[[mesh]]` without a `material`.
pub fn obj_mtl(data: &[u8]) -> bool {
    if data.len() < 2 {
        return false;
    }
    let rest = &data[2..];
    let split = usize::from(u16::from_le_bytes([data[0], data[1]])) % (rest.len() + 1);
    let (obj, mtl) = rest.split_at(split);
    let dir = std::env::temp_dir().join(format!(
        "caustica-fuzz-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).expect("the fuzz folder is made");
    let mut with_lib = b"mtllib fuzz.mtl\n".to_vec();
    with_lib.extend_from_slice(obj);
    std::fs::write(dir.join("m.obj"), with_lib).expect("the OBJ is written");
    std::fs::write(dir.join("fuzz.mtl"), mtl).expect("the MTL is written");
    let scene = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[mesh]]\nfile = \"m.obj\"\n";
    match crate::scene::parse_in(scene, "<fuzz>", &dir) {
        Ok(scene) => {
            let _ = crate::flatten::flatten(&scene);
            true
        }
        Err(_) => false,
    }
}

/// A scene file's bytes through `scene::load` (written as `name` in a
/// folder of this process): an error or a scene, which flattens.
fn scene_file(data: &[u8], name: &str) -> bool {
    let dir = std::env::temp_dir().join(format!(
        "caustica-fuzz-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&dir).expect("the fuzz folder is made");
    let path = dir.join(name);
    std::fs::write(&path, data).expect("the fuzz input's file is written");
    match crate::scene::load(&path) {
        Ok(scene) => {
            let _ = crate::flatten::flatten(&scene);
            true
        }
        Err(_) => false,
    }
}

/// Mitsuba XML: the importer (src/scene/mitsuba.rs) and the TOML it
/// writes through the loader.
pub fn mitsuba_xml(data: &[u8]) -> bool {
    scene_file(data, "scene.xml")
}

/// glTF JSON (buffers as data URIs or missing): the importer
/// (src/scene/gltf.rs), its primitives and the TOML it writes.
pub fn gltf(data: &[u8]) -> bool {
    scene_file(data, "scene.gltf")
}

/// State-file bytes: a state or an error; a state it accepts writes back to
/// the same bytes.
pub fn state(data: &[u8]) -> bool {
    match crate::state::State::from_bytes(data) {
        Ok(state) => {
            let mut out = Vec::new();
            state.write_to(&mut out).expect("a state writes to memory");
            assert_eq!(out, data, "a state does not round-trip");
            true
        }
        Err(_) => false,
    }
}

/// State-file bytes past the checksum: their last 32 bytes replaced by the
/// BLAKE3 hash of the rest before [`state`], so mutations reach the header,
/// range and record checks instead of stopping at the checksum.
pub fn state_sealed(data: &[u8]) -> bool {
    if data.len() < 32 {
        return false;
    }
    let mut sealed = data.to_vec();
    let body = sealed.len() - 32;
    let sum = blake3::hash(&sealed[..body]);
    sealed[body..].copy_from_slice(sum.as_bytes());
    state(&sealed)
}

/// A target's check: whether the input was accepted.
pub type Check = fn(&[u8]) -> bool;

/// Every target by name (the fuzz/ folder names).
pub const TARGETS: &[(&str, Check)] = &[
    ("scene_toml", scene_toml),
    ("obj", obj),
    ("obj_mtl", obj_mtl),
    ("ply", ply),
    ("state", state),
    ("state_sealed", state_sealed),
    ("mitsuba_xml", mitsuba_xml),
    ("gltf", gltf),
];
