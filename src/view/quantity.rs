//! The quantities a curvature view shows, from the descriptor's principal curvatures κu ≥ κv
//! (per image height, concave positive): their closed forms, their units, and where each
//! value falls on its colour map.
//!
//! `range` r means one thing for all: the curvature (per image height) that reaches about
//! three quarters of the scale, t = tanh(q / r); the Gaussian curvature, a product of two
//! curvatures, is compared with r². The shape index is already in [-1, 1] and ignores r;
//! directions are coloured by angle and fade to grey where the curvedness is small
//! against r.

use crate::analysis::Descriptor;
use crate::view::colormap::MapKind;

/// A quantity of the descriptor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Quantity {
    /// Mean curvature H = (κu + κv) / 2.
    #[default]
    Mean,
    /// Gaussian curvature K = κu κv.
    Gaussian,
    /// The larger principal curvature κu.
    Max,
    /// The smaller principal curvature κv.
    Min,
    /// Koenderink's shape index S = (2/π) atan((κu + κv) / (κu − κv)), in [-1, 1].
    ShapeIndex,
    /// Curvedness C = √((κu² + κv²) / 2).
    Curvedness,
    /// The direction of κu in the picture, an angle in [0°, 180°).
    Directions,
    /// No quantity: the surface is paper white (for hatching).
    None,
}

/// Below this curvedness (per image height) the shape index is undefined: a plane.
const FLAT: f32 = 1e-3;

impl Quantity {
    /// The value at pixel `i` in the quantity's own units (directions: degrees).
    pub fn value(self, desc: &Descriptor, i: usize) -> f32 {
        let (ku, kv) = (desc.ku(i), desc.kv(i));
        match self {
            Quantity::Mean => 0.5 * (ku + kv),
            Quantity::Gaussian => ku * kv,
            Quantity::Max => ku,
            Quantity::Min => kv,
            Quantity::ShapeIndex => shape_index(ku, kv),
            Quantity::Curvedness => curvedness(ku, kv),
            Quantity::Directions => direction_degrees(desc, i),
            Quantity::None => 0.0,
        }
    }

    /// The kind of map the quantity needs.
    pub fn map_kind(self) -> MapKind {
        match self {
            Quantity::Curvedness | Quantity::None => MapKind::Sequential,
            Quantity::Directions => MapKind::Cyclic,
            _ => MapKind::Diverging,
        }
    }

    /// Where `value` falls on the map: [-1, 1] diverging, [0, 1] sequential or cyclic.
    pub fn position(self, value: f32, range: f32) -> f32 {
        match self {
            Quantity::Gaussian => tanh(value / (range * range)),
            Quantity::ShapeIndex => value.clamp(-1.0, 1.0),
            Quantity::Directions => value / 180.0,
            Quantity::None => 1.0,
            _ => tanh(value / range),
        }
    }

    /// The value at map position `t` (the inverse of [`Quantity::position`]; ticks).
    pub fn value_at(self, t: f32, range: f32) -> f32 {
        match self {
            Quantity::Gaussian => t.atanh() * range * range,
            Quantity::ShapeIndex => t,
            Quantity::Directions => t * 180.0,
            Quantity::None => 0.0,
            _ => t.atanh() * range,
        }
    }

    /// How strongly the colour shows at pixel `i`, in [0, 1]: directions fade where the
    /// surface is flat against `range`, everything else shows fully.
    pub fn strength(self, desc: &Descriptor, i: usize, range: f32) -> f32 {
        match self {
            Quantity::Directions => direction_strength(desc.ku(i), desc.kv(i), range),
            _ => 1.0,
        }
    }

    /// Name and units as SVG text shows them.
    pub fn title(self) -> &'static str {
        match self {
            Quantity::Mean => "H per image height",
            Quantity::Gaussian => "K per image height²",
            Quantity::Max => "κu per image height",
            Quantity::Min => "κv per image height",
            Quantity::ShapeIndex => "shape index S",
            Quantity::Curvedness => "C per image height",
            Quantity::Directions => "u direction, degrees",
            Quantity::None => "",
        }
    }

    /// Symbol and units for a legend painted with the embedded font (capitals only).
    pub fn label(self) -> &'static str {
        match self {
            Quantity::Mean => "H PER IMAGE HEIGHT",
            Quantity::Gaussian => "K PER IMAGE HEIGHT^2",
            Quantity::Max => "KU PER IMAGE HEIGHT",
            Quantity::Min => "KV PER IMAGE HEIGHT",
            Quantity::ShapeIndex => "SHAPE INDEX S",
            Quantity::Curvedness => "C PER IMAGE HEIGHT",
            Quantity::Directions => "U DIRECTION DEG",
            Quantity::None => "",
        }
    }
}

/// Koenderink's shape index for κu ≥ κv: −1 a convex cap, −1/2 a convex cylinder, 0 a
/// saddle, 1/2 a concave cylinder, 1 a cup (concave positive, as everywhere here); 0 where
/// the surface is flat.
pub fn shape_index(ku: f32, kv: f32) -> f32 {
    if curvedness(ku, kv) < FLAT {
        return 0.0;
    }
    // atan2 keeps the umbilic (κu = κv) finite: ±1. The fast one is within 2e-6 of it.
    std::f32::consts::FRAC_2_PI
        * crate::math::atan2_fast(ku + kv, ku - kv)
            .clamp(-std::f32::consts::FRAC_PI_2, std::f32::consts::FRAC_PI_2)
}

/// tanh by its (7, 6) Padé approximant, within 1e-4 of it (a tenth of a colour table's
/// step; libm's tanh was a third of a curvature view's time); ±1 beyond |x| = 4.97.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    let x = x.clamp(-4.97, 4.97);
    let x2 = x * x;
    let num = x * (135_135.0 + x2 * (17_325.0 + x2 * (378.0 + x2)));
    let den = 135_135.0 + x2 * (62_370.0 + x2 * (3_150.0 + x2 * 28.0));
    (num / den).clamp(-1.0, 1.0)
}

/// Curvedness √((κu² + κv²) / 2).
#[inline(always)]
pub fn curvedness(ku: f32, kv: f32) -> f32 {
    (0.5 * (ku * ku + kv * kv)).sqrt()
}

/// How strongly a direction shows where the principal curvatures are `ku`, `kv`: it fades
/// where the surface is flat against `range`.
#[inline(always)]
pub(crate) fn direction_strength(ku: f32, kv: f32, range: f32) -> f32 {
    tanh(curvedness(ku, kv) / range)
}

/// The directions view's map positions ([`Quantity::position`] of the value) and strengths
/// ([`Quantity::strength`]) of a row of the descriptor's `curv`, in one tight loop: the
/// same arithmetic, vectorized.
pub fn directions_row(curv: &[[f32; 4]], range: f32, (t, s): (&mut [f32], &mut [f32])) {
    for ((c, t), s) in curv.iter().zip(t).zip(s) {
        *t = Quantity::Directions.position(angle_degrees(c[2], c[3]), range);
        *s = direction_strength(c[0], c[1], range);
    }
}

/// The angle of u from the picture's x axis, counter-clockwise on screen, in [0°, 180°).
fn direction_degrees(desc: &Descriptor, i: usize) -> f32 {
    let u = desc.u(i);
    angle_degrees(u.x, u.y)
}

/// The angle of the axis through (x, y) (view space, y up), in [0°, 180°).
#[inline(always)]
fn angle_degrees(x: f32, y: f32) -> f32 {
    // Folded by hand: `rem_euclid` is a libm fmodf call, the view's largest cost here.
    let a = crate::math::atan2_fast(y, x).to_degrees();
    let a = if a < 0.0 { a + 180.0 } else { a };
    if a >= 180.0 {
        a - 180.0
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn tanh_is_close() {
        for k in -1000..=1000 {
            let x = k as f32 * 0.01;
            assert!((super::tanh(x) - x.tanh()).abs() < 1e-4, "{x}");
        }
    }
}
