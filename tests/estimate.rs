//! The reference-free error estimate (two half streams) against the true
//! relMSE, measured on fig7 at 64x64 against the Mitsuba 3 reference
//! (16384 spp, whose own noise adds ~7e-5, under 3% of the errors here),
//! with both samplers.

mod common;

use std::path::Path;

use caustica::film::Image;
use caustica::metrics::{estimated_rel_mse, rel_mse};
use caustica::scene::SamplerKind;

#[test]
fn estimate_tracks_true_error_from_16_spp() {
    let Some((device, queue)) = common::gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let reference = Image::load_exr(&root.join("tests/reference/fig7-64-mitsuba.exr")).unwrap();
    let mut s = common::scene(&std::fs::read_to_string(root.join("scenes/fig7.toml")).unwrap());
    s.film.width = 64;
    s.film.height = 64;
    for (sampler, seed) in [SamplerKind::Sobol, SamplerKind::Independent]
        .into_iter()
        .flat_map(|k| (0..3).map(move |seed| (k, seed)))
    {
        s.render.sampler = sampler;
        s.render.seed = seed;
        let mut r = caustica::Renderer::new(&device, &queue, &s).unwrap();
        for spp in [16u32, 32, 64, 128, 256] {
            while r.samples() < spp {
                r.accumulate((spp - r.samples()).min(r.max_samples_per_dispatch()))
                    .unwrap();
            }
            let acc = r.read_back().unwrap();
            let ratio = estimated_rel_mse(&acc).unwrap() / rel_mse(&acc.image(), &reference);
            // The acceptance band of the estimator (issues 5 and 9);
            // measured ratios are 0.82-1.02 (see src/metrics.rs).
            assert!(
                (0.67..=1.5).contains(&ratio),
                "{sampler:?} seed {seed} spp {spp}: estimate/true = {ratio}"
            );
        }
    }
}
