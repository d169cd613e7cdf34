//! Films larger than one storage binding or one buffer: the film is
//! rendered in bands of rows, each binding its own slice of the
//! accumulation (lavapipe's binding limit is 128 MiB, 4.2 Mpixels at 32
//! bytes each), in buffers of whole bands (its buffer limit is 2 GiB − 1).
//! A split film is the same image as a whole one; a 3840x2160 frame
//! renders on lavapipe.

mod common;

use std::path::Path;
use std::process::Command;

use caustica::accumulate::Split;
use caustica::film::Image;
use caustica::state::State;
use caustica::Renderer;

/// Bands forced small (64 rows of 48 pixels, 98 KiB) in parts of two bands
/// (196 KiB buffers): the same samples as one band, pixel for pixel. Each
/// pixel's samples come from its own random stream and a band holds whole
/// 8x8 workgroups, so nothing may differ but f32 rounding of merged
/// dispatches (none here: both renders dispatch the same sample counts).
/// A state of the whole film resumes into the split one and goes on to the
/// same image too.
#[test]
fn a_split_film_is_the_same_image() {
    let Some((device, queue)) = common::gpu() else { return };
    let mut scene = common::repo_scene("fig7");
    scene.film.width = 48;
    scene.film.height = 200;
    let flat = caustica::flatten::flatten(&scene);
    let whole_film = Split {
        band_bytes: u64::MAX,
        part_bytes: u64::MAX,
        scene_binding_bytes: u64::MAX,
        scene_code: true,
    };
    let small = Split {
        band_bytes: 48 * 64 * 32,
        part_bytes: 2 * 48 * 64 * 32,
        ..whole_film
    };
    let renderer = |split| Renderer::with_split(&device, &queue, &scene, &flat, split).unwrap();
    let mut whole = renderer(whole_film);
    let mut split = renderer(small);
    assert_eq!(whole.bands(), (1, 1));
    assert_eq!(
        split.bands(),
        (4, 2),
        "bands 64 + 64 + 64 + 8 rows in parts of 128 + 72"
    );
    for _ in 0..2 {
        whole.accumulate(4).unwrap();
        split.accumulate(4).unwrap();
    }
    let (a, b) = (whole.read_back().unwrap(), split.read_back().unwrap());
    let worst = common::max_relative_difference(&a.image(), &b.image());
    assert!(worst <= 1e-6, "split vs whole: relative difference {worst}");
    assert!(a.image().pixels.iter().any(|p| p[0] > 0.0));
    // The whole film's state goes on in a split renderer.
    let mut resumed = renderer(small);
    let state = State {
        fingerprint: whole.fingerprint(),
        exposure: 1.0,
        gamma: 2.2,
        acc: a,
    };
    resumed.resume(&state).unwrap();
    whole.accumulate(4).unwrap();
    resumed.accumulate(4).unwrap();
    let worst = common::max_relative_difference(
        &whole.read_back().unwrap().image(),
        &resumed.read_back().unwrap().image(),
    );
    assert!(worst <= 1e-6, "resumed split vs whole: relative difference {worst}");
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
    // fig7's room fills the top and bottom rows: every row at both ends of
    // the frame (first and last band) has light.
    for y in [0, 1, 2158, 2159] {
        let lit = (0..3840).filter(|&x| image.get(x, y)[2] > 0.0).count();
        assert!(lit > 3000, "row {y}: {lit} lit pixels");
    }
}

/// Dispatches follow the dispatch limit from the first one on, so no
/// dispatch runs long enough to trip a GPU watchdog: the first covers about
/// 16384 pixels (32 rows of 512), and each next slice as many rows as the
/// last one's rate fills the limit with (at most 4x as many): with no time
/// allowed every later slice is one workgroup row (8 rows), with all the
/// time in the world they grow 32, 128, 352 rows. Counted, not timed. The
/// image is the same however the film was sliced (1e-6: f32 rounding of
/// merged dispatches, as for bands).
#[test]
fn dispatches_are_sliced_to_the_limit_from_the_first_on() {
    let Some((device, queue)) = common::gpu() else { return };
    let mut scene = common::repo_scene("fig7");
    scene.film.width = 512;
    scene.film.height = 512;
    let image = |limit: std::time::Duration, dispatches: u32| {
        let mut r = Renderer::new(&device, &queue, &scene).unwrap();
        r.set_dispatch_limit(limit);
        let report = r.accumulate(1).unwrap();
        assert_eq!(report.truncated, 0);
        assert_eq!(report.dispatches, dispatches, "limit {limit:?}");
        r.accumulate(1).unwrap();
        r.read_back().unwrap().image()
    };
    let sliced = image(std::time::Duration::ZERO, 1 + (512 - 32) / 8);
    let grown = image(std::time::Duration::from_secs(3600), 3);
    let worst = common::max_relative_difference(&sliced, &grown);
    assert!(worst <= 1e-6, "sliced vs grown: relative difference {worst}");
}
