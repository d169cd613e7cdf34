//! The thin-lens camera against closed forms. A plane facing the camera,
//! bright (ρ = 0.8) left of x = 0 and dark (0.2) right of it, under a
//! uniform background of radiance 1 and nothing else: every path reads
//! exactly its plane point's ρ, so a pixel (point filter) reads the share of
//! its lens rays that land on the bright side. In focus that share is 0 or
//! 1, as through a pinhole; out of focus, the rays through one pixel spread
//! over a disk of radius A·|z − f|/f on the plane (aperture A, focus
//! distance f, plane at depth z), and the share is the disk's area left of
//! the edge.

mod common;

use caustica::film::Image;
use common::{gpu, Dir};

const W: u32 = 64;
const H: u32 = 16;
const VFOV: f64 = 30.0;
const Z: f64 = 4.0;
const BRIGHT: f32 = 0.8;
const DARK: f32 = 0.2;

fn render(device: &wgpu::Device, queue: &wgpu::Queue, dir: &Dir, lens: &str, spp: u32) -> Image {
    dir.write(
        "edge.obj",
        "mtllib edge.mtl\nv -6 -3 0\nv 0 -3 0\nv 0 3 0\nv -6 3 0\nv 6 -3 0\nv 6 3 0\n\
         usemtl bright\nf 1 2 3\nf 1 3 4\nusemtl dark\nf 2 5 6\nf 2 6 3\n",
    );
    dir.write(
        "edge.mtl",
        format!("newmtl bright\nKd {BRIGHT} {BRIGHT} {BRIGHT}\nnewmtl dark\nKd {DARK} {DARK} {DARK}\n"),
    );
    let text = format!(
        "[camera]\nposition = [0, 0, {Z}]\nlook_at = [0, 0, 0]\nvfov = {VFOV}\n{lens}\n[film]\nwidth = {W}\nheight = {H}\n\
         [render]\nspp = {spp}\nfilter = \"point\"\nbackground = [1, 1, 1]\n\
         [[mesh]]\nfile = \"edge.obj\"\n"
    );
    let path = dir.write("edge.toml", text);
    let scene = caustica::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    common::render(device, queue, &scene).image()
}

/// The x on the plane that column c's centre ray (pinhole) meets.
fn column_x(c: u32) -> f64 {
    let aspect = f64::from(W) / f64::from(H);
    let sx = 2.0 * (f64::from(c) + 0.5) / f64::from(W) - 1.0;
    Z * sx * (VFOV.to_radians() / 2.0).tan() * aspect
}

/// The share of a disk of radius r centred at x that lies left of 0.
fn share_left(x: f64, r: f64) -> f64 {
    let h = -x;
    if h <= -r {
        return 0.0;
    }
    if h >= r {
        return 1.0;
    }
    (r * r * (-h / r).acos() + h * (r * r - h * h).sqrt()) / (std::f64::consts::PI * r * r)
}

/// Each column's mean over the rows (all rows see the same edge).
fn columns(img: &Image) -> Vec<f64> {
    (0..W)
        .map(|c| (0..H).map(|r| f64::from(img.get(c, r)[0])).sum::<f64>() / f64::from(H))
        .collect()
}

#[test]
fn in_focus_the_lens_is_a_pinhole() {
    let Some((device, queue)) = gpu() else { return };
    let dir = Dir::new("lens-focus");
    let pinhole = render(&device, &queue, &dir, "", 16);
    let lens = render(
        &device,
        &queue,
        &dir,
        &format!("aperture = 0.2\nfocus_distance = {Z}"),
        16,
    );
    for (i, (a, b)) in pinhole.pixels.iter().zip(&lens.pixels).enumerate() {
        // Each lens ray meets the plane where the pixel's pinhole ray does,
        // up to f32 rounding of the lens point and the intersection.
        assert!((a[0] - b[0]).abs() < 1e-5, "pixel {i}: pinhole {a:?}, lens {b:?}");
    }
    // The edge is sharp: every column is one side or the other.
    for (c, v) in columns(&lens).iter().enumerate() {
        let want = if column_x(c as u32) < 0.0 { BRIGHT } else { DARK };
        assert!((v - f64::from(want)).abs() < 1e-5, "column {c}: {v}");
    }
}

#[test]
fn out_of_focus_an_edge_blurs_over_the_circle_of_confusion() {
    let Some((device, queue)) = gpu() else { return };
    let dir = Dir::new("lens-blur");
    let (aperture, focus) = (0.4, 2.0);
    let radius = aperture * (Z - focus).abs() / focus;
    let img = render(
        &device,
        &queue,
        &dir,
        &format!("aperture = {aperture}\nfocus_distance = {focus}"),
        256,
    );
    let mut blurred = 0;
    for (c, v) in columns(&img).iter().enumerate() {
        let share = share_left(column_x(c as u32), radius);
        let want = f64::from(DARK) + f64::from(BRIGHT - DARK) * share;
        // 256 lens samples per pixel, 16 rows: the share's noise is below
        // 1/√4096 ≈ 0.016 of (ρ_bright − ρ_dark) = 0.6 for independent
        // samples, less for the stratified Sobol disk; 0.01 bounds it. A
        // blur disk 20% too large or small moves the edge columns by ~0.05.
        assert!((v - want).abs() < 0.01, "column {c}: {v} vs {want} (share {share:.3})");
        blurred += usize::from(share > 0.02 && share < 0.98);
    }
    // The disk spans ~6 columns here: the edge is really blurred.
    assert!(blurred >= 4, "only {blurred} columns in the blur");
}

/// A crop window (`[film] crop`, Mitsuba's `crop_*`) renders the same
/// pixels as that window of the whole film: a checkerboard plane under a
/// uniform background, one bounce (ρ·L exactly, see materials.rs), so a
/// pixel inside one square is that colour in both renders, and the two
/// agree everywhere within the jitter of the squares' edges. With the
/// window's offset ignored (the crop's own aspect, or its centre at the
/// film's), whole squares move and most pixels disagree. With a thin lens
/// too, which must still focus on its plane.
#[test]
fn a_crop_window_renders_that_window_of_the_film() {
    let Some((device, queue)) = gpu() else { return };
    for lens in ["", "aperture = 0.05\nfocus_distance = 3\n"] {
        let text = |film: &str| {
            format!(
                "[camera]\nposition = [0.3, -0.2, 3]\nlook_at = [0.3, -0.2, 0]\nvfov = 30\n{lens}\
                 [film]\nwidth = 96\nheight = 64\n{film}\n\
                 [render]\nspp = 64\nmax_bounces = 1\nbackground = [1, 1, 1]\n\
                 [[material]]\nname = \"board\"\ntype = \"diffuse\"\n\
                 albedo = {{ checkerboard = [[0.8, 0.2, 0.1], [0.1, 0.3, 0.7]] }}\n\
                 uv_transform = [[4, 0, 0], [0, 4, 0]]\n\
                 [[mesh]]\nshape = \"rectangle\"\nmaterial = \"board\"\nscale = 3\n"
            )
        };
        let full = common::render(&device, &queue, &common::scene(&text(""))).image();
        let (x0, y0, w, h) = (50usize, 10usize, 40usize, 24usize);
        let scene = common::scene(&text(&format!("crop = [{x0}, {y0}, {w}, {h}]")));
        assert_eq!((scene.film.width, scene.film.height), (w as u32, h as u32));
        let crop = common::render(&device, &queue, &scene).image();
        let (mut same, mut close) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let a = crop.pixels[y * w + x];
                let b = full.pixels[(y + y0) * 96 + x + x0];
                let d = (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0f32, f32::max);
                same += usize::from(d <= 1e-5);
                close += usize::from(d <= 0.1);
            }
        }
        let n = w * h;
        // Inside the squares (about 30 pixels wide: 96% of the pixels
        // measured) the two are equal, on the edges within the jitter's
        // noise; the window's offset ignored left 38% equal, 46% close.
        assert!(same > n * 4 / 5, "lens {lens:?}: {same} of {n} pixels equal");
        assert!(close > n * 19 / 20, "lens {lens:?}: {close} of {n} pixels within 0.1");
    }
}
