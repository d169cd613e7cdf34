//! A render split over Slurm for real: a one-node cluster on this machine
//! (scripts/slurm/local-cluster.sh: munge, slurmctld, slurmd), a 4-task job
//! array plus a merge job (scripts/slurm/render-array.sh), and the merged
//! image against one render of all four sample ranges. Needs root and
//! Debian's slurm-wlm + munge (scripts/test installs them); set
//! CAUSTICA_SKIP_SLURM_TESTS=1 to skip it elsewhere.

mod common;

use std::path::Path;
use std::process::Command;

use caustica::film::Image;

#[test]
fn a_slurm_job_array_and_merge_equal_one_render() {
    if std::env::var("CAUSTICA_SKIP_SLURM_TESTS").is_ok_and(|v| v == "1") || common::gpu().is_none() {
        eprintln!("skipping the Slurm test");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let was_up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    let up = Command::new("bash")
        .arg(root.join("scripts/slurm/local-cluster.sh"))
        .output()
        .unwrap();
    assert!(
        up.status.success(),
        "cannot start a local Slurm cluster (root and slurm-wlm + munge needed; CAUSTICA_SKIP_SLURM_TESTS=1 skips this):\n{}",
        String::from_utf8_lossy(&up.stderr)
    );
    let dir = common::Dir::new("slurm");
    let scene = root.join("scenes/fig7.toml");
    let size = ["--width", "32", "--height", "24"];
    let out = Command::new("bash")
        .arg(root.join("scripts/slurm/render-array.sh"))
        .arg(&scene)
        .args(["64", "4"])
        .arg(dir.path("out"))
        .args(size)
        .env("CAUSTICA", env!("CARGO_BIN_EXE_caustica"))
        .env("WAIT", "1")
        .output()
        .unwrap();
    let log = |name: &str| std::fs::read_to_string(dir.path("out").join(name)).unwrap_or_default();
    assert!(
        out.status.success(),
        "{}{}\nmerge.log: {}\npart_0.log: {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
        log("merge.log"),
        log("part_0.log")
    );
    let merge_log = log("merge.log");
    assert!(
        merge_log.contains("merged 4 parts") && merge_log.contains("samples 0..64 of seed 0"),
        "{merge_log}"
    );
    let whole = dir.path("whole.exr");
    let status = Command::new(env!("CARGO_BIN_EXE_caustica"))
        .arg("render")
        .arg(&scene)
        .args(size)
        .args(["--spp", "64", "--quiet", "-o"])
        .arg(&whole)
        .status()
        .unwrap();
    assert!(status.success());
    let (a, b) = (
        Image::load_exr(&dir.path("out/fig7.exr")).unwrap(),
        Image::load_exr(&whole).unwrap(),
    );
    // Equal to f32 rounding (the bound of tests/long_render.rs).
    let worst = common::max_relative_difference(&a, &b);
    assert!(worst <= 1e-5, "merged vs one render: relative difference {worst}");
    if !was_up {
        let _ = Command::new("bash")
            .arg(root.join("scripts/slurm/local-cluster.sh"))
            .arg("stop")
            .status();
    }
}
