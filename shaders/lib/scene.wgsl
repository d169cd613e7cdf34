// The scene's storage buffers: their declarations are generated from the
// binding table (src/gpu/bindings.rs), each only when the scene uses what
// it holds; here too the override constants that describe the geometry.

#import types
#import bindings

// The dispatch's Frame, copied from `frame_buffer` once per invocation by
// the entry point: kernel code reads this private copy, which the compiler
// keeps in registers, instead of loading the storage buffer (with lavapipe's
// per-lane bounds checks) at every use inside the path loop.
var<private> frame: Frame;

// Index of the sphere BVH's root in `nodes` (the triangle BVH's is 0).
override SPHERE_ROOT: u32 = 0u;
// When the sphere BVH is a single leaf: its sphere count (else 0).
override SPHERE_LEAF_COUNT: u32 = 0u;
// With instancing: the root of the top-level BVH in `nodes`, whose leaves
// index `instances`.
override INSTANCE_ROOT: u32 = 0u;

// Arrays past one storage binding (src/gpu/split.rs): the triangles, BVH
// nodes and shading records are bound as windows of 2^shift records each;
// an index's high bits pick the window. A scene whose arrays fit one
// binding compiles none of this: the accessors (triangle_at, node_at,
// shading_at, generated into the module `bindings` by src/gpu/split.rs for
// the arrays a kernel binds) index the array.
override TRIANGLE_WINDOW_SHIFT: u32 = 31u;
override NODE_WINDOW_SHIFT: u32 = 31u;
override SHADING_WINDOW_SHIFT: u32 = 31u;
