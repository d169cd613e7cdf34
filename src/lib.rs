//! caustica: a physically based path tracer whose rendering runs in WGSL
//! compute shaders through wgpu.
//!
//! The data flow, one module each:
//! [`scene`] (load + validate) → [`flatten`] (Pod buffers) →
//! [`specialise`] (WGSL for this scene) → [`accumulate`] (progressive
//! dispatches on a device) → [`film`] (tone map, PNG/EXR, metrics).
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
pub mod device;
pub mod error;
pub mod film;
pub mod flatten;
pub mod probe;
pub mod scene;
pub mod specialise;

use std::time::{Duration, Instant};

pub use accumulate::Renderer;
pub use error::{Error, Result};
pub use film::{Accumulation, Image};
pub use scene::Scene;

/// Target wall time of one dispatch: long enough to amortise submission,
/// short enough for progress reports and cancellation to stay responsive.
pub const DISPATCH_TARGET: Duration = Duration::from_millis(250);
/// Most samples per pixel one dispatch may add. Measured on lavapipe (Mesa
/// 22.3.6): a glass icosphere in a furnace loses samples (pixels end short of
/// their count, the stats report them as non-finite) once one invocation
/// runs 96 or more samples in a dispatch, while 1 to 64 give bit-identical
/// images; 32 keeps a 2x margin (tests/meshes.rs checks it). At 512x512, 32
/// samples per pixel already take seconds on a CPU, so the cap rarely binds.
pub const MAX_SAMPLES_PER_DISPATCH: u32 = 32;

/// Accumulates until `spp` samples per pixel are in, sizing each dispatch
/// so it takes about [`DISPATCH_TARGET`]; `progress(done, total)` is called
/// after each dispatch. Returns the read-back accumulation.
pub fn render(renderer: &mut Renderer, spp: u32, mut progress: impl FnMut(u32, u32)) -> Result<Accumulation> {
    let mut k = 1u32;
    while renderer.samples() < spp {
        let step = k.min(spp - renderer.samples());
        let start = Instant::now();
        renderer.accumulate(step)?;
        progress(renderer.samples(), spp);
        k = next_dispatch_size(step, start.elapsed());
    }
    renderer.read_back()
}

/// Scales the samples per dispatch towards [`DISPATCH_TARGET`], at most
/// doubling per step so one fast dispatch can't overshoot wildly.
fn next_dispatch_size(k: u32, took: Duration) -> u32 {
    let ratio = DISPATCH_TARGET.as_secs_f64() / took.as_secs_f64().max(1e-6);
    let next = (f64::from(k) * ratio.min(2.0)).floor();
    (next as u32).clamp(1, MAX_SAMPLES_PER_DISPATCH)
}

/// Command-line values that replace the scene file's.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub spp: Option<u32>,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub seed: Option<u32>,
    pub max_bounces: Option<u32>,
}

impl Overrides {
    /// Applies and validates the overrides (errors name the flag).
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        let flag = |name: &str, m: String| Error::invalid("command line", name, m);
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
        Ok(())
    }
}
