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
