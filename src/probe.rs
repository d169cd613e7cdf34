//! Geometry queries on the device: closest hit and any hit for a list of
//! rays, through the same WGSL modules and specialisation as the trace
//! shader (shaders/probe.wgsl). Tests compare the answers with the CPU twin
//! of the BVH traversal and with brute force.

use wgpu::util::DeviceExt;

use crate::accumulate::{read_buffer, specialised_pipeline, SceneBuffers};
use crate::error::{Error, Result};
use crate::flatten::Flattened;
use crate::gpu::bindings::{self, Kernel};
use crate::gpu::constants::PROBE_WORKGROUP;
use crate::gpu::GpuFrame;
pub use crate::gpu::{GpuProbeHit, GpuProbeRay};
use crate::scene::Scene;
use crate::specialise::{self, Features};

/// Runs the probe shader over `rays` for `scene` (flattened as `flat`).
/// Fails if the device's loop limit cut any query short.
pub fn probe(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene,
    flat: &Flattened,
    rays: &[GpuProbeRay],
) -> Result<Vec<GpuProbeHit>> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let buffers = SceneBuffers::new(device, flat)?;
    let kernel = specialised_pipeline(
        device,
        Kernel::Probe,
        &Features::of(scene),
        &specialise::geometry_overrides(flat),
    )?;
    // Only `limit_probe` is read.
    let frame = GpuFrame {
        limit_probe: 2,
        ..Default::default()
    };
    let frame_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(bindings::FRAME.name),
        contents: bytemuck::bytes_of(&frame),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let ray_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(bindings::PROBE_RAYS.name),
        contents: bytemuck::cast_slice(rays),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = (rays.len() * std::mem::size_of::<GpuProbeHit>()) as u64;
    let hit_buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(bindings::PROBE_HITS.name),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let bind_group = kernel.bind_group(device, |b| match b.number {
        n if n == bindings::FRAME.number => Some(&frame_buffer),
        n if n == bindings::PROBE_RAYS.number => Some(&ray_buffer),
        n if n == bindings::PROBE_HITS.number => Some(&hit_buffer),
        _ => buffers.get(b),
    })?;
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("probe") });
    {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("probe"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&kernel.pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups((rays.len() as u32).div_ceil(PROBE_WORKGROUP), 1, 1);
    }
    queue.submit([encoder.finish()]);
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Gpu(e.to_string()));
    }
    let mut hits: Vec<GpuProbeHit> = read_buffer(device, queue, &hit_buffer)?;
    let cut = hits.iter().filter(|h| h.occluded & PROBE_CUT != 0).count();
    if cut > 0 {
        return Err(Error::Gpu(format!(
            "the device's loop limit cut {cut} of {} probe queries short",
            rays.len()
        )));
    }
    for h in &mut hits {
        h.occluded &= 1;
    }
    Ok(hits)
}

/// `ProbeHit.occluded` bit set when the loop limit cut the queries short.
const PROBE_CUT: u32 = 2;
