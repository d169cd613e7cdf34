//! Shader checks that need no GPU: every specialisation of the WGSL program
//! parses and validates with naga, and every host-shared struct has the same
//! size and member offsets as its `Gpu*` mirror in src/flatten.rs.

use caustica::flatten::host_layouts;
use caustica::specialise::{compose, validate, Features};

#[test]
fn every_feature_combination_validates() {
    for features in Features::every_combination() {
        let source = compose(&features).unwrap_or_else(|e| panic!("{features:?}: {e}"));
        validate(&source).unwrap_or_else(|e| panic!("{features:?}:\n{e}"));
    }
}

#[test]
fn unused_features_leave_no_code_or_binding() {
    let none = compose(&Features::default()).unwrap();
    for absent in [
        "var<storage, read> spheres",
        "var<storage, read> lights",
        "fn scatter_glass",
        "fn scatter_mirror",
        "fn scatter_diffuse",
    ] {
        assert!(
            !none.contains(absent),
            "`{absent}` left in a shader for an empty scene"
        );
    }
    let all = compose(&Features::all()).unwrap();
    for present in [
        "var<storage, read> spheres",
        "var<storage, read> lights",
        "fn scatter_glass",
        "fn scatter_mirror",
        "fn scatter_diffuse",
    ] {
        assert!(
            all.contains(present),
            "`{present}` missing with every feature on"
        );
    }
}

#[test]
fn gpu_mirrors_match_naga_layouts() {
    let module = validate(&compose(&Features::all()).unwrap()).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for host in host_layouts() {
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(host.wgsl_name))
            .unwrap_or_else(|| panic!("no WGSL struct {}", host.wgsl_name));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{} is not a struct", host.wgsl_name)
        };
        assert_eq!(*span as usize, host.size, "size of {}", host.wgsl_name);
        assert_eq!(
            layouter[handle].size as usize, host.size,
            "layouter size of {}",
            host.wgsl_name
        );
        let wgsl: Vec<(String, usize)> = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .collect();
        let rust: Vec<(String, usize)> = host
            .members
            .iter()
            .map(|(n, o)| (n.to_string(), *o))
            .collect();
        assert_eq!(
            wgsl, rust,
            "members (name, offset) of {} vs Gpu{}",
            host.wgsl_name, host.wgsl_name
        );
    }
}
