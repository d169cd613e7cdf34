// Watertight ray/triangle intersection: Woop, Benthin & Wald, "Watertight
// Ray/Triangle Intersection", JCGT 2(1), 2013. The ray's dominant axis
// becomes z, a shear makes the ray the z axis, and the three edge functions
// of the projected triangle decide inside/outside; a shared edge yields the
// same edge value for both triangles, so no ray passes between them. The CPU
// twin in src/accel/triangle.rs does the same arithmetic.

#import types

// Per-ray constants (declared even without triangles: BVH traversal
// passes one along).
struct RayFrame {
    origin: vec3<f32>,
    kx: u32,
    ky: u32,
    kz: u32,
    shear: vec3<f32>,
}

#ifdef TRIANGLES

fn ray_frame(ray: Ray) -> RayFrame {
    let a = abs(ray.dir);
    var kz = 2u;
    if a.x > a.y {
        if a.x > a.z {
            kz = 0u;
        }
    } else if a.y > a.z {
        kz = 1u;
    }
    var kx = (kz + 1u) % 3u;
    var ky = (kx + 1u) % 3u;
    // Keep the winding: swap x and y when the z direction is negative.
    if ray.dir[kz] < 0.0 {
        let k = kx;
        kx = ky;
        ky = k;
    }
    let dz = ray.dir[kz];
    return RayFrame(ray.origin, kx, ky, kz, vec3<f32>(ray.dir[kx] / dz, ray.dir[ky] / dz, 1.0 / dz));
}

// (t, b1, b2) of a hit on the triangle (v0, v1, v2) in (0, t_max), or
// t = T_INFINITY. Vertices, not a record: the traversal passes loaded ones,
// scene code (src/specialise/scene_code.rs) literal ones. With
// `early_exits` a miss returns as soon as it is known (the traversal's
// loops); without, every step is computed and the answer selected at the
// end (scene code's straight-line tests, where each exit would be a masked
// branch around the rest: 7-43% faster there on lavapipe). A literal at
// each call site, so the compiler keeps one form. The same arithmetic
// either way, the same answer.
fn intersect_triangle(r: RayFrame, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, t_max: f32, early_exits: bool) -> vec3<f32> {
    let a = v0 - r.origin;
    let b = v1 - r.origin;
    let c = v2 - r.origin;
    let s = r.shear;
    let ax = a[r.kx] - s.x * a[r.kz];
    let ay = a[r.ky] - s.y * a[r.kz];
    let bx = b[r.kx] - s.x * b[r.kz];
    let by = b[r.ky] - s.y * b[r.kz];
    let cx = c[r.kx] - s.x * c[r.kz];
    let cy = c[r.ky] - s.y * c[r.kz];
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let miss = vec3<f32>(T_INFINITY, 0.0, 0.0);
    let outside = (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0);
    if early_exits && outside {
        return miss;
    }
    let det = u + v + w;
    if early_exits && det == 0.0 {
        return miss;
    }
    let t = u * (s.z * a[r.kz]) + v * (s.z * b[r.kz]) + w * (s.z * c[r.kz]);
    // t/det in (0, t_max) without dividing: signs follow det.
    let out_of_range = (det < 0.0 && (t >= 0.0 || t <= t_max * det)) || (det > 0.0 && (t <= 0.0 || t >= t_max * det));
    if early_exits && out_of_range {
        return miss;
    }
    let inv = 1.0 / select(det, 1.0, det == 0.0);
    return select(vec3<f32>(t * inv, v * inv, w * inv), miss, outside || det == 0.0 || out_of_range);
}
#endif
