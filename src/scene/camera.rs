//! The camera (pinhole, or a thin lens for depth of field) and the
//! image-plane basis the shader uses.

use glam::Vec3;

/// A perspective camera with a vertical field of view (Mitsuba's
/// `fov_axis='y'`): a pinhole when `aperture` is 0, else a thin lens of that
/// radius focused at `focus_distance` (Mitsuba's `thinlens` with
/// `aperture_radius` and `focus_distance`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub position: Vec3,
    pub look_at: Vec3,
    pub up: Vec3,
    /// Vertical field of view in degrees, strictly between 0 and 180.
    pub vfov: f32,
    /// Radius of the lens in scene units (0: pinhole).
    pub aperture: f32,
    /// Distance along the view direction of the plane in focus.
    pub focus_distance: f32,
}

/// World-space vectors spanning the image plane at unit distance: a pixel at
/// normalised screen coordinates (sx, sy) in [-1, 1] looks along
/// `forward + sx * right + sy * up` (sy = +1 is the top row).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraBasis {
    pub origin: Vec3,
    pub forward: Vec3,
    /// Right, scaled by tan(vfov/2) · aspect.
    pub right: Vec3,
    /// Up (orthogonalised), scaled by tan(vfov/2).
    pub up: Vec3,
}

impl Camera {
    /// The image-plane basis for `film`: its aspect ratio, and for a crop
    /// window the basis of the full film remapped so that the window's
    /// own screen coordinates (-1 to 1 across it) reach the window's part
    /// of the full film's image plane: `right` and `up` scaled by the
    /// window's share of the film, `forward` moved to the window's centre
    /// (its component along the view stays 1, so a thin lens still
    /// focuses on the same plane).
    pub fn film_basis(&self, film: &super::Film) -> CameraBasis {
        let Some(c) = film.crop else {
            return self.basis(film.width as f32 / film.height as f32);
        };
        let (w, h) = (film.width as f32, film.height as f32);
        let (fw, fh) = (c.full_width as f32, c.full_height as f32);
        let full = self.basis(fw / fh);
        let ox = (w + 2.0 * c.x as f32) / fw - 1.0;
        let oy = 1.0 - (h + 2.0 * c.y as f32) / fh;
        CameraBasis {
            origin: full.origin,
            forward: full.forward + ox * full.right + oy * full.up,
            right: full.right * (w / fw),
            up: full.up * (h / fh),
        }
    }

    /// Builds the image-plane basis for an image of the given aspect ratio
    /// (width / height). The scene loader has already rejected degenerate
    /// cameras (up parallel to the view direction, fov out of range).
    pub fn basis(&self, aspect: f32) -> CameraBasis {
        let forward = (self.look_at - self.position).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        let tan_half = (self.vfov.to_radians() * 0.5).tan();
        CameraBasis {
            origin: self.position,
            forward,
            right: right * tan_half * aspect,
            up: up * tan_half,
        }
    }
}
