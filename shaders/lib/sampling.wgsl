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

// erf(x), Abramowitz & Stegun 7.1.26 (|error| <= 1.5e-7).
fn erf_approx(x: f32) -> f32 {
    let a = abs(x);
    let t = 1.0 / (1.0 + 0.3275911 * a);
    let poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    let y = 1.0 - poly * exp(-a * a);
    return select(y, -y, x < 0.0);
}

// erf⁻¹(x) for x in (-1, 1): Giles, "Approximating the erfinv function"
// (GPU Computing Gems, 2011), its single-precision polynomials (relative
// error ~4e-7 in the centre, better in the tails).
fn erfinv_approx(x: f32) -> f32 {
    var w = -log(max((1.0 - x) * (1.0 + x), 1e-30));
    var p: f32;
    if w < 5.0 {
        w -= 2.5;
        p = 2.81022636e-08;
        p = 3.43273939e-07 + p * w;
        p = -3.5233877e-06 + p * w;
        p = -4.39150654e-06 + p * w;
        p = 0.00021858087 + p * w;
        p = -0.00125372503 + p * w;
        p = -0.00417768164 + p * w;
        p = 0.246640727 + p * w;
        p = 1.50140941 + p * w;
    } else {
        w = sqrt(w) - 3.0;
        p = -0.000200214257;
        p = 0.000100950558 + p * w;
        p = 0.00134934322 + p * w;
        p = -0.00367342844 + p * w;
        p = 0.00573950773 + p * w;
        p = -0.0076224613 + p * w;
        p = 0.00943887047 + p * w;
        p = 1.00167406 + p * w;
        p = 2.83297682 + p * w;
    }
    return p * x;
}

// A standard normal value truncated to [lo, hi] (lo < hi), by inverting its
// CDF Φ(z) = (1 + erf(z/√2))/2 between Φ(lo) and Φ(hi): one uniform number
// a value, so a stratified u gives stratified values.
fn sample_truncated_normal(u: f32, lo: f32, hi: f32) -> f32 {
    let a = 0.5 * (1.0 + erf_approx(lo * INV_SQRT2));
    let b = 0.5 * (1.0 + erf_approx(hi * INV_SQRT2));
    let z = SQRT2 * erfinv_approx(2.0 * mix(a, b, u) - 1.0);
    return clamp(z, lo, hi);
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
