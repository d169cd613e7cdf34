//! Display: the film drawn into a colour target (a window's surface, or an
//! offscreen texture in tests) with the PNG writer's tone map, on the
//! device (shaders/display.wgsl). The live preview shows every dispatch's
//! result this way without reading the film back.

use wgpu::util::DeviceExt;

use crate::accumulate::Renderer;
use crate::error::{Error, Result};
use crate::gpu::bindings::{self, Kernel};
use crate::gpu::GpuView;
use crate::specialise::{self, Features, SceneCode};

/// The display pipeline for one renderer's film and one target format.
pub struct Display {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    bind_group: wgpu::BindGroup,
    view_buffer: wgpu::Buffer,
    view: GpuView,
}

impl Display {
    /// Builds the pipeline for targets of `format`, showing `renderer`'s
    /// accumulation with `exposure` and `gamma`.
    pub fn new(
        device: &wgpu::Device,
        renderer: &Renderer,
        format: wgpu::TextureFormat,
        exposure: f32,
        gamma: f32,
    ) -> Result<Display> {
        // The view binds the whole film at once.
        let (w, h) = renderer.film_size();
        crate::accumulate::check_binding(
            "live view of the accumulation",
            renderer.film_bytes(),
            &device.limits(),
            &format!("{w}x{h} pixels; `caustica render --preview` shows the progress of larger films"),
        )?;
        let features = Features::default();
        let source =
            specialise::compose_kernel(Kernel::Display, &features, &SceneCode::default()).map_err(Error::Gpu)?;
        specialise::validate(&source).map_err(Error::Gpu)?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("display"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let layout = bindings::layout(device, Kernel::Display, features.bindings(Kernel::Display));
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("display"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("display"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("display_vertex"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("display_fragment"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        });
        let (width, height) = renderer.film_size();
        let view = GpuView {
            film_width: width,
            film_height: height,
            target_width: width,
            target_height: height,
            exposure,
            inv_gamma: 1.0 / gamma,
            srgb_target: u32::from(format.is_srgb()),
            _pad0: 0,
        };
        let view_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(bindings::VIEW.name),
            contents: bytemuck::bytes_of(&view),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let bind_group = Self::bind(device, &layout, renderer, &view_buffer);
        Ok(Display {
            pipeline,
            layout,
            bind_group,
            view_buffer,
            view,
        })
    }

    fn bind(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        renderer: &Renderer,
        view_buffer: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("display"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: bindings::ACCUM.number,
                    resource: renderer.accum_buffer().as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: bindings::VIEW.number,
                    resource: view_buffer.as_entire_binding(),
                },
            ],
        })
    }

    /// Binds another renderer's film (same size), e.g. after a camera move
    /// rebuilt it.
    pub fn rebind(&mut self, device: &wgpu::Device, renderer: &Renderer) {
        self.bind_group = Self::bind(device, &self.layout, renderer, &self.view_buffer);
    }

    pub fn exposure(&self) -> f32 {
        self.view.exposure
    }

    /// Sets the exposure and the target's size (the film is scaled to it).
    pub fn set_view(&mut self, queue: &wgpu::Queue, exposure: f32, target: (u32, u32)) {
        self.view.exposure = exposure;
        self.view.target_width = target.0.max(1);
        self.view.target_height = target.1.max(1);
        queue.write_buffer(&self.view_buffer, 0, bytemuck::bytes_of(&self.view));
    }

    /// Records the draw of the film into `target` (cleared first).
    pub fn draw(&self, encoder: &mut wgpu::CommandEncoder, target: &wgpu::TextureView) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("display"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// Draws the film as a `width`x`height` target of `display`'s format
/// (an 8-bit RGBA format) offscreen and reads it back, rows from the top,
/// 4 bytes a pixel: what a window of that size shows, for tests.
pub fn snapshot(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    display: &mut Display,
    format: wgpu::TextureFormat,
    (width, height): (u32, u32),
) -> Result<Vec<u8>> {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("snapshot"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    display.set_view(queue, display.exposure(), (width, height));
    // Rows of a texture copy are padded to 256 bytes.
    let row = (width * 4).div_ceil(256) * 256;
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("snapshot readback"),
        size: u64::from(row) * u64::from(height),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("snapshot"),
    });
    display.draw(&mut encoder, &texture.create_view(&Default::default()));
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        texture.size(),
    );
    queue.submit([encoder.finish()]);
    crate::accumulate::map_and_wait(device, &staging)?;
    let pixels = {
        let view = staging.get_mapped_range(..).map_err(|e| Error::Gpu(e.to_string()))?;
        view.chunks_exact(row as usize)
            .flat_map(|r| r[..(width * 4) as usize].to_vec())
            .collect()
    };
    staging.unmap();
    Ok(pixels)
}
