//! Albedo textures (an OBJ's `map_Kd`, a material's image, Mitsuba's
//! `bitmap` and `checkerboard`): an image kept as 8-bit texels, sRGB or
//! linear (a float image's linear values stored sRGB-encoded), which the
//! shader decodes and filters bilinearly or to the
//! nearest texel, repeated, clamped or mirrored past its edges; or a
//! two-colour checkerboard evaluated exactly; either read through an
//! affine map of the uvs.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// An RGBA8 image, rows from the top, each texel packed as r | g<<8 | b<<16 | a<<24,
/// or a checkerboard (no texels), and how a material reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub source: PathBuf,
    pub width: u32,
    pub height: u32,
    pub texels: Vec<u32>,
    pub lookup: Lookup,
    /// A checkerboard's two linear colours (Mitsuba's `checkerboard`):
    /// `[0]` where the uvs' fractional parts are both below or both above
    /// one half (v counted from the image's top, as texel rows are), `[1]`
    /// elsewhere.
    pub checkerboard: Option<[[f32; 3]; 2]>,
    /// The file held linear floats (OpenEXR, Radiance HDR): its texels are
    /// those values clamped to [0, 1] and sRGB-encoded (8 bits where they
    /// keep the most precision), so the shader decodes them as sRGB
    /// whatever `lookup.linear` says (Mitsuba's `raw` changes nothing for
    /// a float bitmap either).
    pub from_float: bool,
}

/// How a texture is read: the uvs mapped by `uv_transform` first, then the
/// image filtered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lookup {
    /// Rows of the affine map (u, v) -> (row 0 · (u, v, 1), row 1 · (u, v, 1)),
    /// on the uvs as caustica keeps them (v up, an OBJ's convention);
    /// Mitsuba's `to_uv`.
    pub uv_transform: [[f32; 3]; 2],
    /// The nearest texel instead of bilinear filtering (Mitsuba's
    /// `filter_type = "nearest"`).
    pub nearest: bool,
    /// Beyond the image's edges (Mitsuba's `wrap_mode`).
    pub wrap: Wrap,
    /// The texels are linear values, not sRGB-encoded (Mitsuba's `raw`).
    pub linear: bool,
}

/// How an image continues past its edges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    /// The edge texels.
    Clamp,
    /// Reflected at every edge.
    Mirror,
}

impl Default for Lookup {
    fn default() -> Self {
        Lookup {
            uv_transform: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            nearest: false,
            wrap: Wrap::Repeat,
            linear: false,
        }
    }
}

impl Texture {
    /// For a name `file.glb#imageN` (or `.gltf`): the file and N.
    pub fn gltf_image(path: &Path) -> Option<(PathBuf, usize)> {
        let name = path.to_string_lossy();
        let (file, image) = name.rsplit_once("#image")?;
        let file = Path::new(file);
        let is_gltf = file
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
        let index = image.parse::<usize>().ok().filter(|_| is_gltf)?;
        Some((file.to_owned(), index))
    }

    /// A glTF image as read by `gltf::read_image` / `Opened::image`, named
    /// `source`.
    pub fn from_gltf(source: &Path, (width, height, texels): (u32, u32, Vec<[u8; 4]>)) -> Texture {
        Texture {
            source: source.to_owned(),
            width,
            height,
            texels: texels.into_iter().map(u32::from_le_bytes).collect(),
            lookup: Lookup::default(),
            checkerboard: None,
            from_float: false,
        }
    }

    /// A checkerboard of `colours` (see [`Texture::checkerboard`]), named
    /// by its colours.
    pub fn checkerboard(colours: [[f32; 3]; 2], lookup: Lookup) -> Texture {
        Texture {
            source: PathBuf::from(format!("checkerboard {colours:?}")),
            width: 0,
            height: 0,
            texels: Vec::new(),
            lookup,
            checkerboard: Some(colours),
            from_float: false,
        }
    }

    /// Loads any image the image crate reads (PNG, JPEG, OpenEXR, Radiance
    /// HDR: see [`Texture::from_float`]), or, named `file.glb#imageN` (or
    /// `.gltf`), image N of a glTF file.
    pub fn load(path: &Path) -> Result<Texture> {
        if let Some((file, index)) = Texture::gltf_image(path) {
            return Ok(Texture::from_gltf(path, super::gltf::read_image(&file, index)?));
        }
        let img = image::open(path).map_err(|e| match e {
            image::ImageError::IoError(source) => Error::Read {
                path: path.to_owned(),
                source,
            },
            other => Error::Parse {
                path: path.to_owned(),
                message: format!("not a readable texture image: {other}"),
            },
        })?;
        let from_float = matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
        let (width, height) = (img.width(), img.height());
        let texels = if from_float {
            let unit = |v: f32| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
            let byte = |v: f32| (255.0 * v + 0.5) as u8;
            img.to_rgba32f()
                .pixels()
                .map(|p| {
                    let [r, g, b, a] = p.0;
                    let c = [r, g, b].map(|v| byte(srgb_encode(unit(v))));
                    u32::from_le_bytes([c[0], c[1], c[2], byte(unit(a))])
                })
                .collect()
        } else {
            img.to_rgba8().pixels().map(|p| u32::from_le_bytes(p.0)).collect()
        };
        Ok(Texture {
            source: path.to_owned(),
            width,
            height,
            texels,
            lookup: Lookup::default(),
            checkerboard: None,
            from_float,
        })
    }
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value in [0, 1];
/// the shader's `srgb_to_linear` (texture.wgsl) inverts it.
fn srgb_encode(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}
