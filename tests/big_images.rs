//! Films larger than one storage binding: the film is rendered in bands of
//! rows, each binding its own slice of the accumulation (lavapipe's binding
//! limit is 128 MiB, 4.2 Mpixels at 32 bytes each). A banded film is the
//! same image as one band; a 3840x2160 frame renders on lavapipe.

mod common;

use std::path::Path;
use std::process::Command;

use caustica::film::Image;
use caustica::Renderer;

/// Bands forced small (64 rows of 48 pixels, 98 KiB): the same samples as
/// one band, pixel for pixel. Each pixel's samples come from its own
/// random stream and a band holds whole 8x8 workgroups, so the only
/// difference allowed is f32 rounding of merged dispatches (none here: both
/// renders dispatch the same sample counts).
#[test]
fn a_banded_film_is_the_same_image() {
    let Some((device, queue)) = common::gpu() else { return };
    let mut scene = common::repo_scene("fig7");
    scene.film.width = 48;
    scene.film.height = 200;
    scene.render.spp = 8;
    let flat = caustica::flatten::flatten(&scene);
    let render = |band_bytes: u64| {
        let mut r = Renderer::with_band_bytes(&device, &queue, &scene, &flat, band_bytes).unwrap();
        let bands = r.bands();
        for _ in 0..2 {
            r.accumulate(4).unwrap();
        }
        (r.read_back().unwrap().image(), bands)
    };
    let (whole, one) = render(u64::MAX);
    let (banded, bands) = render(48 * 64 * 32);
    assert_eq!((one, bands), (1, 4), "bands: 64 + 64 + 64 + 8 rows");
    let worst = common::max_relative_difference(&whole, &banded);
    assert!(worst <= 1e-6, "banded vs whole: relative difference {worst}");
    assert!(whole.pixels.iter().any(|p| p[0] > 0.0));
}

/// A 4K frame (265 MB of accumulation, twice lavapipe's binding limit)
/// renders through the CLI, and its EXR holds every row: the last band's
/// rows are lit like the first's.
#[test]
fn a_4k_frame_renders_on_lavapipe() {
    let Some(_) = common::gpu() else { return };
    let dir = common::Dir::new("4k");
    let out = dir.path("4k.exr");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fig7.toml");
    let status = Command::new(env!("CARGO_BIN_EXE_caustica"))
        .arg("render")
        .arg(&scene)
        .args(["--width", "3840", "--height", "2160", "--spp", "1", "--quiet", "-o"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let image = Image::load_exr(&out).unwrap();
    assert_eq!((image.width, image.height), (3840, 2160));
    // fig7's floor fills the bottom rows, its back wall the top rows: every
    // row of both ends has light.
    for y in [0, 1, 2158, 2159] {
        let lit = (0..3840).filter(|&x| image.get(x, y)[2] > 0.0).count();
        assert!(lit > 3000, "row {y}: {lit} lit pixels");
    }
}
