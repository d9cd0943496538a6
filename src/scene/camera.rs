//! Cameras: auto-framing on the bounding sphere, orbit angles about the model's up axis,
//! perspective or orthographic projection. View space is right-handed, y up, looking down -z.

use crate::error::{Error, Result};
use crate::scene::Placement;
use glam::camera::rh::{proj::directx, view::look_at_mat4};
use glam::{Mat4, Vec3};

/// Which model axis points up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UpAxis {
    /// +Y up (OBJ's usual convention).
    #[default]
    Y,
    /// +Z up (CAD and Blender).
    Z,
}

/// Projection of a framed camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Perspective with a vertical field of view in degrees.
    Perspective {
        /// Vertical field of view, degrees.
        fov_y: f32,
    },
    /// Orthographic; `height` world units span the image height.
    Ortho {
        /// World units across the image height.
        height: f32,
    },
}

/// What the user asks of the camera; [`CameraSpec::frame`] turns it into a [`Camera`].
#[derive(Clone, Debug)]
pub struct CameraSpec {
    /// Orbit angle about the up axis, degrees (0 looks at the model's front).
    pub azimuth: f32,
    /// Angle above the horizontal plane, degrees.
    pub elevation: f32,
    /// Distance as a factor of the distance that just fits the bounding sphere.
    pub distance: f32,
    /// Vertical field of view in degrees (perspective).
    pub fov_y: f32,
    /// Orthographic projection; `Some(None)` fits the bounding sphere.
    pub ortho: Option<Option<f32>>,
    /// Model up axis.
    pub up_axis: UpAxis,
    /// Explicit eye, target and up; overrides the orbit.
    pub look_at: Option<(Vec3, Vec3, Vec3)>,
    /// Shift of the framed view across the image, in image heights (x right, y up): the
    /// eye and target move together, so the model slides without turning.
    pub pan: glam::Vec2,
}

impl Default for CameraSpec {
    fn default() -> Self {
        CameraSpec {
            azimuth: 0.0,
            elevation: 0.0,
            distance: 1.0,
            fov_y: 30.0,
            ortho: None,
            up_axis: UpAxis::Y,
            look_at: None,
            pan: glam::Vec2::ZERO,
        }
    }
}

/// A camera ready to render: view transform, projection, clip range and image size.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// World to view.
    pub view: Mat4,
    /// Projection kind.
    pub projection: Projection,
    /// Near clip distance.
    pub near: f32,
    /// Far clip distance.
    pub far: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Camera {
    /// View to clip (wgpu: z in [0, 1]).
    pub fn proj(&self) -> Mat4 {
        let aspect = self.width as f32 / self.height as f32;
        match self.projection {
            Projection::Perspective { fov_y } => {
                directx::perspective(fov_y.to_radians(), aspect, self.near, self.far)
            }
            Projection::Ortho { height } => {
                let (hh, hw) = (height * 0.5, height * 0.5 * aspect);
                directx::orthographic(-hw, hw, -hh, hh, self.near, self.far)
            }
        }
    }

    /// Where a world point lands in the image: (column, row) in pixels, row 0 at the top.
    pub fn project(&self, p: Vec3) -> glam::Vec2 {
        let ndc = self.proj().project_point3(self.view.transform_point3(p));
        glam::Vec2::new((ndc.x + 1.0) * 0.5 * self.width as f32, (1.0 - ndc.y) * 0.5 * self.height as f32)
    }

    /// Size of one pixel in world units at view depth `d` is `d * k.0 + k.1`.
    pub fn pixel_footprint(&self) -> (f32, f32) {
        let h = self.height as f32;
        match self.projection {
            Projection::Perspective { fov_y } => (2.0 * (fov_y.to_radians() * 0.5).tan() / h, 0.0),
            Projection::Ortho { height } => (0.0, height / h),
        }
    }
}

impl CameraSpec {
    /// Frames `points` (the model's vertices) into an image of `width` x `height`: the view
    /// direction comes from the orbit angles (or the explicit eye and target), then the
    /// target is centred on the points' extent across the view and the distance (or the
    /// orthographic height) set so that every point lies inside the frame with a 4% margin.
    pub fn frame(&self, points: &[Vec3], width: u32, height: u32) -> Result<Camera> {
        self.check()?;
        if points.is_empty() {
            return Err(Error::Invalid("camera: nothing to frame".into()));
        }
        let aspect = width as f32 / height as f32;
        let center = points.iter().fold(Vec3::ZERO, |a, p| a + *p) / points.len() as f32;
        let (eye, target, up) = match self.look_at {
            Some(v) => v,
            None => {
                let (dir, up) = self.orbit();
                let basis = Basis::new(dir, up)?;
                let (lo, hi) = basis.extent(points, center);
                let target = center + basis.right * (lo.x + hi.x) * 0.5 + basis.up * (lo.y + hi.y) * 0.5;
                (target + dir * self.fit(&basis, points, target, aspect), target, up)
            }
        };
        let forward = target - eye;
        if forward.length_squared() == 0.0 || forward.cross(up).length_squared() < 1e-12 {
            return Err(Error::Invalid(
                "camera: the eye equals the target, or up is parallel to the view direction".into(),
            ));
        }
        let view = look_at_mat4(eye, target, up);
        // Clip range from the points' depths, so nothing of the model is cut.
        let (zmin, zmax) = points.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), p| {
            let d = -view.transform_point3(*p).z;
            (a.min(d), b.max(d))
        });
        let pad = ((zmax - zmin) * 0.02).max(zmax.abs() * 1e-3).max(1e-6);
        let far = zmax + pad;
        let near = (zmin - pad).max(far * 1e-4);
        let projection = match self.ortho {
            None => Projection::Perspective { fov_y: self.fov_y },
            Some(Some(h)) => Projection::Ortho { height: h },
            Some(None) => {
                let basis = Basis::new((eye - target).normalize(), up)?;
                let (lo, hi) = basis.extent(points, target);
                let half = (lo.x.abs().max(hi.x.abs()) / aspect).max(lo.y.abs().max(hi.y.abs()));
                Projection::Ortho { height: 2.0 * half * MARGIN * self.distance }
            }
        };
        // The pan moves eye and target across the view: depths, and so the clip range, stay.
        let view = match self.pan {
            glam::Vec2::ZERO => view,
            _ => {
                let (eye, target) = self.panned(eye, target, up, projection);
                look_at_mat4(eye, target, up)
            }
        };
        Ok(Camera { view, projection, near, far, width, height })
    }

    /// `eye` and `target` moved by [`CameraSpec::pan`] in the view plane (the model moves
    /// right and up by `pan` image heights at the target's depth).
    fn panned(&self, eye: Vec3, target: Vec3, up: Vec3, projection: Projection) -> (Vec3, Vec3) {
        let forward = (target - eye).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        let view_height = match projection {
            Projection::Ortho { height } => height,
            Projection::Perspective { fov_y } => {
                2.0 * (target - eye).length() * (fov_y.to_radians() * 0.5).tan()
            }
        };
        let shift = (right * -self.pan.x + up * -self.pan.y) * view_height;
        (eye + shift, target + shift)
    }

    /// The same camera for a mesh moved by `placement`: an explicit eye and target, and an
    /// orthographic height, move with the model.
    pub fn placed(&self, placement: &Placement) -> CameraSpec {
        let look_at =
            self.look_at.map(|(eye, target, up)| (placement.point(eye), placement.point(target), up));
        let ortho = self.ortho.map(|h| h.map(|h| placement.length(h)));
        CameraSpec { look_at, ortho, ..self.clone() }
    }

    /// Distance from `target` at which every point fits the perspective frame.
    fn fit(&self, basis: &Basis, points: &[Vec3], target: Vec3, aspect: f32) -> f32 {
        let ty = (self.fov_y.to_radians() * 0.5).tan() / MARGIN;
        let tx = ty * aspect;
        let d = points
            .iter()
            .map(|p| {
                let q = basis.local(*p - target);
                (q.z + q.x.abs() / tx).max(q.z + q.y.abs() / ty)
            })
            .fold(0.0f32, f32::max);
        let extent = points.iter().map(|p| p.distance(target)).fold(0.0f32, f32::max);
        // An orthographic camera still needs to stand outside the model.
        let d = if self.ortho.is_some() { 2.0 * extent + 1.0 } else { d * self.distance };
        d.max(extent * 1e-3 + f32::MIN_POSITIVE)
    }

    fn check(&self) -> Result<()> {
        let ok = |v: f32| v.is_finite();
        crate::settings::check_range("camera.fov", self.fov_y)?;
        if !(self.distance > 0.0 && ok(self.distance)) {
            return Err(Error::Invalid(format!("--distance {} must be a positive factor", self.distance)));
        }
        if let Some(Some(h)) = self.ortho {
            if !(h > 0.0 && ok(h)) {
                return Err(Error::Invalid(format!("--ortho-height {h} must be positive")));
            }
        }
        if !ok(self.azimuth) || !ok(self.elevation) {
            return Err(Error::Invalid("--azimuth and --elevation must be finite".into()));
        }
        Ok(())
    }

    /// Unit direction from the target to the eye, and the up vector, in model space.
    fn orbit(&self) -> (Vec3, Vec3) {
        let (az, el) = (self.azimuth.to_radians(), self.elevation.clamp(-89.9, 89.9).to_radians());
        let (h, vert) = (el.cos(), el.sin());
        match self.up_axis {
            UpAxis::Y => (Vec3::new(az.sin() * h, vert, az.cos() * h), Vec3::Y),
            UpAxis::Z => (Vec3::new(az.sin() * h, -az.cos() * h, vert), Vec3::Z),
        }
    }
}

/// Frame margin: points fill at most 1/MARGIN of each image axis.
const MARGIN: f32 = 1.04;

/// The camera's axes in model space: right, up, and `back` (from the target to the eye).
struct Basis {
    right: Vec3,
    up: Vec3,
    back: Vec3,
}

impl Basis {
    fn new(back: Vec3, up: Vec3) -> Result<Basis> {
        let right = up
            .cross(back)
            .try_normalize()
            .ok_or_else(|| Error::Invalid("camera: up is parallel to the view direction".into()))?;
        Ok(Basis { right, up: back.cross(right), back })
    }

    fn local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.right), v.dot(self.up), v.dot(self.back))
    }

    /// Smallest and largest (right, up) coordinates of the points around `origin`.
    fn extent(&self, points: &[Vec3], origin: Vec3) -> (glam::Vec2, glam::Vec2) {
        points.iter().fold(
            (glam::Vec2::splat(f32::INFINITY), glam::Vec2::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| {
                let q = self.local(*p - origin).truncate();
                (lo.min(q), hi.max(q))
            },
        )
    }
}
