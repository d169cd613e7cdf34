//! Film: the accumulated means turned into images. Linear radiance goes to
//! EXR unchanged; the display image applies exposure, clamps to [0, 1] and
//! encodes with gamma (the seed's Figure 3 step) before 8-bit quantisation.
//! Files are written to a temporary name beside the target and renamed into
//! place, so a failed write never leaves a partial image.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::gpu::GpuAccumRecord;

/// The raw accumulation read back from the device.
#[derive(Clone, Debug, PartialEq)]
pub struct Accumulation {
    pub width: u32,
    pub height: u32,
    /// Per pixel, the even-indexed samples' running mean and count.
    pub even: Vec<GpuAccumRecord>,
    /// Per pixel, the same over the odd-indexed samples: two independent
    /// half streams of the same estimate.
    pub odd: Vec<GpuAccumRecord>,
    /// Samples per pixel dispatched (the ranges' total).
    pub samples: u32,
    /// Which samples those are: one range for a render, several for a
    /// merge of parts ([`crate::state::merge`]).
    pub ranges: Vec<crate::state::SampleRange>,
    /// Non-finite samples dropped (summed over all pixels).
    pub nonfinite: u64,
    /// Samples the device's loop limit cut short, discarded and rendered
    /// again (summed over all pixels): costs time, not correctness.
    pub truncated: u64,
    /// Samples skipped because the loop limit cut them short even alone
    /// (missing from their pixels' counts).
    pub skipped: u64,
}

/// Linear radiance, row-major from the top-left, RGB per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f32; 3]>,
}

/// A half stream's mean (0 where it has no sample).
fn mean_of(r: &GpuAccumRecord) -> [f32; 3] {
    if r.count > 0 {
        r.mean
    } else {
        [0.0; 3]
    }
}

impl Accumulation {
    /// The per-pixel mean of the accepted samples (0 where none was): the
    /// two half means weighted by their counts, combined in f64 so that
    /// equal halves give back their value exactly.
    pub fn image(&self) -> Image {
        let pixels = self
            .even
            .iter()
            .zip(&self.odd)
            .map(|(e, o)| {
                let (ne, no) = (f64::from(e.count), f64::from(o.count));
                if ne + no == 0.0 {
                    return [0.0; 3];
                }
                [0, 1, 2].map(|c| ((ne * f64::from(e.mean[c]) + no * f64::from(o.mean[c])) / (ne + no)) as f32)
            })
            .collect();
        self.image_from(pixels)
    }

    /// Accepted samples of pixel `i`, both half streams.
    pub fn count(&self, i: usize) -> u64 {
        u64::from(self.even[i].count) + u64::from(self.odd[i].count)
    }

    /// The means of the even- and odd-indexed half streams: two independent
    /// estimates of the same image.
    pub fn half_images(&self) -> (Image, Image) {
        (
            self.image_from(self.even.iter().map(mean_of).collect()),
            self.image_from(self.odd.iter().map(mean_of).collect()),
        )
    }

    fn image_from(&self, pixels: Vec<[f32; 3]>) -> Image {
        Image {
            width: self.width,
            height: self.height,
            pixels,
        }
    }
}

/// An output format, chosen by file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB-ish display image: exposure, clamp, gamma.
    Png,
    /// 32-bit float linear radiance.
    Exr,
}

impl Format {
    /// The format for a path's extension (case-insensitive), or an error
    /// naming the path.
    pub fn from_path(path: &Path) -> Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("png") => Ok(Format::Png),
            Some("exr") => Ok(Format::Exr),
            _ => Err(Error::invalid(
                "command line",
                format!("-o {}", path.display()),
                "the output extension must be .png (display image) or .exr (linear radiance)",
            )),
        }
    }
}

impl Image {
    /// Radiance at pixel (x, y).
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[(y * self.width + x) as usize]
    }

    /// 8-bit display values: `round(255 · clamp(exposure·L, 0, 1)^(1/gamma))`.
    pub fn to_display(&self, exposure: f32, gamma: f32) -> Vec<u8> {
        let inv_gamma = 1.0 / gamma;
        self.pixels
            .iter()
            .flat_map(|p| p.map(|c| display_value(c, exposure, inv_gamma)))
            .collect()
    }

    /// Writes the image in the format the extension names.
    pub fn save(&self, path: &Path, exposure: f32, gamma: f32) -> Result<()> {
        match Format::from_path(path)? {
            Format::Png => {
                let rgb = image::RgbImage::from_raw(self.width, self.height, self.to_display(exposure, gamma))
                    .expect("display buffer matches image size");
                write_atomically(path, |tmp| rgb.save_with_format(tmp, image::ImageFormat::Png))
            }
            Format::Exr => {
                let data: Vec<f32> = self.pixels.iter().flatten().copied().collect();
                let rgb = image::Rgb32FImage::from_raw(self.width, self.height, data)
                    .expect("radiance buffer matches image size");
                write_atomically(path, |tmp| rgb.save_with_format(tmp, image::ImageFormat::OpenExr))
            }
        }
    }

    /// Reads a linear-radiance EXR (any renderer's, RGB or RGBA).
    pub fn load_exr(path: &Path) -> Result<Image> {
        let img = image::open(path).map_err(|e| Error::Parse {
            path: path.to_owned(),
            message: format!("not a readable EXR image: {e}"),
        })?;
        let rgb = img.to_rgb32f();
        Ok(Image {
            width: rgb.width(),
            height: rgb.height(),
            pixels: rgb.pixels().map(|p| p.0).collect(),
        })
    }
}

fn display_value(c: f32, exposure: f32, inv_gamma: f32) -> u8 {
    let v = (c * exposure).clamp(0.0, 1.0);
    // NaN fails clamp's ordering and would pass through: map it to black.
    if v.is_nan() {
        return 0;
    }
    (v.powf(inv_gamma) * 255.0).round() as u8
}

/// Writes to `path.<pid>.tmp` and renames over `path`: readers never see a
/// half-written file and a failure leaves nothing behind.
pub fn write_atomically<E: std::fmt::Display>(
    path: &Path,
    write: impl FnOnce(&Path) -> std::result::Result<(), E>,
) -> Result<()> {
    let file_name = path.file_name().ok_or_else(|| Error::Write {
        path: path.to_owned(),
        message: "not a file path".into(),
    })?;
    let mut tmp_name = file_name.to_owned();
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp: PathBuf = path.with_file_name(tmp_name);
    // The encoder picks the format from the extension of the path it is given;
    // we pass the format explicitly, so the .tmp suffix is harmless.
    let result = write(&tmp)
        .map_err(|e| e.to_string())
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| e.to_string()));
    result.map_err(|message| {
        let _ = std::fs::remove_file(&tmp);
        Error::Write {
            path: path.to_owned(),
            message,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one_pixel(c: f32) -> Image {
        Image {
            width: 1,
            height: 1,
            pixels: vec![[c, c * 0.5, -1.0]],
        }
    }

    #[test]
    fn display_is_exposure_clamp_gamma() {
        // 0.25 and 0.125 exposed by 2: 0.5^(1/2.2)·255 = 186.0, 0.25^(1/2.2)·255 = 135.8;
        // negatives clamp to 0.
        assert_eq!(one_pixel(0.25).to_display(2.0, 2.2), vec![186, 136, 0]);
        // Gamma 1 is linear; values past 1 clamp to 255.
        assert_eq!(one_pixel(3.0).to_display(1.0, 1.0), vec![255, 255, 0]);
        assert_eq!(display_value(f32::NAN, 1.0, 1.0), 0);
    }

    #[test]
    fn exr_round_trips_linear_radiance_exactly() {
        let dir = std::env::temp_dir().join(format!("caustica-film-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("tiny.exr");
        // Huge and tiny (subnormal-adjacent) values survive: EXR stores f32.
        let img = Image {
            width: 2,
            height: 1,
            pixels: vec![[1e-30, 2e10, 0.5], [3.0e38, 1.0, 0.0]],
        };
        img.save(&path, 1.0, 2.2).unwrap();
        assert_eq!(Image::load_exr(&path).unwrap(), img);
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(leftovers.len(), 1, "temporary file left: {leftovers:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
