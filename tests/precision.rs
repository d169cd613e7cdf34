//! Case 14 of issue 4: hit-distance precision of the ray/sphere and
//! ray/triangle tests in f32 against an f64 evaluation of the same f32 rays,
//! over distances 1 to 1e6, for the textbook methods (evaluated here on the
//! CPU in f32) and the renderer's (run on the device through the probe
//! shader, the trace shader's own code). The test prints the table
//! STABILITY.md shows (`cargo test --test precision -- --nocapture`) and
//! checks the robust methods' bounds.

mod common;

use caustica::probe::{probe, GpuProbeHit, GpuProbeRay};
use common::{direct, gpu, Dir, Rand};
use glam::{DVec3, Vec3};

const RAYS: usize = 20_000;
const DISTANCES: [f64; 7] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6];

/// Nearest positive root of |o + t d − c| = r in f64, or None.
fn sphere_f64(o: DVec3, d: DVec3, c: DVec3, r: f64) -> Option<f64> {
    direct::sphere(o, d, c, r, 0.0, f64::INFINITY)
        .map(|(t, _)| t)
        .filter(|t| t.is_finite())
}

/// The textbook quadratic in f32: δ = b² − (|f|² − r²), t = −b − √δ.
fn sphere_naive(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let f = o - c;
    let b = f.dot(d);
    let cc = f.dot(f) - r * r;
    let disc = b * b - cc;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    [-b - s, -b + s].into_iter().find(|&t| t > 0.0)
}

/// Möller–Trumbore in f32 (no watertightness).
fn triangle_mt(o: Vec3, d: Vec3, v: [Vec3; 3]) -> Option<f32> {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - v[0];
    let u = s.dot(p) * inv;
    let q = s.cross(e1);
    let w = d.dot(q) * inv;
    if u < 0.0 || w < 0.0 || u + w > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 0.0).then_some(t)
}

/// Decisions that differ from the truth (fraction) and the median and
/// largest relative t error where both hit.
#[derive(Default)]
struct Score {
    wrong: usize,
    errors: Vec<f64>,
}

impl Score {
    fn add(&mut self, truth: Option<f64>, got: Option<f64>) {
        match (truth, got) {
            (Some(t), Some(g)) => self.errors.push((g - t).abs() / t),
            (None, None) => {}
            _ => self.wrong += 1,
        }
    }
    fn wrong_fraction(&self) -> f64 {
        self.wrong as f64 / RAYS as f64
    }
    fn median(&mut self) -> f64 {
        self.errors.sort_by(f64::total_cmp);
        self.errors.get(self.errors.len() / 2).copied().unwrap_or(0.0)
    }
    fn max(&self) -> f64 {
        self.errors.iter().copied().fold(0.0, f64::max)
    }
}

fn gpu_t(h: &GpuProbeHit) -> Option<f64> {
    (h.kind != 0).then_some(f64::from(h.t))
}

fn ray(o: Vec3, d: Vec3) -> GpuProbeRay {
    GpuProbeRay {
        origin: o.to_array(),
        t_max: f32::MAX,
        dir: d.to_array(),
        _pad0: 0,
    }
}

fn scene_with(text: &str, dir: &Dir) -> caustica::Scene {
    let head = "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\n[[material]]\nname = \"m\"\ntype = \"diffuse\"\n";
    caustica::scene::parse_in(&format!("{head}{text}"), "precision.toml", &dir.0).unwrap()
}

#[test]
fn precision_table_naive_vs_robust() {
    let Some((device, queue)) = gpu() else { return };
    let dir = Dir::new("precision");
    let mut rand = Rand(0x9e37_79b9_7f4a_7c15);
    let mut failures = Vec::new();
    let mut rows = vec![
        "| distance | unit sphere: wrong hit/miss, textbook / Haines | unit sphere: t error median (max), textbook / Haines | floor sphere r = distance, 1 below: t error median (max), textbook / Haines | triangle: t error median (max), Möller–Trumbore / watertight | shared edge: rays through neither triangle, Möller–Trumbore / watertight |".to_string(),
        "|---|---|---|---|---|---|".to_string(),
    ];
    for &dist in &DISTANCES {
        // A unit sphere `dist` away, rays at random points of a disk of
        // radius 1.5 around its centre (44% hit).
        let c = Vec3::new(0.0, 0.0, -dist as f32);
        let s = scene_with(
            &format!("[[sphere]]\ncenter = [0, 0, {}]\nradius = 1\nmaterial = \"m\"\n", -dist),
            &dir,
        );
        let dirs: Vec<Vec3> = (0..RAYS)
            .map(|_| {
                let (a, r) = (rand.f() * std::f32::consts::TAU, 1.5 * rand.f().sqrt());
                (c + Vec3::new(r * a.cos(), r * a.sin(), 0.0)).normalize()
            })
            .collect();
        let rays: Vec<_> = dirs.iter().map(|&d| ray(Vec3::ZERO, d)).collect();
        let hits = probe(&device, &queue, &s, &caustica::flatten::flatten(&s), &rays).unwrap();
        let (mut naive, mut robust) = (Score::default(), Score::default());
        for (d, h) in dirs.iter().zip(&hits) {
            let truth = sphere_f64(DVec3::ZERO, d.as_dvec3(), c.as_dvec3(), 1.0);
            naive.add(truth, sphere_naive(Vec3::ZERO, *d, c, 1.0).map(f64::from));
            robust.add(truth, gpu_t(h));
        }

        // A floor sphere of radius `dist` whose top is 1 below the origin,
        // rays downward in a 60° cone.
        let fc = Vec3::new(0.0, -(dist as f32) - 1.0, 0.0);
        let s = scene_with(
            &format!(
                "[[sphere]]\ncenter = [0, {}, 0]\nradius = {dist}\nmaterial = \"m\"\n",
                -dist - 1.0
            ),
            &dir,
        );
        let fdirs: Vec<Vec3> = (0..RAYS)
            .map(|_| {
                let (a, r) = (rand.f() * std::f32::consts::TAU, 0.58 * rand.f().sqrt());
                Vec3::new(r * a.cos(), -1.0, r * a.sin()).normalize()
            })
            .collect();
        let rays: Vec<_> = fdirs.iter().map(|&d| ray(Vec3::ZERO, d)).collect();
        let hits = probe(&device, &queue, &s, &caustica::flatten::flatten(&s), &rays).unwrap();
        let (mut fnaive, mut frobust) = (Score::default(), Score::default());
        for (d, h) in fdirs.iter().zip(&hits) {
            let truth = sphere_f64(DVec3::ZERO, d.as_dvec3(), fc.as_dvec3(), f64::from(dist as f32));
            fnaive.add(truth, sphere_naive(Vec3::ZERO, *d, fc, dist as f32).map(f64::from));
            frobust.add(truth, gpu_t(h));
        }

        // A unit quad (two triangles) `dist` away, tilted; rays at random
        // points of it, and rays at random points of its shared diagonal.
        let z = -dist as f32;
        let quad = [
            Vec3::new(-0.5, -0.5, z),
            Vec3::new(0.5, -0.5, z - 0.3),
            Vec3::new(0.5, 0.5, z),
            Vec3::new(-0.5, 0.5, z + 0.3),
        ];
        dir.write(
            "quad.obj",
            quad.iter()
                .map(|v| format!("v {} {} {}\n", v.x, v.y, v.z))
                .collect::<String>()
                + "f 1 2 3\nf 1 3 4\n",
        );
        let s = scene_with("[[mesh]]\nfile = \"quad.obj\"\nmaterial = \"m\"\n", &dir);
        let m = &s.meshes[0];
        let tris: Vec<[Vec3; 3]> = m.triangles.iter().map(|t| t.map(|i| m.positions[i as usize])).collect();
        let (v0, v2) = (m.positions[0], m.positions[2]);
        let tdirs: Vec<Vec3> = (0..RAYS)
            .map(|_| {
                let (u, v) = (rand.f(), rand.f());
                let p = (v0.lerp(m.positions[1], u)).lerp(m.positions[3].lerp(v2, u), v);
                p.normalize()
            })
            .collect();
        let edirs: Vec<Vec3> = (0..RAYS).map(|_| v0.lerp(v2, rand.f()).normalize()).collect();
        let all: Vec<_> = tdirs.iter().chain(&edirs).map(|&d| ray(Vec3::ZERO, d)).collect();
        let hits = probe(&device, &queue, &s, &caustica::flatten::flatten(&s), &all).unwrap();
        let (mut tnaive, mut trobust) = (Score::default(), Score::default());
        for (d, h) in tdirs.iter().zip(&hits) {
            let dd = d.as_dvec3();
            let truth = tris
                .iter()
                .filter_map(|t| direct::triangle(DVec3::ZERO, dd, t.map(|v| v.as_dvec3()), 0.0, f64::INFINITY))
                .fold(None, |a: Option<f64>, t| Some(a.map_or(t, |a| a.min(t))));
            let mt = tris
                .iter()
                .filter_map(|t| triangle_mt(Vec3::ZERO, *d, *t))
                .fold(None, |a: Option<f32>, t| Some(a.map_or(t, |a| a.min(t))));
            tnaive.add(truth, mt.map(f64::from));
            trobust.add(truth, gpu_t(h));
        }
        let edge_naive = edirs
            .iter()
            .filter(|d| tris.iter().all(|t| triangle_mt(Vec3::ZERO, **d, *t).is_none()))
            .count();
        let edge_robust = hits[RAYS..].iter().filter(|h| h.kind == 0).count();

        rows.push(format!(
            "| {dist:.0e} | {:.2}% / {:.2}% | {:.1e} ({:.1e}) / {:.1e} ({:.1e}) | {:.1e} ({:.1e}) / {:.1e} ({:.1e}) | {:.1e} ({:.1e}) / {:.1e} ({:.1e}) | {:.2}% / {:.2}% |",
            100.0 * naive.wrong_fraction(),
            100.0 * robust.wrong_fraction(),
            naive.median(),
            naive.max(),
            robust.median(),
            robust.max(),
            fnaive.median(),
            fnaive.max(),
            frobust.median(),
            frobust.max(),
            tnaive.median(),
            tnaive.max(),
            trobust.median(),
            trobust.max(),
            100.0 * edge_naive as f64 / RAYS as f64,
            100.0 * edge_robust as f64 / RAYS as f64,
        ));
        // The robust methods' bounds at every distance: hit/miss decisions
        // wrong only within rounding of the silhouette (< 1% of rays), t
        // within a few ulps (2e-6 relative; 1e-5 for the floor sphere, whose
        // unit-radius case sends the cone's outer rays grazing its
        // silhouette, where t is ill-conditioned: measured 3.8e-6), and no
        // ray through a shared edge lost.
        let checks = [
            (robust.wrong_fraction() < 1e-2, "unit sphere decisions"),
            (robust.max() < 2e-6, "unit sphere t"),
            (frobust.max() < 1e-5, "floor sphere t"),
            (trobust.max() < 2e-6, "triangle t"),
            (trobust.wrong == 0, "triangle decisions"),
            (edge_robust == 0, "shared edge"),
        ];
        failures.extend(checks.iter().filter(|c| !c.0).map(|c| format!("{} at {dist:e}", c.1)));
    }
    println!("{}", rows.join("\n"));
    assert!(failures.is_empty(), "{failures:?}");
}
