//! [`Engine`]: a device and every compiled pipeline, built once and reused for every frame
//! (a batch or a turntable compiles no shader twice).

use crate::analysis::{AnalysisParams, AnalysisPasses, Descriptor};
use crate::error::{Error, Result};
use crate::gbuffer::{GBufferPass, GpuGBuffer, GpuMesh};
use crate::gpu::{BackendChoice, Gpu};
use crate::occlusion::bvh::Bvh;
use crate::occlusion::gpu::{GpuBvh, OcclusionPass};
use crate::scene::{Camera, Mesh, NormalMode};
use crate::shading::ShadingPass;
use crate::stylize::contrast::ContrastPass;
use crate::stylize::quantize::QuantizePass;
use crate::tiles::Rect;
use crate::view::shaded::gpu::ShadedPass;
use std::sync::{Arc, Mutex, OnceLock};

/// Largest image side accepted whatever the adapter says (memory: 16384² × 56 bytes ≈ 15 GB).
pub const MAX_SIDE: u32 = 16384;

/// Bytes one pixel of a frame costs, all buffers and read-backs together (measured from the
/// passes' buffers; see `check_size`; a diffusion pyramid adds about 20 more on either
/// twin, which this leaves room for).
pub const FRAME_BYTES_PER_PIXEL: u64 = 200;
/// What one tile of a frame cut into tiles holds (host and device together) unless its halo
/// or the picture (`pipeline::tiled`: a tile may hold as much as the picture) asks for
/// more, the raster's scratch block ([`crate::gbuffer::SCRATCH_BYTES`]) included: 512 MiB
/// (windows of 1448 pixels a side beside the block) keep an 8192 x 8192 curvature view
/// under 1 GB.
pub const TILE_MEMORY: u64 = 512 << 20;

/// A GPU device with the gbuffer and analysis pipelines.
pub struct Engine {
    /// The device.
    pub gpu: Gpu,
    gbuffer: GBufferPass,
    analysis: AnalysisPasses,
    /// Eq. 2.
    pub shading: ShadingPass,
    /// Eq. 3.
    pub contrast: ContrastPass,
    /// Winnemöller quantization.
    pub quantize: QuantizePass,
    /// Radiance to the picture on the device (frames that stay on the GPU).
    pub shaded: ShadedPass,
    /// Ambient occlusion by rays against the mesh.
    pub occlusion: OcclusionPass,
    /// The last mesh prepared, so a turntable or a batch of styles loads, subdivides and
    /// uploads a model once.
    mesh_cache: LastMade<PreparedMesh>,
    /// The last environment prepared (loaded, exposed, median-cut, uploaded: 12–35 ms).
    env_cache: LastMade<PreparedEnv>,
    /// Who hears how far long stages (path tracing) have come.
    progress: std::sync::Mutex<Option<Progress>>,
}

/// A listener for long stages: the stage's name, work done and work in all (the same unit).
pub type Progress = Arc<dyn Fn(&str, u64, u64) + Send + Sync>;

/// An environment ready to shade with, and the warnings its loading gave.
pub struct PreparedEnv {
    /// The uploaded map and its lights.
    pub env: crate::shading::GpuEnv,
    /// Warnings for the user (clamped texels).
    pub warnings: Vec<String>,
    /// The map on the host, kept for jobs that trace paths (their escaping rays look it up).
    pub map: Option<crate::shading::Environment>,
}

/// The value made last and its key: made again only when the key changes.
struct LastMade<T>(Mutex<Option<(String, Arc<T>)>>);

impl<T> LastMade<T> {
    fn new() -> Self {
        LastMade(Mutex::new(None))
    }

    fn get(&self, key: String, make: impl FnOnce() -> Result<T>) -> Result<Arc<T>> {
        let mut cache = self.0.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((k, m)) = cache.as_ref() {
            if *k == key {
                return Ok(m.clone());
            }
        }
        let m = Arc::new(make()?);
        *cache = Some((key, m.clone()));
        Ok(m)
    }
}

/// A model ready to view: uploaded to the GPU, with the points framing uses.
pub struct PreparedMesh {
    /// The uploaded corners.
    pub mesh: GpuMesh,
    /// The vertices faces use, for camera framing (moved like the mesh).
    pub points: Vec<glam::Vec3>,
    /// How the mesh was moved before upload ([`crate::scene::Mesh::placed`]).
    pub placement: crate::scene::Placement,
    /// The mesh it came from when that was in memory: held, so that its address (the cache
    /// key) cannot name another mesh while this one is cached.
    pub source: Option<Arc<crate::scene::Mesh>>,
    /// The uploaded mesh (moved, subdivided), for rays: ambient occlusion and paths.
    pub surface: crate::scene::Mesh,
    /// How its normals and colours were made for the upload (the paths' hits repeat it).
    look: (crate::scene::NormalMode, Option<glam::Vec3>),
    bvh: OnceLock<Bvh>,
    shading: OnceLock<SurfaceShading>,
    gpu_bvh: OnceLock<Result<GpuBvh>>,
}

/// What the G-buffer shades a mesh with, per face corner (`3 * faces.len()` each).
pub struct SurfaceShading {
    /// Unit shading normals (world space).
    pub normals: Vec<glam::Vec3>,
    /// Linear base colours.
    pub colors: Vec<glam::Vec3>,
}

impl PreparedMesh {
    /// A prepared mesh of the moved, subdivided `mesh`, uploaded as `gpu` with normals and
    /// colour `look`.
    pub fn new(
        mesh: crate::scene::Mesh,
        (gpu, look): (GpuMesh, (crate::scene::NormalMode, Option<glam::Vec3>)),
        placement: crate::scene::Placement,
        source: Option<Arc<crate::scene::Mesh>>,
    ) -> PreparedMesh {
        PreparedMesh {
            points: mesh.referenced_positions(),
            mesh: gpu,
            placement,
            source,
            surface: mesh,
            look,
            bvh: OnceLock::new(),
            shading: OnceLock::new(),
            gpu_bvh: OnceLock::new(),
        }
    }

    /// The BVH of the surface, built on first use and kept (a turntable builds it once).
    pub fn bvh(&self) -> &Bvh {
        self.bvh.get_or_init(|| {
            let t = std::time::Instant::now();
            let bvh = Bvh::build(&self.surface.positions, &self.surface.faces);
            log::info!("bvh of {} triangles: {:.1} ms", bvh.len(), t.elapsed().as_secs_f64() * 1e3);
            bvh
        })
    }

    /// The normals and base colours at the surface's corners, as the G-buffer has them,
    /// made on first use (what a path sees where it meets the mesh).
    pub fn shading(&self) -> &SurfaceShading {
        self.shading.get_or_init(|| SurfaceShading {
            normals: crate::scene::normals::corner_normals(&self.surface, self.look.0),
            colors: crate::gbuffer::corner_colors(&self.surface, self.look.1),
        })
    }

    /// The BVH on the device, uploaded on first use; an error where it does not fit.
    pub fn gpu_bvh(&self, gpu: &Gpu) -> std::result::Result<&GpuBvh, &Error> {
        self.gpu_bvh.get_or_init(|| GpuBvh::upload(gpu, self.bvh())).as_ref()
    }
}

impl Engine {
    /// Opens a device and compiles the pipelines.
    pub fn new(choice: BackendChoice) -> Result<Engine> {
        Ok(Self::with_gpu(Gpu::new(choice)?))
    }

    /// Compiles the pipelines on an existing device.
    pub fn with_gpu(gpu: Gpu) -> Engine {
        let gbuffer = GBufferPass::new(&gpu);
        let analysis = AnalysisPasses::new(&gpu);
        let shading = ShadingPass::new(&gpu);
        let contrast = ContrastPass::new(&gpu);
        let quantize = QuantizePass::new(&gpu);
        let shaded = ShadedPass::new(&gpu);
        let occlusion = OcclusionPass::new(&gpu);
        Engine {
            gpu,
            gbuffer,
            analysis,
            shading,
            contrast,
            quantize,
            shaded,
            occlusion,
            mesh_cache: LastMade::new(),
            env_cache: LastMade::new(),
            progress: std::sync::Mutex::new(None),
        }
    }

    /// Sets (or, with `None`, removes) the listener of long stages' progress.
    pub fn set_progress(&self, listener: Option<Progress>) {
        *self.progress.lock().unwrap_or_else(|e| e.into_inner()) = listener;
    }

    /// The listener of long stages' progress, if any.
    pub fn progress(&self) -> Option<Progress> {
        self.progress.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Checks an image size against the device's limits and lightwarp's memory budget.
    pub fn check_size(&self, width: u32, height: u32) -> Result<()> {
        self.check_sides(width, height)?;

        // Largest single buffer: the descriptor's 16-byte texels.
        let bytes = width as u64 * height as u64 * 16;
        let limit = self.gpu.device.limits().max_storage_buffer_binding_size;
        if bytes > limit {
            return Err(Error::Invalid(format!(
                "--size {width}x{height} needs {} MiB buffers, more than this adapter allows ({} MiB)",
                bytes >> 20,
                limit >> 20
            )));
        }
        // Everything a frame holds at once, GPU and CPU side: G-buffer 16 + albedo 8 + depth
        // 4, descriptor 16 + 2 x 16 state + 16 curvature, radiance 16, and their read-backs.
        let total = width as u64 * height as u64 * FRAME_BYTES_PER_PIXEL;
        crate::files::check_budget((width, height), total, "one frame")
    }

    /// Checks an image's sides: at least one pixel, at most the adapter's largest image side
    /// (a frame's viewport, whose tiles hold parts of it).
    pub fn check_sides(&self, width: u32, height: u32) -> Result<()> {
        let max = self.gpu.max_image_side().min(MAX_SIDE);
        if width == 0 || height == 0 {
            return Err(Error::Invalid(format!(
                "--size {width}x{height}: both sides must be at least 1 pixel"
            )));
        }
        if width > max || height > max {
            return Err(Error::Invalid(format!(
                "--size {width}x{height} exceeds this adapter's largest image side ({max} pixels)"
            )));
        }
        Ok(())
    }

    /// The side of the largest square window a pass holds in `memory` bytes (and the
    /// memory budget), its descriptor's buffer under the adapter's binding limit.
    pub fn largest_window(&self, memory: u64) -> Result<u32> {
        let binding = self.gpu.device.limits().max_storage_buffer_binding_size / 16;
        let memory = crate::files::memory_budget()?.min(memory) / FRAME_BYTES_PER_PIXEL;
        let side = (binding.min(memory) as f64).sqrt() as u32;
        Ok(side.min(self.gpu.max_image_side()).min(MAX_SIDE))
    }

    /// The prepared mesh for `key`, made by `make` unless it is the one made last.
    pub fn prepared_mesh(
        &self,
        key: String,
        make: impl FnOnce() -> Result<PreparedMesh>,
    ) -> Result<Arc<PreparedMesh>> {
        self.mesh_cache.get(key, make)
    }

    /// The prepared environment for `key`, made by `make` unless it is the one made last.
    pub fn prepared_env(
        &self,
        key: String,
        make: impl FnOnce() -> Result<PreparedEnv>,
    ) -> Result<Arc<PreparedEnv>> {
        self.env_cache.get(key, make)
    }

    /// Uploads a mesh for rendering; `color` overrides its base colour.
    pub fn upload_mesh(
        &self,
        mesh: &Mesh,
        normals: NormalMode,
        color: Option<glam::Vec3>,
    ) -> Result<GpuMesh> {
        GpuMesh::upload(&self.gpu, mesh, normals, color)
    }

    /// Rasterizes the G-buffer.
    pub fn gbuffer(&self, mesh: &GpuMesh, camera: &Camera) -> Result<GpuGBuffer> {
        self.gbuffer_window(mesh, camera, Rect::whole(camera.width, camera.height))
    }

    /// Frees the block that windows of a frame larger than one block are drawn in (kept
    /// from window to window of a frame, [`crate::gbuffer::SCRATCH_BYTES`]).
    pub fn release_raster_scratch(&self) {
        self.gbuffer.release_scratch();
    }

    /// Rasterizes the `window` of the G-buffer (a tile's, [`crate::tiles`]).
    pub fn gbuffer_window(&self, mesh: &GpuMesh, camera: &Camera, window: Rect) -> Result<GpuGBuffer> {
        self.check_size(window.w, window.h)?;
        Ok(self.gbuffer.render_window(&self.gpu, mesh, camera, window))
    }

    /// Runs the descriptor on a G-buffer, leaving it on the GPU.
    pub fn analyse(
        &self,
        gb: &GpuGBuffer,
        params: &AnalysisParams,
        timing: Option<&crate::gpu::timer::Timing>,
    ) -> Result<crate::analysis::GpuDescriptor> {
        self.analysis.run(&self.gpu, gb, params, timing)
    }

    /// Runs the descriptor and reads it back.
    pub fn descriptor(&self, gb: &GpuGBuffer, params: &AnalysisParams) -> Result<Descriptor> {
        self.analyse(gb, params, None)?.download(&self.gpu)
    }
}
