//! **gbuffer**: view-space unit normals, linear view depth and coverage for every pixel.
//!
//! On the GPU the G-buffer is an `Rgba32Uint` texture holding the bits of
//! `(nx, ny, nz, depth)` as f32; depth 0 marks background. Image inputs (normal maps)
//! produce the same texture through [`GpuGBuffer::upload`], without a rasterizer.
//! Rows run downwards (row 0 is the top of the picture); vectors are in view space (y up).

use crate::error::{Error, Result};
use crate::gpu::{compute, readback, Gpu};
use crate::scene::{normals, Camera, Mesh, NormalMode};
use crate::tiles::Rect;
use bytemuck::{Pod, Zeroable};
use half::slice::HalfFloatSliceExt;
use wgpu::util::DeviceExt;

/// Texture format of the G-buffer on the GPU.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Uint;
/// Texture format of the albedo target (renderable on every backend).
pub const ALBEDO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Base colour where a mesh has none and no `--color` is given (linear).
pub const DEFAULT_ALBEDO: [f32; 3] = [0.8, 0.8, 0.8];

/// A G-buffer on the CPU: `(nx, ny, nz, depth)` per pixel, row 0 at the top.
#[derive(Clone, Debug)]
pub struct GBuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// View-space unit normal and linear view depth (0 = background), row-major.
    pub texels: Vec<[f32; 4]>,
    /// Linear base colour (RGB, alpha 1 on the surface).
    pub albedo: Vec<[f32; 4]>,
    /// World size of a pixel at depth `d` is `d * footprint.0 + footprint.1`.
    pub footprint: (f32, f32),
}

impl GBuffer {
    /// The pixels of `inner` (a rectangle of the frame, inside `window`) of this G-buffer,
    /// which holds `window`.
    pub fn crop(&self, window: &crate::tiles::Rect, inner: &crate::tiles::Rect) -> GBuffer {
        GBuffer {
            width: inner.w,
            height: inner.h,
            texels: window.crop(&self.texels, inner),
            albedo: window.crop(&self.albedo, inner),
            footprint: self.footprint,
        }
    }

    /// Depths and footprints scaled back to the model's units, for a G-buffer rendered of a
    /// mesh moved by `placement`.
    pub fn in_model_units(mut self, placement: &crate::scene::Placement) -> GBuffer {
        self.texels.iter_mut().for_each(|t| t[3] = placement.model_length(t[3]));
        self.footprint.1 = placement.model_length(self.footprint.1);
        self
    }

    /// An empty (all background) G-buffer.
    pub fn new(width: u32, height: u32, footprint: (f32, f32)) -> Self {
        let n = (width * height) as usize;
        GBuffer { width, height, texels: vec![[0.0; 4]; n], albedo: vec![[0.0; 4]; n], footprint }
    }

    /// A G-buffer from a function of the pixel centre in view-plane pixel units: origin at
    /// the image centre, x right, y *up*. `f` returns the view-space normal and depth, or
    /// `None` for background. This is where rows (down) meet view space (up).
    pub fn from_fn(
        width: u32,
        height: u32,
        footprint: (f32, f32),
        f: impl Fn(glam::Vec2) -> Option<(glam::Vec3, f32)>,
    ) -> Self {
        let mut gb = Self::new(width, height, footprint);
        for (i, (t, a)) in gb.texels.iter_mut().zip(&mut gb.albedo).enumerate() {
            let (col, row) = ((i as u32 % width) as f32, (i as u32 / width) as f32);
            let p = glam::Vec2::new(col + 0.5 - width as f32 * 0.5, height as f32 * 0.5 - row - 0.5);
            if let Some((n, d)) = f(p) {
                let n = n.normalize();
                *t = [n.x, n.y, n.z, d];
                *a = [DEFAULT_ALBEDO[0], DEFAULT_ALBEDO[1], DEFAULT_ALBEDO[2], 1.0];
            }
        }
        gb
    }

    /// Whether pixel `i` shows a surface.
    pub fn covered(&self, i: usize) -> bool {
        self.texels[i][3] > 0.0
    }
}

/// A G-buffer on the GPU.
pub struct GpuGBuffer {
    /// The `Rgba32Uint` texture.
    pub texture: wgpu::Texture,
    /// The linear base colour, `Rgba16Float`.
    pub albedo: wgpu::Texture,
    /// See [`GBuffer::footprint`].
    pub footprint: (f32, f32),
}

impl GpuGBuffer {
    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.texture.width()
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.texture.height()
    }

    fn create(gpu: &Gpu, width: u32, height: u32, footprint: (f32, f32)) -> Self {
        let target = |label, format| {
            gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            })
        };
        GpuGBuffer {
            texture: target("lightwarp.gbuffer", FORMAT),
            albedo: target("lightwarp.gbuffer.albedo", ALBEDO_FORMAT),
            footprint,
        }
    }

    /// Uploads a CPU G-buffer (synthetic inputs, normal images), albedo included.
    pub fn upload(gpu: &Gpu, gb: &GBuffer) -> Self {
        let out = Self::create(gpu, gb.width, gb.height, gb.footprint);
        let write = |texture: &wgpu::Texture, bytes: &[u8], texel: u32| {
            gpu.queue.write_texture(
                texture.as_image_copy(),
                bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(gb.width * texel),
                    rows_per_image: None,
                },
                texture.size(),
            )
        };
        write(&out.texture, bytemuck::cast_slice(&gb.texels), compute::TEXEL_BYTES as u32);
        let mut albedo = vec![half::f16::ZERO; 4 * gb.albedo.len()];
        albedo.convert_from_f32_slice(gb.albedo.as_flattened());
        write(&out.albedo, bytemuck::cast_slice(&albedo), 8);
        // Written texels wait in staging memory for the next submission, and a frame whose
        // passes run on the host submits none: each tile of a normal image kept 85 MB
        // (7.5 GB at 8192²). Submitting now sends them, and waiting frees the staging.
        gpu.queue.submit(std::iter::empty());
        gpu.wait();
        out
    }

    /// The `w` x `h` pixels from (`x`, `y`) as a G-buffer of their own (copied on the
    /// device, bit for bit).
    pub fn cropped(&self, gpu: &Gpu, (x, y): (u32, u32), (w, h): (u32, u32)) -> Self {
        let out = Self::create(gpu, w, h, self.footprint);
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        for (from, to) in [(&self.texture, &out.texture), (&self.albedo, &out.albedo)] {
            enc.copy_texture_to_texture(
                wgpu::TexelCopyTextureInfo { origin: wgpu::Origin3d { x, y, z: 0 }, ..from.as_image_copy() },
                to.as_image_copy(),
                wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            );
        }
        gpu.queue.submit([enc.finish()]);
        out
    }

    /// Reads the G-buffer back.
    pub fn download(&self, gpu: &Gpu) -> Result<GBuffer> {
        let halves = readback::read_texture::<[half::f16; 4]>(gpu, &self.albedo)?;
        let mut albedo = vec![[0.0; 4]; halves.len()];
        halves.as_flattened().convert_to_f32_slice(albedo.as_flattened_mut());
        Ok(GBuffer { albedo, ..self.download_surface(gpu)? })
    }

    /// Reads back the normals and depths only, with no albedo: what the descriptor reads.
    pub fn download_surface(&self, gpu: &Gpu) -> Result<GBuffer> {
        Ok(GBuffer {
            width: self.width(),
            height: self.height(),
            texels: readback::read_texture(gpu, &self.texture)?,
            albedo: vec![],
            footprint: self.footprint,
        })
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    color: [f32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct CameraUniform {
    view: [[f32; 4]; 4],
    proj: [[f32; 4]; 4],
}

crate::mirrors_wgsl!(
    MIRROR,
    CameraUniform,
    128,
    "Camera",
    "gbuffer.wgsl",
    include_str!("../shaders/gbuffer.wgsl")
);

/// A mesh uploaded for rasterization: one vertex per face corner (normals may be split).
pub struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

/// The base colour of each face corner (`3 * faces.len()`): `color` when given, else the
/// mesh's own (vertex colours or MTL Kd), else [`DEFAULT_ALBEDO`].
pub fn corner_colors(mesh: &Mesh, color: Option<glam::Vec3>) -> Vec<glam::Vec3> {
    let fallback = color.unwrap_or(glam::Vec3::from(DEFAULT_ALBEDO));
    match (&mesh.colors, color) {
        (Some(c), None) => c.iter().flatten().map(|&c| if c.is_finite() { c } else { fallback }).collect(),
        _ => vec![fallback; mesh.faces.len() * 3],
    }
}

impl GpuMesh {
    /// Uploads `mesh` with normals made by `mode`. The base colour is `color` when given,
    /// else the mesh's own (vertex colours or MTL Kd), else [`DEFAULT_ALBEDO`].
    pub fn upload(gpu: &Gpu, mesh: &Mesh, mode: NormalMode, color: Option<glam::Vec3>) -> Result<Self> {
        let corner_n = normals::corner_normals(mesh, mode);
        let colors = corner_colors(mesh, color);
        let corners = mesh.faces.iter().flatten().zip(&corner_n).enumerate().map(|(c, (&i, n))| {
            let v = Vertex {
                position: mesh.positions[i as usize].to_array(),
                normal: n.to_array(),
                color: colors[c].to_array(),
            };
            (i, v)
        });
        let (vertices, indices) = shared_corners(mesh.positions.len(), corners);
        let bytes = (vertices.len() * std::mem::size_of::<Vertex>()).max(indices.len() * 4) as u64;
        if bytes > gpu.device.limits().max_buffer_size {
            return Err(Error::Invalid(format!(
                "the mesh is too large for this GPU ({} triangles)",
                mesh.faces.len()
            )));
        }
        let buffer = |label, contents: &[u8], usage| {
            gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        Ok(GpuMesh {
            vertices: buffer(
                "lightwarp.gbuffer.vertices",
                bytemuck::cast_slice(&vertices),
                wgpu::BufferUsages::VERTEX,
            ),
            indices: buffer(
                "lightwarp.gbuffer.indices",
                bytemuck::cast_slice(&indices),
                wgpu::BufferUsages::INDEX,
            ),
            count: indices.len() as u32,
        })
    }
}

/// Corners `(position index, vertex)` as vertices and an index per corner: corners of one
/// position with the same bits share a vertex. A smooth mesh then uploads one vertex per
/// position (a sixth of its corners; 3.4M triangles: 61 MB instead of 365 MB), and the
/// triangles, drawn in the same order from the same values, rasterize to the same bits.
fn shared_corners(positions: usize, corners: impl Iterator<Item = (u32, Vertex)>) -> (Vec<Vertex>, Vec<u32>) {
    let mut first = vec![u32::MAX; positions];
    let mut others: std::collections::HashMap<(u32, [u8; 36]), u32> = Default::default();
    let (mut vertices, mut indices) = (Vec::with_capacity(positions), Vec::new());
    let add = |vertices: &mut Vec<Vertex>, v: Vertex| {
        vertices.push(v);
        vertices.len() as u32 - 1
    };
    for (i, v) in corners {
        let id = match first[i as usize] {
            u32::MAX => {
                first[i as usize] = add(&mut vertices, v);
                first[i as usize]
            }
            f if bytemuck::bytes_of(&vertices[f as usize]) == bytemuck::bytes_of(&v) => f,
            _ => *others.entry((i, bytemuck::cast(v))).or_insert_with(|| add(&mut vertices, v)),
        };
        indices.push(id);
    }
    (vertices, indices)
}

/// The compiled gbuffer render pipeline; build once per device, reuse for every frame.
pub struct GBufferPass {
    pipeline: wgpu::RenderPipeline,
    /// Clears a scratch block inside its scissor (`vs_clear`, `fs_clear`).
    clear: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    /// The block that windows of a larger frame are drawn in, kept from window to window.
    scratch: std::sync::Mutex<Option<(GpuGBuffer, wgpu::TextureView)>>,
}

impl GBufferPass {
    /// Compiles the pipeline.
    pub fn new(gpu: &Gpu) -> Self {
        let device = &gpu.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("lightwarp.gbuffer"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../shaders/gbuffer.wgsl").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lightwarp.gbuffer"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lightwarp.gbuffer"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3];
        let mesh_vertices = [Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &attributes,
        })];
        let targets = [FORMAT, ALBEDO_FORMAT].map(|format| {
            Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL })
        });
        let pipeline = |(vs, fs): (&str, &str), buffers, depth_compare| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("lightwarp.gbuffer"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: wgpu::TextureFormat::Depth32Float,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(depth_compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        GBufferPass {
            pipeline: pipeline(("vs_main", "fs_main"), &mesh_vertices, wgpu::CompareFunction::Less),
            clear: pipeline(("vs_clear", "fs_clear"), &[], wgpu::CompareFunction::Always),
            layout,
            scratch: std::sync::Mutex::new(None),
        }
    }

    /// Frees the scratch block (the next window that needs one makes it again).
    pub fn release_scratch(&self) {
        *self.scratch.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }

    /// Rasterizes `mesh` as seen by `camera`.
    pub fn render(&self, gpu: &Gpu, mesh: &GpuMesh, camera: &Camera) -> GpuGBuffer {
        self.render_window(gpu, mesh, camera, Rect::whole(camera.width, camera.height))
    }

    /// Rasterizes the `window` of `camera`'s frame (a tile's, [`crate::tiles`]) with the
    /// same bits as the whole frame has. Rasterizers interpolate relative to the target's
    /// origin and round the viewport transform to its values, so a viewport moved by a
    /// window's origin changes the last bits of normals and depth (1e-5 on llvmpipe) and can
    /// flip the coverage of a sample on an edge. The frame is therefore always drawn in
    /// blocks of [`RASTER_BLOCK`] pixels on a grid fixed to the frame, each into a target at
    /// its own origin, and the window is copied out of the blocks it overlaps (a scissor
    /// keeps each draw to the overlap). A frame of one block is drawn straight into its
    /// G-buffer, as before tiles.
    pub fn render_window(&self, gpu: &Gpu, mesh: &GpuMesh, camera: &Camera, window: Rect) -> GpuGBuffer {
        let out = GpuGBuffer::create(gpu, window.w, window.h, camera.pixel_footprint());
        let uniform =
            CameraUniform { view: camera.view.to_cols_array_2d(), proj: camera.proj().to_cols_array_2d() };
        let ubuf = gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("lightwarp.gbuffer.camera"),
            contents: bytemuck::bytes_of(&uniform),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lightwarp.gbuffer"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: ubuf.as_entire_binding() }],
        });
        let frame = (camera.width, camera.height);
        let mut scratch = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        for block in blocks(frame, &window) {
            let Some(overlap) = block.intersection(&window) else { continue };
            if block == window {
                let depth = depth_target(gpu, &out);
                self.draw(&mut enc, (mesh, &bind), (&out, &depth, Fill::Whole), (frame, block, block));
                continue;
            }
            let side = (RASTER_BLOCK.min(frame.0), RASTER_BLOCK.min(frame.1));
            let (target, depth) = scratch
                .take()
                .filter(|(t, _)| t.width() >= side.0 && t.height() >= side.1)
                .unwrap_or_else(|| {
                    let t = GpuGBuffer::create(gpu, side.0, side.1, out.footprint);
                    let depth = depth_target(gpu, &t);
                    (t, depth)
                });
            self.draw(&mut enc, (mesh, &bind), (&target, &depth, Fill::Scissor), (frame, block, overlap));
            let from = block.local(&overlap);
            let to = window.local(&overlap);
            for (src, dst) in [(&target.texture, &out.texture), (&target.albedo, &out.albedo)] {
                enc.copy_texture_to_texture(
                    texel_at(src, from.x, from.y),
                    texel_at(dst, to.x, to.y),
                    wgpu::Extent3d { width: overlap.w, height: overlap.h, depth_or_array_layers: 1 },
                );
            }
            *scratch = Some((target, depth));
        }
        gpu.queue.submit([enc.finish()]);
        out
    }

    /// Draws the mesh as `block` of the `frame` into `target` (whose origin is the
    /// block's), only inside `scissor` (frame pixels), the target cleared as `fill` says.
    fn draw(
        &self,
        enc: &mut wgpu::CommandEncoder,
        (mesh, bind): (&GpuMesh, &wgpu::BindGroup),
        (target, depth_view, fill): (&GpuGBuffer, &wgpu::TextureView, Fill),
        (frame, block, scissor): ((u32, u32), Rect, Rect),
    ) {
        let color_view = target.texture.create_view(&Default::default());
        let albedo_view = target.albedo.create_view(&Default::default());
        let (load, depth_load, depth_store) = match fill {
            Fill::Whole => (
                wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                wgpu::LoadOp::Clear(1.0),
                wgpu::StoreOp::Discard,
            ),
            // Kept, so that the next block's Load finds it initialized and wgpu adds no clear.
            Fill::Scissor => (wgpu::LoadOp::Load, wgpu::LoadOp::Load, wgpu::StoreOp::Store),
        };
        let attachment = |view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load, store: wgpu::StoreOp::Store },
            })
        };
        let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("lightwarp.gbuffer"),
            color_attachments: &[attachment(&color_view), attachment(&albedo_view)],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth_view,
                depth_ops: Some(wgpu::Operations { load: depth_load, store: depth_store }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_viewport(-(block.x as f32), -(block.y as f32), frame.0 as f32, frame.1 as f32, 0.0, 1.0);
        let s = block.local(&scissor);
        pass.set_scissor_rect(s.x, s.y, s.w, s.h);
        pass.set_bind_group(0, bind, &[]);
        if fill == Fill::Scissor {
            pass.set_pipeline(&self.clear);
            pass.draw(0..3, 0..1);
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..mesh.count, 0, 0..1);
    }
}

/// Side of the blocks a frame is rasterized in ([`GBufferPass::render_window`]): frames up
/// to this size are one block.
pub const RASTER_BLOCK: u32 = 2048;

/// What the scratch block of [`GBufferPass::render_window`] holds while a frame larger than
/// one block is drawn (its G-buffer, albedo and depth): tiles make room for it.
pub const SCRATCH_BYTES: u64 = (RASTER_BLOCK as u64).pow(2) * (16 + 8 + 4);

/// A depth buffer the size of `target`, for its draws.
fn depth_target(gpu: &Gpu, target: &GpuGBuffer) -> wgpu::TextureView {
    let depth = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("lightwarp.gbuffer.depth"),
        size: target.texture.size(),
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Depth32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    depth.create_view(&Default::default())
}

/// The blocks of a `frame` that `window` overlaps.
fn blocks(frame: (u32, u32), window: &Rect) -> Vec<Rect> {
    let span = |from: u32, len: u32| (from / RASTER_BLOCK)..(from + len).div_ceil(RASTER_BLOCK);
    let mut out = Vec::new();
    for by in span(window.y, window.h) {
        for bx in span(window.x, window.w) {
            let (x, y) = (bx * RASTER_BLOCK, by * RASTER_BLOCK);
            out.push(Rect { x, y, w: RASTER_BLOCK.min(frame.0 - x), h: RASTER_BLOCK.min(frame.1 - y) });
        }
    }
    out
}

/// The texel at (x, y) of `texture`, as a copy's end.
fn texel_at(texture: &wgpu::Texture, x: u32, y: u32) -> wgpu::TexelCopyTextureInfo<'_> {
    wgpu::TexelCopyTextureInfo {
        texture,
        mip_level: 0,
        origin: wgpu::Origin3d { x, y, z: 0 },
        aspect: wgpu::TextureAspect::All,
    }
}

/// How a draw clears its target first.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Fill {
    /// All of it: the target is the window itself.
    Whole,
    /// Only inside the scissor, by a triangle (`fs_clear`): a scratch block, reused for
    /// every block of a window, of which only the overlap is copied out. Clearing whole
    /// blocks took most of a tile's rasterization on software adapters.
    Scissor,
}
