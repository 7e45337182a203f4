//! `sin` and `cos` of one angle together, in plain `f64` arithmetic: the argument reduction and
//! the kernel polynomials of fdlibm (Sun's freely distributable math library, as musl's
//! `__rem_pio2`, `__sin` and `__cos`), for the multibody passes that need both of a joint angle
//! on every derivative evaluation. About a third of the C library's `sincos` instructions on the
//! same angles, within one unit in the last place of it (tested), and the same bits on every
//! machine (no dispatch on the CPU's instruction set; Rust does not contract `a * b + c`).

// fdlibm's constants are kept digit for digit as published.
#![allow(clippy::excessive_precision)]

use std::f64::consts::{FRAC_2_PI, FRAC_PI_4};

/// `1.5 * 2^52`: adding and subtracting it rounds a double below 2^51 to the nearest integer.
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;

// pi / 2 in parts of 33 significant bits (`k PIO2_n` exact for |k| < 2^20) and their tails.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;
// fdlibm's `__kernel_sin` coefficients on [-pi/4, pi/4].
const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;
// fdlibm's `__kernel_cos` coefficients on [-pi/4, pi/4].
const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// Beyond this |x| the reduction's two-part `pi / 2` is not accurate enough; the standard library
/// takes over (never for a joint or yaw angle of a run).
const FAST_LIMIT: f64 = 1.0e5;

/// `(sin x, cos x)`. For |x| up to 1e5 fdlibm's reduction by `pi / 2` (two parts, with the
/// reduced argument's tail) and kernels; beyond, and for non-finite `x`, [`f64::sin_cos`].
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // One comparison for both: false for a NaN as for |x| beyond the limit.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(x.abs() <= FAST_LIMIT) {
        return x.sin_cos();
    }
    if x.abs() <= FRAC_PI_4 {
        // No reduction (the arm's joints and the structures' yaw mostly).
        return (kernel_sin(x, 0.0), kernel_cos(x, 0.0));
    }
    // Round to nearest by the 1.5 * 2^52 shift (|x 2 / pi| < 2^51; no call to `round`).
    let k = (x * FRAC_2_PI + ROUND_SHIFT) - ROUND_SHIFT;
    // r + y = x - k pi / 2, |r| <= pi / 4 (about), y the tail: musl's `__rem_pio2` medium case,
    // a second and third round when the first cancels more than 16 and 49 bits.
    let exponent = |v: f64| ((v.to_bits() >> 52) & 0x7ff) as i32;
    let mut hi = x - k * PIO2_1;
    let mut w = k * PIO2_1T;
    let mut r = hi - w;
    if exponent(x) - exponent(r) > 16 {
        let t = hi;
        w = k * PIO2_2;
        hi = t - w;
        w = k * PIO2_2T - ((t - hi) - w);
        r = hi - w;
        if exponent(x) - exponent(r) > 49 {
            let t = hi;
            w = k * PIO2_3;
            hi = t - w;
            w = k * PIO2_3T - ((t - hi) - w);
            r = hi - w;
        }
    }
    let y = (hi - r) - w;
    let (s, c) = (kernel_sin(r, y), kernel_cos(r, y));
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// fdlibm's `__kernel_sin(r, y, 1)`: `sin(r + y)` for |r| <= pi / 4, `y` the tail of `r`.
#[inline(always)]
fn kernel_sin(r: f64, y: f64) -> f64 {
    let z = r * r;
    let zw = z * z;
    let rs = S2 + z * (S3 + z * S4) + z * zw * (S5 + z * S6);
    let v = z * r;
    r - ((z * (0.5 * y - v * rs) - y) - v * S1)
}

/// fdlibm's `__kernel_cos(r, y)`: `cos(r + y)` for |r| <= pi / 4.
#[inline(always)]
fn kernel_cos(r: f64, y: f64) -> f64 {
    let z = r * r;
    let zw = z * z;
    let rc = z * (C1 + z * (C2 + z * C3)) + zw * zw * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    one_minus + (((1.0 - one_minus) - hz) + (z * rc - r * y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within one unit in the last place of the standard library's (or 1e-300 absolute near a
    /// zero) over a dense grid of [-10, 10], joint-angle ranges at fine spacing, around the
    /// multiples of pi / 2 (the reduction's cancellation) and up to the fast path's limit; the
    /// standard library's beyond it and for non-finite input.
    #[test]
    fn sin_cos_is_within_an_ulp_of_the_standard_library() {
        let ulp = |a: f64| (a.abs() * f64::EPSILON).max(1e-300);
        let check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            assert!((s - ws).abs() <= ulp(ws), "sin {x:e}: {s:e} vs {ws:e}");
            assert!((c - wc).abs() <= ulp(wc), "cos {x:e}: {c:e} vs {wc:e}");
        };
        for i in -200_000..=200_000 {
            check(i as f64 * 5e-5);
        }
        for i in 0..20_000 {
            check(-1.7 + i as f64 * 1.7e-4 + 1e-9);
        }
        for k in -400..=400 {
            let m = k as f64 * std::f64::consts::FRAC_PI_2;
            for d in [0.0, 1e-15, -1e-15, 1e-9, -1e-9, 1e-4] {
                check(m + d);
            }
        }
        let mut x = 1.0e-300_f64;
        while x < FAST_LIMIT {
            check(x);
            check(-x);
            x *= 1.37;
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        for x in [2.0e5, -3.0e7, 1e300] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
