//! The colour bar of a curvature view: the map from bottom to top, ticks at round values of
//! the quantity, their numbers, and the quantity's name and units. One layout serves both
//! outputs: painted into the picture with a small embedded 5x7 font (no font files), or
//! written as SVG (a gradient, lines and `<text>`).

use crate::color::to_srgb8;
use crate::view::colormap::Colormap;
use crate::view::quantity::Quantity;
use image::RgbaImage;
use std::fmt::Write as _;

/// A tick on the bar.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// The quantity's value.
    pub value: f32,
    /// Its position on the map.
    pub t: f32,
    /// Its row in the picture.
    pub y: u32,
    /// Its number as printed.
    pub label: String,
}

/// Where the legend goes in a picture.
#[derive(Clone, Debug, PartialEq)]
pub struct Legend {
    /// The bar: left, top, width, height in pixels.
    pub bar: [u32; 4],
    /// Map positions at the bar's bottom and top.
    pub span: (f32, f32),
    /// Ticks, bottom to top.
    pub ticks: Vec<Tick>,
    /// Name and units in the embedded font's capitals.
    pub title: &'static str,
    /// Name and units for SVG text.
    pub svg_title: &'static str,
    /// Font scale: glyphs are 5x7 cells of this many pixels.
    pub scale: u32,
    map: Colormap,
}

/// Glyph width and height in cells, and the advance.
const GLYPH: (u32, u32, u32) = (5, 7, 6);

impl Legend {
    /// The legend of `quantity` on `map` for a `width` x `height` picture.
    pub fn layout(width: u32, height: u32, quantity: Quantity, map: Colormap, range: f32) -> Legend {
        let scale = (height / 300).max(1);
        let values = tick_values(quantity, range);
        let label_cells = values.iter().map(|v| number(*v).len() as u32).max().unwrap_or(1);
        let margin = (height / 30).max(4);
        let bar_w = (height / 40).max(6);
        let bar_h = (height * 3 / 5).max(20).min(height.saturating_sub(2 * margin + 12 * scale));
        let left = width.saturating_sub(margin + label_cells * GLYPH.2 * scale + bar_w + 2 * scale + 4);
        let top = margin + 12 * scale;
        let span = match map.kind {
            crate::view::colormap::MapKind::Diverging => (-1.0, 1.0),
            _ => (0.0, 1.0),
        };
        let (lo, hi) = span;
        let row = |t: f32| top + bar_h - 1 - (((t - lo) / (hi - lo)) * (bar_h - 1) as f32).round() as u32;
        let ticks = values
            .into_iter()
            .map(|value| {
                let t = quantity.position(value, range);
                Tick { value, t, y: row(t), label: number(value) }
            })
            .collect();
        Legend {
            bar: [left, top, bar_w, bar_h],
            span,
            ticks,
            title: quantity.label(),
            svg_title: quantity.title(),
            scale,
            map,
        }
    }

    /// Map position at picture row `y` inside the bar.
    pub fn t_at_row(&self, y: u32) -> f32 {
        let [_, top, _, h] = self.bar;
        let f = (top + h - 1 - y.clamp(top, top + h - 1)) as f32 / (h - 1).max(1) as f32;
        self.span.0 + f * (self.span.1 - self.span.0)
    }

    /// Paints the legend into `img`: the bar, ticks, numbers and title (no panel: one would
    /// wash out the model where they overlap).
    pub fn paint(&self, img: &mut RgbaImage) {
        let [left, top, w, h] = self.bar;
        let s = self.scale;
        let right = (img.width()).saturating_sub(2);
        let title_w = self.title.len() as u32 * GLYPH.2 * s;
        for y in top..top + h {
            let c = self.map.sample(self.t_at_row(y)).map(to_srgb8);
            fill(img, [left, y, w, 1], [c[0], c[1], c[2], 255]);
        }
        for tick in &self.ticks {
            // Ticks cross the bar's right half, clear of the numbers' minus signs.
            fill(img, [left + w / 2, tick.y.saturating_sub(s / 2), w - w / 2 + s, s.max(1)], [0, 0, 0, 255]);
            let y = tick.y.saturating_sub(GLYPH.1 * s / 2);
            text(img, &tick.label, left + w + 4 * s, y, s);
        }
        let title_left = right.saturating_sub(title_w);
        text(img, self.title, title_left, top.saturating_sub(10 * s), s);
    }

    /// The legend as SVG elements (a group to put in the document).
    pub fn svg(&self) -> String {
        let [left, top, w, h] = self.bar;
        let s = self.scale as f32;
        let mut out = String::from("  <g id=\"legend\" font-family=\"sans-serif\">\n");
        let _ =
            writeln!(out, "    <defs><linearGradient id=\"legend-map\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">");
        for k in 0..=32 {
            let f = k as f32 / 32.0;
            let c = self.map.sample(self.span.0 + f * (self.span.1 - self.span.0)).map(to_srgb8);
            let _ = writeln!(
                out,
                "      <stop offset=\"{f:.4}\" stop-color=\"#{:02x}{:02x}{:02x}\"/>",
                c[0], c[1], c[2]
            );
        }
        let _ = writeln!(out, "    </linearGradient></defs>");
        let _ = writeln!(
            out,
            "    <rect x=\"{left}\" y=\"{top}\" width=\"{w}\" height=\"{h}\" fill=\"url(#legend-map)\"/>"
        );
        for tick in &self.ticks {
            let _ = writeln!(
                out,
                "    <line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#000\" stroke-width=\"{s}\"/>",
                left + w / 2,
                left + w + self.scale,
                y = tick.y
            );
            let _ = writeln!(
                out,
                "    <text x=\"{}\" y=\"{}\" font-size=\"{}\">{}</text>",
                left + w + 4 * self.scale,
                tick.y as f32 + 3.5 * s,
                8.0 * s,
                tick.label
            );
        }
        let _ = writeln!(
            out,
            "    <text x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"end\">{}</text>\n  </g>",
            left + w + 4 * self.scale + 5 * GLYPH.2 * self.scale,
            top as f32 - 3.0 * s,
            8.0 * s,
            self.svg_title
        );
        out
    }
}

/// Round values of `quantity` to tick: zero and a half, one and two ranges either side
/// (those within the map), the shape index's five landmarks, directions every 45°.
fn tick_values(quantity: Quantity, range: f32) -> Vec<f32> {
    let unit = match quantity {
        Quantity::Gaussian => range * range,
        _ => range,
    };
    match quantity {
        Quantity::ShapeIndex => vec![-1.0, -0.5, 0.0, 0.5, 1.0],
        Quantity::Directions => vec![0.0, 45.0, 90.0, 135.0, 180.0],
        Quantity::Curvedness => vec![0.0, 0.5 * unit, unit, 2.0 * unit],
        Quantity::None => vec![],
        _ => vec![-2.0 * unit, -unit, -0.5 * unit, 0.0, 0.5 * unit, unit, 2.0 * unit],
    }
}

/// A tick number: up to three significant digits, no trailing zeros.
fn number(v: f32) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s };
    s
}

/// Fills a rectangle (clipped to the picture), blending `rgba` over what is there.
fn fill(img: &mut RgbaImage, [x, y, w, h]: [u32; 4], rgba: [u8; 4]) {
    let a = rgba[3] as u32;
    for yy in y..(y + h).min(img.height()) {
        for xx in x..(x + w).min(img.width()) {
            let p = img.get_pixel_mut(xx, yy);
            // Straight alpha "over": what shows through is weighted by its own alpha.
            let under = p.0;
            let below = under[3] as u32 * (255 - a) / 255;
            let alpha = a + below;
            let mix =
                |c: usize| ((rgba[c] as u32 * a + under[c] as u32 * below + alpha / 2) / alpha.max(1)) as u8;
            p.0 = [mix(0), mix(1), mix(2), alpha as u8];
        }
    }
}

/// Writes `s` in black from (x, y), each font cell `scale` pixels.
fn text(img: &mut RgbaImage, s: &str, x: u32, y: u32, scale: u32) {
    for (k, ch) in s.chars().enumerate() {
        let rows = glyph(ch);
        for (r, bits) in rows.iter().enumerate() {
            for c in 0..GLYPH.0 {
                if bits & (1 << (GLYPH.0 - 1 - c)) != 0 {
                    let px = x + (k as u32 * GLYPH.2 + c) * scale;
                    fill(img, [px, y + r as u32 * scale, scale, scale], [0, 0, 0, 255]);
                }
            }
        }
    }
}

/// The 5x7 cells of a character (rows top down, bit 4 the left column); unknown: blank.
fn glyph(ch: char) -> [u8; 7] {
    match ch {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1E, 0x01, 0x01, 0x0E, 0x01, 0x01, 0x1E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        '^' => [0x04, 0x0A, 0x11, 0x00, 0x00, 0x00, 0x00],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x19, 0x15, 0x13, 0x11, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        _ => [0; 7],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short() {
        assert_eq!(number(4.0), "4");
        assert_eq!(number(-0.5), "-0.5");
        assert_eq!(number(64.0), "64");
        assert_eq!(number(0.125), "0.125");
        assert_eq!(number(1234.0), "1234");
    }

    #[test]
    fn every_title_character_has_a_glyph() {
        for q in [
            Quantity::Mean,
            Quantity::Gaussian,
            Quantity::Max,
            Quantity::Min,
            Quantity::ShapeIndex,
            Quantity::Curvedness,
            Quantity::Directions,
        ] {
            for ch in q.label().chars().filter(|c| *c != ' ') {
                assert!(glyph(ch) != [0; 7], "{ch} in {}", q.label());
            }
        }
    }
}
