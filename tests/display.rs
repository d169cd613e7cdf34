//! The live view's tone map on the device (shaders/display.wgsl) against
//! the PNG writer's on the host, drawn offscreen: what the preview window
//! shows is the image `S` saves.

mod common;

use caustica::display::{snapshot, Display};

#[test]
fn the_device_tone_map_matches_the_png_writer() {
    let Some((device, queue)) = common::gpu() else {
        return;
    };
    let mut scene = common::repo_scene("fig7");
    scene.film.width = 40;
    scene.film.height = 30;
    scene.render.spp = 16;
    let mut renderer = caustica::Renderer::new(&device, &queue, &scene).unwrap();
    let acc = caustica::render(&mut renderer, 16, |_, _| {}).unwrap();
    for (format, exposure) in [
        (wgpu::TextureFormat::Rgba8Unorm, scene.film.exposure),
        (wgpu::TextureFormat::Rgba8UnormSrgb, scene.film.exposure),
        (wgpu::TextureFormat::Rgba8Unorm, 4.0),
    ] {
        let expected = acc.image().to_display(exposure, scene.film.gamma);
        let mut display = Display::new(&device, &renderer, format, exposure, scene.film.gamma).unwrap();
        let shown = snapshot(&device, &queue, &mut display, format, (40, 30)).unwrap();
        // The device's pow and the sRGB encode round differently from the
        // host's powf near a level boundary: one level at most, and rarely.
        let mut off = 0;
        for (i, px) in shown.chunks_exact(4).enumerate() {
            for c in 0..3 {
                let d = (i32::from(px[c]) - i32::from(expected[3 * i + c])).abs();
                assert!(
                    d <= 1,
                    "{format:?} pixel {i} channel {c}: {} vs {}",
                    px[c],
                    expected[3 * i + c]
                );
                off += usize::from(d > 0);
            }
            assert_eq!(px[3], 255);
        }
        assert!(
            off * 100 <= expected.len(),
            "{format:?}: {off} of {} values one level off",
            expected.len()
        );
        // A window twice the film's size shows each film pixel as 2x2.
        let big = snapshot(&device, &queue, &mut display, format, (80, 60)).unwrap();
        for y in 0..60 {
            for x in 0..80 {
                let (b, s) = ((y * 80 + x) * 4, ((y / 2) * 40 + x / 2) * 4);
                assert_eq!(big[b..b + 3], shown[s..s + 3], "{format:?} at ({x}, {y})");
            }
        }
    }
}
