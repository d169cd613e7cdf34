//! Mesh loading: bad files give clear errors (no panic, exit code 2 from
//! the CLI), degenerate triangles are dropped with a count, PLY and OBJ of
//! the same shape load the same, and closed meshes pass furnace tests.

mod common;

use common::{icosphere, Dir};

use std::process::Command;

use caustica::scene::{parse_in, Scene};

/// A scene holding one `[[mesh]]` with the given extra keys.
fn mesh_scene(mesh_keys: &str) -> String {
    format!(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[film]\nwidth = 8\nheight = 8\n\
         [[material]]\nname = \"m\"\ntype = \"diffuse\"\n[[mesh]]\n{mesh_keys}\n"
    )
}

fn load(dir: &Dir, text: &str) -> caustica::Result<Scene> {
    parse_in(text, "scene.toml", &dir.0)
}

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

#[test]
fn missing_obj_mtl_and_texture_are_named() {
    let d = Dir::new("missing");
    let e = load(&d, &mesh_scene("file = \"nope.obj\"\nmaterial = \"m\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nope.obj") && e.contains("cannot read"), "{e}");

    d.write("uses-mtl.obj", format!("mtllib gone.mtl\nusemtl red\n{QUAD}"));
    let e = load(&d, &mesh_scene("file = \"uses-mtl.obj\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("uses-mtl.obj") && e.contains("MTL"), "{e}");

    d.write("tex.mtl", "newmtl t\nKd 1 1 1\nmap_Kd missing.png\n");
    d.write("tex.obj", format!("mtllib tex.mtl\nvt 0 0\nusemtl t\n{QUAD}"));
    let e = load(&d, &mesh_scene("file = \"tex.obj\"")).unwrap_err().to_string();
    assert!(e.contains("missing.png"), "{e}");
}

#[test]
fn bad_indices_nan_vertices_and_empty_meshes_are_errors() {
    let d = Dir::new("bad");
    d.write("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    let e = load(&d, &mesh_scene("file = \"range.obj\"\nmaterial = \"m\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("range.obj"), "{e}");

    d.write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    let e = load(&d, &mesh_scene("file = \"nan.obj\"\nmaterial = \"m\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nan.obj") && e.contains("vertex 2"), "{e}");

    d.write("empty.obj", "# nothing\nv 0 0 0\n");
    let e = load(&d, &mesh_scene("file = \"empty.obj\"\nmaterial = \"m\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("empty.obj") && e.contains("no triangles"), "{e}");

    d.write("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    let e = load(&d, &mesh_scene("file = \"flat.obj\"\nmaterial = \"m\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("zero area"), "{e}");

    d.write("bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
    let e = load(&d, &mesh_scene("file = \"bad.ply\"\nmaterial = \"m\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.ply") && e.contains("out of range"), "{e}");

    let e = load(&d, &mesh_scene("file = \"flat.obj\"\nmaterial = \"m\"\nscale = 0"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("mesh[0].scale"), "{e}");
    let e = load(&d, &mesh_scene("file = \"flat.obj\"")).unwrap_err().to_string();
    assert!(e.contains("mesh[0].material"), "{e}");
}

#[test]
fn degenerate_triangles_are_dropped_with_a_count() {
    let d = Dir::new("degenerate");
    // Two good triangles and three zero-area ones (repeated and collinear vertices).
    d.write(
        "d.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 3 4\nf 1 1 2\nf 1 2 5\nf 3 3 3\n",
    );
    let s = load(&d, &mesh_scene("file = \"d.obj\"\nmaterial = \"m\"")).unwrap();
    assert_eq!(s.meshes[0].triangles.len(), 2);
    assert_eq!(s.warnings.len(), 1);
    assert!(
        s.warnings[0].contains("dropped 3 zero-area triangles"),
        "{:?}",
        s.warnings
    );
}

#[test]
fn ply_ascii_and_binary_load_like_obj() {
    let d = Dir::new("ply");
    let header = |format: &str| {
        format!("ply\nformat {format} 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n")
    };
    d.write(
        "q.ply",
        format!("{}0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n", header("ascii")),
    );
    let mut bin = header("binary_little_endian").into_bytes();
    for v in [[0f32, 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]] {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    bin.push(4);
    for i in [0i32, 1, 2, 3] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    d.write("qb.ply", bin);
    d.write("q.obj", QUAD);
    let get = |f: &str| {
        let m = load(
            &d,
            &mesh_scene(&format!("file = \"{f}\"\nmaterial = \"m\"\nsmooth = true")),
        )
        .unwrap()
        .meshes
        .remove(0);
        (m.positions, m.triangles, m.normals)
    };
    let obj = get("q.obj");
    assert_eq!(get("q.ply"), obj);
    assert_eq!(get("qb.ply"), obj);
    // The quad's computed smooth normals are its face normal, +z.
    assert!(
        obj.2.iter().all(|n| (*n - glam::Vec3::Z).length() < 1e-6),
        "{:?}",
        obj.2
    );
}

#[test]
fn mtl_colours_become_materials_and_transforms_apply() {
    let d = Dir::new("mtl");
    d.write("c.mtl", "newmtl red\nKd 0.9 0.1 0.1\nnewmtl hot\nKd 2 0.5 0.5\n");
    d.write(
        "c.obj",
        "mtllib c.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3\nusemtl hot\nf 1 3 4\n",
    );
    let s = load(
        &d,
        &mesh_scene("file = \"c.obj\"\nscale = [2, 3, 4]\nrotate = [0, 0, 90]\ntranslate = [10, 0, 0]"),
    )
    .unwrap();
    let names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["m", "c.obj/red", "c.obj/hot"]);
    assert_eq!(s.materials[1].albedo, glam::Vec3::new(0.9, 0.1, 0.1));
    // Kd above 1 is clamped (energy conservation) with a warning.
    assert_eq!(s.materials[2].albedo, glam::Vec3::new(1.0, 0.5, 0.5));
    assert!(s.warnings.iter().any(|w| w.contains("clamped")), "{:?}", s.warnings);
    assert_eq!(s.meshes[0].materials, [1, 2]);
    // (1, 0, 0) scaled to (2, 0, 0), rotated 90° about z to (0, 2, 0), moved by +10 x.
    // Stored relative to the camera at (0, 0, 5).
    assert!((s.meshes[0].positions[1] - glam::Vec3::new(10.0, 2.0, -5.0)).length() < 1e-5);
}

#[test]
fn cli_reports_mesh_errors_with_exit_code_2() {
    let d = Dir::new("cli");
    let scene = d.write("scene.toml", mesh_scene("file = \"absent.obj\"\nmaterial = \"m\""));
    let out = Command::new(env!("CARGO_BIN_EXE_caustica"))
        .args(["render", scene.to_str().unwrap(), "-o"])
        .arg(d.0.join("out.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("absent.obj") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(!d.0.join("out.png").exists());
}

/// Furnace tests on a closed mesh: a diffuse icosphere of albedo ρ reads ρ
/// wherever the camera sees it (one bounce always escapes a convex mesh, so
/// any self-intersection of spawned rays would show as ρ²), and a glass one
/// reads 1 on average (Fresnel-weighted choices conserve energy; inside and
/// outside come from the winding).
#[test]
fn icosphere_furnaces() {
    let Some((device, queue)) = common::gpu() else { return };
    let d = Dir::new("furnace");
    d.write("ico.obj", icosphere(3));
    let spp = 128;
    let text = |material: &str, smooth: bool| {
        format!(
            "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nvfov = 40\n[film]\nwidth = 32\nheight = 32\n\
             [render]\nspp = {spp}\nbackground = [1, 1, 1]\n[[material]]\nname = \"m\"\n{material}\n\
             [[mesh]]\nfile = \"ico.obj\"\nmaterial = \"m\"\nsmooth = {smooth}\n"
        )
    };
    let rho = 0.4f32;
    let s = load(
        &d,
        &text(&format!("type = \"diffuse\"\nalbedo = [{rho}, {rho}, {rho}]"), false),
    )
    .unwrap();
    let acc = common::render(&device, &queue, &s);
    assert_eq!(acc.nonfinite, 0);
    let img = acc.image();
    let centre = img.get(16, 16)[0];
    // Every sample of a pixel inside the disk is exactly ρ: running means of
    // equal values.
    assert!((centre - rho).abs() < 1e-6, "centre {centre}");
    for p in &img.pixels {
        assert!(p[0] >= rho - 1e-6 && p[0] <= 1.0 + 1e-6, "{p:?}");
    }
    for smooth in [false, true] {
        let s = load(&d, &text("type = \"glass\"\nior = 1.5", smooth)).unwrap();
        let acc = common::render(&device, &queue, &s);
        assert_eq!(acc.nonfinite, 0, "smooth {smooth}");
        let img = acc.image();
        let mean = img.pixels.iter().map(|p| f64::from(p[1])).sum::<f64>() / img.pixels.len() as f64;
        // Unlike the analytic sphere (within 1e-3), the faceted one is
        // noisier: light that total internal reflection traps between facets
        // (a sphere traps none: every internal ray keeps its angle) survives
        // Russian roulette rarely and with large weights, so the estimate is
        // skewed and approaches 1 slowly (measured with this sampler and
        // roulette: flat 1.0052 / 1.0024 / 0.9999 / 1.0027 / 1.0007 at 32 /
        // 64 / 128 / 256 / 512 spp, smooth 0.99992-0.99997 at 64-512 since
        // glass follows the shading normal, 0.9991-0.9993 before). 5e-3 at 128 spp
        // bounds that; energy lost or gained by a wrong lobe moves it by
        // percents.
        eprintln!("glass icosphere, smooth {smooth}: mean {mean}");
        assert!((mean - 1.0).abs() < 5e-3, "smooth {smooth}: mean {mean}");
    }
}

/// Issue 9's silent truncation: on lavapipe a glass mesh lost samples once
/// one dispatch ran 96+ samples per pixel (llvmpipe's loop limit ended the
/// traversals in flight: false misses, then nothing). Dispatches far past
/// that must still give every pixel all its samples, report the cut ones,
/// and give the image that small dispatches give (every sample has its own
/// random stream, so cut samples rendered again are the same samples).
#[test]
fn samples_cut_by_the_loop_limit_are_rendered_again() {
    let Some((device, queue)) = common::gpu() else { return };
    let d = Dir::new("dispatch");
    d.write("ico.obj", icosphere(3));
    let text = "[camera]\nposition = [0, 0, 4]\nlook_at = [0, 0, 0]\nvfov = 40\n[film]\nwidth = 16\nheight = 16\n\
                [render]\nbackground = [1, 1, 1]\n[[material]]\nname = \"m\"\ntype = \"glass\"\nfresnel = \"none\"\n\
                [[mesh]]\nfile = \"ico.obj\"\nmaterial = \"m\"\n";
    let s = load(&d, text).unwrap();
    let render = |k: u32, times: u32| {
        let mut r = caustica::Renderer::new(&device, &queue, &s).unwrap();
        let mut cut = 0;
        for _ in 0..times {
            let report = r.accumulate(k).unwrap();
            // A cut dispatch is followed by catch-ups, an uncut one is alone.
            assert_eq!(report.catch_ups > 0, report.truncated > 0, "{report:?}");
            cut += report.truncated;
        }
        let acc = r.read_back().unwrap();
        assert_eq!(acc.truncated, cut);
        acc
    };
    // 8 samples per dispatch stay far below the limit; 512 exceed it.
    let small = render(8, 64);
    let large = render(512, 1);
    eprintln!(
        "cut samples: {} at k = 8, {} at k = 512",
        small.truncated, large.truncated
    );
    if device.adapter_info().device_type == wgpu::DeviceType::Cpu {
        assert!(large.truncated > 0, "k = 512 should exceed llvmpipe's loop limit");
    }
    assert_eq!((small.truncated, small.skipped, large.skipped), (0, 0, 0));
    for acc in [&small, &large] {
        assert_eq!(acc.nonfinite, 0);
        assert!((0..acc.even.len()).all(|i| acc.count(i) == 512), "a pixel lost samples");
    }
    // The same samples, merged in other groupings: equal to f32 rounding of
    // the running means (64 merges against 1; values near 1).
    let (a, b) = (small.image(), large.image());
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        for c in 0..3 {
            assert!((p[c] - q[c]).abs() <= 2e-5, "{p:?} vs {q:?}");
        }
    }
}

#[test]
fn texture_colour_is_decoded_from_srgb() {
    let Some((device, queue)) = common::gpu() else { return };
    let d = Dir::new("texture");
    // A 2x2 texture of one colour: bilinear filtering returns it exactly.
    let texel = [200u8, 100, 30, 255];
    let png = image::RgbaImage::from_pixel(2, 2, image::Rgba(texel));
    png.save(d.0.join("t.png")).unwrap();
    d.write("t.mtl", "newmtl t\nKd 1 1 1\nmap_Kd t.png\n");
    d.write(
        "quad.obj",
        "mtllib t.mtl\nv -4 -4 0\nv 4 -4 0\nv 4 4 0\nv -4 4 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl t\nf 1/1 2/2 3/3 4/4\n",
    );
    let text = "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n[film]\nwidth = 8\nheight = 8\n\
                [render]\nspp = 4\nbackground = [1, 1, 1]\n[[mesh]]\nfile = \"quad.obj\"\n";
    let s = load(&d, text).unwrap();
    let img = common::render(&device, &queue, &s).image();
    let want = texel.map(common::srgb_to_linear);
    for p in &img.pixels {
        for c in 0..3 {
            // Furnace: a diffuse quad under background 1 reflects exactly its
            // albedo back; 1e-5 covers the shader's pow() and unorm decode.
            assert!((p[c] - want[c]).abs() < 1e-5, "{p:?} vs {want:?}");
        }
    }
}

/// A float image (OpenEXR) as an albedo texture holds linear values: a
/// furnace render of a quad textured with one linear colour returns that
/// colour, through the MTL's map_Kd and through a material's `albedo`
/// with `texture_linear` (Mitsuba's `raw`, which a float image ignores).
/// Its texels are kept as 8-bit sRGB codes (within half a step, 0.6-1.1%
/// at these values, as any 8-bit texture): the render equals each value's
/// nearest code decoded, to the 1e-5 of the shader's decode. Read as
/// 8-bit codes of the linear values, as before, the colour came out
/// 0.216, 0.033, 0.004.
#[test]
fn float_textures_are_linear() {
    let Some((device, queue)) = common::gpu() else { return };
    let d = Dir::new("float-texture");
    let colour = [0.5f32, 0.2, 0.05];
    let exr = image::Rgba32FImage::from_pixel(2, 2, image::Rgba([colour[0], colour[1], colour[2], 1.0]));
    image::DynamicImage::ImageRgba32F(exr).save(d.0.join("t.exr")).unwrap();
    d.write("t.mtl", "newmtl t\nKd 1 1 1\nmap_Kd t.exr\n");
    d.write(
        "quad.obj",
        "mtllib t.mtl\nv -4 -4 0\nv 4 -4 0\nv 4 4 0\nv -4 4 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl t\nf 1/1 2/2 3/3 4/4\n",
    );
    let head = "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n[film]\nwidth = 8\nheight = 8\n\
                [render]\nspp = 4\nbackground = [1, 1, 1]\n";
    let by_mtl = format!("{head}[[mesh]]\nfile = \"quad.obj\"\n");
    let raw = format!(
        "{head}[[material]]\nname = \"t\"\ntype = \"diffuse\"\nalbedo = \"t.exr\"\ntexture_linear = true\n\
         [[mesh]]\nfile = \"quad.obj\"\nmaterial = \"t\"\n"
    );
    // The nearest 8-bit sRGB code of each value (IEC 61966-2-1), decoded.
    let want = colour.map(|v| {
        let encoded = 1.055 * f64::from(v).powf(1.0 / 2.4) - 0.055;
        common::srgb_to_linear((255.0 * encoded).round() as u8)
    });
    for text in [by_mtl, raw] {
        let s = load(&d, &text).unwrap();
        let img = common::render(&device, &queue, &s).image();
        for p in &img.pixels {
            for c in 0..3 {
                assert!((p[c] - want[c]).abs() < 1e-5, "{p:?} vs {want:?} (of {colour:?})");
            }
        }
    }
}

/// One shape of a Mitsuba `serialized` file: version 3 or 4, its
/// vertices (f32, or f64 with `double`), optional normals and uvs, a
/// colour per vertex when `colours` (skipped by readers), and triangles.
struct SerializedShape<'a> {
    positions: &'a [[f64; 3]],
    normals: Option<&'a [[f64; 3]]>,
    uvs: Option<&'a [[f64; 2]]>,
    colours: bool,
    double: bool,
    triangles: &'a [[u32; 3]],
}

/// A serialized file of `shapes` (the layout Mitsuba 0.5-3 write and read:
/// each shape's marker and version, its zlib stream, then the table of
/// offsets and the count).
fn serialized(version: u16, shapes: &[SerializedShape]) -> Vec<u8> {
    use std::io::Write;
    let mut file = Vec::new();
    let mut offsets = Vec::new();
    for s in shapes {
        offsets.push(file.len() as u64);
        file.extend_from_slice(&0x041Cu16.to_le_bytes());
        file.extend_from_slice(&version.to_le_bytes());
        let mut body = Vec::new();
        let flags = u32::from(s.normals.is_some())
            | (2 * u32::from(s.uvs.is_some()))
            | (8 * u32::from(s.colours))
            | if s.double { 0x2000 } else { 0x1000 };
        body.extend_from_slice(&flags.to_le_bytes());
        if version == 4 {
            body.extend_from_slice(b"shape\0");
        }
        body.extend_from_slice(&(s.positions.len() as u64).to_le_bytes());
        body.extend_from_slice(&(s.triangles.len() as u64).to_le_bytes());
        let mut reals = |values: &mut dyn Iterator<Item = f64>| {
            for v in values {
                if s.double {
                    body.extend_from_slice(&v.to_le_bytes());
                } else {
                    body.extend_from_slice(&(v as f32).to_le_bytes());
                }
            }
        };
        reals(&mut s.positions.iter().flatten().copied());
        if let Some(n) = s.normals {
            reals(&mut n.iter().flatten().copied());
        }
        if let Some(t) = s.uvs {
            reals(&mut t.iter().flatten().copied());
        }
        if s.colours {
            reals(&mut std::iter::repeat_n(0.5, 3 * s.positions.len()));
        }
        for t in s.triangles {
            for i in t {
                body.extend_from_slice(&i.to_le_bytes());
            }
        }
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&body).unwrap();
        file.extend_from_slice(&z.finish().unwrap());
    }
    for o in &offsets {
        if version == 4 {
            file.extend_from_slice(&o.to_le_bytes());
        } else {
            file.extend_from_slice(&(*o as u32).to_le_bytes());
        }
    }
    file.extend_from_slice(&(shapes.len() as u32).to_le_bytes());
    file
}

/// Mitsuba's `serialized` meshes: each shape of a version 4 file by
/// `shape_index` (f32 without normals; f64 with normals, uvs and colours),
/// a version 3 file, the same read from Mitsuba XML; and bad files named
/// with what is wrong. (Mitsuba 3 reads the files this test writes to the
/// same vertices and triangles: checked with `mi.load_dict` when the reader
/// was written.)
#[test]
fn mitsuba_serialized_meshes_load_by_shape_index() {
    let d = Dir::new("serialized");
    let quad = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let tilted = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.5]];
    let normals = [[0.0, 0.0, 1.0], [0.0, 0.6, 0.8], [0.6, 0.0, 0.8]];
    let uvs = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let shapes = [
        SerializedShape {
            positions: &quad,
            normals: None,
            uvs: None,
            colours: false,
            double: false,
            triangles: &[[0, 1, 2], [0, 2, 3]],
        },
        SerializedShape {
            positions: &tilted,
            normals: Some(&normals),
            uvs: Some(&uvs),
            colours: true,
            double: true,
            triangles: &[[0, 1, 2]],
        },
    ];
    d.write("two.serialized", serialized(4, &shapes));
    d.write("old.serialized", serialized(3, &shapes[1..]));
    let s = load(
        &d,
        &format!(
            "{}[[mesh]]\nfile = \"two.serialized\"\nshape_index = 1\nmaterial = \"m\"\nsmooth = true\n\
             [[mesh]]\nfile = \"old.serialized\"\nmaterial = \"m\"\nsmooth = true\n",
            mesh_scene("file = \"two.serialized\"\nmaterial = \"m\"")
        ),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let m = &s.meshes;
    assert_eq!(
        (m[0].triangles.len(), m[1].triangles.len(), m[2].triangles.len()),
        (2, 1, 1)
    );
    assert!(m[0].normals.is_empty() && m[0].uvs.is_empty());
    for mesh in &m[1..] {
        // Stored relative to the camera at (0, 0, 5).
        let p: Vec<[f32; 3]> = mesh
            .positions
            .iter()
            .map(|p| (*p + glam::Vec3::new(0.0, 0.0, 5.0)).to_array())
            .collect();
        assert_eq!(p, tilted.map(|v| v.map(|c| c as f32)));
        let n: Vec<[f32; 3]> = mesh.normals.iter().map(|n| n.to_array()).collect();
        assert_eq!(n, normals.map(|v| v.map(|c| c as f32)));
    }
    // The uvs (kept in a scene only under a texture), read as written.
    let raw = caustica::scene::mesh::read_serialized(&d.path("two.serialized"), 1).unwrap();
    assert_eq!(raw.uvs, uvs.map(|t| glam::Vec2::new(t[0] as f32, t[1] as f32)));
    // The same from Mitsuba XML (shape_index as an integer parameter).
    let xml = d.write(
        "scene.xml",
        r#"<scene version="3.0.0">
    <sensor type="perspective"><transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0"/></transform></sensor>
    <shape type="serialized"><string name="filename" value="two.serialized"/><integer name="shape_index" value="1"/></shape>
</scene>"#,
    );
    let x = caustica::scene::load(&xml).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(x.meshes[0].triangles.len(), 1);
    assert_eq!(x.meshes[0].normals.len(), 3, "smooth, with the file's normals");
    // Bad files and keys, each named.
    // One shape whose zlib stream stops half way, its table intact.
    let mut one = serialized(4, &shapes[..1]);
    let table = one.split_off(one.len() - 12);
    one.truncate(one.len() / 2);
    d.write("cut.serialized", [one.as_slice(), table.as_slice()].concat());
    d.write("junk.serialized", b"not a mesh at all");
    for (keys, want) in [
        (
            "file = \"two.serialized\"\nshape_index = 2",
            "shape_index 2, but the file holds 2 shape(s)",
        ),
        ("file = \"junk.serialized\"", "marker 0x041C"),
        ("file = \"cut.serialized\"", "invalid serialized mesh: shape 0"),
    ] {
        let e = load(&d, &mesh_scene(&format!("{keys}\nmaterial = \"m\"")))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want) && e.contains(".serialized"), "{keys}: {e}");
    }
    d.write("quad.obj", QUAD);
    let e = load(
        &d,
        &mesh_scene("file = \"quad.obj\"\nshape_index = 0\nmaterial = \"m\""),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("mesh[0].shape_index"), "{e}");
}
