// Test kernel for the sampling routines (src/sample_test.rs): each
// invocation draws one sample from the routine `sample_query.routine` with
// independent uniform numbers (PCG of its index) and writes three vec4s:
// what was drawn, its pdf and what else the host checks. The host bins them
// against the routine's pdf (chi-square, tests/sampling.rs).
//   SAMPLE_COSINE    [dir, pdf] about sample_query.n
//   SAMPLE_DISK      [point on the unit disk]
//   SAMPLE_TRUNCATED_NORMAL [a standard normal value within
//                    [sample_query.p.x, sample_query.p.y]]
//   SAMPLE_TRIANGLE  [barycentrics]
//   SAMPLE_EMITTER   [dir from sample_query.p, pdf] [point, picked emitter]
//                    [emitter_pdf of that point, 0, 0, 0]
//   SAMPLE_BSDF      [dir, pdf] [weight, delta] [bsdf_eval, bsdf_pdf] for
//                    material sample_query.material at wo, n
//   SAMPLE_ENVIRONMENT [dir, pdf] [radiance, env_pdf(dir)]
//   SAMPLE_RECIPROCITY [dir, delta] [bsdf_eval(wo -> dir), |cos dir|]
//                    [bsdf_eval(dir -> wo), |cos wo|]: a BSDF sample's
//                    direction, evaluated both ways round

#import types
#import bindings
#import scene
#import rng
#import sampling
#import bsdf
#ifdef EMITTERS
#import emitter
#endif
#ifdef ENVIRONMENT
#import environment
#endif

@compute @workgroup_size(PROBE_WORKGROUP)
fn sampling(@builtin(global_invocation_id) gid: vec3<u32>) {
    let q = sample_query;
    let i = gid.x;
    if i >= q.count {
        return;
    }
    var rng = Rng(pcg_hash(i ^ pcg_hash(q.seed)), 0u, 0u, 0u);
    let u = vec2<f32>(pcg_next(&rng), pcg_next(&rng));
    let v = vec2<f32>(pcg_next(&rng), pcg_next(&rng));
    var out0 = vec4<f32>(0.0);
    var out1 = vec4<f32>(0.0);
    var out2 = vec4<f32>(0.0);
    if q.routine == SAMPLE_COSINE {
        let dir = sample_cosine_hemisphere(q.n, u.x, u.y);
        out0 = vec4<f32>(dir, max(dot(dir, q.n), 0.0) * INV_PI);
    } else if q.routine == SAMPLE_DISK {
        out0 = vec4<f32>(sample_concentric_disk(u), 0.0, 0.0);
    } else if q.routine == SAMPLE_TRUNCATED_NORMAL {
        out0 = vec4<f32>(sample_truncated_normal(u.x, q.p.x, q.p.y), 0.0, 0.0, 0.0);
    } else if q.routine == SAMPLE_TRIANGLE {
        out0 = vec4<f32>(sample_uniform_triangle(u), 0.0);
    } else if q.routine == SAMPLE_RECIPROCITY {
        let b = bsdf_at(material_at(q.material), vec2<f32>(0.0));
        let n_wo = select(-q.n, q.n, dot(q.wo, q.n) > 0.0);
        let f = BsdfFrame(q.wo, n_wo, n_wo, q.n, q.n);
        let s = bsdf_sample(b, f, u, v.x);
        let n_dir = select(-q.n, q.n, dot(s.dir, q.n) > 0.0);
        let back = BsdfFrame(s.dir, n_dir, n_dir, q.n, q.n);
        out0 = vec4<f32>(s.dir, select(0.0, 1.0, s.delta));
        out1 = vec4<f32>(bsdf_eval(b, f, s.dir), abs(dot(s.dir, q.n)));
        out2 = vec4<f32>(bsdf_eval(b, back, q.wo), abs(dot(q.wo, q.n)));
    } else if q.routine == SAMPLE_BSDF {
        let b = bsdf_at(material_at(q.material), vec2<f32>(0.0));
        let f = BsdfFrame(q.wo, q.n, q.n, q.n, q.n);
        let s = bsdf_sample(b, f, u, v.x);
        out0 = vec4<f32>(s.dir, s.pdf);
        out1 = vec4<f32>(s.weight, select(0.0, 1.0, s.delta));
        out2 = vec4<f32>(bsdf_eval(b, f, s.dir), bsdf_pdf(b, f, s.dir));
    }
#ifdef ENVIRONMENT
    if q.routine == SAMPLE_ENVIRONMENT {
        let es = env_sample(u, v);
        out0 = vec4<f32>(es.dir, es.pdf);
        out1 = vec4<f32>(es.radiance, env_pdf(es.dir));
    }
#endif
#ifdef EMITTERS
    if q.routine == SAMPLE_EMITTER {
        let picked = pick_emitter(u);
        let ls = sample_emitter(q.p, u, v);
        let d = ls.point - q.p;
        let t = length(d);
        out0 = vec4<f32>(d / t, ls.pdf);
        out1 = vec4<f32>(ls.point, f32(picked));
        let e = emitter_at(picked);
        out2 = vec4<f32>(emitter_pdf(e.kind, e.prim, q.p, d / t, t, ls.n), 0.0, 0.0, 0.0);
    }
#endif
    sample_out[3u * i] = out0;
    sample_out[3u * i + 1u] = out1;
    sample_out[3u * i + 2u] = out2;
}
