//! A device lost mid-render (destroyed under the renderer, as a driver
//! reset or a removed GPU leaves it): the next dispatch and the read-back
//! fail with a clear error, never a panic; through the CLI the last
//! checkpoint is kept, named in the message, and resumes, and the image so
//! far is written beside the output (`out.partial.png`), never as it.

mod common;

use std::path::Path;
use std::process::Command;

#[test]
fn a_lost_device_fails_the_next_dispatch_cleanly() {
    let Some((device, queue)) = common::gpu() else { return };
    let mut scene = common::repo_scene("fig7");
    scene.film.width = 16;
    scene.film.height = 16;
    let mut r = caustica::Renderer::new(&device, &queue, &scene).unwrap();
    r.accumulate(2).unwrap();
    device.destroy();
    for e in [r.accumulate(2).unwrap_err(), r.read_back().unwrap_err()] {
        let e = e.to_string();
        assert!(e.contains("lost or reset"), "{e}");
    }
}

#[test]
fn the_cli_keeps_the_last_checkpoint_and_the_image_so_far_when_the_device_is_lost() {
    let Some(_) = common::gpu() else { return };
    let dir = common::Dir::new("device-lost");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fig7.toml");
    let (state, out) = (dir.path("run.state"), dir.path("out.png"));
    let run = |extra: &[&str], lose: Option<&str>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_caustica"));
        c.arg("render")
            .arg(&scene)
            // Big enough that checkpoints (every 0.05 s) come before the
            // loss at 256 spp (16x16 pixels reached it before the first one
            // once fig7 rendered at ~1.5 Msamples/s).
            .args(["--width", "64", "--height", "64", "--spp", "1024", "--quiet", "-o"])
            .arg(&out)
            .arg("--checkpoint")
            .arg(&state)
            .args(["--checkpoint-every", "0.05"])
            .args(extra);
        if let Some(n) = lose {
            c.env("CAUSTICA_TEST_LOSE_DEVICE_AT_SPP", n);
        }
        c.output().unwrap()
    };
    let lost = run(&[], Some("256"));
    let stderr = String::from_utf8_lossy(&lost.stderr);
    assert_eq!(lost.status.code(), Some(1), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        stderr.contains("lost or reset") && stderr.contains("run.state") && stderr.contains("--resume"),
        "{stderr}"
    );
    assert!(!out.exists(), "no image is written from a lost device");
    // The image so far: the last checkpoint's, beside the output.
    let partial = dir.path("out.partial.png");
    assert!(stderr.contains("out.partial.png"), "{stderr}");
    let img = image::open(&partial).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 64));
    assert!(img.pixels().any(|p| p.0 != [0, 0, 0]), "the image so far is blank");
    let kept = caustica::state::State::read(&state).unwrap();
    assert!(
        kept.acc.samples > 0 && kept.acc.samples < 1024,
        "{} spp kept",
        kept.acc.samples
    );
    // The kept state goes on to the full count.
    let resumed = run(&["--resume", state.to_str().unwrap()], None);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert_eq!(caustica::state::State::read(&state).unwrap().acc.samples, 1024);
    assert!(out.exists());
}
