//! The `Gpu*` `#[repr(C)]` Pod mirrors of every WGSL struct the host
//! shares with a kernel: each mirrors the WGSL struct of the same name
//! without the prefix (shaders/lib/types.wgsl, shaders/probe.wgsl), with
//! the same member names; `tests/shaders.rs` checks sizes and offsets
//! against naga's reflection ([`host_layouts`], [`probe_layouts`]).

use bytemuck::{Pod, Zeroable};

/// Mirror of WGSL `Frame`: camera basis, image size, sample range, background.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
    pub origin: [f32; 3],
    pub width: u32,
    pub forward: [f32; 3],
    pub height: u32,
    pub right: [f32; 3],
    pub sample_offset: u32,
    pub up: [f32; 3],
    pub samples_per_dispatch: u32,
    pub background: [f32; 3],
    pub seed: u32,
    pub pixel_budget: u32,
    pub limit_probe: u32,
    pub skip_stalled: u32,
    /// The first image row of this dispatch (see trace.wgsl).
    pub row_start: u32,
    /// The image row at which the bound slice of the film starts.
    pub binding_row_start: u32,
    /// Workgroup row y of the dispatch renders tile row y·stride mod rows
    /// (see trace.wgsl).
    pub tile_row_stride: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// Mirror of WGSL `Material`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    pub albedo: [f32; 3],
    pub kind: u32,
    /// Emitted radiance (0: not a light).
    pub emission: [f32; 3],
    /// [`EMIT_TWO_SIDED`](super::constants::EMIT_TWO_SIDED).
    pub flags: u32,
    /// Glass: the relative index inside / outside ([`crate::scene::MaterialKind::relative_ior`]).
    pub ior: f32,
    pub fresnel: u32,
    /// Index into the textures, or [`NONE`](super::constants::NONE).
    pub texture: u32,
    /// GGX roughness (0: smooth).
    pub alpha: f32,
    /// Conductor: the complex index eta + i·k.
    pub eta: [f32; 3],
    /// Rough plastic, compensated conductor: where its table starts in
    /// `tables`.
    pub table: u32,
    pub k: [f32; 3],
    /// Plastic: the probability weight of the specular lobe.
    pub specular_weight: f32,
    /// Plastic: 1/(1 − the coat's internal diffuse reflectance).
    pub diffuse_scale: f32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// Mirror of WGSL `Environment`: the environment map's header.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuEnvironment {
    /// Rows of the world-to-map rotation.
    pub to_local_x: [f32; 3],
    pub width: u32,
    pub to_local_y: [f32; 3],
    pub height: u32,
    pub to_local_z: [f32; 3],
    /// width × (height − 1).
    pub cells: u32,
}

/// Mirror of WGSL `EnvCell`: an alias-table entry of the map's cells.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuEnvCell {
    pub threshold: f32,
    pub alias_cell: u32,
    pub pmf: f32,
    pub alias_pmf: f32,
}

/// Mirror of WGSL `Emitter`: an area light and its alias-table entry.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuEmitter {
    pub prim: u32,
    /// `PRIM_SPHERE` or `PRIM_TRIANGLE`.
    pub kind: u32,
    pub pmf: f32,
    pub area: f32,
    pub alias_entry: u32,
    pub threshold: f32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// Mirror of WGSL `Sphere`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSphere {
    pub center: [f32; 3],
    pub radius: f32,
    pub material: u32,
    /// Index into the emitters when it is an area light, else
    /// [`NONE`](super::constants::NONE).
    pub emitter: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// Mirror of WGSL `PointLight`: a delta light (point, spot or
/// directional).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuPointLight {
    pub position: [f32; 3],
    /// Spot lights: cos of the cutoff angle; -2 for a point light.
    pub cos_cutoff: f32,
    pub intensity: [f32; 3],
    /// Spot lights: the cutoff angle (radians).
    pub cutoff: f32,
    /// Spot lights: the unit axis.
    pub direction: [f32; 3],
    /// Spot lights: 1 / (cutoff − beam width), radians⁻¹.
    pub inv_transition: f32,
    /// Spot lights: cos of the beam width (full intensity within); -2 for
    /// a point light.
    pub cos_beam: f32,
    /// Spot lights: how the intensity falls between beam width and cutoff,
    /// [`SPOT_FALLOFF_ANGLE`](super::constants::SPOT_FALLOFF_ANGLE) or
    /// [`SPOT_FALLOFF_COSINE`](super::constants::SPOT_FALLOFF_COSINE) (then
    /// `inv_transition` is 1 / (cos beam − cos cutoff)).
    pub falloff: u32,
    /// [`LIGHT_POINT`](super::constants::LIGHT_POINT) or
    /// [`LIGHT_DIRECTIONAL`](super::constants::LIGHT_DIRECTIONAL) (then
    /// `direction` is the way its light travels, `intensity` its
    /// irradiance in W/m², and `position` unused).
    pub kind: u32,
    /// The probability that one-light selection (`[render]
    /// light_selection`, feature ONE_LIGHT) picks this light or one before
    /// it: cumulative over the lights in order, by power (flatten's
    /// `pick_by_power`); the last light's is 1.
    pub pick_cdf: f32,
}

/// Mirror of WGSL `Triangle`: world-space vertices, in BVH leaf order.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTriangle {
    pub v0: [f32; 3],
    pub material: u32,
    pub v1: [f32; 3],
    /// Index of its `TriangleShading` record, or [`NONE`](super::constants::NONE) (flat, untextured).
    pub shading: u32,
    pub v2: [f32; 3],
    /// Index into the emitters when it is an area light, else
    /// [`NONE`](super::constants::NONE).
    pub emitter: u32,
}

/// Mirror of WGSL `TriangleShading`: a triangle's vertex normals, each in
/// one word as two 16-bit snorm octahedral coordinates (Cigolle et al., "A
/// Survey of Efficient Representations for Independent Unit Vectors", JCGT
/// 3(2), 2014: at most 5e-5 rad from the normal it encodes), and its flags.
/// A textured triangle's record (`flags & SHADING_UV`) is followed by two
/// more holding its texture coordinates' f32 bits: (uv0, uv1) in the first,
/// (uv2, 0, 0) in the second. 16 bytes per smooth triangle, 48 per textured
/// one, instead of 80 for both with f32 normals.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTriangleShading {
    pub n0: u32,
    pub n1: u32,
    pub n2: u32,
    /// `SHADING_SMOOTH`, `SHADING_UV`, and bit `SHADING_ZERO_SHIFT + c` when
    /// corner c's normal is zero (it then weighs nothing).
    pub flags: u32,
}

/// Mirror of WGSL `BvhNode`: one node of a flattened BVH, one texel (the
/// host's tree is [`crate::accel::bvh::Node`]). `left_or_first` packs a
/// link, `(index << LINK_SHIFT) | count` (src/gpu/constants.rs): an
/// interior node (count 0) has its two children side by side at `index`
/// (flatten's `append_nodes`), a leaf holds primitives `index .. index +
/// count`. Below the root of each BVH (spheres, triangles, the top level
/// over instances) `min` holds the node's box quantised against the
/// root's (flatten's `append_quantised`), so a child's box test and its
/// link take one 16-byte fetch; the root takes two slots, its exact min
/// corner with its link, then its max corner (`left_or_first` 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuBvhNode {
    pub min: [f32; 3],
    pub left_or_first: u32,
}

/// Mirror of WGSL `Instance`: one placement of a shared mesh (or the
/// identity placement of the world-space triangles): the rows of its affine
/// maps (xyz linear part, w translation) and its bottom-level BVH.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuInstance {
    pub to_object_x: [f32; 4],
    pub to_object_y: [f32; 4],
    pub to_object_z: [f32; 4],
    pub to_world_x: [f32; 4],
    pub to_world_y: [f32; 4],
    pub to_world_z: [f32; 4],
    /// Root of its bottom-level BVH in the node array.
    pub root: u32,
    /// The material replacing its triangles' own, or [`NONE`](super::constants::NONE).
    pub material: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// Mirror of WGSL `Texture`: where its RGBA8 texels start in the texel
/// array, how the uvs are mapped and the texels filtered, or a
/// checkerboard's colours.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTexture {
    pub offset: u32,
    pub width: u32,
    pub height: u32,
    /// TEXTURE_NEAREST | TEXTURE_CHECKERBOARD | TEXTURE_CLAMP |
    /// TEXTURE_MIRROR | TEXTURE_LINEAR.
    pub flags: u32,
    /// The uv map's rows: u' = u_map · (u, v, 1), v' = v_map · (u, v, 1).
    pub u_map: [f32; 3],
    pub _pad0: u32,
    pub v_map: [f32; 3],
    pub _pad1: u32,
    /// A checkerboard's colours (linear).
    pub colour0: [f32; 3],
    pub _pad2: u32,
    pub colour1: [f32; 3],
    pub _pad3: u32,
}

/// Mirror of WGSL `AccumRecord`: one half stream of one pixel, the running
/// mean of its accepted samples and their number.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuAccumRecord {
    pub mean: [f32; 3],
    pub count: u32,
}

/// Mirror of WGSL `Stats` (an `atomic<u32>` there).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuStats {
    pub nonfinite: u32,
    pub truncated: u32,
    pub unfinished: u32,
    pub skipped: u32,
}

/// Mirror of WGSL `ProbeRay` (shaders/probe.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuProbeRay {
    pub origin: [f32; 3],
    /// Extent of the any-hit query.
    pub t_max: f32,
    /// Unit direction.
    pub dir: [f32; 3],
    pub _pad0: u32,
}

/// Mirror of WGSL `ProbeHit`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuProbeHit {
    /// `f32::MAX` for a miss (WGSL's T_INFINITY).
    pub t: f32,
    /// Index in the flattened (leaf-ordered) array of its kind.
    pub prim: u32,
    /// 0 none, 1 sphere, 2 triangle.
    pub kind: u32,
    /// A triangle's instance (index in the flattened instances), or
    /// [`NONE`](super::constants::NONE) without instancing.
    pub instance: u32,
    /// Bit 0: something lies before `t_max`; bit 1 (cleared by
    /// [`crate::probe::probe`], which fails instead): the device's loop
    /// limit cut the queries short.
    pub occluded: u32,
}

/// Mirror of WGSL `View`: how the live view shows the film
/// (shaders/display.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuView {
    pub film_width: u32,
    pub film_height: u32,
    pub target_width: u32,
    pub target_height: u32,
    pub exposure: f32,
    pub inv_gamma: f32,
    /// 1 when the target's format is sRGB.
    pub srgb_target: u32,
    pub _pad0: u32,
}

/// Mirror of WGSL `SampleQuery`: what the sampling test kernel draws
/// (shaders/sampling.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSampleQuery {
    pub routine: u32,
    pub count: u32,
    pub seed: u32,
    pub material: u32,
    pub p: [f32; 3],
    pub _pad0: u32,
    pub n: [f32; 3],
    pub _pad1: u32,
    pub wo: [f32; 3],
    pub _pad2: u32,
}

/// Size and member offsets of one `Gpu*` mirror, for the layout test.
#[derive(Debug)]
pub struct HostLayout {
    /// The WGSL struct's name.
    pub wgsl_name: &'static str,
    pub size: usize,
    pub members: Vec<(&'static str, usize)>,
}

macro_rules! host_layout {
    ($ty:ty, $wgsl:literal, [$($field:ident),* $(,)?]) => {
        HostLayout {
            wgsl_name: $wgsl,
            size: std::mem::size_of::<$ty>(),
            members: vec![$((stringify!($field), std::mem::offset_of!($ty, $field))),*],
        }
    };
}

/// The layout of every host-shared struct, in declaration order.
pub fn host_layouts() -> Vec<HostLayout> {
    vec![
        host_layout!(
            GpuFrame,
            "Frame",
            [
                origin,
                width,
                forward,
                height,
                right,
                sample_offset,
                up,
                samples_per_dispatch,
                background,
                seed,
                pixel_budget,
                limit_probe,
                skip_stalled,
                row_start,
                binding_row_start,
                tile_row_stride,
                _pad1,
                _pad2
            ]
        ),
        host_layout!(
            GpuMaterial,
            "Material",
            [
                albedo,
                kind,
                emission,
                flags,
                ior,
                fresnel,
                texture,
                alpha,
                eta,
                table,
                k,
                specular_weight,
                diffuse_scale,
                _pad0,
                _pad1,
                _pad2
            ]
        ),
        host_layout!(
            GpuEnvironment,
            "Environment",
            [to_local_x, width, to_local_y, height, to_local_z, cells]
        ),
        host_layout!(GpuEnvCell, "EnvCell", [threshold, alias_cell, pmf, alias_pmf]),
        host_layout!(
            GpuEmitter,
            "Emitter",
            [prim, kind, pmf, area, alias_entry, threshold, _pad0, _pad1]
        ),
        host_layout!(GpuTriangle, "Triangle", [v0, material, v1, shading, v2, emitter]),
        host_layout!(GpuTriangleShading, "TriangleShading", [n0, n1, n2, flags]),
        host_layout!(GpuBvhNode, "BvhNode", [min, left_or_first]),
        host_layout!(
            GpuInstance,
            "Instance",
            [
                to_object_x,
                to_object_y,
                to_object_z,
                to_world_x,
                to_world_y,
                to_world_z,
                root,
                material,
                _pad0,
                _pad1
            ]
        ),
        host_layout!(
            GpuTexture,
            "Texture",
            [offset, width, height, flags, u_map, _pad0, v_map, _pad1, colour0, _pad2, colour1, _pad3]
        ),
        host_layout!(GpuSphere, "Sphere", [center, radius, material, emitter, _pad1, _pad2]),
        host_layout!(
            GpuPointLight,
            "PointLight",
            [
                position,
                cos_cutoff,
                intensity,
                cutoff,
                direction,
                inv_transition,
                cos_beam,
                falloff,
                kind,
                pick_cdf
            ]
        ),
        host_layout!(GpuStats, "Stats", [nonfinite, truncated, unfinished, skipped]),
        host_layout!(GpuAccumRecord, "AccumRecord", [mean, count]),
    ]
}

/// The layouts of the display's own struct (shaders/display.wgsl).
pub fn display_layouts() -> Vec<HostLayout> {
    vec![host_layout!(
        GpuView,
        "View",
        [
            film_width,
            film_height,
            target_width,
            target_height,
            exposure,
            inv_gamma,
            srgb_target,
            _pad0
        ]
    )]
}

/// The layouts of the sampling test kernel's own struct.
pub fn sampling_layouts() -> Vec<HostLayout> {
    vec![host_layout!(
        GpuSampleQuery,
        "SampleQuery",
        [routine, count, seed, material, p, _pad0, n, _pad1, wo, _pad2]
    )]
}

/// The layouts of the probe kernel's own structs (shaders/probe.wgsl).
pub fn probe_layouts() -> Vec<HostLayout> {
    vec![
        host_layout!(GpuProbeRay, "ProbeRay", [origin, t_max, dir, _pad0]),
        host_layout!(GpuProbeHit, "ProbeHit", [t, prim, kind, instance, occluded]),
    ]
}
