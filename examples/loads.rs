//! How fast the device reads data whose address varies per lane, by the
//! kind of binding it comes from: the question behind every layout choice
//! of the traversal (BENCHMARKS.md, issue 9). Each invocation follows a
//! dependent chain of `STEPS` reads through random 16-byte records, as a BVH
//! walk does, from a storage buffer (one `vec4<u32>` or one `u32` a read)
//! or an `rgba32uint` texture (`textureLoad`), with the working set given;
//! beside them a private array (a traversal stack's memory: one store and
//! one load a step) and a 64 KiB uniform block, the most one may hold.
//!
//! `cargo run --release --example loads` (prints reads/s and words/s).

use std::time::Instant;

const SHADER: &str = r#"
@group(0) @binding(0) var<storage, read> words: array<vec4<u32>>;
@group(0) @binding(1) var texels: texture_2d<u32>;
@group(0) @binding(2) var<storage, read_write> sink: array<u32>;
@group(0) @binding(3) var<uniform> block: array<vec4<u32>, 4096>;
@group(0) @binding(4) var image: texture_storage_2d<rgba32uint, read>;

override MODE: u32 = 0u;
override STEPS: u32 = 64u;
override MASK: u32 = 1023u;
const WIDTH_SHIFT: u32 = 12u;
// A traversal stack's kind of memory: private, indexed per lane.
var<private> stack: array<u32, 64>;

fn fetch(i: u32) -> vec4<u32> {
    if MODE == 0u {
        return words[i];
    }
    if MODE == 1u {
        return textureLoad(texels, vec2<u32>(i & ((1u << WIDTH_SHIFT) - 1u), i >> WIDTH_SHIFT), 0);
    }
    if MODE == 4u {
        return block[i & 4095u];
    }
    if MODE == 5u {
        return textureLoad(image, vec2<u32>(i & ((1u << WIDTH_SHIFT) - 1u), i >> WIDTH_SHIFT));
    }
    // One word of the record.
    return vec4<u32>(words[i].x, 0u, 0u, 0u);
}

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    var i = (gid.x * 2654435761u) & MASK;
    var acc = 0u;
    if MODE == 3u {
        // One private store and one private load a step.
        for (var s = 0u; s < STEPS; s++) {
            stack[i & 63u] = acc + s;
            acc ^= stack[(i >> 6u) & 63u];
            i = (acc ^ (i * 1664525u + 1013904223u)) & MASK;
        }
        sink[gid.x] = acc;
        return;
    }
    for (var s = 0u; s < STEPS; s++) {
        let v = fetch(i);
        acc ^= v.x + v.y + v.z + v.w;
        i = (v.x ^ (i * 1664525u + 1013904223u)) & MASK;
    }
    sink[gid.x] = acc;
}
"#;

fn main() {
    let (device, queue, info) = caustica::device::create_device().expect("a Vulkan adapter");
    let limits = device.limits();
    println!(
        "{} ({:?}): 2D textures up to {} texels a side, {} sampled and {} storage textures per stage",
        info.name,
        info.device_type,
        limits.max_texture_dimension_2d,
        limits.max_sampled_textures_per_shader_stage,
        limits.max_storage_textures_per_shader_stage
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("loads"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let invocations: u32 = 1 << 18;
    let steps = 64u32;
    let sink = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("sink"),
        size: u64::from(invocations) * 4,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(invocations) * 4,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    for log_records in [12u32, 16, 20, 22] {
        let records = 1u32 << log_records;
        // Random words, xorshift-filled.
        let mut state = 0x9e37_79b9u32;
        let data: Vec<u32> = (0..records * 4)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                state
            })
            .collect();
        let buffer = wgpu::util::DeviceExt::create_buffer_init(
            &device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("words"),
                contents: bytemuck::cast_slice(&data),
                usage: wgpu::BufferUsages::STORAGE,
            },
        );
        // The first 64 KiB again as a uniform block (the first size only
        // compares all records; later ones wrap the index).
        let uniform = wgpu::util::DeviceExt::create_buffer_init(
            &device,
            &wgpu::util::BufferInitDescriptor {
                label: Some("block"),
                contents: bytemuck::cast_slice(&data[..(4096 * 4).min(data.len())]),
                usage: wgpu::BufferUsages::UNIFORM,
            },
        );
        let width = 1u32 << 12;
        let height = records.div_ceil(width);
        let size = wgpu::Extent3d {
            width: width.min(records),
            height,
            depth_or_array_layers: 1,
        };
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("texels"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Uint,
            usage: wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        queue.write_texture(
            texture.as_image_copy(),
            bytemuck::cast_slice(&data),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(size.width * 16),
                rows_per_image: None,
            },
            size,
        );
        let view = texture.create_view(&Default::default());
        // The vec4 reads' results, which the texture's must equal.
        let mut expected: Option<Vec<u32>> = None;
        for (mode, name, words) in [
            (0u32, "storage vec4", 4u32),
            (1, "texture rgba32uint", 4),
            (2, "storage u32", 1),
            (3, "private store+load", 2),
            (4, "uniform vec4 (64 KiB)", 4),
            (5, "storage texture read", 4),
        ] {
            let constants = [
                ("MODE", f64::from(mode)),
                ("STEPS", f64::from(steps)),
                ("MASK", f64::from(records - 1)),
            ];
            let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("loads"),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    zero_initialize_workgroup_memory: false,
                },
                cache: None,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("loads"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: buffer.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(&view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: sink.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: wgpu::BindingResource::TextureView(&view),
                    },
                ],
            });
            let mut times = Vec::new();
            for _ in 0..4 {
                let mut encoder = device.create_command_encoder(&Default::default());
                {
                    let mut pass = encoder.begin_compute_pass(&Default::default());
                    pass.set_pipeline(&pipeline);
                    pass.set_bind_group(0, &bind_group, &[]);
                    pass.dispatch_workgroups(invocations / 64, 1, 1);
                }
                let start = Instant::now();
                queue.submit([encoder.finish()]);
                device.poll(wgpu::PollType::wait_indefinitely()).expect("poll");
                times.push(start.elapsed().as_secs_f64());
            }
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.copy_buffer_to_buffer(&sink, 0, &readback, 0, None);
            queue.submit([encoder.finish()]);
            readback.slice(..).map_async(wgpu::MapMode::Read, |_| {});
            device.poll(wgpu::PollType::wait_indefinitely()).expect("poll");
            let got: Vec<u32> = bytemuck::cast_slice(&readback.slice(..).get_mapped_range().expect("mapped")).to_vec();
            readback.unmap();
            if mode == 0 {
                expected = Some(got);
            } else if mode == 1 {
                assert!(
                    expected.as_ref() == Some(&got),
                    "texture reads differ from storage reads"
                );
            }
            // The first run compiles lazily on some drivers: the best of the rest.
            let best = times[1..].iter().cloned().fold(f64::INFINITY, f64::min);
            let reads = f64::from(invocations) * f64::from(steps);
            println!(
                "{:>9} KiB  {:<20} {:8.1} M reads/s  {:8.1} M words/s",
                u64::from(records) * 16 / 1024,
                name,
                reads / best / 1e6,
                reads * f64::from(words) / best / 1e6
            );
        }
    }
}
