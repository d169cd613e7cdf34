// The scene's storage buffers: their declarations are generated from the
// binding table (src/gpu/bindings.rs), each only when the scene uses what
// it holds; here too the override constants that describe the geometry.

#import types
#import bindings

// Index of the sphere BVH's root in `nodes` (the triangle BVH's is 0).
override SPHERE_ROOT: u32 = 0u;
// When the sphere BVH is a single leaf: its sphere count (else 0).
override SPHERE_LEAF_COUNT: u32 = 0u;
