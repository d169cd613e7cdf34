//! Geometry queries on the device: closest hit and any hit for a list of
//! rays, through the same WGSL modules and specialisation as the trace
//! shader (shaders/probe.wgsl). Tests compare the answers with the CPU twin
//! of the BVH traversal and with brute force.

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use crate::accumulate::{read_buffer, specialised_pipeline, SceneBuffers};
use crate::error::{Error, Result};
use crate::flatten::Flattened;
use crate::scene::Scene;
use crate::specialise;

/// Mirror of WGSL `ProbeRay` (shaders/probe.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuProbeRay {
    pub origin: [f32; 3],
    /// Extent of the any-hit query.
    pub t_max: f32,
    /// Unit direction.
    pub dir: [f32; 3],
    pub _pad0: u32,
}

/// Mirror of WGSL `ProbeHit`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuProbeHit {
    /// `f32::MAX` for a miss (WGSL's T_INFINITY).
    pub t: f32,
    /// Index in the flattened (leaf-ordered) array of its kind.
    pub prim: u32,
    /// 0 none, 1 sphere, 2 triangle.
    pub kind: u32,
    /// 1 when something lies before `t_max`.
    pub occluded: u32,
}

/// Runs the probe shader over `rays` for `scene` (flattened as `flat`).
pub fn probe(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene,
    flat: &Flattened,
    rays: &[GpuProbeRay],
) -> Result<Vec<GpuProbeHit>> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let buffers = SceneBuffers::new(device, flat)?;
    let pipeline = specialised_pipeline(device, "probe", scene, &specialise::geometry_overrides(flat))?;
    let ray_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("probe rays"),
        contents: bytemuck::cast_slice(rays),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = (rays.len() * std::mem::size_of::<GpuProbeHit>()) as u64;
    let hit_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("probe hits"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let mut entries = vec![
        wgpu::BindGroupEntry {
            binding: 0,
            resource: ray_buffer.as_entire_binding(),
        },
        wgpu::BindGroupEntry {
            binding: 1,
            resource: hit_buffer.as_entire_binding(),
        },
    ];
    // Geometry (spheres, triangles, nodes), and materials where the scene
    // has index-matched glass (any-hit queries pass it).
    let mut bindings = vec![4, 6, 7];
    if specialise::Features::of(scene).index_matched {
        bindings.push(3);
    }
    entries.extend(buffers.entries(&bindings));
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("probe"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &entries,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("probe") });
    {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("probe"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups((rays.len() as u32).div_ceil(64), 1, 1);
    }
    queue.submit([encoder.finish()]);
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Gpu(e.to_string()));
    }
    let hits = read_buffer(device, queue, &hit_buffer)?;
    Ok(hits)
}
