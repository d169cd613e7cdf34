//! The binding table: every resource a kernel binds, written once. From it
//! come the WGSL declarations (the generated module `bindings`), the
//! explicit bind group layouts and the bind groups, so no binding number
//! appears anywhere else.
//!
//! All kernels share group 0 and one numbering; a kernel declares a binding
//! only when the binding's entry for that kernel names a feature the scene
//! has (or none), so a scene without spheres has no sphere buffer
//! ([`crate::specialise::Features::bindings`] picks them).

/// The kernels (WGSL entry points) that bind resources.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// `trace` in shaders/trace.wgsl: progressive accumulation.
    Trace,
    /// `probe` in shaders/probe.wgsl: closest/any-hit queries.
    Probe,
    /// shaders/display.wgsl: the live view's tone map (a render pipeline,
    /// entry points `display_vertex` and `display_fragment`).
    Display,
    /// `sampling` in shaders/sampling.wgsl: draws from the sampling
    /// routines for their tests ([`crate::sample_test`]).
    Sampling,
}

impl Kernel {
    /// Its entry point's name.
    pub fn entry(self) -> &'static str {
        match self {
            Kernel::Trace => "trace",
            Kernel::Probe => "probe",
            Kernel::Display => "display",
            Kernel::Sampling => "sampling",
        }
    }

    /// Its WGSL module (under shaders/): the entry point's name, except
    /// where a library module already has it.
    pub fn module(self) -> &'static str {
        match self {
            Kernel::Sampling => "sampling_kernel",
            k => k.entry(),
        }
    }

    /// The shader stages that see its bindings.
    pub fn stages(self) -> wgpu::ShaderStages {
        match self {
            Kernel::Display => wgpu::ShaderStages::FRAGMENT,
            _ => wgpu::ShaderStages::COMPUTE,
        }
    }
}

/// How a kernel sees a resource.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    Uniform,
    Read,
    ReadWrite,
    /// An `rgba32uint` 2D texture of 16-byte texels holding records of the
    /// struct its `ty` names, bound as a read-only storage texture and read
    /// by `textureLoad` (the texel arrays, [`crate::gpu::split`]): on
    /// lavapipe a texel load whose address varies per lane is an unrolled
    /// gather, where a storage-buffer load inside a loop is a per-lane loop
    /// per 32-bit word, about ten times the cost for data in cache; a
    /// storage texture skips the sampled texture's per-lane mip-level
    /// arithmetic, 20-40% faster again (`cargo run --release --example
    /// loads`).
    Texels,
}

/// One resource of group 0.
#[derive(Clone, Copy, Debug)]
pub struct Binding {
    pub number: u32,
    /// The WGSL variable (and the buffer's label).
    pub name: &'static str,
    /// Its WGSL type; for [`Access::Texels`], the record type its texels
    /// hold (a struct, `vec4<f32>`, or `u32`/`f32` four to a texel).
    pub ty: &'static str,
    pub access: Access,
    /// The kernels that declare it, each with the features it needs there
    /// (`""`: always; `A&!B`: feature A on and B off, as `#ifdef` spells
    /// them).
    pub used_by: &'static [(Kernel, &'static str)],
}

impl Binding {
    /// Whether `kernel` declares this binding in a scene that `has` the
    /// features named.
    pub fn used(&self, kernel: Kernel, has: impl Fn(&str) -> bool) -> bool {
        let holds = |condition: &str| {
            condition.is_empty()
                || condition.split('&').all(|f| match f.strip_prefix('!') {
                    Some(off) => !has(off),
                    None => has(f),
                })
        };
        self.used_by
            .iter()
            .any(|&(k, condition)| k == kernel && holds(condition))
    }

    /// The WGSL declaration.
    pub fn wgsl(&self) -> String {
        let space = match self.access {
            Access::Uniform => "uniform",
            Access::Read => "storage, read",
            Access::ReadWrite => "storage, read_write",
            Access::Texels => {
                return format!(
                    "@group(0) @binding({}) var {}: {};\n",
                    self.number,
                    self.name,
                    crate::gpu::split::TEXEL_TEXTURE
                )
            }
        };
        format!(
            "@group(0) @binding({}) var<{space}> {}: {};\n",
            self.number, self.name, self.ty
        )
    }
}

const TRACE: Kernel = Kernel::Trace;
const PROBE: Kernel = Kernel::Probe;
const DISPLAY: Kernel = Kernel::Display;
const SAMPLING: Kernel = Kernel::Sampling;

/// The per-dispatch constants (`Frame`). A storage buffer, not a uniform:
/// lavapipe inlines uniform values that steer loops and branches into the
/// compiled shader, one variant per distinct set of values, so a uniform
/// sample offset recompiled the kernel on every dispatch (2.2 ms a dispatch
/// for a one-pixel scene, against 0.3) and unrolled the loop-limit probe.
pub const FRAME: Binding = Binding {
    number: 0,
    name: "frame_buffer",
    ty: "Frame",
    access: Access::Read,
    // The probe reads only `limit_probe`.
    used_by: &[(TRACE, ""), (PROBE, "")],
};
/// Per pixel two `AccumRecord`s: even- and odd-indexed samples.
pub const ACCUM: Binding = Binding {
    number: 1,
    name: "accum",
    ty: "array<AccumRecord>",
    access: Access::ReadWrite,
    used_by: &[(TRACE, ""), (DISPLAY, "")],
};
/// Counters read back after a render (`Stats`).
pub const STATS: Binding = Binding {
    number: 2,
    name: "stats",
    ty: "Stats",
    access: Access::ReadWrite,
    used_by: &[(TRACE, "")],
};
pub const MATERIALS: Binding = Binding {
    number: 3,
    name: "materials",
    ty: "Material",
    access: Access::Texels,
    // Any-hit queries pass index-matched glass, so the probe needs
    // materials only where the scene has it; scene code holds a small
    // scene's materials as literals (src/specialise/scene_code.rs).
    used_by: &[
        (TRACE, "!INLINE_MATERIALS"),
        (PROBE, "INDEX_MATCHED&!INLINE_MATERIALS"),
        (SAMPLING, "!INLINE_MATERIALS"),
    ],
};
pub const SPHERES: Binding = Binding {
    number: 4,
    name: "spheres",
    ty: "Sphere",
    access: Access::Texels,
    used_by: &[
        (TRACE, "SPHERES&!INLINE_SPHERES"),
        (PROBE, "SPHERES&!INLINE_SPHERES"),
        (SAMPLING, "SPHERES&!INLINE_SPHERES"),
    ],
};
pub const LIGHTS: Binding = Binding {
    number: 5,
    name: "lights",
    ty: "PointLight",
    access: Access::Texels,
    used_by: &[(TRACE, "LIGHTS&!INLINE_LIGHTS")],
};
pub const TRIANGLES: Binding = Binding {
    number: 6,
    name: "triangles",
    ty: "Triangle",
    access: Access::Texels,
    used_by: &[(TRACE, "TRIANGLES"), (PROBE, "TRIANGLES"), (SAMPLING, "TRIANGLES")],
};
/// Triangle BVH (root 0) then sphere BVH (root `SPHERE_ROOT`).
pub const NODES: Binding = Binding {
    number: 7,
    name: "nodes",
    ty: "BvhNode",
    access: Access::Texels,
    used_by: &[(TRACE, "BVH"), (PROBE, "BVH")],
};
/// Vertex normals and uvs of the triangles that have them.
pub const SHADING: Binding = Binding {
    number: 8,
    name: "shading",
    ty: "TriangleShading",
    access: Access::Texels,
    used_by: &[(TRACE, "SHADING")],
};
pub const TEXTURES: Binding = Binding {
    number: 9,
    name: "textures",
    ty: "Texture",
    access: Access::Texels,
    used_by: &[(TRACE, "TEXTURES"), (SAMPLING, "TEXTURES")],
};
/// RGBA8 sRGB texels of every texture.
pub const TEXELS: Binding = Binding {
    number: 10,
    name: "texels",
    ty: "u32",
    access: Access::Texels,
    used_by: &[(TRACE, "TEXTURES"), (SAMPLING, "TEXTURES")],
};
pub const PROBE_RAYS: Binding = Binding {
    number: 11,
    name: "probe_rays",
    ty: "array<ProbeRay>",
    access: Access::Read,
    used_by: &[(PROBE, "")],
};
pub const PROBE_HITS: Binding = Binding {
    number: 12,
    name: "probe_hits",
    ty: "array<ProbeHit>",
    access: Access::ReadWrite,
    used_by: &[(PROBE, "")],
};

/// Per pixel the index of its next sample: a dispatch cut short by the
/// device leaves each pixel where it stopped, and the next one resumes it.
pub const PROGRESS: Binding = Binding {
    number: 13,
    name: "progress",
    ty: "array<u32>",
    access: Access::ReadWrite,
    used_by: &[(TRACE, "")],
};
/// How the live view shows the film (`View`). A uniform: it changes only
/// when the user changes the exposure or resizes the window.
pub const VIEW: Binding = Binding {
    number: 14,
    name: "view",
    ty: "View",
    access: Access::Uniform,
    used_by: &[(DISPLAY, "")],
};
/// The area lights and their alias table (`Emitter`).
pub const EMITTERS: Binding = Binding {
    number: 15,
    name: "emitters",
    ty: "Emitter",
    access: Access::Texels,
    used_by: &[(TRACE, "EMITTERS"), (SAMPLING, "EMITTERS")],
};
/// The sampling test kernel's query (`SampleQuery`).
pub const SAMPLE_QUERY: Binding = Binding {
    number: 16,
    name: "sample_query",
    ty: "SampleQuery",
    access: Access::Read,
    used_by: &[(SAMPLING, "")],
};
/// What it drew: three vec4s per sample.
pub const SAMPLE_OUT: Binding = Binding {
    number: 17,
    name: "sample_out",
    ty: "array<vec4<f32>>",
    access: Access::ReadWrite,
    used_by: &[(SAMPLING, "")],
};
/// Precomputed BSDF tables (a rough plastic's coat transmittance, a
/// compensated conductor's E(μ)).
pub const TABLES: Binding = Binding {
    number: 18,
    name: "tables",
    ty: "f32",
    access: Access::Texels,
    used_by: &[(TRACE, "MICROFACET"), (SAMPLING, "MICROFACET")],
};
/// The environment map's header (`Environment`).
pub const ENVIRONMENT: Binding = Binding {
    number: 19,
    name: "environment",
    ty: "Environment",
    access: Access::Read,
    used_by: &[(TRACE, "ENVIRONMENT"), (SAMPLING, "ENVIRONMENT")],
};
/// Its texels, linear RGB (scale applied), rows from the top.
pub const ENV_TEXELS: Binding = Binding {
    number: 20,
    name: "env_texels",
    ty: "vec4<f32>",
    access: Access::Texels,
    used_by: &[(TRACE, "ENVIRONMENT"), (SAMPLING, "ENVIRONMENT")],
};
/// Its cells' alias table (`EnvCell`).
pub const ENV_CELLS: Binding = Binding {
    number: 21,
    name: "env_cells",
    ty: "EnvCell",
    access: Access::Texels,
    used_by: &[(TRACE, "ENVIRONMENT"), (SAMPLING, "ENVIRONMENT")],
};
/// Instancing: the placements of shared meshes (`Instance`), the leaves of
/// the top-level BVH (root `INSTANCE_ROOT` in `nodes`).
pub const INSTANCES: Binding = Binding {
    number: 22,
    name: "instances",
    ty: "Instance",
    access: Access::Texels,
    used_by: &[(TRACE, "INSTANCES"), (PROBE, "INSTANCES")],
};
/// The windows past the first of the arrays that may exceed one texture
/// (see [`crate::gpu::split`]): a scene with `TRIANGLES_2` binds a second
/// window of the triangles, and so on up to four.
const fn window(
    number: u32,
    name: &'static str,
    ty: &'static str,
    used_by: &'static [(Kernel, &'static str)],
) -> Binding {
    Binding {
        number,
        name,
        ty,
        access: Access::Texels,
        used_by,
    }
}
pub const TRIANGLES_1: Binding = window(
    23,
    "triangles_1",
    "Triangle",
    &[
        (TRACE, "TRIANGLES_2"),
        (PROBE, "TRIANGLES_2"),
        (SAMPLING, "TRIANGLES_2"),
    ],
);
pub const TRIANGLES_2: Binding = window(
    24,
    "triangles_2",
    "Triangle",
    &[
        (TRACE, "TRIANGLES_3"),
        (PROBE, "TRIANGLES_3"),
        (SAMPLING, "TRIANGLES_3"),
    ],
);
pub const TRIANGLES_3: Binding = window(
    25,
    "triangles_3",
    "Triangle",
    &[
        (TRACE, "TRIANGLES_4"),
        (PROBE, "TRIANGLES_4"),
        (SAMPLING, "TRIANGLES_4"),
    ],
);
pub const NODES_1: Binding = window(26, "nodes_1", "BvhNode", &[(TRACE, "NODES_2"), (PROBE, "NODES_2")]);
pub const NODES_2: Binding = window(27, "nodes_2", "BvhNode", &[(TRACE, "NODES_3"), (PROBE, "NODES_3")]);
pub const NODES_3: Binding = window(28, "nodes_3", "BvhNode", &[(TRACE, "NODES_4"), (PROBE, "NODES_4")]);
pub const SHADING_1: Binding = window(29, "shading_1", "TriangleShading", &[(TRACE, "SHADING_2")]);
pub const SHADING_2: Binding = window(30, "shading_2", "TriangleShading", &[(TRACE, "SHADING_3")]);
pub const SHADING_3: Binding = window(31, "shading_3", "TriangleShading", &[(TRACE, "SHADING_4")]);
/// Adaptive sampling: per 8x8 tile of the film (rows of ceil(width / 8)
/// tiles) its rate and offset, its samples ending at rate·clock + offset
/// for the film's mean count `clock` (src/adaptive.rs).
pub const TILE_RATES: Binding = Binding {
    number: 32,
    name: "tile_rates",
    ty: "array<vec2<f32>>",
    access: Access::Read,
    used_by: &[(TRACE, "ADAPTIVE")],
};
/// Every binding, by number.
pub const ALL: &[Binding] = &[
    FRAME,
    ACCUM,
    STATS,
    MATERIALS,
    SPHERES,
    LIGHTS,
    TRIANGLES,
    NODES,
    SHADING,
    TEXTURES,
    TEXELS,
    PROBE_RAYS,
    PROBE_HITS,
    PROGRESS,
    VIEW,
    EMITTERS,
    SAMPLE_QUERY,
    SAMPLE_OUT,
    TABLES,
    ENVIRONMENT,
    ENV_TEXELS,
    ENV_CELLS,
    INSTANCES,
    TRIANGLES_1,
    TRIANGLES_2,
    TRIANGLES_3,
    NODES_1,
    NODES_2,
    NODES_3,
    SHADING_1,
    SHADING_2,
    SHADING_3,
    TILE_RATES,
];

/// The bindings `kernel` declares in a scene that `has` the features named.
pub fn used(kernel: Kernel, has: impl Fn(&str) -> bool) -> impl Iterator<Item = &'static Binding> {
    ALL.iter().filter(move |b| b.used(kernel, &has))
}

/// The WGSL module `bindings`: the declarations of `bindings`.
pub fn wgsl<'a>(bindings: impl Iterator<Item = &'a Binding>) -> String {
    let mut out = String::from("// Generated by src/gpu/bindings.rs: this kernel's bindings.\n");
    for b in bindings {
        out.push_str(&b.wgsl());
    }
    out
}

/// The explicit bind group layout of `kernel` with `bindings`: the
/// kernel's signature, shared by its pipeline and bind group.
pub fn layout<'a>(
    device: &wgpu::Device,
    kernel: Kernel,
    bindings: impl Iterator<Item = &'a Binding>,
) -> wgpu::BindGroupLayout {
    let entries: Vec<wgpu::BindGroupLayoutEntry> = bindings
        .map(|b| wgpu::BindGroupLayoutEntry {
            binding: b.number,
            visibility: kernel.stages(),
            ty: match b.access {
                Access::Texels => wgpu::BindingType::StorageTexture {
                    access: wgpu::StorageTextureAccess::ReadOnly,
                    format: wgpu::TextureFormat::Rgba32Uint,
                    view_dimension: wgpu::TextureViewDimension::D2,
                },
                access => wgpu::BindingType::Buffer {
                    ty: match access {
                        Access::Uniform => wgpu::BufferBindingType::Uniform,
                        Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                        _ => wgpu::BufferBindingType::Storage { read_only: true },
                    },
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
            },
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(kernel.entry()),
        entries: &entries,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_unique_and_in_order() {
        for (i, b) in ALL.iter().enumerate() {
            assert_eq!(b.number as usize, i, "{}", b.name);
        }
    }
}
