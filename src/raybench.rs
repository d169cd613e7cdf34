//! Ray throughput of the scene's triangles: `caustica bench-rays`. Two ray
//! sets, primary rays of the scene's camera (one through each pixel centre
//! of a film of about N pixels) and uniformly random rays (origins in the
//! triangles' bounding box, directions uniform on the sphere), each timed
//! for closest hit and any hit on the device through the probe kernel.
//! `benches/embree/` traces exactly the same rays and triangles with
//! Embree 4 (files written by [`write_files`]) and checks the hit counts.

use std::path::Path;
use std::time::Duration;

use crate::error::{Error, Result};
use crate::flatten::Flattened;
use crate::gpu::GpuProbeRay;
use crate::probe::{Probe, Query};
use crate::scene::Scene;

/// A named ray set.
pub struct RaySet {
    pub name: &'static str,
    pub rays: Vec<GpuProbeRay>,
}

/// One timed query over one ray set.
#[derive(Clone, Debug)]
pub struct Timing {
    pub set: &'static str,
    pub query: Query,
    pub rays: usize,
    /// Rays that hit something (closest) or found an occluder (any).
    pub hits: usize,
    /// Wall time of each repetition, sorted.
    pub times: Vec<Duration>,
}

impl Timing {
    /// Millions of rays per second at the median and the best time.
    pub fn mrays(&self) -> (f64, f64) {
        let rate = |t: Duration| self.rays as f64 / t.as_secs_f64() / 1e6;
        (rate(self.times[self.times.len() / 2]), rate(self.times[0]))
    }
}

/// Primary rays through the pixel centres of a film of about `n` pixels
/// with the scene's aspect ratio, as shaders/lib/camera.wgsl makes them.
pub fn primary_rays(scene: &Scene, n: usize) -> Vec<GpuProbeRay> {
    let aspect = scene.film.width as f64 / scene.film.height as f64;
    let w = ((n as f64 * aspect).sqrt().round() as usize).max(1);
    let h = (n / w).max(1);
    let basis = scene.camera.basis(w as f32 / h as f32);
    let mut rays = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let sx = 2.0 * (x as f32 + 0.5) / w as f32 - 1.0;
            let sy = 1.0 - 2.0 * (y as f32 + 0.5) / h as f32;
            let dir = (basis.forward + sx * basis.right + sy * basis.up).normalize();
            rays.push(ray(basis.origin.to_array(), dir.to_array()));
        }
    }
    rays
}

/// `n` rays with origins uniform in the box `min..max` and directions
/// uniform on the unit sphere, from a fixed seed.
pub fn random_rays(min: [f32; 3], max: [f32; 3], n: usize) -> Vec<GpuProbeRay> {
    // SplitMix64 (Steele, Lea & Flood 2014): reproducible across platforms.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let o = [0, 1, 2].map(|a| (f64::from(min[a]) + next() * f64::from(max[a] - min[a])) as f32);
            let z = 1.0 - 2.0 * next();
            let phi = 2.0 * std::f64::consts::PI * next();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let d = glam::DVec3::new(r * phi.cos(), r * phi.sin(), z).normalize().as_vec3();
            ray(o, d.to_array())
        })
        .collect()
}

fn ray(origin: [f32; 3], dir: [f32; 3]) -> GpuProbeRay {
    GpuProbeRay {
        origin,
        // Any hit anywhere along the ray (Embree's default tfar is ~1e37).
        t_max: f32::MAX,
        dir,
        _pad0: 0,
    }
}

/// The two ray sets for a flattened scene with triangles.
pub fn ray_sets(scene: &Scene, flat: &Flattened, n: usize) -> Result<Vec<RaySet>> {
    // The world triangles' BVH is the first, rooted at node 0.
    let (lo, hi) = flat
        .root_bounds(0)
        .filter(|_| !flat.triangles.is_empty())
        .ok_or_else(|| Error::invalid("command line", "bench-rays", "the scene has no triangles to trace"))?;
    Ok(vec![
        RaySet {
            name: "primary",
            rays: primary_rays(scene, n),
        },
        RaySet {
            name: "random",
            rays: random_rays(lo, hi, n),
        },
    ])
}

/// Times `query` over `set` `repeat` times (after one untimed warm-up).
pub fn time_query(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene,
    flat: &Flattened,
    set: &RaySet,
    query: Query,
    repeat: u32,
) -> Result<Timing> {
    let probe = Probe::new(device, queue, scene, flat, query)?;
    let batch = probe.upload(&set.rays)?;
    probe.run(&batch)?;
    let mut times = (0..repeat.max(1))
        .map(|_| probe.run(&batch))
        .collect::<Result<Vec<_>>>()?;
    times.sort();
    let hits = probe
        .hits(&batch)?
        .iter()
        .filter(|h| match query {
            Query::Any => h.occluded != 0,
            _ => h.t < f32::MAX,
        })
        .count();
    Ok(Timing {
        set: set.name,
        query,
        rays: set.rays.len(),
        hits,
        times,
    })
}

/// Writes what `benches/embree/bench_rays.py` reads: `triangles.f32` (per
/// triangle its three corners, 9 little-endian f32, exactly the values the
/// device traces), `<set>.rays` (per ray origin, t_max, direction, pad: 8
/// values of 4 bytes) and `caustica.csv` (set,query,rays,hits,median and
/// best Mrays/s).
pub fn write_files(dir: &Path, flat: &Flattened, sets: &[RaySet], timings: &[Timing]) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Write {
        path: dir.to_owned(),
        message: e.to_string(),
    })?;
    let corners: Vec<f32> = flat
        .triangles
        .iter()
        .flat_map(|t| [t.v0, t.v1, t.v2])
        .flatten()
        .collect();
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        crate::film::write_atomically(&p, |tmp| std::fs::write(tmp, bytes))
    };
    write("triangles.f32", bytemuck::cast_slice(&corners))?;
    for s in sets {
        write(&format!("{}.rays", s.name), bytemuck::cast_slice(&s.rays))?;
    }
    let mut csv = String::from("set,query,rays,hits,median_mrays,best_mrays\n");
    for t in timings {
        let (median, best) = t.mrays();
        csv += &format!(
            "{},{},{},{},{median:.4},{best:.4}\n",
            t.set,
            query_name(t.query),
            t.rays,
            t.hits
        );
    }
    write("caustica.csv", csv.as_bytes())
}

/// The query's name in reports.
pub fn query_name(q: Query) -> &'static str {
    match q {
        Query::Both => "both",
        Query::Closest => "closest",
        Query::Any => "any",
        Query::Paired => "paired",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_rays_are_in_the_box_with_unit_directions() {
        let rays = random_rays([-1.0, 0.0, 2.0], [1.0, 0.5, 3.0], 10_000);
        let mut mean_dir = [0.0f64; 3];
        for r in &rays {
            assert!((0..3).all(|a| r.origin[a] >= [-1.0, 0.0, 2.0][a] && r.origin[a] <= [1.0, 0.5, 3.0][a]));
            let len2: f32 = r.dir.iter().map(|d| d * d).sum();
            assert!((len2 - 1.0).abs() < 1e-5);
            for (m, d) in mean_dir.iter_mut().zip(r.dir) {
                *m += f64::from(d) / 1e4;
            }
        }
        // Uniform on the sphere: each component's mean is 0 with standard
        // deviation 1/sqrt(3·10⁴) ≈ 0.006; 0.03 is five of them.
        assert!(mean_dir.iter().all(|m| m.abs() < 0.03), "{mean_dir:?}");
        // The same seed gives the same rays.
        assert_eq!(rays[..10], random_rays([-1.0, 0.0, 2.0], [1.0, 0.5, 3.0], 10)[..]);
    }

    /// The random set fills the triangles' box, read from the root's two
    /// device slots: every origin inside the box of all the corners, and
    /// on each axis the origins reach within 2% of its ends (1000 uniform
    /// origins miss an end's 2% with probability 0.98^1000 ≈ 2e-9).
    #[test]
    fn random_rays_fill_the_triangles_box() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fig10.toml");
        let mut scene = crate::scene::file::load(&path).unwrap();
        scene.spheres.clear();
        let flat = crate::flatten::flatten(&scene);
        let corners = flat.triangles.iter().flat_map(|t| [t.v0, t.v1, t.v2]);
        let (lo, hi) = corners.fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), c| {
            (
                std::array::from_fn(|a| lo[a].min(c[a])),
                std::array::from_fn(|a| hi[a].max(c[a])),
            )
        });
        let sets = ray_sets(&scene, &flat, 1000).unwrap();
        let random = sets.iter().find(|s| s.name == "random").unwrap();
        for a in 0..3 {
            let (mut least, mut most) = (f32::MAX, f32::MIN);
            for r in &random.rays {
                assert!(r.origin[a] >= lo[a] && r.origin[a] <= hi[a], "axis {a}: {r:?}");
                least = least.min(r.origin[a]);
                most = most.max(r.origin[a]);
            }
            let margin = 0.02 * (hi[a] - lo[a]);
            assert!(
                least <= lo[a] + margin && most >= hi[a] - margin,
                "axis {a}: {least}..{most} in {lo:?}..{hi:?}"
            );
        }
    }
}
