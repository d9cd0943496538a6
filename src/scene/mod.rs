//! The scene: a triangle mesh with per-corner normals and the camera that looks at it.

pub mod camera;
pub mod formats;
pub mod mesh;
pub mod normal_image;
pub mod normals;
pub mod procedural;
pub mod subdivide;

pub use camera::{Camera, CameraSpec, Projection, UpAxis};
pub use mesh::{Mesh, Placement};
pub use normals::NormalMode;
pub use subdivide::Subdivide;
