//! Accumulate: the trace pipeline for one scene and its progressive
//! accumulation buffer. Each [`Renderer::accumulate`] call is one dispatch
//! that adds `k` samples to every pixel's running f32 means (one per half
//! stream, with u32 counts); the film is read back whenever the caller wants
//! an image.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use wgpu::util::DeviceExt;

use crate::error::{Error, Result};
use crate::film::Accumulation;
use crate::flatten::{self, Flattened};
use crate::gpu::bindings::{self, Access, Binding, Kernel};
use crate::gpu::constants::{TEXEL_ROW, WORKGROUP_X, WORKGROUP_Y};
use crate::gpu::split::{self, Windows};
use crate::gpu::{GpuAccumRecord, GpuFrame, GpuMaterial, GpuStats};
use crate::scene::{CameraBasis, Scene};
use crate::specialise::{self, Features, SceneCode};
use crate::state::{SampleRange, State};

/// Why an adaptive render neither resumes nor renders a range of its own.
const ADAPTIVE_ONE_RANGE: &str =
    "adaptive sampling renders each tile a count of its own: its renders neither resume a state nor render ranges to merge";

/// Bytes per pixel of the accumulation buffer: two `AccumRecord`s (even-
/// and odd-indexed samples).
const ACCUM_TEXEL: u64 = 2 * std::mem::size_of::<GpuAccumRecord>() as u64;

/// A scene uploaded to a device, ready to accumulate samples.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::ComputePipeline,
    /// The film in bands of rows, each with its bind group (its slices of
    /// `accum` and `progress`); one band when the film fits one binding.
    bands: Vec<Band>,
    frame_buffer: wgpu::Buffer,
    /// The film's accumulation and progress, in parts of whole bands (one
    /// part unless the film passes the device's buffer size).
    film: Vec<FilmPart>,
    stats_buffer: wgpu::Buffer,
    /// Where each dispatch's counters are copied for reading, reused.
    stats_staging: wgpu::Buffer,
    scene: Scene,
    basis: CameraBasis,
    /// The samples accumulated are indices first..next of the scene's seed.
    first: u32,
    next: u32,
    /// The scene's kernel, constants and buffers, hashed (the camera is
    /// added in [`Renderer::fingerprint`]).
    content_hash: [u8; 32],
    /// Counters summed over the dispatches so far.
    totals: Totals,
    /// Most samples per pixel one dispatch may add on this device (see
    /// [`Renderer::max_samples_per_dispatch`]).
    dispatch_cap: u32,
    /// Rows per dispatch (a band is rendered in slices of this many), sized
    /// from the last dispatch's rate so none runs past `dispatch_limit`.
    slice_rows: u32,
    dispatch_limit: Duration,
    /// Adaptive sampling's tile rates (src/adaptive.rs), when the scene
    /// asks for it.
    adaptive: Option<AdaptiveRates>,
}

/// The tiles' schedule, on the host and the device, and when it is next
/// set.
struct AdaptiveRates {
    buffer: wgpu::Buffer,
    schedule: crate::adaptive::Schedule,
    /// The samples per pixel (the film's mean) at which the next round
    /// starts.
    update_at: u32,
}

/// How a render is split over bindings and buffers: the film in bands of
/// rows whose accumulation slice holds at most `band_bytes` (one dispatch
/// and one binding each), in buffers of at most `part_bytes` holding whole
/// bands; the scene's triangles, nodes and shading records in textures
/// (windows) of at most `scene_binding_bytes` ([`crate::gpu::split`]). Each
/// figure is capped at the device's limit. With `scene_code` off, a small scene's
/// primitives are read from their buffers (a BVH or a list) instead of
/// compiled into the shader (src/specialise/scene_code.rs): the same hits,
/// so tests compare the two.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Split {
    pub band_bytes: u64,
    pub part_bytes: u64,
    pub scene_binding_bytes: u64,
    pub scene_code: bool,
}

impl Split {
    /// The largest the device allows.
    pub fn device(limits: &wgpu::Limits) -> Split {
        Split {
            band_bytes: limits.max_storage_buffer_binding_size,
            part_bytes: limits.max_buffer_size,
            // The largest texture the device allows ([`SceneBuffers::new`]).
            scene_binding_bytes: u64::MAX,
            scene_code: true,
        }
    }
}

/// Rows `row_start .. row_start + rows` of the film in buffers of their own:
/// per pixel two `AccumRecord`s and the index of its next sample (see
/// trace.wgsl).
struct FilmPart {
    row_start: u32,
    rows: u32,
    accum: wgpu::Buffer,
    progress: wgpu::Buffer,
}

/// Rows `row_start .. row_start + rows` of the film and the bind group that
/// binds their slices of their part's accumulation and progress buffers.
struct Band {
    row_start: u32,
    rows: u32,
    bind_group: wgpu::BindGroup,
}

/// Pixels of the very first dispatch, before any rate is known: at the
/// slowest rate measured on lavapipe (the four-dragon scene, 0.07
/// Msamples/s) one sample each takes 0.23 s, under the pacer's 0.25 s.
pub const FIRST_DISPATCH_PIXELS: u32 = 16384;

/// Rows of the first dispatch of a film `width` wide: whole workgroup rows
/// of about [`FIRST_DISPATCH_PIXELS`], at least one.
fn first_slice_rows(width: u32) -> u32 {
    (FIRST_DISPATCH_PIXELS / width.max(1) / WORKGROUP_Y * WORKGROUP_Y).max(WORKGROUP_Y)
}

/// Rows per band for a film `width` wide when one binding may hold
/// `binding_bytes`: all of them if they fit, else the most that fit, a
/// multiple of 64 so each band's byte offset (a multiple of 64·width·4 in
/// `progress`, 64·width·32 in `accum`) meets any offset alignment up to 256.
pub fn band_rows(width: u32, height: u32, binding_bytes: u64) -> u32 {
    let per_row = u64::from(width) * ACCUM_TEXEL;
    let fit = (binding_bytes / per_row).min(u64::from(height)) as u32;
    if fit >= height {
        height
    } else {
        (fit / 64 * 64).max(64).min(height)
    }
}

/// The per-dispatch `Stats` summed on the host (u64: no counter wraps).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Totals {
    nonfinite: u64,
    truncated: u64,
    skipped: u64,
}

/// What one [`Renderer::accumulate`] call did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DispatchReport {
    /// Dispatches it took: one per slice of rows, plus catch-ups.
    pub dispatches: u32,
    /// Of those, the catch-ups: dispatches rendering again samples the
    /// device's loop limit cut short.
    pub catch_ups: u32,
    /// Samples the device's loop limit cut short (rendered again).
    pub truncated: u64,
    /// The longest single dispatch (submission to results back).
    pub longest_dispatch: Duration,
}

/// First samples-per-dispatch cap on a CPU device (lavapipe), whose loop
/// limit cuts long dispatches short: at 64, fig7 and the Cornell box run
/// uncut; scenes with longer paths lower it as they go.
pub const CPU_DISPATCH_CAP: u32 = 64;
/// The cap on other devices, which have no loop limit; the dispatch's
/// target duration is what bounds k there.
pub const GPU_DISPATCH_CAP: u32 = 4096;

impl Renderer {
    /// Specialises the shader for `scene`, uploads its buffers and zeroes the
    /// accumulation. Fails with [`Error::DeviceLimit`] when a buffer exceeds
    /// the device's storage binding size or the scene's arrays its textures.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> Result<Self> {
        Self::with_flattened(device, queue, scene, &flatten::flatten(scene))
    }

    /// As [`Renderer::new`], for a scene already flattened (BVHs built).
    pub fn with_flattened(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene, flat: &Flattened) -> Result<Self> {
        Self::with_split(device, queue, scene, flat, Split::device(&device.limits()))
    }

    /// As [`Renderer::with_flattened`], split as `split` says: the image is
    /// the same however it is split (tests force small bands, parts and
    /// windows).
    pub fn with_split(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        scene: &Scene,
        flat: &Flattened,
        split: Split,
    ) -> Result<Self> {
        let (width, height) = (scene.film.width, scene.film.height);
        let limits = device.limits();
        let accum_size = u64::from(width) * u64::from(height) * ACCUM_TEXEL;
        let band_bytes = split.band_bytes.min(limits.max_storage_buffer_binding_size);
        let part_bytes = split.part_bytes.min(limits.max_buffer_size);
        let rows_per_band = band_rows(width, height, band_bytes);
        // Whole bands per buffer, as many as the device's buffer size holds.
        let row_bytes = u64::from(width) * ACCUM_TEXEL;
        let bands_per_part = (part_bytes / (row_bytes * u64::from(rows_per_band))).max(1) as u32;
        let rows_per_part = rows_per_band.saturating_mul(bands_per_part);
        // Running out of device memory while the buffers are made is
        // reported as what was asked for, not as a device error later.
        let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut buffers = SceneBuffers::new(device, queue, flat, split.scene_binding_bytes)?;
        let mut features = buffers.features(Features::of(scene));
        if !split.scene_code {
            features = features.without_scene_code();
        }
        buffers.retain_declared(Kernel::Trace, &features);
        let code = SceneCode::of(&features, flat);
        let mut constants = specialise::overrides(scene, flat);
        constants.extend(buffers.overrides());
        let kernel_source = specialise::compose_kernel(Kernel::Trace, &features, &code).map_err(Error::Gpu)?;
        let kernel = specialised_pipeline(device, Kernel::Trace, &features, &code, &constants)?;

        // Buffers: the frame is rewritten before every dispatch.
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(bindings::FRAME.name),
            size: std::mem::size_of::<GpuFrame>() as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let stats_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(bindings::STATS.name),
            contents: bytemuck::bytes_of(&GpuStats::default()),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        });
        let stats_staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("stats staging"),
            size: std::mem::size_of::<GpuStats>() as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        // Adaptive sampling: every tile at rate 1 until the first update.
        let adaptive = features.adaptive.then(|| {
            let schedule = crate::adaptive::Schedule::uniform(width, height);
            AdaptiveRates {
                buffer: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(bindings::TILE_RATES.name),
                    contents: bytemuck::cast_slice(&schedule.tiles),
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                }),
                schedule,
                update_at: crate::adaptive::FIRST_UPDATE,
            }
        });
        let mut film = Vec::new();
        let mut row_start = 0;
        while row_start < height {
            let rows = rows_per_part.min(height - row_start);
            let pixels = u64::from(rows) * u64::from(width);
            film.push(FilmPart {
                row_start,
                rows,
                accum: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(bindings::ACCUM.name),
                    size: pixels * ACCUM_TEXEL,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                progress: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(bindings::PROGRESS.name),
                    size: pixels * 4,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
            });
            row_start += rows;
        }
        let mut bands = Vec::new();
        let mut row_start = 0;
        while row_start < height {
            let rows = rows_per_band.min(height - row_start);
            // The part holding this band, and the band's rows within it.
            let part = film
                .iter()
                .find(|p| row_start < p.row_start + p.rows)
                .expect("parts cover the film");
            let pixels = |r: u32| u64::from(r) * u64::from(width);
            fn slice(buffer: &wgpu::Buffer, offset: u64, size: u64) -> wgpu::BindingResource<'_> {
                wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset,
                    size: std::num::NonZeroU64::new(size),
                })
            }
            let (first, count) = (pixels(row_start - part.row_start), pixels(rows));
            let bind_group = kernel.bind_group(device, |b| match b.number {
                n if n == bindings::FRAME.number => Some(frame_buffer.as_entire_binding()),
                n if n == bindings::ACCUM.number => Some(slice(&part.accum, first * ACCUM_TEXEL, count * ACCUM_TEXEL)),
                n if n == bindings::STATS.number => Some(stats_buffer.as_entire_binding()),
                n if n == bindings::PROGRESS.number => Some(slice(&part.progress, first * 4, count * 4)),
                n if n == bindings::TILE_RATES.number => adaptive.as_ref().map(|a| a.buffer.as_entire_binding()),
                _ => buffers.get(b),
            })?;
            bands.push(Band {
                row_start,
                rows,
                bind_group,
            });
            row_start += rows;
        }
        let validation = pollster::block_on(scope.pop());
        if let Some(e) = pollster::block_on(oom.pop()) {
            let scene_bytes: usize = bindings::ALL
                .iter()
                .filter_map(|b| flat.contents(b))
                .map(|(b, _)| b.len())
                .sum();
            return Err(Error::DeviceLimit(format!(
                "out of device memory: the film needs {accum_size} bytes ({width}x{height} pixels) and the scene {scene_bytes} bytes of buffers ({e})"
            )));
        }
        if let Some(e) = validation {
            return Err(Error::Gpu(e.to_string()));
        }

        let basis = scene.camera.film_basis(&scene.film);
        Ok(Renderer {
            device: device.clone(),
            queue: queue.clone(),
            pipeline: kernel.pipeline,
            bands,
            frame_buffer,
            film,
            stats_buffer,
            stats_staging,
            basis,
            scene: scene.clone(),
            first: 0,
            next: 0,
            content_hash: content_hash(&kernel_source, &constants, flat),
            totals: Totals::default(),
            dispatch_cap: if device.adapter_info().device_type == wgpu::DeviceType::Cpu {
                CPU_DISPATCH_CAP
            } else {
                GPU_DISPATCH_CAP
            },
            slice_rows: first_slice_rows(width),
            dispatch_limit: crate::DISPATCH_TARGET,
            adaptive,
        })
    }

    /// Bounds how long one dispatch may run (the pacer's target; a GPU
    /// watchdog resets a device whose dispatch runs for seconds): a band is
    /// dispatched in slices of rows sized to it, from the first dispatch on.
    pub fn set_dispatch_limit(&mut self, limit: Duration) {
        self.dispatch_limit = limit;
    }

    /// Discards the accumulated samples: the next sample is sample 0 again.
    pub fn reset(&mut self) -> Result<()> {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("reset") });
        for part in &self.film {
            encoder.clear_buffer(&part.accum, 0, None);
            encoder.clear_buffer(&part.progress, 0, None);
        }
        self.queue.submit([encoder.finish()]);
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(e.to_string()))?;
        self.first = 0;
        self.next = 0;
        self.totals = Totals::default();
        if let Some(a) = &mut self.adaptive {
            a.schedule = crate::adaptive::Schedule::uniform(self.scene.film.width, self.scene.film.height);
            a.update_at = crate::adaptive::FIRST_UPDATE;
            write_in_chunks(&self.queue, &a.buffer, bytemuck::cast_slice(&a.schedule.tiles));
        }
        Ok(())
    }

    /// Starts an empty accumulation at sample index `first` (of the scene's
    /// seed), so renders of disjoint ranges on many machines merge into one
    /// ([`crate::state::merge`]). Call before the first dispatch.
    pub fn start_at(&mut self, first: u32) -> Result<()> {
        if self.samples() > 0 {
            return Err(Error::Gpu("start_at after samples were accumulated".into()));
        }
        if self.adaptive.is_some() && first > 0 {
            return Err(Error::Gpu(ADAPTIVE_ONE_RANGE.into()));
        }
        let width = self.scene.film.width as usize;
        for part in &self.film {
            let pixels = width * part.rows as usize;
            write_in_chunks(&self.queue, &part.progress, bytemuck::cast_slice(&vec![first; pixels]));
        }
        self.first = first;
        self.next = first;
        Ok(())
    }

    /// A hash of everything that decides the image but the seed and the
    /// sample range: the specialised kernel's source, its override
    /// constants, the camera and film, and every scene buffer (geometry,
    /// BVH, materials, lights, textures). States with equal fingerprints
    /// continue or merge with each other.
    pub fn fingerprint(&self) -> [u8; 32] {
        let mut h = blake3::Hasher::new();
        h.update(&self.content_hash);
        h.update(bytemuck::bytes_of(&frame_identity(&self.scene, &self.basis)));
        *h.finalize().as_bytes()
    }

    /// Moves the camera (the live preview's orbit and dolly) and discards
    /// the samples, which showed the old view.
    pub fn set_camera(&mut self, camera: crate::scene::Camera) -> Result<()> {
        self.scene.camera = camera;
        self.basis = camera.film_basis(&self.scene.film);
        self.reset()
    }

    /// The film's width and height in pixels.
    pub fn film_size(&self) -> (u32, u32) {
        (self.scene.film.width, self.scene.film.height)
    }

    /// How many bands of rows the film is rendered in (1 unless it passes
    /// one storage binding), and in how many buffers (1 unless it passes
    /// the device's buffer size).
    pub fn bands(&self) -> (usize, usize) {
        (self.bands.len(), self.film.len())
    }

    /// The accumulation buffer (per pixel the even and odd `AccumRecord`),
    /// for drawing it on the device ([`crate::display::Display`]); of the
    /// first rows only when the film is in several parts (see
    /// [`Renderer::film_bytes`]).
    pub fn accum_buffer(&self) -> &wgpu::Buffer {
        &self.film[0].accum
    }

    /// Bytes of the whole film's accumulation.
    pub fn film_bytes(&self) -> u64 {
        self.film.iter().map(|p| p.accum.size()).sum()
    }

    /// Continues the render saved in `state`: it must be of this scene and
    /// options (its [`Renderer::fingerprint`]) and hold one range of this
    /// scene's seed; the next dispatch adds the samples after it, as if this
    /// renderer had accumulated it. Refused with [`Error::State`]-style
    /// messages (the caller names the file) otherwise.
    pub fn resume(&mut self, state: &State) -> std::result::Result<(), String> {
        let acc = &state.acc;
        if self.adaptive.is_some() {
            return Err(ADAPTIVE_ONE_RANGE.into());
        }
        if state.fingerprint != self.fingerprint() {
            return Err(
                "was rendered from another scene or with other image options (size, camera, sampler, bounces, caustica version)"
                    .into(),
            );
        }
        let (w, h) = (self.scene.film.width, self.scene.film.height);
        let pixels = (w as usize) * (h as usize);
        if (acc.width, acc.height) != (w, h) || acc.even.len() != pixels || acc.odd.len() != pixels {
            return Err(format!("holds a {}x{} film, not {w}x{h}", acc.width, acc.height));
        }
        let range = match acc.ranges[..] {
            [r] if r.seed == self.scene.render.seed => r,
            [r] => return Err(format!("holds {r}: cannot go on with seed {}", self.scene.render.seed)),
            _ => {
                return Err(format!(
                    "holds {} sample ranges (a merge of parts): only a state of one range goes on",
                    acc.ranges.len()
                ))
            }
        };
        let records: Vec<GpuAccumRecord> = acc.even.iter().zip(&acc.odd).flat_map(|(e, o)| [*e, *o]).collect();
        let width = w as usize;
        for part in &self.film {
            let (a, b) = (
                part.row_start as usize * width,
                (part.row_start + part.rows) as usize * width,
            );
            write_in_chunks(&self.queue, &part.accum, bytemuck::cast_slice(&records[2 * a..2 * b]));
        }
        // Every pixel's next sample is the range's end. Queued writes land
        // before the next submission, the next dispatch.
        for part in &self.film {
            let progress = vec![range.end; width * part.rows as usize];
            write_in_chunks(&self.queue, &part.progress, bytemuck::cast_slice(&progress));
        }
        self.totals = Totals {
            nonfinite: acc.nonfinite,
            truncated: acc.truncated,
            skipped: acc.skipped,
        };
        self.first = range.first;
        self.next = range.end;
        Ok(())
    }

    /// Samples per pixel accumulated so far.
    pub fn samples(&self) -> u32 {
        self.next - self.first
    }

    /// The device it renders on.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The scene being rendered.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Most samples per pixel one dispatch should add on this device: a
    /// CPU device (lavapipe) starts at [`CPU_DISPATCH_CAP`] and halves it
    /// whenever its loop limit cuts a dispatch short; other devices get
    /// [`GPU_DISPATCH_CAP`].
    pub fn max_samples_per_dispatch(&self) -> u32 {
        self.dispatch_cap
    }

    /// Adds `k` samples per pixel; returns when the device is done, so the
    /// caller can time dispatches and stay responsive. Usually one dispatch:
    /// when the device's loop limit cuts samples short (lavapipe; see
    /// `loop_limit_reached` in shaders/lib/limit.wgsl), catch-up dispatches
    /// with half the per-pixel budget each time render them again until
    /// every pixel has all `k`, and the dispatch cap is halved for later
    /// calls. A sample cut short even when it runs alone is skipped and
    /// counted (not averaged in).
    pub fn accumulate(&mut self, k: u32) -> Result<DispatchReport> {
        let mut report = DispatchReport::default();
        if k == 0 {
            return Ok(report);
        }
        let total = self
            .next
            .checked_add(k)
            .ok_or_else(|| Error::Gpu("sample index would overflow u32".into()))?;
        self.update_tile_rates()?;
        // With adaptive sampling a tile adds up to its rate times k.
        let pixel_budget = match &self.adaptive {
            Some(a) => (f64::from(k) * f64::from(a.schedule.max_rate()) + 1.0).min(f64::from(u32::MAX)) as u32,
            None => k,
        };
        let width = self.scene.film.width;
        let mut slice_rows = self.slice_rows;
        let mut totals = self.totals;
        for band in &self.bands {
            let band_end = band.row_start + band.rows;
            let mut row = band.row_start;
            while row < band_end {
                let rows = slice_rows.min(band_end - row);
                let mut frame = flatten::frame(&self.scene, &self.basis, self.next, k);
                (frame.row_start, frame.binding_row_start) = (row, band.row_start);
                frame.pixel_budget = pixel_budget;
                frame.tile_row_stride = row_stride(rows.div_ceil(WORKGROUP_Y));
                let start = Instant::now();
                let first = self.dispatch_slice(&mut frame, band, rows, &mut report, &mut totals)?;
                // The next slice's rows: as many as the rate of this one's
                // first dispatch renders within the limit (at most 4x as
                // many, whole workgroup rows, at least one).
                let samples = f64::from(rows) * f64::from(width) * f64::from(first.min(k));
                let rate = samples / start.elapsed().as_secs_f64().max(1e-6);
                let fit = rate * self.dispatch_limit.as_secs_f64() / (f64::from(width) * f64::from(k));
                let fit =
                    (fit.min(f64::from(rows) * 4.0).min(f64::from(u32::MAX / 2)) as u32) / WORKGROUP_Y * WORKGROUP_Y;
                slice_rows = fit.max(WORKGROUP_Y);
                row += rows;
            }
        }
        (self.slice_rows, self.totals) = (slice_rows, totals);
        if report.truncated > 0 {
            self.dispatch_cap = (k / 2).clamp(1, self.dispatch_cap);
        }
        self.next = total;
        Ok(report)
    }

    /// With adaptive sampling, how many samples per pixel the next dispatch
    /// may add before the tile rates are next set (the pacer stops there,
    /// so the rates change at the doublings); `None` without.
    pub fn samples_before_update(&self) -> Option<u32> {
        self.adaptive
            .as_ref()
            .map(|a| a.update_at.saturating_sub(self.next).max(1))
    }

    /// Sets the tile rates from the film when its samples per pixel have
    /// reached the next update (src/adaptive.rs).
    fn update_tile_rates(&mut self) -> Result<()> {
        match &self.adaptive {
            Some(a) if self.next >= a.update_at => {}
            _ => return Ok(()),
        }
        let shares = crate::adaptive::tile_shares(&self.read_back()?);
        let a = self.adaptive.as_mut().expect("checked above");
        while a.update_at <= self.next {
            a.update_at = a.update_at.saturating_mul(2);
        }
        a.schedule = a.schedule.next_round(&shares, self.next, a.update_at);
        write_in_chunks(&self.queue, &a.buffer, bytemuck::cast_slice(&a.schedule.tiles));
        Ok(())
    }

    /// Renders `rows` rows from `frame.row_start` of `band` to the end of
    /// the frame's range: one dispatch, then catch-ups while the device's
    /// loop limit cuts samples short (see [`Renderer::accumulate`]).
    /// Returns the first dispatch's per-pixel budget.
    fn dispatch_slice(
        &self,
        frame: &mut GpuFrame,
        band: &Band,
        rows: u32,
        report: &mut DispatchReport,
        totals: &mut Totals,
    ) -> Result<u32> {
        let first = frame.pixel_budget;
        let mut catching_up = false;
        loop {
            let start = Instant::now();
            let stats = self.dispatch(frame, band, rows)?;
            report.longest_dispatch = report.longest_dispatch.max(start.elapsed());
            report.catch_ups += u32::from(catching_up);
            catching_up = true;
            report.dispatches += 1;
            report.truncated += u64::from(stats.truncated);
            totals.nonfinite += u64::from(stats.nonfinite);
            totals.truncated += u64::from(stats.truncated);
            totals.skipped += u64::from(stats.skipped);
            if stats.unfinished == 0 {
                break;
            }
            frame.skip_stalled = 0;
            if stats.truncated > 0 {
                if frame.pixel_budget == 1 {
                    // Even one sample per pixel is cut: skip those samples.
                    frame.skip_stalled = 1;
                }
                frame.pixel_budget = (frame.pixel_budget / 2).max(1);
            }
        }
        Ok(first)
    }

    /// One dispatch of the trace kernel over `rows` rows of `band` from
    /// `frame.row_start`; returns its counters.
    fn dispatch(&self, frame: &GpuFrame, band: &Band, rows: u32) -> Result<GpuStats> {
        self.queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(frame));
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("accumulate"),
        });
        // The counters are per dispatch (summed on the host in u64).
        encoder.clear_buffer(&self.stats_buffer, 0, None);
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("trace"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &band.bind_group, &[]);
            pass.dispatch_workgroups(
                self.scene.film.width.div_ceil(WORKGROUP_X),
                rows.div_ceil(WORKGROUP_Y),
                1,
            );
        }
        // The counters travel back with the dispatch: one submission and
        // one wait per dispatch.
        encoder.copy_buffer_to_buffer(&self.stats_buffer, 0, &self.stats_staging, 0, None);
        self.queue.submit([encoder.finish()]);
        map_and_wait(&self.device, &self.stats_staging)?;
        let stats = {
            let view = self
                .stats_staging
                .get_mapped_range(..)
                .map_err(|e| Error::Gpu(e.to_string()))?;
            *bytemuck::from_bytes::<GpuStats>(&view)
        };
        self.stats_staging.unmap();
        Ok(stats)
    }

    /// Copies the accumulation and counters back to the host.
    pub fn read_back(&self) -> Result<Accumulation> {
        // Straight into the two half streams, chunk by chunk.
        let pixels = (self.scene.film.width as usize) * (self.scene.film.height as usize);
        let (mut even, mut odd) = (Vec::with_capacity(pixels), Vec::with_capacity(pixels));
        for part in &self.film {
            read_buffer_chunks(
                &self.device,
                &self.queue,
                &part.accum,
                |records: &[GpuAccumRecord]| {
                    for r in records.chunks_exact(2) {
                        even.push(r[0]);
                        odd.push(r[1]);
                    }
                },
            )?;
        }
        Ok(Accumulation {
            width: self.scene.film.width,
            height: self.scene.film.height,
            even,
            odd,
            samples: self.samples(),
            ranges: vec![SampleRange {
                seed: self.scene.render.seed,
                first: self.first,
                end: self.next,
            }],
            nonfinite: self.totals.nonfinite,
            truncated: self.totals.truncated,
            skipped: self.totals.skipped,
        })
    }
}

/// A stride prime to `rows` near 0.618 of it (the golden ratio's Weyl
/// sequence, whose every run of consecutive multiples spreads evenly over
/// 0..rows): the dispatch's workgroup rows are taken in that order (see
/// `tile_row_stride` in shaders/lib/types.wgsl).
fn row_stride(rows: u32) -> u32 {
    fn gcd(a: u32, b: u32) -> u32 {
        if b == 0 {
            a
        } else {
            gcd(b, a % b)
        }
    }
    let mut stride = ((f64::from(rows) * 0.618_034) as u32).max(1);
    while gcd(stride, rows) != 1 {
        stride += 1;
    }
    stride
}

/// The Frame with what varies between renders of one image zeroed: the
/// seed and the sample fields.
fn frame_identity(scene: &Scene, basis: &CameraBasis) -> GpuFrame {
    GpuFrame {
        seed: 0,
        ..flatten::frame(scene, basis, 0, 0)
    }
}

/// The part of [`Renderer::fingerprint`] fixed at creation.
fn content_hash(source: &str, constants: &[(&str, f64)], flat: &Flattened) -> [u8; 32] {
    let mut h = blake3::Hasher::new();
    h.update(b"caustica fingerprint 1\0");
    h.update(source.as_bytes());
    for (name, value) in constants {
        h.update(name.as_bytes());
        h.update(&value.to_le_bytes());
    }
    for b in bindings::ALL {
        if let Some((bytes, _)) = flat.contents(b) {
            h.update(&b.number.to_le_bytes());
            h.update(&(bytes.len() as u64).to_le_bytes());
            h.update(bytes);
        }
    }
    *h.finalize().as_bytes()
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
    /// (or range of one) found by `buffer`.
    pub fn bind_group<'a>(
        &self,
        device: &wgpu::Device,
        resource: impl Fn(&Binding) -> Option<wgpu::BindingResource<'a>>,
    ) -> Result<wgpu::BindGroup> {
        let entries = self
            .features
            .bindings(self.kernel)
            .map(|b| {
                let resource = resource(b)
                    .ok_or_else(|| Error::Gpu(format!("no buffer for binding {} `{}`", b.number, b.name)))?;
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
    code: &SceneCode,
    constants: &[(&str, f64)],
) -> Result<SpecialisedKernel> {
    let source = specialise::compose_kernel(kernel, features, code).map_err(Error::Gpu)?;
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
    let mut data: Vec<T> = Vec::with_capacity((source.size() as usize) / std::mem::size_of::<T>().max(1));
    read_buffer_chunks(device, queue, source, |chunk: &[T]| data.extend_from_slice(chunk))?;
    Ok(data)
}

/// Copies `source` back to the host in chunks of READ_CHUNK bytes through
/// one staging buffer, handing each to `f` in order: a film of gigabytes
/// needs no staging buffer, mapping or host copy as large as itself.
pub(crate) fn read_buffer_chunks<T: bytemuck::Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    source: &wgpu::Buffer,
    mut f: impl FnMut(&[T]),
) -> Result<()> {
    let size = source.size();
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: size.min(READ_CHUNK),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut offset = 0;
    while offset < size {
        let n = (size - offset).min(READ_CHUNK);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
        encoder.copy_buffer_to_buffer(source, offset, &staging, 0, n);
        queue.submit([encoder.finish()]);
        map_and_wait(device, &staging)?;
        {
            let view = staging.get_mapped_range(..n).map_err(|e| Error::Gpu(e.to_string()))?;
            f(bytemuck::cast_slice::<u8, T>(&view));
        }
        staging.unmap();
        offset += n;
    }
    Ok(())
}

/// Bytes per read-back chunk: a multiple of every record size read back
/// (an even/odd pair of `AccumRecord`s is 32 bytes).
const READ_CHUNK: u64 = 128 << 20;

/// Writes `data` into `buffer` from offset 0 in chunks (a single
/// write_buffer of gigabytes would stage all of it at once).
pub(crate) fn write_in_chunks(queue: &wgpu::Queue, buffer: &wgpu::Buffer, data: &[u8]) {
    const CHUNK: usize = 64 << 20;
    for (i, chunk) in data.chunks(CHUNK).enumerate() {
        queue.write_buffer(buffer, (i * CHUNK) as u64, chunk);
    }
}

/// Maps a MAP_READ buffer whose copy was submitted, waiting for the device.
/// A buffer that cannot be mapped after its copy was submitted means the
/// device no longer answers: lost or reset.
pub(crate) fn map_and_wait(device: &wgpu::Device, buffer: &wgpu::Buffer) -> Result<()> {
    let lost = |e: String| {
        Error::Gpu(format!(
            "the device stopped answering: it was lost or reset (a driver crash or reset, a watchdog, a removed GPU) ({e})"
        ))
    };
    let (tx, rx) = mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| lost(e.to_string()))?;
    rx.recv()
        .map_err(|e| lost(e.to_string()))?
        .map_err(|e| lost(e.to_string()))
}

/// The flattened scene's storage buffers and textures, one per scene
/// binding of the binding table (the split arrays' windows one texture
/// each); absent when the scene has none of it.
pub struct SceneBuffers {
    buffers: Vec<(u32, wgpu::Buffer)>,
    /// The split arrays' windows by binding number.
    textures: Vec<(u32, wgpu::TextureView)>,
    /// How the triangles, nodes and shading records are bound
    /// ([`split::ARRAYS`] order).
    windows: [Windows; 3],
    /// The record arrays' lengths by binding number.
    counts: Vec<(u32, u32)>,
}

impl SceneBuffers {
    /// Uploads the buffers, first checking each against the device's
    /// limits (a clear error instead of a wgpu panic). Triangles, nodes and
    /// shading records go into textures of at most `max_binding` bytes (and
    /// the device's largest), windows of the array past one
    /// ([`crate::gpu::split`]).
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, flat: &Flattened, max_binding: u64) -> Result<Self> {
        // The trace kernel always declares the material array; a scene
        // without objects still binds one (unused) record since bindings
        // can't be empty.
        let fallback = [GpuMaterial::default()];
        // Likewise the tables of a rough scene without a rough plastic.
        let no_tables = [0.0f32];
        let limits = device.limits();
        let max_texture = max_binding.min(split::texture_bytes(limits.max_texture_dimension_2d));
        let mut buffers = Vec::new();
        let mut textures = Vec::new();
        let mut windows = [Windows { count: 1, shift: 31 }; 3];
        let mut counts = Vec::new();
        for binding in bindings::ALL {
            let Some((mut bytes, mut count)) = flat.contents(binding) else {
                continue;
            };
            if bytes.is_empty() && binding.number == bindings::MATERIALS.number {
                (bytes, count) = (bytemuck::cast_slice(&fallback), 1);
            }
            if bytes.is_empty() && binding.number == bindings::TABLES.number {
                (bytes, count) = (bytemuck::cast_slice(&no_tables), 1);
            }
            if bytes.is_empty() {
                continue;
            }
            let what = binding.name;
            if let Some((a, k)) = split::window_of(binding) {
                if k > 0 {
                    continue;
                }
                let record = bytes.len() / count;
                let w = Windows::of(count as u64, record as u64, max_texture, 1);
                if w.count > split::MAX_WINDOWS {
                    return Err(Error::DeviceLimit(format!(
                        "the `{what}` array needs {} bytes ({count} records): more than {} textures of {max_texture} bytes (this device's largest, or the binding cap) hold",
                        bytes.len(),
                        split::MAX_WINDOWS,
                    )));
                }
                let array = &split::ARRAYS[a];
                for (k, chunk) in bytes.chunks(w.records() as usize * record).enumerate() {
                    let binding = if k == 0 { &array.first } else { &array.rest[k - 1] };
                    textures.push((binding.number, texel_texture(device, queue, binding.name, chunk)));
                }
                windows[a] = w;
                continue;
            }
            if binding.access == Access::Texels {
                // A record array in one texture.
                if bytes.len() as u64 > split::texture_bytes(limits.max_texture_dimension_2d) {
                    return Err(Error::DeviceLimit(format!(
                        "the `{what}` array needs {} bytes ({count} records), more than one texture of this device holds",
                        bytes.len()
                    )));
                }
                textures.push((binding.number, texel_texture(device, queue, what, bytes)));
                counts.push((binding.number, count as u32));
                continue;
            }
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
        if textures.len() as u32 > limits.max_storage_textures_per_shader_stage {
            return Err(Error::DeviceLimit(format!(
                "the scene's arrays need {} storage textures, more than this device binds in one shader stage ({})",
                textures.len(),
                limits.max_storage_textures_per_shader_stage
            )));
        }
        Ok(SceneBuffers {
            buffers,
            textures,
            windows,
            counts,
        })
    }

    /// The buffer or texture bound at `binding`, if the scene has it.
    pub fn get(&self, binding: &Binding) -> Option<wgpu::BindingResource<'_>> {
        if let Some((_, view)) = self.textures.iter().find(|(n, _)| *n == binding.number) {
            return Some(wgpu::BindingResource::TextureView(view));
        }
        self.buffers
            .iter()
            .find(|(n, _)| *n == binding.number)
            .map(|(_, b)| b.as_entire_binding())
    }

    /// Drops the buffers `kernel` does not declare in a scene of
    /// `features`: those of records the scene's shader holds as literals
    /// (src/specialise/scene_code.rs), which would keep device memory for
    /// nothing.
    pub fn retain_declared(&mut self, kernel: Kernel, features: &Features) {
        let declared: Vec<u32> = features.bindings(kernel).map(|b| b.number).collect();
        self.buffers.retain(|(number, _)| declared.contains(number));
        self.textures.retain(|(number, _)| declared.contains(number));
    }

    /// `features` with the windows these buffers are bound in.
    pub fn features(&self, features: Features) -> Features {
        Features {
            windows: self.windows.map(|w| w.count as u8),
            ..features
        }
    }

    /// The override constants giving the shader each split array's
    /// window size.
    pub fn overrides(&self) -> Vec<(&'static str, f64)> {
        split::ARRAYS
            .iter()
            .zip(&self.windows)
            .map(|(a, w)| (a.shift_constant, f64::from(w.shift)))
            .chain([
                ("LIGHT_COUNT", f64::from(self.count(&bindings::LIGHTS))),
                ("EMITTER_COUNT", f64::from(self.count(&bindings::EMITTERS))),
            ])
            .collect()
    }

    /// The records of a record array (0 when the scene has none).
    fn count(&self, binding: &Binding) -> u32 {
        self.counts
            .iter()
            .find(|(n, _)| *n == binding.number)
            .map_or(0, |&(_, c)| c)
    }
}

/// An `rgba32uint` texture holding `bytes` in rows of [`TEXEL_ROW`]
/// 16-byte texels, the last row partly filled; a word array that ends
/// inside a texel has that texel's rest zeroed.
fn texel_texture(device: &wgpu::Device, queue: &wgpu::Queue, label: &str, bytes: &[u8]) -> wgpu::TextureView {
    let texels = bytes.len().div_ceil(16) as u32;
    let rows = texels.div_ceil(TEXEL_ROW);
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: texels.min(TEXEL_ROW),
            height: rows,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Uint,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    // The full rows in one copy, then the rest of the last.
    let full = texels / TEXEL_ROW;
    let row_bytes = TEXEL_ROW as usize * 16;
    let write = |y: u32, width: u32, height: u32, data: &[u8]| {
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d { x: 0, y, z: 0 },
                aspect: wgpu::TextureAspect::All,
            },
            data,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(width * 16),
                rows_per_image: None,
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
    };
    if full > 0 {
        write(0, TEXEL_ROW, full, &bytes[..full as usize * row_bytes]);
    }
    if !texels.is_multiple_of(TEXEL_ROW) {
        // The last row, its final texel padded when the bytes end inside it.
        let mut last = bytes[full as usize * row_bytes..].to_vec();
        last.resize(last.len().next_multiple_of(16), 0);
        write(full, texels % TEXEL_ROW, 1, &last);
    }
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}

/// Fails clearly when one storage binding would exceed the device's limit.
pub(crate) fn check_binding(what: &str, size: u64, limits: &wgpu::Limits, detail: &str) -> Result<()> {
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
