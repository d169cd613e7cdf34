//! Area lights against closed forms. A diffuse floor lit by one area light
//! and nothing else has, per pixel-centre ray, a known radiance: under a
//! sphere of radiance L (fully above its horizon) the irradiance is
//! π·L·(r/D)²·cos θ; under a polygon, Lambert's formula
//! E = L/2 · Σ βᵢ·(n·γ̂ᵢ) (edge angles βᵢ, unit edge-plane normals γ̂ᵢ). The
//! floor reads ρ/π·E, the light itself L, the rest 0. Each light-sampling
//! strategy (next-event estimation alone, BSDF sampling alone, both by MIS)
//! must reach that image within its own noise, and MIS with the least error.

mod common;

use caustica::film::Image;
use caustica::metrics::{estimated_rel_mse, rel_mse};
use common::{gpu, Dir};

type V = [f64; 3];
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V) -> V {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}
fn along(o: V, d: V, t: f64) -> V {
    [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]]
}

const W: u32 = 48;
const H: u32 = 36;
const VFOV: f64 = 60.0;
const RHO: V = [0.5, 0.6, 0.7];
const L: V = [2.0, 3.0, 4.0];
/// The floor: y = 0, |x|, |z| <= FLOOR.
const FLOOR: f64 = 4.0;

/// Pixel-centre rays of the documented camera (forward, right = forward ×
/// up, true up; vertical fov), in f64.
fn rays(eye: V, look_at: V) -> Vec<(V, V)> {
    let fwd = norm(sub(look_at, eye));
    let right = norm(cross(fwd, [0.0, 1.0, 0.0]));
    let up = cross(right, fwd);
    let tan_half = (VFOV.to_radians() / 2.0).tan();
    let aspect = f64::from(W) / f64::from(H);
    let mut out = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let sx = (2.0 * (f64::from(x) + 0.5) / f64::from(W) - 1.0) * tan_half * aspect;
            let sy = (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(H)) * tan_half;
            out.push((
                eye,
                norm([
                    fwd[0] + sx * right[0] + sy * up[0],
                    fwd[1] + sx * right[1] + sy * up[1],
                    fwd[2] + sx * right[2] + sy * up[2],
                ]),
            ));
        }
    }
    out
}

/// The floor point a ray hits, if any.
fn floor_hit(o: V, d: V) -> Option<(f64, V)> {
    if d[1] >= 0.0 {
        return None;
    }
    let t = -o[1] / d[1];
    let p = along(o, d, t);
    (p[0].abs() <= FLOOR && p[2].abs() <= FLOOR).then_some((t, p))
}

fn floor_obj() -> String {
    format!(
        "v {f} 0 {f}\nv {f} 0 -{f}\nv -{f} 0 -{f}\nv -{f} 0 {f}\nf 1 2 3\nf 1 3 4\n",
        f = FLOOR
    )
}

/// Renders `scene` (TOML, with `{sampling}` and `{spp}` to fill) and
/// returns the image and its estimated relMSE.
fn render(device: &wgpu::Device, queue: &wgpu::Queue, dir: &Dir, text: &str, sampling: &str, spp: u32) -> (Image, f64) {
    let text = text.replace("{sampling}", sampling).replace("{spp}", &spp.to_string());
    let path = dir.write("scene.toml", text);
    let scene = caustica::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let acc = common::render(device, queue, &scene);
    let estimate = estimated_rel_mse(&acc).unwrap();
    (acc.image(), estimate)
}

fn image_of(expected: Vec<V>) -> Image {
    Image {
        width: W,
        height: H,
        pixels: expected.iter().map(|v| v.map(|c| c as f32)).collect(),
    }
}

/// Each strategy reaches the closed form within its own noise: its relMSE
/// against it over its own reference-free estimate. The estimate's band is
/// [0.67, 1.5] on real scenes (tests/estimate.rs); [0.4, 2.5] here. A bias
/// of 5% in the lit pixels adds ~2.5e-3 to the relMSE, against noise of
/// ~5e-8 (sphere, MIS and NEE at 256 spp) and ~3e-4 (quad at 1024 spp), so
/// a wrong pdf, pick probability or MIS weight fails by a factor of 10 or
/// more; BSDF sampling alone (noise 0.1-1) only shows it is unbiased at
/// its own, far larger, noise. Returns the relMSE per strategy.
fn check_strategies(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    dir: &Dir,
    text: &str,
    expected: &Image,
    spp: u32,
) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (k, sampling) in ["mis", "nee", "bsdf"].iter().enumerate() {
        let (image, estimate) = render(device, queue, dir, text, sampling, spp);
        let err = rel_mse(&image, expected);
        eprintln!("{sampling}: relMSE {err:.3e}, estimated {estimate:.3e}");
        if estimate < 1e-12 {
            // Noise-free (every sample exact, e.g. BSDF sampling under a
            // light that fills the sky): exact to f32 rounding.
            assert!(err < 1e-10, "{sampling}: noise-free but relMSE {err:.3e}");
        } else {
            let ratio = err / estimate;
            assert!(
                (0.4..=2.5).contains(&ratio),
                "{sampling}: relMSE {err:.3e} against its noise {estimate:.3e}"
            );
        }
        out[k] = err;
    }
    out
}

#[test]
fn a_sphere_light_over_a_floor_matches_the_closed_form() {
    let Some((device, queue)) = gpu() else { return };
    let dir = Dir::new("sphere-light");
    dir.write("floor.obj", floor_obj());
    let (c, r) = ([0.3, 1.2, -0.2], 0.4);
    let (eye, look_at) = ([0.0, 2.5, 4.0], [0.0, 0.3, 0.0]);
    let text = format!(
        "[camera]\nposition = {eye:?}\nlook_at = {look_at:?}\nvfov = {VFOV}\n[film]\nwidth = {W}\nheight = {H}\n\
         [render]\nspp = {{spp}}\nfilter = \"point\"\nlight_sampling = \"{{sampling}}\"\n\
         [[material]]\nname = \"floor\"\ntype = \"diffuse\"\nalbedo = {RHO:?}\n\
         [[material]]\nname = \"lamp\"\ntype = \"diffuse\"\nalbedo = [0, 0, 0]\nemission = {L:?}\n\
         [[sphere]]\ncenter = {c:?}\nradius = {r}\nmaterial = \"lamp\"\n\
         [[mesh]]\nfile = \"floor.obj\"\nmaterial = \"floor\"\n"
    );
    let expected: Vec<V> = rays(eye, look_at)
        .into_iter()
        .map(|(o, d)| {
            // The sphere first: it emits L towards the camera (outside).
            let oc = sub(o, c);
            let b = dot(oc, d);
            let disc = b * b - (dot(oc, oc) - r * r);
            let t_sphere = if disc >= 0.0 { -b - disc.sqrt() } else { f64::INFINITY };
            match floor_hit(o, d) {
                Some((t, p)) if t < t_sphere => {
                    let to_c = sub(c, p);
                    let d2 = dot(to_c, to_c);
                    let cos = to_c[1] / d2.sqrt();
                    // ρ/π · π·L·(r²/D²)·cos θ
                    [0, 1, 2].map(|k| RHO[k] * L[k] * r * r / d2 * cos)
                }
                _ if t_sphere.is_finite() => L,
                _ => [0.0; 3],
            }
        })
        .collect();
    check_strategies(&device, &queue, &dir, &text, &image_of(expected), 256);
}

/// Lambert's irradiance at p (normal n) from a convex polygon of radiance
/// 1, every point above p's horizon.
fn polygon_irradiance(p: V, n: V, poly: &[V]) -> f64 {
    let mut sum = 0.0;
    for i in 0..poly.len() {
        let a = norm(sub(poly[i], p));
        let b = norm(sub(poly[(i + 1) % poly.len()], p));
        let angle = dot(a, b).clamp(-1.0, 1.0).acos();
        sum += angle * dot(n, norm(cross(a, b)));
    }
    0.5 * sum.abs()
}

/// A large quad light low over the floor, facing down (one-sided): near it
/// the light fills half the sky (light sampling's weak case), far from it
/// it is small (BSDF sampling's); MIS has the least error of the three.
/// Its back, seen from above, is black; two-sided it shows L there too.
#[test]
fn a_quad_light_matches_lamberts_formula_and_mis_wins() {
    let Some((device, queue)) = gpu() else { return };
    let dir = Dir::new("quad-light");
    dir.write("floor.obj", floor_obj());
    // Corners counter-clockwise seen from below: the front faces -y.
    let (y, half) = (0.35, 1.0);
    let quad: [V; 4] = [[-half, y, -half], [half, y, -half], [half, y, half], [-half, y, half]];
    let obj: String = quad
        .iter()
        .map(|v| format!("v {} {} {}\n", v[0], v[1], v[2]))
        .chain(["f 1 2 3\nf 1 3 4\n".to_string()])
        .collect();
    dir.write("quad.obj", obj);
    let (eye, look_at) = ([2.6, 0.25, 2.9], [-0.2, 0.1, 0.0]);
    let text = |two_sided: bool| {
        format!(
            "[camera]\nposition = {eye:?}\nlook_at = {look_at:?}\nvfov = {VFOV}\n[film]\nwidth = {W}\nheight = {H}\n\
             [render]\nspp = {{spp}}\nfilter = \"point\"\nlight_sampling = \"{{sampling}}\"\n\
             [[material]]\nname = \"floor\"\ntype = \"diffuse\"\nalbedo = {RHO:?}\n\
             [[material]]\nname = \"lamp\"\ntype = \"diffuse\"\nalbedo = [0, 0, 0]\nemission = {L:?}\n{}\
             [[mesh]]\nfile = \"quad.obj\"\nmaterial = \"lamp\"\n\
             [[mesh]]\nfile = \"floor.obj\"\nmaterial = \"floor\"\n",
            if two_sided { "two_sided = true\n" } else { "" }
        )
    };
    // The camera is below the light: it sees the lit floor and the light's
    // front.
    let expected: Vec<V> = rays(eye, look_at)
        .into_iter()
        .map(|(o, d)| {
            let t_quad = if d[1] != 0.0 { (y - o[1]) / d[1] } else { -1.0 };
            let q = along(o, d, t_quad);
            let on_quad = t_quad > 0.0 && q[0].abs() <= half && q[2].abs() <= half;
            match floor_hit(o, d) {
                Some((t, p)) if !(on_quad && t_quad < t) => {
                    let e = polygon_irradiance(p, [0.0, 1.0, 0.0], &quad);
                    [0, 1, 2].map(|k| RHO[k] / std::f64::consts::PI * L[k] * e)
                }
                _ if on_quad => L,
                _ => [0.0; 3],
            }
        })
        .collect();
    let expected = image_of(expected);
    let err = check_strategies(&device, &queue, &dir, &text(false), &expected, 1024);
    assert!(
        err[0] < err[1] && err[0] < err[2],
        "MIS {:.3e} vs NEE {:.3e}, BSDF {:.3e}",
        err[0],
        err[1],
        err[2]
    );

    // From above: a one-sided light's back is black, a two-sided one's L.
    let from_above = |two_sided: bool| {
        let t = text(two_sided)
            .replace(&format!("position = {eye:?}"), "position = [0, 3, 0.01]")
            .replace(&format!("look_at = {look_at:?}"), "look_at = [0, 0, 0]");
        render(&device, &queue, &dir, &t, "mis", 4).0
    };
    let centre = |img: &Image| img.get(W / 2, H / 2);
    assert_eq!(centre(&from_above(false)), [0.0; 3], "the back of a one-sided light");
    let lit = centre(&from_above(true));
    for k in 0..3 {
        assert!(
            (f64::from(lit[k]) - L[k]).abs() < 1e-5 * L[k],
            "two-sided back: {lit:?}"
        );
    }
}

/// A floor inside a two-sided emissive sphere that fills its whole sky:
/// its irradiance is π·L, so it reads ρ·L everywhere (the sphere, black,
/// reflects nothing; the camera, inside too, sees L beyond the floor).
/// Exercises sampling from inside a sphere light (by area, converted to
/// solid angle) under all three strategies.
#[test]
fn a_floor_inside_an_emitting_sphere_reads_albedo_times_radiance() {
    let Some((device, queue)) = gpu() else { return };
    let dir = Dir::new("inside-light");
    dir.write("floor.obj", floor_obj());
    let (eye, look_at) = ([0.0, 2.0, 3.0], [0.0, 0.0, 0.0]);
    let text = format!(
        "[camera]\nposition = {eye:?}\nlook_at = {look_at:?}\nvfov = {VFOV}\n[film]\nwidth = {W}\nheight = {H}\n\
         [render]\nspp = {{spp}}\nfilter = \"point\"\nlight_sampling = \"{{sampling}}\"\n\
         [[material]]\nname = \"floor\"\ntype = \"diffuse\"\nalbedo = {RHO:?}\n\
         [[material]]\nname = \"sky\"\ntype = \"diffuse\"\nalbedo = [0, 0, 0]\nemission = {L:?}\ntwo_sided = true\n\
         [[sphere]]\ncenter = [0, 0, 0]\nradius = 10\nmaterial = \"sky\"\n\
         [[mesh]]\nfile = \"floor.obj\"\nmaterial = \"floor\"\n"
    );
    let expected: Vec<V> = rays(eye, look_at)
        .into_iter()
        .map(|(o, d)| match floor_hit(o, d) {
            Some(_) => [0, 1, 2].map(|k| RHO[k] * L[k]),
            None => L,
        })
        .collect();
    check_strategies(&device, &queue, &dir, &text, &image_of(expected), 256);
}

/// A spot light over a diffuse plane (Mitsuba's `spot`): radiance
/// ρ/π · I · falloff(θ) · cos θ / r² with falloff 1 within the beam width,
/// linear in angle to 0 at the cutoff. Three points under a spot 1 above the
/// plane (cutoff 40°, beam 20°): on the axis (falloff 1), at 30° (0.5) and
/// at 50° (0, outside). One path per pixel at a single point, so there is
/// no noise: 1e-4 relative (f32) where the falloff is flat; 2e-3 on the
/// ramp, where the direction's rounding (lavapipe's inverseSqrt is good to
/// ~1e-4) moves the angle and the falloff by 1/(sin θ · transition) times
/// as much. A falloff of another shape (glTF's, smooth in cos θ) reads 0.33
/// there, not 0.5; with falloff = "cosine" it must: glTF
/// KHR_lights_punctual's ((cos θ − cos cutoff)/(cos beam − cos cutoff))².
#[test]
fn spot_lights_fall_off_as_mitsubas() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("spot");
    let quad = dir.write(
        "plane.obj",
        "v -10 -10 0\nv 10 -10 0\nv 10 10 0\nv -10 10 0\nf 1 2 3\nf 1 3 4\n",
    );
    let (rho, intensity) = (0.5f64, 10.0f64);
    let cos = |deg: f64| deg.to_radians().cos();
    let gltf_30 = ((cos(30.0) - cos(40.0)) / (cos(20.0) - cos(40.0))).powi(2);
    for (mode, theta, falloff) in [
        ("angle", 0.0f64, 1.0f64),
        ("angle", 30.0, 0.5),
        ("angle", 50.0, 0.0),
        ("cosine", 0.0, 1.0),
        ("cosine", 30.0, gltf_30),
        ("cosine", 50.0, 0.0),
    ] {
        let x = theta.to_radians().tan();
        let s = common::scene(&format!(
            "[camera]\nposition = [{x}, 0, 5]\nlook_at = [{x}, 0, 0]\nvfov = 0.001\n[film]\nwidth = 1\nheight = 1\n\
             [render]\nspp = 4\nmax_bounces = 1\nfilter = \"point\"\n\
             [[material]]\nname = \"d\"\ntype = \"diffuse\"\nalbedo = [{rho}, {rho}, {rho}]\n\
             [[mesh]]\nfile = \"{}\"\nmaterial = \"d\"\n\
             [[light]]\ntype = \"spot\"\nposition = [0, 0, 1]\nlook_at = [0, 0, 0]\nintensity = {intensity}\n\
             cutoff = 40\nbeam_width = 20\nfalloff = \"{mode}\"\n",
            quad.display()
        ));
        let got = f64::from(common::render(&device, &queue, &s).image().get(0, 0)[0]);
        let r2 = 1.0 + x * x;
        let want = rho / std::f64::consts::PI * intensity * falloff * (1.0 / r2.sqrt()) / r2;
        let tolerance = if theta == 30.0 { 2e-3 } else { 1e-4 };
        assert!(
            (got - want).abs() <= tolerance * want.max(1e-3),
            "{mode} θ = {theta}°: {got} vs {want}"
        );
    }
    // Misuse: a spot without an aim, a beam wider than the cutoff, cone
    // keys on a point light, power and intensity both.
    for (extra, key) in [
        ("type = \"spot\"\nintensity = 1", "look_at"),
        (
            "type = \"spot\"\nintensity = 1\nlook_at = [0, 0, 0]\ncutoff = 10\nbeam_width = 20",
            "beam_width",
        ),
        ("type = \"point\"\nintensity = 1\ncutoff = 10", "type"),
        ("type = \"point\"\nintensity = 1\nfalloff = \"cosine\"", "type"),
        ("type = \"point\"\nintensity = 1\npower = 1", "power"),
    ] {
        let text =
            format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[light]]\nposition = [0, 0, 1]\n{extra}\n");
        let e = caustica::scene::parse(&text, "spot.toml").unwrap_err().to_string();
        assert!(e.contains(&format!("light[0].{key}")), "{extra}: {e}");
    }
}

/// A directional light (Mitsuba's `directional`) over a diffuse plane:
/// radiance ρ/π · E · cos θ where its light arrives unblocked, 0 in a
/// sphere's shadow and 0 on the side it does not reach. Light travelling
/// at θ = 60° from the plane's normal (cos θ = 1/2); a sphere of radius 0.5
/// at height 2 casts its shadow's centre 2·tan θ = 3.46 along the light.
/// One path per pixel at a single point: no noise, 1e-4 relative (f32).
/// Twice: compiled into the shader (one light, a quad), and read from the
/// buffers (the light split into 20, above the 16 scene code takes; the
/// plane cut into 200 triangles, above its 64, so shadow rays walk a BVH).
#[test]
fn directional_lights_light_by_their_irradiance_and_cast_shadows() {
    let Some((device, queue)) = common::gpu() else { return };
    let dir = common::Dir::new("directional");
    let quad = dir.write(
        "plane.obj",
        "v -10 -10 0\nv 10 -10 0\nv 10 10 0\nv -10 10 0\nf 1 2 3\nf 1 3 4\n",
    );
    // The same plane as a 10 x 10 grid of quads.
    let mut grid = String::new();
    for j in 0..=10 {
        for i in 0..=10 {
            grid += &format!("v {} {} 0\n", 2 * i - 10, 2 * j - 10);
        }
    }
    for j in 0..10 {
        for i in 0..10 {
            let v = |di: usize, dj: usize| (j + dj) * 11 + i + di + 1;
            grid += &format!(
                "f {} {} {}\nf {} {} {}\n",
                v(0, 0),
                v(1, 0),
                v(1, 1),
                v(0, 0),
                v(1, 1),
                v(0, 1)
            );
        }
    }
    let grid = dir.write("grid.obj", &grid);
    let (rho, e) = (0.5f64, 4.0f64);
    let theta = 60f64.to_radians();
    let travel = [theta.sin(), 0.0, -theta.cos()];
    let shadow_x = 2.0 * theta.tan();
    for (plane, split) in [(&quad, 1usize), (&grid, 20)] {
        let lights: String = (0..split)
            .map(|_| {
                format!(
                    "[[light]]\ntype = \"directional\"\ndirection = {travel:?}\nirradiance = {}\n",
                    e / split as f64
                )
            })
            .collect();
        for (x, want) in [(-2.0, rho / std::f64::consts::PI * e * theta.cos()), (shadow_x, 0.0)] {
            let s = common::scene(&format!(
                "[camera]\nposition = [{x}, 0.3, 5]\nlook_at = [{x}, 0.3, 0]\nvfov = 0.001\n[film]\nwidth = 1\nheight = 1\n\
                 [render]\nspp = 4\nmax_bounces = 1\nfilter = \"point\"\n\
                 [[material]]\nname = \"d\"\ntype = \"diffuse\"\nalbedo = [{rho}, {rho}, {rho}]\n\
                 [[mesh]]\nfile = \"{}\"\nmaterial = \"d\"\n\
                 [[sphere]]\ncenter = [0, 0.3, 2]\nradius = 0.5\nmaterial = \"d\"\n{lights}",
                plane.display()
            ));
            let got = f64::from(common::render(&device, &queue, &s).image().get(0, 0)[1]);
            assert!(
                (got - want).abs() <= 1e-4 * want.max(1e-3),
                "{split} lights, x = {x}: {got} vs {want}"
            );
        }
    }
    // From below the plane: its light does not reach the side seen.
    let s = common::scene(&format!(
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nvfov = 0.001\n[film]\nwidth = 1\nheight = 1\n\
         [render]\nspp = 4\nmax_bounces = 1\n\
         [[material]]\nname = \"d\"\ntype = \"diffuse\"\nalbedo = [0.5, 0.5, 0.5]\n\
         [[mesh]]\nfile = \"{}\"\nmaterial = \"d\"\n\
         [[light]]\ntype = \"directional\"\ndirection = [0, 0, 1]\nirradiance = 4\n",
        quad.display()
    ));
    assert_eq!(common::render(&device, &queue, &s).image().get(0, 0), [0.0; 3]);
    // Misuse: no direction, a zero one, a point light's keys, no irradiance,
    // a negative one, a directional key on a point light.
    for (extra, key) in [
        ("type = \"directional\"\nirradiance = 1", "direction"),
        (
            "type = \"directional\"\nirradiance = 1\ndirection = [0, 0, 0]",
            "direction",
        ),
        (
            "type = \"directional\"\nirradiance = 1\ndirection = [0, 0, -1]\nposition = [0, 0, 1]",
            "position",
        ),
        (
            "type = \"directional\"\nirradiance = 1\ndirection = [0, 0, -1]\npower = 1",
            "power",
        ),
        ("type = \"directional\"\ndirection = [0, 0, -1]", "irradiance"),
        (
            "type = \"directional\"\ndirection = [0, 0, -1]\nirradiance = [1, -1, 1]",
            "irradiance",
        ),
        (
            "type = \"point\"\nposition = [0, 0, 1]\npower = 1\ndirection = [0, 0, -1]",
            "direction",
        ),
        ("type = \"point\"\npower = 1", "position"),
    ] {
        let text = format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[light]]\n{extra}\n");
        let e = caustica::scene::parse(&text, "directional.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("light[0].{key}")), "{extra}: {e}");
        assert!(e.contains("directional.toml"), "{e}");
    }
}

/// Delta lights over the floor, each `light_selection` against the closed
/// form ρ/π·(Σ I·cos θ/d² + E·cos θ): three point lights, a spot light
/// whose cone covers the floor (hard-edged: full intensity within it) and
/// a directional light, nothing to shadow them. Summing every light is
/// noise-free; so is the pick by unshadowed light when the lights are
/// white, since every light then brings the same colour and only
/// visibility is left to chance (none here). With coloured lights both
/// picks reach the closed form within their own noise (the band and the
/// bias each would show are check_strategies'), and the pick by unshadowed
/// light has less noise than the pick by power. The same with each point
/// light split into six (20 lights: their records fetched, not compiled in).
#[test]
fn one_delta_light_a_vertex_reaches_the_closed_form() {
    let Some((device, queue)) = gpu() else { return };
    let dir = Dir::new("delta-lights");
    dir.write("floor.obj", floor_obj());
    let (eye, look_at) = ([0.0, 3.0, 4.5], [0.0, 0.0, 0.0]);
    let spot_at: V = [0.5, 2.0, -0.5];
    let (sun_dir, sun_e): (V, f64) = (norm([0.3, -1.0, 0.2]), 0.8);
    // The spot light's power (that of the point light of its intensity).
    const SPOT_WATTS: f64 = 10.0;
    // Each point light may be given as `copies` lights at one place, each
    // of its power over `copies` (the same closed form): 6 makes 20 lights,
    // more than scene code compiles in, so their records are fetched.
    let render_with = |colours: [V; 4], selection: &str, copies: usize| {
        let points: [V; 3] = [[-1.5, 1.0, 0.5], [2.0, 0.6, -1.0], [0.0, 2.5, 2.5]];
        let powers = [20.0, 6.0, 40.0];
        let mut text = format!(
            "[camera]\nposition = {eye:?}\nlook_at = {look_at:?}\nvfov = {VFOV}\n[film]\nwidth = {W}\nheight = {H}\n\
             [render]\nspp = 256\nfilter = \"point\"\nindirect = false\nlight_selection = \"{selection}\"\n\
             [[material]]\nname = \"floor\"\ntype = \"diffuse\"\nalbedo = {RHO:?}\n\
             [[mesh]]\nfile = \"floor.obj\"\nmaterial = \"floor\"\n"
        );
        for k in 0..3 {
            let power = colours[k].map(|c| c * powers[k] / copies as f64);
            for _ in 0..copies {
                text += &format!(
                    "[[light]]\ntype = \"point\"\nposition = {:?}\npower = {power:?}\n",
                    points[k]
                );
            }
        }
        let spot_power = colours[3].map(|c| c * SPOT_WATTS);
        text += &format!(
            "[[light]]\ntype = \"spot\"\nposition = {spot_at:?}\nlook_at = [0.5, 0.0, -0.5]\ncutoff = 80\nbeam_width = 80\npower = {spot_power:?}\n\
             [[light]]\ntype = \"directional\"\ndirection = {sun_dir:?}\nirradiance = [{sun_e}, {sun_e}, {sun_e}]\n"
        );
        let path = dir.write("scene.toml", text);
        let scene = caustica::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let acc = common::render(&device, &queue, &scene);
        let estimate = estimated_rel_mse(&acc).unwrap();
        // The closed form at each pixel centre's floor point.
        let intensity = |k: usize| {
            colours[k].map(|c| c * if k < 3 { powers[k] } else { SPOT_WATTS } / (4.0 * std::f64::consts::PI))
        };
        let expected: Vec<V> = rays(eye, look_at)
            .into_iter()
            .map(|(o, d)| match floor_hit(o, d) {
                Some((_, p)) => {
                    let mut e = [sun_e * -sun_dir[1]; 3];
                    for (k, at) in points.iter().chain([&spot_at]).enumerate() {
                        let to = sub(*at, p);
                        let d2 = dot(to, to);
                        let cos = to[1] / d2.sqrt();
                        let i = intensity(k);
                        for c in 0..3 {
                            e[c] += i[c] * cos / d2;
                        }
                    }
                    [0, 1, 2].map(|c| RHO[c] / std::f64::consts::PI * e[c])
                }
                None => [0.0; 3],
            })
            .collect();
        let err = rel_mse(&acc.image(), &image_of(expected));
        eprintln!("{selection} {colours:?} x{copies}: relMSE {err:.3e}, estimated {estimate:.3e}");
        (err, estimate)
    };
    let white = [[1.0; 3]; 4];
    let coloured = [[1.0, 0.2, 0.1], [0.1, 1.0, 0.3], [0.3, 0.3, 1.0], [1.0, 1.0, 0.2]];
    let mut noise = Vec::new();
    for copies in [1, 6] {
        for selection in ["all", "importance"] {
            let (err, estimate) = render_with(white, selection, copies);
            // Exact to f32 rounding (a bias of 5% would be ~2.5e-3).
            assert!(
                err < 1e-9 && estimate < 1e-9,
                "{selection}, white lights x{copies}: relMSE {err:.3e}, estimated {estimate:.3e}"
            );
        }
        let (err, estimate) = render_with(coloured, "all", copies);
        assert!(
            err < 1e-9 && estimate < 1e-9,
            "all, coloured lights x{copies}: relMSE {err:.3e}"
        );
        for selection in ["importance", "power"] {
            let (err, estimate) = render_with(coloured, selection, copies);
            let ratio = err / estimate;
            assert!(
                (0.4..=2.5).contains(&ratio),
                "{selection} x{copies}: relMSE {err:.3e} against its noise {estimate:.3e}"
            );
            noise.push((copies, selection, err));
        }
    }
    // noise: (1, importance), (1, power), (6, importance), (6, power).
    // A light split into six at one place changes neither pick's
    // distribution, and the importance pick keeps the numbers' strata: the
    // same number picks a sixth of the light for six times its share, the
    // same image to the rounding of the sums (equal to four digits,
    // measured). 1.5 leaves that rounding room and still fails a one-pass
    // reservoir pick, which had ten times the noise with the six.
    assert!(
        noise[2].2 < 1.5 * noise[0].2,
        "importance pick, lights split in six: {noise:?}"
    );
    assert!(
        noise[0].2 < noise[1].2,
        "the pick by unshadowed light is the less noisy: {noise:?}"
    );
}
