//! The scene model: what is rendered, in plain glam types, independent of the
//! file format it came from and of the GPU layout it is flattened into.
//!
//! Units and conventions (chosen to match Mitsuba 3 so images can be compared):
//! right-handed world space (stored relative to the camera: [`Scene::origin`]),
//! the camera looks from `position` towards `look_at`,
//! image row 0 is the top; radiance in W·sr⁻¹·m⁻² per RGB channel; point lights
//! are given by their power P in watts, radiant intensity P/(4π).

pub mod camera;
pub mod environment;
pub mod file;
pub mod gltf;
pub mod material;
pub mod mesh;
pub mod mitsuba;
pub mod texture;

use glam::{DVec3, Vec3};

pub use camera::{Camera, CameraBasis};
pub use environment::Environment;
pub use file::{load, parse, parse_in, DEFAULT_SCENE};
pub use material::{ConductorIndex, Distribution, Fresnel, Material, MaterialKind};
pub use mesh::{Instance, InstancedMesh, Mesh};
pub use texture::Texture;

/// Everything needed to render one image.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub film: Film,
    pub render: RenderSettings,
    pub materials: Vec<Material>,
    pub spheres: Vec<Sphere>,
    /// Triangle meshes, already in world space.
    pub meshes: Vec<Mesh>,
    /// Mesh files placed by several `[[mesh]]` entries: each stored once in
    /// object space, with its placements (none emits light: an emitting
    /// placement is baked into `meshes`, where area lights are sampled).
    pub instanced: Vec<InstancedMesh>,
    /// Textures that materials refer to by index.
    pub textures: Vec<Texture>,
    pub lights: Vec<PointLight>,
    pub directional_lights: Vec<DirectionalLight>,
    /// The environment map lighting the scene from infinity (replaces
    /// `render.background`).
    pub environment: Option<Environment>,
    /// Things the loader fixed or dropped (e.g. degenerate triangles), for
    /// the user to read; the scene is still valid.
    pub warnings: Vec<String>,
    /// Where this scene's coordinate origin lies in the file's world space.
    /// The loader stores every position relative to the camera (subtracted
    /// in f64, then rounded to f32), so f32 precision is finest near the
    /// viewer wherever the scene sits: world = `origin` + stored position.
    pub origin: DVec3,
}

/// Output image size and display transform.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// The image rendered, in pixels: the crop window's size when cropped.
    pub width: u32,
    pub height: u32,
    /// Linear multiplier applied to radiance before gamma (display only).
    pub exposure: f32,
    /// Display gamma: `display = clamp(exposure * L, 0, 1)^(1/gamma)`.
    pub gamma: f32,
    /// Only a window of a larger film is rendered (Mitsuba's `crop_*`).
    pub crop: Option<Crop>,
}

/// A film's crop window: the rendered image is the `width` x `height`
/// pixels from (x, y) (from the top left) of a film of `full_width` x
/// `full_height`, which sets the camera's aspect.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Crop {
    pub x: u32,
    pub y: u32,
    pub full_width: u32,
    pub full_height: u32,
}

/// How the image is sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Samples per pixel to accumulate.
    pub spp: u32,
    /// Maximum number of surface interactions on a path; `None` is unbounded
    /// (Russian roulette ends paths). Mitsuba's `max_depth` is this plus one.
    pub max_bounces: Option<u32>,
    /// Seed of the per-pixel random streams; same seed, same image (to the
    /// f32 rounding of merging dispatches, whose sizes follow timing).
    pub seed: u32,
    /// Uniform radiance of everything a ray escapes to.
    pub background: Vec3,
    /// Pixel reconstruction filter, importance sampled per sample.
    pub filter: Filter,
    /// `false`: diffuse surfaces end the path after direct lighting (the
    /// seed's Whitted-style figures 1-6); `true`: full path tracing.
    pub indirect: bool,
    /// `false` disables shadow rays (the seed's figure 1).
    pub shadows: bool,
    /// Where each sample's random numbers come from.
    pub sampler: SamplerKind,
    /// How paths find area lights.
    pub light_sampling: LightSampling,
    /// Which delta lights a path's vertex sends shadow rays to.
    pub light_selection: LightSelection,
    /// Adaptive sampling (`[render] adaptive`, `--adaptive`): each 8x8
    /// tile of the film renders at a rate of its own, set from its
    /// estimated error (src/adaptive.rs); `spp` is then the mean over the
    /// film.
    pub adaptive: bool,
}

/// How paths find area lights (`[render] light_sampling`). All three
/// converge to the same image; MIS has the least noise in general.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightSampling {
    /// Next-event estimation and BSDF sampling, combined by Veach's power
    /// heuristic (Veach & Guibas, "Optimally Combining Sampling Techniques
    /// for Monte Carlo Rendering", SIGGRAPH 1995).
    #[default]
    Mis,
    /// Next-event estimation alone: emitters hit by BSDF-sampled rays count
    /// only after a specular bounce (or seen by the camera).
    Nee,
    /// BSDF sampling alone: no shadow rays to area lights.
    Bsdf,
}

/// Which of the point, spot and directional lights each path vertex sends
/// a shadow ray to (`[render] light_selection`, `--light-selection`). All
/// converge to the same image: summing every light costs a shadow ray per
/// light, picking one costs one shadow ray however many lights there are
/// (and lets it share the next ray's BVH walk, bvh.wgsl's `traverse_pair`)
/// for the noise of the pick (light.wgsl's `point_lights`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum LightSelection {
    /// `importance` for scenes of more than [`LightSelection::AUTO_ALL_MAX`]
    /// delta lights, else `all` (measured: BENCHMARKS.md, issue 9).
    #[default]
    Auto,
    /// Every delta light at every vertex.
    All,
    /// One delta light per vertex, picked with probability proportional to
    /// its unshadowed light there (pbrt-v4's exhaustive light sampler, with
    /// exact importance): only visibility is left to chance; every light
    /// is looked at, one shadow ray is traced.
    Importance,
    /// One delta light per vertex, picked with probability proportional to
    /// its power alone (pbrt-v4's `PowerLightSampler`): noisier where
    /// lights are far apart, but a pick reads log2 of the lights, for
    /// scenes of very many.
    Power,
}

impl LightSelection {
    /// `auto` sums up to this many delta lights.
    pub const AUTO_ALL_MAX: usize = 1;

    /// Whether a scene of `delta_lights` delta lights picks one per vertex.
    pub fn picks_one(self, delta_lights: usize) -> bool {
        delta_lights > 1
            && match self {
                LightSelection::Auto => delta_lights > Self::AUTO_ALL_MAX,
                LightSelection::All => false,
                LightSelection::Importance | LightSelection::Power => true,
            }
    }
}

/// The sample generator (`[render] sampler`, `--sampler`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum SamplerKind {
    /// Owen-scrambled Sobol points (Burley 2020) for the pixel position and
    /// the first bounces, padded per dimension pair; PCG beyond them.
    #[default]
    Sobol,
    /// Independent uniform numbers (PCG) for every dimension.
    Independent,
}

/// Pixel filter. Each sample picks its sub-pixel position from the filter's
/// distribution, so the estimate is the filter-weighted pixel integral.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Filter {
    /// One ray through each pixel centre: no antialiasing.
    Point,
    /// Uniform jitter over the pixel square (Mitsuba's `box`).
    Box,
    /// Gaussian of standard deviation `sigma` pixels around the pixel centre
    /// (the seed's antialiasing), as Mitsuba 3's `gaussian`: out to 4σ and
    /// within the film.
    Gaussian { sigma: f32 },
}

/// A sphere with a material (index into [`Scene::materials`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    pub material: u32,
}

/// An isotropic point light of power `power` watts per channel, or a spot
/// light: the same within a cone (its `power` is then that of the point
/// light of its intensity, 4π·I).
#[derive(Clone, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub power: Vec3,
    pub spot: Option<Spot>,
}

/// A directional light (Mitsuba's `directional`, glTF's `directional`): an
/// infinitely distant source whose light arrives along one direction, with
/// `irradiance` W/m² per channel on a surface facing it; it lights every
/// point its shadow ray to infinity leaves unblocked and is seen by no
/// camera or BSDF-sampled ray (a delta light).
#[derive(Clone, Debug, PartialEq)]
pub struct DirectionalLight {
    /// Unit vector, the way the light travels (from the light).
    pub direction: Vec3,
    pub irradiance: Vec3,
}

/// A spot light's cone (Mitsuba's `spot`): full intensity within
/// `beam_width` of the axis, falling to zero at `cutoff` (radians,
/// 0 < beam_width <= cutoff <= π) as `falloff` says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    /// Unit axis, from the light.
    pub direction: Vec3,
    pub cutoff: f32,
    pub beam_width: f32,
    pub falloff: SpotFalloff,
}

/// How a spot light's intensity falls between its beam width and cutoff.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpotFalloff {
    /// Linearly in the angle from the axis (Mitsuba's `spot`).
    #[default]
    Angle,
    /// As the square of a ramp linear in cos θ, 1 at the beam width and 0
    /// at the cutoff (glTF KHR_lights_punctual's recommended attenuation).
    Cosine,
}

impl PointLight {
    /// Radiant intensity in W/sr: an isotropic source spreads P over 4π sr.
    pub fn intensity(&self) -> Vec3 {
        self.power / (4.0 * std::f32::consts::PI)
    }
}

impl Scene {
    /// Total triangle count over all meshes, each instance counted.
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.triangles.len()).sum::<usize>()
            + self
                .instanced
                .iter()
                .map(|m| m.mesh.triangles.len() * m.instances.len())
                .sum::<usize>()
    }

    /// Replaces every instance by the world-space mesh it places (appended
    /// to `meshes` in order): the same geometry without instancing, for
    /// comparisons.
    pub fn bake_instances(&mut self) {
        for m in std::mem::take(&mut self.instanced) {
            self.meshes.extend(m.instances.iter().map(|i| i.bake(&m.mesh)));
        }
    }

    /// The largest number of pixels one render may have: width and height are
    /// each capped so that a typo (`width = 1e9`) fails early and clearly.
    pub const MAX_DIMENSION: u32 = 16384;
}
