//! Stiff and extreme cases (issue 4; STABILITY.md lists them all with their
//! status). Each test states the expected outcome it checks.

mod common;

use common::{gpu, render, scene};

fn furnace(material: &str, extra_render: &str, spp: u32) -> String {
    format!(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nvfov = 40\n[film]\nwidth = 32\nheight = 32\n\
         [render]\nspp = {spp}\nbackground = [1, 1, 1]\n{extra_render}\n\
         [[material]]\nname = \"m\"\n{material}\n[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n"
    )
}

fn mean_green(img: &caustica::Image) -> f64 {
    img.pixels.iter().map(|p| f64::from(p[1])).sum::<f64>() / img.pixels.len() as f64
}

/// Case 1: furnaces at bounce limits. Diffuse ρ reads ρ inside the
/// sphere's disk once one bounce is allowed (and 0 with none: the bounce
/// to the background is cut); a mirror reads 1 at every limit; glass (1.5,
/// 2.4) reads 1 within 1e-3 from 8 bounces on (below that, paths cut inside
/// the glass lose energy by definition).
#[test]
fn furnaces_at_every_bounce_limit() {
    let Some((device, queue)) = gpu() else { return };
    for limit in [1u32, 2, 3, 8, 64] {
        let text = furnace(
            "type = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]",
            &format!("max_bounces = {limit}"),
            8,
        );
        let img = render(&device, &queue, &scene(&text)).image();
        let c = img.get(16, 16)[1];
        // One bounce reaches the background: ρ exactly (f32 sums of 8 equal values).
        assert!((c - 0.5).abs() < 1e-6, "diffuse, max_bounces {limit}: centre {c}");
        let img = render(
            &device,
            &queue,
            &scene(&furnace("type = \"mirror\"", &format!("max_bounces = {limit}"), 4)),
        )
        .image();
        assert!((mean_green(&img) - 1.0).abs() < 1e-6, "mirror, max_bounces {limit}");
        if limit >= 8 {
            for ior in [1.5, 2.4] {
                let text = furnace(
                    &format!("type = \"glass\"\nior = {ior}"),
                    &format!("max_bounces = {limit}"),
                    64,
                );
                let img = render(&device, &queue, &scene(&text)).image();
                let mean = mean_green(&img);
                // A path cut at the limit inside the glass loses its energy;
                // from 8 bounces on that is below 1e-3 of the image mean
                // (Fresnel reflectance inside is ≲ 17% at ior 2.4 except
                // near grazing, and each extra bounce multiplies by it).
                assert!(
                    (mean - 1.0).abs() < 1e-3,
                    "glass {ior}, max_bounces {limit}: mean {mean}"
                );
            }
        }
    }
    let img = render(
        &device,
        &queue,
        &scene(&furnace("type = \"diffuse\"", "max_bounces = 0", 4)),
    )
    .image();
    assert_eq!(
        img.get(16, 16),
        [0.0; 3],
        "max_bounces 0: surfaces are black, only the background is seen"
    );
    assert_eq!(img.get(0, 0), [1.0; 3]);
}

/// Case 10 (part): 1x1 and 4097x1 images render (workgroup tails, a
/// dispatch width not a multiple of 8).
#[test]
fn tiny_and_odd_image_sizes() {
    let Some((device, queue)) = gpu() else { return };
    for (w, h) in [(1u32, 1u32), (4097, 1), (3, 5)] {
        let text = format!(
            "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n[film]\nwidth = {w}\nheight = {h}\n\
             [render]\nspp = 2\nbackground = [0.25, 0.5, 1]\n"
        );
        let img = render(&device, &queue, &scene(&text)).image();
        assert_eq!(img.pixels.len(), (w * h) as usize);
        assert!(img.pixels.iter().all(|p| *p == [0.25, 0.5, 1.0]), "{w}x{h}");
    }
}

/// Case 11 (part): extreme light powers. Radiance is linear in power across
/// 60 orders of magnitude: P = 1e30 stays finite before exposure (radiance
/// ~1e27, below f32's 3.4e38) and P = 1e-30 (radiance ~1e-33, a normal
/// f32) is not flushed to zero; both scale the P = 2e10 image exactly.
#[test]
fn extreme_light_powers_stay_finite_and_linear() {
    let Some((device, queue)) = gpu() else { return };
    let image = |power: f64| {
        let text = format!(
            "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n[film]\nwidth = 8\nheight = 8\n\
             [render]\nspp = 1\nfilter = \"point\"\nindirect = false\n\
             [[material]]\nname = \"m\"\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
             [[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n\
             [[light]]\ntype = \"point\"\nposition = [0, 0, 3]\npower = {power:e}\n"
        );
        render(&device, &queue, &scene(&text)).image()
    };
    let base = image(2e10);
    for power in [1e30f64, 1e-30] {
        let img = image(power);
        for (p, b) in img.pixels.iter().zip(&base.pixels) {
            if b[0] == 0.0 {
                assert_eq!(p[0], 0.0);
                continue;
            }
            let ratio = f64::from(p[0]) / f64::from(b[0]) / (power / 2e10);
            // f32 rounding of P/(4π) and of the product: a few ulps.
            assert!(
                p[0].is_finite() && (ratio - 1.0).abs() < 1e-5,
                "P = {power:e}: {} vs {}",
                p[0],
                b[0]
            );
        }
    }
}
