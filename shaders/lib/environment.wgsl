// Environment light: an equirectangular (latitude-longitude) HDR map at
// infinity, scaled and rotated, looked up as Mitsuba 3's `envmap` does
// (src/emitters/envmap.cpp at identity to_world): +y is up, the direction
// (sin φ sin θ, cos θ, −cos φ sin θ) is at u = φ/2π, v = θ/π; texel
// column i sits at u = (i + ½)/W (wrapping around), row j at v = j/(H − 1)
// (the first and last rows on the poles); radiance is bilinear between
// the four texels around (u, v).
//
// Importance sampling: the W × (H − 1) cells between texel centres form a
// piecewise-constant distribution in (u, v) with weight the cell's mean
// corner luminance times sin θ at its centre (so the pdf per solid angle
// follows the radiance; pbrt-v4's ImageInfiniteLight in spirit), drawn
// with an alias table (Walker 1977; Vose 1991) in one lookup; a cell is
// zero only where all its corners are black, so every direction that can
// carry light can be drawn. The solid-angle pdf of a direction in cell c
// is pmf(c)·W·(H − 1)/(2π² sin θ).
//
// Scene keys: `[environment]` with `file` (EXR or Radiance HDR), `scale`,
// `rotate` (degrees about x, y, z, as for meshes). It replaces the
// background.

#import types
#import scene

struct EnvSample {
    dir: vec3<f32>,
    radiance: vec3<f32>,
    pdf: f32,
}

fn env_to_local(d: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(environment.to_local_x, d), dot(environment.to_local_y, d), dot(environment.to_local_z, d));
}

fn env_to_world(v: vec3<f32>) -> vec3<f32> {
    return environment.to_local_x * v.x + environment.to_local_y * v.y + environment.to_local_z * v.z;
}

// Continuous texel coordinates (x in [0, W), y in [0, H − 1]) of a map
// direction.
fn env_texel_coords(v: vec3<f32>) -> vec2<f32> {
    let w = f32(environment.width);
    let u = atan2(v.x, -v.z) * (0.5 * INV_PI);
    var x = u * w - 0.5;
    x -= floor(x / w) * w;
    let y = acos(clamp(v.y, -1.0, 1.0)) * INV_PI * f32(environment.height - 1u);
    return vec2<f32>(x, y);
}

fn env_texel(x: u32, y: u32) -> vec3<f32> {
    return env_texel_at(y * environment.width + x).xyz;
}

// The radiance arriving from world direction d (unit).
fn env_radiance(d: vec3<f32>) -> vec3<f32> {
    let c = env_texel_coords(env_to_local(d));
    let x0 = min(u32(c.x), environment.width - 1u);
    let y0 = min(u32(c.y), environment.height - 2u);
    let x1 = (x0 + 1u) % environment.width;
    let fx = c.x - f32(x0);
    let fy = c.y - f32(y0);
    let top = mix(env_texel(x0, y0), env_texel(x1, y0), fx);
    let bottom = mix(env_texel(x0, y0 + 1u), env_texel(x1, y0 + 1u), fx);
    return mix(top, bottom, fy);
}

fn env_pdf_of_cell(pmf: f32, sin_theta: f32) -> f32 {
    let cells = f32(environment.width * (environment.height - 1u));
    return pmf * cells / (2.0 * PI * PI * max(sin_theta, 1e-7));
}

// The solid-angle pdf env_sample has for world direction d.
fn env_pdf(d: vec3<f32>) -> f32 {
    let v = env_to_local(d);
    let c = env_texel_coords(v);
    let x = min(u32(c.x), environment.width - 1u);
    let y = min(u32(c.y), environment.height - 2u);
    let cell = env_cell_at(y * environment.width + x);
    // sin θ from x and z: exact near the poles, where 1 − y² is not.
    return env_pdf_of_cell(cell.pmf, length(v.xz));
}

// A direction drawn from the map's distribution: u picks the cell (its
// alias-table entry and coin), v the point in it.
fn env_sample(u: vec2<f32>, v: vec2<f32>) -> EnvSample {
    let n = environment.width * (environment.height - 1u);
    let entry = min(u32(u.x * f32(n)), n - 1u);
    let cell = env_cell_at(entry);
    var index = entry;
    var pmf = cell.pmf;
    if u.y >= cell.threshold {
        index = cell.alias_cell;
        pmf = cell.alias_pmf;
    }
    if pmf <= 0.0 {
        return EnvSample(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0), 0.0);
    }
    let x = f32(index % environment.width) + v.x;
    let y = f32(index / environment.width) + v.y;
    let phi = 2.0 * PI * (x + 0.5) / f32(environment.width);
    let theta = PI * y / f32(environment.height - 1u);
    let sin_theta = sin(theta);
    let local = vec3<f32>(sin(phi) * sin_theta, cos(theta), -cos(phi) * sin_theta);
    let dir = env_to_world(local);
    return EnvSample(dir, env_radiance(dir), env_pdf_of_cell(pmf, sin_theta));
}
