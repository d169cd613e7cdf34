//! Flatten: the scene model packed into the `Gpu*` Pod records of
//! [`crate::gpu`], one storage buffer's contents per binding of
//! [`crate::gpu::bindings`]; a buffer exists only when the scene uses what
//! it holds.
//!
//! Triangles and spheres each get a BVH; both live in one node array
//! (triangles' first, root 0; spheres' root at `sphere_root`), and each
//! primitive array is reordered to its BVH's leaf order.

use crate::accel::bvh::{self, Aabb, Bvh};
use crate::gpu::bindings::{self, Binding};
use crate::gpu::constants::{
    FRESNEL_EXACT, FRESNEL_NONE, FRESNEL_SCHLICK, MATERIAL_DIFFUSE, MATERIAL_GLASS, MATERIAL_MIRROR, NONE,
    SHADING_SMOOTH, SHADING_UV,
};
use crate::gpu::{
    GpuBvhNode, GpuFrame, GpuMaterial, GpuPointLight, GpuSphere, GpuTexture, GpuTriangle, GpuTriangleShading,
};
use crate::scene::{CameraBasis, Fresnel, MaterialKind, Scene};

/// Up to this many spheres form a single leaf: a sphere test is cheap next to
/// a traversal step, so a root box test and a plain loop beat a tree.
pub const SPHERE_MAX_LEAF: usize = 16;

/// Up to this many triangles form a single leaf too: the Cornell box's 30
/// triangles render 17% faster on lavapipe as one list than as a 13-node SAH
/// tree (measured: 0.68 vs 0.58 Msamples/s at 256x256).
pub const TRIANGLE_LIST_MAX: usize = 32;

/// The scene's storage buffers' contents. Empty vectors mean the scene does
/// not use that kind of object: the shader is specialised without it and the
/// buffer is not created.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Flattened {
    pub materials: Vec<GpuMaterial>,
    /// In sphere-BVH leaf order.
    pub spheres: Vec<GpuSphere>,
    pub lights: Vec<GpuPointLight>,
    /// In triangle-BVH leaf order.
    pub triangles: Vec<GpuTriangle>,
    pub shading: Vec<GpuTriangleShading>,
    /// Triangle BVH (root 0) then sphere BVH (root `sphere_root`).
    pub nodes: Vec<GpuBvhNode>,
    pub sphere_root: u32,
    pub textures: Vec<GpuTexture>,
    pub texels: Vec<u32>,
    /// For each flattened triangle, its index in the scene (meshes in order,
    /// triangles in file order): maps GPU hits back for tests and tools.
    pub triangle_order: Vec<u32>,
    /// For each flattened sphere, its index in `Scene::spheres`.
    pub sphere_order: Vec<u32>,
}

impl Flattened {
    /// The contents of the scene buffer of `binding` and its record count
    /// (for size errors); `None` for a binding that holds no scene data.
    /// Empty when the scene has none of it.
    pub fn contents(&self, binding: &Binding) -> Option<(&[u8], usize)> {
        fn part<T: bytemuck::Pod>(v: &[T]) -> Option<(&[u8], usize)> {
            Some((bytemuck::cast_slice(v), v.len()))
        }
        match binding.number {
            n if n == bindings::MATERIALS.number => part(&self.materials),
            n if n == bindings::SPHERES.number => part(&self.spheres),
            n if n == bindings::LIGHTS.number => part(&self.lights),
            n if n == bindings::TRIANGLES.number => part(&self.triangles),
            n if n == bindings::NODES.number => part(&self.nodes),
            n if n == bindings::SHADING.number => part(&self.shading),
            n if n == bindings::TEXTURES.number => part(&self.textures),
            n if n == bindings::TEXELS.number => part(&self.texels),
            _ => None,
        }
    }
}

impl Flattened {
    /// Bytes of geometry the device holds for the triangles: vertices,
    /// shading records and BVH nodes (the sphere BVH's few nodes included).
    pub fn device_bytes(&self) -> usize {
        std::mem::size_of_val(&self.triangles[..])
            + std::mem::size_of_val(&self.shading[..])
            + std::mem::size_of_val(&self.nodes[..])
    }
}

/// Packs a validated scene: builds the BVHs and reorders primitives.
pub fn flatten(scene: &Scene) -> Flattened {
    let materials = scene
        .materials
        .iter()
        .map(|m| {
            let (kind, fresnel) = match m.kind {
                MaterialKind::Diffuse => (MATERIAL_DIFFUSE, FRESNEL_EXACT),
                MaterialKind::Mirror => (MATERIAL_MIRROR, FRESNEL_EXACT),
                MaterialKind::Glass { fresnel, .. } => (
                    MATERIAL_GLASS,
                    match fresnel {
                        Fresnel::Exact => FRESNEL_EXACT,
                        Fresnel::Schlick => FRESNEL_SCHLICK,
                        Fresnel::None => FRESNEL_NONE,
                    },
                ),
            };
            GpuMaterial {
                albedo: m.albedo.to_array(),
                kind,
                ior: m.kind.relative_ior(),
                fresnel,
                texture: m.texture.unwrap_or(NONE),
                ..Default::default()
            }
        })
        .collect();
    let lights = scene
        .lights
        .iter()
        .map(|l| GpuPointLight {
            position: l.position.to_array(),
            intensity: l.intensity().to_array(),
            ..Default::default()
        })
        .collect();

    let mut out = Flattened {
        materials,
        lights,
        ..Default::default()
    };
    flatten_triangles(scene, &mut out);
    flatten_spheres(scene, &mut out);
    let mut offset = 0u32;
    for t in &scene.textures {
        out.textures.push(GpuTexture {
            offset,
            width: t.width,
            height: t.height,
            _pad0: 0,
        });
        out.texels.extend_from_slice(&t.texels);
        offset += t.texels.len() as u32;
    }
    out
}

fn flatten_triangles(scene: &Scene, out: &mut Flattened) {
    use rayon::prelude::*;
    // Every triangle of every mesh: (mesh, triangle in it).
    let all: Vec<(u32, u32)> = scene
        .meshes
        .iter()
        .enumerate()
        .flat_map(|(m, mesh)| (0..mesh.triangles.len() as u32).map(move |t| (m as u32, t)))
        .collect();
    if all.is_empty() {
        return;
    }
    let corners = |(m, t): (u32, u32)| {
        let mesh = &scene.meshes[m as usize];
        mesh.triangles[t as usize].map(|i| mesh.positions[i as usize])
    };
    let bounds: Vec<Aabb> = all.par_iter().map(|&k| Aabb::of_points(&corners(k))).collect();
    let bvh = if bounds.len() <= TRIANGLE_LIST_MAX {
        Bvh::single_leaf(&bounds)
    } else {
        Bvh::build(&bounds, bvh::MAX_LEAF)
    };
    // Shading records, in leaf order, for the triangles of meshes that have
    // normals or uvs: each such triangle's record index is the number of
    // them before it.
    let has_shading = |m: u32| {
        let mesh = &scene.meshes[m as usize];
        !mesh.normals.is_empty() || !mesh.uvs.is_empty()
    };
    let mut next = 0u32;
    let shading_index: Vec<u32> = bvh
        .order
        .iter()
        .map(|&k| {
            if has_shading(all[k as usize].0) {
                next += 1;
                next - 1
            } else {
                NONE
            }
        })
        .collect();
    out.triangles = bvh
        .order
        .par_iter()
        .zip(&shading_index)
        .map(|(&k, &shading)| {
            let (m, t) = all[k as usize];
            let v = corners((m, t));
            GpuTriangle {
                v0: v[0].to_array(),
                material: scene.meshes[m as usize].materials[t as usize],
                v1: v[1].to_array(),
                shading,
                v2: v[2].to_array(),
                _pad0: 0,
            }
        })
        .collect();
    out.shading = bvh
        .order
        .par_iter()
        .filter(|&&k| has_shading(all[k as usize].0))
        .map(|&k| {
            let (m, t) = all[k as usize];
            let mesh = &scene.meshes[m as usize];
            let idx = mesh.triangles[t as usize];
            let n = |c: usize| mesh.normals.get(idx[c] as usize).map_or([0.0; 3], |n| n.to_array());
            let uv = |c: usize| mesh.uvs.get(idx[c] as usize).map_or([0.0; 2], |t| t.to_array());
            GpuTriangleShading {
                n0: n(0),
                n1: n(1),
                n2: n(2),
                flags: if mesh.normals.is_empty() { 0 } else { SHADING_SMOOTH }
                    | if mesh.uvs.is_empty() { 0 } else { SHADING_UV },
                uv0: uv(0),
                uv1: uv(1),
                uv2: uv(2),
                ..Default::default()
            }
        })
        .collect();
    out.triangle_order = bvh.order;
    out.nodes = bvh.nodes;
}

fn flatten_spheres(scene: &Scene, out: &mut Flattened) {
    if scene.spheres.is_empty() {
        return;
    }
    let bounds: Vec<Aabb> = scene
        .spheres
        .iter()
        .map(|s| Aabb {
            min: s.center - glam::Vec3::splat(s.radius),
            max: s.center + glam::Vec3::splat(s.radius),
        })
        .collect();
    // SAH prices a node visit like one primitive test; on SIMD devices a
    // traversal step costs several sphere tests, so few spheres stay one leaf.
    let bvh = if bounds.len() <= SPHERE_MAX_LEAF {
        Bvh::single_leaf(&bounds)
    } else {
        Bvh::build(&bounds, bvh::MAX_LEAF)
    };
    let base = out.nodes.len() as u32;
    out.sphere_root = base;
    out.nodes.extend(bvh.nodes.iter().map(|n| GpuBvhNode {
        // Interior nodes point at node indices: shift them past the
        // triangle nodes. Leaves point into the sphere array: unchanged.
        left_or_first: if n.count == 0 {
            n.left_or_first + base
        } else {
            n.left_or_first
        },
        ..*n
    }));
    out.spheres = bvh
        .order
        .iter()
        .map(|&k| {
            let s = &scene.spheres[k as usize];
            GpuSphere {
                center: s.center.to_array(),
                radius: s.radius,
                material: s.material,
                ..Default::default()
            }
        })
        .collect();
    out.sphere_order = bvh.order;
}

/// The per-dispatch `Frame` for samples `sample_offset ..
/// sample_offset + samples_per_dispatch`.
pub fn frame(scene: &Scene, basis: &CameraBasis, sample_offset: u32, samples_per_dispatch: u32) -> GpuFrame {
    GpuFrame {
        origin: basis.origin.to_array(),
        width: scene.film.width,
        forward: basis.forward.to_array(),
        height: scene.film.height,
        right: basis.right.to_array(),
        sample_offset,
        up: basis.up.to_array(),
        samples_per_dispatch,
        background: scene.render.background.to_array(),
        seed: scene.render.seed,
        pixel_budget: samples_per_dispatch,
        limit_probe: 2,
        skip_stalled: 0,
        _pad0: 0,
    }
}
