//! Accumulate: the trace pipeline for one scene and its progressive
//! accumulation buffer. Each [`Renderer::accumulate`] call is one dispatch
//! that adds `k` samples to every pixel's running f32 means (one per half
//! stream, with u32 counts); the film is read back whenever the caller wants
//! an image.

use std::sync::mpsc;

use wgpu::util::DeviceExt;

use crate::error::{Error, Result};
use crate::film::Accumulation;
use crate::flatten::{self, Flattened};
use crate::gpu::bindings::{self, Binding, Kernel};
use crate::gpu::constants::{WORKGROUP_X, WORKGROUP_Y};
use crate::gpu::{GpuAccumRecord, GpuFrame, GpuMaterial, GpuStats};
use crate::scene::{CameraBasis, Scene};
use crate::specialise::{self, Features};

/// Bytes per pixel of the accumulation buffer: two `AccumRecord`s (even-
/// and odd-indexed samples).
const ACCUM_TEXEL: u64 = 2 * std::mem::size_of::<GpuAccumRecord>() as u64;

/// A scene uploaded to a device, ready to accumulate samples.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    frame_buffer: wgpu::Buffer,
    accum_buffer: wgpu::Buffer,
    stats_buffer: wgpu::Buffer,
    scene: Scene,
    basis: CameraBasis,
    samples: u32,
}

impl Renderer {
    /// Specialises the shader for `scene`, uploads its buffers and zeroes the
    /// accumulation. Fails with [`Error::DeviceLimit`] when a buffer exceeds
    /// the device's storage binding size.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> Result<Self> {
        Self::with_flattened(device, queue, scene, &flatten::flatten(scene))
    }

    /// As [`Renderer::new`], for a scene already flattened (BVHs built).
    pub fn with_flattened(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, flat: &Flattened) -> Result<Self> {
        let (width, height) = (scene.film.width, scene.film.height);
        let accum_size = u64::from(width) * u64::from(height) * ACCUM_TEXEL;
        check_binding(
            "accumulation buffer",
            accum_size,
            &device.limits(),
            &format!("{width}x{height} pixels"),
        )?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let buffers = SceneBuffers::new(device, flat)?;
        let features = Features::of(scene);
        let kernel = specialised_pipeline(device, Kernel::Trace, &features, &specialise::overrides(scene, flat))?;

        // Buffers: the frame uniform is rewritten before every dispatch.
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(bindings::FRAME.name),
            size: std::mem::size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let accum_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(bindings::ACCUM.name),
            size: accum_size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let stats_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(bindings::STATS.name),
            contents: bytemuck::bytes_of(&GpuStats::default()),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        });
        let bind_group = kernel.bind_group(device, |b| match b.number {
            n if n == bindings::FRAME.number => Some(&frame_buffer),
            n if n == bindings::ACCUM.number => Some(&accum_buffer),
            n if n == bindings::STATS.number => Some(&stats_buffer),
            _ => buffers.get(b),
        })?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(e.to_string()));
        }

        let aspect = width as f32 / height as f32;
        Ok(Renderer {
            device: device.clone(),
            queue: queue.clone(),
            pipeline: kernel.pipeline,
            bind_group,
            frame_buffer,
            accum_buffer,
            stats_buffer,
            basis: scene.camera.basis(aspect),
            scene: scene.clone(),
            samples: 0,
        })
    }

    /// Discards the accumulated samples: the next sample is sample 0 again.
    pub fn reset(&mut self) -> Result<()> {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("reset") });
        encoder.clear_buffer(&self.accum_buffer, 0, None);
        encoder.clear_buffer(&self.stats_buffer, 0, None);
        self.queue.submit([encoder.finish()]);
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(e.to_string()))?;
        self.samples = 0;
        Ok(())
    }

    /// Continues from an accumulation read back earlier from a renderer of
    /// the same scene: the next dispatch adds sample `acc.samples` on, as if
    /// this renderer had accumulated it.
    pub fn resume(&mut self, acc: &Accumulation) -> Result<()> {
        let (w, h) = (self.scene.film.width, self.scene.film.height);
        let pixels = (w as usize) * (h as usize);
        if (acc.width, acc.height) != (w, h) || acc.even.len() != pixels || acc.odd.len() != pixels {
            return Err(Error::Gpu(format!(
                "cannot resume a {}x{} accumulation on a {w}x{h} film",
                acc.width, acc.height
            )));
        }
        let records: Vec<GpuAccumRecord> = acc.even.iter().zip(&acc.odd).flat_map(|(e, o)| [*e, *o]).collect();
        self.queue
            .write_buffer(&self.accum_buffer, 0, bytemuck::cast_slice(&records));
        let stats = GpuStats {
            nonfinite: u32::try_from(acc.nonfinite).unwrap_or(u32::MAX),
        };
        // Queued writes land before the next submission, the next dispatch.
        self.queue
            .write_buffer(&self.stats_buffer, 0, bytemuck::bytes_of(&stats));
        self.samples = acc.samples;
        Ok(())
    }

    /// Samples per pixel accumulated so far.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The scene being rendered.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// One dispatch adding `k` samples per pixel; returns when the device is
    /// done, so the caller can time dispatches and stay responsive.
    pub fn accumulate(&mut self, k: u32) -> Result<()> {
        if k == 0 {
            return Ok(());
        }
        let total = self
            .samples
            .checked_add(k)
            .ok_or_else(|| Error::Gpu("sample count would overflow u32".into()))?;
        let frame = flatten::frame(&self.scene, &self.basis, self.samples, k);
        self.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("accumulate"),
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("trace"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(
                self.scene.film.width.div_ceil(WORKGROUP_X),
                self.scene.film.height.div_ceil(WORKGROUP_Y),
                1,
            );
        }
        self.queue.submit([encoder.finish()]);
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(e.to_string()))?;
        self.samples = total;
        Ok(())
    }

    /// Copies the accumulation and counters back to the host.
    pub fn read_back(&self) -> Result<Accumulation> {
        let records: Vec<GpuAccumRecord> = read_buffer(&self.device, &self.queue, &self.accum_buffer)?;
        let (even, odd) = records.chunks_exact(2).map(|r| (r[0], r[1])).unzip();
        let stats: Vec<GpuStats> = read_buffer(&self.device, &self.queue, &self.stats_buffer)?;
        Ok(Accumulation {
            width: self.scene.film.width,
            height: self.scene.film.height,
            even,
            odd,
            samples: self.samples,
            nonfinite: u64::from(stats[0].nonfinite),
        })
    }
}

/// A kernel's pipeline specialised for a scene, with its explicit bind
/// group layout (from the binding table).
pub(crate) struct SpecialisedKernel {
    pub pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    kernel: Kernel,
    features: Features,
}

impl SpecialisedKernel {
    /// The bind group of every binding the kernel declares, each buffer
    /// found by `buffer`.
    pub fn bind_group<'a>(
        &self,
        device: &wgpu::Device,
        buffer: impl Fn(&Binding) -> Option<&'a wgpu::Buffer>,
    ) -> Result<wgpu::BindGroup> {
        let entries = self
            .features
            .bindings(self.kernel)
            .map(|b| {
                let resource = buffer(b)
                    .ok_or_else(|| Error::Gpu(format!("no buffer for binding {} `{}`", b.number, b.name)))?
                    .as_entire_binding();
                Ok(wgpu::BindGroupEntry {
                    binding: b.number,
                    resource,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(self.kernel.entry()),
            layout: &self.layout,
            entries: &entries,
        }))
    }
}

/// The compute pipeline of `kernel` specialised for a scene of `features`:
/// modules joined for its features, validated by naga on the host first
/// (its message is far clearer than a device error, and bad WGSL never
/// reaches the driver), then compiled with the override constants, against
/// the explicit layout of the kernel's bindings. Call inside an error scope.
pub(crate) fn specialised_pipeline(
    device: &wgpu::Device,
    kernel: Kernel,
    features: &Features,
    constants: &[(&str, f64)],
) -> Result<SpecialisedKernel> {
    let source = specialise::compose_kernel(kernel, features).map_err(Error::Gpu)?;
    specialise::validate(&source).map_err(Error::Gpu)?;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(kernel.entry()),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let layout = bindings::layout(device, kernel, features.bindings(kernel));
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(kernel.entry()),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(kernel.entry()),
        layout: Some(&pipeline_layout),
        module: &module,
        entry_point: Some(kernel.entry()),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants,
            zero_initialize_workgroup_memory: false,
        },
        cache: None,
    });
    Ok(SpecialisedKernel {
        pipeline,
        layout,
        kernel,
        features: *features,
    })
}

/// Copies a whole buffer (with COPY_SRC usage) back to the host.
pub(crate) fn read_buffer<T: bytemuck::Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    source: &wgpu::Buffer,
) -> Result<Vec<T>> {
    let size = source.size();
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("readback"),
    });
    encoder.copy_buffer_to_buffer(source, 0, &staging, 0, size);
    queue.submit([encoder.finish()]);
    let (tx, rx) = mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Gpu(e.to_string()))?;
    rx.recv()
        .map_err(|e| Error::Gpu(e.to_string()))?
        .map_err(|e| Error::Gpu(e.to_string()))?;
    let data = {
        let view = staging.get_mapped_range(..).map_err(|e| Error::Gpu(e.to_string()))?;
        bytemuck::cast_slice::<u8, T>(&view).to_vec()
    };
    staging.unmap();
    Ok(data)
}

/// The flattened scene's storage buffers, one per scene binding of the
/// binding table; absent when the scene has none of it.
pub struct SceneBuffers {
    buffers: Vec<(u32, wgpu::Buffer)>,
}

impl SceneBuffers {
    /// Uploads the buffers, first checking each against the device's storage
    /// binding limit (a clear error instead of a wgpu panic).
    pub fn new(device: &wgpu::Device, flat: &Flattened) -> Result<Self> {
        // The trace kernel always declares the material array; a scene
        // without objects still binds one (unused) record since bindings
        // can't be empty.
        let fallback = [GpuMaterial::default()];
        let limits = device.limits();
        let mut buffers = Vec::new();
        for binding in bindings::ALL {
            let Some((mut bytes, mut count)) = flat.contents(binding) else {
                continue;
            };
            if bytes.is_empty() && binding.number == bindings::MATERIALS.number {
                (bytes, count) = (bytemuck::cast_slice(&fallback), 1);
            }
            if bytes.is_empty() {
                continue;
            }
            let what = binding.name;
            check_binding(
                &format!("`{what}` buffer"),
                bytes.len() as u64,
                &limits,
                &format!("{count} records"),
            )?;
            let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(what),
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE,
            });
            buffers.push((binding.number, buffer));
        }
        Ok(SceneBuffers { buffers })
    }

    /// The buffer of `binding`, if the scene has one.
    pub fn get(&self, binding: &Binding) -> Option<&wgpu::Buffer> {
        self.buffers.iter().find(|(n, _)| *n == binding.number).map(|(_, b)| b)
    }
}

/// Fails clearly when one storage binding would exceed the device's limit.
fn check_binding(what: &str, size: u64, limits: &wgpu::Limits, detail: &str) -> Result<()> {
    let max = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
    if size > max {
        return Err(Error::DeviceLimit(format!(
            "the {what} needs {size} bytes ({detail}), over this device's storage binding limit of {max} bytes ({} MiB)",
            max >> 20
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oversized_bindings_fail_with_size_and_limit() {
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: 128 << 20,
            ..Default::default()
        };
        // 3M triangles of 48 bytes: 144 MB, over lavapipe's 128 MiB.
        let size = 3_000_000 * std::mem::size_of::<crate::gpu::GpuTriangle>() as u64;
        let e = check_binding("triangle buffer", size, &limits, "3000000 triangles").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, Error::DeviceLimit(_)));
        assert!(
            msg.contains("144000000 bytes") && msg.contains("134217728 bytes") && msg.contains("128 MiB"),
            "{msg}"
        );
        assert!(check_binding("triangle buffer", 128 << 20, &limits, "").is_ok());
    }
}
