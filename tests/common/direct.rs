//! An f64 reference for direct-light renders (`indirect = false`, point
//! filter): per pixel, the pixel-centre ray's nearest hit and the point
//! lights it sees, L = Σ albedo/π · I · cos θ / d², evaluated with camera,
//! intersection and shadow code independent of the renderer's. Pixels whose
//! answer a rounding could flip (a silhouette, a shadow boundary, a light at
//! grazing incidence) are marked `None` and left out of comparisons.

use caustica::scene::MaterialKind;
use caustica::Scene;
use glam::DVec3;

/// Relative margin below which a geometric decision counts as ambiguous.
const MARGIN: f64 = 1e-5;
/// Unit roundoff of f32.
const F32_EPS: f64 = 5.96e-8;

struct Hit {
    t: f64,
    /// Geometric normal, unit, facing the ray.
    n: DVec3,
    material: u32,
    ambiguous: bool,
    /// Magnitude of the coordinates the f32 hit point is computed from (a
    /// sphere's |centre| + radius or the ray's |o| + t, a triangle's largest
    /// vertex coordinate): its rounding error is ~ε times this.
    scale: f64,
}

/// Nearest root in (t_min, t_max) of a ray with a sphere, in f64 with the
/// factored constant term; `ambiguous` when the ray grazes its silhouette.
pub fn sphere(o: DVec3, d: DVec3, c: DVec3, r: f64, t_min: f64, t_max: f64) -> Option<(f64, bool)> {
    let f = o - c;
    let b = -f.dot(d);
    let l = f + b * d;
    let disc = r * r - l.length_squared();
    let ambiguous = disc.abs() < MARGIN * r * r;
    if disc < 0.0 {
        return ambiguous.then_some((f64::INFINITY, true));
    }
    let lf = f.length();
    let cc = (lf - r) * (lf + r);
    let q = b + b.signum() * disc.sqrt();
    let (r0, r1) = (cc / q, q);
    let (t0, t1) = (r0.min(r1), r0.max(r1));
    [t0, t1]
        .into_iter()
        .find(|&t| t > t_min && t < t_max)
        .map(|t| (t, ambiguous))
}

/// Möller–Trumbore in f64 (exact enough here: no f32 edges to be watertight
/// about); `ambiguous` near an edge of an open mesh is not needed by the
/// tests (their meshes are closed or extend past the view).
pub fn triangle(o: DVec3, d: DVec3, v: [DVec3; 3], t_min: f64, t_max: f64) -> Option<f64> {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = o - v[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let w = d.dot(q) / det;
    if u < 0.0 || w < 0.0 || u + w > 1.0 {
        return None;
    }
    let t = e2.dot(q) / det;
    (t > t_min && t < t_max).then_some(t)
}

/// The nearest hit; ambiguous when another surface is hit within the margin
/// of it (a corner where two walls meet, coincident surfaces).
fn nearest(scene: &Scene, o: DVec3, d: DVec3, t_max: f64) -> Option<Hit> {
    let mut ts = Vec::new();
    let mut best = nearest_of(scene, o, d, t_max, &mut ts);
    if let Some(b) = best.as_mut() {
        let close = ts.iter().filter(|&&t| (t - b.t).abs() <= MARGIN * b.t).count();
        b.ambiguous |= close > 1;
    }
    best
}

fn nearest_of(scene: &Scene, o: DVec3, d: DVec3, t_max: f64, ts: &mut Vec<f64>) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for s in &scene.spheres {
        let c = s.center.as_dvec3();
        if let Some((t, ambiguous)) = sphere(o, d, c, f64::from(s.radius), 0.0, t_max) {
            ts.push(t);
            if best.as_ref().is_none_or(|b| t < b.t) {
                let n = if t.is_finite() {
                    (o + t * d - c).normalize()
                } else {
                    DVec3::Z
                };
                best = Some(Hit {
                    t,
                    n: if n.dot(d) < 0.0 { n } else { -n },
                    material: s.material,
                    ambiguous,
                    // The renderer keeps o + t·d or projects onto the
                    // sphere, whichever is the more accurate.
                    scale: (c.length() + f64::from(s.radius)).min(o.length() + t),
                });
            }
        }
    }
    for m in &scene.meshes {
        for (i, tri) in m.triangles.iter().enumerate() {
            let v = tri.map(|k| m.positions[k as usize].as_dvec3());
            if let Some(t) = triangle(o, d, v, 0.0, t_max) {
                ts.push(t);
                if best.as_ref().is_none_or(|b| t < b.t) {
                    let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
                    best = Some(Hit {
                        t,
                        n: if n.dot(d) < 0.0 { n } else { -n },
                        material: m.materials[i],
                        ambiguous: false,
                        scale: v.iter().map(|p| p.abs().max_element()).fold(0.0, f64::max),
                    });
                }
            }
        }
    }
    best
}

/// Whether the segment p → light (length `dist`) is blocked; `None` when a
/// sphere's surface passes within the margin of the segment (a shadow edge).
fn blocked(scene: &Scene, p: DVec3, dir: DVec3, dist: f64) -> Option<bool> {
    let t_min = MARGIN * dist;
    let t_max = dist * (1.0 - MARGIN);
    let mut any = false;
    for s in &scene.spheres {
        let c = s.center.as_dvec3();
        if let Some((t, ambiguous)) = sphere(p, dir, c, f64::from(s.radius), t_min, t_max) {
            if ambiguous {
                return None;
            }
            any |= t.is_finite();
        }
    }
    for m in &scene.meshes {
        for tri in &m.triangles {
            let v = tri.map(|k| m.positions[k as usize].as_dvec3());
            any |= triangle(p, dir, v, t_min, t_max).is_some();
        }
    }
    Some(any)
}

/// The expected radiance of every pixel (row-major) and the relative error
/// f32 rounding alone may cause there; `None` where ambiguous or where the
/// nearest surface is not diffuse. Misses read the background.
pub fn reference(scene: &Scene) -> Vec<Option<([f64; 3], f64)>> {
    let cam = &scene.camera;
    let eye = cam.position.as_dvec3();
    let fwd = (cam.look_at.as_dvec3() - eye).normalize();
    let right = fwd.cross(cam.up.as_dvec3()).normalize();
    let up = right.cross(fwd);
    let (w, h) = (scene.film.width, scene.film.height);
    let tan_half = (f64::from(cam.vfov).to_radians() / 2.0).tan();
    let aspect = f64::from(w) / f64::from(h);
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let sx = (2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0) * tan_half * aspect;
            let sy = (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(h)) * tan_half;
            let d = (fwd + sx * right + sy * up).normalize();
            out.push(shade(scene, eye, d));
        }
    }
    out
}

fn shade(scene: &Scene, eye: DVec3, d: DVec3) -> Option<([f64; 3], f64)> {
    let Some(hit) = nearest(scene, eye, d, f64::INFINITY) else {
        return Some((scene.render.background.as_dvec3().to_array(), 0.0));
    };
    if hit.ambiguous {
        return None;
    }
    let m = &scene.materials[hit.material as usize];
    if m.kind != MaterialKind::Diffuse || m.texture.is_some() {
        return None;
    }
    let p = eye + hit.t * d;
    let mut e = DVec3::ZERO;
    let mut rounding = 0.0f64;
    for light in &scene.lights {
        let to = light.position.as_dvec3() - p;
        let dist = to.length();
        let w = to / dist;
        let cos = hit.n.dot(w);
        if cos.abs() < MARGIN {
            return None;
        }
        if cos < 0.0 {
            continue;
        }
        if scene.render.shadows && blocked(scene, p, w, dist)? {
            continue;
        }
        e += light.intensity().as_dvec3() * cos / (dist * dist);
        // In f32, L − p cancels to an absolute error of a few ε(scale + |L|),
        // so cos θ carries a relative error of ~ that / (d cos θ): large for
        // a light almost grazing the surface or very close to it.
        let err = 8.0 * F32_EPS * (hit.scale + light.position.as_dvec3().length()) / (dist * cos);
        if err > 0.1 {
            return None;
        }
        rounding = rounding.max(err);
    }
    Some((
        (m.albedo.as_dvec3() * std::f64::consts::FRAC_1_PI * e).to_array(),
        rounding,
    ))
}

/// A render against the reference.
#[derive(Debug)]
pub struct Comparison {
    /// Pixels compared (the reference's unambiguous ones).
    pub compared: usize,
    /// Pixels off by more than the tolerance.
    pub off: usize,
    /// Black speckles: pixels expected > 0 that read exactly 0.
    pub black: usize,
    /// Largest relative error over compared pixels with a nonzero answer.
    pub max_rel: f64,
}

/// The tolerance renders are held to: far above the f32 rounding of the
/// closed form's inputs (~1e-6 relative; pixels where cancellation makes it
/// larger get their own bound) and far below what acne, a hole or a leak
/// does to a pixel (all of its value).
pub const TOLERANCE: f64 = 1e-3;

/// Checks `image`, a render of `scene`, against the reference at
/// [`TOLERANCE`], prints the comparison under `what`, and asserts that more
/// than `min_compared` pixels were compared, none off, none a black speckle.
/// Returns the comparison for further checks.
pub fn assert_matches(what: &str, scene: &Scene, image: &caustica::Image, min_compared: usize) -> Comparison {
    let c = compare(image, &reference(scene), TOLERANCE);
    eprintln!("{what}: {c:?}");
    assert!(c.compared > min_compared && c.off == 0 && c.black == 0, "{what}: {c:?}");
    c
}

/// Compares a render with the reference at relative tolerance `rel` (or
/// the rounding bound of the pixel where larger).
fn compare(image: &caustica::Image, want: &[Option<([f64; 3], f64)>], rel: f64) -> Comparison {
    let (mut n, mut off, mut black, mut max_rel) = (0, 0, 0, 0.0f64);
    for (i, (p, e)) in image.pixels.iter().zip(want).enumerate() {
        let Some((e, rounding)) = e else { continue };
        let tol = rel.max(*rounding);
        n += 1;
        let bad = (0..3).any(|c| (f64::from(p[c]) - e[c]).abs() > tol * e[c].abs().max(1e-30));
        for c in 0..3 {
            if e[c] > 0.0 {
                max_rel = max_rel.max((f64::from(p[c]) - e[c]).abs() / e[c]);
            }
        }
        if bad && off < 5 {
            let (x, y) = (i as u32 % image.width, i as u32 / image.width);
            eprintln!("pixel ({x}, {y}): {p:?}, expected {e:?}");
        }
        off += usize::from(bad);
        black += usize::from(e.iter().any(|&v| v > 0.0) && p.iter().all(|&v| v == 0.0));
    }
    Comparison {
        compared: n,
        off,
        black,
        max_rel,
    }
}
