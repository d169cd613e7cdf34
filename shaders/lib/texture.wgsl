// Albedo textures (src/scene/texture.rs): the uvs mapped by the texture's
// affine map, then RGBA8 sRGB texels decoded to linear (or read as linear
// values: Mitsuba's `raw`) and filtered bilinearly or to the nearest
// texel, repeated, clamped to the edge or mirrored (Mitsuba's
// `wrap_mode`); or a checkerboard of two colours (Mitsuba's
// `checkerboard`). OBJ texture coordinates start at the bottom left; image
// rows start at the top.

#import scene

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

// A texel index wrapped into [0, n) as the texture's wrap mode says.
fn wrap_index(i: i32, n: i32, flags: u32) -> i32 {
    if (flags & TEXTURE_CLAMP) != 0u {
        return clamp(i, 0, n - 1);
    }
    if (flags & TEXTURE_MIRROR) != 0u {
        let p = ((i % (2 * n)) + 2 * n) % (2 * n);
        return select(p, 2 * n - 1 - p, p >= n);
    }
    return ((i % n) + n) % n;
}

fn texel(t: Texture, x: i32, y: i32) -> vec3<f32> {
    let xi = wrap_index(x, i32(t.width), t.flags);
    let yi = wrap_index(y, i32(t.height), t.flags);
    let c = unpack4x8unorm(image_texel_at(t.offset + u32(yi * i32(t.width) + xi))).rgb;
    return select(srgb_to_linear(c), c, (t.flags & TEXTURE_LINEAR) != 0u);
}

fn texture_sample(index: u32, uv_in: vec2<f32>) -> vec3<f32> {
    let t = texture_at(index);
    let uv = vec2<f32>(dot(t.u_map, vec3<f32>(uv_in, 1.0)), dot(t.v_map, vec3<f32>(uv_in, 1.0)));
    // Reduced to one period first (repeat: 1, mirror: 2; clamp: within a
    // period of the edges), so huge coordinates cannot overflow the
    // integer texel index. Image rows (and a checkerboard's v) count from
    // the top.
    var from_top = vec2<f32>(fract(uv.x), 1.0 - fract(uv.y));
    if (t.flags & TEXTURE_CLAMP) != 0u {
        from_top = clamp(vec2<f32>(uv.x, 1.0 - uv.y), vec2<f32>(-1.0), vec2<f32>(2.0));
    } else if (t.flags & TEXTURE_MIRROR) != 0u {
        let m = vec2<f32>(uv.x, 1.0 - uv.y);
        from_top = m - 2.0 * floor(m / 2.0);
    }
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
