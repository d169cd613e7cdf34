//! glTF 2.0 scenes (src/scene/gltf.rs): a file written here (its buffer
//! beside it) with a node hierarchy, a mirrored node, a camera, a point
//! light and metallic, transmissive and emissive materials loads with the
//! expected counts, transforms and mappings, renders, and converts to the
//! same scene; bad files are clear errors naming the file.

mod common;

use caustica::scene::MaterialKind;
use common::Dir;
use glam::{DVec3, Vec3};

/// The buffer: a quad (4 positions, normals, uvs; 6 u16 indices) and a
/// triangle (3 positions; 3 indices), as little-endian bytes.
fn buffer() -> Vec<u8> {
    let mut b = Vec::new();
    let f = |b: &mut Vec<u8>, v: &[f32]| v.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
    // 0: quad positions (48 bytes), facing +z.
    f(
        &mut b,
        &[-1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0],
    );
    // 48: quad normals (48).
    f(&mut b, &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    // 96: quad uvs (32).
    f(&mut b, &[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]);
    // 128: quad indices (12).
    for i in [0u16, 1, 2, 0, 2, 3] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    // 140: triangle positions (36).
    f(&mut b, &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    b
}

fn gltf_json(buffer_uri: &str, extra_mesh: &str) -> String {
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [{{"type": "point", "intensity": 5, "color": [1, 0.5, 0.5]}}]}}}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 1, 3, 4]}}],
  "nodes": [
    {{"mesh": 0, "translation": [1, 2, 3]}},
    {{"mesh": 0, "scale": [-1, 1, 1], "children": [2]}},
    {{"mesh": 1, "rotation": [0, 0, 0.7071068, 0.7071068], "translation": [0, 0, -2]}},
    {{"camera": 0, "translation": [0, 0, 10]}},
    {{"extensions": {{"KHR_lights_punctual": {{"light": 0}}}}, "translation": [0, 5, 0]}}
  ],
  "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.8, "aspectRatio": 1.5, "znear": 0.01}}}}],
  "materials": [
    {{"name": "brass", "pbrMetallicRoughness": {{"baseColorFactor": [0.9, 0.6, 0.2, 1], "metallicFactor": 1, "roughnessFactor": 0.5}}}},
    {{"name": "lamp", "emissiveFactor": [1, 0.5, 0.25], "extensions": {{"KHR_materials_emissive_strength": {{"emissiveStrength": 3}}}},
      "pbrMetallicRoughness": {{"baseColorFactor": [0.2, 0.2, 0.2, 1], "metallicFactor": 0}}}},
    {{"name": "glass", "extensions": {{"KHR_materials_transmission": {{"transmissionFactor": 1}}, "KHR_materials_ior": {{"ior": 1.4}}}},
      "pbrMetallicRoughness": {{"metallicFactor": 0, "roughnessFactor": 0}}}}
  ],
  "meshes": [
    {{"primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": 0}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 4}}, "material": 1}}, {{"attributes": {{"POSITION": 4}}, "material": 2}}{extra_mesh}]}}
  ],
  "buffers": [{{"uri": "{buffer_uri}", "byteLength": 176}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 96, "byteLength": 32}},
    {{"buffer": 0, "byteOffset": 128, "byteLength": 12}},
    {{"buffer": 0, "byteOffset": 140, "byteLength": 36}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}},
    {{"bufferView": 4, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}}
  ]
}}"#
    )
}

/// The world-space corners of a mesh's first triangle.
fn first_triangle(s: &caustica::Scene, m: usize) -> [DVec3; 3] {
    let mesh = &s.meshes[m];
    mesh.triangles[0].map(|i| mesh.positions[i as usize].as_dvec3() + s.origin)
}

#[test]
fn a_gltf_scene_loads_with_its_transforms_camera_lights_and_materials() {
    let d = Dir::new("gltf-scene");
    d.write("scene.bin", buffer());
    let path = d.write("scene.gltf", gltf_json("scene.bin", ""));
    let s = caustica::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    // Four primitives placed: the quad twice, the triangle (two materials).
    assert_eq!(s.meshes.len(), 4);
    // Camera: at (0, 0, 10) looking down -z, yfov 0.8 rad, 1.5:1 film.
    assert!((s.origin - DVec3::new(0.0, 0.0, 10.0)).length() < 1e-9);
    assert!((f64::from(s.camera.vfov) - 0.8f64.to_degrees()).abs() < 1e-4);
    assert_eq!((s.film.width, s.film.height), (768, 512));
    // Node 0: the quad moved by (1, 2, 3), facing +z.
    let [a, b, c] = first_triangle(&s, 0);
    assert!((a - DVec3::new(0.0, 1.0, 3.0)).length() < 1e-6, "{a}");
    assert!((b - a).cross(c - a).normalize().abs_diff_eq(DVec3::Z, 1e-9));
    // Node 1 mirrors x: by glTF's rule its winding is reversed, so it still
    // faces +z.
    let [a, b, c] = first_triangle(&s, 1);
    assert!((a - DVec3::new(1.0, -1.0, 0.0)).length() < 1e-6, "{a}");
    assert!((b - a).cross(c - a).normalize().abs_diff_eq(DVec3::Z, 1e-9));
    // Node 2, a child of node 1: turned 90° about z, moved to z = -2, then
    // mirrored: (1, 0, 0) -> (0, 1, 0) -> (0, 1, -2) -> (0, 1, -2).
    // (Its winding reversed too: find the corner among the three.)
    let corners = first_triangle(&s, 2);
    assert!(
        corners
            .iter()
            .any(|c| (*c - DVec3::new(0.0, 1.0, -2.0)).length() < 1e-6),
        "{corners:?}"
    );
    // Smooth where the file has normals.
    assert!(!s.meshes[0].normals.is_empty() && s.meshes[2].normals.is_empty());
    // The point light: 5 cd of colour (1, 0.5, 0.5) at (0, 5, 0).
    assert_eq!(s.lights.len(), 1);
    let want = Vec3::new(1.0, 0.5, 0.5) * 5.0 * 4.0 * std::f32::consts::PI;
    assert!((s.lights[0].power - want).length() < 1e-3);
    // Materials.
    let m = |name: &str| s.materials.iter().find(|m| m.name.starts_with(name)).unwrap();
    assert!(
        matches!(m("brass").kind, MaterialKind::Conductor { index: None, alpha, .. } if (alpha - 0.25).abs() < 1e-6)
    );
    assert_eq!(m("brass").albedo, Vec3::new(0.9, 0.6, 0.2));
    assert_eq!(m("lamp").emission, Vec3::new(3.0, 1.5, 0.75));
    assert!(matches!(m("lamp").kind, MaterialKind::Plastic { .. }));
    assert!(matches!(m("glass").kind, MaterialKind::Glass { ior, .. } if (ior - 1.4).abs() < 1e-6));
    // It renders, and its converted TOML is the same scene.
    let toml = d.path("scene.toml");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_caustica"))
        .args(["convert"])
        .arg(&path)
        .arg("-o")
        .arg(&toml)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let t = caustica::scene::load(&toml).unwrap();
    assert_eq!(
        (&t.meshes, &t.materials, &t.lights),
        (&s.meshes, &s.materials, &s.lights)
    );
    let Some((device, queue)) = common::gpu() else { return };
    let mut small = s.clone();
    (small.film.width, small.film.height, small.render.spp) = (24, 16, 4);
    let img = common::render(&device, &queue, &small).image();
    assert!(img.pixels.iter().any(|p| p[0] > 0.0), "the lamp lights something");
}

/// A glTF without a camera gets one framing its bounds; non-triangle
/// primitives are skipped with a warning.
#[test]
fn a_gltf_without_a_camera_is_framed() {
    let d = Dir::new("gltf-frame");
    d.write("scene.bin", buffer());
    let json = gltf_json("scene.bin", r#", {"attributes": {"POSITION": 4}, "mode": 0}"#)
        .replace(r#""nodes": [0, 1, 3, 4]"#, r#""nodes": [0, 1, 4]"#);
    let s = caustica::scene::load(&d.write("scene.gltf", json)).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.warnings.iter().any(|w| w.contains("no camera")), "{:?}", s.warnings);
    assert!(
        s.warnings.iter().any(|w| w.contains("not triangles")),
        "{:?}",
        s.warnings
    );
    // The camera looks down -z at the bounds' centre, outside them.
    let (lo, hi) = s
        .meshes
        .iter()
        .flat_map(|m| m.positions.iter())
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    // Positions are camera-relative: the camera sits at the origin.
    assert!(hi.z < 0.0, "the scene lies ahead of the camera: {lo} .. {hi}");
}

#[test]
fn bad_gltf_files_are_clear_errors() {
    let d = Dir::new("gltf-bad");
    let malformed = d.write("malformed.gltf", "{ \"asset\": ");
    let e = caustica::scene::load(&malformed).unwrap_err().to_string();
    assert!(e.contains("malformed.gltf") && e.contains("not a valid glTF"), "{e}");
    let missing = d.write("missing.gltf", gltf_json("gone.bin", ""));
    let e = caustica::scene::load(&missing).unwrap_err().to_string();
    assert!(e.contains("missing.gltf") && e.contains("buffers"), "{e}");
    d.write("short.bin", &buffer()[..100]);
    let short = d.write("short.gltf", gltf_json("short.bin", ""));
    let e = caustica::scene::load(&short).unwrap_err().to_string();
    assert!(e.contains("short.gltf"), "{e}");
    let e = caustica::scene::load(&d.path("absent.glb")).unwrap_err().to_string();
    assert!(e.contains("absent.glb") && e.contains("cannot read"), "{e}");
}

/// A base-colour texture embedded in the file's buffer (a PNG in a buffer
/// view, as in a .glb) becomes the material's albedo texture, its texels
/// as the PNG's, scaled by the base-colour factor.
#[test]
fn embedded_base_colour_textures_load() {
    let d = Dir::new("gltf-texture");
    let mut png = Vec::new();
    let mut img = image::RgbImage::new(2, 1);
    img.put_pixel(0, 0, image::Rgb([200, 40, 30]));
    img.put_pixel(1, 0, image::Rgb([20, 60, 220]));
    img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    let mut b = buffer()[..140].to_vec();
    let png_offset = b.len();
    b.extend_from_slice(&png);
    d.write("tex.bin", &b);
    let json = format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0}}],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}, "baseColorFactor": [0.5, 1, 0.25, 1], "metallicFactor": 0}}}}],
  "textures": [{{"source": 0}}],
  "images": [{{"bufferView": 4, "mimeType": "image/png"}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "indices": 2, "material": 0}}]}}],
  "buffers": [{{"uri": "tex.bin", "byteLength": {len}}}],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 96, "byteLength": 32}},
    {{"buffer": 0, "byteOffset": 128, "byteLength": 12}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": {png_offset}, "byteLength": {png_len}}}
  ],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ]
}}"#,
        len = b.len(),
        png_len = png.len()
    );
    let s = caustica::scene::load(&d.write("tex.gltf", json)).unwrap_or_else(|e| panic!("{e}"));
    let t = s.materials[0].texture.expect("a texture") as usize;
    let tex = &s.textures[t];
    assert_eq!((tex.width, tex.height), (2, 1));
    assert_eq!(tex.texels[0].to_le_bytes(), [200, 40, 30, 255]);
    assert_eq!(tex.texels[1].to_le_bytes(), [20, 60, 220, 255]);
    assert!(!s.meshes[0].uvs.is_empty(), "a textured mesh keeps its uvs");
    // The base-colour factor multiplies the texels (tests/materials.rs
    // renders such a scale).
    assert_eq!(s.materials[0].albedo, Vec3::new(0.5, 1.0, 0.25));
}

fn khronos(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes/gltf/khronos")
        .join(name)
}

/// Khronos' Simple Meshes sample as published (scenes/gltf/khronos, CC0):
/// one mesh placed by two nodes, interleaved positions and normals, no
/// material and no camera.
#[test]
fn khronos_simple_meshes_loads_as_published() {
    let s = caustica::scene::load(&khronos("SimpleMeshes.gltf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.meshes.len(), 2);
    assert!(s.meshes.iter().all(|m| m.triangles.len() == 1));
    // Node 0 as the buffer has it, node 1 moved by +1 in x.
    for (m, dx) in [(0, 0.0), (1, 1.0)] {
        let want = [DVec3::ZERO, DVec3::X, DVec3::Y].map(|c| c + DVec3::X * dx);
        let got = first_triangle(&s, m);
        for (g, w) in got.iter().zip(want) {
            assert!((*g - w).length() < 1e-6, "mesh {m}: {got:?} vs {want:?}");
        }
        // Its normals (every vertex +z) read through the 12-byte stride.
        assert!(s.meshes[m].normals.iter().all(|n| n.abs_diff_eq(Vec3::Z, 1e-6)));
    }
    // glTF's default material: white, metallic 1, roughness 1.
    let m = &s.materials[s.meshes[0].materials[0] as usize];
    assert_eq!(m.name, "gltf-default");
    assert_eq!(m.albedo, Vec3::ONE);
    assert!(
        matches!(m.kind, MaterialKind::Conductor { index: None, alpha, .. } if alpha == 1.0),
        "{:?}",
        m.kind
    );
    assert!(s.warnings.iter().any(|w| w.contains("no camera")), "{:?}", s.warnings);
    assert!(s.lights.is_empty());
}

/// Khronos' Cameras sample as published: a quad turned -45° about x, a
/// perspective camera at (0.5, 0.5, 3) (yfov 0.7 rad, 1:1) taken, the
/// orthographic one beside it warned about.
#[test]
fn khronos_cameras_loads_as_published() {
    let s = caustica::scene::load(&khronos("Cameras.gltf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.meshes.len(), 1);
    assert_eq!(s.meshes[0].triangles.len(), 2);
    assert!((s.origin - DVec3::new(0.5, 0.5, 3.0)).length() < 1e-9);
    assert!((f64::from(s.camera.vfov) - 0.7f64.to_degrees()).abs() < 1e-4);
    assert_eq!((s.film.width, s.film.height), (512, 512));
    assert!(
        s.warnings.iter().any(|w| w.contains("orthographic")),
        "{:?}",
        s.warnings
    );
    // The corner (0, 1, 0) turned -45° about x: (0, cos 45°, -sin 45°);
    // the file's quaternion has 3-4 digits, so 1e-3.
    let mesh = &s.meshes[0];
    let corners: Vec<DVec3> = mesh.positions.iter().map(|p| p.as_dvec3() + s.origin).collect();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for want in [DVec3::ZERO, DVec3::X, DVec3::new(0.0, h, -h), DVec3::new(1.0, h, -h)] {
        assert!(
            corners.iter().any(|c| (*c - want).length() < 1e-3),
            "{want} not among {corners:?}"
        );
    }
}

/// scenes/gltf/khronos-lit.toml: the Simple Meshes triangles under a point
/// light render orange in front of the grey wall (where no triangle is,
/// the wall's grey; the triangles' pixels redder than green by their
/// albedo's 0.8 : 0.45).
#[test]
fn khronos_simple_meshes_render_lit() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/gltf/khronos-lit.toml");
    let mut s = caustica::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let Some((device, queue)) = common::gpu() else { return };
    (s.film.width, s.film.height, s.render.spp) = (64, 48, 16);
    let img = common::render(&device, &queue, &s).image();
    // The camera looks at (1, 0.5, 0): the image centre lies on the seam
    // x = 1 of the two triangles; pixel (24, 30) sees the plane z = 0 at
    // (0.66, 0.20), inside the first triangle (x + y < 1); pixel (56, 4)
    // sees the wall at (2.23, 1.48), above both and out of their shadow.
    // Direct light alone gives the triangle r/g = 0.8/0.45 = 1.78 and
    // g/b = 4.5; the wall's grey bounce adds some of every channel, so 1.5
    // each. The grey wall under white light has r = g in expectation
    // (orange bleeding from the triangles and 16-spp noise stay within
    // 10%).
    let tri = img.get(24, 30);
    let wall = img.get(56, 4);
    assert!(tri[0] > 1.5 * tri[1] && tri[1] > 1.5 * tri[2], "triangle {tri:?}");
    assert!(
        (wall[0] - wall[1]).abs() <= 0.1 * wall[0] && wall[0] > 0.0,
        "wall {wall:?}"
    );
}

/// The test glTF with its light replaced by `light` (KHR_lights_punctual
/// JSON) and the light's node turned 90° about x, loaded.
fn with_turned_light(name: &str, light: &str) -> caustica::Scene {
    let d = Dir::new(name);
    d.write("scene.bin", buffer());
    let json = gltf_json("scene.bin", "")
        .replace(r#"{"type": "point", "intensity": 5, "color": [1, 0.5, 0.5]}"#, light)
        .replace(
            r#""translation": [0, 5, 0]}"#,
            r#""translation": [0, 5, 0], "rotation": [0.7071068, 0, 0, 0.7071068]}"#,
        );
    caustica::scene::load(&d.write("scene.gltf", json)).unwrap_or_else(|e| panic!("{e}"))
}

/// A KHR_lights_punctual spot: its cones (radians) as beam width and
/// cutoff, glTF's falloff (the square of a ramp in cos θ), its axis the
/// node's −z turned by the node (here 90° about x: −z becomes +y).
#[test]
fn gltf_spot_lights_keep_their_cones_and_falloff() {
    let s = with_turned_light(
        "gltf-spot",
        r#"{"type": "spot", "intensity": 5, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}}"#,
    );
    let spot = s.lights[0].spot.expect("a spot light");
    assert!(
        (spot.beam_width - 0.2).abs() < 1e-5 && (spot.cutoff - 0.5).abs() < 1e-5,
        "{spot:?}"
    );
    assert_eq!(spot.falloff, caustica::scene::SpotFalloff::Cosine);
    assert!(spot.direction.abs_diff_eq(Vec3::Y, 1e-5), "{}", spot.direction);
    assert!(!s.warnings.iter().any(|w| w.contains("falloff")), "{:?}", s.warnings);
}

/// A KHR_lights_punctual directional light: along the node's −z turned by
/// the node (90° about x: −z becomes +y), its lux times its colour read as
/// irradiance in W/m², its position ignored.
#[test]
fn gltf_directional_lights_keep_their_direction() {
    let s = with_turned_light(
        "gltf-directional",
        r#"{"type": "directional", "intensity": 3, "color": [1, 0.5, 0.25]}"#,
    );
    assert!(s.lights.is_empty(), "{:?}", s.lights);
    let sun = &s.directional_lights[0];
    assert!(sun.direction.abs_diff_eq(Vec3::Y, 1e-5), "{}", sun.direction);
    assert!(
        sun.irradiance.abs_diff_eq(Vec3::new(3.0, 1.5, 0.75), 1e-5),
        "{}",
        sun.irradiance
    );
}
