//! The Sobol sampler (Owen-scrambled, padded; shaders/lib/rng.wgsl) against
//! independent sampling at equal spp, on scenes with a reference: it must
//! have lower error, and being a randomised QMC method, converge to the
//! same image (no bias).

mod common;

use std::path::Path;

use caustica::film::Image;
use caustica::metrics::rel_mse;
use caustica::scene::SamplerKind;
use caustica::Scene;
use common::{gpu, render, scene};

/// relMSE against `reference` of `s` rendered with `sampler`, averaged over
/// seeds 0-2.
fn mean_error(device: &wgpu::Device, queue: &wgpu::Queue, s: &Scene, sampler: SamplerKind, reference: &Image) -> f64 {
    let mut s = s.clone();
    s.render.sampler = sampler;
    (0..3)
        .map(|seed| {
            s.render.seed = seed;
            rel_mse(&render(device, queue, &s).image(), reference)
        })
        .sum::<f64>()
        / 3.0
}

/// fig7 (every effect, unbounded paths) at 64x64 against Mitsuba's
/// 16384-spp reference.
#[test]
fn sobol_beats_independent_on_fig7() {
    let Some((device, queue)) = gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let reference = Image::load_exr(&root.join("tests/reference/fig7-64-mitsuba.exr")).unwrap();
    let mut s = scene(&std::fs::read_to_string(root.join("scenes/fig7.toml")).unwrap());
    (s.film.width, s.film.height, s.render.spp) = (64, 64, 64);
    let independent = mean_error(&device, &queue, &s, SamplerKind::Independent, &reference);
    let sobol = mean_error(&device, &queue, &s, SamplerKind::Sobol, &reference);
    eprintln!("fig7 64x64 at 64 spp: relMSE independent {independent:.3e}, sobol {sobol:.3e}");
    // Measured: 1.72e-2 and 1.13e-2 (ratio 0.66); seed-to-seed spread is
    // ~3% of either, and the reference's noise (7e-5) is under 1%: a ratio
    // above 0.8 means the Sobol points lost their stratification.
    assert!(sobol < 0.8 * independent, "sobol {sobol} vs independent {independent}");
}

/// Antialiasing alone (fig1's sphere, direct light, no shadows, box
/// filter): the pixel integral of a smooth image with one edge, where
/// stratified 2D points converge faster than 1/N. The reference is a
/// 16384-spp Sobol render with another seed (independent scrambles).
#[test]
fn sobol_antialiases_far_better_than_independent() {
    let Some((device, queue)) = gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = scene(&std::fs::read_to_string(root.join("scenes/fig1.toml")).unwrap());
    (s.film.width, s.film.height) = (32, 32);
    s.render.filter = caustica::scene::Filter::Box;
    s.render.spp = 16384;
    s.render.seed = 99;
    let reference = render(&device, &queue, &s).image();
    s.render.spp = 64;
    let independent = mean_error(&device, &queue, &s, SamplerKind::Independent, &reference);
    let sobol = mean_error(&device, &queue, &s, SamplerKind::Sobol, &reference);
    eprintln!("fig1 32x32 at 64 spp: relMSE independent {independent:.3e}, sobol {sobol:.3e}");
    // Only edge pixels have variance; for them stratification over the
    // pixel square gives error ~N^-1.5 against N^-1, about 8x less at 64
    // spp. Measured: 6.8e-4 and 5.2e-5 (13x less); the reference's own
    // error is ~1e-8. 0.25 fails a sampler that merely jitters.
    assert!(sobol < 0.25 * independent, "sobol {sobol} vs independent {independent}");
}
