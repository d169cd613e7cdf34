//! Specialise: the WGSL program for one scene. Modules under `shaders/` are
//! joined by a tiny import step (`#import name` pulls in
//! `shaders/lib/name.wgsl` once), `#ifdef FEATURE` / `#else` / `#endif`
//! blocks keep only the code the scene uses, and pipeline-overridable
//! constants carry the render settings. naga parses and validates the result
//! on the host, so a WGSL error is reported without a GPU.

pub mod scene_code;

use std::borrow::Cow;

use crate::flatten::Flattened;
use crate::gpu::bindings::{self, Kernel};
use crate::gpu::constants::{
    self, FILTER_BOX, FILTER_GAUSSIAN, FILTER_POINT, LIGHT_SAMPLING_BSDF, LIGHT_SAMPLING_MIS, LIGHT_SAMPLING_NEE,
    SAMPLER_INDEPENDENT, SAMPLER_SOBOL,
};
use crate::scene::{Distribution, Filter, LightSampling, LightSelection, MaterialKind, SamplerKind, Scene};
pub use scene_code::SceneCode;
use scene_code::{INLINE_LIGHTS_MAX, INLINE_MATERIALS_MAX, INLINE_SPHERES_MAX, INLINE_TRIANGLES_MAX};

/// The shader sources, embedded so the binary runs from any directory.
/// Two more modules are generated: `constants` (src/gpu/constants.rs) and
/// `bindings`, the kernel's declarations (src/gpu/bindings.rs).
const MODULES: &[(&str, &str)] = &[
    ("trace", include_str!("../../shaders/trace.wgsl")),
    ("types", include_str!("../../shaders/lib/types.wgsl")),
    ("scene", include_str!("../../shaders/lib/scene.wgsl")),
    ("material", include_str!("../../shaders/lib/material.wgsl")),
    ("triangle", include_str!("../../shaders/lib/triangle.wgsl")),
    ("bvh", include_str!("../../shaders/lib/bvh.wgsl")),
    ("texture", include_str!("../../shaders/lib/texture.wgsl")),
    ("probe", include_str!("../../shaders/probe.wgsl")),
    ("display", include_str!("../../shaders/display.wgsl")),
    ("sampling_kernel", include_str!("../../shaders/sampling.wgsl")),
    ("rng", include_str!("../../shaders/lib/rng.wgsl")),
    ("sampling", include_str!("../../shaders/lib/sampling.wgsl")),
    ("camera", include_str!("../../shaders/lib/camera.wgsl")),
    ("offset", include_str!("../../shaders/lib/offset.wgsl")),
    ("intersect", include_str!("../../shaders/lib/intersect.wgsl")),
    ("sphere", include_str!("../../shaders/lib/sphere.wgsl")),
    ("surface", include_str!("../../shaders/lib/surface.wgsl")),
    ("limit", include_str!("../../shaders/lib/limit.wgsl")),
    ("matched", include_str!("../../shaders/lib/matched.wgsl")),
    ("light", include_str!("../../shaders/lib/light.wgsl")),
    ("bsdf", include_str!("../../shaders/lib/bsdf.wgsl")),
    ("bsdf_diffuse", include_str!("../../shaders/lib/bsdf_diffuse.wgsl")),
    ("bsdf_mirror", include_str!("../../shaders/lib/bsdf_mirror.wgsl")),
    ("bsdf_glass", include_str!("../../shaders/lib/bsdf_glass.wgsl")),
    ("bsdf_conductor", include_str!("../../shaders/lib/bsdf_conductor.wgsl")),
    ("bsdf_plastic", include_str!("../../shaders/lib/bsdf_plastic.wgsl")),
    ("fresnel", include_str!("../../shaders/lib/fresnel.wgsl")),
    ("microfacet", include_str!("../../shaders/lib/microfacet.wgsl")),
    ("environment", include_str!("../../shaders/lib/environment.wgsl")),
    ("emitter", include_str!("../../shaders/lib/emitter.wgsl")),
    ("integrator", include_str!("../../shaders/lib/integrator.wgsl")),
    ("path", include_str!("../../shaders/lib/path.wgsl")),
    ("accum", include_str!("../../shaders/lib/accum.wgsl")),
];

/// The entry point of the trace shader.
pub const ENTRY_POINT: &str = "trace";

/// What a scene uses; each flag keeps one `#ifdef` block of WGSL (and, for
/// geometry and lights, one storage binding).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Features {
    pub spheres: bool,
    pub triangles: bool,
    /// Some triangle has vertex normals or texture coordinates.
    pub shading: bool,
    pub textures: bool,
    /// Some delta light (point, spot or directional).
    pub lights: bool,
    /// Some light is directional (its shadow rays run to infinity).
    pub directional: bool,
    pub diffuse: bool,
    pub mirror: bool,
    pub glass: bool,
    /// Some glass is a thin sheet (its own branch of glass sampling).
    pub thin_glass: bool,
    /// Some glass has equal inside and outside indices (it only tints:
    /// paths cross it without a bounce, shadow rays pass it). A feature of
    /// its own: the material lookup it needs on every shadow-ray hit cost
    /// 26% of fig7's speed on lavapipe when compiled into every glass scene.
    pub index_matched: bool,
    /// Some primitive in use emits light (area lights: next-event
    /// estimation, MIS, the emitters binding).
    pub emitters: bool,
    /// The camera has a lens (aperture > 0).
    pub thin_lens: bool,
    pub conductor: bool,
    pub plastic: bool,
    /// Some material in use is rough (alpha > 0): GGX, the rough glass
    /// branch, the tables binding.
    pub microfacet: bool,
    /// Some rough material's microfacets are Beckmann's (its D, G1 and
    /// sampling beside GGX's).
    pub beckmann: bool,
    /// An environment map lights the scene (its bindings, its light
    /// sampling).
    pub environment: bool,
    /// Some mesh is instanced: triangles are found through a top-level BVH
    /// over placements (the instances binding), each placement's ray in
    /// its object space.
    pub instances: bool,
    /// The world-space triangles are few (and neither instanced nor
    /// index-matched glass): compiled into the shader as literals and
    /// tested straight through (src/specialise/scene_code.rs), no BVH.
    pub inline_triangles: bool,
    /// The same for the spheres (and their records, read once per hit).
    pub inline_spheres: bool,
    /// The materials are few: picked from literals, not loaded.
    pub inline_materials: bool,
    /// So are the point, spot and directional lights.
    pub inline_lights: bool,
    /// Each path vertex sends one shadow ray to one delta light
    /// (`[render] light_selection`, [`crate::scene::LightSelection`]),
    /// instead of one to every delta light: picked by its unshadowed light
    /// there, or with `power_pick` by its power.
    pub one_light: bool,
    pub power_pick: bool,
    /// How many bindings the triangles, the BVH nodes and the shading
    /// records each take (0 or 1: one; see src/gpu/split.rs):
    /// `TRIANGLES_2` .. `TRIANGLES_4` and the like.
    pub windows: [u8; 3],
    /// Adaptive sampling: each tile's samples end at its own rate times the
    /// dispatch's range (the tile rates binding, src/adaptive.rs).
    pub adaptive: bool,
    /// A bounce's shadow rays are worth deferring: at most one, towards
    /// one point, spot or directional light (the scene's only one, or one
    /// picked among several: `one_light`; no area lights, no
    /// environment), or an environment alone. With a BVH of triangles,
    /// that ray then waits for the next step's walk (`DEFERRED_SHADOWS`).
    /// Measured on lavapipe (BENCHMARKS.md, issue 9): fig10 +13-22%, the
    /// bunny under a sky +1-3%, but under a spherical area light −3-6%;
    /// and a second shadow ray would need a walk of its own, whose mere
    /// presence in the kernel cost fig10 30%.
    pub defer_shadow_ray: bool,
}

impl Features {
    /// The features a scene needs: its object kinds and the material kinds
    /// some object actually refers to.
    pub fn of(scene: &Scene) -> Self {
        let mut used_materials: Vec<u32> = scene.spheres.iter().map(|s| s.material).collect();
        for m in &scene.meshes {
            used_materials.extend_from_slice(&m.materials);
        }
        for m in &scene.instanced {
            for i in &m.instances {
                match i.material {
                    Some(material) => used_materials.push(material),
                    None => used_materials.extend_from_slice(&m.mesh.materials),
                }
            }
        }
        let meshes = || scene.meshes.iter().chain(scene.instanced.iter().map(|m| &m.mesh));
        used_materials.sort_unstable();
        used_materials.dedup();
        let used =
            |want: fn(&MaterialKind) -> bool| used_materials.iter().any(|&m| want(&scene.materials[m as usize].kind));
        let index_matched = used(|k| k.index_matched());
        let world_triangles: usize = scene.meshes.iter().map(|m| m.triangles.len()).sum();
        let emitters = used_materials.iter().any(|&m| scene.materials[m as usize].emits());
        let delta_lights = scene.lights.len() + scene.directional_lights.len();
        let one_light = scene.render.light_selection.picks_one(delta_lights);
        // Shadow rays a bounce traces to delta lights.
        let delta_rays = if one_light { 1 } else { delta_lights };
        Features {
            spheres: !scene.spheres.is_empty(),
            triangles: meshes().next().is_some(),
            shading: meshes().any(|m| !m.normals.is_empty() || !m.uvs.is_empty()),
            textures: used_materials
                .iter()
                .any(|&m| scene.materials[m as usize].texture.is_some()),
            lights: !scene.lights.is_empty() || !scene.directional_lights.is_empty(),
            directional: !scene.directional_lights.is_empty(),
            diffuse: used(|k| matches!(k, MaterialKind::Diffuse)),
            mirror: used(|k| matches!(k, MaterialKind::Mirror)),
            glass: used(|k| matches!(k, MaterialKind::Glass { .. })),
            thin_glass: used(|k| matches!(k, MaterialKind::Glass { thin: true, .. }) && !k.index_matched()),
            index_matched,
            emitters,
            thin_lens: scene.camera.aperture > 0.0,
            conductor: used(|k| matches!(k, MaterialKind::Conductor { .. })),
            plastic: used(|k| matches!(k, MaterialKind::Plastic { .. })),
            microfacet: used(|k| k.alpha() > 0.0 && !k.index_matched()),
            beckmann: used_materials.iter().any(|&m| {
                let m = &scene.materials[m as usize];
                m.distribution == Distribution::Beckmann && m.kind.alpha() > 0.0 && !m.kind.index_matched()
            }),
            environment: scene.environment.is_some(),
            instances: !scene.instanced.is_empty(),
            inline_triangles: scene.instanced.is_empty()
                && !index_matched
                && (1..=INLINE_TRIANGLES_MAX).contains(&world_triangles),
            inline_spheres: !index_matched && (1..=INLINE_SPHERES_MAX).contains(&scene.spheres.len()),
            inline_materials: (1..=INLINE_MATERIALS_MAX).contains(&scene.materials.len()),
            inline_lights: (1..=INLINE_LIGHTS_MAX).contains(&delta_lights),
            windows: [1; 3],
            adaptive: scene.render.adaptive,
            one_light,
            power_pick: one_light && scene.render.light_selection == LightSelection::Power,
            defer_shadow_ray: !emitters && delta_rays + usize::from(scene.environment.is_some()) <= 1,
        }
    }

    /// Every feature on.
    pub fn all() -> Self {
        Features {
            spheres: true,
            triangles: true,
            shading: true,
            textures: true,
            lights: true,
            directional: true,
            diffuse: true,
            mirror: true,
            glass: true,
            thin_glass: true,
            index_matched: true,
            emitters: true,
            thin_lens: true,
            conductor: true,
            plastic: true,
            microfacet: true,
            beckmann: true,
            environment: true,
            instances: true,
            inline_triangles: false,
            inline_spheres: false,
            inline_materials: false,
            inline_lights: false,
            one_light: true,
            power_pick: true,
            windows: [4; 3],
            adaptive: true,
            defer_shadow_ray: true,
        }
    }

    /// Consistent combinations for validating every variant in tests
    /// (shading needs triangles, textures and emitters some geometry, rough
    /// materials a material that can be rough): every combination of the
    /// first eleven features, each with the last six set from a mix of its
    /// bits (so each of those is on in about half of them, beside any
    /// other), plus all 64 of the last six over no and every other
    /// feature.
    pub fn every_combination() -> impl Iterator<Item = Features> {
        let make = |bits: u32, late: u32| Features {
            spheres: bits & 1 != 0,
            triangles: bits & 2 != 0,
            shading: bits & 4 != 0,
            textures: bits & 8 != 0,
            lights: bits & 16 != 0,
            directional: bits & 16 != 0 && bits % 4 == 3,
            diffuse: bits & 32 != 0,
            mirror: bits & 64 != 0,
            glass: bits & 128 != 0,
            thin_glass: bits & 128 != 0 && bits % 5 == 2,
            index_matched: bits & 256 != 0,
            emitters: bits & 512 != 0,
            thin_lens: bits & 1024 != 0,
            conductor: late & 1 != 0,
            plastic: late & 2 != 0,
            microfacet: late & 4 != 0,
            environment: late & 8 != 0,
            instances: late & 16 != 0,
            beckmann: late & 32 != 0,
            inline_triangles: bits & 2 != 0 && bits % 5 == 1,
            inline_spheres: bits & 1 != 0 && bits % 3 == 1,
            inline_materials: bits % 4 == 1,
            inline_lights: bits & 16 != 0 && bits % 6 == 1,
            one_light: bits & 16 != 0 && bits % 5 == 3,
            power_pick: bits & 16 != 0 && bits % 5 == 3 && bits % 7 < 4,
            // Windowed arrays in one of four variants.
            windows: match bits % 7 {
                0 => [2, 1, 1],
                1 => [3, 4, 2],
                2 => [1, 1, 4],
                _ => [1; 3],
            },
            adaptive: bits % 9 == 2,
            defer_shadow_ray: bits % 3 != 1,
        };
        let mixed = (0u32..2048).map(move |bits| make(bits, (bits.wrapping_mul(0x9e37_79b9) >> 26) & 63));
        let late = (0u32..64).flat_map(move |late| [make(0, late), make(2047, late)]);
        mixed.chain(late).filter(|f| {
            (f.triangles || !f.shading)
                && (f.spheres || f.triangles || !f.textures)
                && (f.glass || !f.index_matched)
                && (f.spheres || f.triangles || !f.emitters)
                && (f.glass || f.conductor || f.plastic || !f.microfacet)
                && (f.microfacet || !f.beckmann)
                && (f.triangles || !f.instances)
                && !(f.inline_triangles && (f.instances || f.index_matched))
                && !(f.inline_spheres && f.index_matched)
        })
    }

    /// These features with every primitive read from its buffer (none
    /// compiled into the shader).
    pub fn without_scene_code(self) -> Self {
        Features {
            inline_triangles: false,
            inline_spheres: false,
            inline_materials: false,
            inline_lights: false,
            ..self
        }
    }

    /// The bindings `kernel` declares for these features.
    pub fn bindings(&self, kernel: Kernel) -> impl Iterator<Item = &'static bindings::Binding> + '_ {
        bindings::used(kernel, |f| self.is_set(f) == Some(true))
    }

    /// Whether the feature `name` (as `#ifdef` spells it) is on; `None` for
    /// an unknown name.
    pub fn is_set(&self, name: &str) -> Option<bool> {
        Some(match name {
            "SPHERES" => self.spheres,
            "TRIANGLES" => self.triangles,
            // A traversal for what is not compiled in.
            "BVH" => (self.spheres && !self.inline_spheres) || (self.triangles && !self.inline_triangles),
            // Two rays' queries in one walk of the triangle BVH (bvh.wgsl,
            // traverse_pair): where that is one tree, not placements' trees
            // or compiled-in triangles. (Walking a sphere BVH so lost 2-3%
            // on spheres200: BENCHMARKS.md, issue 9.)
            "PAIRED_WALK" => self.paired_walk(),
            // A step's shadow ray waits for the next step's walk, paired
            // with its ray, where a step has no second shadow ray.
            "DEFERRED_SHADOWS" => self.paired_walk() && self.defer_shadow_ray,
            "INLINE" => self.inline_spheres || self.inline_triangles || self.inline_materials || self.inline_lights,
            "INLINE_TRIANGLES" => self.inline_triangles,
            "INLINE_SPHERES" => self.inline_spheres,
            "INLINE_MATERIALS" => self.inline_materials,
            "INLINE_LIGHTS" => self.inline_lights,
            "ONE_LIGHT" => self.one_light,
            "POWER_PICK" => self.one_light && self.power_pick,
            // A BSDF that picks a lobe with a number of its own.
            "LOBE_CHOICE" => self.microfacet || self.plastic,
            "SHADING" => self.shading,
            "TEXTURES" => self.textures,
            "LIGHTS" => self.lights,
            "DIRECTIONAL_LIGHTS" => self.directional,
            "DIFFUSE" => self.diffuse,
            "MIRROR" => self.mirror,
            "GLASS" => self.glass,
            "THIN_GLASS" => self.thin_glass,
            "INDEX_MATCHED" => self.index_matched,
            "EMITTERS" => self.emitters,
            "THIN_LENS" => self.thin_lens,
            "CONDUCTOR" => self.conductor,
            "PLASTIC" => self.plastic,
            "MICROFACET" => self.microfacet,
            "BECKMANN" => self.beckmann,
            "ENVIRONMENT" => self.environment,
            "INSTANCES" => self.instances,
            "ADAPTIVE" => self.adaptive,
            _ => return self.window_feature(name),
        })
    }
}

impl Features {
    /// The world's triangles are one BVH (`PAIRED_WALK`).
    fn paired_walk(&self) -> bool {
        self.triangles && !self.inline_triangles && !self.instances
    }

    /// `TRIANGLES_n`, `NODES_n`, `SHADING_n` (n = 2 .. 4): the array takes
    /// at least n bindings (and the feature of the array itself is on).
    fn window_feature(&self, name: &str) -> Option<bool> {
        let (array, n) = name.rsplit_once('_')?;
        let n: u8 = n.parse().ok().filter(|n| (2..=4).contains(n))?;
        let (k, on) = match array {
            "TRIANGLES" => (0, self.triangles),
            "NODES" => (1, self.spheres || self.triangles),
            "SHADING" => (2, self.shading),
            _ => return None,
        };
        Some(on && self.windows[k] >= n)
    }
}

/// Joins the modules for `features` into the trace shader's WGSL source.
pub fn compose(features: &Features, code: &SceneCode) -> Result<String, String> {
    compose_kernel(Kernel::Trace, features, code)
}

/// Joins the modules of `kernel`, starting from its entry module
/// (`trace`, or `probe`, the geometry queries of src/probe.rs); `code` is
/// the module `scene_code` (the scene's compiled-in primitives).
pub fn compose_kernel(kernel: Kernel, features: &Features, code: &SceneCode) -> Result<String, String> {
    let mut out = String::new();
    let entry = kernel.module();
    let mut imported = vec![entry];
    let sources = Sources { kernel, features, code };
    expand(entry, &sources, &mut imported, &mut out)?;
    Ok(out)
}

/// What a kernel's modules are made from.
struct Sources<'a> {
    kernel: Kernel,
    features: &'a Features,
    code: &'a SceneCode,
}

/// The text of the shader file module `name` (shaders/lib/NAME.wgsl or an
/// entry point's file), as embedded.
pub fn module_text(name: &str) -> &'static str {
    MODULES.iter().find(|(n, _)| *n == name).map_or("", |(_, s)| *s)
}

/// The source of module `name`: a file under shaders/, or generated.
fn module_source(name: &str, sources: &Sources) -> Option<(&'static str, Cow<'static, str>)> {
    let Sources { kernel, features, code } = *sources;
    match name {
        "constants" => Some(("constants", constants::wgsl().into())),
        "scene_code" => Some(("scene_code", Cow::Owned(code.source().to_owned()))),
        "bindings" => {
            let declared: Vec<&bindings::Binding> = features.bindings(kernel).collect();
            let mut source = bindings::wgsl(declared.iter().copied());
            source.push_str(&crate::gpu::split::accessors(&declared));
            Some(("bindings", source.into()))
        }
        _ => MODULES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(n, s)| (*n, Cow::Borrowed(*s))),
    }
}

fn expand(name: &str, sources: &Sources, imported: &mut Vec<&'static str>, out: &mut String) -> Result<(), String> {
    let features = sources.features;
    let (_, source) =
        module_source(name, sources).ok_or_else(|| format!("#import {name}: no module shaders/lib/{name}.wgsl"))?;
    // One entry per open #ifdef: (this branch active, an enclosing one active).
    let mut stack: Vec<(bool, bool)> = Vec::new();
    let active = |stack: &[(bool, bool)]| stack.last().is_none_or(|&(on, outer)| on && outer);
    for (i, line) in source.lines().enumerate() {
        let at = || format!("{name}.wgsl:{}", i + 1);
        let trimmed = line.trim();
        if let Some(rest) = trimmed.strip_prefix('#') {
            let mut words = rest.split_whitespace();
            let directive = words.next().unwrap_or("");
            let arg = words.next();
            match (directive, arg) {
                ("ifdef" | "ifndef", Some(feature)) => {
                    let set = features
                        .is_set(feature)
                        .ok_or_else(|| format!("{}: unknown feature {feature}", at()))?;
                    let outer = active(&stack);
                    stack.push((set == (directive == "ifdef"), outer));
                }
                ("else", None) => {
                    let top = stack
                        .last_mut()
                        .ok_or_else(|| format!("{}: #else without #ifdef", at()))?;
                    top.0 = !top.0;
                }
                ("endif", None) => {
                    stack.pop().ok_or_else(|| format!("{}: #endif without #ifdef", at()))?;
                }
                ("import", Some(module)) => {
                    if active(&stack) {
                        let (module, _) = module_source(module, sources)
                            .ok_or_else(|| format!("{}: no module shaders/lib/{module}.wgsl", at()))?;
                        if !imported.contains(&module) {
                            imported.push(module);
                            out.push_str(&format!("// ---- {module}.wgsl ----\n"));
                            expand(module, sources, imported, out)?;
                        }
                    }
                }
                _ => return Err(format!("{}: unknown directive `{trimmed}`", at())),
            }
            // Keep line structure readable in dumps.
            out.push('\n');
        } else if active(&stack) {
            out.push_str(line);
            out.push('\n');
        } else {
            out.push('\n');
        }
    }
    if !stack.is_empty() {
        return Err(format!("{name}.wgsl: #ifdef without #endif"));
    }
    Ok(())
}

/// Parses and validates WGSL with naga, as wgpu will; the error text is
/// naga's, with the offending source line.
pub fn validate(source: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .map_err(|e| e.emit_to_string(source))?;
    Ok((module, info))
}

/// Values of the override constants for a scene's render settings and the
/// sphere BVH's root (from the flattened scene).
pub fn overrides(scene: &Scene, flat: &Flattened) -> Vec<(&'static str, f64)> {
    let r = &scene.render;
    let (filter, sigma) = match r.filter {
        Filter::Point => (FILTER_POINT, 0.5),
        Filter::Box => (FILTER_BOX, 0.5),
        Filter::Gaussian { sigma } => (FILTER_GAUSSIAN, f64::from(sigma)),
    };
    vec![
        ("MAX_BOUNCES", f64::from(r.max_bounces.unwrap_or(u32::MAX))),
        ("SHADOWS", if r.shadows { 1.0 } else { 0.0 }),
        ("INDIRECT", if r.indirect { 1.0 } else { 0.0 }),
        ("FILTER", f64::from(filter)),
        ("FILTER_SIGMA", sigma),
        ("APERTURE", f64::from(scene.camera.aperture)),
        ("FOCUS_DISTANCE", f64::from(scene.camera.focus_distance)),
        (
            "LIGHT_SAMPLING",
            f64::from(match r.light_sampling {
                LightSampling::Mis => LIGHT_SAMPLING_MIS,
                LightSampling::Nee => LIGHT_SAMPLING_NEE,
                LightSampling::Bsdf => LIGHT_SAMPLING_BSDF,
            }),
        ),
        (
            "SAMPLER",
            f64::from(match r.sampler {
                SamplerKind::Sobol => SAMPLER_SOBOL,
                SamplerKind::Independent => SAMPLER_INDEPENDENT,
            }),
        ),
    ]
    .into_iter()
    .chain(geometry_overrides(flat))
    .collect()
}

/// The override constants that describe the flattened geometry (shared by
/// the trace and probe shaders).
pub fn geometry_overrides(flat: &Flattened) -> Vec<(&'static str, f64)> {
    let root = flat.nodes.get(flat.sphere_root as usize);
    let leaf_count = match root {
        Some(n) if !flat.spheres.is_empty() => n.left_or_first & crate::gpu::constants::LINK_COUNT_MASK,
        _ => 0,
    };
    vec![
        ("SPHERE_ROOT", f64::from(flat.sphere_root)),
        ("SPHERE_LEAF_COUNT", f64::from(leaf_count)),
        ("INSTANCE_ROOT", f64::from(flat.instance_root)),
    ]
}
