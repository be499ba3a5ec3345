//! The cosine the floor map's lane kernels take: plain IEEE operations, the same bits everywhere.

use wide::f64x2;

/// 1.5·2⁵²: added to |y| < 2⁵¹ it rounds y to an integer held in the low bits of the sum
/// (`cos_lanes`'s quotient, whose parity bit gives the sign).
pub(super) const ROUND: f64 = 6755399441055744.0;

/// π in three parts (26, 26 and 53 significant bits: Cody & Waite's reduction), so that
/// `q·PI_HIGH` and `q·PI_MIDDLE` are exact for every |q| < 2²⁶.
pub(super) const PI_HIGH: f64 = 3.1415926218032837;
pub(super) const PI_MIDDLE: f64 = 3.1786509424591713e-08;
pub(super) const PI_LOW: f64 = 1.2246467991473532e-16;

/// Taylor coefficients of cos, `(−1)ⁿ/(2n)!` for n = 0..=10: on |r| ≤ π/2 the first term left
/// out, `r²²/22!`, is below 2e-17.
pub(super) const COS_TAYLOR: [f64; 11] = [
    1.0,
    -0.5,
    0.041666666666666664,
    -0.001388888888888889,
    2.48015873015873e-05,
    -2.755731922398589e-07,
    2.08767569878681e-09,
    -1.1470745597729725e-11,
    4.779477332387385e-14,
    -1.5619206968586225e-16,
    4.110317623312165e-19,
];

/// `cos` of each lane to ~1e-16 (absolute) for |x| < 2²⁶·π: `x = qπ + r` with q the nearest
/// integer to x/π (adding 1.5·2⁵² rounds it into the low bits of the sum), r reduced by the
/// three parts of π, `cos x = (−1)^q cos r` with cos r by its Taylor polynomial in r² (Horner).
/// Only IEEE multiplications, additions and a sign flip, no fused multiply-add, so every
/// platform gives the same bits; a NaN stays NaN. The floor map's arguments are far inside the
/// range: |ω·x + b| is tens of radians.
pub(super) fn cos_lanes(x: f64x2) -> f64x2 {
    let shifted = x * f64x2::splat(std::f64::consts::FRAC_1_PI) + f64x2::splat(ROUND);
    let q = shifted - f64x2::splat(ROUND);
    let r = ((x - q * f64x2::splat(PI_HIGH)) - q * f64x2::splat(PI_MIDDLE)) - q * f64x2::splat(PI_LOW);
    let r2 = r * r;
    let mut c = f64x2::splat(COS_TAYLOR[10]);
    for coefficient in COS_TAYLOR[..10].iter().rev() {
        c = c * r2 + f64x2::splat(*coefficient);
    }
    // q's parity is the lowest bit of `shifted`; moved to the sign bit it flips cos r to (−1)^q cos r.
    let parity: wide::u64x2 = wide::bytemuck::cast::<f64x2, wide::u64x2>(shifted) << 63;
    c ^ wide::bytemuck::cast::<wide::u64x2, f64x2>(parity)
}
