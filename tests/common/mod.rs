//! Helpers shared by the GPU tests: a device (lavapipe in CI) and one-call
//! rendering of scene text.
#![allow(dead_code)]

use caustica::{Accumulation, Renderer, Scene};

/// Set to 1 to skip GPU tests on a machine without a Vulkan driver; without
/// it a missing adapter fails the test.
pub const SKIP_ENV: &str = "CAUSTICA_SKIP_GPU_TESTS";

/// A device and queue, or `None` when the user asked to skip GPU tests.
pub fn gpu() -> Option<(wgpu::Device, wgpu::Queue)> {
    if std::env::var(SKIP_ENV).is_ok_and(|v| v == "1") {
        eprintln!("{SKIP_ENV}=1: skipping a GPU test");
        return None;
    }
    match caustica::device::create_device() {
        Ok((device, queue, _)) => Some((device, queue)),
        Err(e) => panic!("{e}\n(set {SKIP_ENV}=1 to skip GPU tests instead)"),
    }
}

/// Parses scene text (panics with the loader's message if invalid).
pub fn scene(text: &str) -> Scene {
    caustica::scene::parse(text, "<test scene>").unwrap_or_else(|e| panic!("{e}"))
}

/// Renders `scene` to its `spp` on the given device; every test scene must
/// give finite samples only, and every pixel all its samples.
pub fn render(device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> Accumulation {
    let mut renderer = Renderer::new(device, queue, scene).unwrap_or_else(|e| panic!("{e}"));
    let acc = caustica::render(&mut renderer, scene.render.spp, |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(acc.nonfinite, 0, "non-finite samples");
    let spp = scene.render.spp as f32;
    assert!(acc.sums.iter().all(|s| s[3] == spp), "a pixel lacks samples");
    acc
}
