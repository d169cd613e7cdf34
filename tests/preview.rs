//! The live preview window on lavapipe under Xvfb: it opens, presents
//! frames, and what it saves equals a headless render of the same samples.
//! The test starts its own Xvfb (Debian's `xvfb`; `.ci/run` installs it)
//! so it never needs a desktop; without Xvfb it fails, unless
//! CAUSTICA_SKIP_WINDOW_TESTS=1 (or the GPU tests are skipped). Input is
//! sent with xdotool (Debian's `xdotool`).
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
    /// A server for a window test, or `None` (with a note) when window or
    /// GPU tests are to be skipped.
    fn for_test() -> Option<Xvfb> {
        if std::env::var("CAUSTICA_SKIP_WINDOW_TESTS").is_ok_and(|v| v == "1") || common::gpu().is_none() {
            eprintln!("skipping the window test");
            return None;
        }
        Some(Xvfb::start())
    }

    /// Starts Xvfb on a display it picks itself (`-displayfd`: the first
    /// free one, stale locks of dead servers cleared) and waits until it
    /// reports that display, which it does once it accepts connections.
    /// Choosing the number here would race other servers and trust socket
    /// files a killed server leaves behind (CI once met one: both window
    /// tests failed in 0.3 s on "Can't open display").
    fn start() -> Xvfb {
        use std::io::BufRead;
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "800x600x24", "-nolisten", "tcp"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| {
                panic!("cannot start Xvfb ({e}): `apt-get install -y xvfb`, or set CAUSTICA_SKIP_WINDOW_TESTS=1")
            });
        // The display number arrives on the pipe; a reader thread keeps the
        // wait bounded even if Xvfb hangs before writing it.
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = std::io::BufReader::new(stdout).read_line(&mut line);
            let _ = tx.send(line);
        });
        let line = rx.recv_timeout(Duration::from_secs(30)).unwrap_or_default();
        let n: u32 = match line.trim().parse() {
            Ok(n) => n,
            Err(_) => {
                let _ = child.kill();
                let status = child.wait().ok();
                panic!("Xvfb reported no display (printed {line:?}, exit {status:?})");
            }
        };
        Xvfb {
            child,
            display: format!(":{n}"),
        }
    }
}

impl Drop for Xvfb {
    /// SIGTERM, so the server removes its socket and lock file (SIGKILL
    /// would leave both behind); SIGKILL only if it does not go in 5 s.
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[test]
fn the_window_presents_frames_and_saves_the_headless_image() {
    let Some(x) = Xvfb::for_test() else { return };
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
    let worst = common::max_relative_difference(&a, &b);
    assert!(worst <= 1e-5, "window vs headless: relative difference {worst}");
    // The PNG is the EXR tone-mapped with the scene's exposure.
    let png = image::open(dir.path("window.png")).unwrap().to_rgb8();
    let scene = caustica::scene::load(&scene).unwrap();
    assert_eq!(png.into_raw(), a.to_display(scene.film.exposure, scene.film.gamma));
}

/// Runs `xdotool ARGS` against the test's display; its stdout.
fn xdotool(x: &Xvfb, args: &[&str]) -> String {
    let out = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", &x.display)
        .output()
        .unwrap_or_else(|e| panic!("xdotool ({e}): `apt-get install -y xdotool`, or set CAUSTICA_SKIP_WINDOW_TESTS=1"));
    assert!(
        out.status.success(),
        "xdotool {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_owned()
}

/// Polls the window's title until `pred` holds (20 s at most).
fn wait_title(x: &Xvfb, window: &str, what: &str, pred: impl Fn(&str) -> bool) -> String {
    let start = Instant::now();
    loop {
        let title = xdotool(x, &["getwindowname", window]);
        if pred(&title) {
            return title;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "title never showed {what}: {title}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Waits until `path` exists and has stopped changing (a save renames it
/// into place, so once there it is whole).
fn wait_file(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The keys and the mouse, sent as real input (XTEST) to the focused
/// window: S saves what the title says is there, E changes the exposure
/// shown, a drag orbits (the accumulation restarts and the image changes),
/// R restarts, Esc quits cleanly.
#[test]
fn keys_and_mouse_drive_the_window() {
    let Some(x) = Xvfb::for_test() else { return };
    let dir = common::Dir::new("preview-keys");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fig7.toml");
    let size = ["--width", "48", "--height", "36", "--spp", "32"];
    let mut child = Command::new(env!("CARGO_BIN_EXE_caustica"))
        .arg("preview")
        .arg(&scene)
        .args(size)
        .arg("-o")
        .arg(dir.path("k"))
        .env("DISPLAY", &x.display)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let window = xdotool(&x, &["search", "--sync", "--name", "^caustica"]);
    let window = window.lines().next().unwrap().to_owned();
    xdotool(&x, &["windowfocus", "--sync", &window]);
    let done = |t: &str| t.contains("32 spp (done)");
    let first = wait_title(&x, &window, "32 spp (done)", done);
    let exposure = |t: &str| {
        t.split("exposure ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse::<f32>()
            .unwrap()
    };
    let e0 = exposure(&first);
    // S: PNG + EXR of the 32 spp on screen, equal to a headless render.
    xdotool(&x, &["key", "s"]);
    wait_file(&dir.path("k.exr"));
    wait_file(&dir.path("k.png"));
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
    let saved = Image::load_exr(&dir.path("k.exr")).unwrap();
    let reference = Image::load_exr(&headless).unwrap();
    let close = common::max_relative_difference;
    assert!(close(&saved, &reference) <= 1e-5, "S saved another image than 32 spp");
    // E: twice the exposure.
    xdotool(&x, &["key", "e"]);
    let t = wait_title(&x, &window, "a new exposure", |t| exposure(t) != e0);
    assert!((exposure(&t) / e0 - 2.0).abs() < 1e-4, "{t}");
    // A drag orbits: the accumulation restarts, ends at 32 spp again, and
    // the image is another view.
    std::fs::remove_file(dir.path("k.exr")).unwrap();
    xdotool(&x, &["mousemove", "--window", &window, "10", "10", "mousedown", "1"]);
    xdotool(&x, &["mousemove", "--window", &window, "40", "14", "mouseup", "1"]);
    wait_title(&x, &window, "32 spp again", done);
    xdotool(&x, &["key", "s"]);
    wait_file(&dir.path("k.exr"));
    let orbited = Image::load_exr(&dir.path("k.exr")).unwrap();
    assert!(close(&orbited, &reference) > 0.1, "the drag did not move the camera");
    // R restarts; Esc quits with success.
    xdotool(&x, &["key", "r"]);
    wait_title(&x, &window, "32 spp after R", done);
    xdotool(&x, &["key", "Escape"]);
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "Esc did not close the window"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = child.wait_with_output().unwrap();
    assert!(status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("frames presented"));
}
