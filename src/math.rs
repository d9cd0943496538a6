//! Scalar functions the stages share: [`smoothstep`], and exp, tanh, cbrt and floor written
//! so that pixel loops calling them vectorize (no libm call, table lookup or float-to-int
//! conversion inside). Their error bounds are tested below.

/// GLSL/WGSL smoothstep, shared by the CPU twin.
pub fn smoothstep(lo: f32, hi: f32, x: f32) -> f32 {
    let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// ⌊x⌋ for |x| < 2²²: rounding by the 1.5·2²³ trick, then a step down where it rounded up.
/// No float-to-int conversion, which (saturating in Rust) would keep the loop scalar.
#[inline(always)]
pub fn floor_fast(x: f32) -> f32 {
    let r = (x + 12_582_912.0) - 12_582_912.0;
    if r > x {
        r - 1.0
    } else {
        r
    }
}

/// eˣ (0 below −87): 2^(x log₂e) as 2^⌊·⌋, built in the exponent bits, times a degree-7
/// polynomial for the fraction. Relative error below 1.5e-6 for |x| ≤ 10 and 5e-6 for
/// |x| ≤ 80, most of it from rounding x·log₂e (tested).
#[inline(always)]
pub fn exp_fast(x: f32) -> f32 {
    let t = (x * std::f32::consts::LOG2_E).clamp(-126.0, 127.0);
    let i = floor_fast(t);
    let f = t - i;
    let p = 1.0
        + f * (std::f32::consts::LN_2
            + f * (0.240_226_5
                + f * (0.055_504_11
                    + f * (0.009_618_129
                        + f * (0.001_333_356 + f * (0.000_154_035_3 + f * 0.000_015_252_7))))));
    // i + 127 + 2²³ holds the biased exponent in its low mantissa bits.
    p * f32::from_bits(((i + 127.0 + 8_388_608.0).to_bits() - 0x4B00_0000) << 23)
}

/// tanh x from [`exp_fast`] (absolute error ~1e-6).
#[inline(always)]
pub fn tanh_fast(x: f32) -> f32 {
    let e = exp_fast(-2.0 * x.abs());
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// ∛x for x ≥ 0: an exponent-bits first guess (within ~5%) and two Newton steps (relative
/// error ~1e-5, a thousandth of an L unit), vectorizable unlike libm's cbrtf.
#[inline(always)]
pub fn cbrt_fast(x: f32) -> f32 {
    let x = x.max(1e-30);
    let mut y = f32::from_bits(x.to_bits() / 3 + 709_921_077);
    for _ in 0..2 {
        y -= (y * y * y - x) / (3.0 * y * y);
    }
    y
}

/// atan2(y, x) in [−π, π] by Abramowitz and Stegun's polynomial 4.4.49 for atan on [0, 1]
/// (error 2e-8) after folding into the first octant (about 1e-6 rad in f32): several times
/// cheaper than libm's.
#[inline(always)]
pub fn atan2_fast(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    // No early return for the origin (0/0 is replaced at the end): branch-free, a loop of
    // these vectorizes.
    let a = lo / hi;
    let s = a * a;
    let poly = [
        -0.333_331_45,
        0.199_935_51,
        -0.142_089,
        0.106_562_64,
        -0.075_289_64,
        0.042_909_61,
        -0.016_165_737,
        0.002_866_225_7,
    ];
    let mut r = a * (1.0 + s * poly.iter().rev().fold(0.0, |acc, c| acc * s + c));
    if ay > ax {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = std::f32::consts::PI - r;
    }
    if hi == 0.0 {
        0.0
    } else {
        r.copysign(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atan2_fast_is_within_2e_6() {
        let mut worst = 0.0f32;
        for i in 0..=20_000 {
            let phi = -std::f32::consts::PI + std::f32::consts::TAU * i as f32 / 20_000.0;
            for r in [1e-6, 1.0, 1e6] {
                let (y, x) = (r * phi.sin(), r * phi.cos());
                let d = (atan2_fast(y, x) - y.atan2(x)).abs();
                // ±π are the same angle.
                worst = worst.max(d.min((d - std::f32::consts::TAU).abs()));
            }
        }
        assert!(worst < 2e-6, "absolute error {worst}");
    }

    /// Points spread over [lo, hi].
    fn over(lo: f32, hi: f32) -> impl Iterator<Item = f32> {
        (0..=20_000).map(move |i| lo + (hi - lo) * i as f32 / 20_000.0)
    }

    #[test]
    fn floor_fast_is_floor() {
        for x in over(-1000.0, 1000.0).chain([-0.5, -0.0, 0.0, 0.5, 2.0, -2.0, 1e6 + 0.5]) {
            assert_eq!(floor_fast(x), x.floor(), "{x}");
        }
    }

    #[test]
    fn exp_fast_is_within_its_stated_relative_error() {
        let rel = |lo, hi| over(lo, hi).map(|x| (exp_fast(x) / x.exp() - 1.0).abs()).fold(0.0, f32::max);
        let (near, far) = (rel(-10.0, 10.0), rel(-80.0, 80.0));
        assert!(near < 1.5e-6 && far < 5e-6, "relative error {near} for |x| <= 10, {far} for |x| <= 80");
    }

    #[test]
    fn tanh_fast_is_within_2e_6() {
        let worst = over(-20.0, 20.0).map(|x| (tanh_fast(x) - x.tanh()).abs()).fold(0.0, f32::max);
        assert!(worst < 2e-6, "absolute error {worst}");
    }

    #[test]
    fn cbrt_fast_is_within_1e_5_relative() {
        let worst = over(1e-6, 1.0)
            .chain(over(1.0, 1e4))
            .map(|x| (cbrt_fast(x) / x.cbrt() - 1.0).abs())
            .fold(0.0, f32::max);
        assert!(worst < 1e-5, "relative error {worst}");
    }

    #[test]
    fn smoothstep_ramps_from_0_to_1() {
        assert_eq!(
            (smoothstep(1.0, 3.0, 0.0), smoothstep(1.0, 3.0, 2.0), smoothstep(1.0, 3.0, 9.0)),
            (0.0, 0.5, 1.0)
        );
        // Reversed edges ramp down.
        assert_eq!(smoothstep(3.0, 1.0, 0.0), 1.0);
    }
}
