//! Moment-matching compression of a friction field to a few support points (the `cubature` tier).
//!
//! The floor's friction on a payload is the measure `μ(r)·p(r)·dA` over its underside. Near
//! pure translation (the regime where the CoM search decides), the dissipation
//! `D(u, ω) = ∫ μ p |u + ω ẑ × r| dA` is analytic in `r` over the whole patch whenever the
//! instantaneous centre of rotation lies outside it, so a cubature rule that reproduces the
//! measure's moments up to degree `d` reproduces `D`'s expansion in `ω/|u|` up to that order:
//! degree 2 gives the limit surface's curvature at the translation pole (the turning rate per
//! millimetre of moment arm), degrees 3 and 4 its skew and fourth-order terms.
//!
//! By Tchakaloff's theorem a positive measure has a rule with positive weights and at most
//! `(d+1)(d+2)/2` nodes chosen among its own support; we find one among the integration cells
//! by non-negative least squares (Lawson & Hanson 1974, ch. 23), whose active-set solution is
//! sparse (Sommariva & Vianello 2009, "Compression of multivariate discrete measures and
//! applications"). The nodes lie inside the shape and the weights are positive, so the rule is
//! itself a physical set of point supports, stepped by the grid tier's exact solver.

use nalgebra::{DMatrix, DVector};

use super::shape::Vec2;

/// Degree of the moments the `cubature` tier matches: 6, i.e. 28 moments and at most 28 support
/// points. Measured against the grid tier (`tests/fast_tier_turns_like_the_grid.rs`): degree 4
/// (15 points) already holds the turning rate within 1 % for moment arms up to 10 mm on the
/// study's disk, but is 15–18 % off at R/2 and 2.4 % off at 10 mm on a rectangle; degree 5 is
/// still 18 % off at R/2; degree 6 stays within 0.5 % up to 10 mm and 3 % up to R/2.
pub const CUBATURE_DEGREE: usize = 6;

/// Degree of the fixed rule the `reweighted` tier compresses once per shape from the bare
/// underside (uniform density) and reweights at every reset.
pub const REWEIGHTED_DEGREE: usize = 6;

/// Number of bivariate monomials of total degree at most `degree`, `(d + 1)(d + 2)/2`: the
/// most nodes a rule of that degree needs.
pub const fn moment_count(degree: usize) -> usize {
    (degree + 1) * (degree + 2) / 2
}

/// A positive cubature rule: nodes (a subset of the given points) and their weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// Indices into the points the rule was compressed from.
    pub indices: Vec<usize>,
    /// Weight of each node (same units as the input weights), all > 0.
    pub weights: Vec<f64>,
}

/// Compresses the discrete measure `Σ wᵢ δ(rᵢ)` (weights ≥ 0, not all zero) to a positive rule
/// on a subset of the `points` that reproduces every moment `∫ xᵃ yᵇ` with `a + b ≤ degree`,
/// taken about `origin` and scaled by the measure's radius of gyration for conditioning.
/// Moments are matched to a relative residual of about 1e-12; `None` if the measure is empty or
/// degenerate (all weight on one point is returned as that one point).
pub fn compress(points: &[Vec2], weights: &[f64], origin: Vec2, degree: usize) -> Option<Rule> {
    #[cfg(target_arch = "x86_64")]
    if super::cpu::avx2_enabled() {
        // SAFETY: `avx2_enabled()` checked that this CPU has AVX2, the only requirement of the
        // target-feature function.
        #[allow(unsafe_code)]
        return unsafe { compress_avx2(points, weights, origin, degree) };
    }
    compress_body(points, weights, origin, degree)
}

/// [`compress`] compiled for AVX2: the same source as [`compress_body`], whose element-wise
/// loops (the moment matrix, the gradient's four columns per pass, the Householder
/// reflections) the compiler then runs four `f64` per register instead of two. Every lane
/// runs the same IEEE operations in the same order (nothing is reassociated or fused), so the
/// rule is the same bit for bit; a unit test compares the two on this machine.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn compress_avx2(points: &[Vec2], weights: &[f64], origin: Vec2, degree: usize) -> Option<Rule> {
    compress_body(points, weights, origin, degree)
}

/// [`compress`]'s work, inlined into its SSE2 and AVX2 forms.
#[inline(always)]
fn compress_body(points: &[Vec2], weights: &[f64], origin: Vec2, degree: usize) -> Option<Rule> {
    let n = points.len().min(weights.len());
    let total: f64 = weights[..n].iter().sum();
    if n == 0 || !(total > 0.0 && total.is_finite()) {
        return None;
    }
    let gyration = (points[..n].iter().zip(&weights[..n]).map(|(p, w)| w * (p - origin).norm_squared()).sum::<f64>()
        / total)
        .sqrt();
    if gyration == 0.0 {
        let (i, _) = weights[..n].iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
        return Some(Rule { indices: vec![i], weights: vec![total] });
    }
    let exponents: Vec<(usize, usize)> = (0..=degree).flat_map(|a| (0..=degree - a).map(move |b| (a, b))).collect();
    let mut a: DMatrix<f64> = DMatrix::zeros(exponents.len(), n);
    let (mut px, mut py) = (vec![1.0; degree + 1], vec![1.0; degree + 1]);
    for i in 0..n {
        let r = (points[i] - origin) / gyration;
        for e in 1..=degree {
            px[e] = px[e - 1] * r.x;
            py[e] = py[e - 1] * r.y;
        }
        for (k, (ea, eb)) in exponents.iter().enumerate() {
            a[(k, i)] = px[*ea] * py[*eb];
        }
    }
    // The measure normalised to unit mass: its moments are the right-hand side.
    let w = DVector::from_iterator(n, weights[..n].iter().map(|w| w / total));
    let b = &a * &w;
    let x = nnls(&a, &b)?;
    let (indices, weights): (Vec<usize>, Vec<f64>) =
        x.iter().enumerate().filter(|(_, v)| **v > 0.0).map(|(i, v)| (i, v * total)).unzip();
    if indices.is_empty() {
        return None;
    }
    Some(Rule { indices, weights })
}

/// Most outer iterations of the active-set loop; each adds one column, so twice the number of
/// rows is plenty for the moment systems here (Lawson and Hanson prove finite termination).
const NNLS_MAX_OUTER: usize = 200;

/// Lawson–Hanson non-negative least squares: `argmin |A x − b|` subject to `x ≥ 0`.
#[inline(always)]
fn nnls(a: &DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    let (rows, cols) = a.shape();
    let mut x: DVector<f64> = DVector::zeros(cols);
    let mut passive = vec![false; cols];
    let scale = b.norm().max(f64::MIN_POSITIVE);
    let tolerance = 1e-13 * scale * (rows as f64);
    // The passive columns in ascending order, as `(0..cols).filter(passive)` lists them.
    let mut set: Vec<usize> = Vec::with_capacity(rows);
    // Aᵀ·residual, four columns at a time: `column_quads[q·rows + k]` holds row k of the
    // columns 4q to 4q + 3 (zero columns pad the last group).
    let mut gradient = vec![0.0; cols.div_ceil(QUAD) * QUAD];
    let mut column_quads = vec![[0.0; QUAD]; cols.div_ceil(QUAD) * rows];
    for (q, quad) in column_quads.chunks_exact_mut(rows).enumerate() {
        for lane in 0..QUAD {
            if let Some(column) = a.as_slice().get((QUAD * q + lane) * rows..(QUAD * q + lane + 1) * rows) {
                for (row, value) in quad.iter_mut().zip(column) {
                    row[lane] = *value;
                }
            }
        }
    }
    let mut residual_lanes = vec![[0.0; QUAD]; rows];
    let mut least_squares = LeastSquares::new(rows);
    for _ in 0..NNLS_MAX_OUTER {
        // Only passive columns are non-zero in x.
        let mut residual = b.clone();
        for j in &set {
            residual.axpy(-x[*j], &a.column(*j), 1.0);
        }
        if residual.norm() <= 1e-12 * scale {
            break;
        }
        for (lanes, r) in residual_lanes.iter_mut().zip(residual.iter()) {
            *lanes = [*r; QUAD];
        }
        for (quad, g) in column_quads.chunks_exact(rows).zip(gradient.chunks_exact_mut(QUAD)) {
            g.copy_from_slice(&nalgebra_dot_quad(quad, &residual_lanes));
        }
        let candidate = last_maximum_outside(&gradient[..cols], &passive);
        let Some(j) = candidate else { break };
        if gradient[j] <= tolerance {
            break;
        }
        passive[j] = true;
        set.insert(set.partition_point(|i| *i < j), j);
        // Inner loop: least squares on the passive set, stepping back towards x while any
        // passive coefficient would turn non-positive.
        for _ in 0..=cols {
            let z = least_squares.solve(a, b, &set)?;
            if z.iter().all(|v| *v > 0.0) {
                x.fill(0.0);
                for (c, i) in set.iter().enumerate() {
                    x[*i] = z[c];
                }
                break;
            }
            let mut alpha = f64::INFINITY;
            for (c, i) in set.iter().enumerate() {
                if z[c] <= 0.0 {
                    alpha = alpha.min(x[*i] / (x[*i] - z[c]));
                }
            }
            for (c, i) in set.iter().enumerate() {
                x[*i] += alpha * (z[c] - x[*i]);
                if x[*i] <= 1e-15 {
                    x[*i] = 0.0;
                    passive[*i] = false;
                }
            }
            set.retain(|i| passive[*i]);
        }
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The index of the largest `values[j]` with `excluded[j]` false, in `f64::total_cmp`'s order,
/// the last of equal ones, as `filter(..).max_by(total_cmp)` picks it; `None` if every index is
/// excluded. Each value's total-order key is computed once, as `total_cmp` computes it for
/// both sides of every comparison.
#[inline(always)]
fn last_maximum_outside(values: &[f64], excluded: &[bool]) -> Option<usize> {
    let key = |v: f64| {
        let bits = v.to_bits() as i64;
        bits ^ ((((bits >> 63) as u64) >> 1) as i64)
    };
    let mut best: Option<(usize, i64)> = None;
    for (j, (value, skip)) in values.iter().zip(excluded).enumerate() {
        if *skip {
            continue;
        }
        let k = key(*value);
        if best.is_none_or(|(_, b)| k >= b) {
            best = Some((j, k));
        }
    }
    best.map(|(j, _)| j)
}

/// Columns per pass of the NNLS gradient: one AVX2 register, or two SSE2 ones.
const QUAD: usize = 4;

/// The dot products of four columns (`x[k]` holds row k of each) with one vector `y`, each
/// summed exactly as nalgebra 0.35's `Matrix::dot` sums a dynamically sized column (`dotx` in
/// base/blas.rs), so that the gradient has the bits `a.tr_mul(&r)` gave: eight partial sums
/// from +0.0 over the blocks of eight (partial `m` takes the elements `8p + m`), folded as
/// `(s0 + s4), (s1 + s5), (s2 + s6), (s3 + s7)` into a sum from +0.0, then the tail one
/// element at a time. The four lanes never mix, so the compiler may run them in one register.
#[inline(always)]
fn nalgebra_dot_quad(x: &[[f64; QUAD]], y: &[[f64; QUAD]]) -> [f64; QUAD] {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let blocks = n / 8 * 8;
    let mut partial = [[0.0; QUAD]; 8];
    for (xb, yb) in x[..blocks].chunks_exact(8).zip(y[..blocks].chunks_exact(8)) {
        for m in 0..8 {
            for lane in 0..QUAD {
                partial[m][lane] += xb[m][lane] * yb[m][lane];
            }
        }
    }
    let mut sum = [0.0; QUAD];
    for m in 0..4 {
        for lane in 0..QUAD {
            sum[lane] += partial[m][lane] + partial[m + 4][lane];
        }
    }
    for (xk, yk) in x[blocks..].iter().zip(&y[blocks..]) {
        for lane in 0..QUAD {
            sum[lane] += xk[lane] * yk[lane];
        }
    }
    sum
}

/// `x · y` summed as nalgebra 0.35's `Matrix::dot` sums a dynamically sized vector (`dotx` in
/// base/blas.rs): [`nalgebra_dot_quad`]'s order, one lane.
#[inline(always)]
fn nalgebra_dot(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let blocks = n / 8 * 8;
    let mut partial = [0.0; 8];
    for (xb, yb) in x[..blocks].chunks_exact(8).zip(y[..blocks].chunks_exact(8)) {
        for m in 0..8 {
            partial[m] += xb[m] * yb[m];
        }
    }
    let mut sum = 0.0;
    sum += partial[0] + partial[4];
    sum += partial[1] + partial[5];
    sum += partial[2] + partial[6];
    sum += partial[3] + partial[7];
    for (xk, yk) in x[blocks..].iter().zip(&y[blocks..]) {
        sum += xk * yk;
    }
    sum
}

/// nalgebra 0.35's `Reflection::reflect_with_sign` on one column: `col ← f·axis + sign·col`
/// with `f = (axis · col − 0)·(sign·−2)` (its axpy computes `(f·axis)·1 + sign·col`, and the
/// factor 1 is exact).
#[inline(always)]
fn reflect_column(axis: &[f64], column: &mut [f64], sign: f64) {
    let factor = (nalgebra_dot(axis, column) - 0.0) * (sign * -2.0);
    for (c, a) in column.iter_mut().zip(axis) {
        *c = factor * a + sign * *c;
    }
}

/// `argmin |A_S z − b|` over the columns `set` of `A` (in that order) by Householder QR, value
/// for value what `sub.qr()`, `qr.q().transpose() * b` and `qr.r().solve_upper_triangular(..)`
/// of nalgebra 0.35 compute on the sub-matrix (the columns of a passive set are linearly
/// independent, as Lawson and Hanson show). Successive NNLS sets differ in one column and are
/// kept in ascending order, so they share a leading run of columns; everything of the
/// factorisation up to column `c` depends on the columns up to `c` only (column `c` of the
/// factored matrix, its reflection, column `c` of Q, entry `c` of Qᵀb), and is kept from the
/// previous call for that shared run. The result is the same bit for bit (a unit test compares
/// it with nalgebra's).
struct LeastSquares {
    rows: usize,
    /// The columns of `A` the state below belongs to.
    columns: Vec<usize>,
    /// `QR::new`'s working matrix, column-major, `rows` per column: R above the diagonal,
    /// each column's Householder axis from the diagonal down.
    factored: Vec<f64>,
    /// `QR::new`'s diagonal: the signed norm each reflection leaves.
    diag: Vec<f64>,
    /// Whether each reflection was applied to the columns after it (its axis was not zero).
    reflected: Vec<bool>,
    /// The explicit Q of `QR::q`, column-major.
    q: Vec<f64>,
    /// Qᵀb.
    qtb: Vec<f64>,
}

impl LeastSquares {
    fn new(rows: usize) -> LeastSquares {
        LeastSquares {
            rows,
            columns: Vec::new(),
            factored: Vec::new(),
            diag: Vec::new(),
            reflected: Vec::new(),
            q: Vec::new(),
            qtb: Vec::new(),
        }
    }

    #[inline(always)]
    fn solve(&mut self, a: &DMatrix<f64>, b: &DVector<f64>, set: &[usize]) -> Option<DVector<f64>> {
        let rows = self.rows;
        let k = set.len();
        if k > rows {
            return None;
        }
        let kept = self.columns.iter().zip(set).take_while(|(old, new)| old == new).count();
        self.columns.truncate(kept);
        self.columns.extend_from_slice(&set[kept..]);
        self.factored.resize(k * rows, 0.0);
        self.diag.truncate(kept);
        self.reflected.truncate(kept);
        self.q.resize(k * rows, 0.0);
        self.qtb.truncate(kept);
        // QR::new: the new columns, through the kept reflections, then factored on.
        for (c, j) in set.iter().enumerate().skip(kept) {
            self.factored[c * rows..(c + 1) * rows].copy_from_slice(&a.as_slice()[j * rows..(j + 1) * rows]);
        }
        for i in 0..k {
            let (left, right) = self.factored.split_at_mut((i + 1) * rows);
            let axis = &mut left[i * rows + i..];
            if i >= kept {
                let (norm, reflected) = reflection_axis(axis);
                self.diag.push(norm);
                self.reflected.push(reflected);
            }
            if self.reflected[i] {
                let sign = self.diag[i].signum();
                // Columns after i; the kept ones already went through reflection i.
                let first_new = kept.max(i + 1) - (i + 1);
                for column in right.chunks_exact_mut(rows).skip(first_new) {
                    reflect_column(axis, &mut column[i..], sign);
                }
            }
        }
        // QR::q: column c of the identity through reflections c, c − 1, …, 0 (the later ones
        // act on the columns from their own index on only).
        for c in kept..k {
            let column = &mut self.q[c * rows..(c + 1) * rows];
            column.fill(0.0);
            column[c] = 1.0;
            for i in (0..=c).rev() {
                let axis = &self.factored[i * rows + i..(i + 1) * rows];
                reflect_column(axis, &mut column[i..], self.diag[i].signum());
            }
            // (Qᵀ b)_c as nalgebra's gemv sums it: q₀b₀, then q_j·b_j + sum row by row
            // (its `(1·q)·b + 1·sum`, both factors 1 exact; IEEE addition commutes exactly).
            let mut sum = column[0] * b[0];
            for (qj, bj) in column.iter().zip(b.iter()).skip(1) {
                sum += qj * bj;
            }
            self.qtb.push(sum);
        }
        // R (the factored upper triangle, |diag| on the diagonal) solved backwards, as
        // `solve_upper_triangular` does: z_i = y_i / R_ii, then y_r ← (−z_i)·R_ri + y_r above.
        let mut z = DVector::from_column_slice(&self.qtb);
        for i in (0..k).rev() {
            let diagonal = self.diag[i].abs();
            if diagonal == 0.0 {
                return None;
            }
            let coeff = z[i] / diagonal;
            z[i] = coeff;
            let column = &self.factored[i * rows..i * rows + i];
            for (zr, r) in z.iter_mut().zip(column) {
                *zr += -coeff * r;
            }
        }
        Some(z)
    }
}

/// nalgebra 0.35's `householder::reflection_axis_mut` on `axis` (a column from the diagonal
/// down), operation for operation: the signed norm it returns and whether the axis is usable.
#[inline(always)]
fn reflection_axis(axis: &mut [f64]) -> (f64, bool) {
    let square_norm = 0.0 + nalgebra_dot(axis, axis);
    let norm = square_norm.sqrt();
    let (modulus, sign) = if axis[0] >= 0.0 { (axis[0], 1.0) } else { (-axis[0], -1.0) };
    let signed_norm = sign * norm;
    let factor = (square_norm + modulus * norm) * 2.0;
    axis[0] += signed_norm;
    if factor == 0.0 {
        return (signed_norm, false);
    }
    let scale = factor.sqrt();
    for v in axis.iter_mut() {
        *v /= scale;
    }
    let renorm = (0.0 + nalgebra_dot(axis, axis)).sqrt();
    for v in axis.iter_mut() {
        *v /= renorm;
    }
    (-signed_norm, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_the_moments_with_few_positive_nodes() {
        // A skewed measure on a 20 × 20 grid.
        let points: Vec<Vec2> =
            (0..400).map(|k| Vec2::new((k % 20) as f64 * 0.01 - 0.095, (k / 20) as f64 * 0.01 - 0.095)).collect();
        let weights: Vec<f64> = points.iter().map(|p| (3.0 * p.x + 1.0 * p.y).exp()).collect();
        let rule = compress(&points, &weights, Vec2::new(0.01, -0.02), 4).unwrap();
        assert!(rule.indices.len() <= 15, "{} nodes", rule.indices.len());
        assert!(rule.weights.iter().all(|w| *w > 0.0));
        for a in 0..=4 {
            for b in 0..=4 - a {
                let m = |pts: &mut dyn Iterator<Item = (Vec2, f64)>| {
                    pts.map(|(p, w)| w * p.x.powi(a) * p.y.powi(b)).sum::<f64>()
                };
                let exact = m(&mut points.iter().copied().zip(weights.iter().copied()));
                let rule_m = m(&mut rule.indices.iter().map(|i| points[*i]).zip(rule.weights.iter().copied()));
                let size = m(&mut points.iter().map(|p| p.abs()).zip(weights.iter().copied()));
                assert!((exact - rule_m).abs() <= 1e-9 * size.max(1e-300), "moment ({a}, {b}): {exact} vs {rule_m}");
            }
        }
    }

    #[test]
    fn the_four_column_dot_has_the_bits_of_nalgebras_dot() {
        // Lengths on both sides of the blocks of eight; values of mixed signs and magnitudes,
        // so that any other summation order would round differently somewhere.
        let value = |k: usize, salt: f64| ((k as f64 + salt) * 0.7548776662).sin() * 10f64.powi((k % 7) as i32 - 3);
        for n in 0..=40 {
            let columns: Vec<Vec<f64>> =
                [0.1, 2.3, 4.7, 8.9].iter().map(|salt| (0..n).map(|k| value(k, *salt)).collect()).collect();
            let y: Vec<f64> = (0..n).map(|k| value(k, 5.9)).collect();
            let quads: Vec<[f64; QUAD]> = (0..n).map(|k| std::array::from_fn(|lane| columns[lane][k])).collect();
            let y_lanes: Vec<[f64; QUAD]> = y.iter().map(|v| [*v; QUAD]).collect();
            let got = nalgebra_dot_quad(&quads, &y_lanes);
            let y = DVector::from_vec(y);
            for (lane, column) in columns.into_iter().enumerate() {
                let expected = DVector::from_vec(column).dot(&y);
                assert_eq!(got[lane].to_bits(), expected.to_bits(), "length {n}, lane {lane}");
            }
        }
    }

    #[test]
    fn the_candidate_is_the_one_max_by_total_cmp_picks() {
        // Ties (the last wins), signed zeros (−0 < +0 in the total order), NaNs of both signs
        // (above and below every number), infinities and excluded maxima.
        let values = [1.0, -0.0, 0.0, 3.0, 3.0, f64::NAN, -f64::NAN, f64::INFINITY, -2.0, 0.0, -0.0, f64::NEG_INFINITY];
        for mask in 0u32..(1 << values.len()) {
            let excluded: Vec<bool> = (0..values.len()).map(|j| mask >> j & 1 == 1).collect();
            for len in [values.len(), 5, 3, 0] {
                let expected = (0..len).filter(|j| !excluded[*j]).max_by(|i, j| values[*i].total_cmp(&values[*j]));
                assert_eq!(last_maximum_outside(&values[..len], &excluded[..len]), expected, "mask {mask:b}, {len}");
            }
        }
    }

    #[test]
    fn the_avx2_compression_is_the_sse2_one_bit_for_bit() {
        // The cubature tier's own case (a disk's cells under a skewed density, degree 6) and
        // one whose column count is not a multiple of four, both through both compilations.
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            for (count, degree) in [(800, CUBATURE_DEGREE), (397, 4)] {
                let points: Vec<Vec2> = (0..count)
                    .map(|k| {
                        let (r, t) = (0.086 * ((k as f64 + 0.5) / count as f64).sqrt(), k as f64 * 2.399963);
                        Vec2::new(r * t.cos(), r * t.sin())
                    })
                    .collect();
                let weights: Vec<f64> = points.iter().map(|p| (4.0 * p.x - 2.5 * p.y).exp()).collect();
                let origin = Vec2::new(0.0127, -0.0083);
                let portable = compress_body(&points, &weights, origin, degree).unwrap();
                // SAFETY: the CPU has AVX2 (checked above).
                #[allow(unsafe_code)]
                let avx2 = unsafe { compress_avx2(&points, &weights, origin, degree) }.unwrap();
                assert_eq!(portable.indices, avx2.indices, "{count} points, degree {degree}");
                let bits = |rule: &Rule| rule.weights.iter().map(|w| w.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&portable), bits(&avx2), "{count} points, degree {degree}");
            }
        }
    }

    /// The least-squares step as nalgebra computes it, which `LeastSquares` must match.
    fn nalgebra_least_squares(a: &DMatrix<f64>, b: &DVector<f64>, set: &[usize]) -> Option<DVector<f64>> {
        let sub = DMatrix::from_fn(a.nrows(), set.len(), |r, c| a[(r, set[c])]);
        let qr = sub.qr();
        let qtb = qr.q().transpose() * b;
        qr.r().solve_upper_triangular(&qtb)
    }

    #[test]
    fn the_incremental_least_squares_has_the_bits_of_nalgebras() {
        // Sets of a Lawson–Hanson run's kind (sorted, one column in or out at a time) over
        // moment-like columns, 28 and 15 rows (blocks of eight and a tail in every dot).
        for rows in [28, 15, 9] {
            let cols = 60;
            let a =
                DMatrix::from_fn(rows, cols, |r, c| ((r * 31 + c * 17) as f64 * 0.377).sin() * (1.0 + (c % 5) as f64));
            let b = DVector::from_fn(rows, |r, _| ((r * 7) as f64 * 0.91).cos());
            let mut solver = LeastSquares::new(rows);
            let mut set: Vec<usize> = Vec::new();
            for step in 0..200usize {
                let j = (step * 37 + 11) % cols;
                match set.binary_search(&j) {
                    Ok(at) if set.len() > 1 && step % 3 == 0 => {
                        set.remove(at);
                    }
                    Err(at) if set.len() < rows => set.insert(at, j),
                    _ => continue,
                }
                let expected = nalgebra_least_squares(&a, &b, &set);
                let got = solver.solve(&a, &b, &set);
                let bits =
                    |z: &Option<DVector<f64>>| z.as_ref().map(|z| z.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
                assert_eq!(bits(&got), bits(&expected), "rows {rows}, step {step}, set {set:?}");
            }
        }
    }

    #[test]
    fn a_point_mass_compresses_to_itself() {
        let points = [Vec2::new(0.1, 0.2), Vec2::new(0.3, 0.4)];
        let rule = compress(&points, &[0.0, 2.0], Vec2::new(0.3, 0.4), 4).unwrap();
        assert_eq!(rule.indices, vec![1]);
        assert_eq!(rule.weights, vec![2.0]);
    }
}
