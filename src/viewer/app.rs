//! The window: winit for events, egui (through egui-wgpu, on the pipeline's own device) for
//! the panel and the picture, the worker for frames. Dragging orbits (left), pans (right or
//! middle) and the wheel zooms; while the pointer is down frames are previews, and the full
//! frame follows when it is released. Files dropped on the window are loaded.

use super::controls::{self, Action, Controls};
use super::worker::{Picture, Rendered, Request, Worker};
use crate::gpu::{readback, BackendChoice, Gpu};
use crate::pipeline::{Input, Timings};
use crate::settings::{Settings, Size, Verb};
use crate::{Engine, Error, Result};
use glam::Vec2;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

/// Width of the settings panel, in points.
const PANEL_WIDTH: f32 = 320.0;
/// Degrees of orbit per point dragged.
const ORBIT_PER_POINT: f32 = 0.4;

/// How `lightwarp view` starts.
pub struct ViewerOptions {
    /// The backend to open.
    pub backend: BackendChoice,
    /// The model or normal image.
    pub input: Input,
    /// The verb its frames run.
    pub verb: Verb,
    /// The settings; `image.size` is the picture area's size.
    pub settings: Settings,
    /// Write the window's picture here after `frames` full frames, then exit.
    pub screenshot: Option<PathBuf>,
    /// Full frames to render before the screenshot.
    pub frames: u32,
    /// No settings panel: the picture fills the window.
    pub no_ui: bool,
}

/// Opens the window and runs until it is closed (or the screenshot is written).
pub fn run(options: ViewerOptions) -> Result<()> {
    let event_loop = EventLoop::<Rendered>::with_user_event()
        .build()
        .map_err(|e| Error::Gpu(format!("no window system to open a window on: {e}")))?;
    let proxy = event_loop.create_proxy();
    let mut app = App { options, proxy, running: None, result: Ok(()) };
    event_loop.run_app(&mut app).map_err(|e| Error::Gpu(format!("the window failed: {e}")))?;
    app.result
}

struct App {
    options: ViewerOptions,
    proxy: EventLoopProxy<Rendered>,
    running: Option<Running>,
    result: Result<()>,
}

/// Everything that lives while the window is open. The worker comes first: fields drop in
/// order, and its thread must be done with the device before the surface and window go.
struct Running {
    worker: Worker,
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    engine: Arc<Engine>,
    egui: egui::Context,
    egui_state: egui_winit::State,
    painter: egui_wgpu::Renderer,
    controls: Controls,
    input: Input,
    /// The picture shown: an egui texture made from a host picture, or the device
    /// texture of a resident frame registered with the painter.
    texture: Option<egui::TextureHandle>,
    native: Option<egui::TextureId>,
    showing: Option<egui::TextureId>,
    shown: Option<(u64, bool)>,
    /// Counts changes of what the frame depends on.
    generation: u64,
    /// The last request sent: generation and whether it was a preview.
    requested: Option<(u64, bool)>,
    timings: Timings,
    full_frames: u32,
    /// Render full frames again and again (for `--frames` before a screenshot).
    repeat: bool,
    dragging: bool,
    /// The last UI drawn, for the screenshot.
    last_jobs: Option<(Vec<egui::ClippedPrimitive>, f32)>,
}

impl ApplicationHandler<Rendered> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_none() {
            match self.open(event_loop) {
                Ok(r) => self.running = Some(r),
                Err(e) => {
                    self.result = Err(e);
                    event_loop.exit();
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(r) = self.running.as_mut() else { return };
        let response = r.egui_state.on_window_event(&r.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                r.config.width = size.width.max(1);
                r.config.height = size.height.max(1);
                r.surface.configure(&r.engine.gpu.device, &r.config);
                r.window.request_redraw();
            }
            WindowEvent::DroppedFile(path) => {
                r.dropped(&path);
                r.window.request_redraw();
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = r.redraw(&self.options) {
                    self.result = Err(e);
                    event_loop.exit();
                } else if r.screenshot_due(&self.options) {
                    let path = self.options.screenshot.clone().expect("due only with a path");
                    self.result = r.screenshot(&path, &self.options);
                    event_loop.exit();
                }
            }
            _ => {}
        }
        if response.repaint {
            r.window.request_redraw();
        }
    }

    fn user_event(&mut self, _: &ActiveEventLoop, rendered: Rendered) {
        if let Some(r) = self.running.as_mut() {
            r.received(rendered);
        }
    }

    fn exiting(&mut self, _: &ActiveEventLoop) {
        // The window goes at once; the frame in progress is waited for out of sight.
        if let Some(r) = self.running.take() {
            r.window.set_visible(false);
        }
    }
}

impl App {
    fn open(&self, event_loop: &ActiveEventLoop) -> Result<Running> {
        let o = &self.options;
        let Size(w, h) = o.settings.image.size;
        let panel = if o.no_ui { 0.0 } else { PANEL_WIDTH };
        let attributes = Window::default_attributes()
            .with_title("lightwarp view")
            .with_inner_size(winit::dpi::LogicalSize::new(w as f32 + panel, h as f32));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| Error::Gpu(format!("could not open a window: {e}")))?,
        );
        let (gpu, surface) = Gpu::for_window(o.backend, window.clone())?;
        let size = window.inner_size();
        let caps = surface.get_capabilities(&gpu.adapter);
        // egui blends in gamma space: a non-sRGB target keeps its colours exact.
        let format = caps.formats.iter().copied().find(|f| !f.is_srgb()).unwrap_or(caps.formats[0]);
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: wgpu::SurfaceColorSpace::Auto,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes[0],
            view_formats: vec![],
        };
        surface.configure(&gpu.device, &config);
        let max_side = gpu.device.limits().max_texture_dimension_2d as usize;
        let painter = egui_wgpu::Renderer::new(&gpu.device, format, egui_wgpu::RendererOptions::PREDICTABLE);
        let engine = Arc::new(Engine::with_gpu(gpu));
        let egui = egui::Context::default();
        let scale = window.scale_factor() as f32;
        let egui_state = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(scale),
            None,
            Some(max_side),
        );
        let proxy = self.proxy.clone();
        let worker = Worker::new(engine.clone(), move |frame| {
            let _ = proxy.send_event(frame);
        })?;
        window.request_redraw();
        Ok(Running {
            window,
            surface,
            config,
            engine,
            egui,
            egui_state,
            painter,
            worker,
            controls: Controls::new(o.settings.clone(), o.verb),
            input: o.input.clone(),
            texture: None,
            native: None,
            showing: None,
            shown: None,
            generation: 0,
            requested: None,
            timings: Timings::default(),
            full_frames: 0,
            repeat: o.screenshot.is_some(),
            dragging: false,
            last_jobs: None,
        })
    }
}

impl Running {
    /// One pass of the UI, then drawn into the window.
    fn redraw(&mut self, options: &ViewerOptions) -> Result<()> {
        let raw = self.egui_state.take_egui_input(&self.window);
        let egui = self.egui.clone();
        let mut output = egui.run_ui(raw, |ui| self.ui(ui, options));
        let mut textures = std::mem::take(&mut output.textures_delta);
        self.egui_state.handle_platform_output(&self.window, output.platform_output.clone());
        let jobs = self.egui.tessellate(output.shapes.clone(), output.pixels_per_point);
        let screen = self.screen(output.pixels_per_point);
        for (id, deltas) in &textures.set {
            for delta in deltas {
                self.painter.update_texture(&self.engine.gpu.device, &self.engine.gpu.queue, *id, delta);
            }
        }
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            _ => {
                // Lost, outdated or occluded: configure again and draw at the next event
                // (the textures were applied above).
                textures.clear();
                self.surface.configure(&self.engine.gpu.device, &self.config);
                self.window.request_redraw();
                return Ok(());
            }
        };
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
        self.paint(&view, &jobs, &screen);
        self.engine.gpu.queue.present(frame);
        for id in &textures.free {
            self.painter.free_texture(id);
        }
        textures.clear(); // applied above
        self.last_jobs = Some((jobs, output.pixels_per_point));
        if output.viewport_output.values().any(|v| v.repaint_delay.is_zero()) {
            self.window.request_redraw();
        }
        Ok(())
    }

    fn screen(&self, pixels_per_point: f32) -> egui_wgpu::ScreenDescriptor {
        egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.config.width, self.config.height],
            pixels_per_point,
        }
    }

    /// Draws the tessellated UI into `target`.
    fn paint(
        &mut self,
        target: &wgpu::TextureView,
        jobs: &[egui::ClippedPrimitive],
        screen: &egui_wgpu::ScreenDescriptor,
    ) {
        let gpu = &self.engine.gpu;
        let mut encoder =
            gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewer") });
        let mut buffers = self.painter.update_buffers(&gpu.device, &gpu.queue, &mut encoder, jobs, screen);
        {
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("viewer"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.painter.render(&mut pass.forget_lifetime(), jobs, screen);
        }
        buffers.push(encoder.finish());
        gpu.queue.submit(buffers);
    }

    /// The panel (unless `no_ui`) and the picture, with the mouse on it.
    fn ui(&mut self, ui: &mut egui::Ui, options: &ViewerOptions) {
        let mut action = Action::None;
        if !options.no_ui {
            egui::Panel::left("settings").exact_size(PANEL_WIDTH).show(ui, |ui| {
                ui.label(egui::RichText::new(timing_text(&self.timings)).small());
                action = self.controls.ui(ui);
            });
        }
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let rect = ui.available_rect_before_wrap();
            let ppp = ui.ctx().pixels_per_point();
            let size = controls::area_size(rect.width() * ppp, rect.height() * ppp);
            if size != self.controls.settings.image.size {
                self.controls.settings.image.size = size;
                action = Action::Changed;
            }
            let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
            if let Some(id) = self.showing {
                let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
                ui.painter().image(id, rect, uv, egui::Color32::WHITE);
            }
            if self.steer(ui, &response) {
                action = Action::Changed;
            }
        });
        match action {
            Action::Changed => self.generation += 1,
            Action::Export(path) => self.submit(Some(path), false),
            Action::None => {}
        }
        self.request();
    }

    /// Orbit, pan and zoom from the pointer on the picture; true when the camera moved.
    fn steer(&mut self, ui: &egui::Ui, response: &egui::Response) -> bool {
        let cam = &mut self.controls.settings.camera;
        let delta = response.drag_delta();
        let height = response.rect.height().max(1.0);
        let mut moved = false;
        if response.dragged_by(egui::PointerButton::Primary) && delta != egui::Vec2::ZERO {
            cam.azimuth -= delta.x * ORBIT_PER_POINT;
            cam.elevation = (cam.elevation + delta.y * ORBIT_PER_POINT).clamp(-89.0, 89.0);
            moved = true;
        }
        let panning = response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle);
        if panning && delta != egui::Vec2::ZERO {
            cam.pan += Vec2::new(delta.x, -delta.y) / height;
            moved = true;
        }
        let scroll = if response.hovered() { ui.input(|i| i.smooth_scroll_delta.y) } else { 0.0 };
        if scroll != 0.0 {
            cam.distance = (cam.distance * (-scroll * 0.002).exp()).clamp(0.05, 100.0);
            moved = true;
        }
        self.dragging = response.dragged() || (scroll != 0.0);
        moved
    }

    /// Sends the frame the view needs now: a preview while the user drags, the full frame
    /// once the view rests.
    fn request(&mut self) {
        let preview = self.dragging;
        let want = (self.generation, preview);
        let done = self.shown == Some((self.generation, false));
        if done
            || self.requested == Some(want)
            || (self.requested == Some((self.generation, false)) && preview)
        {
            return;
        }
        self.submit(None, preview);
    }

    fn submit(&mut self, export: Option<PathBuf>, preview: bool) {
        if export.is_none() {
            self.requested = Some((self.generation, preview));
        }
        self.worker.submit(Request {
            generation: self.generation,
            verb: self.controls.verb,
            settings: self.controls.settings.clone(),
            input: self.input.clone(),
            preview,
            export,
            resident: self.resident_now(),
        });
    }

    /// Frames stay on the device where the analysis runs on it (a real GPU, or
    /// `analysis.device = gpu`).
    fn resident_now(&self) -> bool {
        self.controls.settings.analysis.device.resolve(&self.engine) == crate::pipeline::AnalysisDevice::Gpu
    }

    /// A frame from the worker: shown (an older one too, until the current arrives).
    fn received(&mut self, rendered: Rendered) {
        if let Some(exported) = rendered.exported {
            self.controls.status = match exported {
                Ok(p) => format!("wrote {}", p.display()),
                Err(e) => e,
            };
            self.window.request_redraw();
            return;
        }
        match rendered.picture {
            Ok((picture, timings)) => {
                self.showing = Some(self.show(picture));
                self.timings = timings;
                self.shown = Some((rendered.generation, rendered.preview));
                if !rendered.preview && rendered.generation == self.generation {
                    self.full_frames += 1;
                    if self.repeat {
                        // --frames counts full frames: render the same view again.
                        self.generation += 1;
                    }
                }
            }
            Err(e) => self.controls.status = e,
        }
        self.window.request_redraw();
    }

    /// Makes `picture` an egui texture; returns its id.
    fn show(&mut self, picture: Picture) -> egui::TextureId {
        match picture {
            Picture::Host(picture) => {
                let size = [picture.width() as usize, picture.height() as usize];
                let image = egui::ColorImage::from_rgba_unmultiplied(size, picture.as_raw());
                let options = egui::TextureOptions::LINEAR;
                match &mut self.texture {
                    Some(t) => t.set(image, options),
                    None => self.texture = Some(self.egui.load_texture("frame", image, options)),
                }
                self.texture.as_ref().expect("just made").id()
            }
            Picture::Device(texture) => {
                let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                let (device, filter) = (&self.engine.gpu.device, wgpu::FilterMode::Linear);
                match self.native {
                    Some(id) => self.painter.update_egui_texture_from_wgpu_texture(device, &view, filter, id),
                    None => self.native = Some(self.painter.register_native_texture(device, &view, filter)),
                }
                self.native.expect("just registered")
            }
        }
    }

    /// Whether `--frames` full frames were rendered and the last one is in the window.
    fn screenshot_due(&self, options: &ViewerOptions) -> bool {
        options.screenshot.is_some() && self.full_frames >= options.frames.max(1) && self.last_jobs.is_some()
    }

    /// Draws the last UI again into a texture and writes it as PNG: the window's picture.
    fn screenshot(&mut self, path: &Path, _: &ViewerOptions) -> Result<()> {
        let (jobs, ppp) = self.last_jobs.take().expect("a frame was drawn");
        let (w, h) = (self.config.width, self.config.height);
        let gpu = &self.engine.gpu;
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("viewer screenshot"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: self.config.format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let screen = self.screen(ppp);
        self.paint(&view, &jobs, &screen);
        let rgba = readback::read_texture::<[u8; 4]>(&self.engine.gpu, &texture)?.into_flattened();
        let bgra = matches!(
            self.config.format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        );
        let mut picture = image::RgbaImage::from_raw(w, h, rgba).expect("w*h*4 bytes");
        if bgra {
            picture.pixels_mut().for_each(|p| p.0.swap(0, 2));
        }
        crate::export::write_files(&[(path, crate::export::FileData::Png(picture))])
    }

    /// Loads a dropped file: a mesh, a normal image or an environment.
    fn dropped(&mut self, path: &Path) {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        let equirect = image::image_dimensions(path).is_ok_and(|(w, h)| w == 2 * h);
        let as_env = ext == "hdr" || (ext == "exr" && equirect);
        if as_env {
            match self.controls.settings.set("shading.env", &toml::Value::String(path.display().to_string()))
            {
                Ok(()) => self.controls.status = format!("environment {}", path.display()),
                Err(e) => self.controls.status = e.to_string(),
            }
        } else {
            self.input = Input::from_path(path);
            self.controls.settings.camera.pan = Vec2::ZERO;
            self.controls.status = format!("loaded {}", path.display());
        }
        self.generation += 1;
    }
}

/// "gbuffer 3.1 · analysis 12.0 · … = 40.2 ms".
fn timing_text(t: &Timings) -> String {
    let parts: Vec<String> = t.0.iter().map(|(stage, ms)| format!("{stage} {ms:.1}")).collect();
    format!("{} = {:.1} ms", parts.join(" · "), t.total())
}
