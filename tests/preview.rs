//! The live preview window on lavapipe under Xvfb: it opens, presents
//! frames, and what it saves equals a headless render of the same samples.
//! The test starts its own Xvfb (Debian's `xvfb`; `.ci/run` installs it)
//! so it never needs a desktop; without Xvfb it fails, unless
//! CAUSTICA_SKIP_WINDOW_TESTS=1 (or the GPU tests are skipped).
#![cfg(feature = "window")]

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use caustica::film::Image;

/// An Xvfb server on a display of its own, stopped when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        // A display number unlikely to be taken, from the process id.
        let n = 100 + std::process::id() % 800;
        let child = Command::new("Xvfb")
            .args([
                format!(":{n}").as_str(),
                "-screen",
                "0",
                "800x600x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| {
                panic!("cannot start Xvfb ({e}): `apt-get install -y xvfb`, or set CAUSTICA_SKIP_WINDOW_TESTS=1")
            });
        let socket = format!("/tmp/.X11-unix/X{n}");
        let start = Instant::now();
        while !Path::new(&socket).exists() {
            assert!(start.elapsed() < Duration::from_secs(20), "Xvfb :{n} did not start");
            std::thread::sleep(Duration::from_millis(20));
        }
        Xvfb {
            child,
            display: format!(":{n}"),
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[test]
fn the_window_presents_frames_and_saves_the_headless_image() {
    if std::env::var("CAUSTICA_SKIP_WINDOW_TESTS").is_ok_and(|v| v == "1") || common::gpu().is_none() {
        eprintln!("skipping the window test");
        return;
    }
    let x = Xvfb::start();
    let dir = common::Dir::new("preview");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fig7.toml");
    let size = ["--width", "48", "--height", "36", "--spp", "96"];
    let out = Command::new(env!("CARGO_BIN_EXE_caustica"))
        .arg("preview")
        .arg(&scene)
        .args(size)
        .args(["--exit-when-done", "-o"])
        .arg(dir.path("window"))
        .env("DISPLAY", &x.display)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    // "preview on ...: N frames presented, 96 spp -> ..."
    let frames: u64 = stdout
        .split(": ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no frame count in {stdout}"));
    assert!(frames >= 2, "{stdout}");
    assert!(stdout.contains("96 spp"), "{stdout}");
    let headless = dir.path("headless.exr");
    let status = Command::new(env!("CARGO_BIN_EXE_caustica"))
        .arg("render")
        .arg(&scene)
        .args(size)
        .args(["--quiet", "-o"])
        .arg(&headless)
        .status()
        .unwrap();
    assert!(status.success());
    let (a, b) = (
        Image::load_exr(&dir.path("window.exr")).unwrap(),
        Image::load_exr(&headless).unwrap(),
    );
    // The same samples, averaged over other dispatch boundaries (the
    // window paces to 100 ms, the render to 250 ms): equal to f32 rounding
    // (see tests/long_render.rs for the bound).
    let worst = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs() / p[c].abs().max(q[c].abs()).max(1e-3)))
        .fold(0f32, f32::max);
    assert!(worst <= 1e-5, "window vs headless: relative difference {worst}");
    // The PNG is the EXR tone-mapped with the scene's exposure.
    let png = image::open(dir.path("window.png")).unwrap().to_rgb8();
    let scene = caustica::scene::load(&scene).unwrap();
    assert_eq!(png.into_raw(), a.to_display(scene.film.exposure, scene.film.gamma));
}
