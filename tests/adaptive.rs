//! Adaptive sampling (src/adaptive.rs) on lavapipe: at equal samples it
//! beats uniform sampling against the Mitsuba 3 reference, it stays
//! unbiased (the mean of independent renders converges to the reference),
//! its reference-free estimate keeps its band, and its samples go where
//! the error is.

mod common;

use std::path::Path;

use caustica::film::{Accumulation, Image};
use caustica::metrics::{estimated_rel_mse, rel_mse};

const SPP: u32 = 256;
const SEEDS: u32 = 4;

fn render(device: &wgpu::Device, queue: &wgpu::Queue, adaptive: bool, seed: u32) -> Accumulation {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = common::scene(&std::fs::read_to_string(root.join("scenes/fig7.toml")).unwrap());
    (s.film.width, s.film.height) = (64, 64);
    s.render.seed = seed;
    s.render.adaptive = adaptive;
    let mut r = caustica::Renderer::new(device, queue, &s).unwrap();
    let mut pacer = caustica::Pacer::default();
    while r.samples() < SPP {
        let left = SPP - r.samples();
        pacer.step(&mut r, left).unwrap();
    }
    r.read_back().unwrap()
}

#[test]
fn adaptive_sampling_lowers_the_error_without_bias() {
    let Some((device, queue)) = common::gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // 16384 spp of Mitsuba's llvm_ad_rgb: its own noise adds ~7e-5 to every
    // relMSE below (tests/estimate.rs), under a tenth of the errors at 256
    // spp and a third of those of the four renders' mean.
    let reference = Image::load_exr(&root.join("tests/reference/fig7-64-mitsuba.exr")).unwrap();
    let (mut uniform, mut adaptive) = (0.0, 0.0);
    let mut sum: Vec<[f64; 3]> = vec![[0.0; 3]; 64 * 64];
    for seed in 0..SEEDS {
        let u = render(&device, &queue, false, seed);
        let a = render(&device, &queue, true, seed);
        let (eu, ea) = (rel_mse(&u.image(), &reference), rel_mse(&a.image(), &reference));
        eprintln!("seed {seed}: relMSE uniform {eu:.3e}, adaptive {ea:.3e}");
        uniform += eu / f64::from(SEEDS);
        adaptive += ea / f64::from(SEEDS);
        // The estimator's acceptance band (tests/estimate.rs), with the
        // samples spread unevenly.
        let ratio = estimated_rel_mse(&a).unwrap() / ea;
        assert!((0.67..=1.5).contains(&ratio), "seed {seed}: estimate/true = {ratio}");
        eprintln!("seed {seed}: estimate/true {ratio:.3}");
        // The samples follow the error: tiles differ in count by more than
        // 2x, and the film's mean count is the spp asked for, less what
        // tiles already past their share could not give back (at most the
        // floor's eighth).
        let counts: Vec<u32> = a.even.iter().zip(&a.odd).map(|(e, o)| e.count + o.count).collect();
        let (lo, hi) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
        let mean = counts.iter().map(|&c| f64::from(c)).sum::<f64>() / counts.len() as f64;
        eprintln!("seed {seed}: counts {lo}..{hi}, mean {mean:.1}");
        assert!(*hi > 2 * lo, "seed {seed}: counts {lo}..{hi}");
        assert!(
            (0.85 * f64::from(SPP)..=1.01 * f64::from(SPP)).contains(&mean),
            "seed {seed}: mean count {mean}"
        );
        for (s, p) in sum.iter_mut().zip(&a.image().pixels) {
            for c in 0..3 {
                s[c] += f64::from(p[c]) / f64::from(SEEDS);
            }
        }
    }
    // Measured 0.85-0.87 per seed on fig7 (the tiles of the glass sphere,
    // its caustic and the shadows take the samples); 0.93 leaves a margin
    // for four seeds' noise and fails if the samples went nowhere better.
    assert!(
        adaptive < 0.93 * uniform,
        "relMSE adaptive {adaptive} against uniform {uniform}"
    );
    // Unbiased: the mean of independent renders has a quarter of one's
    // error (plus the reference's noise); a bias would stay put as the
    // noise falls. 0.45 leaves room for the reference's 7e-5 and the
    // renders' spread.
    let mean = Image {
        width: 64,
        height: 64,
        pixels: sum.iter().map(|p| p.map(|c| c as f32)).collect(),
    };
    let of_mean = rel_mse(&mean, &reference);
    eprintln!("relMSE of the mean of {SEEDS}: {of_mean:.3e}");
    assert!(
        of_mean < 0.45 * adaptive,
        "relMSE of the mean {of_mean} against one render's {adaptive}"
    );
}

/// A film split into bands and buffers (lavapipe's binding limit) renders
/// the same adaptive image as a whole one: tiles are counted in image rows,
/// whatever band renders them, and both read the same film back for their
/// rates (the rounds at 8 and 16 spp fall inside these 24).
#[test]
fn adaptive_bands_render_the_whole_films_image() {
    let Some((device, queue)) = common::gpu() else { return };
    let mut scene = common::repo_scene("fig7");
    // 48 wide: bands of 64 rows (98 KiB) in parts of two, as in
    // tests/big_images.rs; the last tile column is whole, the last tile
    // row half (200 rows).
    (scene.film.width, scene.film.height) = (48, 200);
    scene.render.adaptive = true;
    let flat = caustica::flatten::flatten(&scene);
    let whole_film = caustica::accumulate::Split {
        band_bytes: u64::MAX,
        part_bytes: u64::MAX,
        scene_binding_bytes: u64::MAX,
        scene_code: true,
    };
    let small = caustica::accumulate::Split {
        band_bytes: 48 * 64 * 32,
        part_bytes: 2 * 48 * 64 * 32,
        ..whole_film
    };
    let renderer = |split| caustica::Renderer::with_split(&device, &queue, &scene, &flat, split).unwrap();
    let (mut whole, mut split) = (renderer(whole_film), renderer(small));
    assert_eq!(split.bands(), (4, 2));
    for _ in 0..6 {
        whole.accumulate(4).unwrap();
        split.accumulate(4).unwrap();
    }
    let (a, b) = (whole.read_back().unwrap(), split.read_back().unwrap());
    let counts =
        |acc: &Accumulation| -> Vec<u32> { acc.even.iter().zip(&acc.odd).map(|(e, o)| e.count + o.count).collect() };
    assert_eq!(counts(&a), counts(&b));
    let (lo, hi) = (
        counts(&a).into_iter().min().unwrap(),
        counts(&a).into_iter().max().unwrap(),
    );
    assert!(hi > lo, "the rounds changed no tile's count: {lo}..{hi}");
    let worst = common::max_relative_difference(&a.image(), &b.image());
    assert!(worst <= 1e-6, "split vs whole: relative difference {worst}");
}
