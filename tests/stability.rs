//! Stiff and extreme cases (issue 4; STABILITY.md lists them all with their
//! status). Each test states the expected outcome it checks.

mod common;

use caustica::metrics::rel_mse;
use caustica::probe::{probe, GpuProbeRay};
use common::{direct, gpu, icosphere, render, repo_scene, scene, transformed, Dir, Rand};
use glam::{DVec3, Vec3};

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

/// Case 2: clear glass of ior 1 (or with equal inside and outside indices)
/// is invisible: paths cross it unchanged without a bounce or a random
/// number, shadow rays pass it. With the same seed the image equals the
/// image without it, up to paths whose origin moved by a spawn offset at a
/// crossing (measured relMSE 1.7e-11 on lavapipe); a sphere and a mesh of it,
/// in view and between the light and the lit surfaces.
#[test]
fn index_matched_glass_is_invisible() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("matched");
    d.write("ico.obj", icosphere(2));
    let base = "[camera]\nposition = [0, 1, 5]\nlook_at = [0, 0.5, 0]\nvfov = 45\n[film]\nwidth = 48\nheight = 36\n\
                [render]\nspp = 16\nbackground = [0.3, 0.4, 0.5]\n\
                [[material]]\nname = \"floor\"\ntype = \"diffuse\"\nalbedo = [0.6, 0.6, 0.6]\n\
                [[material]]\nname = \"red\"\ntype = \"diffuse\"\nalbedo = [0.8, 0.2, 0.2]\n\
                [[material]]\nname = \"vacuum\"\ntype = \"glass\"\nior = 1.0\n\
                [[material]]\nname = \"water\"\ntype = \"glass\"\nior = 1.33\nexterior_ior = 1.33\n\
                [[sphere]]\ncenter = [0, -1000, 0]\nradius = 1000\nmaterial = \"floor\"\n\
                [[sphere]]\ncenter = [0.8, 0.5, 0]\nradius = 0.5\nmaterial = \"red\"\n\
                [[light]]\ntype = \"point\"\nposition = [-2, 4, 3]\npower = 300\n";
    let load = |t: &str| caustica::scene::parse_in(t, "matched.toml", &d.0).unwrap();
    let without = render(&device, &queue, &load(base)).image();
    let objects = "[[sphere]]\ncenter = [-0.4, 0.8, 1]\nradius = 0.7\nmaterial = \"vacuum\"\n\
                   [[mesh]]\nfile = \"ico.obj\"\nmaterial = \"water\"\nscale = 0.5\ntranslate = [0.6, 0.6, 1.2]\n";
    let with = render(&device, &queue, &load(&format!("{base}{objects}"))).image();
    let e = rel_mse(&with, &without);
    eprintln!("index-matched glass: relMSE {e:e} against the image without it");
    assert!(
        e < 1e-6,
        "relMSE {e} between the images with and without index-matched glass"
    );
    // Tinted index-matched glass scales what crosses it by its tint per
    // crossing, camera and shadow rays alike: every pixel is the clear
    // image times 1, 0.5² or 0.5⁴ (a camera ray and a shadow ray both
    // through it). Within 1e-3: a ray continued from a crossing lies on the
    // same line up to the rounding of the crossing point, which at grazing
    // incidence on the distant floor moves its hit by up to ~2e-4 relative.
    let tinted = objects.replace("material = \"vacuum\"", "material = \"tint\"");
    let text = format!(
        "{}{tinted}[[material]]\nname = \"tint\"\ntype = \"glass\"\nior = 1.0\nalbedo = [0.5, 0.5, 0.5]\n",
        base.replace("spp = 16", "spp = 1\nfilter = \"point\"\nindirect = false")
    );
    let tinted = render(&device, &queue, &load(&text)).image();
    let clear = render(
        &device,
        &queue,
        &load(&base.replace("spp = 16", "spp = 1\nfilter = \"point\"\nindirect = false")),
    )
    .image();
    let mut seen = [0usize; 3];
    for (t, c) in tinted.pixels.iter().zip(&clear.pixels) {
        if c[1] == 0.0 {
            assert_eq!(t[1], 0.0);
            continue;
        }
        let ratio = t[1] / c[1];
        let k = [1.0f32, 0.25, 0.0625].iter().position(|f| (ratio - f).abs() < 1e-3 * f);
        let k = k.unwrap_or_else(|| panic!("tinted/clear ratio {ratio}: {t:?} vs {c:?}"));
        seen[k] += 1;
    }
    assert!(seen.iter().all(|&n| n > 0), "ratios 1, 1/4, 1/16 seen {seen:?} times");
}

/// Case 3: total internal reflection. The camera sits inside glass (below a
/// plane whose normal points up, out of the glass) and looks up: rays beyond
/// the critical angle asin(1/1.5) reflect with weight exactly 1 and escape to
/// the background 1; rays inside it reflect with probability F or leave with
/// radiance scaled by η² = 2.25 (radiance in a medium of index n is n² times
/// larger), so their mean is F + 2.25(1 − F), checked by a chi-square over
/// pixels against the exact Fresnel equations.
#[test]
fn total_internal_reflection_has_weight_one() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("tir");
    d.write(
        "plane.obj",
        "v -1000 0 1000\nv 1000 0 1000\nv 1000 0 -1000\nv -1000 0 -1000\nf 1 2 3\nf 1 3 4\n",
    );
    let spp = 256u32;
    let text = format!(
        "[camera]\nposition = [0, -1, 0]\nlook_at = [0, 0, 0]\nup = [0, 0, -1]\nvfov = 120\n\
         [film]\nwidth = 24\nheight = 24\n[render]\nspp = {spp}\nfilter = \"point\"\nmax_bounces = 1\nbackground = [1, 1, 1]\n\
         [[material]]\nname = \"g\"\ntype = \"glass\"\nior = 1.5\n[[mesh]]\nfile = \"plane.obj\"\nmaterial = \"g\"\n"
    );
    let s = caustica::scene::parse_in(&text, "tir.toml", &d.0).unwrap();
    let img = render(&device, &queue, &s).image();
    let tan_half = 60f64.to_radians().tan();
    let (mut tir, mut chi2, mut dof) = (0, 0.0, 0);
    for y in 0..24 {
        for x in 0..24 {
            let sx = (2.0 * (x as f64 + 0.5) / 24.0 - 1.0) * tan_half;
            let sy = (1.0 - 2.0 * (y as f64 + 0.5) / 24.0) * tan_half;
            let cos_i = 1.0 / (1.0 + sx * sx + sy * sy).sqrt();
            let v = f64::from(img.get(x, y)[1]);
            let sin2_t = (1.0 - cos_i * cos_i) * 1.5 * 1.5;
            if sin2_t >= 1.0 {
                if sin2_t > 1.0 + 1e-4 {
                    assert_eq!(v, 1.0, "pixel ({x}, {y}) beyond the critical angle");
                    tir += 1;
                }
                continue;
            }
            let cos_t = (1.0 - sin2_t).sqrt();
            let eta = 1.0 / 1.5;
            let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
            let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
            let f = 0.5 * (rs * rs + rp * rp);
            let mean = f + 2.25 * (1.0 - f);
            let var = f * (1.0 - f) * 1.25 * 1.25 / f64::from(spp);
            if var > 1e-6 {
                chi2 += (v - mean).powi(2) / var;
                dof += 1;
            }
        }
    }
    assert!(tir > 100 && dof > 100, "{tir} TIR pixels, {dof} refracting pixels");
    eprintln!(
        "TIR: {tir} pixels exactly 1; refraction chi²/dof = {:.3} over {dof}",
        chi2 / f64::from(dof)
    );
    // chi²/dof of independent pixels has std √(2/dof) ≈ 0.1 here: 1.5 is
    // about five standard deviations above its mean 1.
    assert!(chi2 / f64::from(dof) < 1.5, "chi²/dof = {}", chi2 / f64::from(dof));
}

/// Case 13: long paths through nested glass (a bead of ior 1.5 inside a
/// ball of water, its exterior_ior 1.33) at max_bounces 64 in a furnace:
/// every sample finite, and energy conserved within 1e-3 (interfaces are
/// lossless; paths cut at 64 bounces carry next to nothing).
#[test]
fn nested_glass_at_64_bounces() {
    let Some((device, queue)) = gpu() else { return };
    let text = "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nvfov = 40\n[film]\nwidth = 32\nheight = 32\n\
                [render]\nspp = 64\nmax_bounces = 64\nbackground = [1, 1, 1]\n\
                [[material]]\nname = \"water\"\ntype = \"glass\"\nior = 1.33\n\
                [[material]]\nname = \"bead\"\ntype = \"glass\"\nior = 1.5\nexterior_ior = 1.33\n\
                [[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"water\"\n\
                [[sphere]]\ncenter = [0.2, 0.1, 0]\nradius = 0.5\nmaterial = \"bead\"\n";
    let acc = render(&device, &queue, &scene(text));
    let img = acc.image();
    assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
    let mean = mean_green(&img);
    eprintln!("nested glass furnace: mean {mean}");
    assert!((mean - 1.0).abs() < 1e-3, "nested glass furnace: mean {mean}");
}

/// A small scene with every primitive kind, for the translation and scale
/// cases: fig7's spheres and room, and an icosphere mesh.
fn moved_scene(d: &Dir, s: f64, offset: [f64; 3]) -> caustica::Scene {
    let fig7 = caustica::scene::DEFAULT_SCENE
        .replace("width = 512", "width = 48")
        .replace("height = 512", "height = 48")
        .replace("spp = 256", "spp = 8");
    let text =
        format!("{fig7}[[mesh]]\nfile = \"ico.obj\"\nmaterial = \"white\"\nscale = 6\ntranslate = [0, 20, -20]\n");
    caustica::scene::parse_in(&transformed(&text, s, offset), "moved.toml", &d.0).unwrap()
}

/// Case 4: translation invariance. The scene (camera included) moved by
/// 1e3 ... 1e7 renders the same image as at the origin. The loader stores
/// positions relative to the camera, subtracting in f64, so the f32 values
/// the GPU sees are the same (here, where the offsets are exact in f64:
/// relMSE 0 measured at every offset); without that, f32 world coordinates
/// at 1e5 have a spacing of 0.008 and spawn offsets of ~2 units.
#[test]
fn translation_leaves_the_image_unchanged() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("moved");
    d.write("ico.obj", icosphere(2));
    let origin = render(&device, &queue, &moved_scene(&d, 1.0, [0.0; 3])).image();
    for offset in [1e3, 1e4, 1e5, 1e7] {
        let moved = render(
            &device,
            &queue,
            &moved_scene(&d, 1.0, [offset, -0.7 * offset, 0.3 * offset]),
        )
        .image();
        let e = rel_mse(&moved, &origin);
        eprintln!("translation by {offset:e}: relMSE {e:e}");
        assert!(e < 1e-9, "moved by {offset:e}: relMSE {e}");
    }
}

/// Case 5: scale. The scene at scale 1e-3 and 1e3 (light power × s²)
/// renders the same image with the same seed: only the rounding of the
/// scaled positions differs (1e±3 is not a power of two), which moves a
/// few paths at silhouettes; measured relMSE 7e-9 and 3e-9, bounded at 1e-4
/// (far below the noise of the image itself, ~1e-1 at 8 spp, which a change
/// in the paths' random numbers would show).
#[test]
fn scaling_leaves_the_image_unchanged() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("scaled");
    d.write("ico.obj", icosphere(2));
    let unit = render(&device, &queue, &moved_scene(&d, 1.0, [0.0; 3])).image();
    for s in [1e-3, 1e3] {
        let scaled = render(&device, &queue, &moved_scene(&d, s, [0.0; 3])).image();
        let e = rel_mse(&scaled, &unit);
        eprintln!("scale {s:e}: relMSE {e:e}");
        assert!(e < 1e-4, "scale {s:e}: relMSE {e}");
    }
}

/// fig7's room with walls of radius `r` (their near caps at the same planes
/// x = ±60, y = −10 and 60, z = ±60), direct light only, pixel centres.
fn room(r: f64, size: u32) -> caustica::Scene {
    let mut text = caustica::scene::DEFAULT_SCENE
        .replace("width = 512", &format!("width = {size}"))
        .replace("height = 512", &format!("height = {size}"))
        .replace("spp = 256", "spp = 1\nfilter = \"point\"\nindirect = false");
    for (old_c, old_r, new_c) in [
        ("[0, 1000, 0]", "940", format!("[0, {}, 0]", 60.0 + r)),
        ("[0, -1000, 0]", "990", format!("[0, {}, 0]", -10.0 - r)),
        ("[0, 0, -1000]", "940", format!("[0, 0, {}]", -60.0 - r)),
        ("[0, 0, 1000]", "940", format!("[0, 0, {}]", 60.0 + r)),
        ("[-1000, 0, 0]", "940", format!("[{}, 0, 0]", -60.0 - r)),
        ("[1000, 0, 0]", "940", format!("[{}, 0, 0]", 60.0 + r)),
    ] {
        text = text.replace(
            &format!("center = {old_c}\nradius = {old_r}"),
            &format!("center = {new_c}\nradius = {r}"),
        );
    }
    assert_eq!(text.matches(&format!("radius = {r}\n")).count(), 6);
    scene(&text)
}

/// Case 6 (walls): walls of radius 1e5 (smallpt style) and 1e6 render like
/// the radius-940 ones: every diffuse pixel matches the f64 closed form of
/// direct light, no black speckle (acne) and no hole (background), within
/// direct::TOLERANCE (what bounds it is said there; measured 3e-5 at every
/// radius, since the sphere test's constant term is accurate for walls and
/// hit points next to the camera are taken along the ray).
#[test]
fn huge_spheres_render_flat_walls() {
    let Some((device, queue)) = gpu() else { return };
    for r in [940.0, 1e5, 1e6] {
        let s = room(r, 64);
        let img = render(&device, &queue, &s).image();
        let c = direct::assert_matches(&format!("walls of radius {r:e}"), &s, &img, 2500);
        assert!(c.max_rel < direct::TOLERANCE, "walls of radius {r:e}: {c:?}");
    }
}

/// Case 6 (tiny): a sphere of radius 1e-3 seen from 1e3 away through a
/// camera of vfov 1.9e-4° (it fills 60% of the frame height) is round: each
/// pixel-centre ray hits it exactly when its f64 impact parameter is below
/// the radius, except within 1e-3 of the silhouette (where the f32 inputs,
/// ~16 ulps of the distance across, cannot decide).
#[test]
fn tiny_far_sphere_is_round() {
    let Some((device, queue)) = gpu() else { return };
    let n = 64u32;
    let tan_half = 1e-6f64 / 0.6;
    let vfov = 2.0 * tan_half.atan().to_degrees();
    let text = format!(
        "[camera]\nposition = [0, 0, 1000]\nlook_at = [0, 0, 0]\nvfov = {vfov:e}\n[film]\nwidth = {n}\nheight = {n}\n\
         [render]\nspp = 1\nfilter = \"point\"\nindirect = false\n\
         [[material]]\nname = \"m\"\ntype = \"diffuse\"\n[[sphere]]\ncenter = [0, 0, 0]\nradius = 1e-3\nmaterial = \"m\"\n\
         [[light]]\ntype = \"point\"\nposition = [0, 0, 1000]\npower = 1e7\n"
    );
    let s = scene(&text);
    let img = render(&device, &queue, &s).image();
    let (mut hits, mut decided) = (0, 0);
    for y in 0..n {
        for x in 0..n {
            let sx = (2.0 * (f64::from(x) + 0.5) / f64::from(n) - 1.0) * tan_half;
            let sy = (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(n)) * tan_half;
            // Impact parameter of the ray from (0, 0, 1000) along (sx, sy, −1).
            let rho = 1000.0 * (sx * sx + sy * sy).sqrt() / (1.0 + sx * sx + sy * sy).sqrt() / 1e-3;
            if (rho - 1.0).abs() < 1e-3 {
                continue;
            }
            decided += 1;
            let hit = img.get(x, y)[0] > 0.0;
            assert_eq!(hit, rho < 1.0, "pixel ({x}, {y}), impact parameter {rho} radii");
            hits += usize::from(hit);
        }
    }
    eprintln!("tiny far sphere: {hits} hits of {decided} decided pixels, all as the f64 answer");
    // The disk covers π·0.3² of the frame: ~1160 of 4096 pixels; ±60 allows
    // for the ~120 pixels of the silhouette band the check above skips.
    assert!(
        decided > 4000 && (1100..1220).contains(&hits),
        "{hits} hits of {decided}"
    );
}

/// Case 7: camera rays at 89.9° (± 0.025°) to a plane 1 unit below the
/// camera, meeting it 460-760 units away: every pixel matches the f64
/// closed form within 1e-3 (no acne stripes, no black speckles).
#[test]
fn grazing_rays_show_no_acne() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("grazing");
    d.write(
        "plane.obj",
        "v -10000 0 10000\nv 10000 0 10000\nv 10000 0 -10000\nv -10000 0 -10000\nf 1 2 3\nf 1 3 4\n",
    );
    let far = 1.0 / 0.1f64.to_radians().tan();
    let text = format!(
        "[camera]\nposition = [0, 1, 0]\nlook_at = [0, 0, {}]\nvfov = 0.05\n[film]\nwidth = 64\nheight = 32\n\
         [render]\nspp = 1\nfilter = \"point\"\nindirect = false\n\
         [[material]]\nname = \"m\"\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
         [[mesh]]\nfile = \"plane.obj\"\nmaterial = \"m\"\n\
         [[light]]\ntype = \"point\"\nposition = [0.5, 100, {}]\npower = 1e6\n",
        -far, -far
    );
    let s = caustica::scene::parse_in(&text, "grazing.toml", &d.0).unwrap();
    let img = render(&device, &queue, &s).image();
    let c = direct::assert_matches("grazing plane", &s, &img, 1900);
    assert!(c.max_rel < direct::TOLERANCE, "{c:?}");
}

/// Case 8: a diffuse sphere lit by a point light 1e-4 above its surface
/// (a lit cap of radius 0.014, radiance up to ~1e8 times that at unit
/// distance) and by one exactly on it (which lights nothing: every chord from a
/// point of a sphere runs below its tangent plane): finite, and every
/// pixel as the f64 closed form says, so no black speckles in the cap. The
/// tolerance per pixel is 1e-3 or the f32 rounding bound of cos θ where
/// larger (L − p cancels near the light; measured at most 1.7e-3).
#[test]
fn lights_next_to_a_surface() {
    let Some((device, queue)) = gpu() else { return };
    for (height, lit) in [(1e-4, true), (0.0, false)] {
        let text = format!(
            "[camera]\nposition = [0, 1.02, 0.02]\nlook_at = [0, 1, 0]\nvfov = 60\n[film]\nwidth = 48\nheight = 48\n\
             [render]\nspp = 1\nfilter = \"point\"\nindirect = false\n\
             [[material]]\nname = \"m\"\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
             [[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n\
             [[light]]\ntype = \"point\"\nposition = [0, {}, 0]\npower = 1\n",
            1.0 + height
        );
        let s = scene(&text);
        let img = render(&device, &queue, &s).image();
        assert!(img.pixels.iter().flatten().all(|v| v.is_finite()));
        direct::assert_matches(&format!("light {height:e} above the surface"), &s, &img, 2000);
        let lit_pixels = img.pixels.iter().filter(|p| p[0] > 0.0).count();
        assert_eq!(lit_pixels > 200, lit, "{lit_pixels} lit pixels");
    }
}

/// Case 8 (acne): the seed's figure 2 (a sphere in the room, one light,
/// shadows): every unambiguous pixel matches the f64 closed form within
/// 1e-3, so no lit pixel is shadowed by its own surface (acne count 0).
#[test]
fn no_shadow_acne_on_fig2() {
    let Some((device, queue)) = gpu() else { return };
    let mut s = repo_scene("fig2");
    s.film.width = 128;
    s.film.height = 128;
    let img = render(&device, &queue, &s).image();
    let c = direct::assert_matches("fig2", &s, &img, 15000);
    assert!(c.max_rel < direct::TOLERANCE, "{c:?}");
}

/// Case 9: watertightness. Rays from inside a closed icosphere (5,120
/// triangles) aimed exactly at its vertices and at points of its edges
/// (the f32 values the GPU holds): none of 1e5 escapes, at the origin, at
/// (0.3, 100.7, −5.1), and scaled ×10 at (1e3, −2e3, 5e2) (world
/// coordinates: the camera stays at the origin). Axis-parallel rays (two
/// zero direction components) hit the triangle that rays jittered by 1e-6
/// hit, or one at the same distance (a shared edge).
#[test]
fn icosphere_is_watertight_at_every_placement() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("watertight");
    d.write("ico.obj", icosphere(4));
    let mut rand = Rand(0x1234_5678_9abc_def1);
    for (translate, scale) in [
        ([0.0, 0.0, 0.0], 1.0),
        ([0.3, 100.7, -5.1], 1.0),
        ([1e3, -2e3, 5e2], 10.0),
    ] {
        let text = format!(
            "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\n[[material]]\nname = \"m\"\ntype = \"diffuse\"\n\
             [[mesh]]\nfile = \"ico.obj\"\nmaterial = \"m\"\ntranslate = {translate:?}\nscale = {scale}\n"
        );
        let s = caustica::scene::parse_in(&text, "watertight.toml", &d.0).unwrap();
        let m = &s.meshes[0];
        assert_eq!(m.triangles.len(), 5120);
        let center = Vec3::from(translate.map(|c| c as f32));
        let ray = |origin: Vec3, target: Vec3| GpuProbeRay {
            origin: origin.to_array(),
            t_max: f32::MAX,
            dir: (target - origin).normalize().to_array(),
            _pad0: 0,
        };
        let mut rays = Vec::with_capacity(100_000);
        while rays.len() < 100_000 {
            // An origin well inside (within half the radius of the centre).
            let origin = center + rand.v(-0.28, 0.28) * scale as f32;
            let t = m.triangles[(rand.f() * m.triangles.len() as f32) as usize % m.triangles.len()];
            let (a, b) = (m.positions[t[0] as usize], m.positions[t[1] as usize]);
            // Half the rays at a vertex, half at a point of an edge.
            let target = if rays.len() % 2 == 0 { a } else { a.lerp(b, rand.f()) };
            rays.push(ray(origin, target));
        }
        let flat = caustica::flatten::flatten(&s);
        let hits = probe(&device, &queue, &s, &flat, &rays).unwrap();
        let escapes = hits.iter().filter(|h| h.kind == 0).count();
        assert_eq!(escapes, 0, "at {translate:?} ×{scale}: {escapes} of 1e5 rays escaped");

        // Axis-parallel rays against jittered ones.
        let mut axis = Vec::new();
        let mut jittered = Vec::new();
        for k in 0..6000 {
            let origin = center + rand.v(-0.28, 0.28) * scale as f32;
            let mut dir = Vec3::ZERO;
            dir[k % 3] = if k % 2 == 0 { 1.0 } else { -1.0 };
            axis.push(ray(origin, origin + dir));
            let jitter = dir + Vec3::splat(1e-6) - Vec3::splat(1e-6) * dir.abs();
            jittered.push(ray(origin, origin + jitter));
        }
        let a = probe(&device, &queue, &s, &flat, &axis).unwrap();
        let j = probe(&device, &queue, &s, &flat, &jittered).unwrap();
        for (k, (a, j)) in a.iter().zip(&j).enumerate() {
            assert!(a.kind == 2 && j.kind == 2, "axis ray {k} escaped: {a:?} {j:?}");
            // 1e-6 of jitter moves the hit by ~1e-6 of its distance.
            assert!(
                a.prim == j.prim || (a.t - j.t).abs() <= 1e-5 * a.t,
                "axis ray {k}: triangle {} at {} vs {} at {}",
                a.prim,
                a.t,
                j.prim,
                j.t
            );
        }
    }
}

/// Case 9 (box): a closed box (12 triangles) around the camera with the
/// only light outside, just past one of its edges, and a black background:
/// every path and shadow ray stays inside, so the image is exactly 0.
#[test]
fn closed_box_with_light_outside_is_black() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("box");
    d.write(
        "box.obj",
        "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n\
         f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n",
    );
    let text =
        "[camera]\nposition = [0.2, -0.3, 0.5]\nlook_at = [1, 1, 0]\nvfov = 100\n[film]\nwidth = 48\nheight = 48\n\
                [render]\nspp = 16\n[[material]]\nname = \"m\"\ntype = \"diffuse\"\nalbedo = [0.9, 0.9, 0.9]\n\
                [[mesh]]\nfile = \"box.obj\"\nmaterial = \"m\"\n\
                [[light]]\ntype = \"point\"\nposition = [1.0001, 1.0001, 0.3]\npower = 1e6\n\
                [[light]]\ntype = \"point\"\nposition = [-1.00001, 0, 0]\npower = 1e6\n";
    let s = caustica::scene::parse_in(text, "box.toml", &d.0).unwrap();
    let img = render(&device, &queue, &s).image();
    let lit = img.pixels.iter().filter(|p| p.iter().any(|&c| c != 0.0)).count();
    assert_eq!(lit, 0, "{lit} pixels received light from outside the box");
}

/// Case 10 (coincident spheres): two identical spheres, of different
/// materials, render as the first alone: their hits tie bit for bit (the
/// first tested wins), and a ray leaving one never hits the other at its
/// own surface (self-exclusion, conservative roots).
#[test]
fn coincident_spheres_render_as_one() {
    let Some((device, queue)) = gpu() else { return };
    // Seen from 4 and from 1000 units away (vfov narrowed to keep the view):
    // far from the camera, spawn points carry larger rounding errors.
    for dist in [4.0f64, 1000.0] {
        let base = format!(
            "[camera]\nposition = [0, {}, {dist}]\nlook_at = [0, 0, 0]\nvfov = {}\n[film]\nwidth = 32\nheight = 32\n\
             [render]\nspp = 16\nbackground = [0.2, 0.2, 0.2]\n\
             [[material]]\nname = \"a\"\ntype = \"diffuse\"\nalbedo = [0.7, 0.5, 0.3]\n\
             [[material]]\nname = \"b\"\ntype = \"diffuse\"\nalbedo = [0.1, 0.9, 0.1]\n\
             [[sphere]]\ncenter = [0, -1000, 0]\nradius = 999\nmaterial = \"b\"\n\
             [[light]]\ntype = \"point\"\nposition = [2, 3, 2]\npower = 100\n\
             [[sphere]]\ncenter = [0.1, 0.2, 0.3]\nradius = 0.9\nmaterial = \"a\"\n",
            dist / 4.0,
            240.0 / dist
        );
        let one = render(&device, &queue, &scene(&base)).image();
        let two = render(
            &device,
            &queue,
            &scene(&format!(
                "{base}[[sphere]]\ncenter = [0.1, 0.2, 0.3]\nradius = 0.9\nmaterial = \"b\"\n"
            )),
        )
        .image();
        // Same paths: equal up to the rounding of merging dispatch means (the
        // dispatch sizes follow timing), ~1e-7.
        let differ: Vec<_> = (0..one.pixels.len())
            .filter(|&i| (0..3).any(|c| (one.pixels[i][c] - two.pixels[i][c]).abs() > 1e-6 * one.pixels[i][c]))
            .collect();
        assert!(
            differ.is_empty(),
            "seen from {dist}: a coincident second sphere changed {} pixels, e.g. {:?}: {:?} vs {:?}",
            differ.len(),
            differ.first(),
            differ.first().map(|&i| one.pixels[i]),
            differ.first().map(|&i| two.pixels[i])
        );
    }
}

/// Case 10 (camera inside a sphere): inside a closed diffuse sphere of
/// albedo ρ with a point light at its centre, every wall point gets direct
/// irradiance E₀ = I/R², and interreflection inside a sphere is uniform, so
/// every pixel reads L = ρE₀/(π(1 − ρ)) (direct only: ρE₀/π exactly).
#[test]
fn camera_inside_a_sphere_sees_the_closed_form() {
    let Some((device, queue)) = gpu() else { return };
    let (rho, r, power) = (0.5f64, 2.0f64, 100.0f64);
    let text = |indirect: bool, spp: u32| {
        format!(
            "[camera]\nposition = [0.3, 0.2, 0.1]\nlook_at = [1, 0, -1]\nvfov = 90\n[film]\nwidth = 32\nheight = 32\n\
             [render]\nspp = {spp}\nfilter = \"point\"\nindirect = {indirect}\n\
             [[material]]\nname = \"m\"\ntype = \"diffuse\"\nalbedo = [{rho}, {rho}, {rho}]\n\
             [[sphere]]\ncenter = [0, 0, 0]\nradius = {r}\nmaterial = \"m\"\n\
             [[light]]\ntype = \"point\"\nposition = [0, 0, 0]\npower = {power}\n"
        )
    };
    let e0 = power / (4.0 * std::f64::consts::PI) / (r * r);
    let direct = render(&device, &queue, &scene(&text(false, 1))).image();
    let want = rho * e0 / std::f64::consts::PI;
    for p in &direct.pixels {
        // f32 rounding of I, of the normal and of 1/d².
        assert!(
            (f64::from(p[1]) - want).abs() < 1e-5 * want,
            "direct {} vs {want}",
            p[1]
        );
    }
    let full = render(&device, &queue, &scene(&text(true, 64))).image();
    let want = rho * e0 / (std::f64::consts::PI * (1.0 - rho));
    let mean = mean_green(&full);
    eprintln!("camera inside a sphere: mean {mean}, closed form {want}");
    // Paths of mean length 2 with Russian roulette: per-sample std ≲ L, so
    // the mean over 65,536 samples has std ≲ 0.4% of L; 2% is 5σ.
    assert!((mean - want).abs() < 2e-2 * want, "mean {mean} vs {want}");
}

/// Case 12: accumulation past 2^24 samples. A pixel of constant radiance
/// (background 0.7, not a dyadic number) resumed at 2^24 + 5 samples per
/// half stream, then given 64 more, stays exactly at its value: the
/// running mean moves by (x − mean)·k/n = 0. (A running f32 sum stops
/// growing at 2^24·0.7·2: adding 0.7 to it rounds away.)
#[test]
fn constant_pixel_stays_exact_past_2_pow_24() {
    let Some((device, queue)) = gpu() else { return };
    let s = scene(
        "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\n[film]\nwidth = 2\nheight = 2\n\
         [render]\nspp = 4\nbackground = [0.7, 0.7, 0.7]\n",
    );
    let mut r = caustica::Renderer::new(&device, &queue, &s).unwrap();
    r.accumulate(4).unwrap();
    let mut acc = r.read_back().unwrap();
    let value = 0.7f32;
    assert!(acc.image().pixels.iter().all(|p| *p == [value; 3]));
    let base = (1u32 << 24) + 5;
    for rec in acc.even.iter_mut().chain(acc.odd.iter_mut()) {
        rec.count = base;
    }
    acc.samples = 2 * base;
    acc.ranges = vec![caustica::state::SampleRange {
        seed: s.render.seed,
        first: 0,
        end: 2 * base,
    }];
    let state = caustica::state::State {
        fingerprint: r.fingerprint(),
        exposure: 1.0,
        gamma: 2.2,
        acc,
    };
    r.resume(&state).unwrap();
    for _ in 0..2 {
        r.accumulate(32).unwrap();
    }
    let after = r.read_back().unwrap();
    assert_eq!(after.samples, 2 * base + 64);
    for i in 0..4 {
        assert_eq!((after.even[i].count, after.odd[i].count), (base + 32, base + 32));
        assert_eq!(after.even[i].mean, [value; 3]);
        assert_eq!(after.odd[i].mean, [value; 3]);
    }
    assert!(after.image().pixels.iter().all(|p| *p == [value; 3]));
    // What a sum would do: 2^25·0.7 + 0.7 in f32 is 2^25·0.7 again.
    let sum = (2.0f32 * (1u32 << 24) as f32) * value;
    assert_eq!(sum + value, sum);
}

/// Case 12 (error over 1e6 samples): the shader's accumulation arithmetic
/// (per-dispatch running mean of k samples in registers, merged into the
/// stored mean with weight k/(n + k); accum.wgsl `accumulate_record`),
/// replayed in f32 on 1e6 samples of a heavy-tailed positive distribution
/// in dispatches of 32, split into half streams by sample parity: the
/// final mean is within 1e-5 relative of the f64 mean (measured 1.3e-6;
/// 1e-5 is the random walk of one rounding per merge, √31,250·ε ≈ 1e-5).
/// A plain f32 running sum of the same samples is printed for contrast.
#[test]
fn running_means_keep_1e6_samples_accurate() {
    let mut rand = Rand(0x2545_f491_4f6c_dd1d);
    let (mut exact, mut naive) = (0.0f64, 0.0f32);
    let mut stored = [(0.0f32, 0u32); 2];
    let n = 1_000_000u32;
    let k = 32u32;
    for dispatch in 0..n / k {
        let mut local = [(0.0f32, 0u32); 2];
        for j in 0..k {
            // 1/u² for u in (0, 1]: mean-heavy with rare large samples.
            let u = 1.0 - rand.f() * 0.999;
            let x = 0.3 / (u * u);
            exact += f64::from(x);
            naive += x;
            let h = ((dispatch * k + j) & 1) as usize;
            local[h].1 += 1;
            local[h].0 += (x - local[h].0) / local[h].1 as f32;
        }
        for h in 0..2 {
            let (m, c) = local[h];
            let total = stored[h].1 + c;
            stored[h].0 += (m - stored[h].0) * (c as f32 / total as f32);
            stored[h].1 = total;
        }
    }
    let exact = exact / f64::from(n);
    let mean = (f64::from(stored[0].0) * f64::from(stored[0].1) + f64::from(stored[1].0) * f64::from(stored[1].1))
        / f64::from(n);
    let err = (mean / exact - 1.0).abs();
    let naive_err = (f64::from(naive) / f64::from(n) / exact - 1.0).abs();
    eprintln!("1e6 samples: running means off by {err:e}, an f32 running sum by {naive_err:e}");
    assert!(err < 1e-5, "running means off by {err:e}");
}

/// Case 10 (10k coincident triangles): a mesh of 10,000 copies of one
/// triangle traverses on the device without overflowing the fixed stack
/// (the build keeps depth logarithmic; tests/geometry.rs checks ≤ 12): rays
/// at it all hit at the same distance, rays beside it all miss, and a
/// render of it is finite and lit.
#[test]
fn ten_thousand_coincident_triangles() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("coincident");
    let mut obj = String::from("v -1 -1 0\nv 1 -1 0\nv 0 1 0\n");
    for _ in 0..10_000 {
        obj += "f 1 2 3\n";
    }
    d.write("stack.obj", obj);
    let text = "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n[film]\nwidth = 16\nheight = 16\n\
                [render]\nspp = 4\n[[material]]\nname = \"m\"\ntype = \"diffuse\"\n\
                [[mesh]]\nfile = \"stack.obj\"\nmaterial = \"m\"\n\
                [[light]]\ntype = \"point\"\nposition = [0, 0, 2]\npower = 10\n";
    let s = caustica::scene::parse_in(text, "stack.toml", &d.0).unwrap();
    assert_eq!(s.meshes[0].triangles.len(), 10_000);
    let mut rand = Rand(7);
    let rays: Vec<_> = (0..2000)
        .map(|k| {
            // Camera-relative: the camera at (0, 0, 3) is the origin.
            let target = if k % 2 == 0 {
                Vec3::new(rand.f() * 0.5 - 0.25, rand.f() * 0.5 - 0.5, -3.0)
            } else {
                Vec3::new(2.0 + rand.f(), rand.f(), -3.0)
            };
            GpuProbeRay {
                origin: [0.0; 3],
                t_max: f32::MAX,
                dir: target.normalize().to_array(),
                _pad0: 0,
            }
        })
        .collect();
    let hits = probe(&device, &queue, &s, &caustica::flatten::flatten(&s), &rays).unwrap();
    for (k, (r, h)) in rays.iter().zip(&hits).enumerate() {
        if k % 2 == 0 {
            let want = 3.0 / -r.dir[2];
            // f32 rounding of t at distance ~3 and of the direction: ~1e-7.
            assert!(
                h.kind == 2 && (h.t - want).abs() < 1e-5 * want,
                "ray {k}: {h:?}, want t {want}"
            );
        } else {
            assert_eq!(h.kind, 0, "ray {k} beside the triangle hit {h:?}");
        }
    }
    let img = render(&device, &queue, &s).image();
    assert!(img.get(8, 9)[0] > 0.0, "the stack is lit");
}

/// Case 12 (1e6 samples on the device): one pixel (box filter, 0.5° wide)
/// on a plane lit by a point light, 1e6 samples in 31,250 dispatches of 32,
/// against the f64 integral of the closed form over the pixel (a 1000²
/// midpoint grid): within 1e-4 relative. The radiance varies ~1% across the
/// pixel, so Monte Carlo noise is ~5e-6; what is left is accumulation error.
#[test]
fn million_samples_on_the_device_match_the_integral() {
    let Some((device, queue)) = gpu() else { return };
    let d = Dir::new("million");
    d.write(
        "plane.obj",
        "v -100 -100 0\nv 100 -100 0\nv 100 100 0\nv -100 100 0\nf 1 2 3\nf 1 3 4\n",
    );
    let (eye, light, power, albedo) = (DVec3::new(0.0, -2.0, 5.0), DVec3::new(1.0, 1.0, 3.0), 100.0, 0.5);
    let text = format!(
        "[camera]\nposition = {:?}\nlook_at = [0, 0, 0]\nvfov = 0.5\n[film]\nwidth = 1\nheight = 1\n\
         [render]\nspp = 1\nindirect = false\n[[material]]\nname = \"m\"\ntype = \"diffuse\"\nalbedo = [{albedo}, {albedo}, {albedo}]\n\
         [[mesh]]\nfile = \"plane.obj\"\nmaterial = \"m\"\n\
         [[light]]\ntype = \"point\"\nposition = {:?}\npower = {power}\n",
        eye.to_array(),
        light.to_array()
    );
    let s = caustica::scene::parse_in(&text, "million.toml", &d.0).unwrap();
    let mut r = caustica::Renderer::new(&device, &queue, &s).unwrap();
    for _ in 0..31_250 {
        r.accumulate(32).unwrap();
    }
    let acc = r.read_back().unwrap();
    assert_eq!((acc.count(0), acc.nonfinite), (1_000_000, 0));
    let got = f64::from(acc.image().pixels[0][0]);
    // The closed form over the pixel: camera basis as documented.
    let fwd = (-eye).normalize();
    let right = fwd.cross(DVec3::Y).normalize();
    let up = right.cross(fwd);
    let tan_half = (0.25f64).to_radians().tan();
    let n = 1000;
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let sx = (2.0 * (i as f64 + 0.5) / n as f64 - 1.0) * tan_half;
            let sy = (2.0 * (j as f64 + 0.5) / n as f64 - 1.0) * tan_half;
            let dir = (fwd + sx * right + sy * up).normalize();
            let p = eye + dir * (-eye.z / dir.z);
            let to = light - p;
            sum += albedo / std::f64::consts::PI * power / (4.0 * std::f64::consts::PI) * to.z / to.length().powi(3);
        }
    }
    let want = sum / (n * n) as f64;
    let err = (got / want - 1.0).abs();
    eprintln!("1e6 samples on the device: {got} vs the integral {want}: relative error {err:e}");
    assert!(err < 1e-4, "relative error {err:e}");
}

/// Case 6 (close to a huge sphere): a camera 0.05 above a floor sphere of
/// radius 1e5 (and 1e6), looking down at 30°, sees the floor as the f64
/// closed form says within direct::TOLERANCE (measured 4e-7): hits a few
/// units away on a sphere a million times larger are resolved, not
/// mistaken for rounding.
#[test]
fn camera_close_to_a_huge_sphere() {
    let Some((device, queue)) = gpu() else { return };
    for r in [1e5, 1e6] {
        let text = format!(
            "[camera]\nposition = [0.3, 0.05, 0.2]\nlook_at = [0.3, -0.45, -0.666]\nvfov = 40\n[film]\nwidth = 48\nheight = 32\n\
             [render]\nspp = 1\nfilter = \"point\"\nindirect = false\n\
             [[material]]\nname = \"m\"\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
             [[sphere]]\ncenter = [0, {}, 0]\nradius = {r}\nmaterial = \"m\"\n\
             [[light]]\ntype = \"point\"\nposition = [1, 2, -1]\npower = 50\n",
            -r
        );
        let s = scene(&text);
        let img = render(&device, &queue, &s).image();
        let c = direct::assert_matches(&format!("camera 0.05 above a sphere of radius {r:e}"), &s, &img, 1000);
        assert!(c.max_rel < direct::TOLERANCE, "radius {r:e}: {c:?}");
    }
}
