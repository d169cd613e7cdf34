//! Constants and tags that Rust and WGSL share, written once: the Rust
//! constants below are the values, and [`wgsl`] emits them as the WGSL module
//! `constants` (imported by `shaders/lib/types.wgsl`), so neither side can
//! drift from the other.

/// "No index" in u32 fields (no texture, no shading record, no source
/// primitive).
pub const NONE: u32 = u32::MAX;

/// `Material.kind` tags (set from [`crate::scene::MaterialKind`] by flatten).
pub const MATERIAL_DIFFUSE: u32 = 0;
pub const MATERIAL_MIRROR: u32 = 1;
pub const MATERIAL_GLASS: u32 = 2;
pub const MATERIAL_CONDUCTOR: u32 = 3;
pub const MATERIAL_PLASTIC: u32 = 4;

/// `Material.fresnel` tags (set from [`crate::scene::Fresnel`] by flatten).
pub const FRESNEL_EXACT: u32 = 0;
pub const FRESNEL_SCHLICK: u32 = 1;
pub const FRESNEL_NONE: u32 = 2;

/// Values of the `FILTER` override constant ([`crate::scene::Filter`]).
pub const FILTER_POINT: u32 = 0;
pub const FILTER_BOX: u32 = 1;
pub const FILTER_GAUSSIAN: u32 = 2;

/// Values of the `SAMPLER` override constant ([`crate::scene::SamplerKind`]).
pub const SAMPLER_INDEPENDENT: u32 = 0;
pub const SAMPLER_SOBOL: u32 = 1;

/// `TriangleShading.flags` bits: interpolate the normals; has uvs (in the
/// two records that follow); bit `SHADING_ZERO_SHIFT + c`: corner c's
/// normal is zero (the octahedral encoding has no zero).
pub const SHADING_SMOOTH: u32 = 1;
pub const SHADING_UV: u32 = 2;
pub const SHADING_ZERO_SHIFT: u32 = 2;

/// `Hit.kind` / `ProbeHit.kind`: what a ray hit.
pub const PRIM_NONE: u32 = 0;
pub const PRIM_SPHERE: u32 = 1;
pub const PRIM_TRIANGLE: u32 = 2;

/// `Material.flags` bits: emits from both sides; a conductor without an
/// index (F = 1).
pub const EMIT_TWO_SIDED: u32 = 1;
pub const CONDUCTOR_PERFECT: u32 = 2;
/// `Material.flags` bit: a conductor with Kulla-Conty energy compensation.
pub const CONDUCTOR_COMPENSATED: u32 = 4;
/// `Material.flags` bit: the surface scatters from its front only, black
/// and opaque from behind (Mitsuba's diffuse, conductors and plastic).
pub const SCATTER_ONE_SIDED: u32 = 8;
/// `Material.flags` bit: the rough lobe's microfacets are Beckmann's, not
/// GGX's (Mitsuba's default distribution).
pub const MICROFACET_BECKMANN: u32 = 16;
/// `Material.flags` bit: a thin sheet of glass (Mitsuba's
/// `thindielectric`).
pub const GLASS_THIN: u32 = 32;

/// `Texture.flags` bits: the nearest texel instead of bilinear filtering;
/// a checkerboard of two colours, no texels; texel indices clamped to the
/// edge, or mirrored, instead of repeated.
pub const TEXTURE_NEAREST: u32 = 1;
pub const TEXTURE_CHECKERBOARD: u32 = 2;
pub const TEXTURE_CLAMP: u32 = 4;
pub const TEXTURE_MIRROR: u32 = 8;
/// `Texture.flags` bit: the texels hold linear values, not sRGB-encoded
/// ones (Mitsuba's `raw`).
pub const TEXTURE_LINEAR: u32 = 16;

/// `PointLight.falloff`: a spot light's intensity between its beam width
/// and cutoff falls linearly in angle (Mitsuba's `spot`), or as the square
/// of a ramp linear in cos θ (glTF KHR_lights_punctual's recommended
/// attenuation).
pub const SPOT_FALLOFF_ANGLE: u32 = 0;
pub const SPOT_FALLOFF_COSINE: u32 = 1;

/// `PointLight.kind`: a light at a point (a point or spot light), or a
/// directional one (Mitsuba's `directional`: irradiance from one direction,
/// from infinitely far).
pub const LIGHT_POINT: u32 = 0;
pub const LIGHT_DIRECTIONAL: u32 = 1;

/// Entries of a compensated conductor's E(μ) table (over cos θ in [0, 1];
/// then E_avg and F_ms per channel).
pub const CONDUCTOR_TABLE_SIZE: u32 = 32;

/// Entries of a rough plastic's transmittance table (over cos θ in [0, 1],
/// Mitsuba's MI_ROUGH_TRANSMITTANCE_RES).
pub const PLASTIC_TABLE_SIZE: u32 = 64;

/// Values of the `LIGHT_SAMPLING` override (`[render] light_sampling`): how
/// area lights are found. MIS combines next-event estimation and BSDF
/// sampling by Veach's power heuristic; the other two use one alone (for
/// tests: all three converge to the same image).
pub const LIGHT_SAMPLING_MIS: u32 = 0;
pub const LIGHT_SAMPLING_NEE: u32 = 1;
pub const LIGHT_SAMPLING_BSDF: u32 = 2;

/// `SampleQuery.routine`: what the sampling test kernel draws
/// ([`crate::sample_test`]).
pub const SAMPLE_COSINE: u32 = 0;
pub const SAMPLE_DISK: u32 = 1;
pub const SAMPLE_TRIANGLE: u32 = 2;
pub const SAMPLE_EMITTER: u32 = 3;
pub const SAMPLE_BSDF: u32 = 4;
pub const SAMPLE_ENVIRONMENT: u32 = 5;
pub const SAMPLE_RECIPROCITY: u32 = 6;
pub const SAMPLE_TRUNCATED_NORMAL: u32 = 7;

/// Values of the probe kernel's `PROBE_QUERY` override
/// ([`crate::probe::Query`]).
pub const PROBE_BOTH: u32 = 0;
pub const PROBE_CLOSEST: u32 = 1;
pub const PROBE_ANY: u32 = 2;
pub const PROBE_PAIRED: u32 = 3;

/// On the device a BVH node's `left_or_first` packs its index and its
/// primitive count, `(index << LINK_SHIFT) | count`: a traversal step reads
/// one word for both (a leaf holds at most 16 primitives; indices stay
/// below 2^27: [`crate::gpu::split`] caps a window's texture at 2^25
/// records).
pub const LINK_SHIFT: u32 = 5;
pub const LINK_COUNT_MASK: u32 = (1 << LINK_SHIFT) - 1;

/// The split arrays' textures ([`crate::gpu::split`]) are rows of
/// 2^TEXEL_ROW_SHIFT texels (4096: the least maxImageDimension2D Vulkan
/// allows), texel k at (k mod 4096, k / 4096).
pub const TEXEL_ROW_SHIFT: u32 = 12;
pub const TEXEL_ROW: u32 = 1 << TEXEL_ROW_SHIFT;

/// The trace kernel's workgroup, `@workgroup_size(WORKGROUP_X, WORKGROUP_Y)`:
/// 8x8 pixels, one SIMD group of lavapipe's 8 lanes per row.
pub const WORKGROUP_X: u32 = 8;
pub const WORKGROUP_Y: u32 = 8;
/// The probe kernel's workgroup (one ray per invocation).
pub const PROBE_WORKGROUP: u32 = 64;

/// Every shared constant by its name on both sides.
const SHARED: &[(&str, u32)] = &[
    ("NONE", NONE),
    ("MATERIAL_DIFFUSE", MATERIAL_DIFFUSE),
    ("MATERIAL_MIRROR", MATERIAL_MIRROR),
    ("MATERIAL_GLASS", MATERIAL_GLASS),
    ("MATERIAL_CONDUCTOR", MATERIAL_CONDUCTOR),
    ("MATERIAL_PLASTIC", MATERIAL_PLASTIC),
    ("FRESNEL_EXACT", FRESNEL_EXACT),
    ("FRESNEL_SCHLICK", FRESNEL_SCHLICK),
    ("FRESNEL_NONE", FRESNEL_NONE),
    ("FILTER_POINT", FILTER_POINT),
    ("FILTER_BOX", FILTER_BOX),
    ("FILTER_GAUSSIAN", FILTER_GAUSSIAN),
    ("SAMPLER_INDEPENDENT", SAMPLER_INDEPENDENT),
    ("SAMPLER_SOBOL", SAMPLER_SOBOL),
    ("SHADING_SMOOTH", SHADING_SMOOTH),
    ("SHADING_UV", SHADING_UV),
    ("SHADING_ZERO_SHIFT", SHADING_ZERO_SHIFT),
    ("PRIM_NONE", PRIM_NONE),
    ("PRIM_SPHERE", PRIM_SPHERE),
    ("PRIM_TRIANGLE", PRIM_TRIANGLE),
    ("EMIT_TWO_SIDED", EMIT_TWO_SIDED),
    ("CONDUCTOR_PERFECT", CONDUCTOR_PERFECT),
    ("CONDUCTOR_COMPENSATED", CONDUCTOR_COMPENSATED),
    ("SCATTER_ONE_SIDED", SCATTER_ONE_SIDED),
    ("MICROFACET_BECKMANN", MICROFACET_BECKMANN),
    ("GLASS_THIN", GLASS_THIN),
    ("TEXTURE_NEAREST", TEXTURE_NEAREST),
    ("TEXTURE_CHECKERBOARD", TEXTURE_CHECKERBOARD),
    ("TEXTURE_CLAMP", TEXTURE_CLAMP),
    ("TEXTURE_MIRROR", TEXTURE_MIRROR),
    ("TEXTURE_LINEAR", TEXTURE_LINEAR),
    ("SPOT_FALLOFF_ANGLE", SPOT_FALLOFF_ANGLE),
    ("SPOT_FALLOFF_COSINE", SPOT_FALLOFF_COSINE),
    ("LIGHT_POINT", LIGHT_POINT),
    ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
    ("CONDUCTOR_TABLE_SIZE", CONDUCTOR_TABLE_SIZE),
    ("PLASTIC_TABLE_SIZE", PLASTIC_TABLE_SIZE),
    ("LIGHT_SAMPLING_MIS", LIGHT_SAMPLING_MIS),
    ("LIGHT_SAMPLING_NEE", LIGHT_SAMPLING_NEE),
    ("LIGHT_SAMPLING_BSDF", LIGHT_SAMPLING_BSDF),
    ("SAMPLE_COSINE", SAMPLE_COSINE),
    ("SAMPLE_DISK", SAMPLE_DISK),
    ("SAMPLE_TRUNCATED_NORMAL", SAMPLE_TRUNCATED_NORMAL),
    ("SAMPLE_TRIANGLE", SAMPLE_TRIANGLE),
    ("SAMPLE_EMITTER", SAMPLE_EMITTER),
    ("SAMPLE_BSDF", SAMPLE_BSDF),
    ("SAMPLE_ENVIRONMENT", SAMPLE_ENVIRONMENT),
    ("SAMPLE_RECIPROCITY", SAMPLE_RECIPROCITY),
    ("PROBE_BOTH", PROBE_BOTH),
    ("PROBE_CLOSEST", PROBE_CLOSEST),
    ("PROBE_ANY", PROBE_ANY),
    ("PROBE_PAIRED", PROBE_PAIRED),
    ("LINK_SHIFT", LINK_SHIFT),
    ("LINK_COUNT_MASK", LINK_COUNT_MASK),
    ("TEXEL_ROW_SHIFT", TEXEL_ROW_SHIFT),
    ("TEXEL_ROW", TEXEL_ROW),
    ("WORKGROUP_X", WORKGROUP_X),
    ("WORKGROUP_Y", WORKGROUP_Y),
    ("PROBE_WORKGROUP", PROBE_WORKGROUP),
];

/// The WGSL module `constants`: one `const NAME: u32 = value;` per shared
/// constant.
pub fn wgsl() -> String {
    let mut out = String::from("// Generated by src/gpu/constants.rs: constants shared with Rust.\n");
    for (name, value) in SHARED {
        out.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    out
}
