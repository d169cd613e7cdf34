// Types shared by every module. Each struct bound from the host has a `Gpu*`
// mirror in src/gpu/layout.rs with the same size and member offsets
// (tests/layout.rs checks them against naga's reflection of this file).

const PI: f32 = 3.14159265358979;
const INV_PI: f32 = 0.318309886183791;
// Largest finite f32: the "no hit yet" distance.
const T_INFINITY: f32 = 3.40282347e38;

// Material tags: MaterialKind::tag() in src/scene/material.rs.
const MATERIAL_DIFFUSE: u32 = 0u;
const MATERIAL_MIRROR: u32 = 1u;
const MATERIAL_GLASS: u32 = 2u;

// Fresnel tags: Fresnel::tag() in src/scene/material.rs.
const FRESNEL_EXACT: u32 = 0u;
const FRESNEL_SCHLICK: u32 = 1u;
const FRESNEL_NONE: u32 = 2u;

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
    samples_per_dispatch: u32,
    background: vec3<f32>,
    seed: u32,
}

struct Material {
    albedo: vec3<f32>,
    kind: u32,
    ior: f32,
    fresnel: u32,
    _pad0: u32,
    _pad1: u32,
}

struct Sphere {
    center: vec3<f32>,
    radius: f32,
    material: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct PointLight {
    position: vec3<f32>,
    _pad0: f32,
    // Radiant intensity in W/sr: power / (4π).
    intensity: vec3<f32>,
    _pad1: f32,
}

// Counters the host reads back after a render.
struct Stats {
    // Samples whose radiance was NaN or infinite, dropped from the average.
    nonfinite: atomic<u32>,
}

struct Ray {
    origin: vec3<f32>,
    // Unit length.
    dir: vec3<f32>,
}

struct Hit {
    // Distance along the ray; T_INFINITY when nothing was hit.
    t: f32,
    // Outward geometric normal, unit length.
    normal: vec3<f32>,
    material: u32,
}
