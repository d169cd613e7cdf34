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
// t = T_INFINITY. Vertices, not a record: the traversal passes loaded ones,
// scene code (src/specialise/scene_code.rs) literal ones. With
// `early_exits` a miss returns as soon as it is known (the traversal's
// loops); without, every step is computed and the answer selected at the
// end (scene code's straight-line tests, where each exit would be a masked
// branch around the rest: 7-43% faster there on lavapipe). A literal at
// each call site, so the compiler keeps one form. The same arithmetic
// either way, the same answer.
fn intersect_triangle(r: RayFrame, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, t_max: f32, early_exits: bool) -> vec3<f32> {
    let a = project_vertex(r, v0);
    let b = project_vertex(r, v1);
    let c = project_vertex(r, v2);
    return hit_from_edges(edge_function(b, c), edge_function(c, a), edge_function(a, b), vec3<f32>(a.z, b.z, c.z), t_max, early_exits);
}

// The test's end on a triangle's edge functions (u, v, w opposite its
// corners v0, v1, v2) and its corners' scaled depths z: (t, b1, b2) of a
// hit in (0, t_max), or t = T_INFINITY.
fn hit_from_edges(u: f32, v: f32, w: f32, z: vec3<f32>, t_max: f32, early_exits: bool) -> vec3<f32> {
    let miss = vec3<f32>(T_INFINITY, 0.0, 0.0);
    let outside = outside_edges(u, v, w);
    if early_exits && outside {
        return miss;
    }
    let det = u + v + w;
    if early_exits && det == 0.0 {
        return miss;
    }
    let t = u * z.x + v * z.y + w * z.z;
    // t/det in (0, t_max) without dividing: signs follow det.
    let out_of_range = (det < 0.0 && (t >= 0.0 || t <= t_max * det)) || (det > 0.0 && (t <= 0.0 || t >= t_max * det));
    if early_exits && out_of_range {
        return miss;
    }
    let inv = 1.0 / select(det, 1.0, det == 0.0);
    return select(vec3<f32>(t * inv, v * inv, w * inv), miss, outside || det == 0.0 || out_of_range);
}

// Two coplanar triangles sharing an edge, each on the other side of it
// (scene code pairs them, src/specialise/scene_code.rs: a quad): the
// ray's projection falls in at most one of them, so the one it is not
// outside of is finished alone, one depth, division and range test for
// two triangles (on the shared edge itself, in both, the first is taken:
// the same point up to rounding). (t, b1, b2, which): `which` is 0 for
// the first, 1 for the second; each is the arithmetic intersect_triangle
// does on it, in its own corner order, so the answer is the same to the
// bit.
fn intersect_pair(r: RayFrame, a0: vec3<f32>, a1: vec3<f32>, a2: vec3<f32>, b0: vec3<f32>, b1: vec3<f32>, b2: vec3<f32>, t_max: f32) -> vec4<f32> {
    let p0 = project_vertex(r, a0);
    let p1 = project_vertex(r, a1);
    let p2 = project_vertex(r, a2);
    let q0 = project_vertex(r, b0);
    let q1 = project_vertex(r, b1);
    let q2 = project_vertex(r, b2);
    let ua = edge_function(p1, p2);
    let va = edge_function(p2, p0);
    let wa = edge_function(p0, p1);
    let second = outside_edges(ua, va, wa);
    let u = select(ua, edge_function(q1, q2), second);
    let v = select(va, edge_function(q2, q0), second);
    let w = select(wa, edge_function(q0, q1), second);
    let z = select(vec3<f32>(p0.z, p1.z, p2.z), vec3<f32>(q0.z, q1.z, q2.z), second);
    return vec4<f32>(hit_from_edges(u, v, w, z, t_max, false), select(0.0, 1.0, second));
}
#endif
