// The scene's storage buffers (src/flatten.rs describes the binding plan).
// Each binding exists only when the scene uses what it holds.

@group(0) @binding(3) var<storage, read> materials: array<Material>;
#ifdef SPHERES
@group(0) @binding(4) var<storage, read> spheres: array<Sphere>;
#endif
#ifdef LIGHTS
@group(0) @binding(5) var<storage, read> lights: array<PointLight>;
#endif
#ifdef TRIANGLES
@group(0) @binding(6) var<storage, read> triangles: array<Triangle>;
#endif
#ifdef BVH
@group(0) @binding(7) var<storage, read> nodes: array<BvhNode>;
#endif
#ifdef SHADING
@group(0) @binding(8) var<storage, read> shading: array<TriangleShading>;
#endif
#ifdef TEXTURES
@group(0) @binding(9) var<storage, read> textures: array<Texture>;
@group(0) @binding(10) var<storage, read> texels: array<u32>;
#endif

// Index of the sphere BVH's root in `nodes` (the triangle BVH's is 0).
override SPHERE_ROOT: u32 = 0u;
// When the sphere BVH is a single leaf: its sphere count (else 0).
override SPHERE_LEAF_COUNT: u32 = 0u;
