// A perfect specular reflector (a delta lobe), tinted. Scene keys:
// `type = "mirror"`, `albedo` (the reflection's tint, default 1).

#import types
#import bsdf

fn mirror_sample(b: Bsdf, f: BsdfFrame) -> BsdfSample {
    return BsdfSample(reflect(-f.wo, f.ns), b.albedo, 0.0, true, f.n, 1.0);
}
