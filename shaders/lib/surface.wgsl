// The local geometry at a hit: point, normals, uvs, material and the error
// bounds spawned rays need.

#import types
#import scene

#ifdef SHADING
// A corner's unit normal from its octahedral word (Cigolle et al. 2014:
// the upper half of the octahedron as is, the lower folded over its
// diagonals), or zero where the flags say it is zero.
fn corner_normal(word: u32, flags: u32, corner: u32) -> vec3<f32> {
    let e = unpack2x16snorm(word);
    var v = vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
    if v.z < 0.0 {
        let s = select(vec2<f32>(-1.0), vec2<f32>(1.0), e >= vec2<f32>(0.0));
        v = vec3<f32>((1.0 - abs(e.yx)) * s, v.z);
    }
    return select(normalize(v), vec3<f32>(0.0), (flags & (1u << (SHADING_ZERO_SHIFT + corner))) != 0u);
}
#endif

// The surface at a hit. Triangle points are rebuilt from barycentrics (exact
// to the triangle's own rounding, not the ray's), as Wächter & Binder's
// offset assumes.
fn surface(ray: Ray, hit: Hit) -> Surface {
    var s = Surface(ray.origin + hit.t * ray.dir, vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0, 0.0, 1.0), vec2<f32>(0.0), 0u, 0.0, 0.0);
#ifdef SPHERES
    if hit.kind == PRIM_SPHERE {
        let sphere = sphere_at(hit.prim);
        s.ng = normalize(s.p - sphere.center);
        // Back onto the sphere where that is the more accurate point: its
        // error is ~ε(|c| + r) against ~ε(|o| + t) for o + t·d (t itself is
        // good to a few ulps, see intersect_sphere). For a huge sphere next
        // to the camera the ray's point wins (walls of radius 1e5: 3e-5
        // against 5e-4 relative error in their lighting, tests/stability.rs).
        let a = abs(ray.origin);
        let cc = abs(sphere.center);
        let projected = max(cc.x, max(cc.y, cc.z)) + sphere.radius;
        let along = max(a.x, max(a.y, a.z)) + hit.t;
        if projected < along {
            s.p = sphere.center + sphere.radius * s.ng;
        }
        s.error = GAMMA5 * min(projected, along) + ray.origin_error;
        s.ns = s.ng;
        s.material = sphere.material;
#ifdef TEXTURES
        // Mitsuba's sphere parametrisation: u = φ/2π about +z from +x, and
        // θ from +z, which Mitsuba's images show from the top row down
        // (ours count v from the bottom, as OBJ files do).
        s.uv = vec2<f32>(fract(atan2(s.ng.y, s.ng.x) * (0.5 * INV_PI) + 1.0), 1.0 - acos(clamp(s.ng.z, -1.0, 1.0)) * INV_PI);
#endif
    }
#endif
#ifdef TRIANGLES
    if hit.kind == PRIM_TRIANGLE {
        var tri = triangle_at(hit.prim);
#ifdef INSTANCES
        // The triangle placed in the world by its instance.
        let inst = instance_at(hit.instance);
        tri.v0 = affine_point(inst.to_world_x, inst.to_world_y, inst.to_world_z, tri.v0);
        tri.v1 = affine_point(inst.to_world_x, inst.to_world_y, inst.to_world_z, tri.v1);
        tri.v2 = affine_point(inst.to_world_x, inst.to_world_y, inst.to_world_z, tri.v2);
        tri.material = select(tri.material, inst.material, inst.material != NONE);
#endif
        let b = vec3<f32>(1.0 - hit.bary.x - hit.bary.y, hit.bary.x, hit.bary.y);
        s.p = b.x * tri.v0 + b.y * tri.v1 + b.z * tri.v2;
        s.ng = normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0));
        s.ns = s.ng;
        s.material = tri.material;
        let m = max(abs(tri.v0), max(abs(tri.v1), abs(tri.v2)));
        s.offset_scale = max(m.x, max(m.y, m.z));
        // Barycentric interpolation of the corners: pbrt's γ₇ bound, taken
        // as 2γ₅ ≥ γ₇.
        s.error = 2.0 * GAMMA5 * s.offset_scale;
#ifdef INSTANCES
        // The placed vertices' own rounding (three products and sums, γ₃
        // of the largest coordinate, within γ₅), and the ray's trip into
        // object space and back: doubled.
        s.error *= 2.0;
#endif
#ifdef SHADING
        if tri.shading != NONE {
            let sh = shading_at(tri.shading);
            if (sh.flags & SHADING_SMOOTH) != 0u {
                var n = b.x * corner_normal(sh.n0, sh.flags, 0u) + b.y * corner_normal(sh.n1, sh.flags, 1u)
                    + b.z * corner_normal(sh.n2, sh.flags, 2u);
#ifdef INSTANCES
                // Normals transform by the inverse transpose: the columns
                // of the world-to-object rows.
                n = n.x * inst.to_object_x.xyz + n.y * inst.to_object_y.xyz + n.z * inst.to_object_z.xyz;
#endif
                // Files with mixed winding: keep ns on ng's side.
                if dot(n, n) > 0.0 {
                    let ns = normalize(n);
                    s.ns = select(-ns, ns, dot(ns, s.ng) >= 0.0);
                }
            }
            if (sh.flags & SHADING_UV) != 0u {
                let a = shading_at(tri.shading + 1u);
                let c = shading_at(tri.shading + 2u);
                let uv0 = bitcast<vec2<f32>>(vec2<u32>(a.n0, a.n1));
                let uv1 = bitcast<vec2<f32>>(vec2<u32>(a.n2, a.flags));
                let uv2 = bitcast<vec2<f32>>(vec2<u32>(c.n0, c.n1));
                s.uv = b.x * uv0 + b.y * uv1 + b.z * uv2;
            }
        }
#endif
    }
#endif
    return s;
}
