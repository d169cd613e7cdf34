// Primary rays of the pinhole camera, one sub-pixel position per sample drawn
// from the pixel filter (FILTER, FILTER_SIGMA are override constants).

#import types
#import scene
#import rng
#import sampling

fn camera_ray(pixel: vec2<u32>, rng: ptr<function, Rng>) -> Ray {
    var offset = vec2<f32>(0.5, 0.5);
    if FILTER == FILTER_BOX {
        offset = rand2(rng);
    } else if FILTER == FILTER_GAUSSIAN {
        let u = rand2(rng);
        offset += FILTER_SIGMA * gaussian_pair(u.x, u.y);
    }
    let film = vec2<f32>(pixel) + offset;
    let size = vec2<f32>(f32(frame.width), f32(frame.height));
    // Screen coordinates in [-1, 1], +y at the top row.
    let sx = 2.0 * film.x / size.x - 1.0;
    let sy = 1.0 - 2.0 * film.y / size.y;
    let dir = normalize(frame.forward + sx * frame.right + sy * frame.up);
    return Ray(frame.origin, dir, NONE, 0.0);
}

// Pixel filter (Filter in src/scene/mod.rs): FILTER_POINT, FILTER_BOX or
// FILTER_GAUSSIAN (src/gpu/constants.rs).
override FILTER: u32 = 1u;
// Standard deviation of the Gaussian filter, in pixels.
override FILTER_SIGMA: f32 = 0.5;
