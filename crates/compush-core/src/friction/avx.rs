//! AVX2 forms of the layer's hottest lane kernels, giving the same bits as their SSE2 forms.
//!
//! The default x86-64 target has SSE2 only: two `f64` per register, so the fast tiers' friction
//! pass (`dynamics::eval_fast`), the floor map's cosines (`FloorMap::factor_lanes`) and the exact
//! solver's passes (`dynamics::Problem`: the dissipation, `eval_grid_exact` and the smoothed
//! derivatives, the `cubature` and `grid` tiers' kernels) handle two supports or two map features
//! at a time. Where the CPU has AVX2 (checked at run time, once per process, by
//! `geometry::cpu`, which the cubature compression uses too), these kernels take four at a time: each lane runs the same IEEE operations in the
//! same order as the SSE2 lane would (packed multiply, add, subtract, divide, square root and max
//! round exactly as their scalar and SSE2 forms; nothing is fused). The fast kernels then add
//! each register's two halves into the SSE2 kernels' two-lane sums, low half first, which is the
//! order the SSE2 kernels add the same elements in; the exact kernels add each lane into scalar
//! sums in element order, as their SSE2 forms and the scalar loops before them did. So every
//! sum, and every trajectory, is bit for bit the SSE2 kernels' (unit tests compare them on
//! machines with AVX2; the golden hashes and `profile_step`'s checksums hold on either path).
//! The functions here cover whole chunks of four and return how many elements they consumed;
//! the SSE2 code does the rest.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::{
    __m128d, __m256d, __m256i, _mm256_add_pd, _mm256_castpd256_pd128, _mm256_castpd_si256, _mm256_castsi256_pd,
    _mm256_div_pd, _mm256_extractf128_pd, _mm256_max_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_setr_pd,
    _mm256_setzero_pd, _mm256_slli_epi64, _mm256_sqrt_pd, _mm256_sub_pd, _mm256_xor_pd, _mm_add_pd, _mm_cvtsd_f64,
    _mm_setzero_pd, _mm_unpackhi_pd,
};

use nalgebra::Vector3;

use crate::geometry::Vec2;

/// The ten two-lane sums of `eval_fast` (its order: dissipation, gradient, Hessian's upper
/// triangle), each lane as `[lane 0, lane 1]`.
pub(super) type FastSums = [[f64; 2]; 10];

/// Whether this CPU runs the AVX2 kernels ([`crate::geometry`]'s one check, which the
/// environment variable `COMPUSH_NO_AVX2` turns off).
pub(super) fn enabled() -> bool {
    crate::geometry::avx2_enabled()
}

/// `eval_fast`'s per-support sums over the first `4·⌊n/4⌋` supports (n = the shorter of
/// `points` and `bounds`), four supports per pass, with `floor` its speed floor; `None` without
/// AVX2. Returns the sums and how many supports they cover.
pub(super) fn fast_support_sums(
    points: &[Vec2],
    bounds: &[f64],
    xi: &Vector3<f64>,
    floor: f64,
) -> Option<(FastSums, usize)> {
    #[cfg(target_arch = "x86_64")]
    if enabled() {
        // SAFETY: `enabled()` checked that this CPU has AVX2, the only requirement of the
        // target-feature function; it reads its slices by index, with bounds checks.
        #[allow(unsafe_code)]
        return Some(unsafe { fast_support_sums_avx2(points, bounds, xi, floor) });
    }
    let _ = (points, bounds, xi, floor);
    None
}

/// Adds `term`'s low half, then its high half, to `sum`: the two-lane kernels' order for the
/// same four elements (elements 0 and 1 in one pass, 2 and 3 in the next).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn add_halves(sum: __m128d, term: __m256d) -> __m128d {
    _mm_add_pd(_mm_add_pd(sum, _mm256_castpd256_pd128(term)), _mm256_extractf128_pd::<1>(term))
}

/// The two lanes of `sum`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn store(sum: __m128d) -> [f64; 2] {
    [_mm_cvtsd_f64(sum), _mm_cvtsd_f64(_mm_unpackhi_pd(sum, sum))]
}

/// `eval_fast`'s loop body (`friction/dynamics.rs`), four supports per pass, operation for
/// operation: `v = (u_x − ω r_y, u_y + ω r_x)`, `s = sqrt(v_x² + v_y²)`, `inv = 1/max(s, floor)`,
/// `n = v·inv`, the moment `r × n`, `t₂ = r·n`, `k = b·inv` and the ten products.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn fast_support_sums_avx2(points: &[Vec2], bounds: &[f64], xi: &Vector3<f64>, floor: f64) -> (FastSums, usize) {
    let n = points.len().min(bounds.len());
    let done = n - n % 4;
    let (ux, uy, omega) = (_mm256_set1_pd(xi.x), _mm256_set1_pd(xi.y), _mm256_set1_pd(xi.z));
    let (floor, one, sign) = (_mm256_set1_pd(floor), _mm256_set1_pd(1.0), _mm256_set1_pd(-0.0));
    // Two sums' two lanes per register, `[sum 2j lane 0, lane 1, sum 2j+1 lane 0, lane 1]`.
    let mut pairs = [_mm256_setzero_pd(); 5];
    for (p, b) in points[..done].chunks_exact(4).zip(bounds[..done].chunks_exact(4)) {
        let rx = _mm256_setr_pd(p[0].x, p[1].x, p[2].x, p[3].x);
        let ry = _mm256_setr_pd(p[0].y, p[1].y, p[2].y, p[3].y);
        let b = _mm256_setr_pd(b[0], b[1], b[2], b[3]);
        let vx = _mm256_sub_pd(ux, _mm256_mul_pd(omega, ry));
        let vy = _mm256_add_pd(uy, _mm256_mul_pd(omega, rx));
        let s = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(vx, vx), _mm256_mul_pd(vy, vy)));
        let inv = _mm256_div_pd(one, _mm256_max_pd(s, floor));
        let (nx, ny) = (_mm256_mul_pd(vx, inv), _mm256_mul_pd(vy, inv));
        let moment = _mm256_sub_pd(_mm256_mul_pd(rx, ny), _mm256_mul_pd(ry, nx));
        let t2 = _mm256_add_pd(_mm256_mul_pd(rx, nx), _mm256_mul_pd(ry, ny));
        let k = _mm256_mul_pd(b, inv);
        // Negation is a sign flip (xor with −0), as `wide`'s.
        let neg_ny = _mm256_xor_pd(ny, sign);
        let kx = _mm256_xor_pd(_mm256_mul_pd(k, ny), sign);
        let ky = _mm256_mul_pd(k, nx);
        let kz = _mm256_mul_pd(k, t2);
        let terms = [
            _mm256_mul_pd(b, s),
            _mm256_mul_pd(b, nx),
            _mm256_mul_pd(b, ny),
            _mm256_mul_pd(b, moment),
            _mm256_mul_pd(kx, neg_ny),
            _mm256_mul_pd(kx, nx),
            _mm256_mul_pd(kx, t2),
            _mm256_mul_pd(ky, nx),
            _mm256_mul_pd(ky, t2),
            _mm256_mul_pd(kz, t2),
        ];
        for (j, pair) in pairs.iter_mut().enumerate() {
            *pair = add_pair_halves(*pair, terms[2 * j], terms[2 * j + 1]);
        }
    }
    let halves = pairs.map(|pair| [store(_mm256_castpd256_pd128(pair)), store(_mm256_extractf128_pd::<1>(pair))]);
    (std::array::from_fn(|j| halves[j / 2][j % 2]), done)
}

/// [`add_halves`] of two sums at once, `pair` holding both (`[a₀, a₁, b₀, b₁]`): adds the low
/// halves of `a` and `b`, then their high halves, each lane in the order `add_halves` adds it.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn add_pair_halves(pair: __m256d, a: __m256d, b: __m256d) -> __m256d {
    use std::arch::x86_64::_mm256_permute2f128_pd;
    let (low, high) = (_mm256_permute2f128_pd::<0x20>(a, b), _mm256_permute2f128_pd::<0x31>(a, b));
    _mm256_add_pd(_mm256_add_pd(pair, low), high)
}

/// The floor map's sum of feature cosines `Σ cos(ω_i·x + b_i)` over the first `4·⌊n/4⌋` of its
/// `n` features (`omega_x[i]`, `omega_y[i]`, `phase[i]` = ω_x, ω_y, b of feature i; n the
/// shortest of the three), as `FeatureLanes::factor_on`'s two-lane sum; `None` without AVX2.
/// Returns the sum's lanes and how many features they cover.
pub(super) fn feature_cosine_sum(
    omega_x: &[f64],
    omega_y: &[f64],
    phase: &[f64],
    x: Vec2,
) -> Option<([f64; 2], usize)> {
    #[cfg(target_arch = "x86_64")]
    if enabled() {
        // SAFETY: as in `fast_support_sums`: AVX2 is present; slices are read by index.
        #[allow(unsafe_code)]
        return Some(unsafe { feature_cosine_sum_avx2(omega_x, omega_y, phase, x) });
    }
    let _ = (omega_x, omega_y, phase, x);
    None
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn feature_cosine_sum_avx2(omega_x: &[f64], omega_y: &[f64], phase: &[f64], x: Vec2) -> ([f64; 2], usize) {
    let (px, py) = (_mm256_set1_pd(x.x), _mm256_set1_pd(x.y));
    let mut sum = _mm_setzero_pd();
    let mut done = 0;
    let quads = omega_x.chunks_exact(4).zip(omega_y.chunks_exact(4)).zip(phase.chunks_exact(4));
    for ((wx, wy), b) in quads {
        let load = |v: &[f64]| _mm256_setr_pd(v[0], v[1], v[2], v[3]);
        let (wx, wy, b) = (load(wx), load(wy), load(b));
        let argument = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(wx, px), _mm256_mul_pd(wy, py)), b);
        sum = add_halves(sum, cos4(argument));
        done += 4;
    }
    (store(sum), done)
}

/// `cosine::cos_lanes` on four lanes, operation for operation: Cody and Waite's reduction by
/// π in three parts, the Taylor polynomial of cos in r² by Horner's rule, and the sign of
/// (−1)^q from the parity bit of the rounded quotient.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn cos4(x: __m256d) -> __m256d {
    use super::cosine::{COS_TAYLOR, PI_HIGH, PI_LOW, PI_MIDDLE, ROUND};
    let round = _mm256_set1_pd(ROUND);
    let shifted = _mm256_add_pd(_mm256_mul_pd(x, _mm256_set1_pd(std::f64::consts::FRAC_1_PI)), round);
    let q = _mm256_sub_pd(shifted, round);
    let r = _mm256_sub_pd(
        _mm256_sub_pd(
            _mm256_sub_pd(x, _mm256_mul_pd(q, _mm256_set1_pd(PI_HIGH))),
            _mm256_mul_pd(q, _mm256_set1_pd(PI_MIDDLE)),
        ),
        _mm256_mul_pd(q, _mm256_set1_pd(PI_LOW)),
    );
    let r2 = _mm256_mul_pd(r, r);
    let mut c = _mm256_set1_pd(COS_TAYLOR[10]);
    for coefficient in COS_TAYLOR[..10].iter().rev() {
        c = _mm256_add_pd(_mm256_mul_pd(c, r2), _mm256_set1_pd(*coefficient));
    }
    let parity: __m256i = _mm256_slli_epi64::<63>(_mm256_castpd_si256(shifted));
    _mm256_xor_pd(c, _mm256_castsi256_pd(parity))
}

/// What the exact grid kernels (`dynamics::Problem`'s dissipation, `eval_grid_exact` and the
/// smoothed derivatives, the `cubature` and `grid` tiers' solver) sum per element, in the
/// order of the SSE2 kernels' per-element terms. Those kernels add each element's terms one
/// element after another into scalar sums (the order of the scalar loops they replaced), so
/// here too: four elements' terms per pass, then each lane added in element order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum OrderedKernel {
    /// `b·s`, the exact dissipation: one sum.
    Dissipation,
    /// `b·sqrt(v_x² + v_y² + ε²)` with ε² given: one sum.
    SmoothedDissipation(f64),
    /// `eval_grid_exact`'s ten terms (`dynamics::exact_terms`), with its speed floor given.
    Exact(f64),
    /// The smoothed derivatives' nine terms (`dynamics::smoothed_terms`), with ε² given.
    SmoothedDerivatives(f64),
}

/// Adds `kernel`'s terms of the first `4·⌊n/4⌋` elements (n = the shorter of `points` and
/// `bounds`) to `sums`, each sum's terms in element order; `None` without AVX2. Returns how
/// many elements it covered; the caller's SSE2 lanes add the rest, in order, after them.
/// `sums` holds as many sums as the kernel has terms, in its order (unused ones untouched).
pub(super) fn ordered_sums(
    kernel: OrderedKernel,
    points: &[Vec2],
    bounds: &[f64],
    xi: &Vector3<f64>,
    sums: &mut [f64; 10],
) -> Option<usize> {
    #[cfg(target_arch = "x86_64")]
    if enabled() {
        // SAFETY: as in `fast_support_sums`: AVX2 is present; slices are read by index.
        #[allow(unsafe_code)]
        return Some(unsafe { ordered_sums_avx2(kernel, points, bounds, xi, sums) });
    }
    let _ = (kernel, points, bounds, xi, sums);
    None
}

/// Adds the four lanes of each of `terms` to its sum, lane 0 first: element order.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn add_lanes_in_order<const K: usize>(sums: &mut [f64; K], terms: [__m256d; K]) {
    for (sum, term) in sums.iter_mut().zip(terms) {
        let (low, high) = (_mm256_castpd256_pd128(term), _mm256_extractf128_pd::<1>(term));
        *sum += _mm_cvtsd_f64(low);
        *sum += _mm_cvtsd_f64(_mm_unpackhi_pd(low, low));
        *sum += _mm_cvtsd_f64(high);
        *sum += _mm_cvtsd_f64(_mm_unpackhi_pd(high, high));
    }
}

/// Sums of four kernels' terms side by side in one register, `[sum 0, sum 1, sum 2, sum 3]`.
/// Adds `terms` (`terms[j]` the four elements' terms of sum j) lane by lane: each sum gets its
/// element 0, then 1, 2 and 3, the order [`add_lanes_in_order`] adds them in, by a 4×4
/// transpose and four packed additions instead of four scalar additions per sum.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn add_transposed_in_order(sums: __m256d, terms: [__m256d; 4]) -> __m256d {
    use std::arch::x86_64::{_mm256_permute2f128_pd, _mm256_unpackhi_pd, _mm256_unpacklo_pd};
    let [t0, t1, t2, t3] = terms;
    // [t0₀, t1₀, t0₂, t1₂], [t0₁, t1₁, t0₃, t1₃], and the same of t2 and t3.
    let (low01, high01) = (_mm256_unpacklo_pd(t0, t1), _mm256_unpackhi_pd(t0, t1));
    let (low23, high23) = (_mm256_unpacklo_pd(t2, t3), _mm256_unpackhi_pd(t2, t3));
    let element0 = _mm256_permute2f128_pd::<0x20>(low01, low23);
    let element1 = _mm256_permute2f128_pd::<0x20>(high01, high23);
    let element2 = _mm256_permute2f128_pd::<0x31>(low01, low23);
    let element3 = _mm256_permute2f128_pd::<0x31>(high01, high23);
    _mm256_add_pd(_mm256_add_pd(_mm256_add_pd(_mm256_add_pd(sums, element0), element1), element2), element3)
}

/// Up to twelve ordered sums in three registers of four ([`add_transposed_in_order`]): the
/// exact kernel's ten and the smoothed derivatives' nine, with the spare lanes summing zeros.
#[cfg(target_arch = "x86_64")]
struct TransposedSums([__m256d; 3]);

#[cfg(target_arch = "x86_64")]
impl TransposedSums {
    #[target_feature(enable = "avx2")]
    fn load(sums: &[f64; 10]) -> TransposedSums {
        TransposedSums([
            _mm256_setr_pd(sums[0], sums[1], sums[2], sums[3]),
            _mm256_setr_pd(sums[4], sums[5], sums[6], sums[7]),
            _mm256_setr_pd(sums[8], sums[9], 0.0, 0.0),
        ])
    }

    /// Adds `terms` (as many as the kernel has sums; the rest of twelve are zeros).
    #[target_feature(enable = "avx2")]
    fn add<const K: usize>(&mut self, terms: [__m256d; K]) {
        use std::arch::x86_64::_mm256_setzero_pd;
        let term = |j: usize| if j < K { terms[j] } else { _mm256_setzero_pd() };
        for (g, sums) in self.0.iter_mut().enumerate() {
            *sums = add_transposed_in_order(*sums, [term(4 * g), term(4 * g + 1), term(4 * g + 2), term(4 * g + 3)]);
        }
    }

    /// Writes the first `k` sums back to `sums`.
    #[target_feature(enable = "avx2")]
    fn store(&self, sums: &mut [f64; 10], k: usize) {
        let lanes = self.0.map(|r| {
            let (low, high) = (_mm256_castpd256_pd128(r), _mm256_extractf128_pd::<1>(r));
            [store(low), store(high)]
        });
        for (j, sum) in sums.iter_mut().enumerate().take(k) {
            *sum = lanes[j / 4][(j % 4) / 2][j % 2];
        }
    }
}

/// Runs `$body` on each whole chunk of four elements of `$points` and `$bounds` with
/// `$vx`, `$vy` (the elements' velocities under `$xi`), `$squares` (`v_x² + v_y²`), `$rx`,
/// `$ry` and `$b` bound, as `element_speed_lanes` computes them; one loop per kernel, so that
/// no kernel's loop branches on which kernel it is.
#[cfg(target_arch = "x86_64")]
macro_rules! for_chunks_of_four {
    ($points:ident, $bounds:ident, $done:ident, $xi:ident, |$vx:ident, $vy:ident, $squares:ident, $rx:ident, $ry:ident, $b:ident| $body:block) => {{
        let (ux, uy, omega) = (_mm256_set1_pd($xi.x), _mm256_set1_pd($xi.y), _mm256_set1_pd($xi.z));
        for (p, b) in $points[..$done].chunks_exact(4).zip($bounds[..$done].chunks_exact(4)) {
            let $rx = _mm256_setr_pd(p[0].x, p[1].x, p[2].x, p[3].x);
            let $ry = _mm256_setr_pd(p[0].y, p[1].y, p[2].y, p[3].y);
            let $b = _mm256_setr_pd(b[0], b[1], b[2], b[3]);
            let $vx = _mm256_sub_pd(ux, _mm256_mul_pd(omega, $ry));
            let $vy = _mm256_add_pd(uy, _mm256_mul_pd(omega, $rx));
            let $squares = _mm256_add_pd(_mm256_mul_pd($vx, $vx), _mm256_mul_pd($vy, $vy));
            $body
        }
    }};
}

/// [`ordered_sums`]' kernels, four elements per pass, operation for operation their SSE2
/// forms in `friction/dynamics.rs` (`element_speed_lanes`, `exact_terms`,
/// `smoothed_terms`); negation is a sign flip, as `wide`'s, and `max(s, floor)` is
/// `floor < s ? s : floor`, as `wide`'s `fast_max` (`_mm256_max_pd` returns its second
/// operand unless the first is greater).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn ordered_sums_avx2(
    kernel: OrderedKernel,
    points: &[Vec2],
    bounds: &[f64],
    xi: &Vector3<f64>,
    sums: &mut [f64; 10],
) -> usize {
    use std::arch::x86_64::{_mm256_and_pd, _mm256_cmp_pd, _mm256_movemask_pd, _mm256_setzero_pd, _CMP_GT_OQ};
    let n = points.len().min(bounds.len());
    let done = n - n % 4;
    let (one, sign, zero) = (_mm256_set1_pd(1.0), _mm256_set1_pd(-0.0), _mm256_setzero_pd());
    match kernel {
        OrderedKernel::Dissipation => {
            let mut sum = [sums[0]];
            for_chunks_of_four!(points, bounds, done, xi, |vx, vy, squares, rx, ry, b| {
                add_lanes_in_order(&mut sum, [_mm256_mul_pd(b, _mm256_sqrt_pd(squares))]);
            });
            sums[0] = sum[0];
        }
        OrderedKernel::SmoothedDissipation(e2) => {
            let (e2, mut sum) = (_mm256_set1_pd(e2), [sums[0]]);
            for_chunks_of_four!(points, bounds, done, xi, |vx, vy, squares, rx, ry, b| {
                add_lanes_in_order(&mut sum, [_mm256_mul_pd(b, _mm256_sqrt_pd(_mm256_add_pd(squares, e2)))]);
            });
            sums[0] = sum[0];
        }
        OrderedKernel::Exact(floor) => {
            let (floor, mut acc) = (_mm256_set1_pd(floor), TransposedSums::load(sums));
            for_chunks_of_four!(points, bounds, done, xi, |vx, vy, squares, rx, ry, b| {
                let s = _mm256_sqrt_pd(squares);
                let moving = _mm256_cmp_pd::<_CMP_GT_OQ>(s, zero);
                let (nx, ny) = (_mm256_div_pd(vx, s), _mm256_div_pd(vy, s));
                let minus_ry = _mm256_xor_pd(ry, sign);
                let (tx, ty) = (_mm256_xor_pd(ny, sign), nx);
                let t2 = _mm256_add_pd(_mm256_mul_pd(minus_ry, tx), _mm256_mul_pd(rx, ty));
                let k = _mm256_div_pd(b, _mm256_max_pd(s, floor));
                let (ktx, kty, kt2) = (_mm256_mul_pd(k, tx), _mm256_mul_pd(k, ty), _mm256_mul_pd(k, t2));
                let mut terms = [
                    _mm256_mul_pd(b, s),
                    _mm256_mul_pd(b, nx),
                    _mm256_mul_pd(b, ny),
                    _mm256_mul_pd(b, _mm256_add_pd(_mm256_mul_pd(minus_ry, nx), _mm256_mul_pd(rx, ny))),
                    _mm256_mul_pd(ktx, tx),
                    _mm256_mul_pd(ktx, ty),
                    _mm256_mul_pd(ktx, t2),
                    _mm256_mul_pd(kty, ty),
                    _mm256_mul_pd(kty, t2),
                    _mm256_mul_pd(kt2, t2),
                ];
                // An element at rest adds +0.0 to the gradient and Hessian sums, as the SSE2
                // kernel's mask does (its dissipation term is kept).
                if _mm256_movemask_pd(moving) != 0b1111 {
                    for term in &mut terms[1..] {
                        *term = _mm256_and_pd(*term, moving);
                    }
                }
                acc.add(terms);
            });
            acc.store(sums, 10);
        }
        OrderedKernel::SmoothedDerivatives(e2) => {
            let (e2, mut acc) = (_mm256_set1_pd(e2), TransposedSums::load(sums));
            for_chunks_of_four!(points, bounds, done, xi, |vx, vy, squares, rx, ry, b| {
                let s = _mm256_sqrt_pd(squares);
                let sigma = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(s, s), e2));
                let (nx, ny) = (_mm256_div_pd(vx, sigma), _mm256_div_pd(vy, sigma));
                let k = _mm256_div_pd(b, sigma);
                let a00 = _mm256_sub_pd(one, _mm256_mul_pd(nx, nx));
                let a01 = _mm256_mul_pd(_mm256_xor_pd(nx, sign), ny);
                let a11 = _mm256_sub_pd(one, _mm256_mul_pd(ny, ny));
                let (j2x, j2y) = (_mm256_xor_pd(ry, sign), rx);
                let row0 = _mm256_add_pd(_mm256_mul_pd(a00, j2x), _mm256_mul_pd(a01, j2y));
                let row1 = _mm256_add_pd(_mm256_mul_pd(a01, j2x), _mm256_mul_pd(a11, j2y));
                acc.add([
                    _mm256_mul_pd(b, nx),
                    _mm256_mul_pd(b, ny),
                    _mm256_mul_pd(b, _mm256_add_pd(_mm256_mul_pd(j2x, nx), _mm256_mul_pd(rx, ny))),
                    _mm256_mul_pd(k, a00),
                    _mm256_mul_pd(k, a01),
                    _mm256_mul_pd(k, a11),
                    _mm256_mul_pd(k, row0),
                    _mm256_mul_pd(k, row1),
                    _mm256_mul_pd(k, _mm256_add_pd(_mm256_mul_pd(j2x, row0), _mm256_mul_pd(j2y, row1))),
                ]);
            });
            acc.store(sums, 9);
        }
    }
    done
}
