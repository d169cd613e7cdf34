// Origins of spawned rays: Wächter & Binder, "A Fast and Robust Method for
// Avoiding Self-Intersection", Ray Tracing Gems ch. 6, 2019. The point moves
// along the normal by a fixed number of ulps of its own coordinates, so the
// offset scales with the floating-point error of the hit point at any scene
// size. Components near zero, where ulps vanish, move by a small step
// instead; W&B fix that step for scenes of size ~1, here it scales with the
// primitive (`scale`: its largest vertex coordinate), since a point rebuilt
// from vertices of magnitude m carries an error of ~εm however small its own
// coordinates (a scene of size 1e-3 then gets offsets 1e-3 as large).

#import types

const OFFSET_ORIGIN: f32 = 0.03125;
const OFFSET_FLOAT_SCALE: f32 = 1.0 / 65536.0;
const OFFSET_INT_SCALE: f32 = 256.0;

// p moved off the surface to the side n points to; p itself when `scale` is
// 0 (spheres: self-exclusion and conservative roots make an offset moot).
fn offset_ray_origin(p: vec3<f32>, n: vec3<f32>, scale: f32) -> vec3<f32> {
    if scale == 0.0 {
        return p;
    }
    let of_i = vec3<i32>(OFFSET_INT_SCALE * n);
    let p_i = bitcast<vec3<f32>>(bitcast<vec3<i32>>(p) + select(of_i, -of_i, p < vec3<f32>(0.0)));
    let near_zero = abs(p) < vec3<f32>(OFFSET_ORIGIN * scale);
    return select(p_i, p + (OFFSET_FLOAT_SCALE * scale) * n, near_zero);
}
