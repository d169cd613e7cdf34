//! The TOML scene format (every key is documented in README.md).
//!
//! Parsing is two steps: serde maps the text onto `*Def` structs, which
//! rejects unknown keys and wrong types with toml's line/column message; then
//! `validate` checks values (finite, positive, in range, names resolve) and
//! builds the [`Scene`]. Errors name the file, the line of the table and the
//! dotted key.

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};
use serde::Deserialize;
use toml::Spanned;

use super::mesh::{self, Placement};
use super::texture::{Lookup, Wrap};
use super::{
    Camera, ConductorIndex, Crop, DirectionalLight, Distribution, Environment, Film, Filter, Fresnel, LightSampling,
    LightSelection, Material, MaterialKind, PointLight, RenderSettings, SamplerKind, Scene, Sphere, Texture,
};
use crate::error::{Error, Result};
use crate::gpu::GpuTriangle;

/// The embedded default scene: the seed's three spheres (figure 7).
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/fig7.toml");

/// A Mitsuba XML (`.xml`) or glTF (`.gltf`, `.glb`) scene translated into
/// caustica TOML ([`super::mitsuba`], [`super::gltf`]).
pub fn convert(path: &Path) -> Result<super::mitsuba::Converted> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("xml") => super::mitsuba::convert(path),
        Some("gltf" | "glb") => super::gltf::convert(path),
        _ => Err(Error::Parse {
            path: path.to_owned(),
            message: "converts Mitsuba XML (.xml) and glTF (.gltf, .glb) scenes".into(),
        }),
    }
}

/// Reads and validates a scene file: caustica TOML, a Mitsuba 3 XML scene
/// or a glTF 2.0 one (translated by [`convert`]).
pub fn load(path: &Path) -> Result<Scene> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    if matches!(ext.as_deref(), Some("xml" | "gltf" | "glb")) {
        let converted = convert(path)?;
        let mut scene = parse_in(
            &converted.toml,
            &format!("{} (as converted to TOML)", path.display()),
            path.parent().unwrap_or(Path::new(".")),
        )?;
        scene.warnings.splice(0..0, converted.warnings);
        return Ok(scene);
    }
    crate::limits::check_file(path)?;
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })?;
    parse_in(
        &text,
        &path.display().to_string(),
        path.parent().unwrap_or(Path::new(".")),
    )
}

/// Parses scene text; `origin` names the source in error messages; mesh
/// paths are relative to the current directory.
pub fn parse(text: &str, origin: &str) -> Result<Scene> {
    parse_in(text, origin, Path::new("."))
}

/// Parses scene text whose relative mesh paths start at `base`.
pub fn parse_in(text: &str, origin: &str, base: &Path) -> Result<Scene> {
    let def: SceneDef = toml::from_str(text).map_err(|e| Error::Parse {
        path: origin.into(),
        message: e.to_string().trim_end().replace('\n', "\n  "),
    })?;
    // Camera-relative coordinates: every position is stored relative to the
    // camera, subtracted in f64 before rounding to f32, so precision is
    // finest where the viewer is, wherever in the world the scene sits (a
    // scene moved by 1e5 renders like the same scene at the origin).
    let world_origin = DVec3::from(def.camera.get_ref().position);
    Validator {
        text,
        origin,
        base,
        world_origin,
    }
    .scene(def)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneDef {
    camera: Spanned<CameraDef>,
    #[serde(default)]
    film: Option<Spanned<FilmDef>>,
    #[serde(default)]
    render: Option<Spanned<RenderDef>>,
    #[serde(default)]
    material: Vec<Spanned<MaterialDef>>,
    #[serde(default)]
    sphere: Vec<Spanned<SphereDef>>,
    #[serde(default)]
    mesh: Vec<Spanned<MeshDef>>,
    #[serde(default)]
    light: Vec<Spanned<LightDef>>,
    #[serde(default)]
    environment: Option<Spanned<EnvironmentDef>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentDef {
    file: String,
    scale: Option<f32>,
    rotate: Option<[f32; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraDef {
    position: [f64; 3],
    look_at: [f64; 3],
    #[serde(default = "default_up")]
    up: [f32; 3],
    #[serde(default = "default_vfov")]
    vfov: f32,
    aperture: Option<f32>,
    focus_distance: Option<f32>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FilmDef {
    width: Option<u32>,
    height: Option<u32>,
    exposure: Option<f32>,
    gamma: Option<f32>,
    crop: Option<[u32; 4]>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RenderDef {
    spp: Option<u32>,
    max_bounces: Option<u32>,
    seed: Option<u32>,
    background: Option<[f32; 3]>,
    filter: Option<FilterName>,
    filter_sigma: Option<f32>,
    indirect: Option<bool>,
    shadows: Option<bool>,
    sampler: Option<SamplerName>,
    light_sampling: Option<LightSamplingName>,
    light_selection: Option<LightSelectionName>,
    adaptive: Option<bool>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum LightSelectionName {
    Auto,
    All,
    Importance,
    Power,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum LightSamplingName {
    Mis,
    Nee,
    Bsdf,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum SamplerName {
    Sobol,
    Independent,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum FilterName {
    Point,
    Box,
    Gaussian,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialDef {
    name: String,
    #[serde(rename = "type")]
    kind: MaterialName,
    albedo: Option<AlbedoDef>,
    albedo_scale: Option<[f32; 3]>,
    uv_transform: Option<[[f32; 3]; 2]>,
    texture_filter: Option<TextureFilterName>,
    texture_wrap: Option<TextureWrapName>,
    texture_linear: Option<bool>,
    ior: Option<f32>,
    exterior_ior: Option<f32>,
    fresnel: Option<FresnelName>,
    emission: Option<[f32; 3]>,
    two_sided: Option<bool>,
    one_sided: Option<bool>,
    alpha: Option<f32>,
    distribution: Option<DistributionName>,
    eta: Option<[f32; 3]>,
    k: Option<[f32; 3]>,
    energy_compensation: Option<bool>,
    thin: Option<bool>,
}

/// A material's albedo: a colour, an image file (PNG or JPEG, sRGB;
/// OpenEXR or Radiance HDR, linear), or a checkerboard of two colours.
#[derive(Deserialize)]
#[serde(untagged)]
enum AlbedoDef {
    Colour([f32; 3]),
    Texture(String),
    Checkerboard { checkerboard: [[f32; 3]; 2] },
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum TextureFilterName {
    Bilinear,
    Nearest,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum TextureWrapName {
    Repeat,
    Clamp,
    Mirror,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum MaterialName {
    Diffuse,
    Mirror,
    Glass,
    Conductor,
    Plastic,
}

impl MaterialName {
    const ALL: [MaterialName; 5] = [
        MaterialName::Diffuse,
        MaterialName::Mirror,
        MaterialName::Glass,
        MaterialName::Conductor,
        MaterialName::Plastic,
    ];

    /// Its `type` in the scene file.
    fn name(self) -> &'static str {
        match self {
            MaterialName::Diffuse => "diffuse",
            MaterialName::Mirror => "mirror",
            MaterialName::Glass => "glass",
            MaterialName::Conductor => "conductor",
            MaterialName::Plastic => "plastic",
        }
    }

    /// The material keys beyond name, type, albedo and emission it reads.
    fn keys(self) -> &'static [&'static str] {
        match self {
            MaterialName::Diffuse | MaterialName::Mirror => &["one_sided"],
            MaterialName::Glass => &["ior", "exterior_ior", "fresnel", "alpha", "distribution", "thin"],
            MaterialName::Conductor => &["eta", "k", "alpha", "distribution", "energy_compensation", "one_sided"],
            MaterialName::Plastic => &["ior", "exterior_ior", "alpha", "distribution", "one_sided"],
        }
    }
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum DistributionName {
    Ggx,
    Beckmann,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum FresnelName {
    Exact,
    Schlick,
    None,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SphereDef {
    center: [f64; 3],
    radius: f32,
    material: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshDef {
    file: Option<String>,
    shape: Option<mesh::Shape>,
    material: Option<String>,
    translate: Option<[f64; 3]>,
    scale: Option<Scale>,
    rotate: Option<[f32; 3]>,
    /// Object to world, rows (instead of translate, scale and rotate).
    matrix: Option<[[f64; 4]; 4]>,
    smooth: Option<bool>,
    flip_normals: Option<bool>,
    /// A glTF `file`'s mesh and primitive (`[mesh, primitive]`).
    gltf_primitive: Option<[u32; 2]>,
    /// A Mitsuba `serialized` file's shape (default 0).
    shape_index: Option<u32>,
    /// Texture v counted from the image's top (Mitsuba's reading of PLY
    /// and serialized uvs), not its bottom (OBJ's).
    flip_v: Option<bool>,
}

/// A file placed several times is instanced when that saves at least this
/// many bytes of triangles (1 MiB: 100 bunnies are, two cubes are not).
pub const INSTANCE_MIN_SAVED_BYTES: usize = 1 << 20;

/// The mesh files a scene's entries name, each read once: by index, its
/// path, contents and (once an entry uses them) its MTL slots' materials.
#[derive(Default)]
struct MeshFiles {
    paths: Vec<PathBuf>,
    /// Canonical paths, to tell two spellings of one file apart from two files.
    keys: Vec<PathBuf>,
    raws: Vec<std::rc::Rc<mesh::RawMesh>>,
    slots: Vec<Option<Vec<Option<u32>>>>,
    /// The glTF file last read from, for its primitives.
    gltf: super::gltf::LastOpened,
}

impl MeshFiles {
    /// The index of `path`'s contents, reading it if no entry has yet (a
    /// built-in `shape` is made, its path a name in angle brackets).
    fn read(&mut self, path: &Path, shape: Option<mesh::Shape>, part: Part, flip_v: bool) -> Result<usize> {
        let mut key = match shape {
            Some(_) => path.to_owned(),
            None => std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned()),
        };
        match part {
            Part::Gltf([m, p]) => key.as_mut_os_string().push(format!("#{m}/{p}")),
            Part::Serialized(i) => key.as_mut_os_string().push(format!("#{i}")),
            Part::Whole => {}
        }
        if flip_v {
            key.as_mut_os_string().push("#flip_v");
        }
        if let Some(i) = self.keys.iter().position(|k| *k == key) {
            return Ok(i);
        }
        let mut raw = match (shape, part) {
            (Some(shape), _) => shape.mesh(),
            (None, Part::Gltf([m, p])) => self.gltf.get(path)?.primitive(m, p)?,
            (None, Part::Serialized(i)) => mesh::read_serialized(path, i)?,
            (None, Part::Whole) => mesh::read(path)?,
        };
        if flip_v {
            for t in &mut raw.uvs {
                t.y = 1.0 - t.y;
            }
        }
        self.paths.push(path.to_owned());
        self.keys.push(key);
        self.raws.push(std::rc::Rc::new(raw));
        self.slots.push(None);
        Ok(self.raws.len() - 1)
    }
}

/// Which part of a mesh file an entry places.
#[derive(Clone, Copy)]
enum Part {
    /// The whole file (OBJ, PLY).
    Whole,
    /// A glTF file's `[mesh, primitive]`.
    Gltf([u32; 2]),
    /// A Mitsuba `serialized` file's shape.
    Serialized(u32),
}

/// One `[[mesh]]` entry, checked: its file (index into [`MeshFiles`]), its
/// placement and materials.
struct MeshEntry {
    file: usize,
    placement: Placement,
    /// Its `material`, which every face takes.
    fixed: Option<u32>,
    /// Without `material`: the scene material of each MTL slot.
    slots: Option<Vec<Option<u32>>>,
    /// The scene materials its faces use.
    materials: Vec<u32>,
    /// Whether one of them is textured (the mesh keeps its uvs).
    textured: bool,
}

/// Mesh scale: one factor or one per axis.
#[derive(Deserialize)]
#[serde(untagged)]
enum Scale {
    Uniform(f32),
    Axes([f32; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightDef {
    #[serde(rename = "type")]
    kind: LightName,
    /// Point and spot lights.
    position: Option<[f64; 3]>,
    power: Option<Power>,
    /// Radiant intensity (W/sr) instead of power.
    intensity: Option<Power>,
    /// Spot lights: the point the axis passes through, the cutoff and the
    /// beam width in degrees.
    look_at: Option<[f64; 3]>,
    cutoff: Option<f32>,
    beam_width: Option<f32>,
    /// Spot lights: "angle" (Mitsuba's) or "cosine" (glTF's).
    falloff: Option<FalloffName>,
    /// Directional lights: the way the light travels, and its irradiance
    /// (W/m²).
    direction: Option<[f32; 3]>,
    irradiance: Option<Power>,
}

#[derive(Deserialize, PartialEq, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum FalloffName {
    Angle,
    Cosine,
}

#[derive(Deserialize, PartialEq)]
#[serde(rename_all = "lowercase")]
enum LightName {
    Point,
    Spot,
    Directional,
}

/// One `[[light]]` entry, read.
enum ParsedLight {
    Point(PointLight),
    Directional(DirectionalLight),
}

/// Light power: one number for white light or one per channel.
#[derive(Deserialize)]
#[serde(untagged)]
enum Power {
    Gray(f32),
    Rgb([f32; 3]),
}

/// The textures a scene loads, each once, and the glTF file last read for
/// one of its images (so a file's images are one reading of it).
#[derive(Default)]
struct Textures {
    list: Vec<Texture>,
    gltf: super::gltf::LastOpened,
}

impl Textures {
    /// The index of the texture loaded from `path`, loading it once.
    fn index(&mut self, path: &Path) -> Result<u32> {
        self.index_with(path, Lookup::default())
    }

    /// The index of the texture loaded from `path` and read by `lookup`:
    /// the image is read once, its texels copied for each further lookup.
    fn index_with(&mut self, path: &Path, lookup: Lookup) -> Result<u32> {
        let found = |t: &Texture| t.source == path && t.lookup == lookup;
        if let Some(i) = self.list.iter().position(found) {
            return Ok(i as u32);
        }
        let mut texture = match self.list.iter().find(|t| t.source == path) {
            Some(t) => t.clone(),
            None => match Texture::gltf_image(path) {
                Some((file, image)) => Texture::from_gltf(path, self.gltf.get(&file)?.image(image)?),
                None => Texture::load(path)?,
            },
        };
        texture.lookup = lookup;
        self.list.push(texture);
        Ok((self.list.len() - 1) as u32)
    }

    /// The index of a checkerboard of `colours` read by `lookup`.
    fn checkerboard(&mut self, colours: [[f32; 3]; 2], lookup: Lookup) -> u32 {
        let texture = Texture::checkerboard(colours, lookup);
        let i = self.list.iter().position(|t| *t == texture).unwrap_or_else(|| {
            self.list.push(texture);
            self.list.len() - 1
        });
        i as u32
    }
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_vfov() -> f32 {
    60.0
}

/// Checks values and reports errors against the source text's lines.
struct Validator<'a> {
    text: &'a str,
    origin: &'a str,
    base: &'a Path,
    /// World position of the scene's origin (the camera position).
    world_origin: DVec3,
}

impl Validator<'_> {
    fn line_of<T>(&self, spanned: &Spanned<T>) -> usize {
        let start = spanned.span().start.min(self.text.len());
        self.text[..start].matches('\n').count() + 1
    }

    fn err<T>(&self, at: &Spanned<T>, key: String, message: String) -> Error {
        Error::Invalid {
            origin: self.origin.into(),
            line: Some(self.line_of(at)),
            key,
            message,
        }
    }

    fn scene(&self, def: SceneDef) -> Result<Scene> {
        let camera = self.camera(&def.camera)?;
        let film = match &def.film {
            Some(f) => self.film(f)?,
            None => self.film(&Spanned::new(0..0, FilmDef::default()))?,
        };
        let render = match &def.render {
            Some(r) => self.render(r)?,
            None => self.render(&Spanned::new(0..0, RenderDef::default()))?,
        };

        let mut materials = Vec::with_capacity(def.material.len());
        let mut textures = Textures::default();
        for (i, m) in def.material.iter().enumerate() {
            let material = self.material(i, m, &mut textures)?;
            if materials.iter().any(|other: &Material| other.name == material.name) {
                return Err(self.err(
                    m,
                    format!("material[{i}].name"),
                    format!("duplicate material name {:?}", material.name),
                ));
            }
            materials.push(material);
        }

        let spheres = def
            .sphere
            .iter()
            .enumerate()
            .map(|(i, s)| self.sphere(i, s, &materials))
            .collect::<Result<Vec<_>>>()?;
        let (mut lights, mut directional_lights) = (Vec::new(), Vec::new());
        for (i, l) in def.light.iter().enumerate() {
            match self.light(i, l)? {
                ParsedLight::Point(p) => lights.push(p),
                ParsedLight::Directional(d) => directional_lights.push(d),
            }
        }

        let mut warnings = Vec::new();
        let (meshes, instanced) = self.meshes(&def.mesh, &mut materials, &mut textures, &mut warnings)?;

        let environment = match &def.environment {
            Some(e) => Some(self.environment(e, &render)?),
            None => None,
        };

        Ok(Scene {
            camera,
            film,
            render,
            materials,
            spheres,
            meshes,
            instanced,
            textures: textures.list,
            lights,
            directional_lights,
            environment,
            warnings,
            origin: self.world_origin,
        })
    }

    fn environment(&self, e: &Spanned<EnvironmentDef>, render: &RenderSettings) -> Result<Environment> {
        let d = e.get_ref();
        let scale = d.scale.unwrap_or(1.0);
        if !scale.is_finite() || scale < 0.0 {
            return Err(self.err(
                e,
                "environment.scale".into(),
                format!("must be a finite number >= 0, got {scale}"),
            ));
        }
        if render.background != Vec3::ZERO {
            return Err(self.err(
                e,
                "environment".into(),
                "replaces render.background: give one of the two".into(),
            ));
        }
        let rotate = self.finite3(e, "environment.rotate", d.rotate.unwrap_or([0.0; 3]))?;
        Environment::load(&self.base.join(&d.file), scale, rotate)
    }

    fn finite3<T>(&self, at: &Spanned<T>, key: &str, v: [f32; 3]) -> Result<Vec3> {
        if v.iter().all(|c| c.is_finite()) {
            Ok(Vec3::from(v))
        } else {
            Err(self.err(at, key.into(), format!("components must be finite numbers, got {v:?}")))
        }
    }

    /// A world position, made relative to the camera (exact in f64, then
    /// rounded once to f32).
    fn point3<T>(&self, at: &Spanned<T>, key: &str, v: [f64; 3]) -> Result<Vec3> {
        let relative = DVec3::from(v) - self.world_origin;
        if v.iter().all(|c| c.is_finite()) && relative.as_vec3().is_finite() {
            Ok(relative.as_vec3())
        } else {
            Err(self.err(
                at,
                key.into(),
                format!("components must be finite numbers within f32 range (|x| < 3.4e38), got {v:?}"),
            ))
        }
    }

    fn non_negative3<T>(&self, at: &Spanned<T>, key: &str, v: [f32; 3]) -> Result<Vec3> {
        let v3 = self.finite3(at, key, v)?;
        if v3.min_element() < 0.0 {
            return Err(self.err(at, key.into(), format!("components must be >= 0, got {v:?}")));
        }
        Ok(v3)
    }

    /// A reflectance: finite, each component in [0, 1].
    fn reflectance3<T>(&self, at: &Spanned<T>, key: &str, v: [f32; 3]) -> Result<Vec3> {
        let v3 = self.non_negative3(at, key, v)?;
        if v3.max_element() > 1.0 {
            return Err(self.err(
                at,
                key.into(),
                format!("components must be in [0, 1] (energy conservation), got {v:?}"),
            ));
        }
        Ok(v3)
    }

    fn camera(&self, c: &Spanned<CameraDef>) -> Result<Camera> {
        let d = c.get_ref();
        let position = self.point3(c, "camera.position", d.position)?;
        let look_at = self.point3(c, "camera.look_at", d.look_at)?;
        let up = self.finite3(c, "camera.up", d.up)?;
        let view = look_at - position;
        if view.length() <= f32::MIN_POSITIVE || !view.length().is_finite() {
            return Err(self.err(c, "camera.look_at".into(), "must differ from camera.position".into()));
        }
        // Cross product of unit vectors below ~1e-6 means up is (numerically)
        // parallel to the view direction: the image would have no "up".
        if up.length() == 0.0 || view.normalize().cross(up.normalize()).length() < 1e-6 {
            return Err(self.err(
                c,
                "camera.up".into(),
                format!("{:?} is parallel to the view direction (or zero)", d.up),
            ));
        }
        if !(d.vfov > 0.0 && d.vfov < 180.0) {
            return Err(self.err(
                c,
                "camera.vfov".into(),
                format!("must be strictly between 0 and 180 degrees, got {}", d.vfov),
            ));
        }
        let aperture = d.aperture.unwrap_or(0.0);
        if !(aperture.is_finite() && aperture >= 0.0) {
            return Err(self.err(
                c,
                "camera.aperture".into(),
                format!("must be a finite lens radius >= 0 (0: pinhole), got {aperture}"),
            ));
        }
        let focus_distance = d.focus_distance.unwrap_or(view.length());
        if !(focus_distance.is_finite() && focus_distance > 0.0) {
            return Err(self.err(
                c,
                "camera.focus_distance".into(),
                format!("must be a finite distance > 0, got {focus_distance}"),
            ));
        }
        if d.focus_distance.is_some() && aperture == 0.0 {
            return Err(self.err(
                c,
                "camera.focus_distance".into(),
                "only applies to a thin lens (an aperture > 0)".into(),
            ));
        }
        Ok(Camera {
            position,
            look_at,
            up,
            vfov: d.vfov,
            aperture,
            focus_distance,
        })
    }

    fn film(&self, f: &Spanned<FilmDef>) -> Result<Film> {
        let d = f.get_ref();
        let width = d.width.unwrap_or(512);
        let height = d.height.unwrap_or(512);
        let exposure = d.exposure.unwrap_or(1.0);
        let gamma = d.gamma.unwrap_or(2.2);
        check_dimension(width).map_err(|m| self.err(f, "film.width".into(), m))?;
        check_dimension(height).map_err(|m| self.err(f, "film.height".into(), m))?;
        if !(exposure.is_finite() && exposure > 0.0) {
            return Err(self.err(
                f,
                "film.exposure".into(),
                format!("must be a finite number > 0, got {exposure}"),
            ));
        }
        if !(gamma.is_finite() && gamma > 0.0) {
            return Err(self.err(
                f,
                "film.gamma".into(),
                format!("must be a finite number > 0, got {gamma}"),
            ));
        }
        // A crop window [x, y, width, height] inside the film: the image
        // rendered.
        let (mut width, mut height, mut crop) = (width, height, None);
        if let Some([x, y, w, h]) = d.crop {
            let inside = w >= 1
                && h >= 1
                && u64::from(x) + u64::from(w) <= u64::from(width)
                && u64::from(y) + u64::from(h) <= u64::from(height);
            if !inside {
                return Err(self.err(
                    f,
                    "film.crop".into(),
                    format!(
                        "[x, y, width, height] = {:?} must be a non-empty window inside the {width}x{height} film",
                        [x, y, w, h]
                    ),
                ));
            }
            crop = Some(Crop {
                x,
                y,
                full_width: width,
                full_height: height,
            });
            (width, height) = (w, h);
        }
        Ok(Film {
            width,
            height,
            exposure,
            gamma,
            crop,
        })
    }

    fn render(&self, r: &Spanned<RenderDef>) -> Result<RenderSettings> {
        let d = r.get_ref();
        let spp = d.spp.unwrap_or(64);
        check_spp(spp).map_err(|m| self.err(r, "render.spp".into(), m))?;
        let background = self.non_negative3(r, "render.background", d.background.unwrap_or([0.0; 3]))?;
        let filter = match d.filter.unwrap_or(FilterName::Box) {
            FilterName::Point => Filter::Point,
            FilterName::Box => Filter::Box,
            FilterName::Gaussian => {
                let sigma = d.filter_sigma.unwrap_or(0.5);
                if !(sigma.is_finite() && sigma > 0.0) {
                    return Err(self.err(
                        r,
                        "render.filter_sigma".into(),
                        format!("must be a finite number > 0, got {sigma}"),
                    ));
                }
                Filter::Gaussian { sigma }
            }
        };
        if d.filter_sigma.is_some() && !matches!(filter, Filter::Gaussian { .. }) {
            return Err(self.err(
                r,
                "render.filter_sigma".into(),
                "only applies to filter = \"gaussian\"".into(),
            ));
        }
        Ok(RenderSettings {
            spp,
            max_bounces: d.max_bounces,
            seed: d.seed.unwrap_or(0),
            background,
            filter,
            indirect: d.indirect.unwrap_or(true),
            shadows: d.shadows.unwrap_or(true),
            sampler: match d.sampler {
                Some(SamplerName::Independent) => SamplerKind::Independent,
                Some(SamplerName::Sobol) | None => SamplerKind::Sobol,
            },
            light_sampling: match d.light_sampling {
                Some(LightSamplingName::Nee) => LightSampling::Nee,
                Some(LightSamplingName::Bsdf) => LightSampling::Bsdf,
                Some(LightSamplingName::Mis) | None => LightSampling::Mis,
            },
            light_selection: match d.light_selection {
                Some(LightSelectionName::All) => LightSelection::All,
                Some(LightSelectionName::Importance) => LightSelection::Importance,
                Some(LightSelectionName::Power) => LightSelection::Power,
                Some(LightSelectionName::Auto) | None => LightSelection::Auto,
            },
            adaptive: d.adaptive.unwrap_or(false),
        })
    }

    fn material(&self, i: usize, m: &Spanned<MaterialDef>, textures: &mut Textures) -> Result<Material> {
        let d = m.get_ref();
        let key = |k: &str| format!("material[{i}].{k}");
        if d.name.is_empty() {
            return Err(self.err(m, key("name"), "must not be empty".into()));
        }
        // Mitsuba's plastic defaults its diffuse_reflectance to 0.5.
        let default_albedo = match d.kind {
            MaterialName::Diffuse => [0.8; 3],
            MaterialName::Plastic => [0.5; 3],
            _ => [1.0; 3],
        };
        // How a texture is read: its uv map (finite), its filter (an
        // image's).
        let textured = matches!(d.albedo, Some(AlbedoDef::Texture(_) | AlbedoDef::Checkerboard { .. }));
        if !textured && d.uv_transform.is_some() {
            return Err(self.err(
                m,
                key("uv_transform"),
                "maps a texture's uvs: give albedo a texture too".into(),
            ));
        }
        for (name, given) in [
            ("texture_filter", d.texture_filter.is_some()),
            ("texture_wrap", d.texture_wrap.is_some()),
            ("texture_linear", d.texture_linear.is_some()),
        ] {
            if given && !matches!(d.albedo, Some(AlbedoDef::Texture(_))) {
                return Err(self.err(
                    m,
                    key(name),
                    "reads an image texture: give albedo = \"file.png\" too".into(),
                ));
            }
        }
        let mut lookup = Lookup {
            nearest: d.texture_filter == Some(TextureFilterName::Nearest),
            wrap: match d.texture_wrap {
                None | Some(TextureWrapName::Repeat) => Wrap::Repeat,
                Some(TextureWrapName::Clamp) => Wrap::Clamp,
                Some(TextureWrapName::Mirror) => Wrap::Mirror,
            },
            linear: d.texture_linear.unwrap_or(false),
            ..Lookup::default()
        };
        if let Some(rows) = d.uv_transform {
            for (r, row) in rows.iter().enumerate() {
                self.finite3(m, &key(&format!("uv_transform[{r}]")), *row)?;
            }
            lookup.uv_transform = rows;
        }
        // A texture's texels are multiplied by `albedo_scale` (glTF's
        // base-colour factor), 1 by default.
        let (albedo, texture) = match (&d.albedo, d.albedo_scale) {
            (Some(AlbedoDef::Texture(file)), scale) => (
                self.reflectance3(m, &key("albedo_scale"), scale.unwrap_or([1.0; 3]))?,
                Some(textures.index_with(&self.base.join(file), lookup)?),
            ),
            (Some(AlbedoDef::Checkerboard { checkerboard }), scale) => {
                for (c, colour) in checkerboard.iter().enumerate() {
                    self.reflectance3(m, &key(&format!("albedo.checkerboard[{c}]")), *colour)?;
                }
                (
                    self.reflectance3(m, &key("albedo_scale"), scale.unwrap_or([1.0; 3]))?,
                    Some(textures.checkerboard(*checkerboard, lookup)),
                )
            }
            (_, Some(_)) => {
                return Err(self.err(
                    m,
                    key("albedo_scale"),
                    "scales an albedo texture: give albedo = \"file.png\" too".into(),
                ))
            }
            (Some(AlbedoDef::Colour(c)), None) => (self.reflectance3(m, &key("albedo"), *c)?, None),
            (None, None) => (self.reflectance3(m, &key("albedo"), default_albedo)?, None),
        };
        // Each key only where its material kind reads it.
        let given = [
            ("ior", d.ior.is_some()),
            ("exterior_ior", d.exterior_ior.is_some()),
            ("fresnel", d.fresnel.is_some()),
            ("alpha", d.alpha.is_some()),
            ("distribution", d.distribution.is_some()),
            ("eta", d.eta.is_some()),
            ("k", d.k.is_some()),
            ("energy_compensation", d.energy_compensation.is_some()),
            ("one_sided", d.one_sided.is_some()),
            ("thin", d.thin.is_some()),
        ];
        for (name, is_given) in given {
            if is_given && !d.kind.keys().contains(&name) {
                let kinds: Vec<&str> = MaterialName::ALL
                    .iter()
                    .filter(|kind| kind.keys().contains(&name))
                    .map(|kind| kind.name())
                    .collect();
                return Err(self.err(
                    m,
                    key(name),
                    format!("only applies to type = \"{}\"", kinds.join("\" or \"")),
                ));
            }
        }
        let index = |name: &str, value: f32| {
            if value.is_finite() && value > 0.0 {
                Ok(value)
            } else {
                Err(self.err(m, key(name), format!("must be a finite number > 0, got {value}")))
            }
        };
        // GGX roughness: 0 is smooth; past 1 the microfacets are steeper than
        // any measured surface and the tables Mitsuba and we precompute lose
        // their accuracy, so the range is Mitsuba's practical one.
        let alpha = match d.alpha {
            None => 0.0,
            Some(a) if a.is_finite() && (0.0..=1.0).contains(&a) => a,
            Some(a) => return Err(self.err(m, key("alpha"), format!("must be in [0, 1] (GGX roughness), got {a}"))),
        };
        let kind = match d.kind {
            MaterialName::Diffuse => MaterialKind::Diffuse,
            MaterialName::Mirror => MaterialKind::Mirror,
            MaterialName::Glass => {
                let ior = index("ior", d.ior.unwrap_or(1.5))?;
                let exterior_ior = index("exterior_ior", d.exterior_ior.unwrap_or(1.0))?;
                let fresnel = match d.fresnel.unwrap_or(FresnelName::Exact) {
                    FresnelName::Exact => Fresnel::Exact,
                    FresnelName::Schlick => Fresnel::Schlick,
                    FresnelName::None => Fresnel::None,
                };
                if alpha > 0.0 && d.fresnel.is_some_and(|f| !matches!(f, FresnelName::Exact)) {
                    return Err(self.err(
                        m,
                        key("fresnel"),
                        "a rough glass (alpha > 0) uses the exact Fresnel equations".into(),
                    ));
                }
                let thin = d.thin.unwrap_or(false);
                if thin && alpha > 0.0 {
                    return Err(self.err(
                        m,
                        key("thin"),
                        "a thin sheet of glass is smooth (alpha = 0), as Mitsuba's thindielectric".into(),
                    ));
                }
                MaterialKind::Glass {
                    ior,
                    exterior_ior,
                    fresnel,
                    alpha,
                    thin,
                }
            }
            MaterialName::Conductor => {
                let index = match (d.eta, d.k) {
                    (None, None) => None,
                    (eta, k) => {
                        let eta = self.non_negative3(m, &key("eta"), eta.unwrap_or([1.0; 3]))?;
                        let k = self.non_negative3(m, &key("k"), k.unwrap_or([0.0; 3]))?;
                        // eta = k = 0 in a channel has no defined reflectance.
                        if (0..3).any(|c| eta[c] == 0.0 && k[c] == 0.0) {
                            return Err(self.err(m, key("eta"), "eta and k must not both be 0 in a channel".into()));
                        }
                        Some(ConductorIndex { eta, k })
                    }
                };
                let compensated = d.energy_compensation.unwrap_or(false);
                if compensated && alpha == 0.0 {
                    return Err(self.err(
                        m,
                        key("energy_compensation"),
                        "only applies to a rough conductor (alpha > 0): a smooth one loses no energy".into(),
                    ));
                }
                if compensated && d.distribution == Some(DistributionName::Beckmann) {
                    return Err(self.err(
                        m,
                        key("energy_compensation"),
                        "is tabulated for distribution = \"ggx\" only".into(),
                    ));
                }
                MaterialKind::Conductor {
                    index,
                    alpha,
                    compensated,
                }
            }
            MaterialName::Plastic => MaterialKind::Plastic {
                ior: index("ior", d.ior.unwrap_or(1.49))?,
                exterior_ior: index("exterior_ior", d.exterior_ior.unwrap_or(1.0))?,
                alpha,
            },
        };
        let emission = self.non_negative3(m, &key("emission"), d.emission.unwrap_or([0.0; 3]))?;
        if d.two_sided.is_some() && emission.max_element() <= 0.0 {
            return Err(self.err(
                m,
                key("two_sided"),
                "only applies to an emitting material (a non-zero emission)".into(),
            ));
        }
        Ok(Material {
            emission,
            two_sided: d.two_sided.unwrap_or(false),
            one_sided: d.one_sided.unwrap_or(false),
            texture,
            distribution: match d.distribution {
                Some(DistributionName::Beckmann) => Distribution::Beckmann,
                Some(DistributionName::Ggx) | None => Distribution::Ggx,
            },
            ..Material::new(d.name.clone(), kind, albedo)
        })
    }

    /// Loads, checks and places the `[[mesh]]` entries. Each file is read
    /// once; a file that several entries place with the same `smooth` is
    /// stored once in object space and drawn at each placement (instancing),
    /// except where a placement emits light (area lights are sampled in
    /// world space, so it is baked). Materials from an MTL file (for entries
    /// without `material`) are appended to `materials` once per file, as
    /// diffuse materials named `<file name>/<mtl name>`, their textures to
    /// `textures`.
    fn meshes(
        &self,
        defs: &[Spanned<MeshDef>],
        materials: &mut Vec<Material>,
        textures: &mut Textures,
        warnings: &mut Vec<String>,
    ) -> Result<(Vec<super::Mesh>, Vec<super::InstancedMesh>)> {
        let mut files = MeshFiles::default();
        let entries = defs
            .iter()
            .enumerate()
            .map(|(i, m)| self.mesh_entry(i, m, materials, textures, warnings, &mut files))
            .collect::<Result<Vec<_>>>()?;
        let emits = |e: &MeshEntry| e.materials.iter().any(|&m| materials[m as usize].emits());
        // Entries per (file, smooth, flip): the ones that share one object
        // mesh.
        let mut groups: Vec<((usize, bool, bool), Vec<usize>)> = Vec::new();
        for (k, e) in entries.iter().enumerate() {
            let key = (e.file, e.placement.smooth, e.placement.flip);
            match groups.iter_mut().find(|(g, _)| *g == key) {
                Some((_, members)) => members.push(k),
                None => groups.push((key, vec![k])),
            }
        }
        let mut meshes = Vec::new();
        let mut instanced = Vec::new();
        let mut is_instance = vec![false; entries.len()];
        for ((file, smooth, flip), members) in &groups {
            let shared: Vec<usize> = members.iter().copied().filter(|&k| !emits(&entries[k])).collect();
            let (path, raw) = (&files.paths[*file], &files.raws[*file]);
            // Small meshes placed a few times are stored placed: a
            // top-level BVH and a transform per ray cost more than the
            // copies (Mitsuba's Cornell box, its rectangles and cubes
            // instanced: 0.10 Msamples/s on lavapipe; baked: 0.157).
            let saved = raw.triangles.len() * shared.len().saturating_sub(1) * std::mem::size_of::<GpuTriangle>();
            if shared.len() < 2 || saved < INSTANCE_MIN_SAVED_BYTES {
                continue;
            }
            // Triangles keep their MTL materials when some instance uses
            // them; instances with a `material` override them.
            let slots = shared.iter().find_map(|&k| entries[k].slots.as_ref());
            let material_of = |slot: Option<usize>| slots.and_then(|s| slot.and_then(|slot| s[slot])).unwrap_or(0);
            let textured = shared.iter().any(|&k| entries[k].textured);
            let identity = Placement {
                smooth: *smooth,
                flip: *flip,
                ..Placement::identity()
            };
            let (mesh, dropped) = mesh::place(path, raw, &identity, material_of, textured)?;
            if dropped > 0 {
                warnings.push(format!("{}: dropped {dropped} zero-area triangles", path.display()));
            }
            let (lo, hi) = mesh
                .positions
                .iter()
                .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| {
                    (lo.min(p), hi.max(p))
                });
            let mut instances = Vec::with_capacity(shared.len());
            for &k in &shared {
                let to_world = entries[k].placement.matrix();
                // The box's corners bound every placed vertex.
                let overflows = (0..8).any(|c| {
                    let corner = Vec3::select(glam::BVec3::new(c & 1 != 0, c & 2 != 0, c & 4 != 0), hi, lo);
                    !to_world.transform_point3(corner).is_finite()
                });
                if overflows {
                    return Err(Error::Parse {
                        path: path.clone(),
                        message: format!("mesh[{k}]: a vertex overflows f32 once placed in the scene"),
                    });
                }
                instances.push(super::Instance {
                    to_world,
                    material: entries[k].fixed,
                });
                is_instance[k] = true;
            }
            instanced.push(super::InstancedMesh { mesh, instances });
        }
        for (k, e) in entries.iter().enumerate().filter(|&(k, _)| !is_instance[k]) {
            let (path, raw) = (&files.paths[e.file], &files.raws[e.file]);
            let slots = e.slots.as_ref();
            let fixed = e.fixed;
            let material_of = |slot: Option<usize>| {
                fixed.unwrap_or_else(|| slots.and_then(|s| slot.and_then(|slot| s[slot])).unwrap_or(0))
            };
            let (placed, dropped) =
                mesh::place(path, raw, &e.placement, material_of, e.textured).map_err(|e| match e {
                    Error::Parse { path, message } => Error::Parse {
                        path,
                        message: format!("mesh[{k}]: {message}"),
                    },
                    e => e,
                })?;
            if dropped > 0 {
                warnings.push(format!("{}: dropped {dropped} zero-area triangles", path.display()));
            }
            meshes.push(placed);
        }
        Ok((meshes, instanced))
    }

    /// Checks one `[[mesh]]` entry, reads its file (unless an earlier entry
    /// did) and resolves its materials.
    fn mesh_entry(
        &self,
        i: usize,
        m: &Spanned<MeshDef>,
        materials: &mut Vec<Material>,
        textures: &mut Textures,
        warnings: &mut Vec<String>,
        files: &mut MeshFiles,
    ) -> Result<MeshEntry> {
        let d = m.get_ref();
        let key = |k: &str| format!("mesh[{i}].{k}");
        let path: PathBuf = match (&d.file, d.shape) {
            (Some(file), None) => self.base.join(file),
            (None, Some(shape)) => PathBuf::from(format!("<{}>", format!("{shape:?}").to_lowercase())),
            _ => return Err(self.err(m, key("file"), "give either a `file` or a `shape`".into())),
        };
        let matrix = match d.matrix {
            None => None,
            Some(rows) => {
                if d.translate.is_some() || d.scale.is_some() || d.rotate.is_some() {
                    return Err(self.err(
                        m,
                        key("matrix"),
                        "replaces translate, scale and rotate: give one or the other".into(),
                    ));
                }
                let mut a = glam::DMat4::from_cols_array_2d(&rows).transpose();
                // World positions are kept relative to the camera (see point3).
                a.w_axis -= self.world_origin.extend(0.0);
                let f = a.as_mat4();
                let affine = rows[3] == [0.0, 0.0, 0.0, 1.0];
                if !f.is_finite() || !affine || f.determinant() == 0.0 || !f.determinant().is_finite() {
                    return Err(self.err(
                        m,
                        key("matrix"),
                        "must be four rows of four finite numbers, affine (last row 0 0 0 1) and invertible".into(),
                    ));
                }
                Some(f)
            }
        };
        let translate = self.point3(m, &key("translate"), d.translate.unwrap_or([0.0; 3]))?;
        let rotate = self.finite3(m, &key("rotate"), d.rotate.unwrap_or([0.0; 3]))?;
        let scale = match d.scale {
            None => [1.0; 3],
            Some(Scale::Uniform(s)) => [s; 3],
            Some(Scale::Axes(a)) => a,
        };
        let scale = self.finite3(m, &key("scale"), scale)?;
        if scale.min_element().abs() == 0.0 || scale.x * scale.y * scale.z == 0.0 {
            return Err(self.err(m, key("scale"), format!("must be non-zero, got {:?}", scale.to_array())));
        }
        let fixed = match &d.material {
            Some(name) => Some(
                materials
                    .iter()
                    .position(|x| &x.name == name)
                    .ok_or_else(|| self.err(m, key("material"), format!("no [[material]] named {name:?}")))?
                    as u32,
            ),
            None => None,
        };
        let is_gltf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
        if is_gltf != d.gltf_primitive.is_some() {
            return Err(self.err(
                m,
                key("gltf_primitive"),
                "a glTF file needs gltf_primitive = [mesh, primitive], and only a glTF file takes it".into(),
            ));
        }
        let is_serialized = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("serialized"));
        if d.shape_index.is_some() && !is_serialized {
            return Err(self.err(
                m,
                key("shape_index"),
                "only a Mitsuba .serialized file takes shape_index".into(),
            ));
        }
        let part = match (d.gltf_primitive, is_serialized) {
            (Some(p), _) => Part::Gltf(p),
            (None, true) => Part::Serialized(d.shape_index.unwrap_or(0)),
            (None, false) => Part::Whole,
        };
        let file = files.read(&path, d.shape, part, d.flip_v.unwrap_or(false))?;
        let raw = files.raws[file].clone();
        let mut textured = fixed.is_some_and(|f| materials[f as usize].texture.is_some());
        if let (None, Some(e)) = (fixed, &raw.library_error) {
            return Err(Error::Parse {
                path: path.clone(),
                message: format!("{e} (or set mesh[{i}].material in the scene)"),
            });
        }
        let mut slots = None;
        if fixed.is_none() {
            if raw.slots.iter().any(Option::is_none) {
                return Err(self.err(
                    m,
                    key("material"),
                    format!("{} has faces without a material: set one here", path.display()),
                ));
            }
            if files.slots[file].is_none() {
                files.slots[file] = Some(self.mtl_materials(&path, &raw, materials, textures, warnings)?);
            }
            slots = files.slots[file].clone();
        }
        let used: std::collections::BTreeSet<usize> = raw.slots.iter().flatten().copied().collect();
        let entry_materials: Vec<u32> = match (fixed, &slots) {
            (Some(f), _) => vec![f],
            (None, Some(s)) => used.iter().filter_map(|&slot| s[slot]).collect(),
            (None, None) => Vec::new(),
        };
        textured |= entry_materials.iter().any(|&m| materials[m as usize].texture.is_some());
        Ok(MeshEntry {
            file,
            placement: Placement {
                translate,
                scale,
                rotate,
                smooth: d.smooth.unwrap_or(false),
                matrix,
                // A built-in shape faces the way its normal transforms (as
                // Mitsuba's analytic shapes do), also when mirrored.
                flip: d.flip_normals.unwrap_or(false)
                    != (d.shape.is_some() && matrix.is_some_and(|m| m.determinant() < 0.0)),
            },
            fixed,
            slots,
            materials: entry_materials,
            textured,
        })
    }

    /// The scene materials of the MTL slots a mesh file uses (per slot;
    /// `None` for slots no face uses), appended to `materials`.
    fn mtl_materials(
        &self,
        path: &Path,
        raw: &mesh::RawMesh,
        materials: &mut Vec<Material>,
        textures: &mut Textures,
        warnings: &mut Vec<String>,
    ) -> Result<Vec<Option<u32>>> {
        let file_name = path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut slot_material = vec![None; raw.library.len()];
        let used: std::collections::BTreeSet<usize> = raw.slots.iter().flatten().copied().collect();
        for slot in used {
            let mtl = &raw.library[slot];
            if !mtl.diffuse.is_finite() || mtl.diffuse.min_element() < 0.0 {
                return Err(Error::Parse {
                    path: path.to_owned(),
                    message: format!(
                        "material {:?}: Kd must be finite and >= 0, got {:?}",
                        mtl.name,
                        mtl.diffuse.to_array()
                    ),
                });
            }
            if mtl.diffuse.max_element() > 1.0 {
                warnings.push(format!(
                    "{}: material {:?}: Kd {:?} clamped to 1",
                    path.display(),
                    mtl.name,
                    mtl.diffuse.to_array()
                ));
            }
            let texture = match &mtl.texture {
                Some(t) => Some(textures.index(t)?),
                None => None,
            };
            let emission = mtl.emission.unwrap_or(Vec3::ZERO);
            if !emission.is_finite() || emission.min_element() < 0.0 {
                return Err(Error::Parse {
                    path: path.to_owned(),
                    message: format!(
                        "material {:?}: Ke must be one or three finite numbers >= 0, got {:?}",
                        mtl.name,
                        emission.to_array()
                    ),
                });
            }
            // map_Kd replaces Kd (as Blender and tobj's users read it; the
            // texels are multiplied by the albedo, so it is 1 here).
            let albedo = if texture.is_some() {
                Vec3::ONE
            } else {
                mtl.diffuse.min(Vec3::ONE)
            };
            materials.push(Material {
                texture,
                emission,
                ..Material::new(format!("{file_name}/{}", mtl.name), MaterialKind::Diffuse, albedo)
            });
            slot_material[slot] = Some((materials.len() - 1) as u32);
        }
        Ok(slot_material)
    }

    fn sphere(&self, i: usize, s: &Spanned<SphereDef>, materials: &[Material]) -> Result<Sphere> {
        let d = s.get_ref();
        let center = self.point3(s, &format!("sphere[{i}].center"), d.center)?;
        if !(d.radius.is_finite() && d.radius > 0.0) {
            return Err(self.err(
                s,
                format!("sphere[{i}].radius"),
                format!("must be a finite number > 0, got {}", d.radius),
            ));
        }
        let material = materials.iter().position(|m| m.name == d.material).ok_or_else(|| {
            self.err(
                s,
                format!("sphere[{i}].material"),
                format!("no [[material]] named {:?}", d.material),
            )
        })?;
        Ok(Sphere {
            center,
            radius: d.radius,
            material: material as u32,
        })
    }

    fn light(&self, i: usize, l: &Spanned<LightDef>) -> Result<ParsedLight> {
        let d = l.get_ref();
        let key = |k: &str| format!("light[{i}].{k}");
        let rgb = |p: &Power| match *p {
            Power::Gray(p) => [p; 3],
            Power::Rgb(rgb) => rgb,
        };
        if d.kind == LightName::Directional {
            return self.directional_light(l, &key, rgb).map(ParsedLight::Directional);
        }
        if d.direction.is_some() || d.irradiance.is_some() {
            return Err(self.err(
                l,
                key(if d.direction.is_some() {
                    "direction"
                } else {
                    "irradiance"
                }),
                "direction and irradiance apply to type = \"directional\" (a spot light aims at look_at)".into(),
            ));
        }
        let position = d
            .position
            .ok_or_else(|| self.err(l, key("position"), "a point or spot light needs a position".into()))?;
        let position = self.point3(l, &key("position"), position)?;
        let power = match (&d.power, &d.intensity) {
            (Some(p), None) => self.non_negative3(l, &key("power"), rgb(p))?,
            (None, Some(i)) => self.non_negative3(l, &key("intensity"), rgb(i))? * (4.0 * std::f32::consts::PI),
            _ => return Err(self.err(l, key("power"), "give either power (W) or intensity (W/sr)".into())),
        };
        // A point light takes none of a spot's keys.
        let spot = if d.kind != LightName::Spot {
            if d.look_at.is_some() || d.cutoff.is_some() || d.beam_width.is_some() || d.falloff.is_some() {
                return Err(self.err(
                    l,
                    key("type"),
                    "look_at, cutoff, beam_width and falloff apply to type = \"spot\"".into(),
                ));
            }
            None
        } else {
            let at = d
                .look_at
                .ok_or_else(|| self.err(l, key("look_at"), "a spot light needs a point to aim at".into()))?;
            let target = self.point3(l, &key("look_at"), at)?;
            let direction = (target - position).normalize_or_zero();
            if direction == Vec3::ZERO {
                return Err(self.err(l, key("look_at"), "must differ from position".into()));
            }
            let cutoff = d.cutoff.unwrap_or(20.0);
            if !(cutoff.is_finite() && cutoff > 0.0 && cutoff <= 180.0) {
                return Err(self.err(l, key("cutoff"), format!("must be in (0, 180] degrees, got {cutoff}")));
            }
            let beam = d.beam_width.unwrap_or(0.75 * cutoff);
            if !(beam.is_finite() && beam > 0.0 && beam <= cutoff) {
                return Err(self.err(
                    l,
                    key("beam_width"),
                    format!("must be in (0, cutoff = {cutoff}] degrees, got {beam}"),
                ));
            }
            Some(super::Spot {
                direction,
                cutoff: cutoff.to_radians(),
                beam_width: beam.to_radians(),
                falloff: match d.falloff {
                    Some(FalloffName::Cosine) => super::SpotFalloff::Cosine,
                    Some(FalloffName::Angle) | None => super::SpotFalloff::Angle,
                },
            })
        };
        Ok(ParsedLight::Point(PointLight { position, power, spot }))
    }

    /// A `type = "directional"` light: `direction` (any length but zero)
    /// and `irradiance`, and none of a point light's keys.
    fn directional_light(
        &self,
        l: &Spanned<LightDef>,
        key: &dyn Fn(&str) -> String,
        rgb: impl Fn(&Power) -> [f32; 3],
    ) -> Result<DirectionalLight> {
        let d = l.get_ref();
        let stray = [
            ("position", d.position.is_some()),
            ("power", d.power.is_some()),
            ("intensity", d.intensity.is_some()),
            ("look_at", d.look_at.is_some()),
            ("cutoff", d.cutoff.is_some()),
            ("beam_width", d.beam_width.is_some()),
            ("falloff", d.falloff.is_some()),
        ];
        if let Some((k, _)) = stray.iter().find(|(_, given)| *given) {
            return Err(self.err(
                l,
                key(k),
                "a directional light has no position or power: give direction and irradiance (W/m²)".into(),
            ));
        }
        let direction = d.direction.ok_or_else(|| {
            self.err(
                l,
                key("direction"),
                "a directional light needs the direction its light travels".into(),
            )
        })?;
        let direction = self.finite3(l, &key("direction"), direction)?;
        // Normalised in f64: a tiny but nonzero vector is a valid direction.
        let unit = direction.as_dvec3().normalize_or_zero().as_vec3();
        if unit == Vec3::ZERO || !unit.is_finite() {
            return Err(self.err(l, key("direction"), "must not be the zero vector".into()));
        }
        let irradiance = d.irradiance.as_ref().ok_or_else(|| {
            self.err(
                l,
                key("irradiance"),
                "a directional light needs its irradiance (W/m²)".into(),
            )
        })?;
        let irradiance = self.non_negative3(l, &key("irradiance"), rgb(irradiance))?;
        Ok(DirectionalLight {
            direction: unit,
            irradiance,
        })
    }
}

/// Width or height: at least one pixel, at most [`Scene::MAX_DIMENSION`].
pub fn check_dimension(n: u32) -> std::result::Result<(), String> {
    if (1..=Scene::MAX_DIMENSION).contains(&n) {
        Ok(())
    } else {
        Err(format!("must be between 1 and {}, got {n}", Scene::MAX_DIMENSION))
    }
}

/// Samples per pixel: at least one.
pub fn check_spp(n: u32) -> std::result::Result<(), String> {
    if n >= 1 {
        Ok(())
    } else {
        Err("must be at least 1".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n";

    #[test]
    fn defaults_are_documented_values() {
        let s = parse(MINIMAL, "t").unwrap();
        assert_eq!(
            (s.film.width, s.film.height, s.film.exposure, s.film.gamma),
            (512, 512, 1.0, 2.2)
        );
        assert_eq!(s.render.spp, 64);
        assert_eq!(s.render.max_bounces, None);
        assert_eq!(s.render.filter, Filter::Box);
        assert!(s.render.indirect && s.render.shadows);
        assert_eq!(s.render.sampler, SamplerKind::Sobol);
        assert_eq!(s.camera.vfov, 60.0);
        assert_eq!(s.camera.up, Vec3::Y);
    }

    #[test]
    fn sampler_is_sobol_or_independent() {
        let ok = format!("{MINIMAL}[render]\nsampler = \"independent\"\n");
        assert_eq!(parse(&ok, "t").unwrap().render.sampler, SamplerKind::Independent);
        let bad = format!("{MINIMAL}[render]\nsampler = \"halton\"\n");
        let msg = parse(&bad, "t").unwrap_err().to_string();
        assert!(msg.contains("sampler") && msg.contains("t:"), "{msg}");
    }

    #[test]
    fn power_is_a_number_or_rgb_and_intensity_divides_by_4pi() {
        let text = format!("{MINIMAL}[[light]]\ntype = \"point\"\nposition = [1, 2, 3]\npower = 4\n[[light]]\ntype = \"point\"\nposition = [0, 0, 0]\npower = [1, 2, 3]\n");
        let s = parse(&text, "t").unwrap();
        assert_eq!(s.lights[0].power, Vec3::splat(4.0));
        assert_eq!(s.lights[1].power, Vec3::new(1.0, 2.0, 3.0));
        assert!((s.lights[0].intensity().x - 1.0 / std::f32::consts::PI).abs() < 1e-7);
    }

    #[test]
    fn glass_options_and_their_misuse() {
        let glass =
            format!("{MINIMAL}[[material]]\nname = \"g\"\ntype = \"glass\"\nior = 1.33\nfresnel = \"schlick\"\n");
        let s = parse(&glass, "t").unwrap();
        assert_eq!(
            s.materials[0].kind,
            MaterialKind::Glass {
                ior: 1.33,
                exterior_ior: 1.0,
                fresnel: Fresnel::Schlick,
                alpha: 0.0,
                thin: false
            }
        );
        assert_eq!(s.materials[0].albedo, Vec3::ONE);
        let bad = format!("{MINIMAL}[[material]]\nname = \"d\"\ntype = \"diffuse\"\nior = 1.5\n");
        let e = parse(&bad, "t").unwrap_err().to_string();
        assert!(e.contains("t:4: material[0].ior"), "{e}");
        let dup = format!(
            "{MINIMAL}[[material]]\nname = \"a\"\ntype = \"mirror\"\n[[material]]\nname = \"a\"\ntype = \"mirror\"\n"
        );
        assert!(parse(&dup, "t").unwrap_err().to_string().contains("duplicate"));
    }

    #[test]
    fn gaussian_sigma_only_with_gaussian() {
        let ok = format!("{MINIMAL}[render]\nfilter = \"gaussian\"\nfilter_sigma = 0.7\n");
        assert_eq!(parse(&ok, "t").unwrap().render.filter, Filter::Gaussian { sigma: 0.7 });
        let bad = format!("{MINIMAL}[render]\nfilter_sigma = 0.7\n");
        assert!(parse(&bad, "t")
            .unwrap_err()
            .to_string()
            .contains("render.filter_sigma"));
    }

    #[test]
    fn every_shipped_scene_parses() {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes"));
        let mut n = 0;
        let files = ["", "mitsuba", "gltf", "gltf/khronos"]
            .iter()
            .flat_map(|sub| std::fs::read_dir(dir.join(sub)).unwrap().map(|e| e.unwrap().path()));
        for path in files {
            if path
                .extension()
                .is_some_and(|e| e == "toml" || e == "xml" || e == "gltf" || e == "glb")
            {
                match load(&path) {
                    Ok(_) => {}
                    // The dragon meshes are fetched by the user, never
                    // committed (README): without them those scenes must
                    // fail cleanly, naming the missing file.
                    Err(Error::Read { path: missing, .. })
                        if missing
                            .file_name()
                            .is_some_and(|f| f.to_string_lossy().starts_with("dragon-")) => {}
                    Err(e) => panic!("{e}"),
                }
                n += 1;
            }
        }
        assert!(n >= 9);
        parse(DEFAULT_SCENE, "default").unwrap();
    }
}
