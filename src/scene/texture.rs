//! Albedo textures (an OBJ's `map_Kd`, a material's image, Mitsuba's
//! `bitmap` and `checkerboard`): an image kept as 8-bit texels, sRGB or
//! linear, which the shader decodes and filters bilinearly or to the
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
        }
    }

    /// Loads any image the image crate reads (PNG, JPEG), or, named
    /// `file.glb#imageN` (or `.gltf`), image N of a glTF file.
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
        let rgba = img.to_rgba8();
        Ok(Texture {
            source: path.to_owned(),
            width: rgba.width(),
            height: rgba.height(),
            texels: rgba.pixels().map(|p| u32::from_le_bytes(p.0)).collect(),
            lookup: Lookup::default(),
            checkerboard: None,
        })
    }
}
