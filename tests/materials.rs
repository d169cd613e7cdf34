//! The microfacet materials and the environment light on the device:
//! each rough BSDF's sample agrees with its own eval and pdf; white
//! furnaces of single interactions against the host's quadrature (the
//! energy a GGX surface keeps, per alpha); the visible-normal sampler and
//! the environment's distribution by chi-square; the map's texels where
//! Mitsuba's envmap puts them; an env-lit diffuse sphere against its closed
//! form; the three light-sampling strategies agreeing under a sky.

mod common;

use std::f64::consts::PI;

use glam::{DVec3, Vec3};

use caustica::gpu::constants::{SAMPLE_BSDF, SAMPLE_ENVIRONMENT, SAMPLE_RECIPROCITY};
use caustica::microfacet;
use caustica::sample_test::{draw, GpuSampleQuery};
use caustica::scene::Distribution;

/// Samples per draw.
const N: u32 = 1 << 17;

fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// A scene of one sphere per material (the sampling kernel reads only the
/// materials), camera at the origin.
fn scene(materials: &str, extra: &str) -> caustica::Scene {
    let mut text =
        String::from("[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\n[film]\nwidth = 1\nheight = 1\n");
    text.push_str(extra);
    text.push_str(materials);
    let names: Vec<&str> = materials
        .lines()
        .filter_map(|l| l.strip_prefix("name = \""))
        .map(|l| l.trim_end_matches('"'))
        .collect();
    for (i, name) in names.iter().enumerate() {
        text.push_str(&format!(
            "[[sphere]]\ncenter = [{}, 0, -5]\nradius = 1\nmaterial = \"{name}\"\n",
            3 * i
        ));
    }
    common::scene(&text)
}

const MATERIALS: &str = "\
[[material]]\nname = \"gold\"\ntype = \"conductor\"\neta = [0.143, 0.374, 1.442]\nk = [3.983, 2.385, 1.603]\nalpha = 0.3\n\
[[material]]\nname = \"frosted\"\ntype = \"glass\"\nior = 1.5\nalpha = 0.3\n\
[[material]]\nname = \"plastic\"\ntype = \"plastic\"\nalbedo = [0.2, 0.4, 0.8]\n\
[[material]]\nname = \"roughplastic\"\ntype = \"plastic\"\nalbedo = [0.2, 0.4, 0.8]\nalpha = 0.2\n\
[[material]]\nname = \"compensated\"\ntype = \"conductor\"\neta = [0.143, 0.374, 1.442]\nk = [3.983, 2.385, 1.603]\nalpha = 0.6\nenergy_compensation = true\n\
[[material]]\nname = \"bgold\"\ntype = \"conductor\"\neta = [0.143, 0.374, 1.442]\nk = [3.983, 2.385, 1.603]\nalpha = 0.3\ndistribution = \"beckmann\"\n\
[[material]]\nname = \"bfrosted\"\ntype = \"glass\"\nior = 1.5\nalpha = 0.3\ndistribution = \"beckmann\"\n\
[[material]]\nname = \"broughplastic\"\ntype = \"plastic\"\nalbedo = [0.2, 0.4, 0.8]\nalpha = 0.2\ndistribution = \"beckmann\"\n";

/// Each of MATERIALS seen from `outside` (a unit direction on the normal's
/// side), the rough glass from inside too: (name, material index, wo).
fn cases(outside: Vec3) -> [(&'static str, u32, Vec3); 10] {
    [
        ("rough conductor", 0, outside),
        ("rough glass, outside", 1, outside),
        ("rough glass, inside", 1, -outside),
        ("smooth plastic", 2, outside),
        ("rough plastic", 3, outside),
        ("compensated conductor", 4, outside),
        ("Beckmann conductor", 5, outside),
        ("Beckmann glass, outside", 6, outside),
        ("Beckmann glass, inside", 6, -outside),
        ("Beckmann plastic", 7, outside),
    ]
}

fn bsdf_query(material: u32, n: Vec3, wo: Vec3) -> GpuSampleQuery {
    GpuSampleQuery {
        routine: SAMPLE_BSDF,
        count: N,
        // A fixed seed: the same draws every run (each chi-square fails by
        // chance with probability CHI2_ALPHA for a seed; these pass).
        seed: 1,
        material,
        n: n.to_array(),
        wo: wo.to_array(),
        ..Default::default()
    }
}

/// Every non-delta sample of a rough conductor, rough glass (from outside
/// and inside), smooth and rough plastic, GGX and Beckmann: bsdf_pdf at the sampled direction
/// is the sampled pdf, and bsdf_eval / pdf is the sample's weight (to f32
/// rounding of two routes to the same half vector: 2e-3 relative).
#[test]
fn rough_bsdfs_sample_eval_and_pdf_agree() {
    let Some((device, queue)) = common::gpu() else { return };
    let s = scene(MATERIALS, "");
    let n = Vec3::new(-0.2, 0.9, 0.3).normalize();
    let outside = Vec3::new(0.6, 0.7, -0.1).normalize();
    for (name, material, wo) in cases(outside) {
        let out = draw(&device, &queue, &s, &bsdf_query(material, n, wo)).unwrap();
        let (mut checked, mut deltas) = (0, 0);
        for o in &out {
            if o[1][3] == 1.0 {
                deltas += 1;
                continue;
            }
            let (pdf, eval_pdf) = (o[0][3], o[2][3]);
            if pdf < 1e-2 || v3(o[1]).max_element() == 0.0 {
                continue;
            }
            checked += 1;
            assert!(
                (pdf - eval_pdf).abs() <= 2e-3 * pdf,
                "{name}: pdf {pdf} vs bsdf_pdf {eval_pdf}"
            );
            for (eval, &weight) in o[2].iter().zip(&o[1]).take(3) {
                let w = eval / pdf;
                assert!(
                    (w - weight).abs() <= 2e-3 * weight.max(1e-2),
                    "{name}: eval/pdf {w} vs weight {weight}"
                );
            }
        }
        eprintln!("{name}: {checked} samples checked, {deltas} delta");
        assert!(checked > N as usize / 2, "{name}: only {checked} samples checked");
        // Only the smooth plastic has a delta lobe (its coat).
        assert_eq!(deltas > 0, name == "smooth plastic", "{name}: {deltas} delta samples");
    }
}

/// White furnaces of one interaction: the mean weight of a BSDF's samples
/// is its directional albedo ∫ f·cos dω. A rough conductor with F = 1 keeps
/// only the single-scattering energy E(μ) (the host's quadrature of the
/// same GGX), and all of it with energy compensation; a rough dielectric keeps R + T/η² from outside, R + T·η²
/// from inside (radiance crossing an interface scales by the index ratio
/// squared). Tolerance: 4 standard errors of the mean (measured from the
/// samples) plus 1e-3 for the quadrature.
#[test]
fn rough_interfaces_keep_the_single_scattering_energy() {
    let Some((device, queue)) = common::gpu() else { return };
    let n = Vec3::Y;
    for alpha in [0.05f32, 0.3, 0.7, 1.0] {
        let materials = format!(
            "[[material]]\nname = \"c\"\ntype = \"conductor\"\nalpha = {alpha}\n\
             [[material]]\nname = \"g\"\ntype = \"glass\"\nior = 1.5\nalpha = {alpha}\n\
             [[material]]\nname = \"e\"\ntype = \"conductor\"\nalpha = {alpha}\nenergy_compensation = true\n\
             [[material]]\nname = \"bc\"\ntype = \"conductor\"\nalpha = {alpha}\ndistribution = \"beckmann\"\n\
             [[material]]\nname = \"bg\"\ntype = \"glass\"\nior = 1.5\nalpha = {alpha}\ndistribution = \"beckmann\"\n"
        );
        let s = scene(&materials, "");
        for mu in [0.95f64, 0.5, 0.2] {
            let wo = Vec3::new((1.0 - mu * mu).sqrt() as f32, mu as f32, 0.0);
            let mean_weight = |material: u32, wo: Vec3| {
                let out = draw(&device, &queue, &s, &bsdf_query(material, n, wo)).unwrap();
                let w: Vec<f64> = out.iter().map(|o| f64::from(o[1][1])).collect();
                let m = w.iter().sum::<f64>() / w.len() as f64;
                let var = w.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (w.len() - 1) as f64;
                (m, (var / w.len() as f64).sqrt())
            };
            let a = f64::from(alpha);
            let e = microfacet::conductor_albedo(Distribution::Ggx, a, mu, 64);
            let (got, se) = mean_weight(0, wo);
            eprintln!(
                "conductor alpha {alpha} mu {mu}: albedo {got:.4} vs {e:.4} (energy lost {:.4})",
                1.0 - e
            );
            assert!(
                (got - e).abs() < 4.0 * se + 1e-3,
                "conductor alpha {alpha} mu {mu}: {got} vs {e}"
            );
            // Energy compensation restores all of it: 1 within the table's
            // linear interpolation of E(μ) (2e-3).
            let (got, se) = mean_weight(2, wo);
            eprintln!(
                "compensated conductor alpha {alpha} mu {mu}: albedo {got:.4} (restored {:.4})",
                got - e
            );
            assert!(
                (got - 1.0).abs() < 4.0 * se + 2e-3,
                "compensated alpha {alpha} mu {mu}: {got}"
            );
            // Beckmann's quadrature draws normals by D·cos (a rougher
            // integrand than GGX's visible normals): more nodes, 2e-3.
            for (dist, conductor, glass, nodes, quad) in [
                (Distribution::Ggx, None, 1, 64, 1e-3),
                (Distribution::Beckmann, Some(3), 4, 128, 2e-3),
            ] {
                if let Some(c) = conductor {
                    let e = microfacet::conductor_albedo(dist, a, mu, nodes);
                    let (got, se) = mean_weight(c, wo);
                    eprintln!("{dist:?} conductor alpha {alpha} mu {mu}: albedo {got:.4} vs {e:.4}");
                    assert!(
                        (got - e).abs() < 4.0 * se + quad,
                        "{dist:?} conductor alpha {alpha} mu {mu}: {got} vs {e}"
                    );
                }
                let (r, t) = microfacet::rough_dielectric_albedo(dist, a, 1.5, mu, nodes);
                let expected = r + t / 2.25;
                let (got, se) = mean_weight(glass, wo);
                eprintln!(
                    "{dist:?} glass outside alpha {alpha} mu {mu}: {got:.4} vs {expected:.4} (R {r:.4}, T {t:.4})"
                );
                assert!(
                    (got - expected).abs() < 4.0 * se + quad,
                    "{dist:?} glass outside alpha {alpha} mu {mu}: {got} vs {expected}"
                );
                let (r, t) = microfacet::rough_dielectric_albedo(dist, a, 1.0 / 1.5, mu, 2 * nodes);
                let expected = r + t * 2.25;
                let (got, se) = mean_weight(glass, -wo);
                eprintln!(
                    "{dist:?} glass inside alpha {alpha} mu {mu}: {got:.4} vs {expected:.4} (R {r:.4}, T {t:.4})"
                );
                assert!(
                    (got - expected).abs() < 4.0 * se + quad,
                    "{dist:?} glass inside alpha {alpha} mu {mu}: {got} vs {expected}"
                );
            }
        }
    }
}

/// The microfacet samplers (GGX's visible normals, Beckmann's by D·cos): a
/// rough conductor's directions binned in (cos θ, φ) about the normal
/// against the host's pdf pdf_m(m)/(4 wo·m) integrated over each bin.
#[test]
fn visible_normal_sampling_follows_its_pdf() {
    let Some((device, queue)) = common::gpu() else { return };
    let cases = [(0.5f64, 0.6f64), (0.15, 0.9), (1.0, 0.3)];
    for (dist, (alpha, mu)) in cases
        .map(|c| (Distribution::Ggx, c))
        .into_iter()
        .chain(cases.map(|c| (Distribution::Beckmann, c)))
    {
        let name = if dist == Distribution::Beckmann {
            "beckmann"
        } else {
            "ggx"
        };
        let s = scene(
            &format!("[[material]]\nname = \"c\"\ntype = \"conductor\"\nalpha = {alpha}\ndistribution = \"{name}\"\n"),
            "",
        );
        let n = DVec3::Y;
        let (t, b) = (DVec3::Z, DVec3::X);
        let wi = DVec3::new((1.0 - mu * mu).sqrt(), mu, 0.0);
        let out = draw(&device, &queue, &s, &bsdf_query(0, n.as_vec3(), wi.as_vec3())).unwrap();
        let (nc, nphi) = (16usize, 32usize);
        let bin = |d: DVec3| {
            let c = d.dot(n).clamp(0.0, 1.0);
            let phi = d.dot(b).atan2(d.dot(t)).rem_euclid(2.0 * PI);
            let i = ((c * nc as f64) as usize).min(nc - 1);
            let j = ((phi / (2.0 * PI) * nphi as f64) as usize).min(nphi - 1);
            i * nphi + j
        };
        let mut observed = vec![0.0; nc * nphi];
        let mut total = 0.0;
        for o in &out {
            if v3(o[1]).max_element() > 0.0 {
                observed[bin(v3(o[0]).as_dvec3().normalize())] += 1.0;
            }
            total += 1.0;
        }
        // The local frame (t, b, n): the pdf of a reflected direction.
        let local = |v: DVec3| DVec3::new(v.dot(t), v.dot(b), v.dot(n));
        let pdf = |wo: DVec3| {
            let (li, lo) = (local(wi), local(wo));
            let m = (li + lo).normalize();
            if li.dot(m) <= 0.0 {
                return 0.0;
            }
            dist.pdf(alpha, li, m) / (4.0 * lo.dot(m))
        };
        let sub = 16;
        let mut expected = vec![0.0; nc * nphi];
        for (k, e) in expected.iter_mut().enumerate() {
            let (i, j) = (k / nphi, k % nphi);
            let mut sum = 0.0;
            for a in 0..sub {
                for c in 0..sub {
                    let cos = (i as f64 + (a as f64 + 0.5) / sub as f64) / nc as f64;
                    let phi = (j as f64 + (c as f64 + 0.5) / sub as f64) / nphi as f64 * 2.0 * PI;
                    let sin = (1.0 - cos * cos).sqrt();
                    let d = t * (sin * phi.cos()) + b * (sin * phi.sin()) + n * cos;
                    sum += pdf(d);
                }
            }
            // dω = dcos θ dφ over the bin.
            *e = total * sum / (sub * sub) as f64 / nc as f64 * (2.0 * PI / nphi as f64);
        }
        common::chi2(&format!("{dist:?} normals alpha {alpha} mu {mu}"), &observed, &expected);
    }
}

/// Writes a small EXR environment map of known texels to `dir`.
fn write_map(dir: &common::Dir, name: &str, w: u32, h: u32, texel: impl Fn(u32, u32) -> [f32; 3]) -> String {
    let mut img = image::Rgb32FImage::new(w, h);
    for (x, y, p) in img.enumerate_pixels_mut() {
        p.0 = texel(x, y);
    }
    let path = dir.path(name);
    image::DynamicImage::ImageRgb32F(img).save(&path).unwrap();
    path.display().to_string()
}

/// A map of distinct texels, each direction at a texel centre seen through
/// a one-pixel, point-filtered camera: the radiance is that texel's value
/// exactly (u = (i + ½)/W, v = j/(H − 1), Mitsuba's envmap mapping), and
/// half-way between two texels their mean (bilinear); also rotated.
#[test]
fn environment_texels_sit_where_mitsuba_puts_them() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("env-texels");
    let (w, h) = (8u32, 5u32);
    let value = |x: u32, y: u32| [1.0 + x as f32, 1.0 + 10.0 * y as f32, 0.5];
    let map = write_map(&dir, "map.exr", w, h, value);
    let direction = |x: f64, y: f64| {
        let (phi, theta) = (2.0 * PI * (x + 0.5) / w as f64, PI * y / (h - 1) as f64);
        DVec3::new(phi.sin() * theta.sin(), theta.cos(), -phi.cos() * theta.sin())
    };
    for rotate in [[0.0, 0.0, 0.0], [0.0, 90.0, 0.0], [30.0, 0.0, 45.0]] {
        let r = glam::DMat3::from_rotation_z(f64::to_radians(rotate[2]))
            * glam::DMat3::from_rotation_y(f64::to_radians(rotate[1]))
            * glam::DMat3::from_rotation_x(f64::to_radians(rotate[0]));
        for (x, y, expected) in [
            (3.0, 1.0, value(3, 1)),
            (6.0, 2.0, value(6, 2)),
            (0.0, 3.0, value(0, 3)),
            (3.5, 2.0, [4.5, 21.0, 0.5]),
            (7.5, 1.0, [4.5, 11.0, 0.5]),
            (2.0, 2.5, [3.0, 26.0, 0.5]),
        ] {
            let d = r * direction(x, y);
            let up = if d.y.abs() > 0.9 { "[1, 0, 0]" } else { "[0, 1, 0]" };
            let s = common::scene(&format!(
                "[camera]\nposition = [0, 0, 0]\nlook_at = [{}, {}, {}]\nup = {up}\nvfov = 0.001\n\
                 [film]\nwidth = 1\nheight = 1\n[render]\nspp = 1\nfilter = \"point\"\n\
                 [environment]\nfile = \"{map}\"\nrotate = {rotate:?}\n",
                d.x, d.y, d.z
            ));
            let image = common::render(&device, &queue, &s).image();
            let got = image.get(0, 0);
            for c in 0..3 {
                assert!(
                    (got[c] - expected[c]).abs() <= 1e-3 * expected[c],
                    "rotate {rotate:?}, texel ({x}, {y}): {got:?} vs {expected:?}"
                );
            }
        }
    }
}

/// The environment's sampler: directions land in each cell between texel
/// centres in proportion to its pmf (chi-square over the cells), the pdf
/// returned is env_pdf of the direction and the host's pmf·cells/(2π² sin θ),
/// and the radiance returned is the host twin's bilinear lookup.
#[test]
fn environment_sampling_follows_its_distribution() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("env-sampling");
    let (w, h) = (16u32, 9u32);
    let mut rand = common::Rand(5);
    let mut texels = vec![[0f32; 3]; (w * h) as usize];
    for t in &mut texels {
        let v = rand.f();
        *t = [v, 0.5 * v, 0.25];
    }
    texels[(3 * w + 5) as usize] = [200.0, 150.0, 100.0];
    let map = write_map(&dir, "map.exr", w, h, |x, y| texels[(y * w + x) as usize]);
    let s = scene(
        "[[material]]\nname = \"d\"\ntype = \"diffuse\"\n",
        &format!("[environment]\nfile = \"{map}\"\nrotate = [20, 50, 0]\nscale = 2\n"),
    );
    let env = s.environment.as_ref().unwrap();
    let flat = caustica::flatten::flatten(&s);
    let q = GpuSampleQuery {
        routine: SAMPLE_ENVIRONMENT,
        count: N,
        seed: 3,
        ..Default::default()
    };
    let out = draw(&device, &queue, &s, &q).unwrap();
    let cells = (w * (h - 1)) as usize;
    let mut observed = vec![0.0; cells];
    let to_local = env.rotation.transpose();
    let mut edge_cases = 0;
    for o in &out {
        let d = v3(o[0]);
        let v = (to_local * d).as_dvec3();
        let u = v.x.atan2(-v.z) / (2.0 * PI);
        let x = (u * w as f64 - 0.5).rem_euclid(w as f64);
        let y = v.y.clamp(-1.0, 1.0).acos() / PI * (h - 1) as f64;
        let cell = (y as usize).min(h as usize - 2) * w as usize + (x as usize).min(w as usize - 1);
        observed[cell] += 1.0;
        let pdf = f64::from(o[0][3]);
        // sin θ from x and z: exact near the poles, where 1 − y² is not.
        let sin = (v.x * v.x + v.z * v.z).sqrt();
        let host = f64::from(flat.env_cells[cell].pmf) * cells as f64 / (2.0 * PI * PI * sin);
        assert!((pdf - host).abs() <= 2e-3 * host, "pdf {pdf} vs host {host}");
        // env_pdf recomputes the cell from the f32 direction: within ~1e-6
        // of a cell edge it can land in the neighbour (a weight off on a
        // set of directions of measure ~1e-5; counted below).
        if (o[1][3] - o[0][3]).abs() > 2e-3 * o[0][3] {
            edge_cases += 1;
        }
        let (got, want) = (v3(o[1]), env.radiance(d));
        // f32 direction rounding moves the lookup by ~1e-4 texel, next to
        // a texel 400 times brighter than its neighbours.
        assert!(
            (got - want).length() <= 1e-3 * want.length() + 0.1,
            "radiance {got} vs {want}"
        );
    }
    assert!(
        edge_cases <= N / 1000,
        "env_pdf disagrees with the sampled pdf {edge_cases} times"
    );
    let expected: Vec<f64> = flat.env_cells.iter().map(|c| f64::from(c.pmf) * f64::from(N)).collect();
    common::chi2("environment cells", &observed, &expected);
}

/// A diffuse sphere of albedo ρ under a constant environment L: every
/// point receives L from its whole hemisphere, so it shows ρ·L, and the sky
/// L; under each light-sampling strategy. 256 spp: the noise of a pixel's
/// mean is well under 1%; 2% allowed.
#[test]
fn env_lit_diffuse_sphere_shows_albedo_times_radiance() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("env-constant");
    let map = write_map(&dir, "grey.exr", 8, 4, |_, _| [0.7, 0.7, 0.7]);
    for strategy in ["mis", "nee", "bsdf"] {
        let s = common::scene(&format!(
            "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nvfov = 30\n\
             [film]\nwidth = 16\nheight = 16\n[render]\nspp = 256\nlight_sampling = \"{strategy}\"\n\
             [environment]\nfile = \"{map}\"\nscale = 2\n\
             [[material]]\nname = \"d\"\ntype = \"diffuse\"\nalbedo = [0.5, 0.25, 0.8]\n\
             [[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"d\"\n"
        ));
        let image = common::render(&device, &queue, &s).image();
        let centre = image.get(8, 8);
        let corner = image.get(0, 0);
        for (c, rho) in [0.5f32, 0.25, 0.8].iter().enumerate() {
            let want = rho * 1.4;
            assert!(
                (centre[c] - want).abs() < 0.02 * want,
                "{strategy}: sphere {centre:?} vs ρ·L"
            );
            assert!((corner[c] - 1.4).abs() < 1e-4, "{strategy}: sky {corner:?}");
        }
    }
}

/// The three light-sampling strategies converge to the same image of the
/// sky scene's rough spheres under a map with a broad bright lobe (a small
/// sun would leave BSDF sampling alone heavy-tailed, its mean short at any
/// affordable spp): MIS, light sampling alone and BSDF sampling alone,
/// each channel's mean within 2% (at 256 spp the three were measured
/// within 0.6% of each other, at 4096 spp within 0.1%).
#[test]
fn light_sampling_strategies_agree_under_a_sky() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("env-strategies");
    let (w, h) = (32u32, 16u32);
    let sun = DVec3::new(0.5, 0.6, 0.3).normalize();
    let map = write_map(&dir, "lobe.exr", w, h, |x, y| {
        let (phi, theta) = (2.0 * PI * (x as f64 + 0.5) / w as f64, PI * y as f64 / (h - 1) as f64);
        let d = DVec3::new(phi.sin() * theta.sin(), theta.cos(), -phi.cos() * theta.sin());
        let lobe = 20.0 * d.dot(sun).max(0.0).powi(8);
        [
            (0.5 + lobe) as f32,
            (0.6 + 0.9 * lobe) as f32,
            (0.8 + 0.7 * lobe) as f32,
        ]
    });
    let mut means = Vec::new();
    for strategy in [
        caustica::scene::LightSampling::Mis,
        caustica::scene::LightSampling::Nee,
        caustica::scene::LightSampling::Bsdf,
    ] {
        let mut s = common::repo_scene("materials-sky");
        s.environment = Some(caustica::scene::Environment::load(std::path::Path::new(&map), 1.0, Vec3::ZERO).unwrap());
        s.film.width = 32;
        s.film.height = 20;
        s.render.spp = 256;
        s.render.light_sampling = strategy;
        let image = common::render(&device, &queue, &s).image();
        let mean: [f64; 3] =
            [0, 1, 2].map(|c| image.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / image.pixels.len() as f64);
        eprintln!("{strategy:?}: mean {mean:?}");
        means.push(mean);
    }
    for m in &means[1..] {
        for c in 0..3 {
            assert!((m[c] / means[0][c] - 1.0).abs() < 0.02, "{means:?}");
        }
    }
}

/// An albedo texture on a sphere, under a constant white environment (a
/// convex diffuse surface then shows its albedo): the point at φ, θ about
/// +z shows the texel at u = φ/2π, the image's row θ/π from the top
/// (Mitsuba's sphere parametrisation), decoded from sRGB; the same texture
/// tints a rough conductor, whose furnace albedo (an F = 1 GGX) it scales.
#[test]
fn albedo_textures_map_onto_spheres_as_mitsuba_does() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("sphere-texture");
    let (w, h) = (8u32, 4u32);
    let srgb = |x: u32, y: u32| [(30 * x + 10) as u8, (60 * y + 20) as u8, 200u8];
    let mut img = image::RgbImage::new(w, h);
    for (x, y, p) in img.enumerate_pixels_mut() {
        p.0 = srgb(x, y);
    }
    let texture = dir.path("albedo.png");
    img.save(&texture).unwrap();
    let white = write_map(&dir, "white.exr", 4, 2, |_, _| [1.0; 3]);
    for (x, y) in [(0u32, 0u32), (3, 1), (5, 2), (7, 3), (2, 3)] {
        let (phi, theta) = (2.0 * PI * (x as f64 + 0.5) / w as f64, PI * (y as f64 + 0.5) / h as f64);
        let n = DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
        let eye = n * 5.0;
        let s = common::scene(&format!(
            "[camera]\nposition = [{}, {}, {}]\nlook_at = [0, 0, 0]\nup = [0, 0.3, 1]\nvfov = 0.001\n\
             [film]\nwidth = 1\nheight = 1\n[render]\nspp = 64\nfilter = \"point\"\n\
             [environment]\nfile = \"{white}\"\n\
             [[material]]\nname = \"t\"\ntype = \"diffuse\"\nalbedo = \"{}\"\n\
             [[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"t\"\n",
            eye.x,
            eye.y,
            eye.z,
            texture.display()
        ));
        let got = common::render(&device, &queue, &s).image().get(0, 0);
        let want = srgb(x, y).map(common::srgb_to_linear);
        for c in 0..3 {
            // 64 samples of a uniform white sky on a diffuse point: the
            // estimate of ρ·1 has a relative noise under 1%.
            assert!(
                (got[c] - want[c]).abs() <= 0.03 * want[c],
                "texel ({x}, {y}): {got:?} vs {want:?}"
            );
        }
    }
}

/// Reciprocity: f(wo → wi) = f(wi → wo) for every reflection (conductor,
/// plastic, rough glass reflecting), evaluated at sampled pairs (wo the
/// viewer's side, wi the light's); across a rough interface radiance
/// transport obeys f(wo → wi)/η_wo² = f(wi → wo)/η_wi² (Veach's thesis
/// §5.2: radiance is compressed by the squared index ratio). 2e-3
/// relative: f32.
#[test]
fn rough_bsdfs_are_reciprocal() {
    let Some((device, queue)) = common::gpu() else { return };
    let s = scene(MATERIALS, "");
    let n = Vec3::new(0.3, 0.8, -0.2).normalize();
    let outside = Vec3::new(-0.5, 0.6, 0.4).normalize();
    for (name, material, wo) in cases(outside) {
        let q = GpuSampleQuery {
            routine: SAMPLE_RECIPROCITY,
            ..bsdf_query(material, n, wo)
        };
        let mut checked = 0;
        for o in draw(&device, &queue, &s, &q).unwrap() {
            let (forward, back) = (v3(o[1]) / o[1][3], v3(o[2]) / o[2][3]);
            if o[0][3] == 1.0 || forward.max_element() < 1e-2 || o[1][3] < 1e-2 || o[2][3] < 1e-2 {
                continue;
            }
            let dir = v3(o[0]);
            // η of each direction's side: 1.5 inside (against n), 1 outside;
            // f(wo → wi)·(η_wi/η_wo)² = f(wi → wo).
            let eta = |d: Vec3| if d.dot(n) > 0.0 { 1.0 } else { 1.5f32 };
            let ratio = (eta(dir) / eta(wo)).powi(2);
            checked += 1;
            for c in 0..3 {
                assert!(
                    (forward[c] * ratio - back[c]).abs() <= 2e-3 * back[c],
                    "{name}: f(wo -> wi) {forward} vs f(wi -> wo) {back} (ratio {ratio})"
                );
            }
        }
        eprintln!("{name}: {checked} pairs");
        assert!(checked > 1000, "{name}: {checked} pairs");
    }
}

/// A mesh given a textured `material` (not an MTL one) keeps its file's
/// uvs: a quad's four quarters show the four texels, ρ·1 under a white
/// sky, the image's top row where v = 1 (OBJ's uvs start at the image's
/// bottom left, as Mitsuba 3 and Blender read them); with `albedo_scale`
/// (glTF's base-colour factor) each texel times it.
#[test]
fn albedo_textures_map_onto_meshes_by_their_uvs() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("mesh-texture");
    let texels = [[[200u8, 40, 30], [20, 60, 220]], [[30, 180, 40], [210, 200, 20]]];
    let mut img = image::RgbImage::new(2, 2);
    for (y, row) in texels.iter().enumerate() {
        for (x, &t) in row.iter().enumerate() {
            img.put_pixel(x as u32, y as u32, image::Rgb(t));
        }
    }
    let texture = dir.path("albedo.png");
    img.save(&texture).unwrap();
    let quad = dir.write(
        "quad.obj",
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    );
    let white = write_map(&dir, "white.exr", 4, 2, |_, _| [1.0; 3]);
    for scale in [None, Some([0.5f32, 1.0, 0.25])] {
        // 4 x 2 pixels one unit wide at the quad: centres at x = -1.5 ..
        // 1.5, y = ±0.5, so the middle four sample the texel centres.
        let s = common::scene(&format!(
            "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nvfov = 22.6199\n\
             [film]\nwidth = 4\nheight = 2\n[render]\nspp = 64\nfilter = \"point\"\n\
             [environment]\nfile = \"{white}\"\n\
             [[material]]\nname = \"t\"\ntype = \"diffuse\"\nalbedo = \"{}\"\n{}\
             [[mesh]]\nfile = \"{}\"\nmaterial = \"t\"\n",
            texture.display(),
            scale.map_or(String::new(), |k| format!("albedo_scale = {k:?}\n")),
            quad.display()
        ));
        assert!(!s.meshes[0].uvs.is_empty());
        let image = common::render(&device, &queue, &s).image();
        let k = scale.unwrap_or([1.0; 3]);
        for (x, y) in [(1u32, 0u32), (2, 0), (1, 1), (2, 1)] {
            let texel = texels[y as usize][x as usize - 1];
            let got = image.get(x, y);
            let want = texel.map(common::srgb_to_linear);
            for c in 0..3 {
                let want = want[c] * k[c];
                // As for the sphere: under 1% noise at 64 samples.
                assert!(
                    (got[c] - want).abs() <= 0.03 * want,
                    "pixel ({x}, {y}), scale {scale:?}: {got:?} vs {want}"
                );
            }
        }
    }
}

/// `one_sided`: a diffuse quad facing away from the camera under a uniform
/// background of 1 is black (opaque, no lobe behind it) where a two-sided
/// one reads ρ·1; from the front both read ρ·1. Noise at 64 samples is
/// under 1%; 3% allowed.
#[test]
fn one_sided_surfaces_are_black_from_behind() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("one-sided");
    let quad = dir.write("quad.obj", "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3\nf 1 3 4\n");
    for (one_sided, z, want) in [(true, -5.0, 0.0f32), (false, -5.0, 0.5), (true, 5.0, 0.5)] {
        let s = common::scene(&format!(
            "[camera]\nposition = [0, 0, {z}]\nlook_at = [0, 0, 0]\nvfov = 5\n[film]\nwidth = 1\nheight = 1\n\
             [render]\nspp = 64\nbackground = [1, 1, 1]\nmax_bounces = 1\n\
             [[material]]\nname = \"d\"\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\none_sided = {one_sided}\n\
             [[mesh]]\nfile = \"{}\"\nmaterial = \"d\"\n",
            quad.display()
        ));
        let got = common::render(&device, &queue, &s).image().get(0, 0)[1];
        assert!(
            (got - want).abs() <= 0.03 * want.max(0.5),
            "one_sided {one_sided}, camera at z = {z}: {got} vs {want}"
        );
    }
}

/// A thin sheet of glass (`thin = true`, Mitsuba's thindielectric) in front
/// of an emitter of radiance 1, nothing else lit: a camera ray through it
/// carries T' = 1 − R', R' = 2R/(1 + R) the sheet's reflectance summed over
/// its inner reflections from one interface's Fresnel R, and goes on
/// unbent (the emitter, a small square on the ray's line behind the sheet,
/// is met straight on). At normal incidence (R = 0.04, T' = 0.923) and at
/// 60° (the sheet turned about y), from the front and from the back.
/// Each path through the pixel centre reflects (and is lost to the black
/// background) or passes, by one number of the first bounce's Sobol
/// dimension, so 4096 of them pass T' to within about 1/4096: 1e-3
/// relative allowed. At 60° R' is 2.2x R: a single interface, or R' = R,
/// reads off by > 4%.
#[test]
fn thin_glass_transmits_one_minus_its_summed_reflectance_unbent() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("thin-glass");
    let eta = 1.5f64;
    for (deg, back) in [(0.0f64, false), (60.0, false), (60.0, true)] {
        let (s, c) = deg.to_radians().sin_cos();
        // The sheet: a 4 x 4 square in the plane through the origin whose
        // normal is (sin θ, 0, cos θ), wound to face the camera (or away).
        let corner = |u: f64, v: f64| [u * c, v, -u * s];
        let mut sheet = String::new();
        for (u, v) in [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)] {
            let p = corner(u, v);
            sheet += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
        sheet += if back {
            "f 1 3 2\nf 1 4 3\n"
        } else {
            "f 1 2 3\nf 1 3 4\n"
        };
        let sheet = dir.write(&format!("sheet-{deg}-{back}.obj"), &sheet);
        // The emitter: a 0.2 square at z = -3 facing the camera, on the
        // camera ray's line (a ray bent at 60° by glass misses it by far).
        let light = dir.write(
            "light.obj",
            "v -0.1 -0.1 -3\nv 0.1 -0.1 -3\nv 0.1 0.1 -3\nv -0.1 0.1 -3\nf 1 2 3\nf 1 3 4\n",
        );
        let scene = common::scene(&format!(
            "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nvfov = 0.001\n[film]\nwidth = 1\nheight = 1\n\
             [render]\nspp = 4096\nfilter = \"point\"\n\
             [[material]]\nname = \"sheet\"\ntype = \"glass\"\nior = {eta}\nthin = true\n\
             [[material]]\nname = \"light\"\ntype = \"diffuse\"\nalbedo = [0, 0, 0]\nemission = [1, 1, 1]\n\
             [[mesh]]\nfile = \"{}\"\nmaterial = \"sheet\"\n[[mesh]]\nfile = \"{}\"\nmaterial = \"light\"\n",
            sheet.display(),
            light.display()
        ));
        let got = f64::from(common::render(&device, &queue, &scene).image().get(0, 0)[1]);
        let cos_t = (1.0 - (s / eta).powi(2)).sqrt();
        let rs = (c - eta * cos_t) / (c + eta * cos_t);
        let rp = (eta * c - cos_t) / (eta * c + cos_t);
        let r = 0.5 * (rs * rs + rp * rp);
        let want = 1.0 - 2.0 * r / (1.0 + r);
        assert!(
            (got - want).abs() <= 1e-3 * want,
            "{deg}° (back {back}): {got} vs {want}"
        );
    }
    // Misuse: a rough thin sheet, thin on another material.
    for (material, key) in [
        ("type = \"glass\"\nthin = true\nalpha = 0.1", "thin"),
        ("type = \"diffuse\"\nthin = true", "thin"),
    ] {
        let text =
            format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[material]]\nname = \"m\"\n{material}\n");
        let e = caustica::scene::parse(&text, "thin.toml").unwrap_err().to_string();
        assert!(
            e.contains(&format!("material[0].{key}")) && e.contains("thin.toml"),
            "{material}: {e}"
        );
    }
}

/// A checkerboard albedo (`albedo = { checkerboard = ... }`, the scene's only
/// texture, so no image texels at all) through a `uv_transform`, on a
/// rectangle that fills the view under a uniform background: one bounce
/// to the background is ρ·L exactly (cosine sampling's weight is ρ), so a
/// pixel inside one square is that square's colour to rounding, and a
/// pixel on a border a mix of the two. The map makes 4x4 periods of 8x8
/// squares, each about 10 pixels wide: over half the pixels lie inside a
/// square, and the two colours cover about the same area.
#[test]
fn checkerboards_are_their_two_colours() {
    let Some((device, queue)) = common::gpu() else { return };
    let (c0, c1) = ([0.8f32, 0.2, 0.1], [0.1f32, 0.3, 0.7]);
    let scene = common::scene(&format!(
        r#"
        [camera]
        position = [0, 0, 3]
        look_at = [0, 0, 0]
        vfov = 30
        [film]
        width = 64
        height = 64
        [render]
        spp = 16
        max_bounces = 1
        background = [1, 1, 1]
        [[material]]
        name = "board"
        type = "diffuse"
        albedo = {{ checkerboard = [{c0:?}, {c1:?}] }}
        uv_transform = [[4, 0, 0], [0, 4, 0]]
        [[mesh]]
        shape = "rectangle"
        material = "board"
        "#
    ));
    let image = common::render(&device, &queue, &scene).image();
    let near = |p: &[f32; 3], c: [f32; 3]| (0..3).all(|k| (p[k] - c[k]).abs() <= 1e-5);
    let n0 = image.pixels.iter().filter(|p| near(p, c0)).count();
    let n1 = image.pixels.iter().filter(|p| near(p, c1)).count();
    let n = image.pixels.len();
    assert!(n0 + n1 > n / 2, "{n0} + {n1} of {n} pixels inside a square");
    assert!(n0.abs_diff(n1) < n / 10, "{n0} pixels of colour 0, {n1} of colour 1");
    // Every other pixel mixes the two colours: between them channel by channel.
    for p in &image.pixels {
        for k in 0..3 {
            let (lo, hi) = (c0[k].min(c1[k]), c0[k].max(c1[k]));
            assert!(
                p[k] >= lo - 1e-5 && p[k] <= hi + 1e-5,
                "pixel {p:?} outside the two colours"
            );
        }
    }
}
