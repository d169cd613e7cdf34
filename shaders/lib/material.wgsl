// A material's record by index: loaded, or (a scene with few materials)
// picked from the literals of scene_code (src/specialise/scene_code.rs).
// Kernels that shade import this, and the traversal where shadow rays
// pass index-matched glass.

#import types
#import scene

// material_at itself is generated (src/gpu/split.rs: the record's texels
// fetched from the `materials` texture) or, with INLINE_MATERIALS, part of
// scene_code.
