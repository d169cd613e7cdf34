// Albedo textures (src/scene/texture.rs): the uvs mapped by the texture's
// affine map, then RGBA8 sRGB texels decoded to linear and filtered
// bilinearly or to the nearest texel with repeat wrapping, or a
// checkerboard of two colours (Mitsuba's `checkerboard`). OBJ texture
// coordinates start at the bottom left; image rows start at the top.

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

fn texture_sample(index: u32, uv_in: vec2<f32>) -> vec3<f32> {
    let t = texture_at(index);
    let uv = vec2<f32>(dot(t.u_map, vec3<f32>(uv_in, 1.0)), dot(t.v_map, vec3<f32>(uv_in, 1.0)));
    // fract first: huge coordinates must not overflow the integer texel
    // index. Image rows (and a checkerboard's v) count from the top.
    let from_top = vec2<f32>(fract(uv.x), 1.0 - fract(uv.y));
    if (t.flags & TEXTURE_CHECKERBOARD) != 0u {
        // Mitsuba's checkerboard: colour0 where both fractions are on the
        // same side of one half.
        let f = vec2<f32>(from_top.x, fract(from_top.y));
        return select(t.colour1, t.colour0, (f.x > 0.5) == (f.y > 0.5));
    }
    let size = vec2<f32>(f32(t.width), f32(t.height));
    if (t.flags & TEXTURE_NEAREST) != 0u {
        let n = vec2<i32>(floor(from_top * size));
        return texel(t, n.x, n.y);
    }
    let st = from_top * size - 0.5;
    let f = floor(st);
    let w = st - f;
    let x = i32(f.x);
    let y = i32(f.y);
    let top = mix(texel(t, x, y), texel(t, x + 1, y), w.x);
    let bottom = mix(texel(t, x, y + 1), texel(t, x + 1, y + 1), w.x);
    return mix(top, bottom, w.y);
}
