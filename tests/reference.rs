//! Reference images: fig7 (the seed's three spheres, every effect) and the
//! Cornell box with its area light at 64x64 against Mitsuba 3's renders of
//! the same scenes (path tracer, 16384 spp, box filter; made by
//! benches/mitsuba/caustica_to_mitsuba.py: fig7 with scalar_rgb, the
//! Cornell box with llvm_ad_rgb). A failing run writes `-actual` and
//! `-diff` EXRs to the target tmp dir.

mod common;

use std::path::Path;

use caustica::film::Image;
use caustica::metrics::rel_mse;
use common::{gpu, render, scene};

#[test]
fn fig7_matches_mitsuba_reference() {
    let Some((device, queue)) = gpu() else { return };
    let root = env!("CARGO_MANIFEST_DIR");
    let reference = Image::load_exr(&Path::new(root).join("tests/reference/fig7-64-mitsuba.exr")).unwrap();
    let mut s = scene(&std::fs::read_to_string(Path::new(root).join("scenes/fig7.toml")).unwrap());
    s.film.width = 64;
    s.film.height = 64;
    s.render.spp = 1024;
    let image = render(&device, &queue, &s).image();
    let err = rel_mse(&image, &reference);
    // At 1024 spp the noise alone gives relMSE 1.15e-3 to 1.20e-3 (seeds
    // 1-3 measured on lavapipe; the reference's own noise adds ~7e-5). The
    // bound leaves ~35% for seed-to-seed spread, so a bias worth 4e-4 of
    // relMSE fails the test.
    let tolerance = 1.6e-3;
    if err > tolerance {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
        image.save(&dir.join("fig7-64-actual.exr"), 1.0, 1.0).unwrap();
        let diff = Image {
            pixels: image
                .pixels
                .iter()
                .zip(&reference.pixels)
                .map(|(a, r)| [0, 1, 2].map(|c| (a[c] - r[c]).abs()))
                .collect(),
            ..reference.clone()
        };
        diff.save(&dir.join("fig7-64-diff.exr"), 1.0, 1.0).unwrap();
    }
    assert!(
        err <= tolerance,
        "relMSE {err} > {tolerance} (images in {})",
        env!("CARGO_TARGET_TMPDIR")
    );
    // The mean brightness per channel: noise at 1024 spp moves it by < 0.2%.
    for c in 0..3 {
        let mean = |img: &Image| img.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / img.pixels.len() as f64;
        let (a, r) = (mean(&image), mean(&reference));
        assert!((a / r - 1.0).abs() < 5e-3, "channel {c}: mean {a} vs reference {r}");
    }
}

/// The relMSE of `image` against `reference`; on failure both are kept.
fn compare(name: &str, image: &Image, reference: &Image, tolerance: f64) -> f64 {
    let err = rel_mse(image, reference);
    if err > tolerance {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
        image.save(&dir.join(format!("{name}-actual.exr")), 1.0, 1.0).unwrap();
    }
    assert!(
        err <= tolerance,
        "{name}: relMSE {err} > {tolerance} (image in {})",
        env!("CARGO_TARGET_TMPDIR")
    );
    err
}

#[test]
fn cornell_box_area_light_matches_mitsuba_reference() {
    let Some((device, queue)) = gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let reference = Image::load_exr(&root.join("tests/reference/cornell-area-64-mitsuba.exr")).unwrap();
    let mut s = caustica::scene::load(&root.join("scenes/cornell-area.toml")).unwrap();
    s.film.width = 64;
    s.film.height = 64;
    s.render.spp = 256;
    let image = render(&device, &queue, &s).image();
    // At 256 spp the noise alone gives relMSE 1.92e-3 to 1.96e-3 (seeds 1-3
    // on lavapipe, caustica's own estimate 1.74e-3 to 1.86e-3: no bias
    // above the noise); 2.6e-3 leaves ~35% for the spread, so a bias worth
    // 7e-4 of relMSE (the light 3% too bright, say) fails.
    let err = compare("cornell-area-64", &image, &reference, 2.6e-3);
    eprintln!("cornell box: relMSE {err:.3e}");
    // Mean brightness per channel: measured within 0.01-0.05% of Mitsuba's;
    // 0.5% is many times the noise at 256 spp.
    for c in 0..3 {
        let mean = |img: &Image| img.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / img.pixels.len() as f64;
        let (a, r) = (mean(&image), mean(&reference));
        eprintln!("channel {c}: mean {a} vs reference {r}");
        assert!((a / r - 1.0).abs() < 5e-3, "channel {c}: mean {a} vs reference {r}");
    }
}

/// The glass sphere's caustic from the area light (found only by BSDF
/// sampling through the glass) against Mitsuba's.
#[test]
fn cornell_box_caustic_matches_mitsuba_reference() {
    let Some((device, queue)) = gpu() else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let reference = Image::load_exr(&root.join("tests/reference/cornell-caustic-64-mitsuba.exr")).unwrap();
    let mut s = caustica::scene::load(&root.join("scenes/cornell-caustic.toml")).unwrap();
    s.film.width = 64;
    s.film.height = 64;
    s.render.spp = 512;
    let image = render(&device, &queue, &s).image();
    // At 512 spp the noise gives relMSE 9.7e-3 to 1.03e-2 (seeds 1-2; the
    // estimate 8.7e-3 to 9.8e-3); 1.4e-2 leaves ~35% for the spread. The
    // caustic is the noisiest part: a caustic missing or twice as bright
    // moves the relMSE by far more.
    let err = compare("cornell-caustic-64", &image, &reference, 1.4e-2);
    eprintln!("cornell caustic: relMSE {err:.3e}");
    for c in 0..3 {
        let mean = |img: &Image| img.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / img.pixels.len() as f64;
        let (a, r) = (mean(&image), mean(&reference));
        eprintln!("channel {c}: mean {a} vs reference {r}");
        assert!((a / r - 1.0).abs() < 1e-2, "channel {c}: mean {a} vs reference {r}");
    }
}
