//! The contact face cut into grid cells, the maximum-entropy weights over them, convex hulls.
//!
//! A cell is a grid square clipped to the outline; the mass, pressure and friction fields of the
//! layers above are sums over cells.

use serde::{Deserialize, Serialize};

use super::shape::{cross, loop_moments, GeometryError, Shape, Vec2, MIN_PIECE_FRACTION};

/// One support element of the contact patch: a grid square clipped to the outline.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// Centroid of the clipped piece \[m\].
    pub center: Vec2,
    /// Area of the clipped piece \[m²\].
    pub area: f64,
    /// Polar second moment of the piece about its own centroid,
    /// ∫ |r − center|² dA \[m⁴\].
    pub second_moment: f64,
}

/// Sutherland–Hodgman step: clips the closed loop `poly` to the half-plane
/// `sign · (r[axis] − value) ≥ 0`. Crossing points get their `axis`
/// coordinate set exactly to `value`, so neighbouring grid squares share
/// identical cut lines and their areas tile the outline without gaps.
fn clip_axis(poly: &[Vec2], axis: usize, value: f64, sign: f64) -> Vec<Vec2> {
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 4);
    if n == 0 {
        return out;
    }
    let inside = |p: &Vec2| sign * (p[axis] - value) >= 0.0;
    let crossing = |a: Vec2, b: Vec2| {
        let t = (value - a[axis]) / (b[axis] - a[axis]);
        let mut q = a + (b - a) * t;
        q[axis] = value;
        q
    };
    let mut prev = poly[n - 1];
    for &cur in poly {
        match (inside(&prev), inside(&cur)) {
            (true, true) => out.push(cur),
            (true, false) => out.push(crossing(prev, cur)),
            (false, true) => {
                out.push(crossing(prev, cur));
                out.push(cur);
            }
            (false, false) => {}
        }
        prev = cur;
    }
    out
}

/// Square support grid over the shape's outline, clipped piece by piece.
///
/// The grid has `cells_across` squares along the larger side of the outline's
/// bounding box (square cells of side s = L / cells_across; 0 is treated as
/// 1), and ⌈extent / s⌉ squares along the other side. The grid is aligned to
/// the box's min corner along the larger side and centred on the box along
/// both, so it overhangs the box symmetrically. For a centred symmetric shape
/// with an even count the origin therefore falls on a cell corner, which keeps
/// the centroid off every cell centre (a centre-of-pressure target at the
/// centroid is not pinned to one cell).
///
/// Each square is clipped to the outline by Sutherland–Hodgman: the convex
/// square is the clip window and the possibly non-convex outline the subject.
/// For non-convex input the clipped loop may contain zero-width bridges along
/// the square's sides, but those cancel in the boundary integrals, so the
/// piece's area, centroid and second moment are exact for simple polygons.
/// Pieces with area below 1e-9 of a full square are dropped. Cells come in
/// row-major order: rows from min y upward, and within a row from min x
/// rightward. Never panics.
pub fn support_grid(shape: &Shape, cells_across: usize) -> Vec<Cell> {
    let across = cells_across.max(1);
    let outline = shape.outline();
    let (lo, hi) = outline.bounding_box();
    let extent = hi - lo;
    let side = extent.x.max(extent.y) / across as f64;
    // The small allowance stops rounding in extent/side from adding a
    // spurious extra column or row along the larger side.
    let count = |e: f64| ((e / side - 1e-9).ceil() as usize).max(1);
    let (nx, ny) = (count(extent.x), count(extent.y));
    let x0 = lo.x - (nx as f64 * side - extent.x) / 2.0;
    let y0 = lo.y - (ny as f64 * side - extent.y) / 2.0;
    let min_area = MIN_PIECE_FRACTION * side * side;

    let mut cells = Vec::new();
    for j in 0..ny {
        // Same expression for a row's top and the next row's bottom, so the
        // cut lines coincide bit for bit.
        let ya = y0 + j as f64 * side;
        let yb = y0 + (j + 1) as f64 * side;
        for i in 0..nx {
            let xa = x0 + i as f64 * side;
            let xb = x0 + (i + 1) as f64 * side;
            let mut piece = clip_axis(outline.vertices(), 0, xa, 1.0);
            piece = clip_axis(&piece, 0, xb, -1.0);
            piece = clip_axis(&piece, 1, ya, 1.0);
            piece = clip_axis(&piece, 1, yb, -1.0);
            if piece.len() < 3 {
                continue;
            }
            // Moments about the square's centre keep the numbers small.
            let sq = Vec2::new((xa + xb) / 2.0, (ya + yb) / 2.0);
            let (area, first, second) = loop_moments(&piece, sq);
            // Also drops a NaN area (unreachable for a valid outline).
            if area.is_nan() || area < min_area {
                continue;
            }
            let offset = first / area;
            // Parallel-axis theorem: J_c = J_sq − A |c − sq|².
            let second_moment = (second - area * offset.norm_squared()).max(0.0);
            cells.push(Cell { center: sq + offset, area, second_moment });
        }
    }
    cells
}

/// Convex hull (counter-clockwise, collinear points dropped) by Andrew's
/// monotone chain.
pub fn convex_hull(points: &[Vec2]) -> Vec<Vec2> {
    let mut pts: Vec<Vec2> = points.to_vec();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<Vec2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> =
            if pass == 0 { Box::new(pts.iter()) } else { Box::new(pts.iter().rev()) };
        for &p in iter {
            while hull.len() >= start + 2 {
                let a = hull[hull.len() - 2];
                let b = hull[hull.len() - 1];
                if cross(b - a, p - a) <= 0.0 {
                    hull.pop();
                } else {
                    break;
                }
            }
            hull.push(p);
        }
        // The last point of each chain is the first of the other.
        hull.pop();
    }
    hull
}

/// Log-partition value f(λ) = log Σ A_i exp(λ·d_i), the weights w_i, the
/// gradient Σ w_i d_i \[m\] and the covariance Hessian \[m²\], with the
/// log-sum-exp shift for overflow safety.
fn dual_eval(areas: &[f64], d: &[Vec2], lambda: Vec2) -> (f64, Vec<f64>, Vec2, nalgebra::Matrix2<f64>) {
    let e: Vec<f64> = d.iter().map(|di| lambda.dot(di)).collect();
    let m = e.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut w: Vec<f64> = areas.iter().zip(&e).map(|(a, ei)| a * (ei - m).exp()).collect();
    let z: f64 = w.iter().sum();
    for wi in &mut w {
        *wi /= z;
    }
    let mut g = Vec2::zeros();
    let mut s = nalgebra::Matrix2::zeros();
    for (wi, di) in w.iter().zip(d) {
        g += di * *wi;
        s += di * di.transpose() * *wi;
    }
    let h = s - g * g.transpose();
    (m + z.ln(), w, g, h)
}

/// Maximum-entropy cell weights with prescribed mean `target` \[m\].
///
/// Among all distributions over the cells with Σ w_i = 1 and
/// Σ w_i c_i = target, the one of maximum entropy relative to the area
/// measure (Jaynes 1957) is the exponential family
/// w_i = A_i exp(λ·(c_i − target)) / Z. It is positive everywhere, unlike a
/// linear pressure field, which goes negative for a disk's centre of pressure
/// beyond R/4 of the centre. λ \[1/m\] minimises the convex dual
/// f(λ) = log Σ A_i exp(λ·(c_i − target)), whose gradient is mean − target and
/// whose Hessian is the weighted covariance of the centres; it is found by
/// damped Newton (backtracking on f, or on |∇f| once f stalls at rounding
/// level), converging to |mean − target| ≤ 1e-14 × the cells' extent (far
/// below 1e-12 m for metre-scale patches).
///
/// Returns (weights in cell order, λ \[1/m\]). If `target` equals the
/// area-weighted mean of the centres the weights are exactly A_i / ΣA with
/// λ = 0. Cells with non-positive or non-finite area get weight 0.
///
/// Errors with `TargetOutsideHull` if `target` is not finite, not strictly
/// inside the convex hull of the (positive-area) centres, or so close to the
/// hull's edge that Newton does not converge within 200 iterations or
/// |λ|·extent exceeds 1e6.
pub fn max_entropy_weights(cells: &[Cell], target: Vec2) -> Result<(Vec<f64>, Vec2), GeometryError> {
    MaxEntropyCells::new(cells).weights(target)
}

/// A cell set prepared for [`max_entropy_weights`]: the cells it uses (finite centre, positive
/// area), their centres and areas, and the convex hull of the centres. None of these depends on
/// the target, and the hull alone costs about 385 000 instructions on ~850 cells, about 40 % of
/// a `fast-push` reset, so a model prepares them once per shape (the friction layer's `Grids`).
/// Solving from it runs the same operations as [`max_entropy_weights`], bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct MaxEntropyCells {
    n_cells: usize,
    used: Vec<usize>,
    centres: Vec<Vec2>,
    areas: Vec<f64>,
    hull: Vec<Vec2>,
}

impl MaxEntropyCells {
    /// Prepares `cells`.
    pub fn new(cells: &[Cell]) -> MaxEntropyCells {
        let used: Vec<usize> = (0..cells.len())
            .filter(|&i| {
                let c = &cells[i];
                c.area.is_finite() && c.area > 0.0 && c.center.x.is_finite() && c.center.y.is_finite()
            })
            .collect();
        let centres: Vec<Vec2> = used.iter().map(|&i| cells[i].center).collect();
        let hull = convex_hull(&centres);
        let areas: Vec<f64> = used.iter().map(|&i| cells[i].area).collect();
        MaxEntropyCells { n_cells: cells.len(), used, centres, areas, hull }
    }

    /// [`max_entropy_weights`] of the prepared cells (one weight per cell given to
    /// [`MaxEntropyCells::new`], in order) and the multiplier λ.
    pub fn weights(&self, target: Vec2) -> Result<(Vec<f64>, Vec2), GeometryError> {
        const MAX_ITER: usize = 200;
        const MAX_LAMBDA_SCALED: f64 = 1e6;

        if !(target.x.is_finite() && target.y.is_finite()) {
            return Err(GeometryError::TargetOutsideHull);
        }
        let MaxEntropyCells { n_cells, used, centres, areas, hull } = self;

        // Strict-interior test against the hull: the dual has a minimiser iff
        // the target is in the relative interior of the hull.
        if hull.len() < 3 {
            return Err(GeometryError::TargetOutsideHull);
        }
        for k in 0..hull.len() {
            let a = hull[k];
            let b = hull[(k + 1) % hull.len()];
            if cross(b - a, target - a) <= 0.0 {
                return Err(GeometryError::TargetOutsideHull);
            }
        }

        let d: Vec<Vec2> = centres.iter().map(|c| c - target).collect();
        let scale = d.iter().map(|di| di.norm()).fold(0.0, f64::max);
        let tol = 1e-14 * scale;

        let spread = |w: Vec<f64>| {
            let mut full = vec![0.0; *n_cells];
            for (&i, wi) in used.iter().zip(w) {
                full[i] = wi;
            }
            full
        };

        // λ = 0: weights A_i/ΣA exactly; return them if the target is the
        // area-weighted mean already.
        let total: f64 = areas.iter().sum();
        let uniform: Vec<f64> = areas.iter().map(|a| a / total).collect();
        let g0: Vec2 = uniform.iter().zip(&d).map(|(w, di)| di * *w).sum();
        if g0.norm() <= tol {
            return Ok((spread(uniform), Vec2::zeros()));
        }

        let mut lambda = Vec2::zeros();
        let (mut f, mut w, mut g, mut h) = dual_eval(areas, &d, lambda);
        for _ in 0..MAX_ITER {
            if g.norm() <= tol {
                return Ok((spread(w), lambda));
            }
            // Newton direction; fall back to steepest descent if the covariance
            // is numerically singular (target extremely close to the hull).
            let step = match h.try_inverse() {
                Some(hinv) if (hinv * g).dot(&g) > 0.0 => -(hinv * g),
                _ => -g / h.trace().max(f64::MIN_POSITIVE),
            };
            let slope = g.dot(&step);
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..60 {
                let cand = lambda + step * alpha;
                let (fc, wc, gc, hc) = dual_eval(areas, &d, cand);
                // Armijo on f; near the optimum f changes only at rounding level,
                // so a decrease of |∇f| is accepted as well.
                if fc <= f + 1e-4 * alpha * slope || gc.norm() < g.norm() {
                    accepted = Some((cand, fc, wc, gc, hc));
                    break;
                }
                alpha *= 0.5;
            }
            let Some((cand, fc, wc, gc, hc)) = accepted else {
                break;
            };
            lambda = cand;
            (f, w, g, h) = (fc, wc, gc, hc);
            let scaled = lambda.norm() * scale;
            if scaled.is_nan() || scaled > MAX_LAMBDA_SCALED {
                break;
            }
        }
        if g.norm() <= tol {
            return Ok((spread(w), lambda));
        }
        Err(GeometryError::TargetOutsideHull)
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// 2 × 2 L: the unit square at the top right is missing.
    fn l_shape() -> Vec<Vec2> {
        vec![v(0.0, 0.0), v(2.0, 0.0), v(2.0, 1.0), v(1.0, 1.0), v(1.0, 2.0), v(0.0, 2.0)]
    }

    #[test]
    fn disk_support_grid_moments() {
        let r = 0.086;
        let s = Shape::disk(r).unwrap();
        let cells = support_grid(&s, 16);
        assert!(cells.len() > 150 && cells.len() <= 256);
        let total: f64 = cells.iter().map(|c| c.area).sum();
        let exact = PI * r * r;
        assert!(((total - exact) / exact).abs() < 1e-9, "area {total}");
        let mean: Vec2 = cells.iter().map(|c| c.center * c.area).sum::<Vec2>() / total;
        assert!(mean.norm() < 1e-12, "centroid {mean:?}");
        let j: f64 = cells.iter().map(|c| c.area * c.center.norm_squared() + c.second_moment).sum();
        let j_disk = PI * r.powi(4) / 2.0;
        assert!(((j - j_disk) / j_disk).abs() < 1e-4, "J {j} vs {j_disk}");
        // Interior cells are full squares with J = s⁴/6.
        let side = s.outline().bounding_box().1.x * 2.0 / 16.0;
        let full = cells.iter().filter(|c| close(c.area, side * side, 1e-15)).count();
        assert!(full > 100);
        for c in &cells {
            assert!(c.area > 0.0 && c.second_moment >= 0.0);
            if close(c.area, side * side, 1e-15) {
                assert!(close(c.second_moment, side.powi(4) / 6.0, 1e-18));
            }
        }
        // Even count on a symmetric shape: no cell centre at the origin.
        assert!(cells.iter().all(|c| c.center.norm() > side / 4.0));
        // Row-major: y non-decreasing across rows.
        assert!(cells[0].center.y < cells[cells.len() - 1].center.y);
        // Zero across is treated as one.
        let one = support_grid(&s, 0);
        assert_eq!(one.len(), 1);
        assert!(((one[0].area - exact) / exact).abs() < 1e-12);
    }

    #[test]
    fn l_shape_support_grid_is_exact() {
        let s = Shape::polygon(l_shape()).unwrap();
        let Shape::Polygon(p) = &s else { panic!("expected polygon") };
        for n in [1, 2, 3, 7, 16] {
            let cells = support_grid(&s, n);
            let total: f64 = cells.iter().map(|c| c.area).sum();
            assert!(close(total, 3.0, 1e-12), "n={n}: area {total}");
            let mean: Vec2 = cells.iter().map(|c| c.center * c.area).sum::<Vec2>() / total;
            assert!(mean.norm() < 1e-12, "n={n}: centroid {mean:?}");
            let j: f64 = cells.iter().map(|c| c.area * c.center.norm_squared() + c.second_moment).sum();
            let j_exact = p.polar_second_moment_about(Vec2::zeros());
            assert!(close(j, j_exact, 1e-12), "n={n}: J {j} vs {j_exact}");
        }
        // With 2 across the notch square is its own cell and is dropped.
        assert_eq!(support_grid(&s, 2).len(), 3);
        // A concave piece: with one cell the whole L is a single piece.
        let one = support_grid(&s, 1);
        assert_eq!(one.len(), 1);
        assert!(one[0].center.norm() < 1e-15);
    }

    fn disk_cells() -> Vec<Cell> {
        support_grid(&Shape::disk(0.086).unwrap(), 16)
    }

    #[test]
    fn max_entropy_uniform_target() {
        let cells = disk_cells();
        let total: f64 = cells.iter().map(|c| c.area).sum();
        let mean: Vec2 = cells.iter().map(|c| c.center * c.area).sum::<Vec2>() / total;
        let (w, lambda) = max_entropy_weights(&cells, mean).unwrap();
        assert_eq!(lambda, Vec2::zeros());
        for (wi, c) in w.iter().zip(&cells) {
            assert!(close(*wi, c.area / total, 1e-18));
        }
    }

    #[test]
    fn max_entropy_offset_target() {
        let cells = disk_cells();
        let target = v(0.02268, -0.01512);
        let (w, lambda) = max_entropy_weights(&cells, target).unwrap();
        assert_eq!(w.len(), cells.len());
        assert!(w.iter().all(|&wi| wi > 0.0));
        assert!(close(w.iter().sum::<f64>(), 1.0, 1e-14));
        let mean: Vec2 = w.iter().zip(&cells).map(|(wi, c)| c.center * *wi).sum();
        assert!((mean - target).norm() < 1e-12, "mean {mean:?}");
        // λ points towards the offset.
        assert!(lambda.x > 0.0 && lambda.y < 0.0);
        // The weights follow the exponential family.
        let ratio = |i: usize| w[i] / (cells[i].area * lambda.dot(&cells[i].center).exp());
        for i in 1..cells.len() {
            assert!(close(ratio(i), ratio(0), 1e-12 * ratio(0)));
        }
    }

    #[test]
    fn max_entropy_rejects_outside_targets() {
        let cells = disk_cells();
        assert_eq!(max_entropy_weights(&cells, v(0.1, 0.0)), Err(GeometryError::TargetOutsideHull));
        // Inside the disk but outside the hull of the cell centres.
        assert_eq!(max_entropy_weights(&cells, v(0.0859, 0.0)), Err(GeometryError::TargetOutsideHull));
        assert_eq!(max_entropy_weights(&cells, v(f64::NAN, 0.0)), Err(GeometryError::TargetOutsideHull));
        assert_eq!(max_entropy_weights(&[], Vec2::zeros()), Err(GeometryError::TargetOutsideHull));
        // Near the hull edge but inside still converges.
        let (w, _) = max_entropy_weights(&cells, v(0.07, 0.0)).unwrap();
        let mean: Vec2 = w.iter().zip(&cells).map(|(wi, c)| c.center * *wi).sum();
        assert!((mean - v(0.07, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn cell_serde_round_trip() {
        let cell = disk_cells()[5];
        let back: Cell = serde_json::from_str(&serde_json::to_string(&cell).unwrap()).unwrap();
        assert_eq!(back, cell);
    }
}
