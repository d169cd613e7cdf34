//! Geometry: the BVH's CPU twin against brute force (no GPU), and the GPU's
//! closest and any hits against the CPU on a grid of rays.

mod common;

use common::Rand;

use caustica::accel::bvh::{self, Aabb, Bvh, CpuRay};
use caustica::accel::triangle::{intersect, RayFrame};
use caustica::scene::mesh::{self, Placement};
use glam::Vec3;

type Tri = [Vec3; 3];

fn bunny() -> Vec<Tri> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes/bunny.obj");
    let raw = mesh::read(&path).unwrap();
    let placement = Placement::identity();
    let (m, _) = mesh::place(&path, &raw, &placement, |_| 0, false).unwrap();
    m.triangles.iter().map(|t| t.map(|i| m.positions[i as usize])).collect()
}

fn soup(n: usize, rng: &mut Rand) -> Vec<Tri> {
    (0..n)
        .map(|_| {
            let c = rng.v(-10.0, 10.0);
            [c + rng.v(-1.0, 1.0), c + rng.v(-1.0, 1.0), c + rng.v(-1.0, 1.0)]
        })
        .collect()
}

fn brute_force(tris: &[Tri], ray: &CpuRay) -> Option<(u32, f32)> {
    let frame = RayFrame::new(ray.origin, ray.dir);
    let mut best: Option<(u32, f32)> = None;
    for (i, t) in tris.iter().enumerate() {
        let t_max = best.map_or(f32::MAX, |b| b.1);
        if let Some((t, _, _)) = intersect(&frame, t[0], t[1], t[2], t_max) {
            best = Some((i as u32, t));
        }
    }
    best
}

/// Random rays, half of them aimed at a random point of a random triangle
/// so most hit: the BVH's closest hit is brute force's, the same triangle
/// at the same t (bit for bit: the same test on the same triangle), or, at
/// a tie on a shared edge, another triangle at the same t.
fn check_against_brute_force(tris: &[Tri], rng: &mut Rand, rays: usize) {
    let bounds: Vec<Aabb> = tris.iter().map(|t| Aabb::of_points(t)).collect();
    let tree = Bvh::build(&bounds, bvh::MAX_LEAF);
    assert!(tree.depth() < bvh::MAX_DEPTH);
    let scene_box = bounds.iter().fold(Aabb::EMPTY, |a, &b| a.union(b));
    let (lo, hi) = (scene_box.min.min_element() - 1.0, scene_box.max.max_element() + 1.0);
    let mut hits = 0;
    for k in 0..rays {
        let origin = rng.v(lo, hi);
        let dir = if k % 2 == 0 {
            let t = tris[(rng.f() * tris.len() as f32) as usize % tris.len()];
            let (a, b) = (rng.f(), rng.f());
            let (a, b) = if a + b > 1.0 { (1.0 - a, 1.0 - b) } else { (a, b) };
            (t[0] + a * (t[1] - t[0]) + b * (t[2] - t[0]) - origin).normalize()
        } else {
            rng.dir()
        };
        let ray = CpuRay { origin, dir };
        let frame = RayFrame::new(origin, dir);
        let got = bvh::closest_hit(&tree, &ray, |p, t_max| {
            let t = tris[p as usize];
            intersect(&frame, t[0], t[1], t[2], t_max).map(|h| h.0)
        });
        let want = brute_force(tris, &ray);
        match (got, want) {
            (Some((gi, gt)), Some((wi, wt))) => {
                assert_eq!(gt, wt, "ray {k}: t differs (triangles {gi} vs {wi})");
                hits += 1;
            }
            (None, None) => {}
            _ => panic!("ray {k}: BVH {got:?} vs brute force {want:?}"),
        }
    }
    assert!(
        hits > rays / 3,
        "only {hits} of {rays} rays hit: the test is not exercising hits"
    );
}

#[test]
fn bvh_matches_brute_force_on_bunny() {
    check_against_brute_force(&bunny(), &mut Rand(0x9e37_79b9_7f4a_7c15), 3000);
}

#[test]
fn bvh_matches_brute_force_on_random_soup() {
    let mut rng = Rand(12345);
    let tris = soup(2000, &mut rng);
    check_against_brute_force(&tris, &mut rng, 3000);
}

/// The build runs large subtrees in parallel; the tree must not depend on
/// how many threads there are (same nodes, same leaf order), and a tree
/// built in parallel must answer rays as brute force does.
#[test]
fn parallel_build_is_deterministic_and_exact() {
    let mut rng = Rand(777);
    let tris = soup(60_000, &mut rng);
    let bounds: Vec<Aabb> = tris.iter().map(|t| Aabb::of_points(t)).collect();
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| Bvh::build(&bounds, bvh::MAX_LEAF))
    };
    let one = on(1);
    assert_eq!(one, on(4), "4 threads built another tree than 1");
    assert!(one.depth() < bvh::MAX_DEPTH);
    check_against_brute_force(&tris, &mut rng, 500);
}

#[test]
fn bvh_of_coincident_triangles_stays_shallow() {
    // 10k copies of one triangle: no plane separates their centroids, so
    // the build splits by count and depth stays logarithmic.
    let t = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let bounds = vec![Aabb::of_points(&t); 10_000];
    let tree = Bvh::build(&bounds, bvh::MAX_LEAF);
    assert!(tree.depth() <= 12, "depth {}", tree.depth());
    let mut seen = tree.order.clone();
    seen.sort_unstable();
    assert_eq!(
        seen,
        (0..10_000).collect::<Vec<u32>>(),
        "every primitive in exactly one leaf"
    );
}

/// The bunny between two spheres, seen from z = 20.
fn bunny_and_spheres() -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    format!(
        r#"
        [camera]
        position = [0, 4, 20]
        look_at = [0, 4, 0]
        [[material]]
        name = "m"
        type = "diffuse"
        [[mesh]]
        file = "{root}/scenes/meshes/bunny.obj"
        material = "m"
        [[sphere]]
        center = [6, 3, 0]
        radius = 2
        material = "m"
        [[sphere]]
        center = [-6, 3, -2]
        radius = 3
        material = "m"
        "#
    )
}

/// The GPU's closest and any hits (through the trace shader's own modules)
/// against the CPU on a 64x64 grid of camera rays through the bunny and
/// two spheres: same primitive, t within 1e-5 relative (the GPU may fuse
/// multiply-adds the CPU rounds separately), same occlusion answer.
#[test]
fn gpu_hits_match_cpu() {
    let Some((device, queue)) = common::gpu() else { return };
    let text = bunny_and_spheres();
    let scene = common::scene(&text);
    let flat = caustica::flatten::flatten(&scene);
    let tris: Vec<Tri> = scene.meshes[0]
        .triangles
        .iter()
        .map(|t| t.map(|i| scene.meshes[0].positions[i as usize]))
        .collect();
    let mut rays = Vec::new();
    for y in 0..64 {
        for x in 0..64 {
            // World points, made relative to the scene's origin (the camera).
            let target =
                Vec3::new(-12.0 + 24.0 * x as f32 / 63.0, 12.0 - 12.0 * y as f32 / 63.0, 0.0) - scene.origin.as_vec3();
            let origin = Vec3::new(0.0, 4.0, 20.0) - scene.origin.as_vec3();
            rays.push(caustica::probe::GpuProbeRay {
                origin: origin.to_array(),
                t_max: 20.0,
                dir: (target - origin).normalize().to_array(),
                _pad0: 0,
            });
        }
    }
    let hits = caustica::probe::probe(&device, &queue, &scene, &flat, &rays).unwrap();
    let mut triangle_hits = 0;
    let mut sphere_hits = 0;
    for (k, (r, h)) in rays.iter().zip(&hits).enumerate() {
        let ray = CpuRay {
            origin: Vec3::from(r.origin),
            dir: Vec3::from(r.dir),
        };
        // CPU: nearest of the triangles' and the spheres' (f64) hits.
        let tri = brute_force(&tris, &ray).map(|(i, t)| (2u32, i, f64::from(t)));
        let sph = scene
            .spheres
            .iter()
            .enumerate()
            .filter_map(|(i, s)| {
                let o = ray.origin.as_dvec3() - s.center.as_dvec3();
                let d = ray.dir.as_dvec3();
                let b = o.dot(d);
                let disc = b * b - (o.length_squared() - f64::from(s.radius).powi(2));
                (disc >= 0.0)
                    .then(|| -b - disc.sqrt())
                    .filter(|&t| t > 0.0)
                    .map(|t| (1u32, i as u32, t))
            })
            .min_by(|a, b| a.2.total_cmp(&b.2));
        let want = [tri, sph].into_iter().flatten().min_by(|a, b| a.2.total_cmp(&b.2));
        match want {
            None => assert_eq!(h.kind, 0, "ray {k}: GPU hit {h:?}, CPU nothing"),
            Some((kind, prim, t)) => {
                assert_eq!(h.kind, kind, "ray {k}: GPU {h:?}, CPU kind {kind} prim {prim} t {t}");
                let gpu_prim = if kind == 2 {
                    flat.triangle_order[h.prim as usize]
                } else {
                    flat.sphere_order[h.prim as usize]
                };
                let close = (f64::from(h.t) - t).abs() <= 1e-5 * t;
                assert!(close, "ray {k}: t {} vs {t}", h.t);
                if kind == 2 && gpu_prim != prim {
                    // A tie on a shared edge: the other triangle must be hit at the same t.
                    let frame = RayFrame::new(ray.origin, ray.dir);
                    let other = tris[gpu_prim as usize];
                    let alt = intersect(&frame, other[0], other[1], other[2], f32::MAX).map(|x| f64::from(x.0));
                    assert!(
                        alt.is_some_and(|a| (a - t).abs() <= 1e-5 * t),
                        "ray {k}: GPU triangle {gpu_prim}, CPU {prim}"
                    );
                } else {
                    assert_eq!(gpu_prim, prim, "ray {k}");
                }
                if kind == 2 {
                    triangle_hits += 1
                } else {
                    sphere_hits += 1
                }
                assert_eq!(
                    h.occluded,
                    u32::from(t < 20.0),
                    "ray {k}: any-hit below t_max 20 (t = {t})"
                );
            }
        }
    }
    assert!(
        triangle_hits > 300 && sphere_hits > 100,
        "{triangle_hits} triangle hits, {sphere_hits} sphere hits"
    );
}

/// The paired walk (bvh.wgsl, traverse_pair: a path's ray and the shadow
/// ray deferred beside it in one walk of a BVH) answers both queries as
/// the two separate walks do: the same arithmetic on the same values, so
/// the same t to the bit, kind and occlusion answer, and the same primitive
/// but where two triangles meet the ray at the same t. Two scenes: the
/// bunny's tree paired, two spheres compiled in; the bunny's paired beside
/// 40 spheres' tree (walked apart). The rays
/// start anywhere around the scene, the any-hit queries at random t_max,
/// so the pairs mix long walks with short ones and rays that miss the
/// box; an odd count leaves the last ray paired with itself.
#[test]
fn paired_walks_answer_as_separate_walks() {
    use caustica::probe::{Probe, Query};
    let Some((device, queue)) = common::gpu() else { return };
    let root = env!("CARGO_MANIFEST_DIR");
    let bunny = format!("[[mesh]]\nfile = \"{root}/scenes/meshes/bunny.obj\"\nmaterial = \"m\"\n");
    let mut rng = Rand(11);
    let many_spheres: String = (0..40)
        .map(|_| {
            let c = rng.v(-6.0, 6.0);
            let r = 0.3 + 1.2 * rng.f();
            format!(
                "[[sphere]]\ncenter = [{}, {}, {}]\nradius = {r}\nmaterial = \"m\"\n",
                c.x,
                c.y + 4.0,
                c.z
            )
        })
        .collect();
    let camera =
        "[camera]\nposition = [0, 4, 20]\nlook_at = [0, 4, 0]\n[[material]]\nname = \"m\"\ntype = \"diffuse\"\n";
    let scenes = [
        ("the bunny's tree, two spheres compiled in", bunny_and_spheres()),
        (
            "the bunny's tree beside the spheres'",
            format!("{camera}{bunny}{many_spheres}"),
        ),
    ];
    for (name, text) in scenes {
        let scene = common::scene(&text);
        let flat = caustica::flatten::flatten(&scene);
        // Positions, as the probe's rays, relative to the scene's origin.
        let (lo, hi) = (scene.meshes.iter().flat_map(|m| m.positions.iter().copied()))
            .chain(
                scene
                    .spheres
                    .iter()
                    .flat_map(|s| [s.center - s.radius, s.center + s.radius]),
            )
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p), hi.max(p))
            });
        let rays: Vec<_> = (0..4097)
            .map(|k| {
                let origin = lo + (hi - lo) * (rng.v(-1.0, 2.0));
                // Half the rays aimed into the scene's box, half anywhere.
                let dir = if k % 2 == 0 {
                    (lo + (hi - lo) * rng.v(0.0, 1.0) - origin).normalize()
                } else {
                    rng.dir()
                };
                caustica::probe::GpuProbeRay {
                    origin: origin.to_array(),
                    t_max: 2.0 * (hi - lo).length() * rng.f(),
                    dir: dir.to_array(),
                    _pad0: 0,
                }
            })
            .collect();
        let run = |query| {
            let probe = Probe::new(&device, &queue, &scene, &flat, query).unwrap();
            let batch = probe.upload(&rays).unwrap();
            probe.run(&batch).unwrap();
            probe.hits(&batch).unwrap()
        };
        let separate = run(Query::Both);
        let paired = run(Query::Paired);
        let (mut triangle_hits, mut occluded) = (0, 0);
        for (k, (s, p)) in separate.iter().zip(&paired).enumerate() {
            let what = || format!("{name}, ray {k}: paired {p:?}, separate {s:?}");
            assert_eq!(p.t.to_bits(), s.t.to_bits(), "{}", what());
            assert_eq!((p.kind, p.occluded), (s.kind, s.occluded), "{}", what());
            if p.prim != s.prim {
                // A tie on a shared edge: the other triangle at the same t,
                // by the CPU twin's test of it to 1e-5 of t (as in
                // gpu_hits_match_cpu: the GPU may fuse multiply-adds).
                assert_eq!(s.kind, 2, "{}", what());
                let r = &rays[k];
                let frame = RayFrame::new(Vec3::from(r.origin), Vec3::from(r.dir));
                let mesh = &scene.meshes[0];
                let [a, b, c] =
                    mesh.triangles[flat.triangle_order[p.prim as usize] as usize].map(|v| mesh.positions[v as usize]);
                let t = intersect(&frame, a, b, c, f32::MAX).map(|x| x.0);
                assert!(t.is_some_and(|t| (t - s.t).abs() <= 1e-5 * s.t), "{}", what());
            }
            triangle_hits += usize::from(s.kind == 2);
            occluded += usize::from(s.occluded != 0);
        }
        // Both queries are exercised: measured 825 and 607 triangle hits,
        // 928 and 892 occluded; the bounds only rule out rays that all
        // miss, or all are blocked.
        assert!(
            triangle_hits > 400 && occluded > 400 && occluded < rays.len() - 400,
            "{name}: {triangle_hits} triangle hits, {occluded} occluded of {}",
            rays.len()
        );
    }
}

/// A small scene's primitives compiled into the shader as literals (scene
/// code, src/specialise/scene_code.rs) give the same hits as the same
/// primitives read from their buffers through a BVH and a list, on camera
/// rays and on random rays from inside the Cornell box (30 triangles, 28 of
/// them tested as coplanar pairs; three spheres, one of them cut by a
/// wall), the any-hit query at a random t_max. Spheres: the same
/// arithmetic on the same values, so the same t to the bit. Triangles:
/// scene code tests each in its own plane (`plane_test`), the buffers by
/// Woop's watertight test, so the same primitive and kind, and t to within
/// rounding: |Δt|·|n̂·d| (how far apart the two hit points are across the
/// plane) at most 1e-3 mm, where the offset n̂·(a − o) of a box a few
/// hundred mm across rounds by ~6e-5 (an ulp of 1000) in either test. The
/// occlusion answers agree but where t_max falls between the two hits.
#[test]
fn scene_code_hits_equal_buffer_hits() {
    let Some((device, queue)) = common::gpu() else { return };
    let root = env!("CARGO_MANIFEST_DIR");
    // A tilted flat quad too, whose second triangle starts at another
    // corner than the first (its barycentrics offset from the first's).
    let dir = common::Dir::new("scene-code-hits");
    let quad = dir.write(
        "quad.obj",
        "v 100 300 100\nv 300 350 150\nv 320 450 350\nv 120 400 300\nf 1 2 3\nf 3 4 1\n",
    );
    let text = format!(
        r#"
        [camera]
        position = [278, 273, -800]
        look_at = [278, 273, 0]
        [[material]]
        name = "m"
        type = "diffuse"
        [[mesh]]
        file = "{root}/scenes/meshes/cornell-box.obj"
        material = "m"
        [[mesh]]
        file = "{}"
        material = "m"
        [[sphere]]
        center = [150, 100, 300]
        radius = 80
        material = "m"
        [[sphere]]
        center = [400, 300, 200]
        radius = 60
        material = "m"
        [[sphere]]
        center = [540, 200, 400]
        radius = 50
        material = "m"
        "#,
        quad.display()
    );
    let scene = common::scene(&text);
    let features = caustica::specialise::Features::of(&scene);
    assert!(features.inline_triangles && features.inline_spheres, "{features:?}");
    let flat = caustica::flatten::flatten(&scene);
    // 14 of the box's 15 quads are flat, and the tilted one, so scene code
    // tests them as pairs: these rays check that path too.
    let paired = caustica::specialise::scene_code::coplanar_pairs(&flat.triangles[..flat.world_triangles]);
    assert_eq!(paired.iter().filter(|p| p.is_some()).count(), 30, "{paired:?}");
    let corners = |prim: u32| {
        let tri = &flat.triangles[prim as usize];
        [tri.v0, tri.v1, tri.v2].map(Vec3::from)
    };
    let unit_normal = |prim: u32| {
        let [v0, v1, v2] = corners(prim);
        (v1 - v0).cross(v2 - v0).normalize()
    };
    // The tilted quad's triangles (their normal along (5, -39, 19)).
    let tilted = |prim: u32| unit_normal(prim).dot(Vec3::new(5.0, -39.0, 19.0).normalize()).abs() > 0.999;
    let mut tilted_hits = 0;
    let origin = scene.origin.as_vec3();
    let mut rng = Rand(0x9e37_79b9_7f4a_7c15);
    let mut rays = Vec::new();
    for y in 0..48 {
        for x in 0..48 {
            let from = Vec3::new(278.0, 273.0, -800.0) - origin;
            let to = Vec3::new(12.0 * x as f32, 12.0 * y as f32, 559.2) - origin;
            rays.push((from, (to - from).normalize(), 2000.0));
        }
    }
    for _ in 0..4096 {
        rays.push((rng.v(0.0, 550.0) - origin, rng.dir(), 800.0 * rng.f()));
    }
    let rays: Vec<_> = rays
        .into_iter()
        .map(|(o, d, t_max)| caustica::probe::GpuProbeRay {
            origin: o.to_array(),
            t_max,
            dir: d.to_array(),
            _pad0: 0,
        })
        .collect();
    let run = |probe: caustica::probe::Probe| {
        let batch = probe.upload(&rays).unwrap();
        probe.run(&batch).unwrap();
        probe.hits(&batch).unwrap()
    };
    use caustica::probe::{Probe, ProbeOptions, Query};
    let compiled = run(Probe::new(&device, &queue, &scene, &flat, Query::Both).unwrap());
    let buffered = ProbeOptions {
        scene_code: false,
        ..Default::default()
    };
    let buffered = run(Probe::with_options(&device, &queue, &scene, &flat, Query::Both, buffered).unwrap());
    let mut kinds = [0usize; 3];
    let mut occluded = 0;
    let mut near_t_max = 0;
    for (k, (a, b)) in compiled.iter().zip(&buffered).enumerate() {
        assert_eq!(a.kind, b.kind, "ray {k}: compiled-in {a:?}, buffered {b:?}");
        if a.kind == 2 {
            let (o, d) = (Vec3::from(rays[k].origin), Vec3::from(rays[k].dir));
            tilted_hits += usize::from(tilted(a.prim));
            let cos = unit_normal(a.prim).dot(d).abs();
            let apart = (a.t - b.t).abs() * cos;
            assert!(apart <= 1e-3, "ray {k}: hit points {apart} mm apart: {a:?}, {b:?}");
            if a.prim != b.prim {
                // A tie where triangles meet (the camera rays aimed at the
                // back wall's edges): the point lies on both, to within
                // 1e-3 mm of each one's edges and plane.
                let p = o + a.t * d;
                for prim in [a.prim, b.prim] {
                    let [v0, v1, v2] = corners(prim);
                    let n = unit_normal(prim);
                    let inside = [(v0, v1), (v1, v2), (v2, v0)]
                        .iter()
                        .all(|&(e0, e1)| n.cross(e1 - e0).normalize().dot(p - e0) >= -1e-3);
                    assert!(
                        inside && n.dot(p - v0).abs() <= 1e-3,
                        "ray {k}: the hit {p} is not on triangle {prim}: {a:?}, {b:?}"
                    );
                }
            }
        } else {
            assert_eq!(
                a.t.to_bits(),
                b.t.to_bits(),
                "ray {k}: compiled-in {a:?}, buffered {b:?}"
            );
        }
        if a.occluded != b.occluded {
            // Each answer is whether its own closest hit lies before
            // t_max, so they part only where t_max falls between the two.
            let t_max = rays[k].t_max;
            assert!(
                a.t.min(b.t) <= t_max && t_max <= a.t.max(b.t),
                "ray {k}: occlusion {a:?}, {b:?} at t_max {t_max}"
            );
            near_t_max += 1;
        }
        kinds[a.kind as usize] += 1;
        occluded += (a.occluded & 1) as usize;
    }
    // Both kinds met often, and the any-hit answer both ways.
    assert!(kinds[1] > 300 && kinds[2] > 3000, "hits by kind {kinds:?}");
    assert!(occluded > 1000 && occluded < rays.len() - 1000, "{occluded} occluded");
    // t_max is uniform over hundreds of mm and the two hits ~1e-4 mm
    // apart: a split answer is a one-in-a-million event per ray.
    assert!(near_t_max <= 2, "{near_t_max} occlusion answers differ");
    assert!(tilted_hits > 40, "{tilted_hits} hits on the tilted quad");
}

/// Whole renders agree too, secondary and shadow rays (with their
/// self-exclusion) included: the three spheres of fig7, the Cornell box
/// lit by its area light (NEE towards emitting triangles) and the two
/// material spheres under a sky (every material kind, rough and smooth,
/// GGX and Beckmann: each record field in use), and the Cornell box under
/// two spot lights (both falloffs) and a point light, each with its primitives
/// and records compiled in and read from buffers, the same dispatches.
/// Without compiled-in triangles: the same paths, so the same image up to
/// the f32 rounding of the running means (the only arithmetic the
/// compiled-in constants may fold differently: a few 1e-7 relative, see
/// common::max_relative_difference). With them: the same paths until a
/// hit rounds differently, so most pixels equal and the same sum.
#[test]
fn scene_code_renders_equal_buffered_renders() {
    use caustica::accumulate::{Renderer, Split};
    let Some((device, queue)) = common::gpu() else { return };
    let root = env!("CARGO_MANIFEST_DIR");
    let spots = common::scene(&format!(
        r#"
        [camera]
        position = [278, 273, -800]
        look_at = [278, 273, 0]
        [[mesh]]
        file = "{root}/scenes/meshes/cornell-box.obj"
        [[light]]
        type = "spot"
        position = [200, 500, 200]
        look_at = [200, 0, 250]
        intensity = [3e5, 2e5, 1e5]
        cutoff = 30
        beam_width = 20
        [[light]]
        type = "spot"
        position = [400, 500, 300]
        look_at = [350, 0, 300]
        intensity = 2e5
        cutoff = 25
        falloff = "cosine"
        [[light]]
        type = "point"
        position = [278, 540, 279.5]
        power = 1e6
        "#
    ));
    let scenes = ["fig7", "cornell-area", "materials-sky", "materials-sky-beckmann"]
        .map(|name| (name, common::repo_scene(name)))
        .into_iter()
        .chain([("spots", spots)]);
    for (name, mut scene) in scenes {
        scene.film.width = 40;
        scene.film.height = 32;
        let features = caustica::specialise::Features::of(&scene);
        assert!(
            features.inline_spheres || features.inline_triangles,
            "{name}: {features:?}"
        );
        let flat = caustica::flatten::flatten(&scene);
        let render = |scene_code: bool| {
            let split = Split {
                scene_code,
                ..Split::device(&device.limits())
            };
            let mut r = Renderer::with_split(&device, &queue, &scene, &flat, split).unwrap();
            r.accumulate(4).unwrap();
            r.accumulate(4).unwrap();
            r.read_back().unwrap().image()
        };
        let (a, b) = (render(true), render(false));
        if features.inline_triangles {
            // Compiled-in triangles are tested in their own planes, the
            // buffered ones by Woop's test (see scene_code_hits_equal_buffer_hits):
            // a path follows its buffered twin until a hit's rounding
            // sends it another way, which at 8 spp leaves most pixels equal.
            let channels: Vec<(f32, f32)> = a
                .pixels
                .iter()
                .zip(&b.pixels)
                .flat_map(|(p, q)| (0..3).map(move |c| (p[c], q[c])))
                .collect();
            let differ = channels
                .iter()
                .filter(|(p, q)| (p - q).abs() > 1e-6 * p.abs().max(q.abs()).max(1e-3))
                .count();
            let (sum_a, sum_b) = channels
                .iter()
                .fold((0.0, 0.0), |(x, y), (p, q)| (x + f64::from(*p), y + f64::from(*q)));
            // Measured: 85 (cornell-area) and 216 (spots) of 3840. A
            // diverged path's sample differs by that path's own noise:
            // 216 channels of ~0.06 with a relative error of ~0.35 at 8 spp
            // move the sum by ~0.3 of its 237 as a standard deviation, so
            // 5e-3 is four of them (measured 3e-6: paths part late, where
            // they carry little); a wrong hit, or a missing or misplaced
            // triangle, changes most pixels and the sum by far more.
            assert!(
                differ * 10 <= channels.len(),
                "{name}: {differ} of {} channels differ",
                channels.len()
            );
            assert!(
                (sum_a - sum_b).abs() <= 5e-3 * sum_b,
                "{name}: sums {sum_a} and {sum_b}"
            );
        } else {
            let worst = common::max_relative_difference(&a, &b);
            assert!(worst <= 1e-6, "{name}: compiled-in vs buffered: {worst}");
        }
        assert!(a.pixels.iter().any(|p| p[0] > 0.01), "{name}: a black image");
    }
}

/// The SAH cost of two trees worked by hand: two unit cubes 2 apart along
/// x (root box 4 x 1 x 1, area 18; each cube's area 6). As one leaf: 2
/// tests over the root's whole area, 2. Split (leaves of one): a visit of
/// the root, TRAVERSAL_COST, and one test each over 6/18 of the area.
/// The areas are exact in f32, so 1e-12 bounds only the f64 division's and
/// sum's rounding.
#[test]
fn sah_cost_of_two_boxes_is_known() {
    let cube = |x: f32| Aabb {
        min: Vec3::new(x, 0.0, 0.0),
        max: Vec3::new(x + 1.0, 1.0, 1.0),
    };
    let bounds = [cube(0.0), cube(3.0)];
    let leaf = Bvh::build(&bounds, bvh::MAX_LEAF);
    assert_eq!(leaf.nodes.len(), 1, "two primitives stay one leaf");
    assert!((leaf.sah_cost() - 2.0).abs() < 1e-12, "{}", leaf.sah_cost());
    let split = Bvh::build(&bounds, 1);
    assert_eq!(split.nodes.len(), 3);
    let want = f64::from(bvh::TRAVERSAL_COST) + 2.0 * 6.0 / 18.0;
    assert!(
        (split.sah_cost() - want).abs() < 1e-12,
        "{} against {want}",
        split.sah_cost()
    );
}
