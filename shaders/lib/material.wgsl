// A material's record by index: loaded, or (a scene with few materials)
// picked from the literals of scene_code (src/specialise/scene_code.rs).
// Kernels that shade import this; the probe, which binds materials only
// for index-matched glass, does not.

#import types
#import scene

#ifndef INLINE_MATERIALS
fn material_at(i: u32) -> Material {
    return materials[i];
}
#endif
