// Types shared by every module. Each struct bound from the host has a `Gpu*`
// mirror in src/gpu/layout.rs with the same size and member offsets
// (tests/shaders.rs checks them against naga's reflection of this file).
// Tags and flags (MATERIAL_*, FRESNEL_*, PRIM_*, SHADING_*, NONE) come from
// the generated module `constants` (src/gpu/constants.rs).

#import constants

const PI: f32 = 3.14159265358979;
const INV_PI: f32 = 0.318309886183791;
const SQRT2: f32 = 1.41421356237310;
const INV_SQRT2: f32 = 0.707106781186548;
// γ₅ = 5ε/(1 − 5ε), ε = 2^-24: the relative error bound of five rounded
// operations (Higham; pbrt's gamma(5)), rounded up.
const GAMMA5: f32 = 2.9802333e-7;
// Largest finite f32: the "no hit yet" distance.
const T_INFINITY: f32 = 3.40282347e38;

// Per-dispatch constants: the camera basis (see src/scene/camera.rs), the
// image size and which samples this dispatch adds.
struct Frame {
    origin: vec3<f32>,
    width: u32,
    forward: vec3<f32>,
    height: u32,
    right: vec3<f32>,
    // Index of the first sample this dispatch adds to every pixel.
    sample_offset: u32,
    up: vec3<f32>,
    // Samples of this dispatch's range: sample_offset ..
    // sample_offset + samples_per_dispatch.
    samples_per_dispatch: u32,
    background: vec3<f32>,
    seed: u32,
    // Most samples one pixel adds in this dispatch, from where its
    // `progress` stands (smaller than the range in catch-up dispatches).
    pixel_budget: u32,
    // 2: the trip count of loop_limit_reached's loop (a uniform, so no
    // compiler can unroll it away).
    limit_probe: u32,
    // 1: a pixel whose next sample is cut short even alone skips it
    // (counted in Stats.skipped) rather than stall the render.
    skip_stalled: u32,
    // The first image row of this dispatch. The film is rendered in bands
    // of rows, each binding its own slice of `accum` and `progress` (a
    // binding holds at most the device's storage binding size), that slice
    // starting at image row `binding_row_start`; a band is dispatched in
    // slices of whole workgroup rows, sized so no dispatch runs past the
    // pacer's target (a GPU watchdog's bound).
    row_start: u32,
    binding_row_start: u32,
    // The dispatch's workgroup row y renders its tile row (y · stride) mod
    // rows (a stride prime to the rows, near 0.618 of them): lavapipe hands
    // each thread one contiguous run of workgroups, so rows in order would
    // give one thread the image's top and another its bottom, however
    // unequal their cost (a lit floor, a mesh, adaptive sampling's busy
    // tiles); strided, every run spans the whole image.
    tile_row_stride: u32,
    _pad1: u32,
    _pad2: u32,
}

struct Material {
    albedo: vec3<f32>,
    kind: u32,
    // Emitted radiance (0: not a light).
    emission: vec3<f32>,
    // EMIT_TWO_SIDED | CONDUCTOR_PERFECT | CONDUCTOR_COMPENSATED.
    flags: u32,
    // Glass and plastic: relative index of refraction, inside over outside
    // (glass of 1: the interface is index-matched and only tints).
    ior: f32,
    fresnel: u32,
    // Index into `textures` replacing albedo, or NONE.
    texture: u32,
    // GGX roughness (0: smooth).
    alpha: f32,
    // Conductor: the complex index eta + i·k (CONDUCTOR_PERFECT: F = 1).
    eta: vec3<f32>,
    // Rough plastic: where its transmittance table starts in `tables`;
    // a compensated conductor: its E(μ) table.
    table: u32,
    k: vec3<f32>,
    // Plastic: the probability weight of the specular lobe.
    specular_weight: f32,
    // Plastic: 1/(1 − the coat's internal diffuse reflectance).
    diffuse_scale: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct Sphere {
    center: vec3<f32>,
    radius: f32,
    material: u32,
    // Index into `emitters` when it is an area light, else NONE.
    emitter: u32,
    _pad1: u32,
    _pad2: u32,
}

// World-space corners, counter-clockwise seen from the front (outside).
struct Triangle {
    v0: vec3<f32>,
    material: u32,
    v1: vec3<f32>,
    // Index into `shading`, or NONE for a flat, untextured triangle.
    shading: u32,
    v2: vec3<f32>,
    // Index into `emitters` when it is an area light, else NONE.
    emitter: u32,
}

// Per-corner normals of one triangle, each two 16-bit snorm octahedral
// coordinates in a word (see GpuTriangleShading); with SHADING_UV, the next
// two records hold its uvs' f32 bits: (uv0, uv1), (uv2, 0, 0).
struct TriangleShading {
    n0: u32,
    n1: u32,
    n2: u32,
    // SHADING_SMOOTH | SHADING_UV | zero-normal bits from SHADING_ZERO_SHIFT.
    flags: u32,
}

// A node of a flattened BVH (src/gpu/layout.rs, GpuBvhNode): one texel.
// `left_or_first` packs a link, (index << LINK_SHIFT) | count: an interior
// node (count 0) has its two children side by side at index, a leaf holds
// primitives index .. index + count. Below each BVH's root, `min` holds the
// node's box quantised against the root's (bvh.wgsl's qslab); the root
// takes two slots, its min corner with its link, then its max corner.
struct BvhNode {
    min: vec3<f32>,
    left_or_first: u32,
}

// One placement of a shared mesh (or the identity placement of the
// world-space triangles): the rows of its affine maps, xyz the linear part
// and w the translation, and its bottom-level BVH.
struct Instance {
    to_object_x: vec4<f32>,
    to_object_y: vec4<f32>,
    to_object_z: vec4<f32>,
    to_world_x: vec4<f32>,
    to_world_y: vec4<f32>,
    to_world_z: vec4<f32>,
    // Root of its bottom-level BVH in `nodes`.
    root: u32,
    // The material replacing its triangles' own, or NONE.
    material: u32,
    _pad0: u32,
    _pad1: u32,
}

// An RGBA8 sRGB image inside `texels`, rows from the top.
struct Texture {
    offset: u32,
    width: u32,
    height: u32,
    // TEXTURE_NEAREST | TEXTURE_CHECKERBOARD | TEXTURE_CLAMP |
    // TEXTURE_MIRROR | TEXTURE_LINEAR.
    flags: u32,
    // The uv map's rows: u' = u_map · (u, v, 1), v' = v_map · (u, v, 1).
    u_map: vec3<f32>,
    _pad0: u32,
    v_map: vec3<f32>,
    _pad1: u32,
    // A checkerboard's colours (linear).
    colour0: vec3<f32>,
    _pad2: u32,
    colour1: vec3<f32>,
    _pad3: u32,
}

// A delta light: a point light, or a spot light: a point light within a
// cone about `direction`, at full intensity out to the beam width and
// falling off to zero at the cutoff, linearly in angle (Mitsuba's `spot`)
// or as the square of a ramp linear in cos θ (glTF's KHR_lights_punctual);
// or a directional light (`kind`).
struct PointLight {
    position: vec3<f32>,
    // cos of the cutoff angle; -2 for a point light (every direction lit).
    cos_cutoff: f32,
    // Radiant intensity in W/sr (a point light's: power / (4π)).
    intensity: vec3<f32>,
    // The cutoff angle in radians.
    cutoff: f32,
    direction: vec3<f32>,
    // 1 / (cutoff − beam width), radians⁻¹.
    inv_transition: f32,
    // cos of the beam width; -2 for a point light.
    cos_beam: f32,
    // SPOT_FALLOFF_ANGLE or SPOT_FALLOFF_COSINE (inv_transition is then
    // 1 / (cos beam − cos cutoff)).
    falloff: u32,
    // LIGHT_POINT, or LIGHT_DIRECTIONAL: then `direction` is the way its
    // light travels, `intensity` its irradiance (W/m²), `position` unused.
    kind: u32,
    // One-light selection (ONE_LIGHT): the probability of picking this
    // light or one before it (by power; the last light's is 1).
    pick_cdf: f32,
}

// The share of a light's intensity it sends along unit `d` (from the
// light): 1 for a point light.
fn spot_falloff(light: PointLight, d: vec3<f32>) -> f32 {
    let c = dot(d, light.direction);
    if c >= light.cos_beam {
        return 1.0;
    }
    if c <= light.cos_cutoff {
        return 0.0;
    }
    if light.falloff == SPOT_FALLOFF_COSINE {
        let ramp = (c - light.cos_cutoff) * light.inv_transition;
        return ramp * ramp;
    }
    return (light.cutoff - acos(clamp(c, -1.0, 1.0))) * light.inv_transition;
}

// An area light: an emitting sphere or triangle, with its entry of the
// alias table that picks lights in proportion to their power (Walker's
// alias method, Vose's construction; src/flatten.rs).
struct Emitter {
    prim: u32,
    // PRIM_SPHERE or PRIM_TRIANGLE.
    kind: u32,
    // Probability of picking this light.
    pmf: f32,
    // A triangle's area (spheres use their radius).
    area: f32,
    // Alias table: keep this entry with probability `threshold`, else take
    // entry `alias_entry`.
    alias_entry: u32,
    threshold: f32,
    _pad0: u32,
    _pad1: u32,
}

// One half stream (even- or odd-indexed samples) of one pixel: the running
// mean of its accepted samples and their number. A mean, not a sum, so a
// constant pixel stays exactly constant at any sample count (see
// accumulate_record in accum.wgsl).
// The environment map's header (environment.wgsl): the rows of the
// world-to-map rotation, the map's size and cell count.
struct Environment {
    to_local_x: vec3<f32>,
    width: u32,
    to_local_y: vec3<f32>,
    height: u32,
    to_local_z: vec3<f32>,
    cells: u32,
}

// One alias-table entry of the environment's cell distribution: keep this
// cell when the coin is below `threshold`, else take `alias_cell`; each
// one's probability, so a draw needs no second lookup.
struct EnvCell {
    threshold: f32,
    alias_cell: u32,
    pmf: f32,
    alias_pmf: f32,
}

struct AccumRecord {
    mean: vec3<f32>,
    count: u32,
}

// How the live view (display.wgsl) shows the film.
struct View {
    film_width: u32,
    film_height: u32,
    target_width: u32,
    target_height: u32,
    exposure: f32,
    inv_gamma: f32,
    // 1 when the colour target's format is sRGB (it encodes on store).
    srgb_target: u32,
    _pad0: u32,
}

// What the sampling test kernel (shaders/sampling.wgsl) draws.
struct SampleQuery {
    // SAMPLE_* (src/gpu/constants.rs).
    routine: u32,
    count: u32,
    seed: u32,
    // SAMPLE_BSDF: the material.
    material: u32,
    // SAMPLE_EMITTER: the shading point.
    p: vec3<f32>,
    _pad0: u32,
    // The normal (SAMPLE_COSINE, SAMPLE_BSDF) and the outgoing direction
    // (SAMPLE_BSDF), unit.
    n: vec3<f32>,
    _pad1: u32,
    wo: vec3<f32>,
    _pad2: u32,
}

// Counters the host reads back after each dispatch.
struct Stats {
    // Samples whose radiance was NaN or infinite, dropped from the average.
    nonfinite: atomic<u32>,
    // Samples cut short by the device's loop limit (see loop_limit_reached
    // in trace.wgsl): discarded and rendered again by a later dispatch.
    truncated: atomic<u32>,
    // Pixels short of the range's end after this dispatch (the host zeroes
    // it before each dispatch).
    unfinished: atomic<u32>,
    // Samples skipped because the loop limit cut them short even alone.
    skipped: atomic<u32>,
}

struct Ray {
    origin: vec3<f32>,
    // Unit length.
    dir: vec3<f32>,
    // The primitive the ray leaves (spawned_from), or NONE for camera and
    // probe rays.
    source: u32,
    // Bound on the absolute error of `origin` (0 for camera and probe rays:
    // their origins are exact), so intersection tests can tell a surface
    // through the spawn point from one truly ahead.
    origin_error: f32,
    // With instancing: the instance of the triangle it leaves (NONE
    // otherwise), so self-exclusion skips that triangle in that placement
    // only.
    source_instance: u32,
}

// `Ray.source` of a ray spawned at primitive `prim` of `kind`; `inward` when
// it enters the (closed) primitive. Self-exclusion (see test_leaf) needs no
// epsilon: a ray leaving a plane never meets it again, and one leaving a
// sphere meets it again only at the far root when entering, never when
// leaving outward. The index keeps 30 bits.
fn spawned_from(kind: u32, prim: u32, inward: bool) -> u32 {
    return (prim << 2u) | select(0u, 1u, kind == PRIM_TRIANGLE) | select(0u, 2u, inward);
}

// What a ray hit, before shading: enough to rebuild the surface point.
struct Hit {
    // Distance along the ray; T_INFINITY when nothing was hit.
    t: f32,
    // Index into `spheres` or `triangles` (by `kind`).
    prim: u32,
    kind: u32,
    // Barycentrics of v1 and v2 for triangles.
    bary: vec2<f32>,
    // With instancing: a triangle's instance (index into `instances`);
    // NONE otherwise.
    instance: u32,
}

// The affine map with rows x, y, z (xyz linear, w translation) applied to
// a point, and its linear part to a vector.
fn affine_point(x: vec4<f32>, y: vec4<f32>, z: vec4<f32>, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(x.xyz, p) + x.w, dot(y.xyz, p) + y.w, dot(z.xyz, p) + z.w);
}

fn linear_vector(x: vec4<f32>, y: vec4<f32>, z: vec4<f32>, d: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(x.xyz, d), dot(y.xyz, d), dot(z.xyz, d));
}

// Nothing hit before t_max.
fn no_hit(t_max: f32) -> Hit {
    return Hit(t_max, 0u, PRIM_NONE, vec2<f32>(0.0), NONE);
}

// The local geometry at a hit.
struct Surface {
    p: vec3<f32>,
    // Geometric normal: outward for spheres, by winding for triangles.
    ng: vec3<f32>,
    // Shading normal (interpolated for smooth meshes), on ng's side.
    ns: vec3<f32>,
    uv: vec2<f32>,
    material: u32,
    // Scale of the spawn offset (offset_ray_origin): the largest vertex
    // coordinate of a triangle; 0 for spheres, whose self-exclusion and
    // conservative roots need none.
    offset_scale: f32,
    // Bound on the absolute error of p (Ray.origin_error of rays spawned
    // here).
    error: f32,
}
