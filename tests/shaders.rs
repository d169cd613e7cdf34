//! Shader checks that need no GPU: every specialisation of the WGSL program
//! parses and validates with naga, and every host-shared struct has the same
//! size and member offsets as its `Gpu*` mirror in src/gpu/layout.rs.

use caustica::flatten::Flattened;
use caustica::gpu::{display_layouts, host_layouts, probe_layouts, sampling_layouts, Kernel};
use caustica::gpu::{GpuSphere, GpuTriangle};
use caustica::specialise::{compose, compose_kernel, validate, Features, SceneCode};

/// The scene code of `features` for two of each record it compiles in
/// (triangles, spheres, materials, lights), so the generated code is
/// validated too.
fn code(features: &Features) -> SceneCode {
    let triangle = GpuTriangle {
        v0: [0.0, 0.0, 1.0],
        v1: [1.0, -0.0, 1.0],
        v2: [0.0, 1e-40, 1.5],
        ..Default::default()
    };
    let sphere = GpuSphere {
        center: [0.0, -1e5, 0.25],
        radius: 1e5,
        ..Default::default()
    };
    let flat = Flattened {
        triangles: vec![triangle; 2],
        world_triangles: 2,
        spheres: vec![sphere; 2],
        materials: vec![Default::default(); 2],
        lights: vec![Default::default(); 2],
        ..Default::default()
    };
    SceneCode::of(features, &flat)
}

#[test]
fn every_feature_combination_validates() {
    every_combination_validates(Kernel::Trace);
}

/// The SPIR-V that wgpu's Vulkan backend would get, for every feature
/// combination and every kind of override value: naga's SPIR-V writer has
/// panicked on WGSL that validates, and this finds that without a GPU.
#[test]
fn every_specialisation_translates_to_spirv() {
    let settings: [&[(&str, f64)]; 3] = [
        &[],
        &[
            ("MAX_BOUNCES", 3.0),
            ("SHADOWS", 0.0),
            ("INDIRECT", 0.0),
            ("FILTER", 0.0),
            ("SAMPLER", 0.0),
        ],
        &[
            ("MAX_BOUNCES", f64::from(u32::MAX)),
            ("FILTER", 2.0),
            ("FILTER_SIGMA", 0.7),
        ],
    ];
    for features in Features::every_combination() {
        let (module, info) = validate(&compose(&features, &code(&features)).unwrap()).unwrap();
        for constants in settings {
            let mut map = naga::back::PipelineConstants::default();
            for (k, v) in constants {
                map.insert(k.to_string(), *v);
            }
            let entry = (naga::ShaderStage::Compute, caustica::specialise::ENTRY_POINT);
            let (module, info) = naga::back::pipeline_constants::process_overrides(&module, &info, Some(entry), &map)
                .unwrap_or_else(|e| panic!("{features:?} {constants:?}: {e}"));
            let options = naga::back::spv::PipelineOptions {
                shader_stage: naga::ShaderStage::Compute,
                entry_point: entry.1.into(),
            };
            let words =
                naga::back::spv::write_vec(&module, &info, &naga::back::spv::Options::default(), Some(&options))
                    .unwrap_or_else(|e| panic!("{features:?} {constants:?}: {e}"));
            assert_eq!(words[0], 0x0723_0203, "SPIR-V magic number");
        }
    }
}

/// Code and bindings that exist only for a feature: gone from an empty
/// scene's shader, present with every feature on.
const FEATURE_ONLY: &[&str] = &[
    "var spheres: texture_storage_2d<rgba32uint, read>",
    "var lights: texture_storage_2d<rgba32uint, read>",
    "fn glass_sample",
    "fn mirror_sample",
    "fn diffuse_sample",
    "var emitters: texture_storage_2d<rgba32uint, read>",
    "fn sample_area_lights",
    "APERTURE * sample_concentric_disk",
];

#[test]
fn unused_features_leave_no_code_or_binding() {
    let none = compose(&Features::default(), &SceneCode::default()).unwrap();
    let all = compose(&Features::all(), &SceneCode::default()).unwrap();
    for code in FEATURE_ONLY {
        assert!(!none.contains(code), "`{code}` left in a shader for an empty scene");
        assert!(all.contains(code), "`{code}` missing with every feature on");
    }
}

/// A scene whose spheres, materials and lights are compiled in (scene
/// code) binds no texture for them, in the trace kernel and the probe; the
/// same scene read from textures declares all three.
#[test]
fn compiled_in_records_leave_their_bindings_out() {
    let inlined = Features {
        inline_spheres: true,
        inline_materials: true,
        inline_lights: true,
        ..Features::all()
    };
    let declarations = [
        "var spheres: texture_storage_2d<rgba32uint, read>",
        "var materials: texture_storage_2d<rgba32uint, read>",
        "var lights: texture_storage_2d<rgba32uint, read>",
    ];
    for kernel in [Kernel::Trace, Kernel::Probe] {
        let with = compose_kernel(kernel, &inlined, &code(&inlined)).unwrap();
        validate(&with).unwrap_or_else(|e| panic!("{kernel:?}:\n{e}"));
        let buffered = inlined.without_scene_code();
        let without = compose_kernel(kernel, &buffered, &code(&buffered)).unwrap();
        for d in declarations {
            assert!(!with.contains(d), "{kernel:?}: `{d}` declared though compiled in");
            // The probe reads no lights, and materials only for
            // index-matched glass (on in `all`).
            if kernel == Kernel::Trace || !d.contains("lights") {
                assert!(without.contains(d), "{kernel:?}: `{d}` missing from the buffered scene");
            }
        }
    }
}

#[test]
fn gpu_mirrors_match_naga_layouts() {
    check_layouts(Kernel::Trace, host_layouts());
    check_layouts(Kernel::Probe, probe_layouts());
    check_layouts(Kernel::Display, display_layouts());
    check_layouts(Kernel::Sampling, sampling_layouts());
}

/// Every specialisation of `kernel` parses and validates.
fn every_combination_validates(kernel: Kernel) {
    for features in Features::every_combination() {
        let source = compose_kernel(kernel, &features, &code(&features))
            .unwrap_or_else(|e| panic!("{kernel:?} {features:?}: {e}"));
        validate(&source).unwrap_or_else(|e| panic!("{kernel:?} {features:?}:\n{e}"));
    }
}

/// Every probe specialisation validates too.
#[test]
fn every_probe_combination_validates() {
    every_combination_validates(Kernel::Probe);
}

/// And every specialisation of the sampling test kernel.
#[test]
fn every_sampling_kernel_combination_validates() {
    every_combination_validates(Kernel::Sampling);
}

fn check_layouts(kernel: Kernel, layouts: Vec<caustica::gpu::HostLayout>) {
    let (module, _) = validate(&compose_kernel(kernel, &Features::all(), &SceneCode::default()).unwrap()).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for host in layouts {
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(host.wgsl_name))
            .unwrap_or_else(|| panic!("no WGSL struct {}", host.wgsl_name));
        let naga::TypeInner::Struct { ref members, span } = ty.inner else {
            panic!("{} is not a struct", host.wgsl_name)
        };
        assert_eq!(span as usize, host.size, "size of {}", host.wgsl_name);
        assert_eq!(
            layouter[handle].size as usize, host.size,
            "layouter size of {}",
            host.wgsl_name
        );
        let wgsl: Vec<(String, usize)> = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .collect();
        let rust: Vec<(String, usize)> = host.members.iter().map(|(n, o)| (n.to_string(), *o)).collect();
        assert_eq!(
            wgsl, rust,
            "members (name, offset) of {} vs Gpu{}",
            host.wgsl_name, host.wgsl_name
        );
    }
}

/// Which scenes defer a bounce's shadow ray to the next step's walk
/// (`DEFERRED_SHADOWS`, Features::defer_shadow_ray): a triangle BVH lit by
/// one delta light (fig10, the dragon), by one picked among several
/// (`light_selection`), or a sky alone, where it measured faster on
/// lavapipe; not compiled-in or instanced triangles, not two lights summed
/// (a second walk would cost more than the pair saves), not area lights
/// (measured slower).
#[test]
fn shadow_rays_are_deferred_where_that_measured_faster() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let load =
        |text: &str| caustica::scene::parse_in(text, "scene", &root.join("scenes")).unwrap_or_else(|e| panic!("{e}"));
    let fig10 = std::fs::read_to_string(root.join("scenes/fig10.toml")).unwrap();
    let deferred = |text: &str| Features::of(&load(text)).is_set("DEFERRED_SHADOWS").unwrap();
    assert!(deferred(&fig10), "fig10");
    let sky = fig10.replace(
        "[[light]]\ntype = \"point\"\nposition = [-10, 20, 40]\npower = 2e10\n",
        "",
    ) + "[environment]\nfile = \"env/sky.exr\"\n";
    assert!(deferred(&sky), "a sky alone");
    let two = fig10.clone() + "[[light]]\ntype = \"point\"\nposition = [10, 20, 40]\npower = 1e10\n";
    // Two lights: one picked per bounce by default, so its ray defers;
    // summed, there would be two rays a bounce.
    assert!(deferred(&two), "two point lights, one picked a bounce");
    let two = two.replace("[render]\n", "[render]\nlight_selection = \"all\"\n");
    assert!(!deferred(&two), "two point lights summed");
    let lamp = fig10.clone()
        + "[[material]]\nname = \"lamp\"\ntype = \"diffuse\"\nemission = [5, 5, 5]\n"
        + "[[sphere]]\ncenter = [0, 30, 0]\nradius = 2\nmaterial = \"lamp\"\n";
    assert!(!deferred(&lamp), "an area light");
    let cornell = std::fs::read_to_string(root.join("scenes/cornell-box.toml")).unwrap();
    assert!(!deferred(&cornell), "compiled-in triangles");
    for (text, want) in [(&fig10, true), (&two, false)] {
        let features = Features::of(&load(text));
        let kernel = compose_kernel(Kernel::Trace, &features, &code(&features)).unwrap();
        assert_eq!(kernel.contains("fn closest_hit_with_deferred("), want);
    }
}
