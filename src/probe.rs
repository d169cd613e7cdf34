//! Geometry queries on the device: closest hit and any hit for a list of
//! rays, through the same WGSL modules and specialisation as the trace
//! shader (shaders/probe.wgsl). Tests compare the answers with the CPU twin
//! of the BVH traversal and with brute force; `caustica bench-rays` times
//! them (src/raybench.rs).

use std::time::{Duration, Instant};

use wgpu::util::DeviceExt;

use crate::accumulate::{check_binding, read_buffer, specialised_pipeline, SceneBuffers, SpecialisedKernel};
use crate::error::{Error, Result};
use crate::flatten::Flattened;
use crate::gpu::bindings::{self, Kernel};
use crate::gpu::constants::{PROBE_ANY, PROBE_BOTH, PROBE_CLOSEST, PROBE_PAIRED, PROBE_WORKGROUP};
use crate::gpu::GpuFrame;
pub use crate::gpu::{GpuProbeHit, GpuProbeRay};
use crate::scene::Scene;
use crate::specialise::{self, Features, SceneCode};

/// Which queries the probe kernel answers (its `PROBE_QUERY` override).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query {
    /// Closest hit and any hit before `t_max` (the tests' check of both).
    Both = PROBE_BOTH as isize,
    /// Closest hit only (`occluded` is 0).
    Closest = PROBE_CLOSEST as isize,
    /// Any hit before `t_max` only (`t` is a miss).
    Any = PROBE_ANY as isize,
    /// Both, as the trace kernel answers a path's ray and a deferred
    /// shadow ray: ray i's closest hit in one walk of the triangle BVH
    /// beside ray i ^ 1's any-hit query (bvh.wgsl, traverse_pair), the
    /// spheres tested apart. The answers read as [`Query::Both`]'s. Needs
    /// the triangles in one BVH (neither compiled in nor instanced).
    Paired = PROBE_PAIRED as isize,
}

/// `ProbeHit.occluded` bit set when the loop limit cut the queries short.
const PROBE_CUT: u32 = 2;

/// The probe kernel specialised for one scene, its buffers uploaded.
pub struct Probe {
    query: Query,
    device: wgpu::Device,
    queue: wgpu::Queue,
    kernel: SpecialisedKernel,
    buffers: SceneBuffers,
    frame_buffer: wgpu::Buffer,
}

/// A batch of rays on the device with room for their answers.
pub struct RayBatch {
    count: usize,
    hit_buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

/// How a [`Probe`] binds and compiles the scene; the default is what
/// renders use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProbeOptions {
    /// The triangles, nodes and shading records are held in textures
    /// (windows) of at most this many bytes (capped at the device's limit).
    pub max_binding: u64,
    /// A small scene's primitives compiled into the shader
    /// (src/specialise/scene_code.rs); off, they are read from their
    /// buffers, so tests compare the two.
    pub scene_code: bool,
}

impl Default for ProbeOptions {
    fn default() -> Self {
        ProbeOptions {
            max_binding: u64::MAX,
            scene_code: true,
        }
    }
}

impl Probe {
    /// Compiles the probe kernel for `scene` (flattened as `flat`) answering
    /// `query`, and uploads the scene's geometry.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        flat: &Flattened,
        query: Query,
    ) -> Result<Self> {
        Self::with_options(device, queue, scene, flat, query, ProbeOptions::default())
    }

    /// As [`Probe::new`], with `options` (tests force small bindings, or
    /// read a small scene's primitives from their buffers).
    pub fn with_options(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        flat: &Flattened,
        query: Query,
        options: ProbeOptions,
    ) -> Result<Self> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut buffers = SceneBuffers::new(device, queue, flat, options.max_binding)?;
        let mut constants = specialise::geometry_overrides(flat);
        constants.extend(buffers.overrides());
        constants.push(("PROBE_QUERY", f64::from(query as u32)));
        let mut features = buffers.features(Features::of(scene));
        if !options.scene_code {
            features = features.without_scene_code();
        }
        if query == Query::Paired && features.is_set("PAIRED_WALK") != Some(true) {
            return Err(Error::Gpu(
                "paired probe queries need the triangles in one BVH (not compiled in, not instanced)".into(),
            ));
        }
        buffers.retain_declared(Kernel::Probe, &features);
        let code = SceneCode::of(&features, flat);
        let kernel = specialised_pipeline(device, Kernel::Probe, &features, &code, &constants)?;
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
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(e.to_string()));
        }
        Ok(Probe {
            query,
            device: device.clone(),
            queue: queue.clone(),
            kernel,
            buffers,
            frame_buffer,
        })
    }

    /// Uploads `rays` (in the flattened scene's camera-relative frame).
    pub fn upload(&self, rays: &[GpuProbeRay]) -> Result<RayBatch> {
        let device = &self.device;
        let bytes = std::mem::size_of_val(rays) as u64;
        check_binding(
            "probe ray buffer",
            bytes,
            &device.limits(),
            &format!("{} rays", rays.len()),
        )?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let ray_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(bindings::PROBE_RAYS.name),
            contents: bytemuck::cast_slice(rays),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let hit_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(bindings::PROBE_HITS.name),
            size: (rays.len() * std::mem::size_of::<GpuProbeHit>()) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let bind_group = self.kernel.bind_group(device, |b| match b.number {
            n if n == bindings::FRAME.number => Some(self.frame_buffer.as_entire_binding()),
            n if n == bindings::PROBE_RAYS.number => Some(ray_buffer.as_entire_binding()),
            n if n == bindings::PROBE_HITS.number => Some(hit_buffer.as_entire_binding()),
            _ => self.buffers.get(b),
        })?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(e.to_string()));
        }
        Ok(RayBatch {
            count: rays.len(),
            hit_buffer,
            bind_group,
        })
    }

    /// Answers every query of the batch once; returns the wall time from
    /// submission to completion.
    pub fn run(&self, batch: &RayBatch) -> Result<Duration> {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("probe") });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("probe"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.kernel.pipeline);
            pass.set_bind_group(0, &batch.bind_group, &[]);
            pass.dispatch_workgroups((batch.count as u32).div_ceil(PROBE_WORKGROUP), 1, 1);
        }
        let start = Instant::now();
        self.queue.submit([encoder.finish()]);
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(e.to_string()))?;
        Ok(start.elapsed())
    }

    /// The answers of the batch's last run. Fails if the device's loop
    /// limit cut any query short.
    pub fn hits(&self, batch: &RayBatch) -> Result<Vec<GpuProbeHit>> {
        let mut hits: Vec<GpuProbeHit> = read_buffer(&self.device, &self.queue, &batch.hit_buffer)?;
        let cut = hits.iter().filter(|h| h.occluded & PROBE_CUT != 0).count();
        if cut > 0 {
            return Err(Error::Gpu(format!(
                "the device's loop limit cut {cut} of {} probe queries short",
                batch.count
            )));
        }
        for h in &mut hits {
            h.occluded &= 1;
        }
        if self.query == Query::Paired {
            // Record i holds ray i ^ 1's any-hit answer.
            for pair in hits.chunks_exact_mut(2) {
                let first = pair[0].occluded;
                pair[0].occluded = pair[1].occluded;
                pair[1].occluded = first;
            }
        }
        Ok(hits)
    }
}

/// Runs both queries for `rays` on `scene` (flattened as `flat`) once.
pub fn probe(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene,
    flat: &Flattened,
    rays: &[GpuProbeRay],
) -> Result<Vec<GpuProbeHit>> {
    let probe = Probe::new(device, queue, scene, flat, Query::Both)?;
    let batch = probe.upload(rays)?;
    probe.run(&batch)?;
    probe.hits(&batch)
}
