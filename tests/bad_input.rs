//! Bad input through the real CLI: a clear message naming the file and
//! key (or line), exit code 2, no panic, and no output file left behind.
//! Most never reach the GPU; the few that must render skip with the GPU tests.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

const GOOD: &str = r#"
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]

[film]
width = 8
height = 8

[[material]]
name = "m"
type = "diffuse"

[[sphere]]
center = [0, 0, 0]
radius = 1
material = "m"
"#;

struct Case {
    dir: PathBuf,
}

impl Case {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("caustica-bad-input-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Case { dir }
    }

    /// Runs `caustica render <scene> -o out.png <extra>`; returns (exit code, stderr).
    fn run(&self, scene_text: Option<&str>, extra: &[&str]) -> (i32, String) {
        let scene = self.dir.join("scene.toml");
        if let Some(text) = scene_text {
            std::fs::write(&scene, text).unwrap();
        }
        let out = Command::new(env!("CARGO_BIN_EXE_caustica"))
            .arg("render")
            .arg(&scene)
            .arg("-o")
            .arg(self.dir.join("out.png"))
            .args(extra)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(!stderr.contains("panicked"), "panic: {stderr}");
        (out.status.code().unwrap_or(-1), stderr)
    }

    fn outputs_left(&self) -> Vec<String> {
        std::fs::read_dir(&self.dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n != "scene.toml")
            .collect()
    }
}

impl Drop for Case {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Asserts a clean input error whose message contains every `needle`.
fn expect_error(name: &str, scene: Option<&str>, extra: &[&str], needles: &[&str]) {
    let case = Case::new(name);
    let (code, stderr) = case.run(scene, extra);
    assert_eq!(code, 2, "{name}: exit code {code}, stderr: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "{name}: stderr lacks {n:?}: {stderr}");
    }
    assert!(case.outputs_left().is_empty(), "{name}: left {:?}", case.outputs_left());
}

#[test]
fn malformed_toml() {
    expect_error(
        "malformed",
        Some("[camera\nposition = [0, 0, 5]"),
        &[],
        &["scene.toml", "line 1"],
    );
}

#[test]
fn unknown_key() {
    let text = GOOD.replace("radius = 1", "radius = 1\nradios = 2");
    expect_error("unknown-key", Some(&text), &[], &["scene.toml", "radios", "line 17"]);
}

#[test]
fn wrong_type() {
    let text = GOOD.replace("width = 8", "width = \"eight\"");
    expect_error("wrong-type", Some(&text), &[], &["scene.toml", "width", "line 7"]);
}

#[test]
fn nan_radius() {
    let text = GOOD.replace("radius = 1", "radius = nan");
    expect_error(
        "nan-radius",
        Some(&text),
        &[],
        &["scene.toml:14", "sphere[0].radius", "NaN"],
    );
}

#[test]
fn negative_radius() {
    let text = GOOD.replace("radius = 1", "radius = -2");
    expect_error(
        "negative-radius",
        Some(&text),
        &[],
        &["scene.toml:14", "sphere[0].radius", "-2"],
    );
}

/// A crop window must be non-empty and inside the film.
#[test]
fn crop_windows_outside_the_film() {
    for (name, crop) in [("crop-past-edge", "[4, 0, 5, 8]"), ("crop-empty", "[0, 0, 0, 8]")] {
        let text = GOOD.replace("height = 8", &format!("height = 8\ncrop = {crop}"));
        expect_error(
            name,
            Some(&text),
            &[],
            &["scene.toml", "film.crop", "inside the 8x8 film"],
        );
    }
}

#[test]
fn zero_size_in_file_and_on_command_line() {
    let text = GOOD.replace("width = 8", "width = 0");
    expect_error("zero-width", Some(&text), &[], &["scene.toml", "film.width"]);
    expect_error(
        "zero-height-flag",
        Some(GOOD),
        &["--height", "0"],
        &["command line", "--height"],
    );
    expect_error(
        "huge-width-flag",
        Some(GOOD),
        &["--width", "1000000"],
        &["--width", "16384"],
    );
}

#[test]
fn missing_file() {
    expect_error("missing", None, &[], &["scene.toml", "cannot read"]);
}

#[test]
fn unknown_material_and_degenerate_camera() {
    let text = GOOD.replace("material = \"m\"", "material = \"steel\"");
    expect_error("unknown-material", Some(&text), &[], &["sphere[0].material", "steel"]);
    let text = GOOD.replace("[camera]", "[camera]\nup = [0, 0, 1]");
    expect_error("up-parallel", Some(&text), &[], &["camera.up", "parallel"]);
    let text = GOOD.replace("[camera]", "[camera]\nvfov = 180");
    expect_error("fov-180", Some(&text), &[], &["camera.vfov"]);
    let text = GOOD.replace("type = \"diffuse\"", "type = \"diffuse\"\nalbedo = [0.5, 1.5, 0.5]");
    expect_error("albedo-over-one", Some(&text), &[], &["material[0].albedo"]);
}

#[test]
fn bad_output_extension_and_directory() {
    expect_error(
        "bad-extension",
        Some(GOOD),
        &["-o", "image.jpg"],
        &["image.jpg", ".png", ".exr"],
    );
    // An output in a missing directory fails only after rendering, so this
    // case needs a device; the scene and the write error are what is checked.
    if std::env::var(common::SKIP_ENV).is_ok_and(|v| v == "1") {
        return;
    }
    let case = Case::new("missing-dir");
    let target = case.dir.join("no/such/dir/out.exr");
    let (code, stderr) = case.run(Some(GOOD), &["-o", target.to_str().unwrap()]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("out.exr") && stderr.contains("cannot write"),
        "{stderr}"
    );
    assert!(!Path::new(&target).exists());
}

/// Without any Vulkan driver the program names the package to install,
/// exits non-zero and writes nothing (an empty ICD list hides the drivers).
#[test]
fn missing_driver_names_the_package() {
    let case = Case::new("no-driver");
    let out = Command::new(env!("CARGO_BIN_EXE_caustica"))
        .current_dir(&case.dir)
        .env("VK_ICD_FILENAMES", case.dir.join("none.json"))
        .env("VK_DRIVER_FILES", case.dir.join("none.json"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
    assert!(case.outputs_left().is_empty(), "{:?}", case.outputs_left());
}

/// CAUSTICA_ADAPTER names an adapter index: one past the last is a device
/// failure that says how many there are, a non-number an input error.
#[test]
fn bad_adapter_index_is_a_clear_error() {
    for (value, code, needle) in [("99", 1, "Vulkan adapters"), ("first", 2, "not an adapter index")] {
        let case = Case::new(&format!("adapter-{value}"));
        let out = Command::new(env!("CARGO_BIN_EXE_caustica"))
            .current_dir(&case.dir)
            .env("CAUSTICA_ADAPTER", value)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{stderr}");
        assert!(
            stderr.contains("CAUSTICA_ADAPTER") && stderr.contains(needle),
            "{stderr}"
        );
        assert!(case.outputs_left().is_empty(), "{:?}", case.outputs_left());
    }
}

/// Bad values of the long-render options are input errors before any work.
#[test]
fn bad_long_render_options_are_input_errors() {
    expect_error(
        "samples-empty",
        Some(GOOD),
        &["--samples", "8..8"],
        &["--samples", "empty"],
    );
    expect_error("samples-text", Some(GOOD), &["--samples", "a..b"], &["--samples"]);
    expect_error(
        "samples-and-spp",
        Some(GOOD),
        &["--samples", "0..4", "--spp", "4"],
        &["--samples"],
    );
    expect_error(
        "checkpoint-every",
        Some(GOOD),
        &["--checkpoint-every", "0"],
        &["--checkpoint-every"],
    );
    expect_error(
        "preview-kind",
        Some(GOOD),
        &["--preview", "p.exr"],
        &["--preview", ".png"],
    );
    expect_error(
        "resume-missing",
        Some(GOOD),
        &["--resume", "nothing.state"],
        &["nothing.state"],
    );
}

#[test]
fn bad_budgets_are_input_errors() {
    expect_error("negative-time", Some(GOOD), &["--time=-1"], &["--time"]);
    expect_error("zero-target", Some(GOOD), &["--target-error", "0"], &["--target-error"]);
}

/// `converge` writes the documented CSV: log-spaced spp from 1, increasing
/// wall time, an estimate from 2 spp on, and true errors with a reference;
/// a reference of the wrong size is an input error.
#[test]
fn converge_writes_csv_and_checks_the_reference() {
    if std::env::var(common::SKIP_ENV).is_ok_and(|v| v == "1") {
        return;
    }
    let case = Case::new("converge");
    let scene = case.dir.join("scene.toml");
    std::fs::write(&scene, format!("{GOOD}[render]\nbackground = [0.5, 0.5, 0.5]\n")).unwrap();
    let reference = case.dir.join("ref.exr");
    let bin = env!("CARGO_BIN_EXE_caustica");
    let status = Command::new(bin)
        .args([
            "render",
            scene.to_str().unwrap(),
            "--spp",
            "256",
            "-o",
            reference.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let csv = case.dir.join("c.csv");
    let out = Command::new(bin)
        .args(["converge", scene.to_str().unwrap(), "--time", "0.3", "--reference"])
        .arg(&reference)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("wall_s,spp,est_relmse,true_relmse,display_rmse"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() >= 3, "{text}");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), 5, "{text}");
        assert_eq!(r[1].parse::<u32>().unwrap(), 1 << i, "spp column: {text}");
        assert_eq!(r[2].is_empty(), i == 0, "estimate only from 2 spp: {text}");
        assert!(r[3].parse::<f64>().unwrap() >= 0.0 && r[4].parse::<f64>().unwrap() >= 0.0);
    }
    let walls: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(walls.windows(2).all(|w| w[0] <= w[1]), "{text}");

    let out = Command::new(bin)
        .args([
            "converge",
            scene.to_str().unwrap(),
            "--width",
            "16",
            "--time",
            "0.1",
            "--reference",
        ])
        .arg(&reference)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("8x8"));
}

/// `bench-rays`: a scene without triangles and a zero ray count are input
/// errors; on a mesh it writes what the Embree harness reads, and its hit
/// counts are those of brute force over the very triangles and rays written.
#[test]
fn bench_rays_checks_input_and_counts_hits_like_brute_force() {
    let bin = env!("CARGO_BIN_EXE_caustica");
    let case = Case::new("bench-rays");
    let spheres = case.dir.join("spheres.toml");
    std::fs::write(&spheres, GOOD).unwrap();
    for (args, needle) in [
        (vec!["--rays", "1000"], "no triangles"),
        (vec!["--rays", "0"], "--rays"),
    ] {
        let out = Command::new(bin)
            .arg("bench-rays")
            .arg(&spheres)
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains(needle), "{stderr}");
    }
    if std::env::var(common::SKIP_ENV).is_ok_and(|v| v == "1") {
        return;
    }
    std::fs::write(case.dir.join("ico.obj"), common::icosphere(3)).unwrap();
    let mesh = case.dir.join("mesh.toml");
    std::fs::write(
        &mesh,
        GOOD.replace("[[sphere]]\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n", "")
            + "[[mesh]]\nfile = \"ico.obj\"\nmaterial = \"m\"\n",
    )
    .unwrap();
    let dir = case.dir.join("rays");
    let out = Command::new(bin)
        .arg("bench-rays")
        .arg(&mesh)
        .args(["--rays", "2000", "--repeat", "1", "--write"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let floats = |name: &str| -> Vec<f32> {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect()
    };
    let v = |f: &[f32], i: usize| glam::Vec3::new(f[i], f[i + 1], f[i + 2]);
    let tris = floats("triangles.f32");
    assert_eq!(tris.len(), 1280 * 9, "the icosphere's 1280 triangles");
    let csv = std::fs::read_to_string(dir.join("caustica.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("set,query,rays,hits,median_mrays,best_mrays"));
    let rows: Vec<Vec<String>> = lines.map(|l| l.split(',').map(String::from).collect()).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    for row in &rows {
        let rays = floats(&format!("{}.rays", row[0]));
        assert_eq!(rays.len() / 8, row[2].parse::<usize>().unwrap(), "{csv}");
        // Brute force: closest and any hit agree on whether a ray hits.
        let hits = rays
            .chunks_exact(8)
            .filter(|r| {
                let frame = caustica::accel::triangle::RayFrame::new(v(r, 0), v(r, 4));
                (0..1280).any(|t| {
                    let k = 9 * t;
                    caustica::accel::triangle::intersect(&frame, v(&tris, k), v(&tris, k + 3), v(&tris, k + 6), r[3])
                        .is_some()
                })
            })
            .count();
        assert_eq!(row[3].parse::<usize>().unwrap(), hits, "{} {}: {csv}", row[0], row[1]);
        assert!(hits > 0 && row[4].parse::<f64>().unwrap() > 0.0, "{csv}");
    }
}

/// The area-light, light-sampling and lens keys: bad values are errors
/// naming the key, before any work.
#[test]
fn bad_emission_light_sampling_and_lens_values() {
    let cases: [(&str, String, &[&str]); 8] = [
        (
            "negative-emission",
            GOOD.replace("type = \"diffuse\"", "type = \"diffuse\"\nemission = [1, -1, 1]"),
            &["material[0].emission", ">= 0"],
        ),
        (
            "nan-emission",
            GOOD.replace("type = \"diffuse\"", "type = \"diffuse\"\nemission = [nan, 1, 1]"),
            &["material[0].emission"],
        ),
        (
            "two-sided-without-emission",
            GOOD.replace("type = \"diffuse\"", "type = \"diffuse\"\ntwo_sided = true"),
            &["material[0].two_sided", "emitting"],
        ),
        (
            "unknown-light-sampling",
            format!("{GOOD}\n[render]\nlight_sampling = \"sometimes\"\n"),
            &["light_sampling"],
        ),
        (
            "unknown-light-selection",
            format!("{GOOD}\n[render]\nlight_selection = \"some\"\n"),
            &["light_selection", "importance"],
        ),
        (
            "negative-aperture",
            GOOD.replace("look_at = [0, 0, 0]", "look_at = [0, 0, 0]\naperture = -0.1"),
            &["camera.aperture"],
        ),
        (
            "zero-focus",
            GOOD.replace(
                "look_at = [0, 0, 0]",
                "look_at = [0, 0, 0]\naperture = 0.1\nfocus_distance = 0",
            ),
            &["camera.focus_distance", "> 0"],
        ),
        (
            "focus-without-lens",
            GOOD.replace("look_at = [0, 0, 0]", "look_at = [0, 0, 0]\nfocus_distance = 3"),
            &["camera.focus_distance", "aperture"],
        ),
    ];
    for (name, text, needles) in cases {
        expect_error(name, Some(&text), &[], needles);
    }
}

#[test]
fn bad_material_keys() {
    let with = |extra: &str| GOOD.replace("type = \"diffuse\"", extra);
    let cases = [
        (
            "alpha-high",
            "type = \"conductor\"\nalpha = 1.5",
            &["material[0].alpha", "[0, 1]"][..],
        ),
        ("alpha-nan", "type = \"glass\"\nalpha = nan", &["material[0].alpha"][..]),
        (
            "eta-on-diffuse",
            "type = \"diffuse\"\neta = [1, 1, 1]",
            &["material[0].eta", "conductor"][..],
        ),
        (
            "alpha-on-mirror",
            "type = \"mirror\"\nalpha = 0.1",
            &["material[0].alpha"][..],
        ),
        (
            "negative-k",
            "type = \"conductor\"\nk = [1, -1, 1]",
            &["material[0].k", ">= 0"][..],
        ),
        (
            "zero-index",
            "type = \"conductor\"\neta = [0, 1, 1]\nk = [0, 1, 1]",
            &["material[0].eta"][..],
        ),
        (
            "plastic-ior",
            "type = \"plastic\"\nior = -1.5",
            &["material[0].ior", "> 0"][..],
        ),
        (
            "rough-schlick",
            "type = \"glass\"\nalpha = 0.2\nfresnel = \"schlick\"",
            &["material[0].fresnel", "exact"][..],
        ),
        (
            "missing-texture",
            "type = \"plastic\"\nalbedo = \"nowhere.png\"",
            &["nowhere.png"][..],
        ),
        (
            "distribution-on-diffuse",
            "type = \"diffuse\"\ndistribution = \"beckmann\"",
            &["material[0].distribution", "only applies"][..],
        ),
        (
            "unknown-distribution",
            "type = \"conductor\"\nalpha = 0.2\ndistribution = \"phong\"",
            &["distribution", "phong"][..],
        ),
        (
            "beckmann-compensated",
            "type = \"conductor\"\nalpha = 0.2\ndistribution = \"beckmann\"\nenergy_compensation = true",
            &["material[0].energy_compensation", "ggx"][..],
        ),
        (
            "albedo-scale-without-texture",
            "type = \"diffuse\"\nalbedo_scale = [0.5, 0.5, 0.5]",
            &["material[0].albedo_scale", "texture"][..],
        ),
        (
            "uv-transform-without-texture",
            "type = \"diffuse\"\nuv_transform = [[2, 0, 0], [0, 2, 0]]",
            &["material[0].uv_transform", "texture"][..],
        ),
        (
            "texture-filter-of-a-checkerboard",
            "type = \"diffuse\"\nalbedo = { checkerboard = [[0.1, 0.1, 0.1], [0.9, 0.9, 0.9]] }\ntexture_filter = \"nearest\"",
            &["material[0].texture_filter", "image"][..],
        ),
        (
            "texture-linear-without-image",
            "type = \"diffuse\"\ntexture_linear = true",
            &["material[0].texture_linear", "image"][..],
        ),
        (
            "texture-wrap-without-image",
            "type = \"diffuse\"\ntexture_wrap = \"clamp\"",
            &["material[0].texture_wrap", "image"][..],
        ),
        (
            "checkerboard-too-bright",
            "type = \"diffuse\"\nalbedo = { checkerboard = [[0.1, 0.1, 0.1], [0.9, 1.5, 0.9]] }",
            &["material[0].albedo.checkerboard[1]", "[0, 1]"][..],
        ),
        (
            "uv-transform-not-finite",
            "type = \"diffuse\"\nalbedo = { checkerboard = [[0.1, 0.1, 0.1], [0.9, 0.9, 0.9]] }\nuv_transform = [[2, 0, 0], [0, nan, 0]]",
            &["material[0].uv_transform[1]"][..],
        ),
        (
            "texture-filter-unknown",
            "type = \"diffuse\"\nalbedo = \"wood.png\"\ntexture_filter = \"cubic\"",
            &["texture_filter", "cubic", "nearest"][..],
        ),
    ];
    for (name, material, needles) in cases {
        expect_error(name, Some(&with(material)), &[], needles);
    }
}

#[test]
fn bad_environments() {
    let env = |table: &str| format!("{GOOD}\n[environment]\n{table}\n");
    expect_error(
        "env-missing",
        Some(&env("file = \"sky.exr\"")),
        &[],
        &["sky.exr", "cannot read"],
    );
    expect_error(
        "env-png",
        Some(&env("file = \"sky.png\"")),
        &[],
        &["sky.png", "OpenEXR"],
    );
    expect_error(
        "env-scale",
        Some(&env("file = \"sky.exr\"\nscale = -1")),
        &[],
        &["environment.scale", ">= 0"],
    );
    let both = env("file = \"sky.exr\"").replace("[film]", "[render]\nbackground = [1, 1, 1]\n[film]");
    expect_error("env-and-background", Some(&both), &[], &["environment", "background"]);
    // A map whose texels are not radiance: NaN, negative, one row.
    for (name, w, h, bad) in [
        ("nan", 4u32, 2u32, f32::NAN),
        ("negative", 4, 2, -1.0),
        ("one-row", 4, 1, 1.0),
    ] {
        let case = Case::new(&format!("env-{name}"));
        let mut img = image::Rgb32FImage::from_pixel(w, h, image::Rgb([1.0, 1.0, 1.0]));
        img.put_pixel(1, 0, image::Rgb([1.0, bad, 1.0]));
        image::DynamicImage::ImageRgb32F(img)
            .save(case.dir.join("sky.exr"))
            .unwrap();
        let (code, stderr) = case.run(Some(&env("file = \"sky.exr\"")), &[]);
        assert_eq!(code, 2, "env-{name}: exit {code}: {stderr}");
        assert!(stderr.contains("sky.exr"), "env-{name}: {stderr}");
        let left: Vec<String> = case.outputs_left().into_iter().filter(|f| f != "sky.exr").collect();
        assert!(left.is_empty(), "env-{name}: left {left:?}");
    }
}

/// A mesh file far larger than the machine's memory (a sparse 100 GB file:
/// no disk used) fails before it is read, naming the file and the figures,
/// instead of the OS killing the process part-way through loading it.
#[test]
fn a_mesh_larger_than_the_memory_fails_early() {
    let case = Case::new("huge-obj");
    let obj = case.dir.join("huge.obj");
    let f = std::fs::File::create(&obj).unwrap();
    f.set_len(100 << 30).unwrap();
    let text = GOOD.replace(
        "[[sphere]]",
        "[[mesh]]\nfile = \"huge.obj\"\nmaterial = \"m\"\n\n[[sphere]]",
    );
    let (code, stderr) = case.run(Some(&text), &[]);
    let _ = std::fs::remove_file(&obj);
    assert_eq!(code, 2, "exit {code}: {stderr}");
    assert!(stderr.contains("huge.obj") && stderr.contains("memory"), "{stderr}");
    assert!(case.outputs_left().is_empty(), "left {:?}", case.outputs_left());
}

/// Adaptive sampling renders each tile a count of its own, so it neither
/// writes states to merge or resume nor renders a sample range: refused
/// by the flag and by the scene key alike, before any output.
#[test]
fn adaptive_with_states_or_ranges() {
    for (name, scene, extra) in [
        (
            "adaptive-state-out",
            GOOD.to_string(),
            vec!["--adaptive", "--state-out", "part.state"],
        ),
        (
            "adaptive-samples",
            GOOD.to_string(),
            vec!["--adaptive", "--samples", "0..8"],
        ),
        (
            "adaptive-key-checkpoint",
            GOOD.replace("[[material]]", "[render]\nadaptive = true\n\n[[material]]"),
            vec!["--checkpoint", "c.state"],
        ),
    ] {
        expect_error(name, Some(&scene), &extra, &["--adaptive", "not with"]);
    }
}
