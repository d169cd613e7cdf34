//! The environment light: an equirectangular HDR map (OpenEXR or Radiance
//! HDR) at infinity, with a scale and a rotation. How directions map to
//! texels, and how it is importance sampled, is documented where it is
//! evaluated: shaders/lib/environment.wgsl.

use std::path::{Path, PathBuf};

use glam::{Mat3, Vec3};

use crate::error::{Error, Result};

/// An environment map, linear RGB, rows from the top (θ = 0, +y, first).
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    pub source: PathBuf,
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
    /// Multiplies every texel.
    pub scale: f32,
    /// Map-to-world rotation (about x, then y, then z, as a mesh's).
    pub rotation: Mat3,
}

impl Environment {
    /// Loads `path` (EXR or HDR: float images; an 8-bit image holds no
    /// radiance and is refused) and checks every texel is finite and >= 0.
    pub fn load(path: &Path, scale: f32, rotate_degrees: Vec3) -> Result<Environment> {
        let parse = |message: String| Error::Parse {
            path: path.to_owned(),
            message,
        };
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        if ext != "exr" && ext != "hdr" {
            return Err(parse(
                "an environment map must be an OpenEXR (.exr) or Radiance HDR (.hdr) file of linear radiance".into(),
            ));
        }
        crate::limits::check_file(path)?;
        let img = image::open(path).map_err(|e| match e {
            image::ImageError::IoError(source) => Error::Read {
                path: path.to_owned(),
                source,
            },
            other => parse(format!("not a readable {} image: {other}", ext.to_uppercase())),
        })?;
        let rgb = img.into_rgb32f();
        let (width, height) = rgb.dimensions();
        if width < 1 || height < 2 {
            return Err(parse(format!(
                "an environment map needs at least 1x2 texels (its rows span the poles), got {width}x{height}"
            )));
        }
        let mut texels = Vec::with_capacity(width as usize * height as usize);
        for (i, p) in rgb.pixels().enumerate() {
            let v = Vec3::from(p.0);
            if !v.is_finite() || v.min_element() < 0.0 {
                return Err(parse(format!(
                    "texel ({}, {}) is {:?}: radiance must be finite and >= 0",
                    i as u32 % width,
                    i as u32 / width,
                    p.0
                )));
            }
            texels.push(v);
        }
        let r = rotate_degrees * (std::f32::consts::PI / 180.0);
        Ok(Environment {
            source: path.to_owned(),
            width,
            height,
            texels,
            scale,
            rotation: Mat3::from_rotation_z(r.z) * Mat3::from_rotation_y(r.y) * Mat3::from_rotation_x(r.x),
        })
    }

    /// The radiance from world direction `d` (unit), bilinear as the shader
    /// (the host twin, for tests).
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        let v = self.rotation.transpose() * d;
        let (w, h) = (self.width as f32, self.height as f32);
        let u = v.x.atan2(-v.z) / (2.0 * std::f32::consts::PI);
        let x = (u * w - 0.5).rem_euclid(w);
        let y = v.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI * (h - 1.0);
        let x0 = (x as u32).min(self.width - 1);
        let y0 = (y as u32).min(self.height - 2);
        let x1 = (x0 + 1) % self.width;
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let t = |x: u32, y: u32| self.texels[(y * self.width + x) as usize];
        let top = t(x0, y0).lerp(t(x1, y0), fx);
        let bottom = t(x0, y0 + 1).lerp(t(x1, y0 + 1), fx);
        top.lerp(bottom, fy) * self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A Radiance HDR map loads as an EXR does: the same texels to RGBE's
    /// precision (8-bit mantissas: 1%), and an 8-bit image is refused.
    #[test]
    fn hdr_and_exr_maps_load_alike() {
        let dir = std::env::temp_dir().join(format!("caustica-env-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut img = image::Rgb32FImage::new(6, 3);
        for (x, y, p) in img.enumerate_pixels_mut() {
            p.0 = [0.5 + x as f32, 2.0 * (y as f32 + 1.0), 1000.0];
        }
        let (exr, hdr, png) = (dir.join("m.exr"), dir.join("m.hdr"), dir.join("m.png"));
        let dynamic = image::DynamicImage::ImageRgb32F(img);
        dynamic.save(&exr).unwrap();
        dynamic.save(&hdr).unwrap();
        dynamic.to_rgb8().save(&png).unwrap();
        let a = Environment::load(&exr, 1.0, Vec3::ZERO).unwrap();
        let b = Environment::load(&hdr, 1.0, Vec3::ZERO).unwrap();
        assert_eq!((a.width, a.height, b.width, b.height), (6, 3, 6, 3));
        for (p, q) in a.texels.iter().zip(&b.texels) {
            assert!((*p - *q).abs().max_element() <= 0.01 * p.max_element(), "{p} vs {q}");
        }
        let e = Environment::load(&png, 1.0, Vec3::ZERO).unwrap_err().to_string();
        assert!(e.contains("m.png") && e.contains("OpenEXR"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
