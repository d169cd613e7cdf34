//! Flatten: the scene model packed into `#[repr(C)]` Pod records, the byte
//! images of the WGSL structs in `shaders/lib/types.wgsl`. Each `Gpu*` type
//! mirrors the WGSL struct of the same name without the prefix, with the same
//! member names; `tests/shaders.rs` checks sizes and offsets against naga.
//!
//! Binding plan (group 0; shaders/lib/scene.wgsl declares 3 and up):
//! 0 `Frame` (uniform), 1 accumulation, 2 `Stats`, 3 materials,
//! 4 spheres, 5 point lights, 6 triangles, 7 BVH nodes, 8 triangle shading
//! (normals, uvs), 9 textures, 10 texels. A binding exists only when the
//! scene uses what it holds.
//!
//! Triangles and spheres each get a BVH; both live in one node array
//! (triangles' first, root 0; spheres' root at `sphere_root`), and each
//! primitive array is reordered to its BVH's leaf order.

use bytemuck::{Pod, Zeroable};

use crate::accel::bvh::{self, Aabb, Bvh};
use crate::scene::{CameraBasis, MaterialKind, Scene};

/// Up to this many spheres form a single leaf: a sphere test is cheap next to
/// a traversal step, so a root box test and a plain loop beat a tree.
pub const SPHERE_MAX_LEAF: usize = 16;

/// Up to this many triangles form a single leaf too: the Cornell box's 30
/// triangles render 17% faster on lavapipe as one list than as a 13-node SAH
/// tree (measured: 0.68 vs 0.58 Msamples/s at 256x256).
pub const TRIANGLE_LIST_MAX: usize = 32;

/// "No index" in u32 fields (no texture, no shading record).
pub const NONE: u32 = u32::MAX;

/// Mirror of WGSL `Frame`: camera basis, image size, sample range, background.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
    pub origin: [f32; 3],
    pub width: u32,
    pub forward: [f32; 3],
    pub height: u32,
    pub right: [f32; 3],
    pub sample_offset: u32,
    pub up: [f32; 3],
    pub samples_per_dispatch: u32,
    pub background: [f32; 3],
    pub seed: u32,
}

/// Mirror of WGSL `Material`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuMaterial {
    pub albedo: [f32; 3],
    pub kind: u32,
    /// Glass: the relative index inside / outside ([`MaterialKind::relative_ior`]).
    pub ior: f32,
    pub fresnel: u32,
    /// Index into the textures, or [`NONE`].
    pub texture: u32,
    pub _pad0: u32,
}

/// Mirror of WGSL `Sphere`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuSphere {
    pub center: [f32; 3],
    pub radius: f32,
    pub material: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// Mirror of WGSL `PointLight`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuPointLight {
    pub position: [f32; 3],
    pub _pad0: f32,
    pub intensity: [f32; 3],
    pub _pad1: f32,
}

/// Mirror of WGSL `Triangle`: world-space vertices, in BVH leaf order.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTriangle {
    pub v0: [f32; 3],
    pub material: u32,
    pub v1: [f32; 3],
    /// Index of its `TriangleShading` record, or [`NONE`] (flat, untextured).
    pub shading: u32,
    pub v2: [f32; 3],
    pub _pad0: u32,
}

/// Mirror of WGSL `TriangleShading`: vertex normals and texture coordinates.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTriangleShading {
    pub n0: [f32; 3],
    pub _pad0: u32,
    pub n1: [f32; 3],
    pub _pad1: u32,
    pub n2: [f32; 3],
    /// Bit 0: interpolate the normals (smooth); bit 1: has uvs.
    pub flags: u32,
    pub uv0: [f32; 2],
    pub uv1: [f32; 2],
    pub uv2: [f32; 2],
    pub _pad2: u32,
    pub _pad3: u32,
}

/// `GpuTriangleShading::flags` bits.
pub const SHADING_SMOOTH: u32 = 1;
pub const SHADING_UV: u32 = 2;

/// Mirror of WGSL `BvhNode`: an interior node (`count == 0`) has its left
/// child next in the array and its right child at `left_or_first`; a leaf
/// holds primitives `left_or_first .. left_or_first + count`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuBvhNode {
    pub min: [f32; 3],
    pub left_or_first: u32,
    pub max: [f32; 3],
    pub count: u32,
}

/// Mirror of WGSL `Texture`: where its RGBA8 texels start in the texel array.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuTexture {
    pub offset: u32,
    pub width: u32,
    pub height: u32,
    pub _pad0: u32,
}

/// Mirror of WGSL `AccumRecord`: one half stream of one pixel, the running
/// mean of its accepted samples and their number.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuAccumRecord {
    pub mean: [f32; 3],
    pub count: u32,
}

/// Mirror of WGSL `Stats` (an `atomic<u32>` there).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuStats {
    pub nonfinite: u32,
}

/// Size and member offsets of one `Gpu*` mirror, for the layout test.
#[derive(Debug)]
pub struct HostLayout {
    /// The WGSL struct's name.
    pub wgsl_name: &'static str,
    pub size: usize,
    pub members: Vec<(&'static str, usize)>,
}

macro_rules! host_layout {
    ($ty:ty, $wgsl:literal, [$($field:ident),* $(,)?]) => {
        HostLayout {
            wgsl_name: $wgsl,
            size: std::mem::size_of::<$ty>(),
            members: vec![$((stringify!($field), std::mem::offset_of!($ty, $field))),*],
        }
    };
}

/// The layout of every host-shared struct, in declaration order.
pub fn host_layouts() -> Vec<HostLayout> {
    vec![
        host_layout!(
            GpuFrame,
            "Frame",
            [
                origin,
                width,
                forward,
                height,
                right,
                sample_offset,
                up,
                samples_per_dispatch,
                background,
                seed
            ]
        ),
        host_layout!(GpuMaterial, "Material", [albedo, kind, ior, fresnel, texture, _pad0]),
        host_layout!(GpuTriangle, "Triangle", [v0, material, v1, shading, v2, _pad0]),
        host_layout!(
            GpuTriangleShading,
            "TriangleShading",
            [n0, _pad0, n1, _pad1, n2, flags, uv0, uv1, uv2, _pad2, _pad3]
        ),
        host_layout!(GpuBvhNode, "BvhNode", [min, left_or_first, max, count]),
        host_layout!(GpuTexture, "Texture", [offset, width, height, _pad0]),
        host_layout!(GpuSphere, "Sphere", [center, radius, material, _pad0, _pad1, _pad2]),
        host_layout!(GpuPointLight, "PointLight", [position, _pad0, intensity, _pad1]),
        host_layout!(GpuStats, "Stats", [nonfinite]),
        host_layout!(GpuAccumRecord, "AccumRecord", [mean, count]),
    ]
}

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

/// Packs a validated scene: builds the BVHs and reorders primitives.
pub fn flatten(scene: &Scene) -> Flattened {
    let materials = scene
        .materials
        .iter()
        .map(|m| {
            let fresnel = match m.kind {
                MaterialKind::Glass { fresnel, .. } => fresnel.tag(),
                _ => 0,
            };
            GpuMaterial {
                albedo: m.albedo.to_array(),
                kind: m.kind.tag(),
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
    // Every triangle of every mesh, with its world-space corners.
    let mut all = Vec::with_capacity(scene.triangle_count());
    for (m, mesh) in scene.meshes.iter().enumerate() {
        for (t, tri) in mesh.triangles.iter().enumerate() {
            all.push((m, t, tri.map(|i| mesh.positions[i as usize])));
        }
    }
    if all.is_empty() {
        return;
    }
    let bounds: Vec<Aabb> = all.iter().map(|(_, _, v)| Aabb::of_points(v)).collect();
    let bvh = if bounds.len() <= TRIANGLE_LIST_MAX {
        Bvh::single_leaf(&bounds)
    } else {
        Bvh::build(&bounds, bvh::MAX_LEAF)
    };
    for &k in &bvh.order {
        let (m, t, v) = all[k as usize];
        let mesh = &scene.meshes[m];
        let idx = mesh.triangles[t];
        let mut shading = NONE;
        if !mesh.normals.is_empty() || !mesh.uvs.is_empty() {
            let n = |c: usize| mesh.normals.get(idx[c] as usize).map_or([0.0; 3], |n| n.to_array());
            let uv = |c: usize| mesh.uvs.get(idx[c] as usize).map_or([0.0; 2], |t| t.to_array());
            let flags = if mesh.normals.is_empty() { 0 } else { SHADING_SMOOTH }
                | if mesh.uvs.is_empty() { 0 } else { SHADING_UV };
            shading = out.shading.len() as u32;
            out.shading.push(GpuTriangleShading {
                n0: n(0),
                n1: n(1),
                n2: n(2),
                flags,
                uv0: uv(0),
                uv1: uv(1),
                uv2: uv(2),
                ..Default::default()
            });
        }
        out.triangles.push(GpuTriangle {
            v0: v[0].to_array(),
            material: mesh.materials[t],
            v1: v[1].to_array(),
            shading,
            v2: v[2].to_array(),
            _pad0: 0,
        });
    }
    out.triangle_order = bvh.order.clone();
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

/// The per-dispatch uniform for samples `sample_offset ..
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
    }
}
