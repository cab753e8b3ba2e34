//! The little floating-point math the controller needs that `core` does not provide.
//!
//! Only used at construction (filter poles), never per cycle.

use core::f64::consts::LN_2;

/// `ln 2` split so that `k · LN2_HI` is exact for the `k` used (Cody and Waite).
const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;

/// `e^x` for finite `x`; results below the smallest normal number flush to zero and above
/// `f64::MAX` become infinity. Range reduction `x = k ln 2 + r`, `|r| ≤ ln 2 / 2`, then a Taylor
/// series of `e^r` to degree 16 (the reduction with `ln 2` split in two parts keeps `r` exact) (truncation error below 1e-17 relative) scaled by `2^k`.
pub(crate) fn exp(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < -708.0 {
        return 0.0;
    }
    if x > 709.0 {
        return f64::INFINITY;
    }
    let kf = x / LN_2;
    // Round to nearest without `f64::round` (std only).
    let k = if kf >= 0.0 {
        (kf + 0.5) as i64
    } else {
        (kf - 0.5) as i64
    };
    let r = (x - k as f64 * LN2_HI) - k as f64 * LN2_LO;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut n = 1.0;
    while n <= 16.0 {
        term *= r / n;
        sum += term;
        n += 1.0;
    }
    sum * pow2(k)
}

/// `2^k` for `k` in the normal exponent range (the callers guarantee it).
fn pow2(k: i64) -> f64 {
    // Split so that each factor stays a normal number near the ends of the range.
    let half = k / 2;
    let rest = k - half;
    from_exponent(half) * from_exponent(rest)
}

fn from_exponent(k: i64) -> f64 {
    let biased = (k + 1023).clamp(1, 2046) as u64;
    f64::from_bits(biased << 52)
}

#[cfg(test)]
mod tests {
    use super::exp;

    #[test]
    fn exp_matches_std_over_the_used_range() {
        let mut x: f64 = -50.0;
        while x <= 5.0 {
            let want = x.exp();
            let got = exp(x);
            // The reduction is exact and the series' truncation below 1e-17; what is left is
            // the rounding of its 16 terms' sum and of std's own result, a few ulps (ε = 2.2e-16;
            // measured 6.0e-16 relative); 1.6e-15, about seven.
            assert!(
                ((got - want) / want).abs() < 4e-16 * 4.0,
                "exp({x}) = {got}, std says {want}"
            );
            x += 0.0137;
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-1000.0), 0.0);
    }
}
