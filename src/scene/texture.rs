//! Diffuse textures (an OBJ's `map_Kd`), kept as 8-bit sRGB texels; the
//! shader decodes to linear and filters bilinearly with repeat wrapping.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// An RGBA8 image, rows from the top, each texel packed as r | g<<8 | b<<16 | a<<24.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub source: PathBuf,
    pub width: u32,
    pub height: u32,
    pub texels: Vec<u32>,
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
        })
    }
}
