//! Fast elementary functions for the per-pixel and per-column loops of the
//! projections and fitters, accurate well below a pixel of any image they
//! serve, and several times cheaper than the libm calls.
//!
//! ```
//! use parse3d_core::fast_math::{atan2, atan2_f32, exp};
//! assert!((atan2(1.0, -2.0) - 1.0f64.atan2(-2.0)).abs() < 3e-7);
//! assert!((exp(-4.5) / (-4.5f64).exp() - 1.0).abs() < 1e-13);
//! assert!((atan2_f32(-3.0, 0.5) - (-3.0f32).atan2(0.5)).abs() < 5e-7);
//! assert_eq!(atan2(0.0, 0.0), 0.0);
//! ```

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// `atan2(y, x)` by a minimax polynomial (Cephes' `atanf`), accurate to
/// about 2e-7 rad (1e-4 pixel on a 4096-wide panorama) with one division and
/// no branches, several times faster than `f64::atan2`. Returns 0 for `(0, 0)`.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (mn, mx) = (ax.min(ay), ax.max(ay));
    // Reduce min/max in [0, 1] to [0, tan(π/8)] with atan(t) = π/4 + atan((t − 1)/(t + 1)).
    let big = mn > 0.414_213_562_373_095 * mx;
    let num = if big { mn - mx } else { mn };
    let den = if big { mn + mx } else { mx };
    let t = num / den.max(f64::MIN_POSITIVE);
    let z = t * t;
    let p =
        (((8.053_744_495_38e-2 * z - 1.387_768_560_32e-1) * z + 1.997_771_064_78e-1) * z - 3.333_294_915_39e-1) * z * t
            + t;
    let a = if big { FRAC_PI_4 + p } else { p };
    let a = if ay > ax { FRAC_PI_2 - a } else { a };
    let a = if x < 0.0 { PI - a } else { a };
    if y < 0.0 { -a } else { a }
}

/// `f32` counterpart of [`atan2`] written with selects only, so that loops
/// over rows of values vectorise; about 2 ulp (≤ 5e-7 rad) off
/// `f32::atan2`. Returns 0 for `(0, 0)`.
#[inline(always)]
pub fn atan2_f32(y: f32, x: f32) -> f32 {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (mn, mx) = (ax.min(ay), ax.max(ay));
    let big = mn > 0.414_213_57 * mx;
    let num = if big { mn - mx } else { mn };
    let den = if big { mn + mx } else { mx };
    let t = num / den.max(f32::MIN_POSITIVE);
    let z = t * t;
    let p = (((8.053_744_5e-2 * z - 1.387_768_5e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z * t + t;
    let a = if big { FRAC_PI_4 + p } else { p };
    let a = if ay > ax { FRAC_PI_2 - a } else { a };
    let a = if x < 0.0 { PI - a } else { a };
    if y < 0.0 { -a } else { a }
}

/// `eˣ` by range reduction (`x = k ln 2 + r`, `|r| ≤ ln 2 / 2`) and a degree-11 Taylor polynomial, with
/// `2ᵏ` built from its bits: relative error below 1e-13, no table, no branch (so loops over it vectorise),
/// and several times faster than `f64::exp`. `x` is clamped to `[−708, 709]`, where `eˣ` is a normal
/// `f64`; NaN gives NaN.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    // 1.5 · 2⁵²: adding it rounds to the nearest integer, which lands in the low bits.
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    const LN2_HI: f64 = 0.693_147_180_369_123_8;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let x = x.clamp(-708.0, 709.0);
    let t = x * std::f64::consts::LOG2_E + SHIFTER;
    let k = t - SHIFTER;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    let mut p = 1.0 / 39_916_800.0;
    for c in [
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = p * r + c;
    }
    let bits = (t.to_bits() as i64 - SHIFTER.to_bits() as i64 + 1023) << 52;
    p * f64::from_bits(bits as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn atan2_matches_std(y in -10.0f64..10.0, x in -10.0f64..10.0) {
            prop_assert!((atan2(y, x) - y.atan2(x)).abs() < 3e-7);
        }

        #[test]
        fn exp_matches_std(x in -708.0f64..709.0) {
            prop_assert!((exp(x) / x.exp() - 1.0).abs() < 1e-13, "{x}: {} vs {}", exp(x), x.exp());
        }

        #[test]
        fn atan2_f32_matches_std(y in -10.0f32..10.0, x in -10.0f32..10.0) {
            prop_assert!((atan2_f32(y, x) - y.atan2(x)).abs() < 5e-7);
        }
    }
}
