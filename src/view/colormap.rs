//! Colour maps for the curvature views, defined once as data: control points in OKLCh
//! (lightness, chroma, hue°) interpolated in OKLab (Ottosson 2020), a space in which equal
//! steps look equal. Diverging maps keep the lightness symmetric about a light neutral
//! centre, sequential maps raise it monotonically and the cyclic one holds it constant, so
//! the lightness alone reads correctly in grey print; the blue–orange and purple–green
//! pairs stay distinct for red–green colour-blind readers (the two hues differ along the
//! blue–yellow axis, which deuteranopes and protanopes keep). `warm-cold` is the original
//! map (linear RGB stops), kept as the default for mean curvature.

use std::sync::OnceLock;

/// What a map is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapKind {
    /// Signed quantities: t in [-1, 1], neutral at 0.
    Diverging,
    /// Magnitudes: t in [0, 1].
    Sequential,
    /// Angles: t in [0, 1) wraps around.
    Cyclic,
}

/// A named colour map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Colormap {
    /// The name settings use.
    pub name: &'static str,
    /// Signed, magnitude or angle.
    pub kind: MapKind,
    /// What it is and where it comes from.
    pub source: &'static str,
    points: Points,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Points {
    /// Linear RGB stops, interpolated in linear RGB.
    LinearRgb(&'static [[f32; 3]]),
    /// OKLCh stops, interpolated in OKLab.
    Oklch(&'static [[f32; 3]]),
}

/// Every map, the defaults first for each kind.
pub const MAPS: [Colormap; 7] = [
    Colormap {
        name: "warm-cold",
        kind: MapKind::Diverging,
        source: "lightwarp's original map: deep blue, light blue, grey, orange, deep red (linear RGB)",
        points: Points::LinearRgb(&[
            [0.02, 0.08, 0.45],
            [0.30, 0.55, 0.90],
            [0.80, 0.80, 0.78],
            [0.95, 0.45, 0.10],
            [0.55, 0.04, 0.02],
        ]),
    },
    Colormap {
        name: "blue-orange",
        kind: MapKind::Diverging,
        source: "OKLab diverging, symmetric lightness 0.45–0.96, colour-blind safe",
        points: Points::Oklch(&[
            [0.45, 0.13, 255.0],
            [0.72, 0.08, 245.0],
            [0.96, 0.0, 0.0],
            [0.72, 0.10, 65.0],
            [0.45, 0.10, 45.0],
        ]),
    },
    Colormap {
        name: "purple-green",
        kind: MapKind::Diverging,
        source: "OKLab diverging, symmetric lightness 0.42–0.96, colour-blind safe",
        points: Points::Oklch(&[
            [0.42, 0.13, 310.0],
            [0.72, 0.09, 315.0],
            [0.96, 0.0, 0.0],
            [0.72, 0.11, 145.0],
            [0.42, 0.10, 150.0],
        ]),
    },
    Colormap {
        name: "ember",
        kind: MapKind::Sequential,
        source: "OKLab sequential, lightness 0.18–0.96 rising linearly, purple through red to pale yellow",
        points: Points::Oklch(&[
            [0.18, 0.08, 295.0],
            [0.44, 0.16, 350.0],
            [0.70, 0.16, 45.0],
            [0.96, 0.09, 100.0],
        ]),
    },
    Colormap {
        name: "grey",
        kind: MapKind::Sequential,
        source: "OKLab lightness 0.15–0.97, no chroma",
        points: Points::Oklch(&[[0.15, 0.0, 0.0], [0.97, 0.0, 0.0]]),
    },
    Colormap {
        name: "hue",
        kind: MapKind::Cyclic,
        source: "OKLCh hue circle at constant lightness 0.72 and chroma 0.11 (isoluminant)",
        points: Points::Oklch(&[
            [0.72, 0.11, 0.0],
            [0.72, 0.11, 90.0],
            [0.72, 0.11, 180.0],
            [0.72, 0.11, 270.0],
            [0.72, 0.11, 360.0],
        ]),
    },
    Colormap {
        name: "hue-dark",
        kind: MapKind::Cyclic,
        source:
            "OKLCh hue circle at constant lightness 0.55 and chroma 0.12 (isoluminant, for light strokes)",
        points: Points::Oklch(&[
            [0.55, 0.12, 0.0],
            [0.55, 0.12, 90.0],
            [0.55, 0.12, 180.0],
            [0.55, 0.12, 270.0],
            [0.55, 0.12, 360.0],
        ]),
    },
];

impl Colormap {
    /// The map called `name`.
    pub fn named(name: &str) -> Option<Colormap> {
        MAPS.iter().copied().find(|m| m.name == name)
    }

    /// The first (default) map of `kind`.
    pub fn default_for(kind: MapKind) -> Colormap {
        MAPS.iter().copied().find(|m| m.kind == kind).expect("every kind has a map")
    }

    /// Linear RGB at `t`: [-1, 1] for a diverging map, [0, 1] otherwise (a cyclic map wraps).
    pub fn sample(&self, t: f32) -> [f32; 3] {
        let u = match self.kind {
            MapKind::Diverging => (t.clamp(-1.0, 1.0) + 1.0) * 0.5,
            MapKind::Sequential => t.clamp(0.0, 1.0),
            MapKind::Cyclic => t - crate::math::floor_fast(t),
        };
        match self.points {
            Points::LinearRgb(p) => lerp_stops(p, u, |c| c),
            Points::Oklch(p) => oklab_to_linear_srgb(lerp_stops(p, u, oklch_to_oklab)),
        }
    }

    /// OKLab lightness at `t` (what a grey print shows).
    pub fn lightness(&self, t: f32) -> f32 {
        linear_srgb_to_oklab(self.sample(t))[0]
    }
}

/// A map sampled once for a frame: linear RGB, and the grey of the same lightness, at
/// `LUT_SIZE` evenly spaced positions of [0, 1].
pub struct Lut {
    kind: MapKind,
    colour: Vec<[f32; 3]>,
    grey: Vec<[f32; 3]>,
    /// `colour` in sRGB8: a pixel at full strength without ink is one copy.
    srgb8: Vec<[u8; 3]>,
    /// `colour` faded towards `grey` at strengths k / FADE_STEPS, in sRGB8, position by
    /// position; made on first use.
    faded8: OnceLock<Vec<[u8; 3]>>,
}

const LUT_SIZE: usize = 1024;

/// Steps of strength in the faded table ([`Lut::faded_srgb8`]): rounding a strength to
/// the nearest step moves a channel of these maps by under half an 8-bit level (tested).
const FADE_STEPS: usize = 256;

impl Lut {
    /// The table of `map`.
    pub fn new(map: &Colormap) -> Lut {
        let span = |u: f32| match map.kind {
            MapKind::Diverging => 2.0 * u - 1.0,
            _ => u,
        };
        let at = |k: usize| span(k as f32 / (LUT_SIZE - 1) as f32);
        let colour: Vec<[f32; 3]> = (0..LUT_SIZE).map(|k| map.sample(at(k))).collect();
        let grey =
            colour.iter().map(|c| oklab_to_linear_srgb([linear_srgb_to_oklab(*c)[0], 0.0, 0.0])).collect();
        let srgb8 = colour.iter().map(|c| c.map(crate::color::to_srgb8_fast)).collect();
        Lut { kind: map.kind, colour, grey, srgb8, faded8: OnceLock::new() }
    }

    /// The table of `map` (one of [`MAPS`]), made once for the process: views made one
    /// after another (a viewer, a turntable, tiles) share it.
    pub fn shared(map: &Colormap) -> &'static Lut {
        static TABLES: [OnceLock<Lut>; MAPS.len()] = [const { OnceLock::new() }; MAPS.len()];
        // Maps are made only here, in MAPS, and their names differ.
        let k = MAPS.iter().position(|m| m.name == map.name).expect("every map is one of MAPS");
        TABLES[k].get_or_init(|| Lut::new(map))
    }

    /// The faded table in sRGB8, made on first use: [`Lut::faded_cells`] index it.
    pub fn faded_srgb8(&self) -> &[[u8; 3]] {
        self.faded8.get_or_init(|| self.faded_table())
    }

    /// The faded table's cells for positions `t` and strengths `s`, a row at a time: a loop
    /// without table reads, which vectorizes (the reads then come one per pixel).
    pub fn faded_cells(&self, t: &[f32], s: &[f32], cells: &mut [u32]) {
        for ((c, &t), &s) in cells.iter_mut().zip(t).zip(s) {
            *c = self.faded_cell(t, s) as u32;
        }
    }

    #[inline(always)]
    fn faded_cell(&self, t: f32, strength: f32) -> usize {
        // A NaN strength (no value) lands on step 0, as the index does on entry 0.
        let step =
            ((strength.clamp(0.0, 1.0) * FADE_STEPS as f32 + 0.5) as i32).min(FADE_STEPS as i32) as usize;
        self.index(t) * (FADE_STEPS + 1) + step
    }

    /// sRGB8 at `t`, at full strength: what [`Lut::get`] with strength 1 gives, encoded.
    pub fn get_srgb8(&self, t: f32) -> [u8; 3] {
        self.srgb8[self.index(t)]
    }

    #[inline(always)]
    fn index(&self, t: f32) -> usize {
        let u = match self.kind {
            MapKind::Diverging => (t.clamp(-1.0, 1.0) + 1.0) * 0.5,
            MapKind::Sequential => t.clamp(0.0, 1.0),
            MapKind::Cyclic => t - crate::math::floor_fast(t),
        };
        // NaN (no value) lands on the first entry rather than out of bounds; u ≥ 0, so
        // adding a half rounds (`round` is a libm call here, a third of the view's time).
        // Through i32, which a loop of these vectorizes (a conversion to usize does not).
        ((u * (LUT_SIZE - 1) as f32 + 0.5) as i32).min(LUT_SIZE as i32 - 1) as usize
    }

    /// Linear RGB at `t`, faded towards its grey by `1 - strength`.
    pub fn get(&self, t: f32, strength: f32) -> [f32; 3] {
        self.faded(self.index(t), strength)
    }

    /// Every entry faded at every step, encoded: positions in parallel, each one's linear
    /// colours encoded in one tight loop (which vectorizes).
    fn faded_table(&self) -> Vec<[u8; 3]> {
        use rayon::prelude::*;
        let mut table = vec![[0u8; 3]; LUT_SIZE * (FADE_STEPS + 1)];
        table.par_chunks_mut(FADE_STEPS + 1).enumerate().for_each(|(k, out)| {
            let linear: Vec<f32> =
                (0..=FADE_STEPS).flat_map(|j| self.faded(k, j as f32 / FADE_STEPS as f32)).collect();
            let encoded: Vec<u8> = linear.iter().map(|&v| crate::color::to_srgb8_fast(v)).collect();
            out.iter_mut().zip(encoded.chunks_exact(3)).for_each(|(o, e)| o.copy_from_slice(e));
        });
        table
    }

    /// Entry `k` faded towards its grey by `1 - strength`.
    fn faded(&self, k: usize, strength: f32) -> [f32; 3] {
        if strength == 1.0 {
            return self.colour[k];
        }
        let (c, g) = (self.colour[k], self.grey[k]);
        std::array::from_fn(|i| g[i] + (c[i] - g[i]) * strength)
    }
}

/// Piecewise-linear interpolation of evenly spaced stops at u in [0, 1], each stop taken
/// through `space` first (only the two around u).
fn lerp_stops(stops: &[[f32; 3]], u: f32, space: impl Fn([f32; 3]) -> [f32; 3]) -> [f32; 3] {
    let x = u * (stops.len() - 1) as f32;
    let k = (x.floor() as usize).min(stops.len() - 2);
    let f = x - k as f32;
    let (a, b) = (space(stops[k]), space(stops[k + 1]));
    std::array::from_fn(|c| a[c] * (1.0 - f) + b[c] * f)
}

/// OKLCh (L, C, h in degrees) to OKLab.
fn oklch_to_oklab([l, c, h]: [f32; 3]) -> [f32; 3] {
    let h = h.to_radians();
    [l, c * h.cos(), c * h.sin()]
}

/// OKLab to linear sRGB, clipped to the gamut.
pub fn oklab_to_linear_srgb([l, a, b]: [f32; 3]) -> [f32; 3] {
    let l_ = l + 0.396_337_78 * a + 0.215_803_76 * b;
    let m_ = l - 0.105_561_346 * a - 0.063_854_17 * b;
    let s_ = l - 0.089_484_18 * a - 1.291_485_5 * b;
    let (l3, m3, s3) = (l_ * l_ * l_, m_ * m_ * m_, s_ * s_ * s_);
    [
        4.076_741_7 * l3 - 3.307_711_6 * m3 + 0.230_969_94 * s3,
        -1.268_438 * l3 + 2.609_757_4 * m3 - 0.341_319_38 * s3,
        -0.004_196_086_3 * l3 - 0.703_418_6 * m3 + 1.707_614_7 * s3,
    ]
    .map(|v| v.clamp(0.0, 1.0))
}

/// Linear sRGB to OKLab.
pub fn linear_srgb_to_oklab([r, g, b]: [f32; 3]) -> [f32; 3] {
    let l = (0.412_221_46 * r + 0.536_332_55 * g + 0.051_445_995 * b).cbrt();
    let m = (0.211_903_5 * r + 0.680_699_5 * g + 0.107_396_96 * b).cbrt();
    let s = (0.088_302_46 * r + 0.281_718_85 * g + 0.629_978_7 * b).cbrt();
    [
        0.210_454_26 * l + 0.793_617_8 * m - 0.004_072_047 * s,
        1.977_998_5 * l - 2.428_592_2 * m + 0.450_593_7 * s,
        0.025_904_037 * l + 0.782_771_77 * m - 0.808_675_77 * s,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oklab_round_trips() {
        for rgb in [[0.2, 0.5, 0.8], [1.0, 1.0, 1.0], [0.9, 0.1, 0.05]] {
            let back = oklab_to_linear_srgb(linear_srgb_to_oklab(rgb));
            assert!(rgb.iter().zip(back).all(|(a, b)| (a - b).abs() < 1e-4), "{rgb:?} -> {back:?}");
        }
        // White is L = 1, a = b = 0.
        let w = linear_srgb_to_oklab([1.0; 3]);
        assert!((w[0] - 1.0).abs() < 1e-4 && w[1].abs() < 1e-4 && w[2].abs() < 1e-4, "{w:?}");
    }

    #[test]
    fn lightness_reads_in_grey_print() {
        let steps = |m: &Colormap, lo: f32, hi: f32| -> Vec<f32> {
            (0..=20).map(|i| m.lightness(lo + (hi - lo) * i as f32 / 20.0)).collect()
        };
        for m in MAPS.iter().filter(|m| m.name != "warm-cold") {
            match m.kind {
                MapKind::Sequential => {
                    let l = steps(m, 0.0, 1.0);
                    assert!(l.windows(2).all(|w| w[1] > w[0]), "{}: lightness rises: {l:?}", m.name);
                }
                MapKind::Diverging => {
                    let l = steps(m, -1.0, 1.0);
                    assert!(l.windows(2).take(10).all(|w| w[1] > w[0]), "{}: rises to the centre", m.name);
                    assert!(l.windows(2).skip(10).all(|w| w[1] < w[0]), "{}: falls after it", m.name);
                    for i in 0..=10 {
                        assert!((l[i] - l[20 - i]).abs() < 0.03, "{}: symmetric at {i}: {l:?}", m.name);
                    }
                }
                MapKind::Cyclic => {
                    let l = steps(m, 0.0, 1.0);
                    assert!(l.iter().all(|v| (v - l[0]).abs() < 0.02), "{}: constant: {l:?}", m.name);
                    let (a, b) = (m.sample(0.0), m.sample(1.0 - 1e-6));
                    assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-3), "{} wraps", m.name);
                }
            }
        }
    }

    #[test]
    fn the_faded_table_is_the_encoded_fade_within_one_level() {
        use crate::color::to_srgb8_fast;
        // sRGB8 at `t` faded by `1 - s`, the strength rounded to a step of the table.
        let faded = |lut: &Lut, t: f32, s: f32| lut.faded_srgb8()[lut.faded_cell(t, s)];
        for m in &MAPS {
            let lut = Lut::shared(m);
            let (mut worst, mut apart) = (0, 0);
            for k in 0..=500 {
                let t = match m.kind {
                    MapKind::Diverging => -1.0 + k as f32 / 250.0,
                    _ => k as f32 / 500.0,
                };
                for j in 0..=300 {
                    let s = j as f32 / 300.0;
                    let (got, want) = (faded(lut, t, s), lut.get(t, s).map(to_srgb8_fast));
                    let d = got.iter().zip(want).map(|(a, b)| a.abs_diff(b)).max().unwrap_or(0);
                    worst = worst.max(d);
                    apart += usize::from(d > 0);
                }
            }
            assert!(worst <= 1, "{}: {worst} levels apart", m.name);
            // Rounding the strength moves most colours by less than the encoding's rounding.
            assert!(apart * 4 < 501 * 301, "{}: {apart} colours a level apart", m.name);
            // At the steps themselves, exact.
            assert_eq!(faded(lut, 0.3, 0.5), lut.get(0.3, 0.5).map(to_srgb8_fast), "{}", m.name);
        }
    }
}
