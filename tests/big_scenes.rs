//! Scenes past one storage binding: triangles, BVH nodes and shading
//! records bound as windows of one buffer (src/gpu/split.rs). With windows
//! forced small, a scene's hits and its image are those of the scene bound
//! whole: the same records reached through other bindings.

mod common;

use caustica::accumulate::Split;
use caustica::gpu::split::Windows;
use caustica::probe::{GpuProbeRay, Probe, ProbeOptions, Query};
use caustica::Renderer;

/// Two bunnies (stored placed: too small to instance) on a floor under a
/// point light and a sky; `smooth` gives them normals and planar uvs, three
/// 16-byte shading records per triangle.
fn scene(smooth: bool) -> caustica::Scene {
    let root = env!("CARGO_MANIFEST_DIR");
    let bunny = |x: f64, turn: f64| {
        format!(
            "[[mesh]]\nfile = \"{root}/scenes/meshes/bunny.obj\"\nmaterial = \"w\"\nsmooth = {smooth}\n\
             rotate = [0, {turn}, 0]\ntranslate = [{x}, 0, 0]\n"
        )
    };
    let mut scene = common::scene(&format!(
        "[camera]\nposition = [0, 12, 40]\nlook_at = [0, 4, 0]\nvfov = 40\n\
         [film]\nwidth = 40\nheight = 32\n[render]\nspp = 8\nmax_bounces = 3\nbackground = [0.3, 0.4, 0.5]\n\
         [[material]]\nname = \"w\"\ntype = \"diffuse\"\nalbedo = [0.7, 0.6, 0.5]\n\
         [[light]]\ntype = \"point\"\nposition = [10, 30, 20]\npower = 20000\n\
         [[mesh]]\nfile = \"{root}/scenes/meshes/cornell-box.obj\"\nmaterial = \"w\"\nscale = [0.4, 0.01, 0.4]\n\
         {}{}",
        bunny(-6.0, 20.0),
        bunny(6.0, 200.0)
    ));
    if smooth {
        for m in scene.meshes.iter_mut().filter(|m| !m.normals.is_empty()) {
            m.uvs = m.positions.iter().map(|p| glam::Vec2::new(p.x, p.y)).collect();
        }
    }
    scene
}

/// The window counts a binding limit gives the scene's three arrays.
fn windows(flat: &caustica::flatten::Flattened, limit: u64) -> [u32; 3] {
    let of = |records: usize, record: usize| Windows::of(records as u64, record as u64, limit, 256).count;
    [
        of(flat.triangles.len(), 48),
        of(flat.nodes.len(), 32),
        of(flat.shading.len(), 16),
    ]
}

/// Flat bunnies at 128 KiB bindings (triangles in 4 windows, nodes in 2) and
/// smooth textured ones at 256 KiB (triangles in 2, shading records in 2): every
/// probe answer equals the whole binding's, bit for bit (the same test on
/// the same records), and so does the image but for the f32 rounding of
/// merged dispatches (1e-6 relative, as for split films).
#[test]
fn windowed_scenes_match_whole_ones() {
    let Some((device, queue)) = common::gpu() else { return };
    for (smooth, limit, want) in [(false, 128u64 << 10, [4, 2, 1]), (true, 256 << 10, [2, 1, 2])] {
        let scene = scene(smooth);
        let flat = caustica::flatten::flatten(&scene);
        assert_eq!(windows(&flat, limit), want, "smooth {smooth}: windows at {limit} bytes");
        // Probe: a grid of camera rays.
        let origin = glam::Vec3::new(0.0, 12.0, 40.0) - scene.origin.as_vec3();
        let rays: Vec<GpuProbeRay> = (0..48 * 48)
            .map(|k| {
                let target = glam::Vec3::new(-14.0 + (k % 48) as f32 * 0.6, 14.0 - (k / 48) as f32 * 0.3, 0.0)
                    - scene.origin.as_vec3();
                GpuProbeRay {
                    origin: origin.to_array(),
                    t_max: 45.0,
                    dir: (target - origin).normalize().to_array(),
                    _pad0: 0,
                }
            })
            .collect();
        let answers = |limit: u64| {
            let options = ProbeOptions {
                max_binding: limit,
                ..Default::default()
            };
            let probe = Probe::with_options(&device, &queue, &scene, &flat, Query::Both, options).unwrap();
            let batch = probe.upload(&rays).unwrap();
            probe.run(&batch).unwrap();
            probe.hits(&batch).unwrap()
        };
        let (whole, windowed) = (answers(u64::MAX), answers(limit));
        assert_eq!(whole, windowed, "smooth {smooth}: probe answers");
        let hits = whole.iter().filter(|h| h.kind == 2).count();
        assert!(hits > 500, "{hits} triangle hits");
        // Render.
        let render = |limit: u64| {
            let split = Split {
                scene_binding_bytes: limit,
                ..Split::device(&device.limits())
            };
            let mut r = Renderer::with_split(&device, &queue, &scene, &flat, split).unwrap();
            r.accumulate(4).unwrap();
            r.accumulate(4).unwrap();
            r.read_back().unwrap().image()
        };
        let (a, b) = (render(u64::MAX), render(limit));
        let worst = common::max_relative_difference(&a, &b);
        assert!(worst <= 1e-6, "smooth {smooth}: windowed vs whole image: {worst}");
        assert!(a.pixels.iter().any(|p| p[0] > 0.5));
    }
}

/// A binding limit that would need more than four windows is refused with
/// the sizes, not left to the driver.
#[test]
fn too_many_windows_is_a_clear_error() {
    let Some((device, queue)) = common::gpu() else { return };
    let scene = scene(false);
    let flat = caustica::flatten::flatten(&scene);
    let split = Split {
        scene_binding_bytes: 16 << 10,
        ..Split::device(&device.limits())
    };
    let e = Renderer::with_split(&device, &queue, &scene, &flat, split)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("`triangles` array") && e.contains("354144 bytes") && e.contains("4 textures"),
        "{e}"
    );
}

/// The four-dragon scene (scenes/four-dragons.toml: four different
/// 871k-triangle meshes, 3.49M triangles, 167 MB of triangles and 56 MB of
/// shading records, past lavapipe's 128 MiB storage bindings, in one
/// texture each) on the device against
/// the CPU twin of the BVH traversal over the same triangles, on a 64x64
/// grid of camera rays: the same triangle at the same distance (1e-5
/// relative), or at a tie on a shared edge another hit at that distance.
/// Ignored by default: the meshes are not in the repository (see the
/// scene's header); run with `cargo test --release --test big_scenes --
/// --ignored` once they are made.
#[test]
#[ignore]
fn four_dragons_match_the_cpu_twin() {
    use caustica::accel::bvh::{closest_hit, Aabb, Bvh, CpuRay, MAX_LEAF};
    use caustica::accel::triangle::{intersect, RayFrame};
    use glam::Vec3;
    let Some((device, queue)) = common::gpu() else { return };
    let mut scene = common::repo_scene("four-dragons");
    // Triangles only: the probe's sphere hits (the room) are not compared.
    scene.spheres.clear();
    assert!(scene.instanced.is_empty() && scene.triangle_count() > 3_400_000);
    let flat = caustica::flatten::flatten(&scene);
    let limits = device.limits();
    let triangle_windows = Windows::of(
        flat.triangles.len() as u64,
        48,
        caustica::gpu::split::texture_bytes(limits.max_texture_dimension_2d),
        1,
    );
    eprintln!(
        "{} triangles, {} nodes, {} shading records; triangles in {} windows",
        flat.triangles.len(),
        flat.nodes.len(),
        flat.shading.len(),
        triangle_windows.count
    );
    let rays = caustica::raybench::primary_rays(&scene, 64 * 64);
    let hits = caustica::probe::probe(&device, &queue, &scene, &flat, &rays).unwrap();
    let vertices = |i: usize| {
        let t = &flat.triangles[i];
        [Vec3::from(t.v0), Vec3::from(t.v1), Vec3::from(t.v2)]
    };
    let bounds: Vec<Aabb> = (0..flat.triangles.len())
        .map(|i| Aabb::of_points(&vertices(i)))
        .collect();
    let twin = Bvh::build(&bounds, MAX_LEAF);
    let mut triangle_hits = 0;
    for (k, (r, h)) in rays.iter().zip(&hits).enumerate() {
        let ray = CpuRay {
            origin: Vec3::from(r.origin),
            dir: Vec3::from(r.dir),
        };
        let frame = RayFrame::new(ray.origin, ray.dir);
        let test = |i: usize, t_max: f32| {
            let v = vertices(i);
            intersect(&frame, v[0], v[1], v[2], t_max).map(|x| x.0)
        };
        match closest_hit(&twin, &ray, |i, t_max| test(i as usize, t_max)) {
            None => assert_eq!(h.kind, 0, "ray {k}: device {h:?}, twin nothing"),
            Some((i, t)) => {
                assert_eq!(h.kind, 2, "ray {k}: device {h:?}, twin triangle {i} at {t}");
                assert!((h.t - t).abs() <= 1e-5 * t, "ray {k}: t {} vs {t}", h.t);
                if h.prim != i {
                    let alt = test(h.prim as usize, f32::MAX);
                    assert!(
                        alt.is_some_and(|a| (a - t).abs() <= 1e-5 * t),
                        "ray {k}: device {}, twin {i}",
                        h.prim
                    );
                }
                triangle_hits += 1;
            }
        }
    }
    assert!(triangle_hits > 400, "{triangle_hits} dragon hits");
    eprintln!("{triangle_hits} of {} rays hit a dragon, all as the twin", rays.len());
}
