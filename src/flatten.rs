//! Flatten: the scene model packed into the `Gpu*` Pod records of
//! [`crate::gpu`], one storage buffer's contents per binding of
//! [`crate::gpu::bindings`]; a buffer exists only when the scene uses what
//! it holds.
//!
//! Triangles and spheres each get a BVH; both live in one node array
//! (triangles' first, root 0; spheres' root at `sphere_root`), and each
//! primitive array is reordered to its BVH's leaf order. With instancing the
//! triangles' are a two-level hierarchy: a bottom-level BVH per shared mesh
//! (and one for the world-space triangles), a top-level one over their
//! placements (root `instance_root`).

use crate::accel::bvh::{self, Aabb, Bvh};
use crate::gpu::bindings::{self, Binding};
use crate::gpu::constants::{
    CONDUCTOR_COMPENSATED, CONDUCTOR_PERFECT, EMIT_TWO_SIDED, FRESNEL_EXACT, FRESNEL_NONE, FRESNEL_SCHLICK, GLASS_THIN,
    LIGHT_DIRECTIONAL, LINK_COUNT_MASK, LINK_SHIFT, MATERIAL_CONDUCTOR, MATERIAL_DIFFUSE, MATERIAL_GLASS,
    MATERIAL_MIRROR, MATERIAL_PLASTIC, MICROFACET_BECKMANN, NONE, PRIM_SPHERE, PRIM_TRIANGLE, SCATTER_ONE_SIDED,
    SHADING_SMOOTH, SHADING_UV, SHADING_ZERO_SHIFT, SPOT_FALLOFF_ANGLE, SPOT_FALLOFF_COSINE, TEXTURE_CHECKERBOARD,
    TEXTURE_CLAMP, TEXTURE_LINEAR, TEXTURE_MIRROR, TEXTURE_NEAREST,
};
use crate::gpu::{
    GpuBvhNode, GpuEmitter, GpuEnvCell, GpuEnvironment, GpuFrame, GpuInstance, GpuMaterial, GpuPointLight, GpuSphere,
    GpuTexture, GpuTriangle, GpuTriangleShading,
};
use crate::microfacet;
use crate::scene::texture::Wrap;
use crate::scene::{CameraBasis, Distribution, Environment, Fresnel, Material, MaterialKind, Mesh, Scene, SpotFalloff};
use glam::{Mat4, Vec3};

/// Up to this many spheres form a single leaf: a sphere test is cheap next to
/// a traversal step, so a root box test and a plain loop beat a tree.
pub const SPHERE_MAX_LEAF: usize = 16;

/// Up to this many triangles (one leaf's worth) form a single leaf too. With
/// exact 24-byte boxes the Cornell box's 30 triangles rendered 17% faster
/// on lavapipe as one list than as a 13-node SAH tree; with quantised boxes
/// (3 words a child test) the tree is 56% faster (0.133 vs 0.085
/// Msamples/s at 256x256, session 8), so only what a leaf holds anyway
/// stays a list. (Spheres still win as a list: fig7's 9 as a tree of
/// 4-sphere leaves renders 0.70x as fast.) Scenes this small usually have
/// their primitives compiled into the shader instead (scene code,
/// src/specialise/scene_code.rs); the list and the tree serve the rest
/// (index-matched glass, instancing) and the tests that compare the two.
pub const TRIANGLE_LIST_MAX: usize = bvh::MAX_LEAF;

/// The scene's storage buffers' contents. Empty vectors mean the scene does
/// not use that kind of object: the shader is specialised without it and the
/// buffer is not created.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Flattened {
    pub materials: Vec<GpuMaterial>,
    /// Precomputed BSDF tables (a rough plastic's coat transmittance, a
    /// compensated conductor's E(μ)), each material's at its `table` offset.
    pub tables: Vec<f32>,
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
    /// The environment map's header (one, or none), its texels (scale
    /// applied) and its cells' alias table.
    pub environment: Vec<GpuEnvironment>,
    pub env_texels: Vec<[f32; 4]>,
    pub env_cells: Vec<GpuEnvCell>,
    /// The area lights with their alias table (empty: none).
    pub emitters: Vec<GpuEmitter>,
    /// For each flattened triangle, its index in the scene (meshes in order,
    /// triangles in file order): maps GPU hits back for tests and tools.
    /// A shared mesh's triangles follow, each with its index in that mesh.
    pub triangle_order: Vec<u32>,
    /// For each flattened sphere, its index in `Scene::spheres`.
    pub sphere_order: Vec<u32>,
    /// The world-space triangles (`Scene::meshes`) come first in
    /// `triangles`: this many. Shared meshes' object-space ones follow.
    pub world_triangles: usize,
    /// Instancing: the placements (the world-space triangles' identity one
    /// first among equals), in top-level leaf order, and the root of the
    /// top-level BVH in `nodes`. Empty without instancing.
    pub instances: Vec<GpuInstance>,
    pub instance_root: u32,
    /// For each flattened instance, its number counting the instances of
    /// `Scene::instanced` in order, or `NONE` for the world's.
    pub instance_order: Vec<u32>,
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
            n if n == bindings::TABLES.number => part(&self.tables),
            n if n == bindings::ENVIRONMENT.number => part(&self.environment),
            n if n == bindings::ENV_TEXELS.number => part(&self.env_texels),
            n if n == bindings::ENV_CELLS.number => part(&self.env_cells),
            n if n == bindings::SPHERES.number => part(&self.spheres),
            n if n == bindings::LIGHTS.number => part(&self.lights),
            n if n == bindings::TRIANGLES.number => part(&self.triangles),
            n if n == bindings::NODES.number => part(&self.nodes),
            n if n == bindings::SHADING.number => part(&self.shading),
            n if n == bindings::TEXTURES.number => part(&self.textures),
            n if n == bindings::TEXELS.number => part(&self.texels),
            n if n == bindings::EMITTERS.number => part(&self.emitters),
            n if n == bindings::INSTANCES.number => part(&self.instances),
            _ => None,
        }
    }
}

impl Flattened {
    /// Bytes of geometry the device holds for the triangles: vertices,
    /// shading records, BVH nodes (the sphere BVH's few nodes included) and
    /// instances.
    pub fn device_bytes(&self) -> usize {
        std::mem::size_of_val(&self.triangles[..])
            + std::mem::size_of_val(&self.shading[..])
            + std::mem::size_of_val(&self.nodes[..])
            + std::mem::size_of_val(&self.instances[..])
    }

    /// The exact corners of the BVH rooted at node `root`, from the root's
    /// two slots ([`GpuBvhNode`], `append_nodes`); `None` past the nodes.
    pub fn root_bounds(&self, root: u32) -> Option<([f32; 3], [f32; 3])> {
        let r = root as usize;
        Some((self.nodes.get(r)?.min, self.nodes.get(r + 1)?.min))
    }
}

/// One material's GPU record; a rough plastic's or a compensated
/// conductor's table is appended to `tables` (an identical one already
/// there is shared).
fn flatten_material(m: &Material, tables: &mut Vec<f32>) -> GpuMaterial {
    let mut g = GpuMaterial {
        albedo: m.albedo.to_array(),
        emission: m.emission.to_array(),
        flags: if m.two_sided { EMIT_TWO_SIDED } else { 0 } | if m.one_sided { SCATTER_ONE_SIDED } else { 0 },
        ior: m.kind.relative_ior(),
        fresnel: FRESNEL_EXACT,
        texture: m.texture.unwrap_or(NONE),
        alpha: m.kind.alpha(),
        table: NONE,
        ..Default::default()
    };
    let beckmann = m.distribution == Distribution::Beckmann && m.kind.alpha() > 0.0;
    if beckmann {
        g.flags |= MICROFACET_BECKMANN;
    }
    match m.kind {
        MaterialKind::Diffuse => g.kind = MATERIAL_DIFFUSE,
        MaterialKind::Mirror => g.kind = MATERIAL_MIRROR,
        MaterialKind::Glass { fresnel, thin, .. } => {
            g.kind = MATERIAL_GLASS;
            if thin {
                g.flags |= GLASS_THIN;
            }
            g.fresnel = match fresnel {
                Fresnel::Exact => FRESNEL_EXACT,
                Fresnel::Schlick => FRESNEL_SCHLICK,
                Fresnel::None => FRESNEL_NONE,
            };
        }
        MaterialKind::Conductor {
            index,
            alpha,
            compensated,
        } => {
            g.kind = MATERIAL_CONDUCTOR;
            match index {
                Some(i) => (g.eta, g.k) = (i.eta.to_array(), i.k.to_array()),
                None => g.flags |= CONDUCTOR_PERFECT,
            }
            if compensated {
                g.flags |= CONDUCTOR_COMPENSATED;
                let index = index.map(|i| (i.eta.as_dvec3().to_array(), i.k.as_dvec3().to_array()));
                g.table = shared_table(tables, &microfacet::conductor_tables(f64::from(alpha), index));
            }
        }
        MaterialKind::Plastic { alpha, .. } => {
            g.kind = MATERIAL_PLASTIC;
            let eta = f64::from(g.ior);
            // Mitsuba's weight of the specular lobe in sampling: the mean
            // specular reflectance (1) against the mean diffuse one.
            let d_mean = f64::from(m.albedo.x + m.albedo.y + m.albedo.z) / 3.0;
            g.specular_weight = (1.0 / (d_mean + 1.0)) as f32;
            let internal = if alpha == 0.0 {
                microfacet::fresnel_diffuse_reflectance(1.0 / eta)
            } else {
                let (table, internal) = microfacet::rough_plastic_tables(m.distribution, f64::from(alpha), eta);
                g.table = shared_table(tables, &table);
                internal
            };
            g.diffuse_scale = (1.0 / (1.0 - internal)) as f32;
        }
    }
    g
}

/// Where `table` starts in `tables`: an identical run already there is
/// shared, else it is appended.
fn shared_table(tables: &mut Vec<f32>, table: &[f32]) -> u32 {
    let start = (0..tables.len().saturating_sub(table.len() - 1))
        .find(|&i| tables[i..i + table.len()] == *table)
        .unwrap_or_else(|| {
            tables.extend_from_slice(table);
            tables.len() - table.len()
        });
    start as u32
}

/// Packs a validated scene: builds the BVHs and reorders primitives.
pub fn flatten(scene: &Scene) -> Flattened {
    let mut tables: Vec<f32> = Vec::new();
    let materials = scene
        .materials
        .iter()
        .map(|m| flatten_material(m, &mut tables))
        .collect();
    let lights = scene
        .lights
        .iter()
        .map(|l| {
            // A point light: every direction inside the cone and the beam.
            let mut g = GpuPointLight {
                position: l.position.to_array(),
                intensity: l.intensity().to_array(),
                cos_cutoff: -2.0,
                cos_beam: -2.0,
                ..Default::default()
            };
            if let Some(s) = l.spot {
                g.cos_cutoff = s.cutoff.cos();
                g.cutoff = s.cutoff;
                g.direction = s.direction.to_array();
                g.cos_beam = s.beam_width.cos();
                (g.inv_transition, g.falloff) = match s.falloff {
                    SpotFalloff::Angle if s.cutoff > s.beam_width => {
                        (1.0 / (s.cutoff - s.beam_width), SPOT_FALLOFF_ANGLE)
                    }
                    SpotFalloff::Angle => (0.0, SPOT_FALLOFF_ANGLE),
                    // glTF's max(0.001, ·) keeps coincident cones finite.
                    SpotFalloff::Cosine => (1.0 / (g.cos_beam - g.cos_cutoff).max(0.001), SPOT_FALLOFF_COSINE),
                };
            }
            g
        })
        // Directional lights after them: the way their light travels and
        // their irradiance (the point-light fields say "every direction").
        .chain(scene.directional_lights.iter().map(|l| GpuPointLight {
            direction: l.direction.to_array(),
            intensity: l.irradiance.to_array(),
            cos_cutoff: -2.0,
            cos_beam: -2.0,
            kind: LIGHT_DIRECTIONAL,
            ..Default::default()
        }))
        .collect();

    let mut out = Flattened {
        materials,
        tables,
        lights,
        ..Default::default()
    };
    flatten_triangles(scene, &mut out);
    flatten_spheres(scene, &mut out);
    pick_by_power(scene, &mut out.lights);
    flatten_emitters(scene, &mut out);
    if let Some(env) = &scene.environment {
        flatten_environment(env, &mut out);
    }
    let mut offset = 0u32;
    for t in &scene.textures {
        let [colour0, colour1] = t.checkerboard.unwrap_or_default();
        let wrap = match t.lookup.wrap {
            Wrap::Repeat => 0,
            Wrap::Clamp => TEXTURE_CLAMP,
            Wrap::Mirror => TEXTURE_MIRROR,
        };
        let nearest = if t.lookup.nearest { TEXTURE_NEAREST } else { 0 };
        let checkerboard = if t.checkerboard.is_some() {
            TEXTURE_CHECKERBOARD
        } else {
            0
        };
        // A float image's texels are sRGB-encoded whatever the lookup says.
        let linear = if t.lookup.linear && !t.from_float {
            TEXTURE_LINEAR
        } else {
            0
        };
        let flags = nearest | checkerboard | wrap | linear;
        out.textures.push(GpuTexture {
            offset,
            width: t.width,
            height: t.height,
            flags,
            u_map: t.lookup.uv_transform[0],
            v_map: t.lookup.uv_transform[1],
            colour0,
            colour1,
            ..Default::default()
        });
        out.texels.extend_from_slice(&t.texels);
        offset += t.texels.len() as u32;
    }
    if out.texels.is_empty() && !out.textures.is_empty() {
        // Checkerboards alone: the texel binding still needs a texel.
        out.texels.push(0);
    }
    out
}

fn flatten_triangles(scene: &Scene, out: &mut Flattened) {
    let world: Vec<&Mesh> = scene.meshes.iter().collect();
    if scene.instanced.is_empty() {
        // One BVH over every triangle, root 0.
        if !world.is_empty() {
            append_bvh(&world, out);
        }
        out.world_triangles = out.triangles.len();
        return;
    }
    // Instancing (a two-level hierarchy, as hardware ray tracing APIs lay
    // it out): the world-space triangles form one bottom-level BVH, placed
    // by the identity, and each shared mesh one in object space; a
    // top-level BVH over the placements' world boxes finds them.
    let mut blas: Vec<(u32, Aabb, Mat4, u32, u32)> = Vec::new();
    if !world.is_empty() {
        let (root, bounds) = append_bvh(&world, out);
        blas.push((root, bounds, Mat4::IDENTITY, NONE, NONE));
    }
    out.world_triangles = out.triangles.len();
    let mut number = 0u32;
    for m in &scene.instanced {
        let (root, bounds) = append_bvh(&[&m.mesh], out);
        for i in &m.instances {
            blas.push((root, bounds, i.to_world, i.material.unwrap_or(NONE), number));
            number += 1;
        }
    }
    let world_bounds: Vec<Aabb> = blas
        .iter()
        .map(|&(_, b, to_world, _, _)| b.transformed(&to_world))
        .collect();
    // One placement per leaf: each costs a ray transform and a BVH of its
    // own, so SAH should weigh them one by one.
    let top = if world_bounds.len() == 1 {
        Bvh::single_leaf(&world_bounds)
    } else {
        Bvh::build(&world_bounds, 1)
    };
    out.instance_root = append_quantised(&top.nodes, out, 0);
    for &k in &top.order {
        let (root, _, to_world, material, number) = blas[k as usize];
        let to_object = to_world.inverse();
        let row = |m: &Mat4, i: usize| m.row(i).to_array();
        out.instances.push(GpuInstance {
            to_object_x: row(&to_object, 0),
            to_object_y: row(&to_object, 1),
            to_object_z: row(&to_object, 2),
            to_world_x: row(&to_world, 0),
            to_world_y: row(&to_world, 1),
            to_world_z: row(&to_world, 2),
            root,
            material,
            ..Default::default()
        });
        out.instance_order.push(number);
    }
}

/// Appends a BVH like `append_nodes`, every node but the root with its box
/// quantised to 16 bits per coordinate relative to the root's box (rounded
/// outward by one more step, so the dequantised box contains the exact
/// one), packed into its `min` fields (three words: min x|y, min z|max x,
/// max y|max z, low half first): a child's box test and its link take one
/// 16-byte texel.
fn append_quantised(nodes: &[bvh::Node], out: &mut Flattened, first: u32) -> u32 {
    let root = nodes[0];
    let lo = Vec3::from(root.min);
    let extent = Vec3::from(root.max) - lo;
    // Steps per unit on each axis (0 on a flat one, where every word
    // dequantises to the root's coordinate: its step is 0).
    let scale = extent
        .to_array()
        .map(|e| if e > 0.0 { 65535.0 / f64::from(e) } else { 0.0 });
    let q = |v: f32, axis: usize, up: bool| -> u32 {
        // v >= lo (the root's box holds every node's), so x >= 0 and
        // truncation floors it: no call to libm's floor, which x86-64's
        // baseline instruction set leaves to software.
        let x = f64::from(v - lo[axis]) * scale[axis];
        let down = x as u32;
        if up {
            (down + u32::from(f64::from(down) < x) + 1).min(65535)
        } else {
            down.saturating_sub(1)
        }
    };
    use rayon::prelude::*;
    let boxes: Vec<[f32; 3]> = nodes
        .par_iter()
        .map(|n| {
            let (mn, mx) = (n.min, n.max);
            let w0 = q(mn[0], 0, false) | q(mn[1], 1, false) << 16;
            let w1 = q(mn[2], 2, false) | q(mx[0], 0, true) << 16;
            let w2 = q(mx[1], 1, true) | q(mx[2], 2, true) << 16;
            [f32::from_bits(w0), f32::from_bits(w1), f32::from_bits(w2)]
        })
        .collect();
    append_nodes(nodes, &boxes, out, first)
}

/// Appends `nodes` (a depth-first BVH whose root is its node 0: an interior
/// node's left child next, its right at `left_or_first`) to `out.nodes` in
/// the device's layout ([`GpuBvhNode`]): the root first in two slots (its
/// exact corners), then every interior node's two children side by side as
/// a pair at an even index (32 bytes: half a cache line holds both boxes a
/// traversal step tests), pairs in depth-first order of their parents,
/// each node with its `boxes` entry; an interior node links to its pair, a
/// leaf to its first primitive shifted by `first`, each packed with its
/// count. A slot left to align the first pair stays zeroed. Returns the
/// root's index.
fn append_nodes(nodes: &[bvh::Node], boxes: &[[f32; 3]], out: &mut Flattened, first: u32) -> u32 {
    let base = out.nodes.len();
    // The first pair at the even index after the root's two slots.
    let pairs = (base + 3) & !1;
    let len = if nodes.len() == 1 {
        base + 2
    } else {
        pairs + nodes.len() - 1
    };
    out.nodes.resize(len, GpuBvhNode::default());
    let pack = |index: u32, count: u32| {
        assert!(
            index < 1 << (32 - LINK_SHIFT) && count <= LINK_COUNT_MASK,
            "BVH link out of range"
        );
        index << LINK_SHIFT | count
    };
    let mut next = pairs;
    // (node in `nodes`, its slot in `out.nodes`), left subtrees first.
    let mut todo = vec![(0usize, base)];
    while let Some((i, slot)) = todo.pop() {
        let n = nodes[i];
        let link = if n.count == 0 {
            let pair = next;
            next += 2;
            todo.push((n.left_or_first as usize, pair + 1));
            todo.push((i + 1, pair));
            pack(pair as u32, 0)
        } else {
            pack(n.left_or_first + first, n.count)
        };
        let min = if i == 0 { n.min } else { boxes[i] };
        out.nodes[slot] = GpuBvhNode {
            min,
            left_or_first: link,
        };
    }
    out.nodes[base + 1].min = nodes[0].max;
    debug_assert!(nodes.len() == 1 || next == out.nodes.len());
    base as u32
}

/// Each delta light's `pick_cdf` (one-light selection): the lights picked
/// with probability proportional to their power, as pbrt-v4's
/// `PowerLightSampler` picks them (the mean over the three channels of
/// each one's `Phi`: a point light's 4π·I, a spot light's
/// 2π·I·(1 − (cos beam + cos cutoff)/2), a directional light's π·r²·E for
/// the radius r of the scene's bounding sphere), uniformly when none has
/// power. The last light's is exactly 1, so a number below 1 always
/// picks one.
fn pick_by_power(scene: &Scene, lights: &mut [GpuPointLight]) {
    if lights.is_empty() {
        return;
    }
    let radius = if scene.directional_lights.is_empty() {
        0.0
    } else {
        let b = scene_bounds(scene);
        if b.min.cmple(b.max).all() {
            0.5 * (b.max - b.min).length()
        } else {
            0.0
        }
    };
    let power = |l: &GpuPointLight| {
        let i = Vec3::from(l.intensity).element_sum() / 3.0;
        let phi = if l.kind == LIGHT_DIRECTIONAL {
            std::f32::consts::PI * radius * radius * i
        } else if l.cos_cutoff < -1.0 {
            4.0 * std::f32::consts::PI * i
        } else {
            2.0 * std::f32::consts::PI * i * (1.0 - 0.5 * (l.cos_beam + l.cos_cutoff))
        };
        f64::from(phi.max(0.0))
    };
    let powers: Vec<f64> = lights.iter().map(power).collect();
    let total: f64 = powers.iter().sum();
    let mut sum = 0.0;
    for (i, (l, p)) in lights.iter_mut().zip(&powers).enumerate() {
        sum += if total > 0.0 && total.is_finite() {
            p / total
        } else {
            1.0 / powers.len() as f64
        };
        l.pick_cdf = if i + 1 == powers.len() {
            1.0
        } else {
            sum.min(1.0) as f32
        };
    }
}

/// The box around every sphere and triangle of the scene, placements
/// included (empty when there is nothing).
fn scene_bounds(scene: &Scene) -> Aabb {
    let mut b = Aabb::EMPTY;
    for s in &scene.spheres {
        b = b.union(Aabb {
            min: s.center - Vec3::splat(s.radius),
            max: s.center + Vec3::splat(s.radius),
        });
    }
    for m in &scene.meshes {
        b = b.union(Aabb::of_points(&m.positions));
    }
    for m in &scene.instanced {
        let own = Aabb::of_points(&m.mesh.positions);
        for i in &m.instances {
            b = b.union(own.transformed(&i.to_world));
        }
    }
    b
}

/// Builds a BVH over the triangles of `meshes` and appends it: triangles
/// (in leaf order) and their shading records after those in `out`, nodes
/// after its nodes. Returns its root and bounds. `triangle_order` gets each
/// triangle's index among the meshes' (in order, file order within each).
fn append_bvh(meshes: &[&Mesh], out: &mut Flattened) -> (u32, Aabb) {
    use rayon::prelude::*;
    // Every triangle of every mesh: (mesh, triangle in it).
    let all: Vec<(u32, u32)> = meshes
        .iter()
        .enumerate()
        .flat_map(|(m, mesh)| (0..mesh.triangles.len() as u32).map(move |t| (m as u32, t)))
        .collect();
    let corners = |(m, t): (u32, u32)| {
        let mesh = meshes[m as usize];
        mesh.triangles[t as usize].map(|i| mesh.positions[i as usize])
    };
    let bounds: Vec<Aabb> = all.par_iter().map(|&k| Aabb::of_points(&corners(k))).collect();
    // The tree, and beside it (in the build's less parallel moments: its
    // top levels) each vertex normal encoded once (a vertex is shared by
    // ~6 triangles).
    let (bvh, words) = rayon::join(
        || {
            if bounds.len() <= TRIANGLE_LIST_MAX {
                Bvh::single_leaf(&bounds)
            } else {
                Bvh::build(&bounds, bvh::MAX_LEAF)
            }
        },
        || -> Vec<Vec<Option<u32>>> {
            meshes
                .iter()
                .map(|mesh| {
                    mesh.normals
                        .par_iter()
                        .map(|&n| (n != Vec3::ZERO).then(|| octahedral(n)))
                        .collect()
                })
                .collect()
        },
    );
    // Shading records, in leaf order, for the triangles of meshes that have
    // normals or uvs: one each, two more with uvs; a triangle's index is
    // the number of records before it. The list of those triangles makes
    // the records' pass a parallel one.
    let records = |m: u32| {
        let mesh = meshes[m as usize];
        match (mesh.normals.is_empty(), mesh.uvs.is_empty()) {
            (true, true) => 0,
            (_, true) => 1,
            (_, false) => 3,
        }
    };
    let mut next = out.shading.len() as u32;
    let mut shaded: Vec<(u32, u32)> = Vec::new();
    let shading_index: Vec<u32> = bvh
        .order
        .iter()
        .map(|&k| {
            let (m, t) = all[k as usize];
            match records(m) {
                0 => NONE,
                r => {
                    shaded.push((m, t));
                    next += r;
                    next - r
                }
            }
        })
        .collect();
    let first = out.triangles.len() as u32;
    out.triangles
        .par_extend(bvh.order.par_iter().zip(&shading_index).map(|(&k, &shading)| {
            let (m, t) = all[k as usize];
            let v = corners((m, t));
            GpuTriangle {
                v0: v[0].to_array(),
                material: meshes[m as usize].materials[t as usize],
                v1: v[1].to_array(),
                shading,
                v2: v[2].to_array(),
                emitter: NONE,
            }
        }));
    let record = |&(m, t): &(u32, u32)| {
        let mesh = meshes[m as usize];
        shading_records(mesh, &words[m as usize], mesh.triangles[t as usize])
    };
    if (0..meshes.len() as u32).all(|m| records(m) <= 1) {
        // One record each (normals, no uvs): an indexed pass writes them in
        // place, where a flattening one gathers pieces and copies them.
        out.shading.par_extend(shaded.par_iter().map(|k| record(k)[0]));
    } else {
        out.shading.par_extend(
            shaded
                .par_iter()
                .flat_map_iter(|k| record(k).into_iter().take(records(k.0) as usize)),
        );
    }
    let bounds = bvh.nodes[0].bounds();
    out.triangle_order.extend_from_slice(&bvh.order);
    (append_quantised(&bvh.nodes, out, first), bounds)
}

/// A triangle's shading records (see [`GpuTriangleShading`]): its normals
/// (`words`: the mesh's vertex normals as [`octahedral`] words, `None` for
/// a zero normal) and flags, then its uvs' bits (used when the mesh has uvs).
fn shading_records(mesh: &Mesh, words: &[Option<u32>], corners: [u32; 3]) -> [GpuTriangleShading; 3] {
    let mut flags =
        if mesh.normals.is_empty() { 0 } else { SHADING_SMOOTH } | if mesh.uvs.is_empty() { 0 } else { SHADING_UV };
    let mut n = [0u32; 3];
    if !words.is_empty() {
        for c in 0..3 {
            match words[corners[c] as usize] {
                Some(w) => n[c] = w,
                None => flags |= 1 << (SHADING_ZERO_SHIFT + c as u32),
            }
        }
    }
    let uv = |c: usize| {
        mesh.uvs
            .get(corners[c] as usize)
            .map_or([0; 2], |t| t.to_array().map(f32::to_bits))
    };
    let (uv0, uv1, uv2) = (uv(0), uv(1), uv(2));
    [
        GpuTriangleShading {
            n0: n[0],
            n1: n[1],
            n2: n[2],
            flags,
        },
        GpuTriangleShading {
            n0: uv0[0],
            n1: uv0[1],
            n2: uv1[0],
            flags: uv1[1],
        },
        GpuTriangleShading {
            n0: uv2[0],
            n1: uv2[1],
            ..Default::default()
        },
    ]
}

/// A non-zero direction as two 16-bit snorm octahedral coordinates in one
/// word, x in the low half (WGSL's `unpack2x16snorm` order; Cigolle et al.
/// 2014): projected onto the octahedron |x| + |y| + |z| = 1, the lower half
/// folded over the diagonals. Of the four nearest grid points the one
/// whose decoded direction is closest is kept (their "precise" variant).
pub fn octahedral(n: Vec3) -> u32 {
    let p = n / (n.x.abs() + n.y.abs() + n.z.abs());
    let sign = |v: f32| if v >= 0.0 { 1.0 } else { -1.0 };
    let (x, y) = if p.z >= 0.0 {
        (p.x, p.y)
    } else {
        ((1.0 - p.y.abs()) * sign(p.x), (1.0 - p.x.abs()) * sign(p.y))
    };
    let snorm = |v: f32| v.clamp(-1.0, 1.0) * 32767.0;
    let (fx, fy) = (snorm(x), snorm(y));
    // Compared in f64 by the squared sine of the angle, |v × n|² / (|v|² |n|²)
    // for a candidate's unnormalised direction v: near 1 an f32 cosine
    // cannot tell the candidates apart (|n|² is common to all, left out).
    let unit = n.as_dvec3();
    let mut best = (f64::INFINITY, 0u32);
    for qx in [fx.floor(), fx.ceil()] {
        for qy in [fy.floor(), fy.ceil()] {
            let word = (qx as i16 as u16 as u32) | (qy as i16 as u16 as u32) << 16;
            let v = octahedral_direction(word).as_dvec3();
            let sin2 = v.cross(unit).length_squared() / v.length_squared();
            if sin2 < best.0 {
                best = (sin2, word);
            }
        }
    }
    best.1
}

/// The direction of an [`octahedral`] word before normalisation.
fn octahedral_direction(word: u32) -> Vec3 {
    let unpack = |h: u32| ((h as u16 as i16) as f32 / 32767.0).max(-1.0);
    let (x, y) = (unpack(word & 0xffff), unpack(word >> 16));
    let z = 1.0 - x.abs() - y.abs();
    let sign = |v: f32| if v >= 0.0 { 1.0 } else { -1.0 };
    if z < 0.0 {
        Vec3::new((1.0 - y.abs()) * sign(x), (1.0 - x.abs()) * sign(y), z)
    } else {
        Vec3::new(x, y, z)
    }
}

/// The unit direction of an [`octahedral`] word, as the shader decodes it
/// (`corner_normal` in shaders/lib/surface.wgsl).
pub fn octahedral_decode(word: u32) -> Vec3 {
    octahedral_direction(word).normalize()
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
    // Leaves point into the sphere array: unshifted.
    out.sphere_root = append_quantised(&bvh.nodes, out, 0);
    out.spheres = bvh
        .order
        .iter()
        .map(|&k| {
            let s = &scene.spheres[k as usize];
            GpuSphere {
                center: s.center.to_array(),
                radius: s.radius,
                material: s.material,
                emitter: NONE,
                ..Default::default()
            }
        })
        .collect();
    out.sphere_order = bvh.order;
}

/// The area lights: every primitive whose material emits, in the
/// flattened order, each marked with its emitter index, and the alias
/// table that picks one in proportion to its power (emitted flux:
/// luminance × area × π, twice for two-sided emitters).
fn flatten_emitters(scene: &Scene, out: &mut Flattened) {
    let emits = |m: u32| scene.materials[m as usize].emits();
    let power = |m: u32, area: f32| {
        let mat = &scene.materials[m as usize];
        let luminance = mat.emission.dot(glam::Vec3::new(0.2126, 0.7152, 0.0722));
        f64::from(luminance) * f64::from(area) * std::f64::consts::PI * if mat.two_sided { 2.0 } else { 1.0 }
    };
    let mut powers = Vec::new();
    let mut add = |emitters: &mut Vec<GpuEmitter>, kind: u32, prim: usize, material: u32, area: f32| {
        powers.push(power(material, area));
        emitters.push(GpuEmitter {
            prim: prim as u32,
            kind,
            area,
            ..Default::default()
        });
        (emitters.len() - 1) as u32
    };
    // Only world-space triangles emit (instanced meshes never do, see
    // Scene::instanced).
    for (i, t) in out.triangles[..out.world_triangles].iter_mut().enumerate() {
        if emits(t.material) {
            let (v0, v1, v2) = (glam::Vec3::from(t.v0), glam::Vec3::from(t.v1), glam::Vec3::from(t.v2));
            let area = 0.5 * (v1 - v0).cross(v2 - v0).length();
            t.emitter = add(&mut out.emitters, PRIM_TRIANGLE, i, t.material, area);
        }
    }
    for (i, s) in out.spheres.iter_mut().enumerate() {
        if emits(s.material) {
            let area = 4.0 * std::f32::consts::PI * s.radius * s.radius;
            s.emitter = add(&mut out.emitters, PRIM_SPHERE, i, s.material, area);
        }
    }
    for (e, (pmf, alias, threshold)) in out.emitters.iter_mut().zip(alias_table(&powers)) {
        e.pmf = pmf;
        e.alias_entry = alias;
        e.threshold = threshold;
    }
}

/// The environment map's records: texels scaled, and the alias table of
/// its W × (H − 1) cells between texel centres, each weighted by its mean
/// corner luminance times sin θ at its centre (see
/// shaders/lib/environment.wgsl). A black map gets no cells' weight: its
/// table is all zero pmfs, and the shader then never draws from it.
fn flatten_environment(env: &Environment, out: &mut Flattened) {
    let (w, h) = (env.width as usize, env.height as usize);
    out.env_texels = env
        .texels
        .iter()
        .map(|t| (*t * env.scale).extend(0.0).to_array())
        .collect();
    let luminance = |x: usize, y: usize| {
        let t = env.texels[y * w + x % w] * env.scale;
        f64::from(0.2126 * t.x + 0.7152 * t.y + 0.0722 * t.z)
    };
    let weights: Vec<f64> = (0..h - 1)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let theta = std::f64::consts::PI * (y as f64 + 0.5) / (h - 1) as f64;
            0.25 * (luminance(x, y) + luminance(x + 1, y) + luminance(x, y + 1) + luminance(x + 1, y + 1)) * theta.sin()
        })
        .collect();
    out.env_cells = if weights.iter().sum::<f64>() > 0.0 {
        let table = alias_table(&weights);
        table
            .iter()
            .map(|&(pmf, alias, threshold)| GpuEnvCell {
                threshold,
                alias_cell: alias,
                pmf,
                alias_pmf: table[alias as usize].0,
            })
            .collect()
    } else {
        vec![GpuEnvCell::default(); weights.len()]
    };
    let to_local = env.rotation.transpose();
    out.environment = vec![GpuEnvironment {
        to_local_x: to_local.row(0).to_array(),
        width: env.width,
        to_local_y: to_local.row(1).to_array(),
        height: env.height,
        to_local_z: to_local.row(2).to_array(),
        cells: weights.len() as u32,
    }];
}

/// Walker's alias method with Vose's construction ("A Linear Algorithm For
/// Generating Random Numbers With a Given Distribution", IEEE TSE 17(9),
/// 1991): per entry its probability, its alias and the threshold below which
/// a uniform pick keeps it. Picking entry i = ⌊u₁n⌋, kept when u₂ <
/// threshold, else its alias, gives each entry exactly its weight's share.
/// All weights zero (emitters too dim for f32) falls back to uniform.
pub fn alias_table(weights: &[f64]) -> Vec<(f32, u32, f32)> {
    let n = weights.len();
    let total: f64 = weights.iter().sum();
    let p: Vec<f64> = if total > 0.0 && total.is_finite() {
        weights.iter().map(|w| w / total).collect()
    } else {
        vec![1.0 / n as f64; n]
    };
    let mut scaled: Vec<f64> = p.iter().map(|q| q * n as f64).collect();
    let mut alias: Vec<u32> = (0..n as u32).collect();
    let mut threshold = vec![1.0f64; n];
    let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
    while let (Some(s), Some(&l)) = (small.pop(), large.last()) {
        threshold[s] = scaled[s];
        alias[s] = l as u32;
        scaled[l] -= 1.0 - scaled[s];
        if scaled[l] < 1.0 {
            large.pop();
            small.push(l);
        }
    }
    // What is left (rounding) keeps itself.
    p.iter()
        .zip(alias)
        .zip(threshold)
        .map(|((&q, a), t)| (q as f32, a, t as f32))
        .collect()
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
        row_start: 0,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::alias_table;
    use super::{append_quantised, bvh, Aabb, Bvh, Flattened, LINK_COUNT_MASK, LINK_SHIFT};
    use glam::Vec3;

    /// Every quantised box (16-bit fractions of the root's, as the shader
    /// unpacks them) contains its node's exact box, by at least one
    /// quantum on every side where the root has extent; the root itself
    /// and every node's links stay as built.
    #[test]
    fn quantised_boxes_contain_the_exact_ones() {
        let mut seed = 7u64;
        let mut rand = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        // Tiny boxes in a big scene, far from the origin, one flat axis.
        let boxes: Vec<Aabb> = (0..5000)
            .map(|_| {
                let c = Vec3::new(1000.0 + 50.0 * rand(), -20.0 + 3.0 * rand(), 7.0);
                let h = Vec3::new(0.01 * rand(), 0.01 * rand(), 0.0);
                Aabb { min: c - h, max: c + h }
            })
            .collect();
        let bvh = Bvh::build(&boxes, 4);
        let mut out = Flattened::default();
        let root = append_quantised(&bvh.nodes, &mut out, 0) as usize;
        // The root keeps its exact box (in two slots); leaves' links are
        // packed, interior nodes' lead to their children side by side at an
        // even index.
        let packed = |n: &bvh::Node| n.left_or_first << LINK_SHIFT | n.count;
        assert_eq!(
            (out.nodes[root].min, out.nodes[root + 1].min),
            (bvh.nodes[0].min, bvh.nodes[0].max)
        );
        let lo = Vec3::from(bvh.nodes[0].min).as_dvec3();
        let extent = (Vec3::from(bvh.nodes[0].max) - Vec3::from(bvh.nodes[0].min)).as_dvec3();
        let quantum = extent / 65535.0;
        // The two trees walked together: (depth-first node, device slot).
        let mut todo = vec![(0usize, root)];
        let mut visited = 0;
        while let Some((i, slot)) = todo.pop() {
            visited += 1;
            let (exact, q) = (&bvh.nodes[i], &out.nodes[slot]);
            assert_eq!(q.left_or_first & LINK_COUNT_MASK, exact.count);
            if exact.count == 0 {
                let pair = (q.left_or_first >> LINK_SHIFT) as usize;
                assert_eq!((pair % 2, q.left_or_first & LINK_COUNT_MASK), (0, 0), "node {i}");
                todo.push((i + 1, pair));
                todo.push((exact.left_or_first as usize, pair + 1));
            } else {
                assert_eq!(q.left_or_first, packed(exact));
            }
            if slot == root {
                continue;
            }
            let w = q.min.map(f32::to_bits);
            let unorm = |x: u32| f64::from(x & 0xffff) / 65535.0;
            let qmin = [unorm(w[0]), unorm(w[0] >> 16), unorm(w[1])];
            let qmax = [unorm(w[1] >> 16), unorm(w[2]), unorm(w[2] >> 16)];
            for axis in 0..3 {
                if extent[axis] == 0.0 {
                    continue;
                }
                let (a, b) = (
                    lo[axis] + qmin[axis] * extent[axis],
                    lo[axis] + qmax[axis] * extent[axis],
                );
                let (ea, eb) = (f64::from(exact.min[axis]), f64::from(exact.max[axis]));
                let margin = 0.999 * quantum[axis];
                let root_min = lo[axis];
                let root_max = lo[axis] + extent[axis];
                assert!(a <= ea - margin || a <= root_min, "axis {axis}: {a} vs {ea}");
                assert!(b >= eb + margin || b >= root_max, "axis {axis}: {b} vs {eb}");
            }
        }
        assert_eq!(visited, bvh.nodes.len());
        // The nodes and the root's second slot (at index 0 the pairs after
        // it need no aligning one).
        assert_eq!(out.nodes.len(), bvh.nodes.len() + 1);
    }

    /// Octahedral words decode within 5e-5 rad of the direction they
    /// encode, over random directions (both hemispheres), the axes and the
    /// fold's edges; non-unit directions encode as their unit ones. The
    /// bound: the grid step is 2/65534 in octahedral coordinates, so the
    /// nearest point is at most 2.2e-5 away, and the map onto the sphere
    /// stretches distances by up to ~2 (measured worst: 4.3e-5 rad).
    #[test]
    fn octahedral_normals_decode_within_their_bound() {
        // Uniform on the sphere (the ray benchmark's fixed-seed directions),
        // every other one scaled off unit length.
        let mut dirs: Vec<Vec3> = crate::raybench::random_rays([0.0; 3], [0.0; 3], 100_000)
            .iter()
            .enumerate()
            .map(|(k, r)| Vec3::from(r.dir) * if k % 2 == 0 { 1.0 } else { 0.3 })
            .collect();
        for a in [Vec3::X, Vec3::Y, Vec3::Z] {
            dirs.extend([a, -a, a * 7.0]);
        }
        dirs.extend([
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(-1.0, 1.0, -1e-7),
            Vec3::new(0.5, -0.5, -1e-3),
        ]);
        let mut worst = 0.0f64;
        for d in dirs {
            let back = super::octahedral_decode(super::octahedral(d)).as_dvec3();
            // atan2 of |cross| and dot in f64: an f32 acos near 1 is too coarse.
            let d = d.as_dvec3().normalize();
            let angle = back.cross(d).length().atan2(back.dot(d));
            worst = worst.max(angle);
        }
        assert!(worst < 5e-5, "worst angle {worst} rad");
    }

    /// The alias table reproduces its weights exactly: the probability of
    /// each entry, summed over the n columns (kept with its threshold, or
    /// reached as another column's alias), equals its share.
    #[test]
    fn alias_table_reproduces_the_weights() {
        for weights in [
            vec![1.0],
            vec![1.0, 3.0],
            vec![0.5, 0.0, 2.0, 7.5, 1e-9],
            vec![2.0; 7],
            vec![0.0, 0.0],
        ] {
            let table = alias_table(&weights);
            let n = weights.len() as f64;
            let total: f64 = weights.iter().sum();
            let mut got = vec![0.0f64; weights.len()];
            for (i, &(_, alias, threshold)) in table.iter().enumerate() {
                got[i] += f64::from(threshold) / n;
                got[alias as usize] += (1.0 - f64::from(threshold)) / n;
            }
            for (i, w) in weights.iter().enumerate() {
                let want = if total > 0.0 { w / total } else { 1.0 / n };
                assert!(
                    (got[i] - want).abs() < 1e-6,
                    "{weights:?}: entry {i} {} vs {want}",
                    got[i]
                );
                assert!((f64::from(table[i].0) - want).abs() < 1e-6);
            }
        }
    }

    /// One-light selection by power: each light's share is its power's
    /// (a point light's 4π·I, a spot's 2π·I·(1 − (cos beam + cos cutoff)/2),
    /// a directional light's π·r²·E over the scene's bounding sphere), the
    /// cumulative sums in light order, the last exactly 1.
    #[test]
    fn lights_are_picked_by_power() {
        let text = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n\
            [[material]]\nname = \"m\"\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
            [[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n\
            [[light]]\ntype = \"point\"\nposition = [0, 3, 0]\npower = [3, 6, 9]\n\
            [[light]]\ntype = \"spot\"\nposition = [0, 3, 0]\nlook_at = [0, 0, 0]\ncutoff = 60\nbeam_width = 30\npower = 12\n\
            [[light]]\ntype = \"directional\"\ndirection = [0, -1, 0]\nirradiance = 2\n";
        let scene = crate::scene::parse_in(text, "scene", std::path::Path::new(".")).unwrap();
        let flat = super::flatten(&scene);
        let pi = std::f64::consts::PI;
        let spot = 12.0 / (4.0 * pi) * 2.0 * pi * (1.0 - 0.5 * (30f64.to_radians().cos() + 60f64.to_radians().cos()));
        // The unit sphere's box has half-diagonal sqrt(3).
        let powers = [6.0, spot, pi * 3.0 * 2.0];
        let total: f64 = powers.iter().sum();
        let cdf: Vec<f32> = flat.lights.iter().map(|l| l.pick_cdf).collect();
        assert!((f64::from(cdf[0]) - powers[0] / total).abs() < 1e-6, "{cdf:?}");
        assert!(
            (f64::from(cdf[1]) - (powers[0] + powers[1]) / total).abs() < 1e-6,
            "{cdf:?}"
        );
        assert_eq!(cdf[2], 1.0);
    }
}
