//! The sampling routines run on the device for their tests
//! (shaders/sampling.wgsl): cosine hemisphere, concentric disk, uniform
//! triangle, the area-light picker and point samplers, and each BSDF's
//! sample / eval / pdf. Each sample comes back as three `[f32; 4]` (what the
//! kernel's header lists); tests/sampling.rs bins them against the pdf.

use wgpu::util::DeviceExt;

use crate::accumulate::{read_buffer, specialised_pipeline, SceneBuffers};
use crate::error::{Error, Result};
use crate::flatten;
use crate::gpu::bindings::{self, Kernel};
use crate::gpu::constants::PROBE_WORKGROUP;
pub use crate::gpu::GpuSampleQuery;
use crate::scene::Scene;
use crate::specialise::{self, Features, SceneCode};

/// Draws `query.count` samples from the routine `query.routine` with the
/// scene's buffers (its emitters, materials) on the device. Scene positions
/// are camera-relative on the device (see [`flatten`]): put the camera at
/// the origin so `query.p` means what it says.
pub fn draw(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene,
    query: &GpuSampleQuery,
) -> Result<Vec<[[f32; 4]; 3]>> {
    let flat = flatten::flatten(scene);
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let buffers = SceneBuffers::new(device, queue, &flat, u64::MAX)?;
    let mut constants = specialise::geometry_overrides(&flat);
    constants.extend(buffers.overrides());
    let features = buffers.features(Features::of(scene));
    let code = SceneCode::of(&features, &flat);
    let kernel = specialised_pipeline(device, Kernel::Sampling, &features, &code, &constants)?;
    let query_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(bindings::SAMPLE_QUERY.name),
        contents: bytemuck::bytes_of(query),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(bindings::SAMPLE_OUT.name),
        size: u64::from(query.count.max(1)) * 48,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let bind_group = kernel.bind_group(device, |b| match b.number {
        n if n == bindings::SAMPLE_QUERY.number => Some(query_buffer.as_entire_binding()),
        n if n == bindings::SAMPLE_OUT.number => Some(out.as_entire_binding()),
        _ => buffers.get(b),
    })?;
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("sampling"),
    });
    {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("sampling"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&kernel.pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(query.count.div_ceil(PROBE_WORKGROUP), 1, 1);
    }
    queue.submit([encoder.finish()]);
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Gpu(e.to_string()));
    }
    let values: Vec<[f32; 4]> = read_buffer(device, queue, &out)?;
    Ok(values
        .chunks_exact(3)
        .take(query.count as usize)
        .map(|c| [c[0], c[1], c[2]])
        .collect())
}
