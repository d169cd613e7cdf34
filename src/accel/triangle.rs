//! Watertight ray/triangle intersection (Woop, Benthin, Wald, "Watertight
//! Ray/Triangle Intersection", JCGT 2(1), 2013): the triangle is moved into a
//! ray-aligned frame by a permutation and shear, and the three edge functions
//! are evaluated on the 2D projections. Shared edges give bit-identical edge
//! values for both triangles, so no ray slips between them. This CPU twin is
//! the same arithmetic as `intersect_triangle` in shaders/lib/triangle.wgsl.

use glam::Vec3;

/// Per-ray constants: the axis of largest |direction| becomes z.
#[derive(Clone, Copy, Debug)]
pub struct RayFrame {
    pub origin: Vec3,
    pub k: [usize; 3],
    pub shear: Vec3,
}

impl RayFrame {
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        let a = dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keep the winding: swap x and y when the z direction is negative.
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        RayFrame {
            origin,
            k: [kx, ky, kz],
            shear: Vec3::new(dir[kx] / dir[kz], dir[ky] / dir[kz], 1.0 / dir[kz]),
        }
    }
}

/// Distance and barycentrics (of v1, v2) of the hit in (0, t_max), or `None`.
pub fn intersect(r: &RayFrame, v0: Vec3, v1: Vec3, v2: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
    let [kx, ky, kz] = r.k;
    let (a, b, c) = (v0 - r.origin, v1 - r.origin, v2 - r.origin);
    let s = r.shear;
    let (ax, ay) = (a[kx] - s.x * a[kz], a[ky] - s.y * a[kz]);
    let (bx, by) = (b[kx] - s.x * b[kz], b[ky] - s.y * b[kz]);
    let (cx, cy) = (c[kx] - s.x * c[kz], c[ky] - s.y * c[kz]);
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let (az, bz, cz) = (s.z * a[kz], s.z * b[kz], s.z * c[kz]);
    let t = u * az + v * bz + w * cz;
    // t/det in (0, t_max), compared without dividing (signs follow det).
    if det < 0.0 && (t >= 0.0 || t <= t_max * det) || det > 0.0 && (t <= 0.0 || t >= t_max * det) {
        return None;
    }
    let inv = 1.0 / det;
    Some((t * inv, v * inv, w * inv))
}
