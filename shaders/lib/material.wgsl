// A material's record by index: loaded, or (a scene with few materials)
// picked from the literals of scene_code (src/specialise/scene_code.rs).
// Kernels that shade import this, and the traversal where shadow rays
// pass index-matched glass.

#import types
#import scene

#ifndef INLINE_MATERIALS
fn material_at(i: u32) -> Material {
    return materials[i];
}
#endif
