//! Adaptive sampling: where the film's error is, its samples go.
//!
//! The film is cut into tiles of 8x8 pixels, the trace kernel's workgroup
//! (so the eight lanes of a SIMD group share one count and none idles
//! while another renders). At every doubling of the samples per pixel from
//! [`FIRST_UPDATE`] on, each tile's share is set from the film read back:
//! for a tile t with mean estimated squared relative error q_t (the
//! reference-free per-pixel terms of [`crate::metrics::pixel_rel_errors`],
//! from the two half streams) at n_t samples per pixel, one sample's
//! relative variance is v_t = q_t·n_t, and the mean relMSE over the film,
//! Σ v_t/N_t, is least for a fixed total when N_t ∝ √v_t (the Lagrange
//! condition; Neyman's allocation of stratified sampling, 1934, used for
//! pixels since Mitchell, "Generating Antialiased Images at Low Sampling
//! Densities", SIGGRAPH 1987). So share_t ∝ √v_t, scaled to mean 1 over
//! the film's pixels and kept within [[`RATE_MIN`], [`RATE_MAX`]].
//!
//! Each tile then renders at a rate of its own until the next doubling,
//! chosen so that it ends that round at its share times the film's mean
//! count ([`Schedule::next_round`]): a tile behind its share catches up
//! over the round, not in one dispatch, so every dispatch adds k samples
//! per pixel on average and the pacer's sizing holds. `spp` counts the
//! film's mean.
//!
//! Measured before building it (32-40 renders of 32 spp each, per-pixel
//! variances, the allocation from half of them scored on the other half):
//! 8x8 tiles lower the relMSE at equal samples 1.32x on the point-lit
//! Cornell box, 1.20x on the bunny room (fig10), 1.23x on the dragon room;
//! single pixels 1.38 / 1.19 / 1.23, no better for their noisier
//! estimates. A tile's share rests on 64 pixels' samples, so it hardly
//! depends on any one pixel's: the bias of stopping on an estimate (a pixel
//! that has not yet met its fireflies looks converged) is that much weaker
//! than per pixel, and [`RATE_MIN`] keeps every tile sampling.
//! tests/adaptive.rs checks the image against uniform sampling's.

use crate::film::Accumulation;
use crate::gpu::constants::{WORKGROUP_X, WORKGROUP_Y};

/// Shares are first set at this many samples per pixel (the film's mean),
/// then at every doubling.
pub const FIRST_UPDATE: u32 = 8;
/// No tile renders slower than this fraction of the mean rate: a floor
/// against estimates that read low (a tile whose fireflies have not yet
/// shown) and the bias stopping on them would bring.
pub const RATE_MIN: f32 = 0.125;
/// Nor faster than this multiple (a tile of one bright caustic would else
/// take every sample).
pub const RATE_MAX: f32 = 8.0;

/// Tiles of a `width` x `height` film: (across, down).
pub fn tiles(width: u32, height: u32) -> (u32, u32) {
    (width.div_ceil(WORKGROUP_X), height.div_ceil(WORKGROUP_Y))
}

/// Each tile's share of the samples (rows of tiles) from the film so far:
/// ∝ √(q_t·n_t), mean 1 over pixels, within [RATE_MIN, RATE_MAX]. All
/// ones while the film is below 2 samples per pixel or holds no error at
/// all.
pub fn tile_shares(acc: &Accumulation) -> Vec<f32> {
    let (tx, ty) = tiles(acc.width, acc.height);
    let ones = vec![1.0; (tx * ty) as usize];
    let Some(errors) = crate::metrics::pixel_rel_errors(acc) else {
        return ones;
    };
    // Per tile: summed error, summed count.
    let mut sums = vec![(0.0f64, 0.0f64); ones.len()];
    for (i, e) in errors.iter().enumerate() {
        let (x, y) = (i as u32 % acc.width, i as u32 / acc.width);
        let s = &mut sums[((y / WORKGROUP_Y) * tx + x / WORKGROUP_X) as usize];
        s.0 += e;
        s.1 += f64::from(acc.even[i].count + acc.odd[i].count);
    }
    let weights = tile_pixels(acc.width, acc.height);
    let raw: Vec<f64> = sums
        .iter()
        .zip(&weights)
        .map(|(&(e, n), &p)| ((e / p) * (n / p)).max(0.0).sqrt())
        .collect();
    match normalise(&raw, &weights) {
        Some(rates) => rates.into_iter().map(|r| r as f32).collect(),
        None => ones,
    }
}

/// Pixels per tile (edge tiles hold fewer), rows of tiles.
fn tile_pixels(width: u32, height: u32) -> Vec<f64> {
    let (tx, ty) = tiles(width, height);
    (0..ty)
        .flat_map(|y| {
            (0..tx).map(move |x| {
                let w = (width - x * WORKGROUP_X).min(WORKGROUP_X);
                let h = (height - y * WORKGROUP_Y).min(WORKGROUP_Y);
                f64::from(w * h)
            })
        })
        .collect()
}

/// Where each tile's samples end as the film's mean count (the clock)
/// goes on: tile t's samples end at rate_t·clock + offset_t, as the
/// kernel computes it from `tile_rates` (pairs of f32, rows of tiles).
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    pub width: u32,
    pub height: u32,
    /// (rate, offset) per tile.
    pub tiles: Vec<[f32; 2]>,
}

impl Schedule {
    /// Every tile at the clock itself: uniform sampling.
    pub fn uniform(width: u32, height: u32) -> Self {
        let (tx, ty) = tiles(width, height);
        Schedule {
            width,
            height,
            tiles: vec![[1.0, 0.0]; (tx * ty) as usize],
        }
    }

    /// Tile t's end at `clock` (the kernel's arithmetic; a fused
    /// multiply-add there may differ by one sample, which only moves
    /// where a tile waits).
    pub fn end(&self, t: usize, clock: u32) -> u32 {
        let [rate, offset] = self.tiles[t];
        (clock as f32 * rate + offset).max(0.0) as u32
    }

    /// The round from clock `now` to `until`: each tile's rate so it ends
    /// the round at `shares` times `until` from where it stands, the
    /// rates then kept at mean 1 over pixels within [RATE_MIN, RATE_MAX]
    /// (so a tile already past its share still samples at the floor).
    pub fn next_round(&self, shares: &[f32], now: u32, until: u32) -> Schedule {
        let span = f64::from(until.saturating_sub(now).max(1));
        let starts: Vec<u32> = (0..self.tiles.len()).map(|t| self.end(t, now)).collect();
        let raw: Vec<f64> = shares
            .iter()
            .zip(&starts)
            .map(|(&share, &start)| ((f64::from(share) * f64::from(until) - f64::from(start)) / span).max(0.0))
            .collect();
        let rates = normalise(&raw, &tile_pixels(self.width, self.height)).unwrap_or_else(|| vec![1.0; raw.len()]);
        let tiles = rates
            .iter()
            .zip(&starts)
            .map(|(&rate, &start)| [rate as f32, (f64::from(start) - f64::from(now) * rate) as f32])
            .collect();
        Schedule {
            width: self.width,
            height: self.height,
            tiles,
        }
    }

    /// The largest rate: a dispatch of k adds at most about k times it to
    /// a pixel.
    pub fn max_rate(&self) -> f32 {
        self.tiles.iter().map(|t| t[0]).fold(1.0, f32::max)
    }
}

/// `raw` scaled to weighted mean 1 with every value in [RATE_MIN,
/// RATE_MAX]: clamped values are fixed and the rest rescaled until none
/// moves (at most one round per tile, usually two or three). `None` when
/// all are 0 or not finite.
fn normalise(raw: &[f64], weights: &[f64]) -> Option<Vec<f64>> {
    let total: f64 = weights.iter().sum();
    let mass: f64 = raw.iter().zip(weights).map(|(r, w)| r * w).sum();
    if !(mass.is_finite() && mass > 0.0) {
        return None;
    }
    let (lo, hi) = (f64::from(RATE_MIN), f64::from(RATE_MAX));
    let mut rates: Vec<f64> = raw.iter().map(|r| r * total / mass).collect();
    for _ in 0..raw.len() {
        // Scale the unclamped ones so the whole comes to `total`.
        let clamped = |r: f64| r <= lo || r >= hi;
        let fixed: f64 = rates
            .iter()
            .zip(weights)
            .filter(|(r, _)| clamped(**r))
            .map(|(r, w)| r.clamp(lo, hi) * w)
            .sum();
        let free: f64 = rates
            .iter()
            .zip(weights)
            .filter(|(r, _)| !clamped(**r))
            .map(|(r, w)| r * w)
            .sum();
        let scale = if free > 0.0 { (total - fixed) / free } else { 1.0 };
        let mut moved = false;
        for r in &mut rates {
            let new = if clamped(*r) {
                r.clamp(lo, hi)
            } else {
                (*r * scale).clamp(lo, hi)
            };
            moved |= (new - *r).abs() > 1e-12 * new.max(1.0);
            *r = new;
        }
        if !moved {
            break;
        }
    }
    Some(rates)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::GpuAccumRecord;

    /// The weighted mean is 1, ratios between unclamped tiles are kept,
    /// and the clamps hold.
    #[test]
    fn rates_keep_their_ratios_and_mean_one() {
        let r = normalise(&[1.0, 2.0, 4.0], &[1.0, 1.0, 1.0]).unwrap();
        assert!((r.iter().sum::<f64>() - 3.0).abs() < 1e-12, "{r:?}");
        assert!(
            (r[1] / r[0] - 2.0).abs() < 1e-12 && (r[2] / r[1] - 2.0).abs() < 1e-12,
            "{r:?}"
        );
        // One tile of all the error, 99 without: those held at the floor,
        // the one at the cap, and the mean then below 1 (nothing can take
        // the rest).
        let mut raw = vec![0.0; 100];
        raw[0] = 1.0;
        let r = normalise(&raw, &[1.0; 100]).unwrap();
        assert_eq!(r[0], f64::from(RATE_MAX));
        assert!(r[1..].iter().all(|&x| x == f64::from(RATE_MIN)), "{r:?}");
        // Half the tiles at 0: they get the floor, the other half the rest
        // (2 − 1/8 each), weights counted (an edge tile of fewer pixels).
        let r = normalise(&[0.0, 0.0, 3.0, 3.0], &[64.0, 32.0, 64.0, 32.0]).unwrap();
        let want = 2.0 - f64::from(RATE_MIN);
        assert!((r[2] - want).abs() < 1e-12 && (r[3] - want).abs() < 1e-12, "{r:?}");
        assert_eq!(normalise(&[0.0, 0.0], &[1.0, 1.0]), None);
    }

    fn record(v: f32, count: u32) -> GpuAccumRecord {
        GpuAccumRecord { mean: [v; 3], count }
    }

    /// A 16x8 film, two tiles: the left one's halves agree (no error), the
    /// right one's differ: the right tile takes what the floor leaves.
    #[test]
    fn the_noisy_tile_gets_the_samples() {
        let (w, h) = (16u32, 8u32);
        let mut even = Vec::new();
        let mut odd = Vec::new();
        for i in 0..w * h {
            let noisy = i % w >= 8;
            even.push(record(1.0, 4));
            odd.push(record(if noisy { 1.0 + 0.2 * ((i % 3) as f32) } else { 1.0 }, 4));
        }
        let acc = Accumulation {
            width: w,
            height: h,
            even,
            odd,
            samples: 8,
            ranges: Vec::new(),
            nonfinite: 0,
            truncated: 0,
            skipped: 0,
        };
        let r = tile_shares(&acc);
        assert_eq!(r, vec![RATE_MIN, 2.0 - RATE_MIN]);
        // Below two samples per pixel: no estimate, all ones.
        let one = Accumulation { samples: 1, ..acc };
        assert_eq!(tile_shares(&one), vec![1.0, 1.0]);
    }

    /// A round spreads each tile's catch-up over its span: from 8 uniform
    /// samples, shares 1/2 and 3/2 at 16 make rates 0 (raised to the floor)
    /// and 2 (lowered so the mean stays 1); the ends follow them from 8.
    #[test]
    fn a_round_ends_near_the_shares() {
        let s = Schedule::uniform(16, 8);
        assert_eq!((s.end(0, 8), s.end(1, 8)), (8, 8));
        let next = s.next_round(&[0.5, 1.5], 8, 16);
        let (lo, hi) = (f64::from(RATE_MIN), 2.0 - f64::from(RATE_MIN));
        assert!((f64::from(next.tiles[0][0]) - lo).abs() < 1e-6, "{next:?}");
        assert!((f64::from(next.tiles[1][0]) - hi).abs() < 1e-6, "{next:?}");
        assert_eq!((next.end(0, 8), next.end(1, 8)), (8, 8));
        assert_eq!((next.end(0, 16), next.end(1, 16)), (9, 23));
        assert!((next.max_rate() - 1.875).abs() < 1e-6);
    }
}
