//! The host twin of shaders/lib/microfacet.wgsl and fresnel.wgsl: GGX and
//! Beckmann, Smith masking, their sampling and dielectric Fresnel in f64,
//! for what the shader reads from tables (a rough plastic's coat
//! transmittance and internal reflectance, as Mitsuba 3's `roughplastic`
//! precomputes them) and for the tests' closed forms (the single-scattering
//! albedo a white furnace must show).

use std::f64::consts::PI;

use glam::DVec3;

use crate::gpu::constants::PLASTIC_TABLE_SIZE;
use crate::scene::Distribution;

/// GGX D(m) in the local frame (+z the macro normal).
pub fn ggx_d(alpha: f64, m: DVec3) -> f64 {
    if m.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let t = m.z * m.z * (a2 - 1.0) + 1.0;
    a2 / (PI * t * t)
}

/// Smith's G1 for direction `v` on microfacet `m` (0 on the back).
pub fn ggx_g1(alpha: f64, v: DVec3, m: DVec3) -> f64 {
    if v.dot(m) * v.z <= 0.0 {
        return 0.0;
    }
    let z2 = v.z * v.z;
    let t = alpha * alpha * (1.0 - z2).max(0.0) / z2;
    2.0 / (1.0 + (1.0 + t).sqrt())
}

/// The density of visible normals from `wi` (wi.z > 0), per solid angle.
pub fn ggx_pdf_visible(alpha: f64, wi: DVec3, m: DVec3) -> f64 {
    if wi.z <= 0.0 {
        return 0.0;
    }
    ggx_g1(alpha, wi, m) * wi.dot(m).abs() * ggx_d(alpha, m) / wi.z
}

/// A visible normal from `wi` (wi.z > 0) for uniform `u` (Heitz 2018), the
/// same mapping as the shader's `ggx_sample_visible`.
pub fn ggx_sample_visible(alpha: f64, wi: DVec3, u: [f64; 2]) -> DVec3 {
    let wh = DVec3::new(alpha * wi.x, alpha * wi.y, wi.z).normalize();
    let len2 = wh.x * wh.x + wh.y * wh.y;
    let t1 = if len2 > 0.0 {
        DVec3::new(-wh.y, wh.x, 0.0) / len2.sqrt()
    } else {
        DVec3::X
    };
    let t2 = wh.cross(t1);
    let r = u[0].sqrt();
    let phi = 2.0 * PI * u[1];
    let p1 = r * phi.cos();
    let s = 0.5 * (1.0 + wh.z);
    let p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * r * phi.sin();
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * wh;
    DVec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(1e-6)).normalize()
}

/// Exact unpolarised dielectric reflectance for cos_i >= 0, eta = η_t/η_i,
/// and the refracted cosine (0 under total internal reflection, F = 1).
pub fn fresnel_dielectric(cos_i: f64, eta: f64) -> (f64, f64) {
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return (1.0, 0.0);
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    (0.5 * (rs * rs + rp * rp), cos_t)
}

/// The diffuse Fresnel reflectance F_dr(η): what fraction of uniformly
/// diffuse light a smooth interface reflects. The fits Mitsuba 3 uses
/// (Egan and Hilgeman 1973 below η = 1, d'Eon and Irving 2011 above), so
/// a smooth plastic weighs its base exactly as Mitsuba's does.
pub fn fresnel_diffuse_reflectance(eta: f64) -> f64 {
    let inv = 1.0 / eta;
    if eta < 1.0 {
        0.0636 * inv + eta * (eta * -1.4399 + 0.7099) + 0.6681
    } else {
        let c = [0.919317, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881];
        c.iter().rev().fold(0.0, |acc, &ci| acc * inv + ci)
    }
}

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton on the Legendre
/// recurrence).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            // p1 = P_n(x), p0 = P_{n-1}(x); P_n' from the two.
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let step = p1 / dp;
            x -= step;
            if step.abs() < 1e-15 {
                break;
            }
        }
        nodes[i] = -x;
        nodes[n - 1 - i] = x;
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        weights[i] = w;
        weights[n - 1 - i] = w;
    }
    (nodes, weights)
}

/// Beckmann's D(m) (Walter et al., "Microfacet Models for Refraction
/// through Rough Surfaces", EGSR 2007, eq. 25).
pub fn beckmann_d(alpha: f64, m: DVec3) -> f64 {
    if m.z <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let c2 = m.z * m.z;
    (-(1.0 - c2) / (c2 * a2)).exp() / (PI * a2 * c2 * c2)
}

/// Smith's G1 for Beckmann normals: Walter et al.'s rational fit (eq. 27),
/// as Mitsuba 3 evaluates it (1 at normal incidence, 0 on the back).
pub fn beckmann_g1(alpha: f64, v: DVec3, m: DVec3) -> f64 {
    if v.dot(m) * v.z <= 0.0 {
        return 0.0;
    }
    let xy = alpha * alpha * (1.0 - v.z * v.z).max(0.0);
    if xy == 0.0 {
        return 1.0;
    }
    let a = (v.z * v.z / xy).sqrt();
    if a >= 1.6 {
        return 1.0;
    }
    (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
}

/// A Beckmann normal drawn by its projected density D(m)·cos θ_m (Walter et
/// al. eqs. 28-29: tan² θ = −α² ln(1 − u₀), φ = 2π u₁), the same mapping
/// as the shader's `beckmann_sample`.
pub fn beckmann_sample(alpha: f64, u: [f64; 2]) -> DVec3 {
    let tan2 = -alpha * alpha * (1.0 - u[0]).max(1e-300).ln();
    let cos = 1.0 / (1.0 + tan2).sqrt();
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let phi = 2.0 * PI * u[1];
    DVec3::new(sin * phi.cos(), sin * phi.sin(), cos)
}

impl Distribution {
    pub fn d(self, alpha: f64, m: DVec3) -> f64 {
        match self {
            Distribution::Ggx => ggx_d(alpha, m),
            Distribution::Beckmann => beckmann_d(alpha, m),
        }
    }

    pub fn g1(self, alpha: f64, v: DVec3, m: DVec3) -> f64 {
        match self {
            Distribution::Ggx => ggx_g1(alpha, v, m),
            Distribution::Beckmann => beckmann_g1(alpha, v, m),
        }
    }

    /// A microfacet normal as the shader draws it for `wi` (wi.z > 0):
    /// GGX's visible normals, Beckmann's by D(m)·cos θ_m.
    pub fn sample(self, alpha: f64, wi: DVec3, u: [f64; 2]) -> DVec3 {
        match self {
            Distribution::Ggx => ggx_sample_visible(alpha, wi, u),
            Distribution::Beckmann => beckmann_sample(alpha, u),
        }
    }

    /// The density of `sample`'s normals, per solid angle of m.
    pub fn pdf(self, alpha: f64, wi: DVec3, m: DVec3) -> f64 {
        match self {
            Distribution::Ggx => ggx_pdf_visible(alpha, wi, m),
            Distribution::Beckmann => beckmann_d(alpha, m) * m.z.max(0.0),
        }
    }

    /// D·G1(wi)·G1(wo)·|wi·m| / (|wi.z|·pdf(m)): a sampled normal's weight
    /// in f·cos/pdf, Fresnel and radiance scaling aside (Walter et al. eq.
    /// 41); for GGX's visible normals it reduces to G1(wo, m).
    pub fn weight(self, alpha: f64, wi: DVec3, wo: DVec3, m: DVec3) -> f64 {
        match self {
            Distribution::Ggx => ggx_g1(alpha, wo, m),
            Distribution::Beckmann => {
                if m.z <= 0.0 || wi.z == 0.0 {
                    return 0.0;
                }
                beckmann_g1(alpha, wi, m) * beckmann_g1(alpha, wo, m) * wi.dot(m).abs() / (wi.z.abs() * m.z)
            }
        }
    }
}

/// The directional integrals of a rough dielectric interface seen from
/// cos θ = mu on the side where it has relative index `eta`: (reflected,
/// transmitted) energy of the single-scattering microfacet lobes, from a
/// Gauss-Legendre product rule over the normal-sampling square (each
/// sample weighs F or 1 − F times its `Distribution::weight`).
pub fn rough_dielectric_albedo(dist: Distribution, alpha: f64, eta: f64, mu: f64, n: usize) -> (f64, f64) {
    let (mut r, mut t) = (0.0, 0.0);
    normal_quadrature(dist, alpha, mu, n, |wi, m, w| {
        let c = wi.dot(m);
        if c <= 0.0 {
            return;
        }
        let (f, cos_t) = fresnel_dielectric(c, eta);
        let wr = 2.0 * c * m - wi;
        if wr.z > 0.0 {
            r += w * f * dist.weight(alpha, wi, wr, m);
        }
        if f < 1.0 {
            let wt = m * (c / eta - cos_t) - wi / eta;
            if wt.z < 0.0 {
                t += w * (1.0 - f) * dist.weight(alpha, wi, wt, m);
            }
        }
    });
    (r, t)
}

/// Calls `f(wi, m, weight)` for the nodes of an n×n Gauss-Legendre product
/// rule over the unit square mapped to normals m as `dist` samples them for
/// wi at cos θ = mu (clamped to [1e-6, 1]): the weights sum to 1, so
/// Σ weight·g(m) is the mean of g over the sampled normals.
fn normal_quadrature(dist: Distribution, alpha: f64, mu: f64, n: usize, mut f: impl FnMut(DVec3, DVec3, f64)) {
    let mu = mu.clamp(1e-6, 1.0);
    let wi = DVec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
    let (nodes, weights) = gauss_legendre(n);
    for (x, wx) in nodes.iter().zip(&weights) {
        for (y, wy) in nodes.iter().zip(&weights) {
            let m = dist.sample(alpha, wi, [0.5 * x + 0.5, 0.5 * y + 0.5]);
            f(wi, m, wx * wy * 0.25);
        }
    }
}

/// What a rough plastic's shader reads: the coat's transmittance at
/// PLASTIC_TABLE_SIZE cosines spaced evenly over [0, 1] (Mitsuba's
/// `m_external_transmittance`) and its internal diffuse reflectance
/// (`m_internal_reflectance`: twice the mean of μ·R(μ) over the same
/// cosines, seen from inside, η inverted), computed as Mitsuba 3 does so
/// both weigh the base alike.
pub fn rough_plastic_tables(dist: Distribution, alpha: f64, eta: f64) -> (Vec<f32>, f64) {
    let count = PLASTIC_TABLE_SIZE as usize;
    let mus = (0..count).map(|i| (i as f64 / (count - 1) as f64).max(1e-6));
    // Beckmann's normals, drawn by D·cos rather than as seen from wi, make
    // a rougher integrand: twice the nodes.
    let scale = if dist == Distribution::Beckmann { 2 } else { 1 };
    let transmittance = mus
        .clone()
        .map(|mu| rough_dielectric_albedo(dist, alpha, eta, mu, 32 * scale).1 as f32)
        .collect();
    let inside = scale * if 1.0 / eta > 1.0 { 32 } else { 128 };
    let internal = mus
        .map(|mu| mu * rough_dielectric_albedo(dist, alpha, 1.0 / eta, mu, inside).0)
        .sum::<f64>()
        / count as f64
        * 2.0;
    (transmittance, internal)
}

/// Unpolarised reflectance of a conductor of complex index eta + i·k for
/// incidence cosine cos_i (the shader's `fresnel_conductor`).
pub fn fresnel_conductor(cos_i: f64, eta: f64, k: f64) -> f64 {
    let c2 = cos_i * cos_i;
    let s2 = 1.0 - c2;
    let t1 = eta * eta - k * k - s2;
    let a2b2 = (t1 * t1 + 4.0 * k * k * eta * eta).max(0.0).sqrt();
    let a = (0.5 * (a2b2 + t1)).max(0.0).sqrt();
    let t2 = a2b2 + c2;
    let t3 = 2.0 * cos_i * a;
    let rs = (t2 - t3) / (t2 + t3);
    let t4 = a2b2 * c2 + s2 * s2;
    let t5 = t3 * s2;
    let rp = rs * (t4 - t5) / (t4 + t5);
    0.5 * (rs + rp)
}

/// What a compensated conductor's shader reads (Kulla & Conty 2017):
/// E(μ) at CONDUCTOR_TABLE_SIZE evenly spaced cosines, then E_avg =
/// 2∫E(μ)μ dμ of that table's linear interpolant (so the added lobe
/// restores exactly 1 − E(μ) for F = 1), then per channel F_ms =
/// F_avg² E_avg / (1 − F_avg (1 − E_avg)) with F_avg = 2∫F(μ)μ dμ of the
/// conductor's Fresnel (1 for `index` None).
pub fn conductor_tables(alpha: f64, index: Option<([f64; 3], [f64; 3])>) -> Vec<f32> {
    let n = crate::gpu::constants::CONDUCTOR_TABLE_SIZE as usize;
    let table: Vec<f64> = (0..n)
        .map(|i| conductor_albedo(Distribution::Ggx, alpha, (i as f64 / (n - 1) as f64).max(1e-4), 32))
        .collect();
    let steps = 20_000;
    let integral = |f: &dyn Fn(f64) -> f64| {
        (0..steps)
            .map(|j| {
                let mu = (j as f64 + 0.5) / steps as f64;
                2.0 * f(mu) * mu / steps as f64
            })
            .sum::<f64>()
    };
    let lerp = |mu: f64| {
        let x = mu * (n - 1) as f64;
        let i = (x as usize).min(n - 2);
        table[i] + (table[i + 1] - table[i]) * (x - i as f64)
    };
    let e_avg = integral(&lerp);
    let mut out: Vec<f32> = table.iter().map(|&e| e as f32).collect();
    out.push(e_avg as f32);
    for c in 0..3 {
        let f_avg = match index {
            None => 1.0,
            Some((eta, k)) => integral(&|mu| fresnel_conductor(mu, eta[c], k[c])),
        };
        out.push((f_avg * f_avg * e_avg / (1.0 - f_avg * (1.0 - e_avg))) as f32);
    }
    out
}

/// The single-scattering albedo of a microfacet reflector with F = 1 seen
/// from cos θ = mu: E(μ) = ∫ D·G/(4μ) dω (for GGX E_m~VNDF[G1(wo, m)]),
/// what a white furnace of a rough perfect conductor must show.
pub fn conductor_albedo(dist: Distribution, alpha: f64, mu: f64, n: usize) -> f64 {
    let mut e = 0.0;
    normal_quadrature(dist, alpha, mu, n, |wi, m, w| {
        let wo = 2.0 * wi.dot(m) * m - wi;
        if wo.z > 0.0 && wi.dot(m) > 0.0 {
            e += w * dist.weight(alpha, wi, wo, m);
        }
    });
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let (x, w) = gauss_legendre(8);
        // Exact up to degree 15: ∫ x^14 over [-1, 1] = 2/15.
        let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(14)).sum();
        assert!((s - 2.0 / 15.0).abs() < 1e-12, "{s}");
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn normals_project_to_one() {
        // ∫ D(m) cos θm dm = 1, by midpoint rule in (cos θ, φ).
        for dist in [Distribution::Ggx, Distribution::Beckmann] {
            for alpha in [0.1, 0.3, 1.0] {
                let n = 100_000;
                let s: f64 = (0..n)
                    .map(|i| {
                        let c = (i as f64 + 0.5) / n as f64;
                        dist.d(alpha, DVec3::new((1.0 - c * c).sqrt(), 0.0, c)) * c * 2.0 * PI / n as f64
                    })
                    .sum();
                assert!((s - 1.0).abs() < 2e-3, "{dist:?} alpha {alpha}: {s}");
            }
        }
    }

    /// Beckmann's D, G1 and a perfect rough conductor's f·cos as Mitsuba
    /// 3.9.1 (scalar_rgb) evaluates them at three (alpha, wi, wo): its
    /// MicrofacetDistribution(Beckmann).eval and smith_g1, and roughconductor
    /// (material none) eval. Both are f32 there: 1e-5 relative.
    #[test]
    fn beckmann_matches_mitsuba() {
        let cases = [
            (
                0.1,
                [0.3, 0.1, 0.9],
                [-0.2, 0.05, 0.95],
                [12.152506828308105, 1.0, 1.0, 3.220209836959839],
            ),
            (
                0.4,
                [0.6, 0.0, 0.5],
                [-0.5, 0.3, 0.6],
                [1.373244285583496, 1.0, 1.0, 0.5362690091133118],
            ),
            (
                0.8,
                [0.9, 0.2, 0.15],
                [0.1, -0.7, 0.4],
                [
                    0.03191225230693817,
                    0.515545129776001,
                    0.9210460782051086,
                    0.023590464144945145,
                ],
            ),
        ];
        for (alpha, wi, wo, want) in cases {
            let (wi, wo) = (DVec3::from(wi).normalize(), DVec3::from(wo).normalize());
            let m = (wi + wo).normalize();
            let d = beckmann_d(alpha, m);
            let (gi, go) = (beckmann_g1(alpha, wi, m), beckmann_g1(alpha, wo, m));
            let got = [d, gi, go, d * gi * go / (4.0 * wi.z)];
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() <= 1e-5 * w, "alpha {alpha}: {got:?} vs {want:?}");
            }
        }
    }

    /// The sampled-normal quadrature (each distribution's own sampling and
    /// weight) against a direct midpoint rule over the outgoing hemisphere
    /// of ∫ D·G1·G1/(4μ) dω: both compute a perfect conductor's albedo, so
    /// they agree to the quadratures' error (5e-3).
    #[test]
    fn conductor_albedo_matches_a_direct_integral() {
        for dist in [Distribution::Ggx, Distribution::Beckmann] {
            for (alpha, mu) in [(0.2, 0.9), (0.5, 0.5), (1.0, 0.3)] {
                let wi = DVec3::new((1.0f64 - mu * mu).sqrt(), 0.0, mu);
                let (nc, nphi) = (800, 800);
                let mut direct = 0.0;
                for i in 0..nc {
                    let c = (i as f64 + 0.5) / nc as f64;
                    let s = (1.0 - c * c).sqrt();
                    for j in 0..nphi {
                        let phi = (j as f64 + 0.5) / nphi as f64 * 2.0 * PI;
                        let wo = DVec3::new(s * phi.cos(), s * phi.sin(), c);
                        let m = (wi + wo).normalize();
                        // f·cos = D·G/(4 μ cos θo)·cos θo.
                        let f = dist.d(alpha, m) * dist.g1(alpha, wi, m) * dist.g1(alpha, wo, m) / (4.0 * mu);
                        direct += f * (2.0 * PI / nphi as f64) / nc as f64;
                    }
                }
                let e = conductor_albedo(dist, alpha, mu, 64);
                assert!(
                    (e - direct).abs() < 5e-3,
                    "{dist:?} alpha {alpha} mu {mu}: {e} vs {direct}"
                );
            }
        }
    }

    #[test]
    fn smooth_limits_and_energy() {
        // A nearly smooth interface reflects the Fresnel reflectance and
        // transmits the rest; a rough one loses energy only to masking.
        for dist in [Distribution::Ggx, Distribution::Beckmann] {
            let (r, t) = rough_dielectric_albedo(dist, 1e-3, 1.5, 0.8, 32);
            let (f, _) = fresnel_dielectric(0.8, 1.5);
            assert!(
                (r - f).abs() < 1e-3 && (t - (1.0 - f)).abs() < 1e-3,
                "{dist:?}: {r} {t} vs {f}"
            );
            let e = conductor_albedo(dist, 1e-3, 0.5, 32);
            assert!((e - 1.0).abs() < 1e-3, "{dist:?}: {e}");
            let rough = conductor_albedo(dist, 1.0, 0.5, 32);
            // Single scattering alone at alpha 1 keeps well under 1.
            assert!(rough < 0.9 && rough > 0.3, "{dist:?}: {rough}");
        }
    }

    #[test]
    fn diffuse_fresnel_matches_its_integral() {
        // F_dr(η) = ∫ F(cos) 2 cos dcos; the fits are within 0.6%.
        for eta in [1.2, 1.49, 1.0 / 1.49] {
            let n = 20000;
            let exact: f64 = (0..n)
                .map(|i| {
                    let c = (i as f64 + 0.5) / n as f64;
                    fresnel_dielectric(c, eta).0 * 2.0 * c / n as f64
                })
                .sum();
            let fit = fresnel_diffuse_reflectance(eta);
            assert!(
                (fit - exact).abs() < 0.006 * exact.max(0.05),
                "eta {eta}: fit {fit} vs {exact}"
            );
        }
    }
}
