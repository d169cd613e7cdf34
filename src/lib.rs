//! caustica: a physically based path tracer whose rendering runs in WGSL
//! compute shaders through wgpu.
//!
//! The data flow, one module each:
//! [`scene`] (load + validate) → [`flatten`] (Pod buffers of [`gpu`]) →
//! [`specialise`] (WGSL for this scene) → [`accumulate`] (progressive
//! dispatches on a device) → [`film`] (tone map, PNG/EXR) and [`metrics`]
//! (relMSE with or without a reference).
//!
//! ```no_run
//! let scene = caustica::scene::load(std::path::Path::new("scenes/fig7.toml"))?;
//! let (device, queue, _) = caustica::device::create_device()?;
//! let mut renderer = caustica::Renderer::new(&device, &queue, &scene)?;
//! let acc = caustica::render(&mut renderer, scene.render.spp, |_, _| {})?;
//! acc.image().save("fig7.exr".as_ref(), scene.film.exposure, scene.film.gamma)?;
//! # Ok::<(), caustica::Error>(())
//! ```

pub mod accel;
pub mod accumulate;
pub mod adaptive;
pub mod device;
pub mod display;
pub mod error;
pub mod film;
pub mod flatten;
pub mod fuzzing;
pub mod gpu;
pub mod limits;
pub mod metrics;
pub mod microfacet;
pub mod plot;
#[cfg(feature = "window")]
pub mod preview;
pub mod probe;
pub mod progress;
pub mod raybench;
pub mod sample_test;
pub mod scene;
pub mod specialise;
pub mod state;

use std::time::{Duration, Instant};

pub use accumulate::{DispatchReport, Renderer};
pub use error::{Error, Result};
pub use film::{Accumulation, Image};
pub use scene::Scene;

/// Target wall time of one dispatch: long enough to amortise submission,
/// short enough for progress reports and cancellation to stay responsive.
pub const DISPATCH_TARGET: Duration = Duration::from_millis(250);
/// Accumulates until `spp` samples per pixel are in, sizing each dispatch
/// so it takes about [`DISPATCH_TARGET`]; `progress(done, total)` is called
/// after each dispatch. Returns the read-back accumulation.
pub fn render(renderer: &mut Renderer, spp: u32, mut progress: impl FnMut(u32, u32)) -> Result<Accumulation> {
    let mut pacer = Pacer::default();
    while renderer.samples() < spp {
        pacer.step(renderer, spp - renderer.samples())?;
        progress(renderer.samples(), spp);
    }
    renderer.read_back()
}

/// Sizes dispatches so each takes about [`DISPATCH_TARGET`].
#[derive(Clone, Debug)]
pub struct Pacer {
    k: u32,
    /// Device time spent in dispatches so far.
    pub busy: Duration,
    /// The duration each dispatch is sized to.
    target: Duration,
}

impl Default for Pacer {
    fn default() -> Self {
        Pacer::with_target(DISPATCH_TARGET)
    }
}

impl Pacer {
    /// A pacer that sizes dispatches to take about `target` (the live
    /// preview asks for 100 ms, to stay responsive).
    pub fn with_target(target: Duration) -> Self {
        Pacer {
            k: 1,
            busy: Duration::ZERO,
            target,
        }
    }

    /// Starts again from one sample per dispatch (after a restart).
    pub fn restart(&mut self) {
        self.k = 1;
    }

    /// One dispatch of at most `max` samples per pixel; returns how many.
    pub fn step(&mut self, renderer: &mut Renderer, max: u32) -> Result<u32> {
        let step = self
            .k
            .min(max)
            .min(renderer.max_samples_per_dispatch())
            .min(renderer.samples_before_update().unwrap_or(u32::MAX))
            .max(1);
        // No single dispatch past the target either: a film whose one
        // sample per pixel takes longer is dispatched in slices of rows.
        renderer.set_dispatch_limit(self.target);
        let start = Instant::now();
        renderer.accumulate(step)?;
        let took = start.elapsed();
        self.busy += took;
        let next = next_dispatch_size(step, took, self.target, renderer.max_samples_per_dispatch());
        // A step cut short only to stop at adaptive sampling's next round
        // says nothing against the size it was cut from.
        let cut = step < self.k && step < max && renderer.samples_before_update().is_some();
        self.k = if cut {
            next.max(self.k.min(renderer.max_samples_per_dispatch()))
        } else {
            next
        };
        Ok(step)
    }
}

/// When a progressive render stops: the first limit reached ends it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Budget {
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Wall-clock seconds of rendering.
    pub seconds: Option<f64>,
    /// Estimated relMSE (see [`metrics::estimated_rel_mse`]) to reach.
    pub target_rel_mse: Option<f64>,
}

/// Most samples per pixel any render accumulates: the u32 sample index and
/// counts. (Running means keep f32 precision at any count; see
/// `accumulate_record` in shaders/lib/accum.wgsl.)
pub const MAX_SPP: u32 = u32::MAX;
/// The error estimate is checked from this many samples per pixel on (below
/// it the half streams are too noisy to trust)...
pub const ESTIMATE_MIN_SPP: u32 = 16;
/// ...and at most this often, since each check reads the film back.
pub const ESTIMATE_INTERVAL: Duration = Duration::from_millis(500);

/// Why a budgeted render stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    Spp,
    Time,
    TargetError,
    /// [`MAX_SPP`] reached first.
    Cap,
    /// The caller's callback asked to stop (a signal, a closed window).
    Interrupted,
}

/// Accumulates until the first limit of `budget` is reached (at least one
/// sample per pixel, counting those the renderer already holds). After
/// each dispatch `after_dispatch(renderer, elapsed)` may report progress,
/// write checkpoints or previews, and returns `true` to stop at once
/// ([`Stop::Interrupted`]). Returns the accumulation, the wall time, and
/// why it stopped.
pub fn render_budget(
    renderer: &mut Renderer,
    budget: &Budget,
    mut after_dispatch: impl FnMut(&Renderer, Duration) -> Result<bool>,
) -> Result<(Accumulation, Duration, Stop)> {
    let start = Instant::now();
    let mut pacer = Pacer::default();
    let mut last_check = Instant::now();
    let spp_limit = budget.spp.unwrap_or(MAX_SPP);
    loop {
        let done = renderer.samples();
        if done >= spp_limit {
            let stop = if budget.spp.is_some() { Stop::Spp } else { Stop::Cap };
            return Ok((renderer.read_back()?, start.elapsed(), stop));
        }
        if done > 0 && budget.seconds.is_some_and(|t| start.elapsed().as_secs_f64() >= t) {
            return Ok((renderer.read_back()?, start.elapsed(), Stop::Time));
        }
        if let Some(target) = budget.target_rel_mse {
            if done >= ESTIMATE_MIN_SPP && last_check.elapsed() >= ESTIMATE_INTERVAL {
                last_check = Instant::now();
                let acc = renderer.read_back()?;
                if metrics::estimated_rel_mse(&acc).is_some_and(|e| e <= target) {
                    return Ok((acc, start.elapsed(), Stop::TargetError));
                }
            }
        }
        // Don't let one dispatch run far past the time budget.
        let mut max = spp_limit - done;
        if let Some(t) = budget.seconds {
            let left = t - start.elapsed().as_secs_f64();
            let per_sample = pacer.busy.as_secs_f64() / f64::from(done.max(1));
            if done > 0 && per_sample > 0.0 {
                max = max.min(((left / per_sample).ceil() as u32).max(1));
            }
        }
        pacer.step(renderer, max)?;
        if after_dispatch(renderer, start.elapsed())? {
            return Ok((renderer.read_back()?, start.elapsed(), Stop::Interrupted));
        }
    }
}

/// Scales the samples per dispatch towards `target`, at most doubling per
/// step so one fast dispatch can't overshoot wildly, and at most the
/// device's `cap` ([`Renderer::max_samples_per_dispatch`]).
fn next_dispatch_size(k: u32, took: Duration, target: Duration, cap: u32) -> u32 {
    let ratio = target.as_secs_f64() / took.as_secs_f64().max(1e-6);
    let next = (f64::from(k) * ratio.min(2.0)).floor();
    (next as u32).clamp(1, cap)
}

/// Command-line values that replace the scene file's.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub spp: Option<u32>,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub seed: Option<u32>,
    pub max_bounces: Option<u32>,
    pub sampler: Option<scene::SamplerKind>,
    pub light_selection: Option<scene::LightSelection>,
    /// Adaptive sampling on (`--adaptive`); `None` keeps the scene's.
    pub adaptive: Option<bool>,
}

impl Overrides {
    /// Applies and validates the overrides (errors name the flag).
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        let flag = |name: &str, m: String| Error::invalid("command line", name, m);
        if self.width.is_some() || self.height.is_some() {
            // The size of the whole film: a crop window is dropped.
            if let Some(c) = scene.film.crop.take() {
                scene.film.width = c.full_width;
                scene.film.height = c.full_height;
            }
        }
        if let Some(w) = self.width {
            scene::file::check_dimension(w).map_err(|m| flag("--width", m))?;
            scene.film.width = w;
        }
        if let Some(h) = self.height {
            scene::file::check_dimension(h).map_err(|m| flag("--height", m))?;
            scene.film.height = h;
        }
        if let Some(spp) = self.spp {
            scene::file::check_spp(spp).map_err(|m| flag("--spp", m))?;
            scene.render.spp = spp;
        }
        if let Some(seed) = self.seed {
            scene.render.seed = seed;
        }
        if let Some(b) = self.max_bounces {
            scene.render.max_bounces = Some(b);
        }
        if let Some(sampler) = self.sampler {
            scene.render.sampler = sampler;
        }
        if let Some(selection) = self.light_selection {
            scene.render.light_selection = selection;
        }
        if let Some(adaptive) = self.adaptive {
            scene.render.adaptive = adaptive;
        }
        Ok(())
    }
}
