//! The live preview (`caustica preview SCENE`, cargo feature `window`): a
//! winit window whose wgpu surface shares the render device, so every
//! dispatch's accumulation is drawn on the device ([`crate::display`])
//! with no read-back. Dispatches are paced to ~100 ms so input stays
//! responsive; the title shows spp, samples/s and the estimated relMSE.
//!
//! Keys: S saves PNG (as shown) + EXR (linear), R restarts, E cycles the
//! exposure, Esc or closing the window quits. Dragging with the left button
//! orbits the camera about `look_at`, the wheel dollies towards it; both
//! restart the accumulation.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Quat, Vec3};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

use crate::display::Display;
use crate::error::{Error, Result};
use crate::scene::{Camera, Scene};
use crate::{metrics, Pacer, Renderer};

/// Dispatch target in the window: short enough that a key or a drag is
/// answered within a frame or two.
pub const PREVIEW_DISPATCH_TARGET: Duration = Duration::from_millis(100);
/// Exposure factors E cycles through, times the scene's exposure.
const EXPOSURE_STOPS: [f32; 7] = [1.0, 2.0, 4.0, 8.0, 0.125, 0.25, 0.5];
/// Radians of orbit per pixel dragged.
const ORBIT_PER_PIXEL: f32 = 0.008;
/// Closest the orbit comes to the up axis (radians), so the camera never
/// looks along `up` (a degenerate basis).
const POLE_MARGIN: f32 = 0.02;

/// What the preview does besides showing the render.
#[derive(Clone, Debug)]
pub struct PreviewOptions {
    /// Stop accumulating at this many samples per pixel (`None`: until the
    /// window closes).
    pub spp: Option<u32>,
    /// S writes `<stem>.png` and `<stem>.exr`.
    pub save_stem: PathBuf,
    /// Once `spp` is reached, save (as S) and close: for scripts and tests.
    pub exit_when_done: bool,
}

/// What a preview session did.
#[derive(Clone, Debug, Default)]
pub struct PreviewSummary {
    /// Frames presented to the window.
    pub frames: u64,
    /// Samples per pixel at the end.
    pub spp: u32,
    /// Files S (or `exit_when_done`) wrote.
    pub saved: Vec<PathBuf>,
    /// The adapter's name.
    pub adapter: String,
}

/// Opens the window and runs until it closes.
pub fn run(scene: Scene, options: PreviewOptions) -> Result<PreviewSummary> {
    let event_loop = EventLoop::new().map_err(|e| {
        Error::Gpu(format!(
            "cannot open a window ({e}); is a display there (DISPLAY, or Xvfb)? `caustica render --preview FILE` shows progress without one"
        ))
    })?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        scene,
        options,
        live: None,
        error: None,
        summary: PreviewSummary::default(),
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| Error::Gpu(format!("window event loop: {e}")))?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(app.summary),
    }
}

struct App {
    scene: Scene,
    options: PreviewOptions,
    live: Option<Live>,
    error: Option<Error>,
    summary: PreviewSummary,
}

/// The window and everything drawn into it. Fields drop in order: the
/// surface before its window.
struct Live {
    surface: wgpu::Surface<'static>,
    window: Arc<Window>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: Renderer,
    display: Display,
    pacer: Pacer,
    /// When the current accumulation began (restarts reset it).
    started: Instant,
    last_title: Instant,
    last_estimate: Option<Instant>,
    estimate: Option<f64>,
    exposure_stop: usize,
    /// Where the cursor is, and whether the left button drags.
    cursor: (f64, f64),
    dragging: bool,
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: Error) {
        self.error = Some(e);
        event_loop.exit();
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<Live> {
        let (w, h) = (self.scene.film.width, self.scene.film.height);
        // A film bigger than a screen opens scaled down (the display keeps
        // its aspect); the window can be resized.
        let fit = (1600.0 / w as f64).min(1000.0 / h as f64).min(1.0);
        let size = PhysicalSize::new(
            ((w as f64 * fit).round() as u32).max(1),
            ((h as f64 * fit).round() as u32).max(1),
        );
        let window = Arc::new(
            event_loop
                .create_window(
                    Window::default_attributes()
                        .with_title("caustica preview")
                        .with_inner_size(size),
                )
                .map_err(|e| Error::Gpu(format!("cannot create a window: {e}")))?,
        );
        let instance = crate::device::create_instance();
        let surface = instance
            .create_surface(Arc::clone(&window))
            .map_err(|e| Error::Gpu(format!("cannot create a Vulkan surface for the window: {e}")))?;
        let (adapter, device, queue, info) = crate::device::open(&instance, Some(&surface))?;
        self.summary.adapter = info.name.clone();
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| Error::Gpu(format!("{} cannot present to this window", info.name)))?;
        // Prefer a plain 8-bit format (the display then writes the PNG's
        // bytes); an sRGB one works too (the display pre-decodes).
        let caps = surface.get_capabilities(&adapter);
        if let Some(f) = caps
            .formats
            .iter()
            .find(|f| !f.is_srgb() && f.target_pixel_byte_cost() == Some(4))
        {
            config.format = *f;
        }
        // Progressive frames need no vsync: the dispatch paces them.
        config.present_mode = wgpu::PresentMode::AutoNoVsync;
        surface.configure(&device, &config);
        let renderer = Renderer::new(&device, &queue, &self.scene)?;
        let mut display = Display::new(
            &device,
            &renderer,
            config.format,
            self.scene.film.exposure,
            self.scene.film.gamma,
        )?;
        display.set_view(&queue, self.scene.film.exposure, (config.width, config.height));
        Ok(Live {
            surface,
            window,
            config,
            device,
            queue,
            renderer,
            display,
            pacer: Pacer::with_target(PREVIEW_DISPATCH_TARGET),
            started: Instant::now(),
            last_title: Instant::now() - Duration::from_secs(1),
            last_estimate: None,
            estimate: None,
            exposure_stop: 0,
            cursor: (0.0, 0.0),
            dragging: false,
        })
    }

    /// Whether the accumulation still wants samples.
    fn accumulating(&self, live: &Live) -> bool {
        self.options.spp.is_none_or(|n| live.renderer.samples() < n)
    }

    /// S: the film as it stands, PNG with the exposure shown, EXR linear.
    fn save(&mut self) -> Result<()> {
        let live = self.live.as_ref().expect("window open");
        let image = live.renderer.read_back()?.image();
        let png = self.options.save_stem.with_extension("png");
        let exr = self.options.save_stem.with_extension("exr");
        image.save(&png, live.display.exposure(), self.scene.film.gamma)?;
        image.save(&exr, 1.0, 1.0)?;
        eprintln!(
            "caustica: saved {} and {} at {} spp",
            png.display(),
            exr.display(),
            live.renderer.samples()
        );
        self.summary.saved.extend([png, exr]);
        Ok(())
    }

    /// One frame: a dispatch (while accumulating), the draw, the present.
    fn frame(&mut self) -> Result<()> {
        let accumulating = self.live.as_ref().is_some_and(|l| self.accumulating(l));
        let limit = self.options.spp;
        let live = self.live.as_mut().expect("window open");
        if accumulating {
            let max = limit.map_or(u32::MAX, |n| n - live.renderer.samples());
            live.pacer.step(&mut live.renderer, max)?;
        }
        let texture = match live.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                live.surface.configure(&live.device, &live.config);
                return Ok(());
            }
            // Hidden or busy: skip this frame.
            _ => return Ok(()),
        };
        let view = texture.texture.create_view(&Default::default());
        let mut encoder = live
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("present") });
        live.display.draw(&mut encoder, &view);
        live.queue.submit([encoder.finish()]);
        live.window.pre_present_notify();
        live.queue.present(texture);
        self.summary.frames += 1;
        self.summary.spp = live.renderer.samples();
        // The estimate reads the film back: every 2 s at most, and once
        // more when the last sample is in, so the final title is exact.
        let spp = live.renderer.samples();
        let finished = accumulating && limit.is_some_and(|n| spp >= n);
        if spp >= crate::ESTIMATE_MIN_SPP
            && (finished || live.last_estimate.is_none_or(|t| t.elapsed() >= Duration::from_secs(2)))
        {
            live.estimate = metrics::estimated_rel_mse(&live.renderer.read_back()?);
            live.last_estimate = Some(Instant::now());
        }
        if finished || live.last_title.elapsed() >= Duration::from_millis(250) {
            live.last_title = Instant::now();
            let (w, h) = live.renderer.film_size();
            let rate = f64::from(spp) * f64::from(w) * f64::from(h) / live.started.elapsed().as_secs_f64().max(1e-9);
            live.window.set_title(&format!(
                "caustica — {spp} spp{}, {:.2} Msamples/s{}, exposure {} — S save, R restart, E exposure, drag orbit, wheel dolly",
                if finished || !accumulating { " (done)" } else { "" },
                rate / 1e6,
                live.estimate.map_or(String::new(), |e| format!(", est. relMSE {e:.2e}")),
                live.display.exposure()
            ));
        }
        Ok(())
    }

    /// Discards the samples (R, or a camera move).
    fn restart(live: &mut Live) -> Result<()> {
        live.renderer.reset()?;
        live.pacer.restart();
        live.started = Instant::now();
        live.estimate = None;
        live.last_estimate = None;
        Ok(())
    }

    /// Orbits by a drag of (dx, dy) pixels, or dollies by `wheel` steps.
    fn move_camera(live: &mut Live, drag: (f32, f32), wheel: f32) -> Result<()> {
        let Some(camera) = orbit(&live.renderer.scene().camera, drag, wheel) else {
            return Ok(());
        };
        live.renderer.set_camera(camera)?;
        live.pacer.restart();
        live.started = Instant::now();
        live.estimate = None;
        live.last_estimate = None;
        Ok(())
    }

    fn handle(&mut self, event_loop: &ActiveEventLoop, event: WindowEvent) -> Result<()> {
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                let live = self.live.as_mut().expect("window open");
                live.config.width = size.width.max(1);
                live.config.height = size.height.max(1);
                live.surface.configure(&live.device, &live.config);
                let exposure = live.display.exposure();
                live.display
                    .set_view(&live.queue, exposure, (live.config.width, live.config.height));
                live.window.request_redraw();
            }
            WindowEvent::KeyboardInput {
                event:
                    KeyEvent {
                        logical_key,
                        state: ElementState::Pressed,
                        repeat: false,
                        ..
                    },
                ..
            } => match logical_key.as_ref() {
                Key::Named(NamedKey::Escape) => event_loop.exit(),
                Key::Character(c) if c.eq_ignore_ascii_case("s") => self.save()?,
                Key::Character(c) if c.eq_ignore_ascii_case("r") => {
                    Self::restart(self.live.as_mut().expect("window open"))?;
                }
                Key::Character(c) if c.eq_ignore_ascii_case("e") => {
                    let base = self.scene.film.exposure;
                    let live = self.live.as_mut().expect("window open");
                    live.exposure_stop = (live.exposure_stop + 1) % EXPOSURE_STOPS.len();
                    let exposure = base * EXPOSURE_STOPS[live.exposure_stop];
                    live.display
                        .set_view(&live.queue, exposure, (live.config.width, live.config.height));
                    live.last_title = Instant::now() - Duration::from_secs(1);
                    live.window.request_redraw();
                }
                _ => {}
            },
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                self.live.as_mut().expect("window open").dragging = state == ElementState::Pressed;
            }
            WindowEvent::CursorMoved { position, .. } => {
                let live = self.live.as_mut().expect("window open");
                let (dx, dy) = (position.x - live.cursor.0, position.y - live.cursor.1);
                live.cursor = (position.x, position.y);
                if live.dragging && (dx != 0.0 || dy != 0.0) {
                    Self::move_camera(live, (dx as f32, dy as f32), 0.0)?;
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => (p.y / 40.0) as f32,
                };
                if steps != 0.0 {
                    Self::move_camera(self.live.as_mut().expect("window open"), (0.0, 0.0), steps)?;
                }
            }
            WindowEvent::RedrawRequested => {
                self.frame()?;
                let done = self.live.as_ref().is_some_and(|l| !self.accumulating(l));
                if done && self.options.exit_when_done {
                    self.save()?;
                    event_loop.exit();
                }
            }
            _ => {}
        }
        Ok(())
    }
}

/// The camera after a drag of (dx, dy) pixels and `wheel` dolly steps
/// about its `look_at`: yaw about the up axis, then pitch about the
/// camera's right axis (refused where it would cross the pole, so the view
/// never runs along `up`); each wheel step moves 10% of the way in.
/// `None` when nothing valid results.
pub fn orbit(camera: &Camera, drag: (f32, f32), wheel: f32) -> Option<Camera> {
    let up = camera.up.normalize();
    let mut offset = camera.position - camera.look_at;
    offset = Quat::from_axis_angle(up, -drag.0 * ORBIT_PER_PIXEL) * offset;
    let right = offset.cross(up).normalize_or_zero();
    if right != Vec3::ZERO {
        let pitched = Quat::from_axis_angle(right, -drag.1 * ORBIT_PER_PIXEL) * offset;
        let angle = pitched.normalize().dot(up).clamp(-1.0, 1.0).acos();
        if angle > POLE_MARGIN && angle < std::f32::consts::PI - POLE_MARGIN {
            offset = pitched;
        }
    }
    offset *= 0.9f32.powf(wheel);
    (offset.is_finite() && offset.length() >= 1e-4).then_some(Camera {
        position: camera.look_at + offset,
        ..*camera
    })
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.live.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(live) => self.live = Some(live),
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        if self.live.is_none() {
            return;
        }
        if let Err(e) = self.handle(event_loop, event) {
            self.fail(event_loop, e);
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if let Some(live) = &self.live {
            // Draw continuously while samples come in (or a final save is
            // due); then sleep until an event.
            if self.accumulating(live) || self.options.exit_when_done {
                event_loop.set_control_flow(ControlFlow::Poll);
                live.window.request_redraw();
            } else {
                event_loop.set_control_flow(ControlFlow::Wait);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera() -> Camera {
        Camera {
            position: Vec3::new(0.0, 1.0, 5.0),
            look_at: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::Y,
            vfov: 40.0,
            aperture: 0.0,
            focus_distance: 5.0,
        }
    }

    #[test]
    fn a_drag_orbits_at_constant_distance_and_the_wheel_dollies() {
        let c = camera();
        // 100 px right: a yaw of 0.8 rad about +y, same distance and height.
        let o = orbit(&c, (100.0, 0.0), 0.0).unwrap();
        assert_eq!(o.look_at, c.look_at);
        assert!(((o.position - o.look_at).length() - 5.0).abs() < 1e-5);
        assert!((o.position.y - 1.0).abs() < 1e-5);
        let yaw = (o.position.x).atan2(o.position.z);
        assert!((yaw.abs() - 0.8).abs() < 1e-5, "{yaw}");
        // Dragging up raises... or lowers the eye, at the same distance.
        let p = orbit(&c, (0.0, 50.0), 0.0).unwrap();
        assert!(((p.position - p.look_at).length() - 5.0).abs() < 1e-5);
        assert!((p.position.y - 1.0).abs() > 0.1);
        // Two wheel steps in: 0.81 of the distance.
        let d = orbit(&c, (0.0, 0.0), 2.0).unwrap();
        assert!(((d.position - d.look_at).length() - 4.05).abs() < 1e-5);
    }

    #[test]
    fn the_orbit_never_crosses_the_pole() {
        let mut c = camera();
        for _ in 0..100 {
            c = orbit(&c, (3.0, 40.0), 0.0).unwrap();
            let dir = (c.position - c.look_at).normalize();
            assert!(dir.dot(Vec3::Y).abs() < (POLE_MARGIN * 0.5).cos(), "{dir}");
            // The basis stays finite: the view never runs along up.
            let b = c.basis(1.0);
            assert!(b.right.is_finite() && b.up.is_finite() && b.forward.is_finite());
        }
    }
}
