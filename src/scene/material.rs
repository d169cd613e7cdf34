//! Surface materials: the seed's three (diffuse, mirror, glass), made exact,
//! and the microfacet ones (rough glass, conductors, plastic) Mitsuba 3 has.

use glam::Vec3;

/// A named material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub kind: MaterialKind,
    /// Diffuse reflectance, or the tint of a mirror's reflection and of
    /// glass' reflection and transmission (1 = clear). Each channel in [0, 1].
    pub albedo: Vec3,
    /// An albedo texture (index into `Scene::textures`); its texels are
    /// multiplied by `albedo` (1 unless scaled, as by glTF's base-colour
    /// factor).
    pub texture: Option<u32>,
    /// Emitted radiance (W·sr⁻¹·m⁻², per channel, >= 0): a surface with a
    /// non-zero emission is an area light, sampled by next-event
    /// estimation. It still scatters light by its `kind`.
    pub emission: Vec3,
    /// Whether it emits from both sides; by default only from the front
    /// (the outside of a sphere, the side a triangle's corners are
    /// counter-clockwise from), as Mitsuba's `area` emitter.
    pub two_sided: bool,
    /// Whether it scatters from the front only (black and opaque from
    /// behind, as Mitsuba's one-sided BSDFs); by default both sides alike.
    pub one_sided: bool,
    /// The microfacet distribution of a rough (alpha > 0) conductor, glass
    /// or plastic.
    pub distribution: Distribution,
}

/// A microfacet distribution (src/microfacet.rs, shaders/lib/microfacet.wgsl).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Distribution {
    /// Trowbridge-Reitz (Walter et al. 2007's GGX), caustica's default.
    #[default]
    Ggx,
    /// Beckmann-Spizzichino, Mitsuba 3's default.
    Beckmann,
}

impl Material {
    /// A non-emitting material.
    pub fn new(name: impl Into<String>, kind: MaterialKind, albedo: Vec3) -> Self {
        Material {
            name: name.into(),
            kind,
            albedo,
            texture: None,
            emission: Vec3::ZERO,
            two_sided: false,
            one_sided: false,
            distribution: Distribution::Ggx,
        }
    }

    /// Whether it is an area light.
    pub fn emits(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}

/// How light scatters off a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MaterialKind {
    /// Lambertian reflector, BRDF albedo/π, the same on both sides.
    Diffuse,
    /// Perfect specular reflector.
    Mirror,
    /// Smooth dielectric interface between an inside of index `ior` and an
    /// outside of index `exterior_ior` (Mitsuba's `int_ior`/`ext_ior`; 1 is
    /// vacuum, so a sphere of water holding a glass bead gives the bead
    /// `exterior_ior = 1.33`). Reflects with probability equal to the Fresnel
    /// reflectance. With equal indices the interface is index-matched: it
    /// neither reflects nor bends light, only tints it.
    Glass {
        ior: f32,
        exterior_ior: f32,
        fresnel: Fresnel,
        /// GGX roughness (Mitsuba's `alpha`); > 0 makes it a rough
        /// dielectric (Walter et al. 2007), which always uses the exact
        /// Fresnel equations.
        alpha: f32,
        /// A thin sheet (Mitsuba's `thindielectric`, smooth only): two
        /// interfaces too close together to tell apart, so what is not
        /// reflected passes straight through, unbent.
        thin: bool,
    },
    /// A metal: reflectance of the complex index `eta + i·k` relative to
    /// the outside (`None`: F = 1, a perfect mirror), tinted by `albedo`;
    /// smooth when `alpha` is 0, else GGX microfacets (Mitsuba's
    /// `conductor` / `roughconductor`); `compensated` adds Kulla & Conty's
    /// multiple-scattering lobe (the energy single scattering loses).
    Conductor {
        index: Option<ConductorIndex>,
        alpha: f32,
        compensated: bool,
    },
    /// A diffuse base under a smooth or rough (GGX `alpha`) dielectric coat
    /// of index `ior` (outside `exterior_ior`): Mitsuba's `plastic` /
    /// `roughplastic` with `nonlinear = false`; `albedo` is its
    /// `diffuse_reflectance`.
    Plastic { ior: f32, exterior_ior: f32, alpha: f32 },
}

/// A conductor's complex index of refraction per channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConductorIndex {
    pub eta: Vec3,
    pub k: Vec3,
}

/// Which reflectance a glass interface uses to pick reflection or refraction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fresnel {
    /// The unpolarised dielectric Fresnel equations (default).
    Exact,
    /// Schlick's approximation, evaluated on the side of the lower index.
    Schlick,
    /// No reflection except total internal reflection (the seed's figure 5).
    None,
}

impl MaterialKind {
    /// The relative index η = inside / outside the shader works with (1 for
    /// other kinds).
    pub fn relative_ior(self) -> f32 {
        match self {
            MaterialKind::Glass { ior, exterior_ior, .. } | MaterialKind::Plastic { ior, exterior_ior, .. } => {
                ior / exterior_ior
            }
            _ => 1.0,
        }
    }

    /// Glass whose two indices are equal: light crosses it unchanged (a
    /// rough one too: with η = 1 every microfacet refracts straight on).
    pub fn index_matched(self) -> bool {
        matches!(self, MaterialKind::Glass { ior, exterior_ior, .. } if ior == exterior_ior)
    }

    /// The GGX roughness (0: smooth, or not a microfacet material).
    pub fn alpha(self) -> f32 {
        match self {
            MaterialKind::Glass { alpha, .. }
            | MaterialKind::Conductor { alpha, .. }
            | MaterialKind::Plastic { alpha, .. } => alpha,
            _ => 0.0,
        }
    }
}
