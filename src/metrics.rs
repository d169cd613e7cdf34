//! Error metrics, with and without a reference.
//!
//! - relMSE: the mean over pixels and channels of (x − ref)² / (ref² + ε),
//!   with ε = 1e-2 · mean(ref)² so black reference pixels don't divide by
//!   zero (the convention of Rousselle et al. and Mitsuba's tooling).
//! - display RMSE: root mean squared difference of the display images
//!   (exposure, clamp to [0, 1], gamma; before 8-bit quantisation).
//! - estimated relMSE, no reference needed: the shader accumulates the even-
//!   and odd-indexed samples separately, giving two independent estimates A
//!   and B of each pixel. Their difference has variance 2·Var(half) =
//!   4·Var(full), so (A − B)²/4 estimates the full image's squared error.
//!   For the denominator, the squared mean ((A + B)/2)² overestimates ref²
//!   by exactly that variance; subtracting it leaves A·B, an unbiased
//!   estimate of ref² (A and B are independent). A pixel's own A·B is
//!   correlated with its numerator, though: a firefly in one half inflates
//!   both, and the ratio then reads low. So the denominator takes A and B
//!   each averaged over the pixel's 3x3 neighbourhood (edges clamped): the
//!   same brightness scale, nine times less noisy. The estimate is
//!   mean((A − B)²/4 / (box(A)·box(B) + ε)), ε = 1e-2 · mean((A + B)/2)².
//!   Measured on fig7 at 64x64 against Mitsuba's reference
//!   (tests/estimate.rs), seeds 0-2, 16 to 256 spp: estimate / true relMSE
//!   is 0.89-1.02 with independent samples and 0.82-0.97 with Sobol
//!   samples; the pixel's own A·B gave 0.80-1.0 and 0.67-0.93 (Sobol's
//!   lower noise leaves fireflies a larger share of the error), the plain
//!   ((A + B)/2)² 0.56-0.75 at 16-32 spp.

use crate::film::{Accumulation, Image};

/// ε = EPSILON_FACTOR · mean(reference)².
pub const EPSILON_FACTOR: f64 = 1e-2;

/// ε for an image of mean `m`; never 0, so a black reference gives 0 error
/// where the image is black too instead of 0/0.
fn epsilon(m: f64) -> f64 {
    (EPSILON_FACTOR * m * m).max(f64::MIN_POSITIVE)
}

fn mean(img: &Image) -> f64 {
    let n = (img.pixels.len() * 3) as f64;
    img.pixels.iter().flatten().map(|&c| f64::from(c)).sum::<f64>() / n
}

/// Relative mean squared error of `x` against `reference` (same size).
pub fn rel_mse(x: &Image, reference: &Image) -> f64 {
    assert_eq!(
        (x.width, x.height),
        (reference.width, reference.height),
        "image sizes differ"
    );
    let eps = epsilon(mean(reference));
    let n = (reference.pixels.len() * 3) as f64;
    x.pixels
        .iter()
        .flatten()
        .zip(reference.pixels.iter().flatten())
        .map(|(&a, &r)| {
            let (a, r) = (f64::from(a), f64::from(r));
            (a - r).powi(2) / (r * r + eps)
        })
        .sum::<f64>()
        / n
}

/// RMSE of the display images (values in [0, 1]).
pub fn display_rmse(x: &Image, reference: &Image, exposure: f32, gamma: f32) -> f64 {
    assert_eq!(
        (x.width, x.height),
        (reference.width, reference.height),
        "image sizes differ"
    );
    let inv_gamma = 1.0 / gamma;
    let d = |c: f32| f64::from((c * exposure).clamp(0.0, 1.0).powf(inv_gamma));
    let n = (reference.pixels.len() * 3) as f64;
    let sum: f64 = x
        .pixels
        .iter()
        .flatten()
        .zip(reference.pixels.iter().flatten())
        .map(|(&a, &r)| (d(a) - d(r)).powi(2))
        .sum();
    (sum / n).sqrt()
}

/// The reference-free relMSE estimate from the two half streams; `None`
/// below 2 samples per pixel (one half would be empty).
pub fn estimated_rel_mse(acc: &Accumulation) -> Option<f64> {
    let errors = pixel_rel_errors(acc)?;
    Some(errors.iter().sum::<f64>() / errors.len() as f64)
}

/// Each pixel's term of [`estimated_rel_mse`] (the mean over its three
/// channels), row-major: its estimated squared relative error; `None`
/// below 2 samples per pixel. Adaptive sampling sums them per tile
/// (src/adaptive.rs).
pub fn pixel_rel_errors(acc: &Accumulation) -> Option<Vec<f64>> {
    if acc.samples < 2 {
        return None;
    }
    let (a, b) = acc.half_images();
    let eps = epsilon(0.5 * (mean(&a) + mean(&b)));
    let (box_a, box_b) = (box3(&a), box3(&b));
    let errors = (0..a.pixels.len())
        .map(|i| {
            (0..3)
                .map(|c| {
                    let (x, y) = (f64::from(a.pixels[i][c]), f64::from(b.pixels[i][c]));
                    0.25 * (x - y).powi(2) / ((box_a[i][c] * box_b[i][c]).max(0.0) + eps)
                })
                .sum::<f64>()
                / 3.0
        })
        .collect();
    Some(errors)
}

/// Each pixel's mean over its 3x3 neighbourhood, edges clamped.
fn box3(img: &Image) -> Vec<[f64; 3]> {
    let (w, h) = (img.width as usize, img.height as usize);
    let mut out = vec![[0.0; 3]; w * h];
    for y in 0..h {
        for x in 0..w {
            let o = &mut out[y * w + x];
            for dy in [-1isize, 0, 1] {
                for dx in [-1isize, 0, 1] {
                    let yy = (y as isize + dy).clamp(0, h as isize - 1) as usize;
                    let xx = (x as isize + dx).clamp(0, w as isize - 1) as usize;
                    let p = img.pixels[yy * w + xx];
                    for c in 0..3 {
                        o[c] += f64::from(p[c]) / 9.0;
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::GpuAccumRecord;

    #[test]
    fn rel_mse_known_values() {
        let r = Image {
            width: 2,
            height: 1,
            pixels: vec![[1.0; 3], [1.0; 3]],
        };
        let mut x = r.clone();
        assert_eq!(rel_mse(&x, &r), 0.0);
        // One of six values off by 0.1: 0.01 / (1 + 0.01) / 6.
        x.pixels[0][0] = 1.1;
        assert!((rel_mse(&x, &r) - 0.01 / 1.01 / 6.0).abs() < 1e-9);
        // Display: 1.1 and 1.0 both clamp to 1: no display error.
        assert_eq!(display_rmse(&x, &r, 1.0, 2.2), 0.0);
    }

    #[test]
    fn estimate_from_known_half_streams() {
        // One pixel, 4 samples: odd ones of mean 1, even ones of mean 3:
        // (A − B)²/4 = 1, A·B = 3, ε = 1e-2·2² → 1/(3 + 0.04).
        let acc = Accumulation {
            width: 1,
            height: 1,
            even: vec![GpuAccumRecord {
                mean: [3.0; 3],
                count: 2,
            }],
            odd: vec![GpuAccumRecord {
                mean: [1.0; 3],
                count: 2,
            }],
            samples: 4,
            ranges: Vec::new(),
            nonfinite: 0,
            truncated: 0,
            skipped: 0,
        };
        let est = estimated_rel_mse(&acc).unwrap();
        assert!((est - 1.0 / 3.04).abs() < 1e-12, "{est}");
    }

    #[test]
    fn estimate_denominator_is_the_neighbourhood_mean() {
        // Two pixels: A = (3, 1), B = (1, 1). The clamped 3x3 box of pixel 0
        // counts it six times and pixel 1 three times: box(A) = 7/3,
        // box(B) = 1; pixel 1 has no difference. ε = 1e-2·1.5².
        let rec = |m: f32| GpuAccumRecord { mean: [m; 3], count: 2 };
        let acc = Accumulation {
            width: 2,
            height: 1,
            even: vec![rec(3.0), rec(1.0)],
            odd: vec![rec(1.0), rec(1.0)],
            samples: 4,
            ranges: Vec::new(),
            nonfinite: 0,
            truncated: 0,
            skipped: 0,
        };
        let est = estimated_rel_mse(&acc).unwrap();
        let want = 1.0 / (7.0 / 3.0 + 0.0225) / 2.0;
        assert!((est - want).abs() < 1e-12, "{est} vs {want}");
    }
}
