//! The fuzz targets' checks (caustica::fuzzing, the same code the fuzzers
//! run) on the inputs under fuzz/regressions/<target>/, on stable Rust:
//! every crash a fuzzer finds is added there, and hostile inputs written by
//! hand beside them. A file ending `.accept` must be accepted, `.reject`
//! refused with an error; none may panic (a panic fails the test with the
//! file's name). The targets' seeds (fuzz/seeds/) are replayed too, for
//! panics only.

use std::path::Path;

#[test]
fn fuzz_findings_and_hostile_inputs_replay() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut replayed = 0;
    for &(target, check) in caustica::fuzzing::TARGETS {
        for folder in ["regressions", "seeds"] {
            let Ok(entries) = std::fs::read_dir(root.join(folder).join(target)) else {
                continue;
            };
            let mut paths: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
            paths.sort();
            for path in paths {
                let data = std::fs::read(&path).unwrap();
                let accepted = std::panic::catch_unwind(|| check(&data))
                    .unwrap_or_else(|_| panic!("{target}: {} panics", path.display()));
                match path.extension().and_then(|e| e.to_str()) {
                    Some("accept") => assert!(accepted, "{target}: {} is refused", path.display()),
                    Some("reject") => assert!(!accepted, "{target}: {} is accepted", path.display()),
                    _ => {}
                }
                replayed += 1;
            }
        }
    }
    assert!(replayed >= 20, "only {replayed} inputs replayed");
}
