//! Instancing: a mesh file placed by many `[[mesh]]` entries is read and
//! stored once; the device finds its placements through a top-level BVH.
//! Checked here: the buffers hold one copy, the device's hits agree with
//! brute force over the placed (baked) triangles, and a render matches the
//! render of the same scene baked into world space.

mod common;

use caustica::accel::bvh::{Aabb, CpuRay};
use caustica::accel::triangle::{intersect, RayFrame};
use caustica::gpu::constants::NONE;
use glam::Vec3;

/// `n` bunnies on a grid, each turned and scaled its own way (one of three
/// with a non-uniform scale, which normals must survive), the odd ones in
/// another material, and a floor mesh and a sphere in world space;
/// `smooth`: with interpolated normals.
fn bunnies(n: usize, extra: &str, smooth: bool) -> String {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut s = format!(
        r#"
        [camera]
        position = [0, 40, 70]
        look_at = [0, 0, 0]
        vfov = 50
        [film]
        width = 48
        height = 48
        [render]
        spp = 16
        max_bounces = 3
        {extra}
        [[material]]
        name = "white"
        type = "diffuse"
        albedo = [0.8, 0.8, 0.8]
        [[material]]
        name = "red"
        type = "diffuse"
        albedo = [0.8, 0.2, 0.1]
        [[material]]
        name = "lamp"
        type = "diffuse"
        albedo = [0, 0, 0]
        emission = [4, 4, 4]
        [[sphere]]
        center = [0, 60, 0]
        radius = 15
        material = "lamp"
        [[mesh]]
        file = "{root}/scenes/meshes/cornell-box.obj"
        material = "white"
        scale = [0.6, 0.01, 0.6]
        translate = [0, -1, 0]
        "#
    );
    let side = (n as f64).sqrt().ceil() as usize;
    for i in 0..n {
        let (x, z) = ((i % side) as f64, (i / side) as f64);
        let scale = if i % 3 == 0 {
            "[0.5, 0.8, 0.6]".to_string()
        } else {
            format!("{}", 0.4 + 0.05 * (i % 4) as f64)
        };
        s.push_str(&format!(
            r#"
            [[mesh]]
            file = "{root}/scenes/meshes/bunny.obj"
            material = "{}"
            smooth = {smooth}
            scale = {scale}
            rotate = [0, {}, {}]
            translate = [{}, 0, {}]
            "#,
            if i % 2 == 0 { "white" } else { "red" },
            (i * 37) % 360,
            if i % 5 == 0 { 10 } else { 0 },
            (x - side as f64 / 2.0) * 7.0,
            (z - side as f64 / 2.0) * 7.0,
        ));
    }
    s
}

/// 100 bunnies cost one bunny's triangles, shading and BVH plus one record
/// and at most two top-level nodes per placement.
#[test]
fn a_hundred_instances_cost_one_mesh_plus_the_placements() {
    let many = common::scene(&bunnies(100, "", false));
    assert_eq!(many.instanced.len(), 1);
    assert_eq!(many.instanced[0].instances.len(), 100);
    assert_eq!(many.meshes.len(), 1, "the floor stays in world space");
    let one_mesh = many.instanced[0].mesh.triangles.len();
    assert_eq!(many.triangle_count(), 100 * one_mesh + many.meshes[0].triangles.len());
    let flat = caustica::flatten::flatten(&many);
    assert_eq!(flat.triangles.len(), one_mesh + many.meshes[0].triangles.len());
    // The same scene baked: every bunny's triangles stored.
    let mut baked = many.clone();
    baked.bake_instances();
    let baked_flat = caustica::flatten::flatten(&baked);
    assert_eq!(
        baked_flat.triangles.len(),
        100 * one_mesh + many.meshes[0].triangles.len()
    );
    // Bytes: one bunny's geometry (its BVH built alone: at most as many
    // nodes as the floor's and the bunny's apart) plus the placements.
    let mut lone = common::scene(&bunnies(1, "", false));
    assert!(lone.instanced.is_empty() && lone.meshes.len() == 2);
    lone.spheres.clear();
    let lone_flat = caustica::flatten::flatten(&lone);
    let placements = 101 * std::mem::size_of::<caustica::gpu::GpuInstance>();
    let top_nodes = 2 * 101 * std::mem::size_of::<caustica::gpu::GpuBvhNode>();
    let slack = 4 * std::mem::size_of::<caustica::gpu::GpuBvhNode>();
    assert!(
        flat.device_bytes() <= lone_flat.device_bytes() + placements + top_nodes + slack,
        "100 instances: {} bytes, one bunny {} + placements {placements} + top-level nodes {top_nodes}",
        flat.device_bytes(),
        lone_flat.device_bytes()
    );
    assert!(baked_flat.device_bytes() > 50 * flat.device_bytes());
}

/// The device's closest and any hits on a grid of camera rays against
/// brute force over the placed triangles (f32 watertight tests, as the
/// device's). The device intersects in each instance's object space, so a
/// distance may differ from the world-space one by the rounding of the
/// transform (a few ulps: 1e-5 relative allowed), and a ray within that
/// rounding of an edge may find the neighbour (a tie: checked to hit at the
/// same distance) or, at a silhouette, miss where the world test hits:
/// allowed for at most 3 of the 4096 rays.
#[test]
fn device_hits_match_brute_force_over_the_placed_triangles() {
    let Some((device, queue)) = common::gpu() else { return };
    let scene = common::scene(&bunnies(100, "", false));
    let flat = caustica::flatten::flatten(&scene);
    // Every placed triangle with its (instance number or NONE, index).
    let mut placed: Vec<(u32, u32, [Vec3; 3])> = Vec::new();
    let mut boxes: Vec<(Aabb, std::ops::Range<usize>)> = Vec::new();
    let add = |number: u32, mesh: &caustica::scene::Mesh, placed: &mut Vec<(u32, u32, [Vec3; 3])>| {
        let start = placed.len();
        let mut b = Aabb::EMPTY;
        for (i, t) in mesh.triangles.iter().enumerate() {
            let v = t.map(|k| mesh.positions[k as usize]);
            b = b.union(Aabb::of_points(&v));
            placed.push((number, i as u32, v));
        }
        (b, start..placed.len())
    };
    let world_tris: Vec<_> = scene.meshes.iter().collect();
    assert_eq!(world_tris.len(), 1);
    boxes.push(add(NONE, world_tris[0], &mut placed));
    for (n, inst) in scene.instanced[0].instances.iter().enumerate() {
        boxes.push(add(n as u32, &inst.bake(&scene.instanced[0].mesh), &mut placed));
    }
    let origin = Vec3::new(0.0, 40.0, 70.0) - scene.origin.as_vec3();
    let mut rays = Vec::new();
    for y in 0..64 {
        for x in 0..64 {
            let target =
                Vec3::new(-40.0 + 80.0 * x as f32 / 63.0, 0.0, -40.0 + 80.0 * y as f32 / 63.0) - scene.origin.as_vec3();
            rays.push(caustica::probe::GpuProbeRay {
                origin: origin.to_array(),
                t_max: 80.0,
                dir: (target - origin).normalize().to_array(),
                _pad0: 0,
            });
        }
    }
    let hits = caustica::probe::probe(&device, &queue, &scene, &flat, &rays).unwrap();
    let (mut bunny_hits, mut floor_hits, mut misses) = (0, 0, 0);
    for (k, (r, h)) in rays.iter().zip(&hits).enumerate() {
        let ray = CpuRay {
            origin: Vec3::from(r.origin),
            dir: Vec3::from(r.dir),
        };
        let frame = RayFrame::new(ray.origin, ray.dir);
        let inv = ray.dir.recip();
        let mut best: Option<(usize, f32)> = None;
        for (b, range) in &boxes {
            let (t0, t1) = ((b.min - ray.origin) * inv, (b.max - ray.origin) * inv);
            if t0.min(t1).max_element() > t0.max(t1).min_element() * 1.0001 {
                continue;
            }
            for i in range.clone() {
                let v = placed[i].2;
                if let Some((t, _, _)) = intersect(&frame, v[0], v[1], v[2], best.map_or(f32::MAX, |b| b.1)) {
                    best = Some((i, t));
                }
            }
        }
        // The sphere (the lamp) lies above the camera's view of the grid.
        assert_ne!(h.kind, 1, "ray {k} hit the lamp");
        let gpu = (h.kind == 2).then(|| {
            let number = flat.instance_order[h.instance as usize];
            (number, flat.triangle_order[h.prim as usize], h.t)
        });
        match (best, gpu) {
            (None, None) => {}
            (Some((i, t)), Some((number, prim, gt))) => {
                assert!((gt - t).abs() <= 1e-5 * t, "ray {k}: t {gt} vs {t}");
                if (placed[i].0, placed[i].1) != (number, prim) {
                    // A tie on a shared edge: the device's triangle is hit
                    // at the same distance.
                    let j = placed
                        .iter()
                        .position(|p| (p.0, p.1) == (number, prim))
                        .expect("the device's triangle is placed");
                    let v = placed[j].2;
                    let alt = intersect(&frame, v[0], v[1], v[2], f32::MAX).map(|x| x.0);
                    assert!(
                        alt.is_some_and(|a| (a - t).abs() <= 1e-5 * t),
                        "ray {k}: device {:?}, brute force {:?}",
                        (number, prim),
                        (placed[i].0, placed[i].1)
                    );
                }
                if number == NONE {
                    floor_hits += 1;
                } else {
                    bunny_hits += 1;
                }
                assert_eq!(h.occluded, u32::from(t < 80.0), "ray {k}: any hit below 80 (t = {t})");
            }
            (want, got) => {
                misses += 1;
                assert!(misses <= 3, "ray {k}: brute force {want:?}, device {got:?}");
            }
        }
    }
    assert!(
        bunny_hits > 800 && floor_hits > 800,
        "{bunny_hits} bunny hits, {floor_hits} floor hits"
    );
}

/// A render of instanced bunnies and the same scene baked into world space
/// (same seeds): the paths are the same but for the rounding of the
/// placements (the device's transforms against the host's), where a path
/// may go another way. Measured: every pixel within 1.4e-7 (a few ulps);
/// required: the image sums within 0.5% and 99% of the pixels within 1e-4
/// relative (a path that went another way moves its pixel by far more).
/// Smooth bunnies check the normals' trip through the inverse transpose:
/// their normals are stored octahedral, within 5e-5 rad, each side in its
/// own space (object, world), so shading normals differ by up to 1e-4 rad
/// and some paths bounce elsewhere: measured, 99% of the pixels within
/// 2e-3; required, within 1e-2. Transforming the normals by the object's
/// to-world matrix instead puts 1% of the pixels 0.17 or more apart.
#[test]
fn instanced_render_matches_the_baked_scene() {
    let Some((device, queue)) = common::gpu() else { return };
    for (extra, smooth) in [("", false), ("light_sampling = \"bsdf\"", false), ("", true)] {
        let scene = common::scene(&bunnies(9, extra, smooth));
        assert_eq!(scene.instanced.len(), 1);
        let mut baked = scene.clone();
        baked.bake_instances();
        let a = common::render(&device, &queue, &scene).image();
        let b = common::render(&device, &queue, &baked).image();
        let sum = |p: &[f32; 3]| f64::from(p[0] + p[1] + p[2]);
        let (ma, mb): (f64, f64) = (a.pixels.iter().map(sum).sum(), b.pixels.iter().map(sum).sum());
        let tolerance = if smooth { 1e-2 } else { 1e-4 };
        assert!((ma - mb).abs() <= 5e-3 * mb, "{extra}: image sums {ma} vs {mb}");
        let alike = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .filter(|(p, q)| (sum(p) - sum(q)).abs() <= tolerance * sum(q).max(1e-3))
            .count();
        assert!(
            alike * 100 >= a.pixels.len() * 99,
            "{extra}: only {alike} of {} pixels alike",
            a.pixels.len()
        );
    }
}

/// A placement that emits is baked into world space (area lights are
/// sampled there); the others still share the file, if enough remain to be
/// worth it (a few small copies are stored placed: 1 MiB saved at least).
#[test]
fn emitting_placements_are_baked_and_small_copies_stored_placed() {
    let root = env!("CARGO_MANIFEST_DIR");
    let entry = |material: &str, x: usize| {
        format!(
            "[[mesh]]\nfile = \"{root}/scenes/meshes/bunny.obj\"\nmaterial = \"{material}\"\ntranslate = [{x}, 0, 0]\n"
        )
    };
    let head = "[camera]\nposition = [0, 0, 50]\nlook_at = [0, 0, 0]\n[[material]]\nname = \"w\"\ntype = \"diffuse\"\n[[material]]\nname = \"lamp\"\ntype = \"diffuse\"\nemission = [1, 1, 1]\n";
    // Three bunnies: 2 x 176 kB of copies, stored placed.
    let three: String = (0..3)
        .map(|i| entry(if i == 1 { "lamp" } else { "w" }, 20 * i))
        .collect();
    let three = common::scene(&format!("{head}{three}"));
    assert!(three.instanced.is_empty());
    assert_eq!(three.meshes.len(), 3);
    // Ten, one a lamp: nine shared (8 x 176 kB saved), the lamp placed.
    let ten: String = (0..10)
        .map(|i| entry(if i == 1 { "lamp" } else { "w" }, 20 * i))
        .collect();
    let ten = common::scene(&format!("{head}{ten}"));
    assert_eq!(ten.instanced.len(), 1);
    assert_eq!(ten.instanced[0].instances.len(), 9);
    assert_eq!(ten.meshes.len(), 1);
    let flat = caustica::flatten::flatten(&ten);
    assert_eq!(flat.emitters.len(), ten.meshes[0].triangles.len());
    assert!(caustica::specialise::Features::of(&ten).emitters);
}

/// A placement that sends a vertex past f32's range is an error naming the
/// file and the entry, instanced or stored placed.
#[test]
fn an_overflowing_placement_is_an_error() {
    let root = env!("CARGO_MANIFEST_DIR");
    let entry = |scale: &str| {
        format!("[[mesh]]\nfile = \"{root}/scenes/meshes/bunny.obj\"\nmaterial = \"w\"\nscale = {scale}\n")
    };
    for copies in [2, 10] {
        let entries: String = (0..copies).map(|i| entry(if i == 1 { "1e38" } else { "1" })).collect();
        let text = format!(
            "[camera]\nposition = [0, 0, 50]\nlook_at = [0, 0, 0]\n[[material]]\nname = \"w\"\ntype = \"diffuse\"\n{entries}"
        );
        let e = caustica::scene::parse(&text, "t.toml").unwrap_err().to_string();
        assert!(
            e.contains("bunny.obj") && e.contains("mesh[1]") && e.contains("overflows"),
            "{copies} copies: {e}"
        );
    }
}
