//! Helpers shared by the GPU tests: a device (lavapipe in CI) and one-call
//! rendering of scene text.
#![allow(dead_code)]

use std::path::PathBuf;

use glam::Vec3;

use caustica::{Accumulation, Renderer, Scene};

/// Set to 1 to skip GPU tests on a machine without a Vulkan driver; without
/// it a missing adapter fails the test.
pub const SKIP_ENV: &str = "CAUSTICA_SKIP_GPU_TESTS";

/// A device and queue, or `None` when the user asked to skip GPU tests.
pub fn gpu() -> Option<(wgpu::Device, wgpu::Queue)> {
    if std::env::var(SKIP_ENV).is_ok_and(|v| v == "1") {
        eprintln!("{SKIP_ENV}=1: skipping a GPU test");
        return None;
    }
    match caustica::device::create_device() {
        Ok((device, queue, _)) => Some((device, queue)),
        Err(e) => panic!("{e}\n(set {SKIP_ENV}=1 to skip GPU tests instead)"),
    }
}

/// The repository's `scenes/<name>.toml`.
pub fn repo_scene(name: &str) -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.toml"));
    caustica::scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Parses scene text (panics with the loader's message if invalid).
pub fn scene(text: &str) -> Scene {
    caustica::scene::parse(text, "<test scene>").unwrap_or_else(|e| panic!("{e}"))
}

/// Renders `scene` to its `spp` on the given device; every test scene must
/// give finite samples only, and every pixel all its samples.
pub fn render(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> Accumulation {
    let mut renderer = Renderer::new(device, queue, scene).unwrap_or_else(|e| panic!("{e}"));
    let acc = caustica::render(&mut renderer, scene.render.spp, |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(acc.nonfinite, 0, "non-finite samples");
    let spp = u64::from(scene.render.spp);
    assert!(
        (0..acc.even.len()).all(|i| acc.count(i) == spp),
        "a pixel lacks samples"
    );
    acc
}

/// The largest per-channel difference between two images of the same
/// size, relative to the larger value (values below 1e-3 count as 1e-3).
/// Renders of the same samples merged at other dispatch or part
/// boundaries differ by f32 rounding alone: a few 1e-7.
pub fn max_relative_difference(a: &caustica::Image, b: &caustica::Image) -> f32 {
    assert_eq!((a.width, a.height), (b.width, b.height), "image sizes differ");
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs() / p[c].abs().max(q[c].abs()).max(1e-3)))
        .fold(0f32, f32::max)
}

/// A temporary directory for a test's files, removed when dropped.
pub struct Dir(pub PathBuf);

impl Dir {
    pub fn new(name: &str) -> Dir {
        let d = std::env::temp_dir().join(format!("caustica-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        Dir(d)
    }
    /// The path of `name` inside the directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
    pub fn write(&self, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
        let p = self.0.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }
}

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// An icosphere (subdivided icosahedron, outward winding) as OBJ text.
pub fn icosphere(subdivisions: u32) -> String {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .to_vec();
    let mut f: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let norm = |p: [f64; 3]| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        [p[0] / l, p[1] / l, p[2] / l]
    };
    for p in v.iter_mut() {
        *p = norm(*p);
    }
    for _ in 0..subdivisions {
        let mut cache = std::collections::HashMap::new();
        let mut mid = |a: usize, b: usize, v: &mut Vec<[f64; 3]>| {
            *cache.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (p, q) = (v[a], v[b]);
                v.push(norm([(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0, (p[2] + q[2]) / 2.0]));
                v.len() - 1
            })
        };
        let mut next = Vec::new();
        for [a, b, c] in f {
            let (ab, bc, ca) = (mid(a, b, &mut v), mid(b, c, &mut v), mid(c, a, &mut v));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    let mut s = String::new();
    for p in &v {
        s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for t in &f {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    s
}

pub mod direct;

/// Scene text moved and scaled as a whole: every position p becomes
/// s·p + offset (camera, spheres, lights, mesh placements), radii and mesh
/// scales are multiplied by s and light powers by s² (irradiance falls with
/// distance squared), so the image is unchanged in exact arithmetic.
pub fn transformed(text: &str, s: f64, offset: [f64; 3]) -> String {
    use toml::Value;
    let mut t: toml::Table = text.parse().expect("test scene is TOML");
    let point = |v: &mut Value| {
        let a = v.as_array_mut().expect("a position is an array");
        for (c, o) in a.iter_mut().zip(offset) {
            *c = Value::Float(number(c) * s + o);
        }
    };
    let scaled = |v: &mut Value, f: f64| match v {
        Value::Array(a) => a.iter_mut().for_each(|c| *c = Value::Float(number(c) * f)),
        c => *c = Value::Float(number(c) * f),
    };
    let camera = t["camera"].as_table_mut().unwrap();
    point(camera.get_mut("position").unwrap());
    point(camera.get_mut("look_at").unwrap());
    for sphere in t.get_mut("sphere").and_then(Value::as_array_mut).into_iter().flatten() {
        point(sphere.get_mut("center").unwrap());
        scaled(sphere.get_mut("radius").unwrap(), s);
    }
    for light in t.get_mut("light").and_then(Value::as_array_mut).into_iter().flatten() {
        point(light.get_mut("position").unwrap());
        scaled(light.get_mut("power").unwrap(), s * s);
    }
    for mesh in t.get_mut("mesh").and_then(Value::as_array_mut).into_iter().flatten() {
        let m = mesh.as_table_mut().unwrap();
        let translate = m.entry("translate").or_insert(Value::Array(vec![Value::Float(0.0); 3]));
        point(translate);
        scaled(m.entry("scale").or_insert(Value::Float(1.0)), s);
    }
    toml::to_string(&t).unwrap()
}

fn number(v: &toml::Value) -> f64 {
    v.as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .expect("a number")
}

/// A small deterministic generator (xorshift64*), so failures reproduce.
pub struct Rand(pub u64);
impl Rand {
    pub fn f(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32) / (1u64 << 24) as f32
    }
    pub fn v(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.f(), self.f(), self.f()) * (hi - lo) + Vec3::splat(lo)
    }
    pub fn dir(&mut self) -> Vec3 {
        loop {
            let d = self.v(-1.0, 1.0);
            if d.length_squared() > 1e-4 && d.length_squared() <= 1.0 {
                return d.normalize();
            }
        }
    }
}

/// Significance of the chi-square tests: each fails by chance with this
/// probability for a given seed (the seeds used pass).
pub const CHI2_ALPHA: f64 = 0.01;

/// Pearson's chi-square of `observed` against `expected` counts (bins
/// expecting fewer than 5 pooled into one); fails below CHI2_ALPHA.
pub fn chi2(name: &str, observed: &[f64], expected: &[f64]) {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    let (mut stat, mut dof) = (0.0, 0usize);
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    for (&o, &e) in observed.iter().zip(expected) {
        if e < 5.0 {
            pool_o += o;
            pool_e += e;
        } else {
            stat += (o - e) * (o - e) / e;
            dof += 1;
        }
    }
    if pool_e >= 5.0 {
        stat += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        dof += 1;
    } else {
        assert!(
            pool_o <= 5.0 + 3.0 * pool_e,
            "{name}: {pool_o} samples where {pool_e} expected"
        );
    }
    let dof = dof - 1;
    let p = 1.0 - ChiSquared::new(dof as f64).unwrap().cdf(stat);
    eprintln!("{name}: chi2 {stat:.1}, {dof} dof, p {p:.3}");
    assert!(
        p > CHI2_ALPHA,
        "{name}: chi-square {stat:.1} on {dof} dof, p = {p:.2e} < {CHI2_ALPHA}"
    );
}

/// An 8-bit sRGB value decoded to linear (IEC 61966-2-1), as the shader's
/// texture lookup does.
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
