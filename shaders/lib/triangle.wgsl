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

// A vertex in the ray's frame: its offset from the origin permuted and
// sheared so the ray runs along +z, (x, y) projected, z scaled by 1/d_z.
// A function of the vertex alone (per ray), so a vertex shared by two
// triangles projects to the same bits in both and their edges agree.
fn project_vertex(r: RayFrame, v: vec3<f32>) -> vec3<f32> {
    let a = v - r.origin;
    let s = r.shear;
    return vec3<f32>(a[r.kx] - s.x * a[r.kz], a[r.ky] - s.y * a[r.kz], s.z * a[r.kz]);
}

// The edge function of the projected edge p -> q: twice the signed area
// of (p, q, ray); Woop et al.'s U, V and W are those of a triangle's
// edges opposite its corners.
fn edge_function(p: vec3<f32>, q: vec3<f32>) -> f32 {
    return q.x * p.y - q.y * p.x;
}

// True when the ray passes outside the triangle whose edge functions are
// u, v, w (not all of one sign; a zero counts as either).
fn outside_edges(u: f32, v: f32, w: f32) -> bool {
    return (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0);
}

// (t, b1, b2) of a hit on the triangle (v0, v1, v2) in (0, t_max), or
// t = T_INFINITY; a miss returns as soon as it is known. Vertices, not a
// record: the traversal passes loaded ones (scene code, with literal
// ones, tests in each triangle's own plane instead:
// src/specialise/scene_code.rs).
fn intersect_triangle(r: RayFrame, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, t_max: f32) -> vec3<f32> {
    let a = project_vertex(r, v0);
    let b = project_vertex(r, v1);
    let c = project_vertex(r, v2);
    // The edge functions u, v, w opposite v0, v1, v2.
    let u = edge_function(b, c);
    let v = edge_function(c, a);
    let w = edge_function(a, b);
    let miss = vec3<f32>(T_INFINITY, 0.0, 0.0);
    if outside_edges(u, v, w) {
        return miss;
    }
    let det = u + v + w;
    if det == 0.0 {
        return miss;
    }
    let t = u * a.z + v * b.z + w * c.z;
    // t/det in (0, t_max) without dividing: signs follow det.
    if (det < 0.0 && (t >= 0.0 || t <= t_max * det)) || (det > 0.0 && (t <= 0.0 || t >= t_max * det)) {
        return miss;
    }
    let inv = 1.0 / det;
    return vec3<f32>(t * inv, v * inv, w * inv);
}
#endif
