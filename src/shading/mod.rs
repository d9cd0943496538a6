//! **shading** (Section 6.1): environment maps and their pre-sampled lights ([`mod@env`]), the
//! Ashikhmin–Shirley BRDF and materials ([`brdf`]), and Eq. 2, the warped reflected
//! radiance per pixel: the GPU pass ([`gpu`], `shaders/shading.wgsl`) and its CPU twin
//! ([`mod@cpu`]).
//!
//! L'(p → e) = Σ_lights ρ(e, W⁻¹(ℓ')) ⟨n · W⁻¹(ℓ')⟩ E(ℓ') J(ℓ'), where E is a light's power and
//! both ℓ' and W⁻¹(ℓ') must lie in the hemisphere around n. Mirror and glass look the
//! environment up at the warped reflected and refracted directions instead (Eq. 1).

pub mod brdf;
pub mod cpu;
pub mod env;
pub mod gpu;

pub use brdf::Material;
pub use env::{Environment, Light};
pub use gpu::{GpuEnv, ShadingPass};

use crate::scene::{Camera, Projection, UpAxis};
use glam::{Mat3, Vec2, Vec3};

/// The environment frame from world space: the map's y axis is the model's up axis, and
/// the map turns by `rotate` degrees about it.
pub fn env_from_world(up: UpAxis, rotate: f32) -> Mat3 {
    let axes = match up {
        UpAxis::Y => Mat3::IDENTITY,
        // World (x, y, z) with z up → environment (x, z, −y).
        UpAxis::Z => Mat3::from_cols(Vec3::X, -Vec3::Z, Vec3::Y),
    };
    Mat3::from_rotation_y(-rotate.to_radians()) * axes
}

/// What the shading needs besides the G-buffer and the descriptor.
#[derive(Clone, Copy, Debug)]
pub struct ShadeParams {
    /// Warp magnitude α (0: no warping).
    pub alpha: f32,
    /// The material.
    pub material: Material,
    /// Rotation from view space to the environment frame.
    pub env_from_view: Mat3,
    /// Orthographic projection (the eye direction is then +z everywhere).
    pub ortho: bool,
    /// tan(fov_y / 2) of a perspective camera.
    pub tan_half: f32,
    /// Width / height.
    pub aspect: f32,
    /// The whole frame's size in pixels (the eye direction through a pixel depends on it).
    pub frame: (u32, u32),
    /// Where the shaded G-buffer starts in the frame: (0, 0), or a tile's window.
    pub origin: (u32, u32),
    /// The radiance of a uniform sky ([`Environment::constant`]): its diffuse lobe is then
    /// integrated in closed form ([`brdf::diffuse_under_uniform_sky`], the unwarped integral)
    /// instead of through the lights, which keep the specular lobe. Under a uniform sky the
    /// warp only drops the light whose W⁻¹ falls below the horizon (J keeps each solid
    /// angle's light); `--ao warped` carries exactly that term, with visibility. The 54
    /// pre-sampled lights approximated it badly: at α = 0.4 they left a mottled pattern of
    /// the warp on a white diffuse model.
    pub sky: Option<Vec3>,
}

impl ShadeParams {
    /// Parameters for `camera`, with the environment frame `env_from_world`.
    pub fn new(alpha: f32, material: Material, camera: &Camera, env_from_world: Mat3) -> ShadeParams {
        let view_rot = Mat3::from_mat4(camera.view);
        let (ortho, tan_half) = match camera.projection {
            Projection::Ortho { .. } => (true, 0.0),
            Projection::Perspective { fov_y } => (false, (fov_y.to_radians() * 0.5).tan()),
        };
        ShadeParams {
            alpha,
            material,
            env_from_view: env_from_world * view_rot.transpose(),
            ortho,
            tan_half,
            aspect: camera.width as f32 / camera.height as f32,
            frame: (camera.width, camera.height),
            origin: (0, 0),
            sky: None,
        }
    }

    /// The same parameters for the G-buffer of `window` of the frame.
    pub fn in_window(self, window: crate::tiles::Rect) -> ShadeParams {
        ShadeParams { origin: (window.x, window.y), ..self }
    }

    /// The lights turned into view space.
    pub fn view_lights(&self, lights: &[Light]) -> Vec<Light> {
        let view_from_env = self.env_from_view.transpose();
        lights.iter().map(|l| Light { dir: (view_from_env * l.dir).normalize(), power: l.power }).collect()
    }

    /// Direction towards the camera through the centre of pixel (x, y) of the shaded
    /// G-buffer (which starts at `origin` in the frame).
    pub fn eye(&self, x: u32, y: u32) -> Vec3 {
        if self.ortho {
            return Vec3::Z;
        }
        let (x, y, (w, h)) = (x + self.origin.0, y + self.origin.1, self.frame);
        let ndc = Vec2::new((x as f32 + 0.5) / w as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / h as f32 * 2.0);
        -Vec3::new(ndc.x * self.tan_half * self.aspect, ndc.y * self.tan_half, -1.0).normalize()
    }
}
