// Primary rays of the camera, one sub-pixel position per sample drawn from
// the pixel filter (FILTER, FILTER_SIGMA are override constants); a pinhole,
// or with THIN_LENS a lens of radius APERTURE focused on the plane
// FOCUS_DISTANCE along the view direction (Mitsuba's `thinlens`).

#import types
#import scene
#import rng
#import sampling

fn camera_ray(pixel: vec2<u32>, rng: ptr<function, Rng>) -> Ray {
    var offset = vec2<f32>(0.5, 0.5);
    if FILTER == FILTER_BOX {
        offset = rand2(rng);
    }
    let size = vec2<f32>(f32(frame.width), f32(frame.height));
    if FILTER == FILTER_GAUSSIAN {
        // Mitsuba 3's `gaussian` (radius 4σ), as it splats samples drawn
        // inside the film only: the filter's mass within 4σ of the pixel
        // centre and inside the film, each axis on its own (the filter is
        // separable, the film a rectangle), so a border pixel averages
        // what the film shows, not what lies past its edge. Drawn by
        // inverting each axis' CDF (filter importance sampling).
        let u = rand2(rng);
        let centre = vec2<f32>(pixel) + 0.5;
        let lo = max(-centre, vec2<f32>(-4.0 * FILTER_SIGMA)) / FILTER_SIGMA;
        let hi = min(size - centre, vec2<f32>(4.0 * FILTER_SIGMA)) / FILTER_SIGMA;
        offset += FILTER_SIGMA * vec2<f32>(sample_truncated_normal(u.x, lo.x, hi.x), sample_truncated_normal(u.y, lo.y, hi.y));
    }
    let film = vec2<f32>(pixel) + offset;
    // Screen coordinates in [-1, 1], +y at the top row.
    let sx = 2.0 * film.x / size.x - 1.0;
    let sy = 1.0 - 2.0 * film.y / size.y;
    // frame.forward's component along the view is 1 (it is the unit view
    // direction, moved within the image plane for a crop window:
    // Camera::film_basis), so d reaches the focus plane at FOCUS_DISTANCE·d.
    let d = frame.forward + sx * frame.right + sy * frame.up;
#ifdef THIN_LENS
    let lens = APERTURE * sample_concentric_disk(rand2(rng));
    let origin = frame.origin + lens.x * normalize(frame.right) + lens.y * normalize(frame.up);
    let focus = frame.origin + FOCUS_DISTANCE * d;
    let a = abs(origin);
    // The lens point is rounded: its error bound, for self-intersection tests.
    return Ray(origin, normalize(focus - origin), NONE, GAMMA5 * max(a.x, max(a.y, a.z)), NONE);
#else
    return Ray(frame.origin, normalize(d), NONE, 0.0, NONE);
#endif
}

// The thin lens (`[camera] aperture`, `focus_distance`).
override APERTURE: f32 = 0.0;
override FOCUS_DISTANCE: f32 = 1.0;

// Pixel filter (Filter in src/scene/mod.rs): FILTER_POINT, FILTER_BOX or
// FILTER_GAUSSIAN (src/gpu/constants.rs).
override FILTER: u32 = 1u;
// Standard deviation of the Gaussian filter, in pixels.
override FILTER_SIGMA: f32 = 0.5;
