// Lambertian reflection, BRDF albedo/π, the same on both sides of the
// surface. Scene keys: `type = "diffuse"`, `albedo` (default 0.8; or an
// MTL `Kd` / `map_Kd` texture).

#import types
#import sampling
#import bsdf

// Cosine-weighted about the shading normal: the weight is exactly the
// albedo. Directions below the geometric surface are sampled too (their
// path ends), so the pdf is cos/π over the whole shading hemisphere.
fn diffuse_sample(b: Bsdf, f: BsdfFrame, u: vec2<f32>) -> BsdfSample {
    let dir = sample_cosine_hemisphere(f.ns, u.x, u.y);
    return BsdfSample(dir, b.albedo, max(dot(f.ns, dir), 0.0) * INV_PI, false, f.n, 1.0);
}

fn diffuse_eval(b: Bsdf, f: BsdfFrame, wi: vec3<f32>) -> vec3<f32> {
    // Light from below the geometric surface does not reach its front.
    if dot(wi, f.n) <= 0.0 {
        return vec3<f32>(0.0);
    }
    return b.albedo * (INV_PI * max(dot(f.ns, wi), 0.0));
}

fn diffuse_pdf(f: BsdfFrame, wi: vec3<f32>) -> f32 {
    return max(dot(f.ns, wi), 0.0) * INV_PI;
}
