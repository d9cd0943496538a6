//! Frames made off the UI thread, so that the window never waits for the pipeline: the UI
//! sends what it wants, the worker drops requests that a newer one replaced, renders through
//! the library and hands the picture back.

use crate::lines::LineKinds;
use crate::pipeline::{self, Extras, Input, Timings};
use crate::settings::{Settings, Size, Verb};
use crate::view::Hatch;
use crate::Engine;
use image::RgbaImage;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;

/// What the UI asks of the worker.
#[derive(Clone, Debug)]
pub struct Request {
    /// Counts the UI's changes: a result for an older one is shown, but not as final.
    pub generation: u64,
    /// The verb, its settings (the picture size included) and the input.
    pub verb: Verb,
    /// The settings, with the size of the picture area.
    pub settings: Settings,
    /// The model or normal image.
    pub input: Input,
    /// A quick frame while the user drags: half the size on each side, one sample a
    /// pixel, no lines, no quantization, a quarter of the occlusion rays (those run when the
    /// view rests).
    pub preview: bool,
    /// Write the frame's files here instead (as `render -o` does), at full quality.
    pub export: Option<PathBuf>,
    /// Keep the frame on the device where it can be ([`pipeline::resident_frame`]: a
    /// render without quantization, lines or comparison): the window samples the texture.
    pub resident: bool,
}

impl Request {
    /// The settings the frame runs with.
    pub fn effective(&self) -> Settings {
        let mut s = self.settings.clone();
        if self.preview {
            let Size(w, h) = s.image.size;
            s.image.size = Size((w / 2).max(1), (h / 2).max(1));
            s.image.supersample = 1;
            s.lines.enabled = LineKinds::NONE;
            s.stylize.quantize = false;
            s.curvature.hatch = Hatch::None;
            // A quarter of the rays (at least 4 an output pixel): noisier, four times sooner.
            s.occlusion.samples = (s.occlusion.samples / 4).max(4).min(s.occlusion.samples);
            // Paths the same way, and at most 16 a pixel while the view moves.
            s.trace.samples = (s.trace.samples / 4).clamp(1, 16).min(s.trace.samples);
        }
        s
    }
}

/// A frame's picture: in host memory, or a texture on the device.
#[derive(Debug)]
pub enum Picture {
    /// sRGB8, straight alpha.
    Host(RgbaImage),
    /// sRGB8 levels, premultiplied, viewable as sRGB (see [`crate::view::shaded::gpu`]).
    Device(wgpu::Texture),
}

/// What the worker hands back.
#[derive(Debug)]
pub struct Rendered {
    /// The request's generation.
    pub generation: u64,
    /// Whether it was a preview.
    pub preview: bool,
    /// The finished picture and its stage times, or the error's message.
    pub picture: std::result::Result<(Picture, Timings), String>,
    /// For an export: where the files went, or the error.
    pub exported: Option<std::result::Result<PathBuf, String>>,
}

/// The rendering thread. Dropping it waits for the frame in progress: the thread must not
/// touch the device while the window and the process are torn down (on GL, a render racing
/// the EGL teardown corrupted the heap about one exit in ten).
pub struct Worker {
    requests: Option<Sender<Request>>,
    closing: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Worker {
    /// Starts the thread on `engine`; `deliver` is called from it with each result.
    pub fn new(engine: Arc<Engine>, deliver: impl Fn(Rendered) + Send + 'static) -> crate::Result<Worker> {
        let (requests, incoming) = channel();
        let closing = Arc::new(AtomicBool::new(false));
        let stop = closing.clone();
        let thread = std::thread::Builder::new()
            .name("lightwarp-view-render".into())
            .spawn(move || serve(&engine, &incoming, &stop, deliver))
            .map_err(|e| crate::Error::Invalid(format!("could not start the render thread: {e}")))?;
        Ok(Worker { requests: Some(requests), closing, thread: Some(thread) })
    }

    /// Queues `request` (the worker skips those a newer one replaced).
    pub fn submit(&self, request: Request) {
        if let Some(requests) = &self.requests {
            let _ = requests.send(request);
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // `serve` ends after the frame in progress; queued ones are skipped.
        self.closing.store(true, Ordering::Release);
        drop(self.requests.take());
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn serve(engine: &Engine, incoming: &Receiver<Request>, closing: &AtomicBool, deliver: impl Fn(Rendered)) {
    while let Ok(mut request) = incoming.recv() {
        if closing.load(Ordering::Acquire) {
            return;
        }
        // Only the newest frame matters; an export is never skipped.
        while request.export.is_none() {
            match incoming.try_recv() {
                Ok(newer) => request = newer,
                Err(_) => break,
            }
        }
        deliver(run(engine, &request));
    }
}

/// Renders one request through the library.
pub fn run(engine: &Engine, request: &Request) -> Rendered {
    let settings = request.effective();
    let (generation, preview) = (request.generation, request.preview);
    let view = settings.view(&request.input, None, None);
    if let Some(path) = &request.export {
        let written = view.and_then(|v| pipeline::write(engine, request.verb, &settings, v, path, None));
        let exported = Some(written.map(|_| path.clone()).map_err(|e| e.to_string()));
        return Rendered { generation, preview, picture: Err("exported".into()), exported };
    }
    let picture = view
        .and_then(|v| {
            if request.resident && request.verb == Verb::Render {
                let job = settings.render_job(v.clone())?;
                if job.stays_on_device() {
                    let (texture, timings) = pipeline::resident_frame(engine, &job, true)?;
                    return Ok((Picture::Device(texture), timings));
                }
            }
            let frame = pipeline::frame(engine, request.verb, &settings, &v, Extras::default())?;
            Ok((Picture::Host(frame.finished(&v)), frame.timings))
        })
        .map_err(|e| e.to_string());
    Rendered { generation, preview, picture, exported: None }
}
