// Diffuse textures: RGBA8 sRGB texels decoded to linear, then filtered
// bilinearly with repeat wrapping. OBJ texture coordinates start at the
// bottom left; image rows start at the top.

#import scene

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

fn texel(t: Texture, x: i32, y: i32) -> vec3<f32> {
    let w = i32(t.width);
    let h = i32(t.height);
    let xi = ((x % w) + w) % w;
    let yi = ((y % h) + h) % h;
    return srgb_to_linear(unpack4x8unorm(image_texel_at(t.offset + u32(yi * w + xi))).rgb);
}

fn texture_sample(index: u32, uv: vec2<f32>) -> vec3<f32> {
    let t = texture_at(index);
    // fract first: huge coordinates must not overflow the integer texel index.
    let st = vec2<f32>(fract(uv.x), 1.0 - fract(uv.y)) * vec2<f32>(f32(t.width), f32(t.height)) - 0.5;
    let f = floor(st);
    let w = st - f;
    let x = i32(f.x);
    let y = i32(f.y);
    let top = mix(texel(t, x, y), texel(t, x + 1, y), w.x);
    let bottom = mix(texel(t, x, y + 1), texel(t, x + 1, y + 1), w.x);
    return mix(top, bottom, w.y);
}
