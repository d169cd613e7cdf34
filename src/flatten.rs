//! Flatten: the scene model packed into `#[repr(C)]` Pod records, the byte
//! images of the WGSL structs in `shaders/lib/types.wgsl`. Each `Gpu*` type
//! mirrors the WGSL struct of the same name without the prefix, with the same
//! member names; `tests/layout.rs` checks sizes and offsets against naga.
//!
//! Binding plan of the trace pipeline (group 0):
//! 0 `Frame` (uniform), 1 accumulation, 2 `Stats`, 3 materials,
//! 4 spheres (only when the scene has spheres), 5 point lights (only with
//! lights). Slots 6 and up are reserved for triangles and BVH nodes.

use bytemuck::{Pod, Zeroable};

use crate::scene::{CameraBasis, MaterialKind, Scene};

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
    pub ior: f32,
    pub fresnel: u32,
    pub _pad0: u32,
    pub _pad1: u32,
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
        host_layout!(GpuMaterial, "Material", [albedo, kind, ior, fresnel, _pad0, _pad1]),
        host_layout!(GpuSphere, "Sphere", [center, radius, material, _pad0, _pad1, _pad2]),
        host_layout!(GpuPointLight, "PointLight", [position, _pad0, intensity, _pad1]),
        host_layout!(GpuStats, "Stats", [nonfinite]),
    ]
}

/// The scene's storage buffers' contents. Empty vectors mean the scene does
/// not use that kind of object: the shader is specialised without it and the
/// buffer is not created.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Flattened {
    pub materials: Vec<GpuMaterial>,
    pub spheres: Vec<GpuSphere>,
    pub lights: Vec<GpuPointLight>,
}

/// Packs a validated scene.
pub fn flatten(scene: &Scene) -> Flattened {
    let materials = scene
        .materials
        .iter()
        .map(|m| {
            let (ior, fresnel) = match m.kind {
                MaterialKind::Glass { ior, fresnel } => (ior, fresnel.tag()),
                _ => (1.0, 0),
            };
            GpuMaterial {
                albedo: m.albedo.to_array(),
                kind: m.kind.tag(),
                ior,
                fresnel,
                ..Default::default()
            }
        })
        .collect();
    let spheres = scene
        .spheres
        .iter()
        .map(|s| GpuSphere {
            center: s.center.to_array(),
            radius: s.radius,
            material: s.material,
            ..Default::default()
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
    Flattened {
        materials,
        spheres,
        lights,
    }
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
