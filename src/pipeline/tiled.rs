//! Frames in tiles ([`crate::tiles`]): how a view's frame is cut, and the loop that analyses
//! each tile's window and hands it to the verb.

use super::{Analysed, AnalysisDevice, Extras, Part, Subject, Timings, ViewSpec};
use crate::analysis::{cpu, Descriptor, Pyramid};
use crate::engine::{Engine, TILE_MEMORY};
use crate::error::{Error, Result};
use crate::export;
use crate::lines::stitch::Stitch;
use crate::lines::Polyline;
use crate::tiles::{paste, Plan, Rect, Tile};
use crate::GBuffer;
use image::RgbaImage;
use std::path::Path;

/// Host bytes per output pixel of a tiled frame beside its tiles: the picture, and at most as
/// much again for the band its strokes are composed on (`stroke::compose`; the PNG is
/// encoded as it is written).
const PICTURE_BYTES_PER_PIXEL: u64 = 8;

/// Host bytes per pixel of a band of the raw EXR (a row of tiles' cores): its twelve float
/// channels, which the EXR writer then holds (it keeps under 16 rows of the last band).
const RAW_BAND_BYTES_PER_PIXEL: u64 = 48;
/// The same for the one tile's core being copied into it: the G-buffer and descriptor
/// (68) and their channels (48).
const RAW_TILE_BYTES_PER_PIXEL: u64 = 116;

impl ViewSpec {
    /// How far, in pixels of the frame at `scale`, a pixel of the descriptor reaches back
    /// into the G-buffer: with a frame-wide coarse level first, only the pyramid's way down.
    pub(super) fn analysis_reach(&self, engine: &Engine, scale: u32) -> u32 {
        match self.coarse_first(engine, self.size.1 * scale) {
            Some(p) => 2 + p.fine_reach(),
            None => self.analysis.reach(self.size.1 * scale),
        }
    }

    /// The pyramid whose coarsest level a tiled frame `height` pixels tall makes frame-wide
    /// before its tiles, if any: when the host's twin runs the analysis (the device's
    /// passes take each window's pyramid whole, with the coarse steps' reach as halo).
    fn coarse_first(&self, engine: &Engine, height: u32) -> Option<Pyramid> {
        let on_host = matches!(self.device.resolve(engine), AnalysisDevice::Cpu);
        on_host.then(|| self.analysis.pyramid_for(height)).flatten()
    }

    /// The frame's coarsest level, diffused, where the tiles of `plan` take it from the
    /// frame ([`ViewSpec::coarse_first`]): every tile's core coarsened from a window that
    /// reaches a cell beyond it ([`cpu::Coarse`]).
    fn coarse_level(
        &self,
        engine: &Engine,
        part: &Part,
        plan: &Plan,
        timings: &mut Timings,
    ) -> Result<Option<cpu::Coarse>> {
        let k = plan.supersample;
        let Some(p) = self.coarse_first(engine, plan.output.1 * k).filter(|_| !plan.is_whole()) else {
            return Ok(None);
        };
        let mut coarse = cpu::Coarse::new((plan.output.0 * k, plan.output.1 * k), p);
        let (mut total, cells) = (Timings::default(), plan.with_halo(cpu::Coarse::margin(p), p.cell()));
        for tile in &cells.tiles {
            let mut t = Timings::default();
            let gb = self.surface(engine, part, tile.window, &mut t)?;
            let params = self.window_params(part, tile.window);
            t.time("coarsening", || coarse.add(&gb, &params, (tile.window, tile.core.scaled(k))));
            total.accumulate(t);
        }
        let coarse = total.time("coarsening", || coarse.diffused());
        timings.0.extend(total.0);
        Ok(Some(coarse))
    }

    /// The halo (frame pixels at `scale`) of a frame whose view reads `view_reach` pixels
    /// around each pixel of the descriptor: the descriptor's reach plus the view's, or the
    /// lines' when they need more.
    pub(super) fn halo(&self, engine: &Engine, scale: u32, extras: Extras, view_reach: u32) -> u32 {
        let analysis_reach = self.analysis_reach(engine, scale);
        if !self.finds_lines(extras) {
            return analysis_reach + view_reach;
        }
        let (params, features) = (self.line_params(), self.feature_params(self.size.1 * scale));
        if !features.any() {
            return (analysis_reach + view_reach).max(params.reach());
        }
        // Feature lines read the descriptor two pixels beyond their cells.
        let reach = features.reach().max(params.depth_reach() + 3);
        (analysis_reach + view_reach.max(2)).max(reach)
    }

    /// How the frame at `scale` times the output size is cut: whole when it fits one pass
    /// and no tile side is asked for, else into tiles whose windows fit, each grown by
    /// `halo` frame pixels (what the descriptor, the view and the lines reach) and
    /// `output_halo` output pixels (what the picture's own filters reach).
    pub(super) fn plan(&self, engine: &Engine, scale: u32, halo: u32, output_halo: u32) -> Result<Plan> {
        let (w, h) = self.size;
        if self.tile.is_none() && engine.check_size(w * scale, h * scale).is_ok() {
            return Ok(Plan::whole(self.size, scale));
        }
        // The picture itself stays whole on the host (and its encoding beside it).
        crate::files::check_budget(self.size, w as u64 * h as u64 * PICTURE_BYTES_PER_PIXEL, "the picture")?;
        // What rounding in `Plan::new` may add to the halos, on both sides.
        let align = self.analysis.alignment(h * scale);
        let margin = 2 * (halo + 2 * scale * align) + 2 * (output_halo + 2 * align) * scale;
        // Tiles of TILE_MEMORY or of the picture's own size, whichever is more (the picture
        // is held anyway, and a larger tile spends less on its halo), less a mesh's raster
        // scratch block, or larger where the halo would take more than half of them.
        let scratch = if self.input.is_normal_image() { 0 } else { crate::gbuffer::SCRATCH_BYTES };
        let memory = TILE_MEMORY.max(w as u64 * h as u64 * 4) - scratch;
        let window = engine.largest_window(memory)?.max(2 * margin).min(engine.largest_window(u64::MAX)?);
        let side = self.tile.unwrap_or(window.saturating_sub(margin) / scale);
        let plan = Plan::new(self.size, scale, side, output_halo, halo, align);
        let (ww, wh) = plan.largest_window();
        engine.check_size(ww, wh).map_err(|e| {
            let why = e.to_string().replace(&format!("--size {ww}x{wh} "), "");
            let asked = match self.tile {
                Some(t) => format!("--tile {t}"),
                None => format!("--size {w}x{h}"),
            };
            Error::Invalid(format!(
                "{asked} at --supersample {scale} needs windows of {ww}x{wh} pixels (tiles with a halo of \
                 {} pixels for --scale {}), which {why}; a smaller --tile or --scale helps",
                plan.halo, self.analysis.scale
            ))
        })?;
        Ok(plan)
    }

    /// Analyses the window of every tile of `plan` in turn and hands it to `each`; returns
    /// the lines the view draws or `extras` asks for (silhouettes and creases stitched
    /// across tiles). With `region_only`, `each` reads no farther than the tile's region
    /// and gets only that part of the window ([`Analysed::into_region`]): the halo that only the
    /// analysis needed is dropped first.
    pub(super) fn each_tile(
        &self,
        engine: &Engine,
        subject: &Subject,
        (plan, extras, region_only): (&Plan, Extras, bool),
        timings: &mut Timings,
        mut each: impl FnMut(&Tile, &Analysed, &mut Timings) -> Result<()>,
    ) -> Result<Vec<Polyline>> {
        let wants_lines = self.finds_lines(extras);
        let frame = (plan.output.0 * plan.supersample, plan.output.1 * plan.supersample);
        let mut stitch = (wants_lines && !plan.is_whole()).then(|| Stitch::new(frame));
        let (params, features) = (self.line_params(), self.feature_params(frame.1));
        let outline = self.wants_outlines();
        let (mut total, mut lines) = (Timings::default(), vec![]);
        let part = self.part(subject, plan.supersample)?;
        let coarse = self.coarse_level(engine, &part, plan, timings)?;
        for tile in &plan.tiles {
            let mut t = Timings::default();
            let a = self.analyse(engine, &part, tile.window, &mut t, coarse.as_ref())?;
            let core = tile.core.scaled(plan.supersample);
            match &mut stitch {
                Some(s) => t.time("lines", || {
                    if outline {
                        s.add(&a.gb, a.window, core, &params);
                    }
                    if features.any() {
                        s.add_features((&a.gb, &a.desc), (a.window, core), (&params, &features));
                    }
                }),
                None if wants_lines => lines = t.time("lines", || self.find_lines(&a.gb, Some(&a.desc))),
                None => {}
            }
            let a = if region_only { a.into_region(engine, tile.region.scaled(plan.supersample)) } else { a };
            each(tile, &a, &mut t)?;
            total.accumulate(t);
        }
        engine.release_raster_scratch();
        if let Some(s) = stitch {
            lines = total.time("lines", || self.stitched_lines(s));
        }
        timings.0.extend(total.0);
        Ok(lines)
    }

    /// The G-buffer (in model units) and the descriptor at the output size, assembled
    /// from tiles when the frame is cut.
    pub(super) fn output_descriptor(
        &self,
        engine: &Engine,
        subject: &Subject,
        timings: &mut Timings,
    ) -> Result<(GBuffer, Descriptor)> {
        let plan = self.plan(engine, 1, self.analysis_reach(engine, 1), 0)?;
        let mut out = Assembled::new(self.size, (0, 0));
        self.each_tile(engine, subject, (&plan, Extras::default(), false), timings, |tile, a, _| {
            out.add(tile, a);
            Ok(())
        })?;
        Ok((out.gb, out.desc))
    }

    /// Writes the raw channels ([`export::RAW_CHANNELS`]) of the view at the output size as
    /// an EXR beside `raw`, a row of tiles at a time: only that row's channels (48 bytes a
    /// pixel) and one tile's core are held, whatever the height.
    pub(super) fn write_raw(
        &self,
        engine: &Engine,
        subject: &Subject,
        raw: &Path,
        timings: &mut Timings,
    ) -> Result<export::TempFile> {
        let plan = self.plan(engine, 1, self.analysis_reach(engine, 1), 0)?;
        let (side, rows) =
            plan.tiles.iter().fold((0, 0), |(w, h), t| (w.max(t.core.w as u64), h.max(t.core.h as u64)));
        let bytes = (self.size.0 as u64 * RAW_BAND_BYTES_PER_PIXEL + side * RAW_TILE_BYTES_PER_PIXEL) * rows;
        crate::files::check_budget(self.size, bytes, "a row of tiles of the raw channels")?;
        let part = self.part(subject, 1)?;
        let coarse = self.coarse_level(engine, &part, &plan, timings)?;
        let w = self.size.0;
        let mut tile_rows = plan.tiles.chunk_by(|a, b| a.core.y == b.core.y);
        let written = export::TempFile::write(raw, |out| {
            export::write_exr_bands(out, raw, self.size, &export::RAW_CHANNELS, || {
                let Some(row) = tile_rows.next() else { return Ok(vec![]) };
                let h = row[0].core.h;
                let mut band = vec![vec![0.0f32; (w * h) as usize]; export::RAW_CHANNELS.len()];
                for tile in row {
                    let c = tile.core;
                    let mut core = Assembled::new((c.w, c.h), (c.x, c.y));
                    core.add(tile, &self.analyse(engine, &part, tile.window, timings, coarse.as_ref())?);
                    let at = Rect { y: 0, ..c };
                    for (channel, (_, values)) in
                        band.iter_mut().zip(export::raw_channels(&core.gb, &core.desc))
                    {
                        paste(channel, w, &at, &values);
                    }
                }
                Ok(band)
            })
        });
        engine.release_raster_scratch();
        written
    }
}

impl Analysed {
    /// The part `region` (frame pixels, inside the window) of this window, for the stages
    /// that read no farther than it: shading, occlusion and the views then run on the
    /// pixels they finish and not on the halo that only the analysis needed (in a tile of a
    /// 16384² cartoon the window holds about eight times its core). The window is dropped
    /// once the part is copied.
    pub(super) fn into_region(self, engine: &Engine, region: Rect) -> Analysed {
        if region == self.window {
            return self;
        }
        let desc = self.desc.crop(&self.window, &region);
        let at = self.window.local(&region);
        Analysed {
            gpu_gb: self.gpu_gb.cropped(&engine.gpu, (at.x, at.y), (region.w, region.h)),
            curv: crate::analysis::GpuDescriptor::upload_curv(&engine.gpu, &desc),
            gb: self.gb.crop(&self.window, &region),
            desc,
            camera: self.camera,
            placement: self.placement,
            window: region,
        }
    }
}

/// A G-buffer and descriptor at the output size (or a part of it from `origin`), filled
/// tile by tile.
pub(super) struct Assembled {
    gb: GBuffer,
    desc: Descriptor,
    origin: (u32, u32),
}

impl Assembled {
    pub(super) fn new((w, h): (u32, u32), origin: (u32, u32)) -> Assembled {
        let n = (w * h) as usize;
        Assembled {
            origin,
            gb: GBuffer::new(w, h, (0.0, 0.0)),
            desc: Descriptor {
                width: w,
                height: h,
                edges: vec![[0.0; 4]; n],
                g: vec![[0.0; 2]; n],
                curv: vec![[0.0; 4]; n],
            },
        }
    }

    /// Copies the core of `tile` out of `a` (analysed at the output size).
    pub(super) fn add(&mut self, tile: &Tile, a: &Analysed) {
        let core = &tile.core;
        let gb = a.gb.crop(&a.window, core).in_model_units(&a.placement);
        let desc = a.desc.crop(&a.window, core);
        let (at, w) = (Rect { x: core.x - self.origin.0, y: core.y - self.origin.1, ..*core }, self.gb.width);
        self.gb.footprint = gb.footprint;
        paste(&mut self.gb.texels, w, &at, &gb.texels);
        paste(&mut self.gb.albedo, w, &at, &gb.albedo);
        paste(&mut self.desc.edges, w, &at, &desc.edges);
        paste(&mut self.desc.g, w, &at, &desc.g);
        paste(&mut self.desc.curv, w, &at, &desc.curv);
    }
}

/// The pixels of `core` (output pixels) out of `picture`, the picture of `window` (frame
/// pixels at `scale` times the output) filtered down to output pixels.
pub(super) fn core_of(picture: &RgbaImage, window: &Rect, scale: u32, core: &Rect) -> RgbaImage {
    let at = Rect { x: window.x / scale, y: window.y / scale, w: picture.width(), h: picture.height() }
        .local(core);
    image::imageops::crop_imm(picture, at.x, at.y, at.w, at.h).to_image()
}

/// Pastes a tile's `part` (the core's pixels) into the output `picture`.
pub(super) fn paste_picture(picture: &mut RgbaImage, core: &Rect, part: &RgbaImage) {
    image::imageops::replace(picture, part, core.x as i64, core.y as i64);
}

impl Timings {
    /// Adds `tile`'s times to these, stage by stage (every tile runs the same stages).
    fn accumulate(&mut self, tile: Timings) {
        if self.0.is_empty() {
            *self = tile;
            return;
        }
        for (mine, (_, ms)) in self.0.iter_mut().zip(tile.0) {
            mine.1 += ms;
        }
    }
}
