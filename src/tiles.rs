//! **tiles**: frames larger than one pass can hold, cut into tiles. Each tile's passes run on
//! a *window* of the (supersampled) frame: its *core* extended on every side by a halo as
//! wide as every neighbourhood operation that follows reaches (the edge and Hessian
//! stencils, the diffusion, the curvature view's ink, quantization's filters), so the core's
//! pixels are those of the whole frame; the cores are stitched.
//!
//! Rectangles are in pixels of the frame they belong to, row 0 at the top.

/// A rectangle of pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x: u32,
    /// Top row.
    pub y: u32,
    /// Width.
    pub w: u32,
    /// Height.
    pub h: u32,
}

impl Rect {
    /// The rectangle at the origin of a `w` x `h` frame that covers all of it.
    pub fn whole(w: u32, h: u32) -> Rect {
        Rect { x: 0, y: 0, w, h }
    }

    /// Pixel count.
    pub fn area(&self) -> u64 {
        self.w as u64 * self.h as u64
    }

    /// The rectangle scaled by `k` (output pixels to supersampled ones).
    pub fn scaled(&self, k: u32) -> Rect {
        Rect { x: self.x * k, y: self.y * k, w: self.w * k, h: self.h * k }
    }

    /// The rectangle divided by `k` (supersampled pixels to output ones; exact when the
    /// sides are multiples of `k`).
    pub fn scaled_down(&self, k: u32) -> Rect {
        Rect { x: self.x / k, y: self.y / k, w: self.w / k, h: self.h / k }
    }

    /// Grown by `by` on every side, clipped to a `w` x `h` frame.
    pub fn grown(&self, by: u32, (w, h): (u32, u32)) -> Rect {
        let (x0, y0) = (self.x.saturating_sub(by), self.y.saturating_sub(by));
        let (x1, y1) = ((self.x + self.w + by).min(w), (self.y + self.h + by).min(h));
        Rect { x: x0, y: y0, w: x1 - x0, h: y1 - y0 }
    }

    /// The pixels both rectangles hold, if any.
    pub fn intersection(&self, other: &Rect) -> Option<Rect> {
        let (x0, y0) = (self.x.max(other.x), self.y.max(other.y));
        let (x1, y1) = ((self.x + self.w).min(other.x + other.w), (self.y + self.h).min(other.y + other.h));
        (x1 > x0 && y1 > y0).then_some(Rect { x: x0, y: y0, w: x1 - x0, h: y1 - y0 })
    }

    /// `inner` (a rectangle of the same frame, inside this one) relative to this one.
    pub fn local(&self, inner: &Rect) -> Rect {
        Rect { x: inner.x - self.x, y: inner.y - self.y, ..*inner }
    }

    /// Copies the rows of `inner` (relative to `self`, see [`Rect::local`]) out of `data`,
    /// a row-major buffer of this rectangle's size.
    pub fn crop<T: Copy>(&self, data: &[T], inner: &Rect) -> Vec<T> {
        let l = self.local(inner);
        let mut out = Vec::with_capacity(inner.area() as usize);
        for row in l.y..l.y + l.h {
            let start = (row * self.w + l.x) as usize;
            out.extend_from_slice(&data[start..start + l.w as usize]);
        }
        out
    }
}

/// One tile: the part of the output it finishes, and the window its passes run on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tile {
    /// In output pixels.
    pub core: Rect,
    /// In output pixels: the core grown by what the picture's own filters reach
    /// (quantization), clipped at the output's sides.
    pub region: Rect,
    /// In pixels of the supersampled frame: the region times the supersampling, grown by
    /// the halo (clipped at the frame's sides).
    pub window: Rect,
}

/// How a frame is cut.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// The output size.
    pub output: (u32, u32),
    /// Supersampling: the frame is `supersample` times the output on each side.
    pub supersample: u32,
    /// Halo in frame pixels.
    pub halo: u32,
    /// The tiles, by rows, left to right.
    pub tiles: Vec<Tile>,
}

impl Plan {
    /// One tile: the whole frame.
    pub fn whole(output: (u32, u32), supersample: u32) -> Plan {
        let core = Rect::whole(output.0, output.1);
        let tiles = vec![Tile { core, region: core, window: core.scaled(supersample) }];
        Plan { output, supersample, halo: 0, tiles }
    }

    /// Cuts an `output`-sized picture rendered at `supersample` times its size into cores
    /// of at most `side` output pixels a side; each region is its core grown by
    /// `output_halo` output pixels, each window its region grown by `halo` frame pixels.
    /// Halos are rounded up to even counts (the frame's to a multiple of twice the
    /// supersampling) and `side` down to an even one, so every window starts on an even
    /// pixel (the rasterizer's 2x2 derivative quads then line up with the whole frame's)
    /// and on an output pixel's first sample; and all three to multiples of what makes
    /// windows start on a multiple of `align` frame pixels (a power of two: the
    /// diffusion pyramid's cells, [`crate::analysis::Pyramid::cell`]).
    pub fn new(
        output: (u32, u32),
        supersample: u32,
        side: u32,
        output_halo: u32,
        halo: u32,
        align: u32,
    ) -> Plan {
        debug_assert!(align.is_power_of_two());
        // Output pixels that span a multiple of `align` frame pixels (a power of two).
        let unit = (align / gcd(align, supersample)).max(2);
        let side = (side / unit * unit).max(unit);
        let output_halo = output_halo.next_multiple_of(unit);
        let mut tiles = Vec::new();
        for y in (0..output.1).step_by(side as usize) {
            for x in (0..output.0).step_by(side as usize) {
                let core = Rect { x, y, w: side.min(output.0 - x), h: side.min(output.1 - y) };
                // The window is set by `with_halo`.
                tiles.push(Tile { core, region: core.grown(output_halo, output), window: core });
            }
        }
        Plan { output, supersample, halo: 0, tiles }.with_halo(halo, align)
    }

    /// The same cores and regions with windows grown by `halo` frame pixels instead,
    /// rounded up to a multiple of 2k and of `align`, so windows start on an even pixel, an
    /// output pixel's first sample and a multiple of `align` (see [`Plan::new`]).
    pub fn with_halo(&self, halo: u32, align: u32) -> Plan {
        let k = self.supersample;
        let halo = halo.next_multiple_of(2 * k * align / gcd(2 * k, align));
        let frame = (self.output.0 * k, self.output.1 * k);
        let tiles =
            self.tiles.iter().map(|t| Tile { window: t.region.scaled(k).grown(halo, frame), ..*t }).collect();
        Plan { halo, tiles, ..*self }
    }

    /// Whether the frame is cut at all.
    pub fn is_whole(&self) -> bool {
        self.tiles.len() == 1
            && self.tiles[0].window == Rect::whole(self.output.0, self.output.1).scaled(self.supersample)
    }

    /// The largest window of the plan.
    pub fn largest_window(&self) -> (u32, u32) {
        let w = self.tiles.iter().map(|t| t.window.w).max().unwrap_or(0);
        let h = self.tiles.iter().map(|t| t.window.h).max().unwrap_or(0);
        (w, h)
    }
}

fn gcd(a: u32, b: u32) -> u32 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// Pastes `part` (a row-major `core`-sized buffer) into `whole` (row-major, `width` wide).
pub fn paste<T: Copy>(whole: &mut [T], width: u32, core: &Rect, part: &[T]) {
    for row in 0..core.h {
        let from = (row * core.w) as usize;
        let to = ((core.y + row) * width + core.x) as usize;
        whole[to..to + core.w as usize].copy_from_slice(&part[from..from + core.w as usize]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cores_cover_the_output_once_and_windows_hold_their_halo() {
        let plan = Plan::new((300, 200), 2, 64, 3, 5, 1);
        assert_eq!(plan.halo, 8);
        let mut seen = vec![0u8; 300 * 200];
        for t in &plan.tiles {
            for y in t.core.y..t.core.y + t.core.h {
                for x in t.core.x..t.core.x + t.core.w {
                    seen[(y * 300 + x) as usize] += 1;
                }
            }
            assert_eq!(t.region, t.core.grown(4, (300, 200)));
            let c = t.region.scaled(2);
            assert!(t.window.x % 4 == 0 && t.window.y % 4 == 0);
            assert!(t.window.x == 0 || c.x - t.window.x == 8);
            assert!(t.window.x + t.window.w == 600 || t.window.x + t.window.w - (c.x + c.w) == 8);
        }
        assert!(seen.iter().all(|&n| n == 1));
        assert_eq!(plan.tiles.len(), 5 * 4);
    }

    #[test]
    fn windows_start_on_the_alignment() {
        for (ss, align) in [(1, 8), (2, 8), (3, 4), (2, 1), (4, 2)] {
            let plan = Plan::new((500, 300), ss, 70, 3, 13, align);
            assert!(plan.tiles.len() > 4);
            for t in &plan.tiles {
                assert!(t.window.x % align == 0 && t.window.y % align == 0, "{ss} {align}: {:?}", t.window);
                assert!(t.window.x % 2 == 0 && t.core.x * ss % align == 0);
            }
        }
    }

    #[test]
    fn crop_and_paste_are_inverse() {
        let outer = Rect { x: 10, y: 20, w: 5, h: 4 };
        let data: Vec<u32> = (0..20).collect();
        let inner = Rect { x: 11, y: 21, w: 3, h: 2 };
        assert_eq!(outer.crop(&data, &inner), [6, 7, 8, 11, 12, 13]);
        let mut whole = vec![0u32; 20];
        paste(&mut whole, 5, &outer.local(&inner), &outer.crop(&data, &inner));
        assert_eq!(whole[6..9], [6, 7, 8]);
    }
}
