//! Renders with known answers: a closed-form direct-lighting image, furnace
//! tests (energy conservation), reproducibility. Run on lavapipe in CI.

mod common;

use common::{gpu, render, scene};

/// Direct light only on a diffuse sphere, pixel-centre rays: each pixel has
/// a closed form, L = P·albedo·max(N·ω, 0)/(4π²d²), computed here in f64
/// with camera and intersection code independent of the renderer's.
#[test]
fn direct_light_matches_closed_form() {
    let Some((device, queue)) = gpu() else { return };
    let (w, h) = (64u32, 48u32);
    let eye = [0.3f64, 0.2, 5.0];
    let albedo = [0.7f64, 0.5, 0.3];
    let light = [2.0f64, 3.0, 4.0];
    let power = [100.0f64, 200.0, 300.0];
    let vfov = 40.0f64;
    let text = format!(
        r#"
        [camera]
        position = {eye:?}
        look_at = [0, 0, 0]
        up = [0, 1, 0]
        vfov = {vfov}
        [film]
        width = {w}
        height = {h}
        [render]
        spp = 1
        filter = "point"
        indirect = false
        [[material]]
        name = "m"
        type = "diffuse"
        albedo = {albedo:?}
        [[sphere]]
        center = [0, 0, 0]
        radius = 1
        material = "m"
        [[light]]
        type = "point"
        position = {light:?}
        power = {power:?}
        "#
    );
    let image = render(&device, &queue, &scene(&text)).image();

    // Camera basis (forward, right = forward × up, true up), as documented.
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let norm = |a: [f64; 3]| {
        let l = dot(a, a).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let fwd = norm(sub([0.0; 3], eye));
    let right = norm(cross(fwd, [0.0, 1.0, 0.0]));
    let up = cross(right, fwd);
    let tan_half = (vfov.to_radians() / 2.0).tan();
    let aspect = f64::from(w) / f64::from(h);

    let mut max_value = 0.0f64;
    let mut expected = vec![[0.0f64; 3]; (w * h) as usize];
    let mut borderline = vec![false; (w * h) as usize];
    for y in 0..h {
        for x in 0..w {
            let sx = (2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0) * tan_half * aspect;
            let sy = (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(h)) * tan_half;
            let d = norm([
                fwd[0] + sx * right[0] + sy * up[0],
                fwd[1] + sx * right[1] + sy * up[1],
                fwd[2] + sx * right[2] + sy * up[2],
            ]);
            // |eye + t d|² = 1.
            let b = dot(eye, d);
            let disc = b * b - (dot(eye, eye) - 1.0);
            let i = (y * w + x) as usize;
            // Rays within 1e-4 of tangent may flip hit/miss in f32.
            borderline[i] = disc.abs() < 1e-4;
            if disc < 0.0 {
                continue;
            }
            let t = -b - disc.sqrt();
            let p = [eye[0] + t * d[0], eye[1] + t * d[1], eye[2] + t * d[2]];
            let to_light = sub(light, p);
            let d2 = dot(to_light, to_light);
            let cos = dot(p, to_light) / d2.sqrt();
            if cos <= 0.0 {
                continue;
            }
            for c in 0..3 {
                let l = power[c] * albedo[c] * cos / (4.0 * std::f64::consts::PI.powi(2) * d2);
                expected[i][c] = l;
                max_value = max_value.max(l);
            }
        }
    }
    assert!(max_value > 0.0);

    let mut compared = 0;
    for (i, (e, g)) in expected.iter().zip(&image.pixels).enumerate() {
        if borderline[i] {
            continue;
        }
        for c in 0..3 {
            let (e, g) = (e[c], f64::from(g[c]));
            // f32 rounding of the camera ray and hit point moves the shading
            // point by ~1e-7 of the scene size, changing cos by about as much:
            // 1e-5 of the image maximum bounds it with margin; 1e-5 relative
            // covers the f32 evaluation of the formula itself.
            let tol = 1e-5 * max_value + 1e-5 * e;
            assert!(
                (g - e).abs() <= tol,
                "pixel {} channel {c}: got {g}, expected {e} (tol {tol})",
                i
            );
            compared += 1;
        }
    }
    assert!(
        compared > (w * h * 3 * 9 / 10) as usize,
        "too many borderline pixels skipped"
    );
}

/// A furnace scene: one sphere of `material` (TOML) in a uniform background
/// of radiance 1, no lights.
fn furnace(material: &str, spp: u32, extra_render: &str) -> String {
    format!(
        r#"
        [camera]
        position = [0, 0, 4]
        look_at = [0, 0, 0]
        vfov = 40
        [film]
        width = 48
        height = 48
        [render]
        spp = {spp}
        background = [1, 1, 1]
        {extra_render}
        [[material]]
        name = "m"
        {material}
        [[sphere]]
        center = [0, 0, 0]
        radius = 1
        material = "m"
        "#
    )
}

/// Pixels whose whole footprint lies inside the sphere's image disk (a
/// conservative margin of 1.5 pixels), for the 48x48 furnace camera.
fn inside_disk(x: u32, y: u32) -> bool {
    // The sphere of radius 1 seen from distance 4 subtends asin(1/4).
    let half = (20f64.to_radians()).tan();
    let radius_px = (1.0f64 / 4.0).asin().tan() / half * 24.0;
    let (dx, dy) = (f64::from(x) + 0.5 - 24.0, f64::from(y) + 0.5 - 24.0);
    (dx * dx + dy * dy).sqrt() < radius_px - 1.5
}

#[test]
fn furnace_diffuse_reads_albedo() {
    let Some((device, queue)) = gpu() else { return };
    let rho = [0.2f32, 0.5, 0.9];
    let text = furnace(&format!("type = \"diffuse\"\nalbedo = {rho:?}"), 16, "");
    let image = render(&device, &queue, &scene(&text)).image();
    let mut inside = 0;
    for y in 0..48 {
        for x in 0..48 {
            let p = image.get(x, y);
            for c in 0..3 {
                // Convex sphere: every bounce escapes to the background, so
                // each sample is exactly ρ (or 1 for background); 1e-6 is
                // f32 rounding of 16 equal summands.
                assert!(p[c] >= rho[c] - 1e-6 && p[c] <= 1.0 + 1e-6, "pixel ({x},{y}) = {p:?}");
                if inside_disk(x, y) {
                    assert!(
                        (p[c] - rho[c]).abs() <= 1e-6,
                        "pixel ({x},{y}) = {p:?}, expected {rho:?}"
                    );
                }
            }
            inside += usize::from(inside_disk(x, y));
        }
    }
    assert!(inside > 100);
}

#[test]
fn furnace_mirror_reads_one() {
    let Some((device, queue)) = gpu() else { return };
    let image = render(&device, &queue, &scene(&furnace("type = \"mirror\"", 4, ""))).image();
    for p in &image.pixels {
        for c in p {
            // A lossless mirror returns the background exactly.
            assert!((c - 1.0).abs() <= 1e-6, "{p:?}");
        }
    }
}

fn glass_furnace_mean(material: &str, extra_render: &str) -> (f64, f64) {
    let Some((device, queue)) = gpu() else {
        return (1.0, 0.0);
    };
    let text = furnace(&format!("type = \"glass\"\n{material}"), 64, extra_render);
    let image = render(&device, &queue, &scene(&text)).image();
    let mut sum = 0.0;
    let mut worst = 0.0f64;
    let mut n = 0.0;
    for y in 0..48 {
        for x in 0..48 {
            if inside_disk(x, y) {
                for c in image.get(x, y) {
                    sum += f64::from(c);
                    worst = worst.max((f64::from(c) - 1.0).abs());
                    n += 1.0;
                }
            }
        }
    }
    (sum / n, worst)
}

#[test]
fn furnace_glass_reads_one() {
    for ior in [1.5, 2.4] {
        let (mean, worst) = glass_furnace_mean(&format!("ior = {ior}"), "");
        // Each path carries weight exactly 1 (Fresnel-chosen branch, η²
        // factors cancel on exit); only Russian roulette past 5 bounces adds
        // noise, and paths that long have probability ~F³ (<1e-3 here), so
        // the mean over ~1300 pixels x 64 spp sits within 1e-3 of 1.
        assert!((mean - 1.0).abs() < 1e-3, "ior {ior}: mean {mean}");
        assert!(worst < 0.1, "ior {ior}: a pixel deviates by {worst}");
    }
}

#[test]
fn furnace_glass_with_schlick_and_bounce_limit() {
    // Schlick's approximation is still an energy split between reflection
    // and refraction, and with max_bounces = 64 Russian roulette still ends
    // paths: the furnace still reads 1.
    let (mean, _) = glass_furnace_mean("ior = 1.5\nfresnel = \"schlick\"", "max_bounces = 64");
    assert!((mean - 1.0).abs() < 1e-3, "mean {mean}");
}

#[test]
fn same_seed_same_image_regardless_of_dispatch_split() {
    let Some((device, queue)) = gpu() else { return };
    let mut s = common::repo_scene("fig7");
    s.film.width = 32;
    s.film.height = 32;
    let once = {
        let mut r = caustica::Renderer::new(&device, &queue, &s).unwrap();
        r.accumulate(8).unwrap();
        r.read_back().unwrap()
    };
    let split = {
        let mut r = caustica::Renderer::new(&device, &queue, &s).unwrap();
        for _ in 0..8 {
            r.accumulate(1).unwrap();
        }
        r.read_back().unwrap()
    };
    // One dispatch of 8 and 8 dispatches of 1 add the same samples, so the
    // images agree to rounding (the means are merged in a different order:
    // once per dispatch).
    let (a, b) = (once.image(), split.image());
    for (p, q) in a.pixels.iter().flatten().zip(b.pixels.iter().flatten()) {
        assert!((p - q).abs() <= 1e-6 * p.abs().max(1e-3), "{p} vs {q}");
    }
    s.render.seed = 1;
    let other = {
        let mut r = caustica::Renderer::new(&device, &queue, &s).unwrap();
        r.accumulate(8).unwrap();
        r.read_back().unwrap()
    };
    assert_ne!(
        once.image(),
        other.image(),
        "a different seed must give a different image"
    );
}

/// The Gaussian filter as Mitsuba 3's `gaussian`: out to 4σ of the pixel
/// centre and only within the film (Mitsuba splats samples drawn inside the
/// film), so a border pixel averages what the film shows. An 8x1 film looks
/// at an emitter of radiance 1 that fills film columns x < 1 (and runs on
/// past the film's left edge), nothing else lit; σ = 0.5 pixel. Column 0
/// (centre 0.5, the film from −1σ) reads (Φ(1) − Φ(−1)) / (Φ(4) − Φ(−1)) =
/// 0.8115, where a filter reaching past the edge reads Φ(1) = 0.8413;
/// column 1 (from −3σ) (Φ(−1) − Φ(−3)) / (Φ(4) − Φ(−3)); column 7 nothing.
/// Each axis' offset is one Sobol number through the inverse CDF, so 4096
/// samples land to within about 1/4096: 2e-3 allowed.
#[test]
fn gaussian_filter_keeps_to_the_film_as_mitsubas() {
    let Some((device, queue)) = gpu() else { return };
    let dir = common::Dir::new("gaussian-border");
    // tan(vfov/2) = 0.05: at distance 5 the film spans x in [-2, 2], 0.5 a
    // column; column 1 starts at x = -1.5.
    let light = dir.write(
        "light.obj",
        "v -100 -100 0\nv -1.5 -100 0\nv -1.5 100 0\nv -100 100 0\nf 1 2 3\nf 1 3 4\n",
    );
    let vfov = 2.0 * 0.05f64.atan().to_degrees();
    let s = scene(&format!(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nvfov = {vfov}\n[film]\nwidth = 8\nheight = 1\n\
         [render]\nspp = 4096\nfilter = \"gaussian\"\nfilter_sigma = 0.5\n\
         [[material]]\nname = \"light\"\ntype = \"diffuse\"\nalbedo = [0, 0, 0]\nemission = [1, 1, 1]\n\
         [[mesh]]\nfile = \"{}\"\nmaterial = \"light\"\n",
        light.display()
    ));
    let image = render(&device, &queue, &s).image();
    let phi = |z: f64| 0.5 * (1.0 + statrs::function::erf::erf(z / std::f64::consts::SQRT_2));
    for (x, want) in [
        (0u32, (phi(1.0) - phi(-1.0)) / (phi(4.0) - phi(-1.0))),
        (1, (phi(-1.0) - phi(-3.0)) / (phi(4.0) - phi(-3.0))),
        (7, 0.0),
    ] {
        let got = f64::from(image.get(x, 0)[0]);
        assert!((got - want).abs() <= 2e-3, "column {x}: {got} vs {want}");
    }
}

/// Box and Gaussian pixel filters both integrate the image plane without
/// losing or adding area: a black sphere before a white background covers
/// exactly its projected disk, so the image mean is 1 − πR²/(W·H) with R the
/// disk radius in pixels (a sphere centred on the view axis projects to a
/// circle of radius tan(asin(r/d)) on the unit-distance image plane).
#[test]
fn pixel_filters_preserve_projected_area() {
    let Some((device, queue)) = gpu() else { return };
    let half = 20f64.to_radians().tan();
    let radius_px = (1.0f64 / 4.0).asin().tan() / half * 24.0;
    let expected = 1.0 - std::f64::consts::PI * radius_px * radius_px / (48.0 * 48.0);
    for filter in ["filter = \"box\"", "filter = \"gaussian\"\nfilter_sigma = 0.8"] {
        let text = furnace("type = \"diffuse\"\nalbedo = [0, 0, 0]", 256, filter);
        let image = render(&device, &queue, &scene(&text)).image();
        let mean = image.pixels.iter().map(|p| f64::from(p[0])).sum::<f64>() / image.pixels.len() as f64;
        // Only the ~90 silhouette pixels are random (binomial coverage, each
        // with std ≤ 0.5/√256 = 0.031): the mean's std is ≤ √90·0.031/2304
        // ≈ 1.3e-4; 1e-3 is about 8 standard deviations.
        assert!(
            (mean - expected).abs() < 1e-3,
            "{filter}: mean {mean}, expected {expected}"
        );
    }
}
