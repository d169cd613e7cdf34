// Sampling routines: orthonormal bases, cosine-weighted directions, Gaussians.

#import types

// Orthonormal basis around a unit vector n without branches on n's direction:
// Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017.
fn basis_tangent(n: vec3<f32>) -> mat3x3<f32> {
    let s = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (s + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    let bt = vec3<f32>(b, s + n.y * n.y * a, -n.y);
    return mat3x3<f32>(t, bt, n);
}

// Cosine-weighted direction on the hemisphere around unit n, pdf cos/π:
// Malley's method, a uniform disk point lifted to the hemisphere.
fn sample_cosine_hemisphere(n: vec3<f32>, u1: f32, u2: f32) -> vec3<f32> {
    let r = sqrt(u1);
    let phi = 2.0 * PI * u2;
    let z = sqrt(max(0.0, 1.0 - u1));
    return normalize(basis_tangent(n) * vec3<f32>(r * cos(phi), r * sin(phi), z));
}

// Two independent standard normal values (Box-Muller transform); u1 in [0,1).
fn gaussian_pair(u1: f32, u2: f32) -> vec2<f32> {
    let r = sqrt(-2.0 * log(1.0 - u1));
    let phi = 2.0 * PI * u2;
    return vec2<f32>(r * cos(phi), r * sin(phi));
}

// A point on the unit disk, uniform in area: Shirley & Chiu's concentric
// mapping ("A Low Distortion Map Between Disk and Square", JGT 2(3), 1997),
// which keeps the square's stratification (the lens sample).
fn sample_concentric_disk(u: vec2<f32>) -> vec2<f32> {
    let o = 2.0 * u - vec2<f32>(1.0);
    if o.x == 0.0 && o.y == 0.0 {
        return vec2<f32>(0.0);
    }
    var r: f32;
    var theta: f32;
    if abs(o.x) > abs(o.y) {
        r = o.x;
        theta = (PI / 4.0) * (o.y / o.x);
    } else {
        r = o.y;
        theta = (PI / 2.0) - (PI / 4.0) * (o.x / o.y);
    }
    return r * vec2<f32>(cos(theta), sin(theta));
}

// Barycentrics (b0, b1, b2) of a point uniform on a triangle: Heitz's
// low-distortion square-to-triangle map ("A Low-Distortion Map Between
// Triangle and Square", 2019), as pbrt-v4's SampleUniformTriangle.
fn sample_uniform_triangle(u: vec2<f32>) -> vec3<f32> {
    var b: vec2<f32>;
    if u.x < u.y {
        b.x = u.x / 2.0;
        b.y = u.y - b.x;
    } else {
        b.y = u.y / 2.0;
        b.x = u.x - b.y;
    }
    return vec3<f32>(b.x, b.y, 1.0 - b.x - b.y);
}

// Veach's power heuristic (β = 2) for the technique with pdf a against b.
fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    let b2 = b * b;
    if a2 + b2 == 0.0 {
        return 0.0;
    }
    return a2 / (a2 + b2);
}
