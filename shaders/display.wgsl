// The live view: draws the accumulation into a window's surface (or any
// colour target) with the film's tone map, on the device, so a preview
// never reads the film back to show it. One full-screen triangle; each
// fragment looks up its film pixel (nearest; the film scaled to fit the
// target, its aspect kept, black bars beside it) and shows round(255 · clamp(exposure · L, 0, 1)^(1/gamma)), the
// PNG writer's mapping (src/film.rs `to_display`).

#import types
#import bindings

@vertex
fn display_vertex(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // (-1, -1), (3, -1), (-1, 3): one triangle covering the viewport.
    let x = f32((i << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(i & 2u) * 2.0 - 1.0;
    return vec4<f32>(x, y, 0.0, 1.0);
}

// The inverse of the sRGB transfer function: a surface whose format is
// sRGB encodes what the fragment returns, so returning the decode of the
// display value makes the stored byte that value.
fn srgb_to_linear(v: vec3<f32>) -> vec3<f32> {
    let low = v / 12.92;
    let high = pow((v + 0.055) / 1.055, vec3<f32>(2.4));
    return select(high, low, v <= vec3<f32>(0.04045));
}

@fragment
fn display_fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    // Fragment centres are at half-integers; row 0 is the top, as the film's.
    let film = vec2<f32>(f32(view.film_width), f32(view.film_height));
    let target_size = vec2<f32>(f32(view.target_width), f32(view.target_height));
    let scale = min(target_size.x / film.x, target_size.y / film.y);
    let q = (position.xy - 0.5 * (target_size - film * scale)) / scale;
    if any(q < vec2<f32>(0.0)) || any(q >= film) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let p = min(vec2<u32>(q), vec2<u32>(view.film_width - 1u, view.film_height - 1u));
    let i = p.y * view.film_width + p.x;
    let even = accum[2u * i];
    let odd = accum[2u * i + 1u];
    let n = even.count + odd.count;
    var radiance = vec3<f32>(0.0);
    if n > 0u {
        radiance = (even.mean * f32(even.count) + odd.mean * f32(odd.count)) / f32(n);
    }
    // NaN fails the clamp's ordering: max(NaN, 0) is 0 on every device
    // we know, but select makes it explicit.
    var v = clamp(radiance * view.exposure, vec3<f32>(0.0), vec3<f32>(1.0));
    v = select(v, vec3<f32>(0.0), v != v);
    var shown = round(pow(v, vec3<f32>(view.inv_gamma)) * 255.0) / 255.0;
    if view.srgb_target != 0u {
        shown = srgb_to_linear(shown);
    }
    return vec4<f32>(shown, 1.0);
}
