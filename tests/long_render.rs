//! Long renders through the command line, on the device: checkpoints that
//! survive SIGKILL and resume to the uninterrupted image, Ctrl-C / SIGTERM
//! saving the work so far, parts of a split render merged exactly, bad
//! state files refused without touching anything, and plain progress lines
//! when stderr is not a terminal.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use caustica::film::Image;
use caustica::state::{SampleRange, State};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_caustica"))
}

fn fig7() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/fig7.toml")
}

/// False (and a note) when the user asked to skip GPU tests.
fn have_gpu() -> bool {
    if std::env::var(common::SKIP_ENV).is_ok_and(|v| v == "1") {
        eprintln!("{}=1: skipping a GPU test", common::SKIP_ENV);
        return false;
    }
    true
}

/// Runs a render of fig7 at 48x48 with `args`.
fn render(args: &[&str]) -> Output {
    bin()
        .arg("render")
        .arg(fig7())
        .args(["--width", "48", "--height", "48"])
        .args(args)
        .output()
        .unwrap()
}

fn spawn(args: &[&str]) -> Child {
    bin()
        .arg("render")
        .arg(fig7())
        .args(["--width", "48", "--height", "48"])
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn ok(out: &Output) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    text
}

/// Waits until `path` exists (a first checkpoint), at most 60 s.
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no {} after 60 s",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Equal to f32 rounding: the running means of two renders of the same
/// samples differ only in where dispatches (or parts) begin and end, each
/// merge rounding once (a few ulps of the pixel, ~1e-7 relative; 1e-5
/// leaves room for hundreds of merges, while one sample more or less in a
/// pixel moves it by ~1/spp ≈ 1e-3).
fn assert_same(a: &Image, b: &Image, what: &str) {
    let worst = common::max_relative_difference(a, b);
    assert!(worst <= 1e-5, "{what}: relative difference {worst}");
}

fn exr(path: &Path) -> Image {
    Image::load_exr(path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn sigkill_then_resume_equals_the_uninterrupted_render() {
    if !have_gpu() {
        return;
    }
    let dir = common::Dir::new("sigkill");
    let state = dir.path("run.state");
    let (s, whole, resumed) = (state.to_str().unwrap(), dir.path("whole.exr"), dir.path("resumed.exr"));
    let mut child = spawn(&["--spp", "1500", "--checkpoint", s, "--checkpoint-every", "0.2"]);
    wait_for(&state);
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success());
    let saved = State::read(&state).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        saved.acc.samples > 0 && saved.acc.samples < 1500,
        "killed at {} spp",
        saved.acc.samples
    );
    let text = ok(&render(&[
        "--spp",
        "1500",
        "--resume",
        s,
        "--checkpoint",
        s,
        "-o",
        resumed.to_str().unwrap(),
    ]));
    assert!(text.contains("spp of them resumed"), "{text}");
    ok(&render(&["--spp", "1500", "-o", whole.to_str().unwrap()]));
    assert_same(&exr(&whole), &exr(&resumed), "resumed after SIGKILL");
    // The final checkpoint holds the whole range.
    let end = State::read(&state).unwrap();
    assert_eq!(
        end.acc.ranges,
        vec![SampleRange {
            seed: 0,
            first: 0,
            end: 1500
        }]
    );
}

#[test]
fn sigterm_and_ctrl_c_save_the_image_and_state_and_exit_143_130() {
    if !have_gpu() {
        return;
    }
    let dir = common::Dir::new("signals");
    for (signal, code) in [("-TERM", 143), ("-INT", 130)] {
        let state = dir.path(&format!("{code}.state"));
        let image = dir.path(&format!("{code}.png"));
        let child = spawn(&[
            "--spp",
            "100000",
            "--checkpoint",
            state.to_str().unwrap(),
            "--checkpoint-every",
            "0.2",
            "-o",
            image.to_str().unwrap(),
        ]);
        wait_for(&state);
        let killed = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{stderr}");
        assert!(stderr.contains("--resume"), "{stderr}");
        assert!(image.exists(), "no image after {signal}");
        let s = State::read(&state).unwrap_or_else(|e| panic!("{e}"));
        assert!(s.acc.samples > 0 && s.acc.samples < 100_000);
    }
}

#[test]
fn merged_parts_equal_one_render_and_overlaps_are_refused() {
    if !have_gpu() {
        return;
    }
    let dir = common::Dir::new("merge");
    let p = |name: &str| dir.path(name).to_str().unwrap().to_owned();
    ok(&render(&[
        "--samples",
        "0..40",
        "--state-out",
        &p("a.state"),
        "-o",
        &p("a.png"),
    ]));
    ok(&render(&[
        "--samples",
        "40..100",
        "--state-out",
        &p("b.state"),
        "-o",
        &p("b.png"),
    ]));
    ok(&render(&["--spp", "100", "-o", &p("whole.exr")]));
    let merge = |parts: &[&str], out: &str| {
        bin()
            .arg("merge")
            .args(parts.iter().map(|s| p(s)))
            .args(["-o", &p(out)])
            .output()
            .unwrap()
    };
    let text = ok(&merge(&["a.state", "b.state"], "merged.exr"));
    assert!(text.contains("100 spp") && text.contains("estimated relMSE"), "{text}");
    assert_same(
        &exr(&dir.path("whole.exr")),
        &exr(&dir.path("merged.exr")),
        "merged parts",
    );
    // Overlapping ranges of one seed would count samples twice.
    ok(&render(&[
        "--samples",
        "30..50",
        "--state-out",
        &p("c.state"),
        "-o",
        &p("c.png"),
    ]));
    let out = merge(&["a.state", "c.state"], "bad.exr");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("c.state") && stderr.contains("overlaps"), "{stderr}");
    assert!(!dir.path("bad.exr").exists());
    // Another seed's samples are other samples; another film is another
    // image.
    ok(&render(&[
        "--seed",
        "9",
        "--samples",
        "0..40",
        "--state-out",
        &p("d.state"),
        "-o",
        &p("d.png"),
    ]));
    ok(&merge(&["a.state", "d.state"], "seeds.exr"));
    let out = bin()
        .arg("render")
        .arg(fig7())
        .args([
            "--width",
            "40",
            "--height",
            "48",
            "--samples",
            "0..4",
            "--state-out",
            &p("e.state"),
            "-o",
            &p("e.png"),
        ])
        .output()
        .unwrap();
    ok(&out);
    let out = merge(&["a.state", "e.state"], "bad.exr");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("e.state"));
}

#[test]
fn bad_states_are_refused_and_nothing_is_overwritten() {
    if !have_gpu() {
        return;
    }
    let dir = common::Dir::new("badstate");
    let good = dir.path("good.state");
    ok(&render(&[
        "--spp",
        "8",
        "--state-out",
        good.to_str().unwrap(),
        "-o",
        dir.path("g.png").to_str().unwrap(),
    ]));
    let bytes = std::fs::read(&good).unwrap();
    let mut corrupt = bytes.clone();
    corrupt[bytes.len() / 2] ^= 0x10;
    let mut version = bytes.clone();
    version[16] = 99;
    let cases: [(&str, Vec<u8>, &[&str], &str); 5] = [
        ("truncated", bytes[..bytes.len() - 7].to_vec(), &[], "truncated"),
        ("corrupt", corrupt, &[], "checksum"),
        ("version", version, &[], "version 99"),
        ("foreign", b"P6\n1 1\n255\n\0\0\0".to_vec(), &[], "not a caustica state"),
        // A state of another image (here: another max-bounces option).
        (
            "other",
            bytes.clone(),
            &["--max-bounces", "3"],
            "another scene or with other image options",
        ),
    ];
    for (name, content, extra, needle) in cases {
        let state = dir.path(&format!("{name}.state"));
        std::fs::write(&state, &content).unwrap();
        let image = dir.path(&format!("{name}.png"));
        let s = state.to_str().unwrap();
        let mut args = vec![
            "--spp",
            "16",
            "--resume",
            s,
            "--checkpoint",
            s,
            "-o",
            image.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = render(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(needle) && stderr.contains(s), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(
            std::fs::read(&state).unwrap(),
            content,
            "{name}: the state was overwritten"
        );
        assert!(!image.exists(), "{name}: an image was written");
    }
}

#[test]
fn progress_in_a_pipe_is_plain_lines_and_the_preview_is_rewritten() {
    if !have_gpu() {
        return;
    }
    let dir = common::Dir::new("progress");
    let preview = dir.path("preview.png");
    let out = render(&[
        "--spp",
        "600",
        "--progress-every",
        "0.05",
        "--preview",
        preview.to_str().unwrap(),
        "--preview-every",
        "0.1",
        "-o",
        dir.path("out.png").to_str().unwrap(),
    ]);
    ok(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().filter(|l| l.contains("/600 spp (")).collect();
    assert!(lines.len() >= 2, "{stderr}");
    assert!(!stderr.contains('\r'), "carriage returns in a pipe: {stderr:?}");
    assert!(lines
        .iter()
        .all(|l| l.starts_with("caustica: ") && l.contains("Msamples/s")));
    // The preview ends as the final image.
    assert_eq!(
        std::fs::read(&preview).unwrap(),
        std::fs::read(dir.path("out.png")).unwrap()
    );
    // --quiet: no progress at all.
    let out = render(&[
        "--spp",
        "64",
        "--progress-every",
        "0.01",
        "--quiet",
        "-o",
        dir.path("q.png").to_str().unwrap(),
    ]);
    ok(&out);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("spp ("));
}
