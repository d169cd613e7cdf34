// Index-matched glass: what paths and shadow rays need to pass it.

#import types
#import scene

#ifdef INDEX_MATCHED
// The material index of primitive `prim` of `kind` (a triangle's in
// `instance`, when instancing).
fn prim_material(kind: u32, prim: u32, instance: u32) -> u32 {
    var m = 0u;
#ifdef SPHERES
    if kind == PRIM_SPHERE {
        m = sphere_at(prim).material;
    }
#endif
#ifdef TRIANGLES
    if kind == PRIM_TRIANGLE {
        m = triangle_at(prim).material;
#ifdef INSTANCES
        let placed = instance_at(instance).material;
        m = select(m, placed, placed != NONE);
#endif
    }
#endif
    return m;
}

// Glass with equal indices on both sides (relative ior exactly 1): Fresnel
// reflectance is 0 and refraction does not bend, so the interface only tints
// what crosses it. Paths cross it without a bounce and shadow rays pass it,
// so clear index-matched glass is invisible, as it physically is.
fn index_matched(m: Material) -> bool {
    return m.kind == MATERIAL_GLASS && m.ior == 1.0;
}

// Product of the tints of the index-matched surfaces a shadow ray passed.
var<private> shadow_tint: vec3<f32>;
#endif
