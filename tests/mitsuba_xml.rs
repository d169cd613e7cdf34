//! Mitsuba 3 XML scenes (src/scene/mitsuba.rs): every supported plugin
//! parsed from XML text with Mitsuba's defaults and conventions; the
//! Cornell box as Mitsuba writes it, and a scene of many plugins, rendered
//! against Mitsuba's images; an
//! XML and its converted TOML are the same scene; bad XML is a clear error
//! naming the file and line.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use caustica::scene::{ConductorIndex, Distribution, Filter, MaterialKind};
use common::Dir;

fn load(dir: &Dir, name: &str, xml: &str) -> caustica::Result<caustica::Scene> {
    caustica::scene::load(&dir.write(name, xml))
}

/// A camera at (0, 0, 5) looking at the origin, for scenes that only need one.
const SENSOR: &str = r#"<sensor type="perspective"><transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0"/></transform></sensor>"#;

/// `body` in a scene with [`SENSOR`], written to `name` and loaded.
fn load_sensed(dir: &Dir, name: &str, body: &str) -> caustica::Result<caustica::Scene> {
    load(dir, name, &format!("<scene version=\"3.0.0\">{SENSOR}\n{body}</scene>"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scene with every plugin the importer reads, each value checked where
/// it lands: the camera through a lookat with Mitsuba's default x fov axis,
/// a thin lens, films and filters, the integrator's depth, shapes (obj with
/// and without face normals, ply, sphere under a uniform scale, rectangle,
/// cube, disk, a shapegroup instanced twice), BSDFs (diffuse with rgb and
/// bitmap, twosided, dielectric with named indices, rough dielectric,
/// conductor by eta/k and by name, rough conductor, plastic, rough
/// plastic), emitters (area, point by intensity, envmap), `ref`, `default`
/// with `$name` and `include`.
#[test]
fn every_supported_plugin_is_read_with_mitsubas_conventions() {
    let d = Dir::new("mitsuba-plugins");
    let bunny = root().join("scenes/meshes/bunny.obj");
    let sky = root().join("scenes/env/sky.exr");
    d.write(
        "tri.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    );
    let mut img = image::RgbImage::new(2, 2);
    img.put_pixel(0, 0, image::Rgb([255, 0, 0]));
    img.save(d.path("albedo.png")).unwrap();
    d.write(
        "materials.xml",
        r#"<scene version="3.0.0">
            <bsdf type="roughconductor" id="rough-gold">
                <string name="material" value="Au"/>
                <float name="alpha" value="0.2"/>
                <string name="distribution" value="ggx"/>
            </bsdf>
        </scene>"#,
    );
    let xml = format!(
        r#"<?xml version="1.0"?>
<scene version="3.0.0">
    <default name="spp" value="32"/>
    <default name="depth" value="6"/>
    <include filename="materials.xml"/>
    <sensor type="thinlens">
        <float name="fov" value="60"/>
        <float name="aperture_radius" value="0.1"/>
        <float name="focus_distance" value="7"/>
        <transform name="to_world">
            <lookat origin="0, 2, 10" target="0, 2, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="200"/>
            <integer name="height" value="100"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <integrator type="path"><integer name="max_depth" value="$depth"/></integrator>
    <bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.4, 0.6"/></bsdf></bsdf>
    <bsdf type="diffuse" id="textured"><texture type="bitmap" name="reflectance"><string name="filename" value="albedo.png"/></texture></bsdf>
    <bsdf type="dielectric" id="water-glass">
        <string name="int_ior" value="water"/>
        <string name="ext_ior" value="vacuum"/>
    </bsdf>
    <bsdf type="roughdielectric" id="frosted"><float name="alpha" value="0.3"/><string name="distribution" value="ggx"/></bsdf>
    <bsdf type="conductor" id="metal"><rgb name="eta" value="0.2, 0.9, 1.1"/><rgb name="k" value="3.9, 2.4, 2.1"/></bsdf>
    <bsdf type="plastic" id="shiny"><rgb name="diffuse_reflectance" value="0.1, 0.2, 0.3"/></bsdf>
    <bsdf type="roughplastic" id="matte"><float name="alpha" value="0.25"/></bsdf>
    <shape type="obj">
        <string name="filename" value="{bunny}"/>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="{bunny}"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world"><translate x="20"/></transform>
        <ref id="rough-gold"/>
    </shape>
    <shape type="ply"><string name="filename" value="tri.ply"/><ref id="metal"/></shape>
    <shape type="sphere">
        <point name="center" x="1" y="0" z="0"/>
        <float name="radius" value="0.5"/>
        <transform name="to_world"><scale value="2"/><translate x="0" y="1" z="0"/></transform>
        <ref id="water-glass"/>
    </shape>
    <shape type="rectangle">
        <boolean name="flip_normals" value="true"/>
        <ref id="textured"/>
        <emitter type="area"><rgb name="radiance" value="5, 5, 5"/></emitter>
    </shape>
    <shape type="cube"><ref id="frosted"/></shape>
    <shape type="disk"><transform name="to_world"><rotate x="1" angle="90"/></transform><ref id="shiny"/></shape>
    <shape type="shapegroup" id="pair">
        <shape type="cube"><transform name="to_world"><scale value="0.5"/></transform><ref id="matte"/></shape>
    </shape>
    <shape type="instance"><ref id="pair"/><transform name="to_world"><translate x="-3"/></transform></shape>
    <shape type="instance"><ref id="pair"/><transform name="to_world"><translate x="3"/></transform></shape>
    <emitter type="point">
        <point name="position" x="0" y="5" z="0"/>
        <rgb name="intensity" value="10, 10, 10"/>
    </emitter>
    <emitter type="envmap">
        <string name="filename" value="{sky}"/>
        <float name="scale" value="0.5"/>
        <transform name="to_world"><rotate y="1" angle="90"/></transform>
    </emitter>
</scene>
"#,
        bunny = bunny.display(),
        sky = sky.display()
    );
    let s = load(&d, "all.xml", &xml).unwrap_or_else(|e| panic!("{e}"));
    // Camera: fov 60 about x (Mitsuba's default axis) at 2:1 is a vertical
    // fov of 2·atan(tan 30° / 2).
    let vfov = 2.0 * ((30.0f64.to_radians().tan() / 2.0).atan().to_degrees());
    assert!((f64::from(s.camera.vfov) - vfov).abs() < 1e-4, "vfov {}", s.camera.vfov);
    assert_eq!((s.film.width, s.film.height), (200, 100));
    assert_eq!((s.camera.aperture, s.camera.focus_distance), (0.1, 7.0));
    assert_eq!(s.render.spp, 32, "$spp from <default>");
    assert_eq!(s.render.max_bounces, Some(5), "max_depth 6 counts the camera ray");
    assert_eq!(s.render.filter, Filter::Box);
    // Point light: intensity 10 W/sr is 40π W.
    assert_eq!(s.lights.len(), 1);
    assert!((s.lights[0].power.x - 40.0 * std::f32::consts::PI).abs() < 1e-3);
    // Sphere: centre (1, 0, 0) scaled by 2 and moved up 1; radius 0.5 · 2.
    assert_eq!(s.spheres.len(), 1);
    assert!((s.spheres[0].radius - 1.0).abs() < 1e-6);
    let world = |p: glam::Vec3| p.as_dvec3() + s.origin;
    assert!((world(s.spheres[0].center) - glam::DVec3::new(2.0, 1.0, 0.0)).length() < 1e-5);
    // Materials by kind, with Mitsuba's values.
    let material = |name: &str| {
        s.materials.iter().find(|m| m.name == name).unwrap_or_else(|| {
            panic!(
                "no material {name}: {:?}",
                s.materials.iter().map(|m| &m.name).collect::<Vec<_>>()
            )
        })
    };
    assert_eq!(material("white").albedo, glam::Vec3::new(0.2, 0.4, 0.6));
    // One-sided as Mitsuba's, unless wrapped in twosided.
    assert!(!material("white").one_sided && material("shiny").one_sided && material("metal").one_sided);
    assert!(!material("water-glass").one_sided);
    assert!(matches!(material("white").kind, MaterialKind::Diffuse));
    assert!(material("textured+emitter").texture.is_some());
    assert_eq!(material("textured+emitter").emission, glam::Vec3::splat(5.0));
    match material("water-glass").kind {
        MaterialKind::Glass { ior, exterior_ior, .. } => assert_eq!((ior, exterior_ior), (1.333, 1.0)),
        ref k => panic!("{k:?}"),
    }
    assert_eq!(material("frosted").kind.alpha(), 0.3);
    assert!(matches!(
        material("metal").kind,
        MaterialKind::Conductor { index: Some(_), .. }
    ));
    // Gold by name: the index Mitsuba's RGB variants give `Au`
    // (benches/mitsuba/conductors.py).
    match material("rough-gold").kind {
        MaterialKind::Conductor {
            index: Some(ConductorIndex { eta, k }),
            alpha,
            ..
        } => {
            assert_eq!(alpha, 0.2);
            assert!(
                (eta - glam::Vec3::new(0.143036, 0.375307, 1.44205)).abs().max_element() < 1e-5,
                "{eta}"
            );
            assert!(
                (k - glam::Vec3::new(3.983, 2.38556, 1.60336)).abs().max_element() < 1e-5,
                "{k}"
            );
        }
        ref k => panic!("{k:?}"),
    }
    match material("shiny").kind {
        MaterialKind::Plastic { ior, alpha, .. } => assert_eq!((ior, alpha), (1.49, 0.0)),
        ref k => panic!("{k:?}"),
    }
    assert_eq!(material("shiny").albedo, glam::Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(material("matte").kind.alpha(), 0.25);
    // No distribution given: Mitsuba's default, Beckmann; GGX where named.
    assert_eq!(material("matte").distribution, Distribution::Beckmann);
    assert_eq!(material("frosted").distribution, Distribution::Ggx);
    assert_eq!(material("rough-gold").distribution, Distribution::Ggx);
    // Meshes: two bunnies, the PLY, the rectangle, the cube, the disk, the
    // group's cube twice. Mitsuba interpolates vertex normals unless
    // face_normals is set, computing them for a file without any (bunny.obj
    // and tri.ply have none): the first bunny and the PLY are smooth, the
    // second bunny flat, the built-in shapes flat.
    assert_eq!(s.meshes.len(), 8);
    let smooth: Vec<bool> = s.meshes.iter().map(|m| !m.normals.is_empty()).collect();
    assert_eq!(
        smooth,
        [true, false, true, false, false, false, false, false],
        "which meshes are smooth"
    );
    let disk = s.meshes.iter().find(|m| m.triangles.len() == 256).expect("the disk");
    // Rotated 90° about x, its +z normal now points to -y.
    let [a, b, c] = disk.triangles[0].map(|i| disk.positions[i as usize]);
    let n = (b - a).cross(c - a).normalize();
    assert!((n - glam::Vec3::NEG_Y).length() < 1e-5, "disk normal {n}");
    // The envmap: scale and rotation.
    let env = s.environment.as_ref().expect("envmap");
    assert_eq!(env.scale, 0.5);
    // Both distributions are Mitsuba's own and the named gold is Mitsuba's
    // own RGB index: no warnings.
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

/// An XML scene of the plugins whose conventions a flat, box-filtered scene
/// would not show (tests/reference/mitsuba-plugins.xml: an obj without
/// normals, which Mitsuba smooths; roughplastic with its default Beckmann
/// microfacets; a thindielectric pane; directional, spot and constant
/// emitters; fov about x; the gaussian filter, Mitsuba's default) read as
/// Mitsuba reads it and rendered at its 256 spp against Mitsuba 3's render
/// of the same file (llvm_ad_rgb, 16384 spp). Measured on lavapipe, seeds
/// 0-3: relMSE 1.15e-4 to 1.8e-4 (caustica's noise; the reference's own is
/// ~1.5e-5), channel means within 0.03%; the bunny read flat, as the
/// importer used to, gives 1.2e-3. 2.6e-4 leaves ~45% for the spread.
#[test]
fn an_xml_of_many_plugins_renders_as_mitsuba_renders_it() {
    // Channel means measured within 0.03% (seeds 0-3); 0.3% is ten times
    // that, and the flat bunny (0.21-0.46%) fails two channels of it.
    let s = renders_as_mitsuba("mitsuba-plugins", 2.6e-4, 3e-3);
    assert_eq!((s.film.width, s.film.height, s.render.spp), (80, 60, 256));
}

/// Mitsuba's texture conventions (tests/reference/mitsuba-textures.xml): a
/// checkerboard on a rectangle and on a sphere, a 4x4 bitmap read nearest
/// and bilinear, clamped and mirrored past its edges and once raw
/// (linear), each through a `to_uv` map (scale, rotate, translate), read
/// as Mitsuba reads them and rendered at 256 spp against Mitsuba 3's
/// render of the same file (llvm_ad_rgb, 4096 spp). Measured on lavapipe,
/// seeds 0-3: relMSE 5.4e-5 to 5.8e-5 (caustica's noise and the
/// reference's; the lit surfaces see a uniform sky), channel means within
/// 0.014%; the uv maps applied to Mitsuba's v (not conjugated by the flip
/// to caustica's) give 1.24, every image repeated past its edges 0.39,
/// the raw one decoded as sRGB 0.031. 1e-4 leaves ~70% for the spread.
#[test]
fn mitsuba_textures_read_as_mitsuba_reads_them() {
    let s = renders_as_mitsuba("mitsuba-textures", 1e-4, 1e-3);
    assert_eq!(s.textures.len(), 6, "two checkerboards, one image read four ways");
}

/// Loads tests/reference/NAME.xml (no warnings), renders it and compares
/// it with Mitsuba's render of the same file, NAME-mitsuba.exr: relMSE at
/// most `bound`, each channel's mean within `mean_tolerance` (relative).
fn renders_as_mitsuba(name: &str, bound: f64, mean_tolerance: f64) -> caustica::scene::Scene {
    let s =
        caustica::scene::load(&root().join(format!("tests/reference/{name}.xml"))).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let Some((device, queue)) = common::gpu() else { return s };
    let reference =
        caustica::film::Image::load_exr(&root().join(format!("tests/reference/{name}-mitsuba.exr"))).unwrap();
    let image = common::render(&device, &queue, &s).image();
    let err = caustica::metrics::rel_mse(&image, &reference);
    eprintln!("{name}.xml: relMSE {err:.3e}");
    assert!(err <= bound, "relMSE {err}");
    for c in 0..3 {
        let mean = |img: &caustica::film::Image| img.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>();
        let ratio = mean(&image) / mean(&reference);
        assert!((ratio - 1.0).abs() < mean_tolerance, "channel {c}: mean ratio {ratio}");
    }
    s
}

/// Mitsuba's `mi.cornell_box()` as XML (scenes/mitsuba/cornell-box.xml)
/// rendered at 64x64 against Mitsuba's render of the same box
/// (tests/reference/cornell-area-64-mitsuba.exr, box filter: the XML's
/// gaussian filter is set to box here). The tolerance is the TOML
/// Cornell box's (tests/reference.rs): noise alone gives relMSE 1.9e-3 at
/// 256 spp; 2.6e-3 leaves ~35% for the spread, a light 3% off fails; the
/// channel means within 0.5%.
#[test]
fn mitsubas_cornell_box_xml_matches_mitsubas_image() {
    let Some((device, queue)) = common::gpu() else { return };
    let reference =
        caustica::film::Image::load_exr(&root().join("tests/reference/cornell-area-64-mitsuba.exr")).unwrap();
    let mut s = caustica::scene::load(&root().join("scenes/mitsuba/cornell-box.xml")).unwrap();
    assert_eq!(s.render.max_bounces, Some(7));
    assert_eq!(s.render.filter, Filter::Gaussian { sigma: 0.5 });
    s.render.filter = Filter::Box;
    s.film.width = 64;
    s.film.height = 64;
    s.render.spp = 256;
    let image = common::render(&device, &queue, &s).image();
    let err = caustica::metrics::rel_mse(&image, &reference);
    eprintln!("cornell-box.xml: relMSE {err:.3e}");
    assert!(err <= 2.6e-3, "relMSE {err}");
    for c in 0..3 {
        let mean = |img: &caustica::film::Image| {
            img.pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / img.pixels.len() as f64
        };
        let (a, r) = (mean(&image), mean(&reference));
        assert!((a / r - 1.0).abs() < 5e-3, "channel {c}: mean {a} vs reference {r}");
    }
}

/// `caustica convert` writes a TOML that loads as the same scene as the
/// XML (every value equal, so the same image), and renders.
#[test]
fn an_xml_and_its_converted_toml_are_the_same_scene() {
    let d = Dir::new("mitsuba-convert");
    let xml = root().join("scenes/mitsuba/cornell-box.xml");
    let toml = d.path("cornell.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_caustica"))
        .arg("convert")
        .arg(&xml)
        .arg("-o")
        .arg(&toml)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (a, b) = (
        caustica::scene::load(&xml).unwrap(),
        caustica::scene::load(&toml).unwrap(),
    );
    assert_eq!(a.materials, b.materials);
    assert_eq!(a.meshes, b.meshes);
    assert_eq!((a.camera, &a.film, &a.render), (b.camera, &b.film, &b.render));
    assert_eq!(a.origin, b.origin);
    let Some((device, queue)) = common::gpu() else { return };
    let mut small = [a, b];
    for s in &mut small {
        (s.film.width, s.film.height, s.render.spp) = (16, 16, 4);
    }
    let images: Vec<_> = small
        .iter()
        .map(|s| common::render(&device, &queue, s).image())
        .collect();
    let worst = common::max_relative_difference(&images[0], &images[1]);
    assert!(worst <= 1e-6, "XML vs converted TOML: {worst}");
}

/// Bad XML: each a clear error naming the file and, where there is one,
/// the line.
#[test]
fn bad_xml_is_a_clear_error() {
    let d = Dir::new("mitsuba-bad");
    let sensor = r#"<sensor type="perspective"><transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform></sensor>"#;
    let cases: Vec<(&str, String, &[&str])> = vec![
        ("malformed", "<scene version=\"3.0.0\"><shape type=\"obj\">\n</scene>".into(), &["malformed.xml", "not well-formed"]),
        ("version", "<scene version=\"1.0\"></scene>".into(), &["version `1.0`"]),
        (
            "projector",
            format!("<scene version=\"3.0.0\">{sensor}\n<emitter type=\"projector\"/></scene>"),
            &["projector.xml", "line 2", "emitter `projector` is not supported"],
        ),
        (
            "curve",
            format!("<scene version=\"3.0.0\">{sensor}\n<shape type=\"bsplinecurve\"/></scene>"),
            &["line 2", "shape `bsplinecurve` is not supported"],
        ),
        (
            "distribution",
            format!("<scene version=\"3.0.0\">{sensor}\n<shape type=\"cube\"><bsdf type=\"roughconductor\">\n<string name=\"distribution\" value=\"phong\"/></bsdf></shape></scene>"),
            &["line 3", "distribution `phong`"],
        ),
        (
            "missing-mesh",
            format!("<scene version=\"3.0.0\">{sensor}<shape type=\"obj\"><string name=\"filename\" value=\"nope.obj\"/></shape></scene>"),
            &["nope.obj"],
        ),
        (
            "missing-include",
            format!("<scene version=\"3.0.0\">{sensor}\n<include filename=\"gone.xml\"/></scene>"),
            &["gone.xml", "cannot read"],
        ),
        (
            "bad-ref",
            format!("<scene version=\"3.0.0\">{sensor}\n<shape type=\"cube\"><ref id=\"nothing\"/></shape></scene>"),
            &["line 2", "no object with id `nothing`"],
        ),
        ("no-sensor", "<scene version=\"3.0.0\"></scene>".into(), &["no <sensor>"]),
        (
            "nan",
            format!("<scene version=\"3.0.0\">{sensor}\n<shape type=\"sphere\"><float name=\"radius\" value=\"nan\"/></shape></scene>"),
            &["line 2", "not a finite number"],
        ),
    ];
    for (name, xml, wants) in cases {
        let e = load(&d, &format!("{name}.xml"), &xml)
            .err()
            .unwrap_or_else(|| panic!("{name}: accepted"))
            .to_string();
        for w in wants {
            assert!(e.contains(w), "{name}: {e:?} lacks {w:?}");
        }
    }
    // Unsupported parameters are warnings naming the line, not errors.
    let s = load(
        &d,
        "warn.xml",
        &format!("<scene version=\"3.0.0\">{sensor}\n<shape type=\"cube\"><float name=\"wobble\" value=\"1\"/></shape></scene>"),
    )
    .unwrap();
    assert!(
        s.warnings.iter().any(|w| w.contains("line 2") && w.contains("wobble")),
        "{:?}",
        s.warnings
    );
    assert!(Path::new(&d.path("warn.xml")).exists());
}

/// A version 0.6 file's camelCase names (maxDepth, sampleCount, intIOR,
/// toWorld, lookAt) read as Mitsuba 3 upgrades them; a constant emitter is
/// the background; a uniform spectrum is a grey.
#[test]
fn version_0_6_files_and_constant_emitters() {
    let d = Dir::new("mitsuba-0.6");
    let s = load(
        &d,
        "old.xml",
        r#"<scene version="0.6.0">
    <integrator type="path"><integer name="maxDepth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="30"/>
        <string name="fovAxis" value="y"/>
        <transform name="toWorld"><lookAt origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sampleCount" value="9"/></sampler>
        <film type="hdrfilm"><integer name="width" value="32"/><integer name="height" value="16"/></film>
    </sensor>
    <shape type="sphere">
        <bsdf type="dielectric"><float name="intIOR" value="1.7"/></bsdf>
    </shape>
    <emitter type="constant"><spectrum name="radiance" value="0.25"/></emitter>
</scene>"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.render.max_bounces, Some(2));
    assert_eq!(s.render.spp, 9);
    assert!((s.camera.vfov - 30.0).abs() < 1e-5);
    assert_eq!(s.render.background, glam::Vec3::splat(0.25));
    match s.materials[0].kind {
        MaterialKind::Glass { ior, .. } => assert_eq!(ior, 1.7),
        ref k => panic!("{k:?}"),
    }
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // A spot: intensity, cutoff_angle and beam_width (its default 3/4 of the
    // cutoff), aimed along its to_world's +z.
    let spot = load_sensed(
        &d,
        "spot.xml",
        r#"    <emitter type="spot">
        <transform name="to_world"><lookat origin="0, 3, 0" target="0, 0, 0" up="0, 0, 1"/></transform>
        <rgb name="intensity" value="2, 2, 2"/>
        <float name="cutoff_angle" value="30"/>
    </emitter>
"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let light = &spot.lights[0];
    let cone = light.spot.expect("a spot light");
    assert!((cone.direction - glam::Vec3::NEG_Y).length() < 1e-6);
    assert!((cone.cutoff.to_degrees() - 30.0).abs() < 1e-4 && (cone.beam_width.to_degrees() - 22.5).abs() < 1e-4);
    assert!((light.intensity().x - 2.0).abs() < 1e-5);
    // Directional lights: along `direction`, else along to_world's +z (its
    // default), with their irradiance (default 1).
    let sun = load_sensed(
        &d,
        "directional.xml",
        r#"    <emitter type="directional">
        <vector name="direction" value="0, -2, 0"/>
        <rgb name="irradiance" value="3, 2, 1"/>
    </emitter>
    <emitter type="directional">
        <transform name="to_world"><lookat origin="0, 0, 0" target="1, 0, 0" up="0, 1, 0"/></transform>
    </emitter>
    <emitter type="directional"/>
"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let suns: Vec<_> = sun
        .directional_lights
        .iter()
        .map(|l| (l.direction, l.irradiance))
        .collect();
    assert!(sun.lights.is_empty());
    assert_eq!(suns.len(), 3);
    assert!((suns[0].0 - glam::Vec3::NEG_Y).length() < 1e-6 && suns[0].1 == glam::Vec3::new(3.0, 2.0, 1.0));
    assert!((suns[1].0 - glam::Vec3::X).length() < 1e-6 && suns[1].1 == glam::Vec3::ONE);
    assert!((suns[2].0 - glam::Vec3::Z).length() < 1e-6);
    // A thindielectric: a thin sheet of glass with its indices.
    let pane = load_sensed(
        &d,
        "thin.xml",
        r#"    <shape type="sphere"><bsdf type="thindielectric"><float name="int_ior" value="1.33"/></bsdf></shape>
"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    match pane.materials[pane.spheres[0].material as usize].kind {
        MaterialKind::Glass { ior, thin, alpha, .. } => assert!(thin && alpha == 0.0 && (ior - 1.33).abs() < 1e-6),
        ref k => panic!("{k:?}"),
    }
}

/// Mitsuba's cylinder: radius about p0 -> p1, open, as 256 segments whose
/// corners lie on it with its exact outward normals (smooth). Rendered
/// beside Mitsuba (a textured cylinder and a rough metal one under a sun,
/// 64x64, 2 x 2048 spp each) the difference was 1.07 times the noise,
/// channel means within 0.02%.
#[test]
fn cylinders_are_read_as_mitsubas() {
    let d = Dir::new("mitsuba-cylinder");
    let s = load_sensed(
        &d,
        "cylinder.xml",
        r#"<shape type="cylinder"><point name="p0" x="-0.5" y="0" z="0.3"/><point name="p1" x="0.4" y="1.8" z="-0.2"/><float name="radius" value="0.6"/></shape>
"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let m = &s.meshes[0];
    assert_eq!(m.triangles.len(), 512);
    let (p0, p1) = (glam::DVec3::new(-0.5, 0.0, 0.3), glam::DVec3::new(0.4, 1.8, -0.2));
    let axis = (p1 - p0).normalize();
    for (p, n) in m.positions.iter().zip(&m.normals) {
        // Back in the file's world space (the camera at (0, 0, 5)).
        let p = p.as_dvec3() + s.origin - p0;
        // f32 corners of coordinates up to ~2 round by ~2e-7: 1e-5 is far
        // above that and far below a facet's 8e-5 of the radius.
        let along = p.dot(axis);
        let radial = p - along * axis;
        assert!((radial.length() - 0.6).abs() < 1e-5, "radius {}", radial.length());
        assert!(
            along.abs() < 1e-5 || (along - (p1 - p0).length()).abs() < 1e-5,
            "height {along}"
        );
        assert!((n.as_dvec3() - radial.normalize()).length() < 1e-5, "normal {n}");
    }
    let e = load_sensed(
        &d,
        "flat.xml",
        r#"<shape type="cylinder"><float name="radius" value="0"/></shape>"#,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("flat.xml") && e.contains("radius > 0"), "{e}");
}

/// Mitsuba's principled BSDF read as the nearest caustica material, with a
/// warning naming the line: by default diffuse base_color, metallic a
/// conductor of F = 1 tinted by it, transmissive a glass of index eta
/// tinted by its square root an interface; alpha = roughness² (GGX) for
/// the glossy ones.
#[test]
fn principled_bsdfs_are_read_as_the_nearest_material() {
    let d = Dir::new("mitsuba-principled");
    let s = load_sensed(
        &d,
        "principled.xml",
        r#"<bsdf type="principled" id="plain"><rgb name="base_color" value="0.2, 0.4, 0.6"/></bsdf>
    <bsdf type="principled" id="metal"><rgb name="base_color" value="0.9, 0.6, 0.3"/><float name="metallic" value="1"/><float name="roughness" value="0.3"/></bsdf>
    <bsdf type="principled" id="clear"><rgb name="base_color" value="0.64, 0.81, 1"/><float name="spec_trans" value="1"/><float name="roughness" value="0"/><float name="eta" value="1.33"/></bsdf>
    <shape type="sphere"><ref id="plain"/></shape>
    <shape type="sphere"><point name="center" x="3" y="0" z="0"/><ref id="metal"/></shape>
    <shape type="sphere"><point name="center" x="-3" y="0" z="0"/><ref id="clear"/></shape>
"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let material = |name: &str| {
        s.materials
            .iter()
            .find(|m| m.name == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    assert_eq!(material("plain").kind, MaterialKind::Diffuse);
    assert!(material("plain").one_sided);
    assert_eq!(material("plain").albedo, glam::Vec3::new(0.2, 0.4, 0.6));
    match material("metal").kind {
        MaterialKind::Conductor { index: None, alpha, .. } => assert!((alpha - 0.09).abs() < 1e-6, "{alpha}"),
        ref k => panic!("{k:?}"),
    }
    assert_eq!(material("metal").distribution, Distribution::Ggx);
    match material("clear").kind {
        MaterialKind::Glass { ior, alpha, thin, .. } => assert!((ior - 1.33).abs() < 1e-6 && alpha == 0.0 && !thin),
        ref k => panic!("{k:?}"),
    }
    assert!(material("clear")
        .albedo
        .abs_diff_eq(glam::Vec3::new(0.8, 0.9, 1.0), 1e-6));
    assert_eq!(
        s.warnings
            .iter()
            .filter(|w| w.contains("principled is read approximately"))
            .count(),
        3,
        "{:?}",
        s.warnings
    );
    assert!(
        s.warnings.iter().all(|w| w.contains("principled.xml: line")),
        "{:?}",
        s.warnings
    );
}

/// Textures on meshes read as Mitsuba reads them: Mitsuba flips an OBJ's v
/// as it loads it (OBJ counts v from the image's bottom) but takes a PLY's
/// and a serialized file's uvs, and its own shapes', as they are, counted
/// from the image's top (checked against Mitsuba 3's renders of these
/// quads). The same quad, corners at uv (0, 0) bottom left to (1, 1) top
/// right, as OBJ, PLY and Mitsuba's `rectangle`, fills a 2x2 film under a
/// constant sky of 1 (direct light only, pixel centres): each pixel reads
/// the albedo texel Mitsuba shows there, the OBJ upright, the other two
/// upside down.
#[test]
fn mesh_uvs_read_as_mitsuba_reads_each_format() {
    let Some((device, queue)) = common::gpu() else { return };
    let d = Dir::new("mitsuba-uvs");
    let texels = [[[200u8, 40, 30], [20, 60, 220]], [[30, 180, 40], [210, 200, 20]]];
    let mut img = image::RgbImage::new(2, 2);
    for (y, row) in texels.iter().enumerate() {
        for (x, &t) in row.iter().enumerate() {
            img.put_pixel(x as u32, y as u32, image::Rgb(t));
        }
    }
    img.save(d.path("albedo.png")).unwrap();
    d.write(
        "quad.obj",
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    );
    d.write(
        "quad.ply",
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
         property float u\nproperty float v\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n\
         -1 -1 0 0 0\n1 -1 0 1 0\n1 1 0 1 1\n-1 1 0 0 1\n3 0 1 2\n3 0 2 3\n",
    );
    let fov = 2.0 * 0.2f64.atan().to_degrees();
    for (shape, upright) in [
        (r#"<shape type="obj"><string name="filename" value="quad.obj"/>"#, true),
        (r#"<shape type="ply"><string name="filename" value="quad.ply"/>"#, false),
        (r#"<shape type="rectangle">"#, false),
    ] {
        let xml = d.write(
            "scene.xml",
            format!(
                r#"<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective"><float name="fov" value="{fov}"/>
        <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
        <film type="hdrfilm"><integer name="width" value="2"/><integer name="height" value="2"/></film>
    </sensor>
    {shape}<bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="albedo.png"/></texture></bsdf></shape>
    <emitter type="constant"/>
</scene>"#
            ),
        );
        let mut s = caustica::scene::load(&xml).unwrap_or_else(|e| panic!("{e}"));
        s.render.filter = Filter::Point;
        let image = common::render(&device, &queue, &s).image();
        for (x, y) in [(0u32, 0u32), (1, 0), (0, 1), (1, 1)] {
            let row = if upright { y } else { 1 - y };
            let want = texels[row as usize][x as usize].map(common::srgb_to_linear);
            let got = image.get(x, y);
            // Under 1% noise at 64 samples of the sky; 3% allowed.
            for c in 0..3 {
                assert!(
                    (got[c] - want[c]).abs() <= 0.03 * want[c],
                    "{shape} pixel ({x}, {y}): {got:?} vs {want:?}"
                );
            }
        }
    }
}

/// A film's crop window is read as `[film] crop` (the image is the window;
/// Mitsuba's defaults: offsets 0, the window the film's size), and one
/// that leaves the film is an error naming the key, as Mitsuba refuses it
/// (an offset alone leaves it too: its window keeps the film's size).
#[test]
fn film_crop_windows_are_read() {
    let d = Dir::new("mitsuba-crop");
    let scene = |film: &str| {
        format!(
            "<scene version=\"3.0.0\"><sensor type=\"perspective\"><transform name=\"to_world\">\
             <lookat origin=\"0, 0, 5\" target=\"0, 0, 0\"/></transform>\
             <film type=\"hdrfilm\"><integer name=\"width\" value=\"64\"/><integer name=\"height\" value=\"48\"/>{film}</film>\
             </sensor></scene>"
        )
    };
    let s = load(
        &d,
        "crop.xml",
        &scene(
            "<integer name=\"crop_offset_x\" value=\"8\"/><integer name=\"crop_offset_y\" value=\"4\"/>\
         <integer name=\"crop_width\" value=\"20\"/><integer name=\"crop_height\" value=\"10\"/>",
        ),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!((s.film.width, s.film.height), (20, 10));
    let crop = s.film.crop.expect("a crop");
    assert_eq!((crop.x, crop.y, crop.full_width, crop.full_height), (8, 4, 64, 48));
    for (name, film) in [
        ("outside.xml", "<integer name=\"crop_width\" value=\"80\"/>"),
        ("offset.xml", "<integer name=\"crop_offset_x\" value=\"16\"/>"),
    ] {
        let e = load(&d, name, &scene(film)).unwrap_err();
        assert!(e.to_string().contains("film.crop"), "{name}: {e}");
    }
}
