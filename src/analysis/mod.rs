//! **analysis**: the paper's view-centred multi-scale shape descriptor (Section 4,
//! Algorithm 1), on the GPU ([`gpu`]) and as a plain-Rust twin ([`cpu`]).
//!
//! Three passes, named the same in Rust, WGSL and GPU labels:
//! - `edges`: ws (Sobel on depth), wc (dihedral angle), conductance c = 1 - max(ws, wc),
//!   per-pixel iteration count from the importance map, and g0 = -n.xy / nz;
//! - `diffusion`: Perona–Malik iterations on g;
//! - `hessian`: Sobel of g per image height, blended to zero by c, and its eigenvectors.
//!
//! Signs and units (ARCHITECTURE.md): concave is positive; curvatures are measured per image
//! height, so the same view at another resolution gives the same numbers.

pub mod cpu;
pub mod gpu;

use crate::error::{Error, Result};
use bytemuck::{Pod, Zeroable};
use glam::Vec2;
use std::path::{Path, PathBuf};

pub use gpu::{AnalysisPasses, GpuDescriptor};

/// Where the diffusion keeps fine detail (Section 4.3, Figure 6 right).
#[derive(Clone, Debug, Default)]
pub enum Importance {
    /// The same feature scale everywhere.
    #[default]
    Uniform,
    /// A greyscale image: white keeps the finest detail, black gets the full `scale`.
    Map(PathBuf),
    /// Fine detail around a point (fractions of width and height, 0,0 top left), fading to
    /// the full scale at `radius` (fraction of the image height).
    Focus {
        /// Centre, in [0, 1]², row-down.
        center: Vec2,
        /// Radius as a fraction of the image height.
        radius: f32,
    },
}

/// Parameters of the descriptor. Defaults follow ARCHITECTURE.md.
#[derive(Clone, Debug)]
pub struct AnalysisParams {
    /// Feature scale: the standard deviation of the equivalent Gaussian blur of the
    /// diffusion, as a fraction of the image height.
    pub scale: f32,
    /// Explicit iteration count; overrides `scale` (benchmarks, tests).
    pub iterations: Option<u32>,
    /// Depth slope (tan of the angle to the image plane) where ws starts, and where it is 1.
    pub silhouette_slope: (f32, f32),
    /// Dihedral angle in degrees where wc starts, and where it is 1.
    pub crease_angle: (f32, f32),
    /// Per-pixel importance.
    pub importance: Importance,
    /// Every step at full resolution, or a pyramid for long diffusions.
    pub diffusion: DiffusionMode,
    /// Where the G-buffer lies in the whole frame, when it is a tile's window
    /// ([`crate::tiles`]): the frame's height sets the units and the iteration count, and
    /// the importance is the frame's.
    pub window: Option<FrameWindow>,
}

/// A window of a frame: the frame's size and the window's rectangle in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameWindow {
    /// The whole frame's width and height.
    pub frame: (u32, u32),
    /// The window.
    pub rect: crate::tiles::Rect,
}

impl Default for AnalysisParams {
    fn default() -> Self {
        AnalysisParams {
            scale: crate::settings::AnalysisSettings::default().scale,
            iterations: None,
            // Dead zones: a linear ramp would lower the conductance on steep but smooth
            // surface and bias the curvature near outlines (ARCHITECTURE.md, Facts: testing).
            silhouette_slope: (4.0, 12.0),
            crease_angle: (15.0, 30.0),
            importance: Importance::Uniform,
            diffusion: DiffusionMode::Auto,
            window: None,
        }
    }
}

/// How the diffusion reaches its scale.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DiffusionMode {
    /// Exact up to [`PYRAMID_ABOVE`] steps; beyond, a [`Pyramid`] (the same blur at a cost
    /// per pixel that does not grow with it), unless an importance map asks for per-pixel
    /// step counts.
    #[default]
    Auto,
    /// Every step at full resolution, as Algorithm 1 runs it: the cost grows as the
    /// square of the frame's height.
    Exact,
}

/// Steps the diffusion runs at full resolution before [`DiffusionMode::Auto`] takes a
/// pyramid: the default scale's count at about 1130 pixels of frame height.
pub const PYRAMID_ABOVE: u32 = 64;

/// The most steps a pyramid runs at its coarsest level: it takes as few levels as keep
/// the steps at most this (each level's cells are where a barrier that splits them costs
/// accuracy), while the coarsest level's cost, at most a quarter of a full-resolution step
/// per step, is at most the exact diffusion's at [`PYRAMID_ABOVE`].
pub const COARSE_STEPS: u32 = 256;

/// Steps of the plain diffusion at each finer level of a pyramid, after the coarser
/// level's values are interpolated onto it: they smooth the interpolation's kinks, which
/// the Hessian (a derivative) would otherwise show as cell-sized facets.
pub const SMOOTH_STEPS: u32 = 4;

/// A diffusion run coarse to fine (ARCHITECTURE.md, "The diffusion's pyramid"): the level
/// is coarsened `levels` times by 2x2 cells (a cell stands for the heaviest group of its
/// children that its inner links join; g is their mean by mass, a link the open share of
/// the border between members), the coarsest level takes `coarse_steps` finite-volume
/// steps, and each finer level interpolates the coarser one's values from linked cells only
/// and smooths them by [`SMOOTH_STEPS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pyramid {
    /// Levels below full resolution: the coarsest cells are 2^levels pixels a side.
    pub levels: u32,
    /// Steps at the coarsest level.
    pub coarse_steps: u32,
}

impl Pyramid {
    /// The pyramid whose blur matches `steps` exact ones, or `None` when they are few
    /// enough to run. The variances add up to the exact steps' N/2 pixels² per axis:
    /// `coarse_steps`·4^L/2 at the coarsest level, `SMOOTH_STEPS`·4^ℓ/2 at each finer level ℓ,
    /// about (4^L − 1)/12 for the coarsening's cells and 3·4^ℓ/4 for each interpolation (its
    /// ¾, ¼ weights), (4^L − 1)/4 in all.
    pub fn for_steps(steps: u32) -> Option<Pyramid> {
        if steps <= PYRAMID_ABOVE {
            return None;
        }
        let mut levels = 1;
        while steps >> (2 * levels) > COARSE_STEPS {
            levels += 1;
        }
        let cells = 4f64.powi(levels as i32);
        let extra = (cells - 1.0) * (1.0 / 12.0 + SMOOTH_STEPS as f64 / 6.0 + 1.0 / 4.0);
        let coarse_steps = ((steps as f64 / 2.0 - extra) * 2.0 / cells).round().max(1.0) as u32;
        Some(Pyramid { levels, coarse_steps })
    }

    /// The side of the coarsest cells in pixels: windows of tiles start on multiples of it,
    /// so their cells are the frame's.
    pub fn cell(&self) -> u32 {
        1 << self.levels
    }

    /// How far (pixels) a value reaches back into g0: the coarse steps, truncated at
    /// 5 of their standard deviations (beyond, the kernel holds 6·10⁻⁷ of its weight: a
    /// tile's window then moves g by under 10⁻⁴, far below one level of any picture; the
    /// exact steps keep 7, [`AnalysisParams::reach`]), and at every level its smoothing, its
    /// interpolation's neighbour cell and the coarsening's own cell.
    pub fn reach(&self) -> u32 {
        let coarse = (5.0 * (self.coarse_steps as f32 / 2.0).sqrt()).ceil() as u32;
        self.cell() * (coarse.min(self.coarse_steps) + SMOOTH_STEPS + 3)
    }

    /// How far (pixels) a value reaches back into g0 once the coarsest level is given (the
    /// frame's, diffused: [`cpu::Coarse`]): at every finer level its smoothing, its
    /// interpolation's neighbour cell and the coarsening's own cell, and the coarsest
    /// level's interpolation and cell.
    pub fn fine_reach(&self) -> u32 {
        (self.cell() - 1) * (SMOOTH_STEPS + 3) + 2 * self.cell()
    }
}

/// The uniform block shared by the analysis shaders (`Params` in analysis_common.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Uniforms {
    size: [u32; 2],
    iterations: u32,
    has_importance: u32,
    footprint: [f32; 2],
    slope: [f32; 2],
    angle: [f32; 2],
    nz_min: f32,
    per_height: f32,
}

crate::mirrors_wgsl!(
    MIRROR,
    Uniforms,
    48,
    "Params",
    "analysis_common.wgsl",
    include_str!("../../shaders/analysis_common.wgsl")
);

/// Guard for g0 near silhouettes: |g| ≤ 1/NZ_MIN (a slope of 87°).
const NZ_MIN: f32 = 0.05;

impl Uniforms {
    /// Diffusion iterations at full scale.
    pub fn iterations(&self) -> u32 {
        self.iterations
    }
}

impl AnalysisParams {
    /// Checks ranges; the message names the option.
    pub fn check(&self) -> Result<()> {
        crate::settings::check_range("analysis.scale", self.scale)?;
        if let Some(n) = self.iterations {
            crate::settings::check_range("analysis.iterations", n)?;
        }
        if let Importance::Focus { center, radius } = &self.importance {
            if !(center.is_finite() && *radius > 0.0 && radius.is_finite()) {
                return Err(Error::Invalid("--focus needs finite X,Y and a positive --focus-radius".into()));
            }
        }
        Ok(())
    }

    /// The pyramid the diffusion takes for `steps` full-scale steps, if any.
    pub fn pyramid(&self, steps: u32) -> Option<Pyramid> {
        let uniform = matches!(self.importance, Importance::Uniform);
        (self.diffusion == DiffusionMode::Auto && uniform).then(|| Pyramid::for_steps(steps)).flatten()
    }

    /// The pyramid of a frame `height` pixels tall, if any.
    pub fn pyramid_for(&self, height: u32) -> Option<Pyramid> {
        self.pyramid(self.iterations_for(height))
    }

    /// What tile windows of a frame `height` pixels tall must start on a multiple of
    /// (pixels): the pyramid's coarsest cell, else 1.
    pub fn alignment(&self, height: u32) -> u32 {
        self.pyramid_for(height).map_or(1, |p| p.cell())
    }

    /// Diffusion iterations at full scale for an image `height` pixels tall: the explicit
    /// 4-neighbour step with rate 1/4 blurs like a Gaussian of variance N/2 pixels².
    pub fn iterations_for(&self, height: u32) -> u32 {
        self.iterations.unwrap_or_else(|| {
            let sigma = self.scale * height as f32;
            (2.0 * sigma * sigma).round() as u32
        })
    }

    /// The shader uniforms for a `width` x `height` G-buffer (the whole frame, or the
    /// window of it that [`AnalysisParams::window`] says).
    pub fn uniforms(&self, width: u32, height: u32, footprint: (f32, f32), has_importance: bool) -> Uniforms {
        let frame_height = self.window.map_or(height, |w| w.frame.1);
        Uniforms {
            size: [width, height],
            iterations: self.iterations_for(frame_height),
            has_importance: has_importance as u32,
            footprint: [footprint.0, footprint.1],
            slope: [self.silhouette_slope.0, self.silhouette_slope.1],
            angle: [self.crease_angle.0.to_radians(), self.crease_angle.1.to_radians()],
            nz_min: NZ_MIN,
            per_height: frame_height as f32 / 8.0,
        }
    }

    /// The diffusion's standard deviation in pixels of a frame `height` pixels tall.
    pub fn blur_radius(&self, height: u32) -> f32 {
        (self.iterations_for(height) as f32 / 2.0).sqrt()
    }

    /// How far (in pixels) a descriptor value reaches back into the G-buffer: the edge and
    /// Hessian stencils (one pixel each; the Hessian also reads the conductance one pixel
    /// away) and the diffusion. The explicit step reaches one pixel per iteration, but its
    /// kernel (a lattice random walk of variance N/2 per axis) falls as exp(−d²/N): at
    /// 7 standard deviations it weighs e⁻²⁴·⁵ ≈ 2·10⁻¹¹, far below f32's resolution, so the
    /// reach is the smaller of the two.
    pub fn reach(&self, height: u32) -> u32 {
        if let Some(p) = self.pyramid_for(height) {
            return 2 + p.reach();
        }
        let n = self.iterations_for(height);
        let truncated = (7.0 * self.blur_radius(height)).ceil() as u32;
        2 + n.min(truncated)
    }

    /// Per-pixel importance in [0, 1] for a `width` x `height` G-buffer (a window of the
    /// frame's values when [`AnalysisParams::window`] is set), or `None` when uniform.
    pub fn importance_values(&self, width: u32, height: u32) -> Result<Option<Vec<f32>>> {
        let Some(w) = self.window else { return self.frame_importance(width, height) };
        let whole = crate::tiles::Rect::whole(w.frame.0, w.frame.1);
        Ok(self.frame_importance(w.frame.0, w.frame.1)?.map(|v| whole.crop(&v, &w.rect)))
    }

    /// Per-pixel importance of a whole `width` x `height` frame.
    fn frame_importance(&self, width: u32, height: u32) -> Result<Option<Vec<f32>>> {
        match &self.importance {
            Importance::Uniform => Ok(None),
            Importance::Map(path) => load_importance(path, width, height).map(Some),
            Importance::Focus { center, radius } => {
                let (w, h) = (width as f32, height as f32);
                let c = *center * Vec2::new(w, h);
                let r = radius * h;
                Ok(Some(
                    (0..width * height)
                        .map(|i| {
                            let p = Vec2::new((i % width) as f32 + 0.5, (i / width) as f32 + 0.5);
                            1.0 - crate::math::smoothstep(0.0, r, p.distance(c))
                        })
                        .collect(),
                ))
            }
        }
    }
}

fn load_importance(path: &Path, width: u32, height: u32) -> Result<Vec<f32>> {
    let img = crate::picture::read(path, "importance image")?;
    let grey =
        image::imageops::resize(&img.to_luma32f(), width, height, image::imageops::FilterType::Triangle);
    Ok(grey.into_raw().into_iter().map(|v| v.clamp(0.0, 1.0)).collect())
}

/// The descriptor read back to the CPU (or made by the CPU twin).
#[derive(Clone, Debug)]
pub struct Descriptor {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// (ws, wc, conductance c, iteration count) per pixel.
    pub edges: Vec<[f32; 4]>,
    /// The diffused depth gradient g.
    pub g: Vec<[f32; 2]>,
    /// (κu, κv, ux, uy) per pixel: κu ≥ κv per image height, u unit, view space (y up).
    pub curv: Vec<[f32; 4]>,
}

impl Descriptor {
    /// The pixels of `inner` (a rectangle of the frame, inside `window`) of this
    /// descriptor, which holds `window`.
    pub fn crop(&self, window: &crate::tiles::Rect, inner: &crate::tiles::Rect) -> Descriptor {
        Descriptor {
            width: inner.w,
            height: inner.h,
            edges: window.crop(&self.edges, inner),
            g: window.crop(&self.g, inner),
            curv: window.crop(&self.curv, inner),
        }
    }

    /// Silhouette weight.
    pub fn ws(&self, i: usize) -> f32 {
        self.edges[i][0]
    }
    /// Crease weight.
    pub fn wc(&self, i: usize) -> f32 {
        self.edges[i][1]
    }
    /// Conductance.
    pub fn conductance(&self, i: usize) -> f32 {
        self.edges[i][2]
    }
    /// Largest principal curvature.
    pub fn ku(&self, i: usize) -> f32 {
        self.curv[i][0]
    }
    /// Smallest principal curvature.
    pub fn kv(&self, i: usize) -> f32 {
        self.curv[i][1]
    }
    /// Principal direction of κu (view space, y up); v is u turned by +90°.
    pub fn u(&self, i: usize) -> Vec2 {
        Vec2::new(self.curv[i][2], self.curv[i][3])
    }
    /// Mean curvature H = (κu + κv) / 2.
    pub fn mean(&self, i: usize) -> f32 {
        0.5 * (self.curv[i][0] + self.curv[i][1])
    }
}
