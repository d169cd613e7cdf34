// Area lights: emitting spheres and triangles. sample_emitter picks one
// light in proportion to its power (the alias table in `emitters`) and a
// point on it (a sphere by the cone of directions it subtends, a triangle
// uniformly by area), with its solid-angle pdf; emitter_pdf gives that pdf
// for a point a BSDF-sampled ray hit, for the MIS weight. Next-event
// estimation itself is in light.wgsl.

#import types
#import scene
#import sampling

// Below this sin²θmax (about 1.5°) the cone of a far sphere is sampled by
// small-angle forms, as pbrt-v4 does: 1 − cos θmax loses every digit there.
const SMALL_CONE_SIN2: f32 = 0.00068523;

// The radiance a surface of material m with outward normal n_out emits
// towards w (unit, away from it): one-sided ones only in front.
fn emitted(m: Material, n_out: vec3<f32>, w: vec3<f32>) -> vec3<f32> {
    if (m.flags & EMIT_TWO_SIDED) == 0u && dot(n_out, w) <= 0.0 {
        return vec3<f32>(0.0);
    }
    return m.emission;
}

// A point sampled on a light as seen from a shading point.
struct LightSample {
    point: vec3<f32>,
    // Outward normal at the point.
    n: vec3<f32>,
    // Solid-angle pdf from the shading point, the pick included (0: none).
    pdf: f32,
    material: u32,
}

#ifdef SPHERES
// The solid-angle pdf of cone sampling a sphere from p: uniform over the
// cone it subtends, 1/(2π(1 − cos θmax)); from inside, area sampling
// converted to solid angle at the hit (distance t, cosine cos_l).
fn sphere_light_pdf(s: Sphere, p: vec3<f32>, t: f32, cos_l: f32) -> f32 {
    let dc2 = dot(s.center - p, s.center - p);
    let r2 = s.radius * s.radius;
    if dc2 <= r2 {
        return t * t / (4.0 * PI * r2 * max(abs(cos_l), 1e-12));
    }
    return cone_pdf(r2 / dc2);
}

// The solid-angle pdf of directions uniform in a cone of half-angle θmax,
// from sin²θmax.
fn cone_pdf(sin2_max: f32) -> f32 {
    var one_minus_cos = 1.0 - sqrt(max(0.0, 1.0 - sin2_max));
    if sin2_max < SMALL_CONE_SIN2 {
        one_minus_cos = 0.5 * sin2_max;
    }
    return 1.0 / (2.0 * PI * one_minus_cos);
}

// A point on sphere s seen from p, uniform in the solid angle of the cone
// it subtends (pbrt-v4's Sphere::Sample: the direction by cos θ uniform in
// [cos θmax, 1], then the point where it meets the sphere, by its angle α
// from the centre). From inside, uniform by area.
fn sample_sphere_light(s: Sphere, p: vec3<f32>, u: vec2<f32>) -> LightSample {
    let to_c = s.center - p;
    let dc2 = dot(to_c, to_c);
    let r2 = s.radius * s.radius;
    if dc2 <= r2 {
        let z = 1.0 - 2.0 * u.x;
        let rxy = sqrt(max(0.0, 1.0 - z * z));
        let phi = 2.0 * PI * u.y;
        let n = vec3<f32>(rxy * cos(phi), rxy * sin(phi), z);
        let point = s.center + s.radius * n;
        let d = point - p;
        let t = length(d);
        return LightSample(point, n, sphere_light_pdf(s, p, t, dot(n, d / t)), s.material);
    }
    let dc = sqrt(dc2);
    let sin_max = s.radius / dc;
    let sin2_max = sin_max * sin_max;
    let cos_max = sqrt(max(0.0, 1.0 - sin2_max));
    var cos_theta = (cos_max - 1.0) * u.x + 1.0;
    var sin2_theta = 1.0 - cos_theta * cos_theta;
    if sin2_max < SMALL_CONE_SIN2 {
        sin2_theta = sin2_max * u.x;
        cos_theta = sqrt(1.0 - sin2_theta);
    }
    let cos_alpha = sin2_theta / sin_max + cos_theta * sqrt(max(0.0, 1.0 - sin2_theta / sin2_max));
    let sin_alpha = sqrt(max(0.0, 1.0 - cos_alpha * cos_alpha));
    let phi = 2.0 * PI * u.y;
    // The normal at the point, in a frame whose z points from the centre
    // back towards p.
    let local = vec3<f32>(sin_alpha * cos(phi), sin_alpha * sin(phi), cos_alpha);
    let n = normalize(basis_tangent(-to_c / dc) * local);
    let point = s.center + s.radius * n;
    return LightSample(point, n, cone_pdf(sin2_max), s.material);
}
#endif

#ifdef TRIANGLES
// A point uniform on a triangle light of the given area, with its
// solid-angle pdf from p: d²/(A·|cos θl|).
fn sample_triangle_light(tri: Triangle, area: f32, p: vec3<f32>, u: vec2<f32>) -> LightSample {
    let b = sample_uniform_triangle(u);
    let point = b.x * tri.v0 + b.y * tri.v1 + b.z * tri.v2;
    let n = normalize(cross(tri.v1 - tri.v0, tri.v2 - tri.v0));
    let d = point - p;
    let d2 = dot(d, d);
    let cos_l = abs(dot(n, d)) * inverseSqrt(d2);
    var pdf = 0.0;
    if cos_l > 0.0 {
        pdf = d2 / (area * cos_l);
    }
    return LightSample(point, n, pdf, tri.material);
}
#endif

// The emitter the alias table picks for u: u.x picks the column, u.y
// keeps it or takes its alias.
fn pick_emitter(u: vec2<f32>) -> u32 {
    let count = EMITTER_COUNT;
    let column = min(u32(u.x * f32(count)), count - 1u);
    let e = emitter_at(column);
    if u.y >= e.threshold {
        return e.alias_entry;
    }
    return column;
}

// One light picked by the alias table (u), then a point on it (v).
fn sample_emitter(p: vec3<f32>, u: vec2<f32>, v: vec2<f32>) -> LightSample {
    let e = emitter_at(pick_emitter(u));
    var ls = LightSample(p, vec3<f32>(0.0, 0.0, 1.0), 0.0, 0u);
#ifdef SPHERES
    if e.kind == PRIM_SPHERE {
        ls = sample_sphere_light(sphere_at(e.prim), p, v);
    }
#endif
#ifdef TRIANGLES
    if e.kind == PRIM_TRIANGLE {
        ls = sample_triangle_light(triangle_at(e.prim), e.area, p, v);
    }
#endif
    ls.pdf *= e.pmf;
    return ls;
}

// The solid-angle pdf with which sample_emitter, from `origin`, picks the
// point a ray hit at distance t on the primitive (kind, prim); 0 when that
// primitive is not a light.
fn emitter_pdf(kind: u32, prim: u32, origin: vec3<f32>, dir: vec3<f32>, t: f32, ng: vec3<f32>) -> f32 {
    var pdf = 0.0;
#ifdef SPHERES
    if kind == PRIM_SPHERE {
        let s = sphere_at(prim);
        if s.emitter != NONE {
            pdf = emitter_at(s.emitter).pmf * sphere_light_pdf(s, origin, t, dot(ng, dir));
        }
    }
#endif
#ifdef TRIANGLES
    if kind == PRIM_TRIANGLE {
        let tri = triangle_at(prim);
        if tri.emitter != NONE {
            let e = emitter_at(tri.emitter);
            pdf = e.pmf * t * t / (e.area * max(abs(dot(ng, dir)), 1e-12));
        }
    }
#endif
    return pdf;
}
