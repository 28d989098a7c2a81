//! Sine and cosine of a link angle, together, in plain f64 arithmetic.
//!
//! The dynamics evaluate `sin_cos` once per link per force evaluation, so it is the single most
//! frequent call of a step. This is musl's `sin`/`cos` (FreeBSD/fdlibm kernels `__sin`, `__cos`
//! and the medium-argument path of `__rem_pio2`; MIT and the Sun "freely distributed" notice,
//! coefficients verbatim), inlined and sharing one argument reduction: error below 1 ulp, the
//! same results on every platform and with every libm (it does not call one), no fused
//! multiply-add. Arguments beyond about 2^20 pi/2 rad (a quarter of a million turns), infinities
//! and NaN fall back to the standard library.

/// 1.5 * 2^52: adding and subtracting it rounds a double of magnitude below 2^51 to an integer.
const TOINT: f64 = 1.5 / f64::EPSILON;
/// 2/pi
const INVPIO2: f64 = f64::from_bits(0x3FE45F306DC9C883);
/// first 33 bits of pi/2
const PIO2_1: f64 = f64::from_bits(0x3FF921FB54400000);
/// pi/2 - PIO2_1
const PIO2_1T: f64 = f64::from_bits(0x3DD0B4611A626331);
/// second 33 bits of pi/2
const PIO2_2: f64 = f64::from_bits(0x3DD0B4611A600000);
/// pi/2 - (PIO2_1 + PIO2_2)
const PIO2_2T: f64 = f64::from_bits(0x3BA3198A2E037073);
/// third 33 bits of pi/2
const PIO2_3: f64 = f64::from_bits(0x3BA3198A2E000000);
/// pi/2 - (PIO2_1 + PIO2_2 + PIO2_3)
const PIO2_3T: f64 = f64::from_bits(0x397B839A252049C1);

const S1: f64 = f64::from_bits(0xBFC5555555555549);
const S2: f64 = f64::from_bits(0x3F8111111110F8A6);
const S3: f64 = f64::from_bits(0xBF2A01A019C161D5);
const S4: f64 = f64::from_bits(0x3EC71DE357B1FE7D);
const S5: f64 = f64::from_bits(0xBE5AE5E68A2B9CEB);
const S6: f64 = f64::from_bits(0x3DE5D93A5ACFD57C);

const C1: f64 = f64::from_bits(0x3FA555555555554C);
const C2: f64 = f64::from_bits(0xBF56C16C16C15177);
const C3: f64 = f64::from_bits(0x3EFA01A019CB1590);
const C4: f64 = f64::from_bits(0xBE927E4F809C52AD);
const C5: f64 = f64::from_bits(0x3E21EE9EBDB4B1C4);
const C6: f64 = f64::from_bits(0xBDA8FAE9BE8838D4);

/// sin(x + y) for |x + y| <= pi/4, y the tail of x (fdlibm `__sin` with iy = 1).
#[inline(always)]
fn k_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// cos(x + y) for |x + y| <= pi/4, y the tail of x (fdlibm `__cos`).
#[inline(always)]
fn k_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// Biased exponent of a double.
#[inline(always)]
fn exponent(x: f64) -> i32 {
    ((x.to_bits() >> 52) & 0x7ff) as i32
}

/// (sin x, cos x).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ix = (x.to_bits() >> 32) as u32 & 0x7fffffff;
    if ix >= 0x413921fb {
        // |x| >= 2^20 pi/2, infinite or NaN: rare enough for libm (pure Rust, the same bits on
        // every machine, like the rest of this kernel)
        return libm::sincos(x);
    }
    // x = n pi/2 + (y0 + y1), |y0 + y1| <= pi/4 (musl __rem_pio2, medium arguments; to
    // nearest, so without its corrections for directed rounding); the low bits of t hold n
    let t = x * INVPIO2 + TOINT;
    let n = t.to_bits() as u32;
    let f = t - TOINT;
    let mut r = x - f * PIO2_1;
    let mut w = f * PIO2_1T;
    let mut y0 = r - w;
    let ex = (ix >> 20) as i32;
    if ex - exponent(y0) > 16 {
        // cancellation: a second round, good to 118 bits
        let t = r;
        w = f * PIO2_2;
        r = t - w;
        w = f * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if ex - exponent(y0) > 49 {
            // a third round, good to 151 bits, covers all cases
            let t = r;
            w = f * PIO2_3;
            r = t - w;
            w = f * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    quadrant(n, k_sin(y0, y1), k_cos(y0, y1))
}

/// (sin x, cos x) from the sine and cosine of x - n pi/2.
#[inline(always)]
fn quadrant(n: u32, s: f64, c: f64) -> (f64, f64) {
    let (s, c) = if n & 1 == 0 { (s, c) } else { (c, s) };
    // sin changes sign in quadrants 2 and 3, cos in 1 and 2
    let ss = ((n & 2) as u64) << 62;
    let cs = ((n.wrapping_add(1) & 2) as u64) << 62;
    (f64::from_bits(s.to_bits() ^ ss), f64::from_bits(c.to_bits() ^ cs))
}

/// `sin_cos` of each of K angles, lane by lane the same operations (so the same results as
/// `sin_cos`, bit for bit), laid out so that the compiler can evaluate the lanes together.
#[inline(always)]
pub fn sin_cos_lanes<const K: usize>(x: [f64; K]) -> [(f64, f64); K] {
    let mut n = [0u32; K];
    let mut y0 = [0.0; K];
    let mut y1 = [0.0; K];
    let mut rare = false;
    for i in 0..K {
        let ix = (x[i].to_bits() >> 32) as u32 & 0x7fffffff;
        let t = x[i] * INVPIO2 + TOINT;
        n[i] = t.to_bits() as u32;
        let f = t - TOINT;
        let r = x[i] - f * PIO2_1;
        let w = f * PIO2_1T;
        y0[i] = r - w;
        y1[i] = (r - y0[i]) - w;
        rare |= ix >= 0x413921fb || (ix >> 20) as i32 - exponent(y0[i]) > 16;
    }
    let mut out = [(0.0, 1.0); K];
    if rare {
        for i in 0..K {
            out[i] = sin_cos(x[i]);
        }
        return out;
    }
    for i in 0..K {
        out[i] = quadrant(n[i], k_sin(y0[i], y1[i]), k_cos(y0[i], y1[i]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Distance in units in the last place, for values of the same sign (or both tiny).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        if a.signum() != b.signum() {
            // straddling zero: measure both against zero
            return ulps(a.abs(), 0.0) + ulps(b.abs(), 0.0);
        }
        (a.abs().to_bits() as i64 - b.abs().to_bits() as i64).unsigned_abs()
    }

    #[test]
    fn agrees_with_the_standard_library_to_an_ulp() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut worst = 0;
        for scale in [1e-9, 1e-3, 0.5, 1.0, 3.2, 10.0, 100.0, 1e4, 1e6] {
            for _ in 0..200_000 {
                let x: f64 = (rng.random::<f64>() * 2.0 - 1.0) * scale;
                let (s, c) = sin_cos(x);
                let (s0, c0) = x.sin_cos();
                worst = worst.max(ulps(s, s0)).max(ulps(c, c0));
                assert!(ulps(s, s0) <= 1 || (s - s0).abs() < 1e-300, "sin({x:e}) = {s:e}, library {s0:e}");
                assert!(ulps(c, c0) <= 1 || (c - c0).abs() < 1e-300, "cos({x:e}) = {c:e}, library {c0:e}");
            }
        }
        assert!(worst <= 1);
    }

    #[test]
    fn lanes_give_the_scalar_results() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for _ in 0..100_000 {
            let x: [f64; 3] = std::array::from_fn(|i| (rng.random::<f64>() * 2.0 - 1.0) * [3.0, 100.0, 1e7][i]);
            let lanes = sin_cos_lanes(x);
            for i in 0..3 {
                let (s, c) = sin_cos(x[i]);
                assert_eq!(lanes[i].0.to_bits(), s.to_bits());
                assert_eq!(lanes[i].1.to_bits(), c.to_bits());
            }
        }
        let x = [std::f64::consts::FRAC_PI_2, 1.0];
        assert_eq!(sin_cos_lanes(x), [sin_cos(x[0]), sin_cos(x[1])]);
    }

    #[test]
    fn near_multiples_of_a_quarter_turn_and_special_values() {
        for k in -2000..2000 {
            let base = k as f64 * std::f64::consts::FRAC_PI_2;
            let mut x = base;
            for _ in 0..8 {
                let (s, c) = sin_cos(x);
                let (s0, c0) = x.sin_cos();
                assert!((s - s0).abs() <= 2.0 * f64::EPSILON * s0.abs().max(1e-300) + 1e-300, "sin({x:e})");
                assert!((c - c0).abs() <= 2.0 * f64::EPSILON * c0.abs().max(1e-300) + 1e-300, "cos({x:e})");
                x = f64::from_bits(x.to_bits() + 1);
            }
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(1e300);
        assert_eq!((s, c), 1e300f64.sin_cos());
    }
}
