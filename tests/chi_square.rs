//! The sampling routines against their pdfs, on the device (pbrt's and
//! Mitsuba's chi-square tests): a test kernel (shaders/sampling.wgsl) draws
//! 2^18 samples with independent uniform numbers, the host bins them and
//! compares the counts with the pdf integrated over each bin (Pearson's
//! chi-square, bins expecting fewer than 5 pooled, significance 0.01 per
//! test). The routines: the cosine hemisphere, the lens disk, the uniform
//! triangle, the pixel filter's truncated normal, the sphere cone (near and far), uniform area sampling inside a
//! sphere, triangle lights, the light picker; and for every BSDF that
//! `bsdf_eval` and `bsdf_pdf` agree with what `bsdf_sample` returns.

mod common;

use caustica::gpu::constants::{
    SAMPLE_BSDF, SAMPLE_COSINE, SAMPLE_DISK, SAMPLE_EMITTER, SAMPLE_TRIANGLE, SAMPLE_TRUNCATED_NORMAL,
};
use caustica::sample_test::{draw, GpuSampleQuery};
use glam::Vec3;
use std::f64::consts::PI;

const N: u32 = 1 << 18;

fn query(routine: u32) -> GpuSampleQuery {
    GpuSampleQuery {
        routine,
        count: N,
        seed: 7,
        ..Default::default()
    }
}

/// An orthonormal basis (t, b) around unit n.
fn basis(n: Vec3) -> (Vec3, Vec3) {
    let t = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y }.cross(n).normalize();
    (t, n.cross(t))
}

/// Bins unit directions by (x(cos θ, sin²θ about `axis`), φ) into
/// nx × nphi bins, x mapping to [0, 1); returns the counts. In f64, with
/// sin²θ from the cross product: 1 − cos θ in f32 is quantised in steps of
/// 6e-8, a fifth of a bin for a cone of 1 − cos θmax = 3.5e-6.
fn bin_directions(
    dirs: impl Iterator<Item = Vec3>,
    axis: Vec3,
    x: impl Fn(f64, f64) -> f64,
    nx: usize,
    nphi: usize,
) -> Vec<f64> {
    let (t, b) = basis(axis);
    let a = axis.as_dvec3().normalize();
    let mut counts = vec![0.0; nx * nphi];
    for d in dirs {
        let d64 = d.as_dvec3().normalize();
        let (c, s2) = (d64.dot(a), d64.cross(a).length_squared());
        let phi = f64::from(d.dot(b)).atan2(f64::from(d.dot(t))).rem_euclid(2.0 * PI);
        let i = ((x(c, s2) * nx as f64) as usize).min(nx - 1);
        let j = ((phi / (2.0 * PI) * nphi as f64) as usize).min(nphi - 1);
        counts[i * nphi + j] += 1.0;
    }
    counts
}

/// Points on a triangle binned by barycentrics b1 and s = b2/(1 − b1),
/// 10 × 10 bins: the bin of (b1, b2).
fn triangle_bin(b1: f64, b2: f64) -> usize {
    let s = if b1 < 1.0 {
        (b2 / (1.0 - b1)).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((b1 * 10.0) as usize).min(9) * 10 + ((s * 10.0) as usize).min(9)
}

/// The expected counts of `total` uniform points in triangle_bin's bins:
/// bin [a, b] × [c, d] has area (d − c)((1 − a)² − (1 − b)²)/2 of the
/// triangle's 1/2.
fn triangle_expected(total: f64) -> Vec<f64> {
    (0..100)
        .map(|k| {
            let (a, b) = ((k / 10) as f64 / 10.0, (k / 10 + 1) as f64 / 10.0);
            total * 2.0 * 0.1 * ((1.0 - a).powi(2) - (1.0 - b).powi(2)) / 2.0
        })
        .collect()
}

fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn scene(text: &str) -> caustica::Scene {
    common::scene(&format!(
        "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\n[film]\nwidth = 1\nheight = 1\n{text}"
    ))
}

#[test]
fn cosine_hemisphere_disk_and_triangle_follow_their_pdfs() {
    let Some((device, queue)) = common::gpu() else { return };
    let s = scene("[[material]]\nname = \"m\"\ntype = \"diffuse\"\n[[sphere]]\ncenter = [0, 0, -5]\nradius = 1\nmaterial = \"m\"\n");
    // Cosine-weighted about a tilted normal: the pdf cos θ/π gives each bin
    // (Δφ/2π)·(cos²θ₀ − cos²θ₁)... in x = 1 − cos²θ, uniform.
    let n = Vec3::new(0.3, -0.5, 0.8).normalize();
    let out = draw(
        &device,
        &queue,
        &s,
        &GpuSampleQuery {
            n: n.to_array(),
            ..query(SAMPLE_COSINE)
        },
    )
    .unwrap();
    assert!(out.iter().all(|o| (v3(o[0]).length() - 1.0).abs() < 1e-5));
    assert!(out
        .iter()
        .all(|o| (o[0][3] - v3(o[0]).dot(n).max(0.0) / std::f32::consts::PI).abs() < 1e-6));
    let counts = bin_directions(out.iter().map(|o| v3(o[0])), n, |_, s2| s2, 10, 20);
    common::chi2("cosine hemisphere", &counts, &vec![f64::from(N) / 200.0; 200]);

    // The lens disk: uniform in area, so uniform in (r², φ).
    let out = draw(&device, &queue, &s, &query(SAMPLE_DISK)).unwrap();
    let mut counts = vec![0.0; 10 * 16];
    for o in &out {
        let (x, y) = (f64::from(o[0][0]), f64::from(o[0][1]));
        let r2 = x * x + y * y;
        assert!(r2 <= 1.0 + 1e-6);
        let phi = y.atan2(x).rem_euclid(2.0 * PI);
        counts[((r2 * 10.0) as usize).min(9) * 16 + ((phi / (2.0 * PI) * 16.0) as usize).min(15)] += 1.0;
    }
    common::chi2("concentric disk", &counts, &vec![f64::from(N) / 160.0; 160]);

    // The triangle: barycentrics uniform over the triangle.
    let out = draw(&device, &queue, &s, &query(SAMPLE_TRIANGLE)).unwrap();
    let mut counts = vec![0.0; 100];
    for o in &out {
        let b = o[0];
        assert!(
            b.iter().take(3).all(|&x| (-1e-6..=1.0 + 1e-6).contains(&x)) && (b[0] + b[1] + b[2] - 1.0).abs() < 1e-5
        );
        counts[triangle_bin(f64::from(b[1]), f64::from(b[2]))] += 1.0;
    }
    common::chi2("uniform triangle", &counts, &triangle_expected(f64::from(N)));
}

/// One emissive sphere seen from the origin: directions uniform in the
/// cone it subtends, the pdf 1/(2π(1 − cos θmax)) as reported and as
/// emitter_pdf gives it for the same point, every point on the sphere.
fn check_sphere_cone(device: &wgpu::Device, queue: &wgpu::Queue, center: Vec3, radius: f32, name: &str) {
    let s = scene(&format!(
        "[[material]]\nname = \"lamp\"\ntype = \"diffuse\"\nemission = [1, 1, 1]\n\
         [[sphere]]\ncenter = {:?}\nradius = {radius}\nmaterial = \"lamp\"\n",
        center.to_array()
    ));
    let out = draw(device, queue, &s, &query(SAMPLE_EMITTER)).unwrap();
    let (c, r) = (center.as_dvec3(), f64::from(radius));
    let d = c.length();
    let sin2 = (r / d) * (r / d);
    // 1 − cos θmax without cancellation.
    let one_minus_cos = sin2 / (1.0 + (1.0 - sin2).sqrt());
    let pdf = 1.0 / (2.0 * PI * one_minus_cos);
    for o in &out {
        let on_sphere = (v3(o[1]).as_dvec3() - c).length();
        assert!(
            (on_sphere - r).abs() < 1e-5 * (d + r),
            "{name}: point {on_sphere} from the centre, radius {r}"
        );
        assert!(
            (f64::from(o[0][3]) / pdf - 1.0).abs() < 2e-3,
            "{name}: pdf {} vs {pdf}",
            o[0][3]
        );
        assert!(
            (f64::from(o[2][0]) / pdf - 1.0).abs() < 2e-3,
            "{name}: emitter_pdf {} vs {pdf}",
            o[2][0]
        );
    }
    let axis = center.normalize();
    let counts = bin_directions(
        out.iter().map(|o| v3(o[0])),
        axis,
        |c, s2| s2 / (1.0 + c) / one_minus_cos,
        10,
        16,
    );
    common::chi2(name, &counts, &vec![f64::from(N) / 160.0; 160]);
}

#[test]
fn sphere_lights_sample_their_cone_and_inside_their_area() {
    let Some((device, queue)) = common::gpu() else { return };
    check_sphere_cone(&device, &queue, Vec3::new(1.0, 2.0, -3.0), 1.5, "sphere cone (wide)");
    // sin²θmax = 7e-6: the small-angle branch.
    check_sphere_cone(&device, &queue, Vec3::new(0.0, 1.0, -3.6), 0.01, "sphere cone (far)");
    // From inside: points uniform over the sphere's area (z and φ uniform).
    let s = scene(
        "[[material]]\nname = \"lamp\"\ntype = \"diffuse\"\nemission = [1, 1, 1]\ntwo_sided = true\n\
         [[sphere]]\ncenter = [0.2, 0.1, -0.3]\nradius = 2\nmaterial = \"lamp\"\n",
    );
    let out = draw(&device, &queue, &s, &query(SAMPLE_EMITTER)).unwrap();
    let c = Vec3::new(0.2, 0.1, -0.3);
    let counts = bin_directions(
        out.iter().map(|o| (v3(o[1]) - c).normalize()),
        Vec3::Z,
        |z, _| (1.0 - z) / 2.0,
        10,
        16,
    );
    common::chi2("sphere area (inside)", &counts, &vec![f64::from(N) / 160.0; 160]);
    for o in &out {
        // Solid-angle pdf d²/(A·|cos θl|) at the point, as emitter_pdf says.
        let dir = v3(o[0]);
        let point = v3(o[1]);
        let t = f64::from(point.length());
        let cos_l = f64::from(((point - c) / 2.0).dot(dir).abs());
        let want = t * t / (4.0 * PI * 4.0 * cos_l);
        if cos_l > 1e-2 {
            assert!(
                (f64::from(o[0][3]) / want - 1.0).abs() < 2e-3,
                "inside pdf {} vs {want}",
                o[0][3]
            );
            assert!(
                (f64::from(o[2][0]) / want - 1.0).abs() < 2e-3,
                "inside emitter_pdf {} vs {want}",
                o[2][0]
            );
        }
    }
}

/// Four lights of different power (two triangles of a quad, two spheres):
/// the picker's counts follow power = luminance × area × π, and each
/// triangle point is uniform on its triangle with pdf d²/(A·|cos θl|).
#[test]
fn the_light_picker_follows_power_and_triangles_their_area() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("picker");
    dir.write(
        "quad.obj",
        "v -1 2 -3\nv 1 2 -3\nv 1 2 -5\nv -1 2 -5\nf 1 2 3\nf 1 3 4\n",
    );
    let text = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\n[film]\nwidth = 1\nheight = 1\n\
        [[material]]\nname = \"a\"\ntype = \"diffuse\"\nemission = [1, 2, 3]\n\
        [[material]]\nname = \"b\"\ntype = \"diffuse\"\nemission = [5, 5, 5]\ntwo_sided = true\n\
        [[sphere]]\ncenter = [3, 0, -4]\nradius = 0.5\nmaterial = \"a\"\n\
        [[sphere]]\ncenter = [-3, 0, -4]\nradius = 0.25\nmaterial = \"b\"\n\
        [[mesh]]\nfile = \"quad.obj\"\nmaterial = \"b\"\n";
    let path = dir.write("s.toml", text);
    let s = caustica::scene::load(&path).unwrap();
    let flat = caustica::flatten::flatten(&s);
    assert_eq!(flat.emitters.len(), 4);
    // The powers by hand.
    let lum = |e: [f64; 3]| 0.2126 * e[0] + 0.7152 * e[1] + 0.0722 * e[2];
    let power: Vec<f64> = flat
        .emitters
        .iter()
        .map(|e| {
            let (l, two) = if e.kind == caustica::gpu::constants::PRIM_SPHERE {
                let sph = &flat.spheres[e.prim as usize];
                if sph.radius == 0.5 {
                    (lum([1.0, 2.0, 3.0]), 1.0)
                } else {
                    (lum([5.0; 3]), 2.0)
                }
            } else {
                (lum([5.0; 3]), 2.0)
            };
            l * f64::from(e.area) * PI * two
        })
        .collect();
    let total: f64 = power.iter().sum();
    for (e, p) in flat.emitters.iter().zip(&power) {
        assert!(
            (f64::from(e.pmf) - p / total).abs() < 1e-6,
            "pmf {} vs {}",
            e.pmf,
            p / total
        );
    }
    let out = draw(&device, &queue, &s, &query(SAMPLE_EMITTER)).unwrap();
    let mut counts = vec![0.0; 4];
    for o in &out {
        counts[o[1][3] as usize] += 1.0;
    }
    let expected: Vec<f64> = power.iter().map(|p| f64::from(N) * p / total).collect();
    common::chi2("light picker", &counts, &expected);
    // Triangle samples: on their triangle, uniform, with the documented pdf.
    for (k, e) in flat.emitters.iter().enumerate() {
        if e.kind != caustica::gpu::constants::PRIM_TRIANGLE {
            continue;
        }
        let tri = &flat.triangles[e.prim as usize];
        let (a, b, c) = (Vec3::from(tri.v0), Vec3::from(tri.v1), Vec3::from(tri.v2));
        let n = (b - a).cross(c - a).normalize();
        let mut bins = vec![0.0; 100];
        let mut total_k = 0.0;
        for o in out.iter().filter(|o| o[1][3] as usize == k) {
            let p = v3(o[1]);
            // Barycentrics of p.
            let (v0, v1, v2) = (b - a, c - a, p - a);
            let (d00, d01, d11, d20, d21) = (v0.dot(v0), v0.dot(v1), v1.dot(v1), v2.dot(v0), v2.dot(v1));
            let den = d00 * d11 - d01 * d01;
            let (b1, b2) = (
                f64::from((d11 * d20 - d01 * d21) / den),
                f64::from((d00 * d21 - d01 * d20) / den),
            );
            assert!(
                b1 > -1e-4 && b2 > -1e-4 && b1 + b2 < 1.0 + 1e-4,
                "point off its triangle"
            );
            bins[triangle_bin(b1, b2)] += 1.0;
            total_k += 1.0;
            let d2 = f64::from(p.length_squared());
            let cos_l = f64::from(n.dot(v3(o[0])).abs());
            let want = f64::from(e.pmf) * d2 / (f64::from(e.area) * cos_l);
            assert!(
                (f64::from(o[0][3]) / want - 1.0).abs() < 2e-3,
                "triangle pdf {} vs {want}",
                o[0][3]
            );
            assert!(
                (f64::from(o[2][0]) / want - 1.0).abs() < 2e-3,
                "triangle emitter_pdf {} vs {want}",
                o[2][0]
            );
        }
        common::chi2("triangle light", &bins, &triangle_expected(total_k));
    }
}

/// Every BSDF's sample agrees with its own eval and pdf: diffuse directions
/// are cosine-distributed, pdf(dir) is the sampled pdf and eval/pdf the
/// weight; mirror and glass are delta lobes (eval and pdf 0), the mirror
/// reflects exactly, and glass reflects with the Fresnel probability.
#[test]
fn bsdf_sample_eval_and_pdf_agree() {
    let Some((device, queue)) = common::gpu() else { return };
    let s = scene(
        "[[material]]\nname = \"d\"\ntype = \"diffuse\"\nalbedo = [0.3, 0.5, 0.7]\n\
         [[material]]\nname = \"m\"\ntype = \"mirror\"\nalbedo = [0.9, 0.8, 0.7]\n\
         [[material]]\nname = \"g\"\ntype = \"glass\"\nior = 1.5\n\
         [[sphere]]\ncenter = [0, 0, -5]\nradius = 1\nmaterial = \"d\"\n\
         [[sphere]]\ncenter = [3, 0, -5]\nradius = 1\nmaterial = \"m\"\n\
         [[sphere]]\ncenter = [-3, 0, -5]\nradius = 1\nmaterial = \"g\"\n",
    );
    let n = Vec3::new(-0.2, 0.9, 0.3).normalize();
    let wo = Vec3::new(0.6, 0.7, -0.1).normalize();
    let q = |material: u32| GpuSampleQuery {
        material,
        n: n.to_array(),
        wo: wo.to_array(),
        ..query(SAMPLE_BSDF)
    };
    // Diffuse.
    let out = draw(&device, &queue, &s, &q(0)).unwrap();
    for o in &out {
        assert_eq!(o[1][3], 0.0, "diffuse is not a delta lobe");
        let (pdf, eval_pdf) = (o[0][3], o[2][3]);
        assert!(
            (pdf - eval_pdf).abs() <= 1e-5 * pdf.max(1e-3),
            "pdf {pdf} vs bsdf_pdf {eval_pdf}"
        );
        if pdf > 1e-3 {
            for (eval, weight) in o[2].iter().zip(&o[1]).take(3) {
                let w = eval / pdf;
                assert!((w - weight).abs() < 1e-4, "eval/pdf {w} vs weight {weight}");
            }
        }
    }
    let counts = bin_directions(out.iter().map(|o| v3(o[0])), n, |_, s2| s2, 10, 20);
    common::chi2("diffuse bsdf_sample", &counts, &vec![f64::from(N) / 200.0; 200]);
    // Mirror: delta, exact reflection, weight = albedo.
    let r = 2.0 * wo.dot(n) * n - wo;
    for o in draw(&device, &queue, &s, &q(1)).unwrap() {
        assert_eq!(o[1][3], 1.0);
        assert_eq!((o[0][3], o[2]), (0.0, [0.0; 4]), "delta lobes have no eval or pdf");
        assert!((v3(o[0]) - r).length() < 1e-5);
        assert!((v3(o[1]) - Vec3::new(0.9, 0.8, 0.7)).length() < 1e-6);
    }
    // Glass from outside (wo on n's side, n the outward normal): reflect
    // with the exact Fresnel reflectance.
    let cos_i = f64::from(wo.dot(n));
    let eta = 1.5;
    let cos_t = (1.0 - (1.0 - cos_i * cos_i) / (eta * eta)).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let fresnel = 0.5 * (rs * rs + rp * rp);
    let out = draw(&device, &queue, &s, &q(2)).unwrap();
    let reflected = out.iter().filter(|o| v3(o[0]).dot(n) > 0.0).count() as f64;
    for o in &out {
        assert_eq!(o[1][3], 1.0);
        assert_eq!((o[0][3], o[2]), (0.0, [0.0; 4]));
    }
    common::chi2(
        "glass Fresnel choice",
        &[reflected, f64::from(N) - reflected],
        &[f64::from(N) * fresnel, f64::from(N) * (1.0 - fresnel)],
    );
}

/// The Gaussian pixel filter's draw (camera.wgsl): a standard normal value
/// truncated to [lo, hi] by its inverse CDF, for a centre pixel's bounds
/// (±4σ, Mitsuba's radius), a border pixel's, a one-pixel film's and a
/// tail: 40 bins of equal width, each expecting N·(Φ(b) − Φ(a)) / (Φ(hi) −
/// Φ(lo)), every value inside the bounds.
#[test]
fn truncated_normal_follows_its_pdf() {
    let Some((device, queue)) = common::gpu() else { return };
    let s = scene("[[material]]\nname = \"m\"\ntype = \"diffuse\"\n[[sphere]]\ncenter = [0, 0, -5]\nradius = 1\nmaterial = \"m\"\n");
    let phi = |z: f64| 0.5 * (1.0 + statrs::function::erf::erf(z / std::f64::consts::SQRT_2));
    for (lo, hi) in [(-4.0f64, 4.0f64), (-1.0, 4.0), (-1.0, 1.0), (2.5, 4.0)] {
        let out = draw(
            &device,
            &queue,
            &s,
            &GpuSampleQuery {
                p: [lo as f32, hi as f32, 0.0],
                ..query(SAMPLE_TRUNCATED_NORMAL)
            },
        )
        .unwrap();
        let bins = 40;
        let width = (hi - lo) / bins as f64;
        let mut counts = vec![0.0; bins];
        for o in &out {
            let z = f64::from(o[0][0]);
            assert!((lo..=hi).contains(&z), "[{lo}, {hi}]: {z}");
            counts[(((z - lo) / width) as usize).min(bins - 1)] += 1.0;
        }
        let mass = phi(hi) - phi(lo);
        let expected: Vec<f64> = (0..bins)
            .map(|k| {
                let a = lo + k as f64 * width;
                f64::from(N) * (phi(a + width) - phi(a)) / mass
            })
            .collect();
        common::chi2(&format!("truncated normal [{lo}, {hi}]"), &counts, &expected);
    }
}
