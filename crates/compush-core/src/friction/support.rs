//! How the floor carries the payload's weight (`floor.support`): the normal-force distribution.
//!
//! Friction is Coulomb at every point of contact, so the friction model is fixed once the
//! normal forces are: `μ_i·N_i` at each contact point. Three kinds:
//!
//! - `max_entropy` (default): a flat face on a flat floor; the least-assuming positive pressure
//!   field whose centre of pressure is the CoM (`geometry::max_entropy_weights`).
//! - `points`: the payload stands on small feet. For three feet the normal forces follow from
//!   statics alone (force and moment balance about the CoM). For more, statics leaves them
//!   undetermined, and a rigid payload on a rigid floor has no answer; we resolve them as a rigid
//!   plate on feet of equal, unilateral stiffness: `N_i = k·max(0, a + b·x_i + c·y_i)` (the
//!   plate's small sink and tilt). That is the minimiser of `Σ N_i²` subject to balance and
//!   `N_i ≥ 0`, it reduces to the determinate answer for three feet, and a foot whose spring
//!   would pull lifts off.
//! - `plate_and_point_masses`: the body's own weight spread by its areal density (uniform when
//!   `payload.com` is the centroid), and each of `payload.point_masses` pressing the floor at its
//!   own position (weights standing inside a box, not on a rigid lid).

use crate::geometry::Vec2;

/// Why a set of feet cannot carry the payload.
#[derive(Debug, Clone, PartialEq)]
pub enum SupportError {
    /// Fewer than three feet, or all on one line: the payload tips for almost any CoM.
    Degenerate,
    /// The CoM is not strictly inside the feet's convex hull: the payload tips.
    Tips,
    /// The balance equations could not be solved (not expected for valid inputs).
    NoSolution,
}

/// Most Newton iterations of the spring solve; three feet take one, a dozen feet a handful.
const MAX_ITERATIONS: usize = 100;

/// Relative residual of the balance equations at which the spring solve stops.
const BALANCE_TOLERANCE: f64 = 1e-12;

/// Normal forces \[N\] of feet at `points` carrying `weight` \[N\] whose CoM is at `com` (same
/// frame as the points): equal unilateral springs under a rigid plate (see the module text).
///
/// Solved through its dual: with `φ_i = (1, x_i, y_i)` (positions from the CoM, scaled by the
/// largest), `N_i = max(0, λ·φ_i)` and `λ` minimises the convex, piecewise quadratic
/// `½ Σ max(0, λ·φ_i)² − λ·(W, 0, 0)`, whose gradient is the balance residual. Newton with
/// backtracking finds it; on three feet the first step is the exact, determinate answer.
pub fn spring_normal_forces(points: &[Vec2], com: Vec2, weight: f64) -> Result<Vec<f64>, SupportError> {
    if points.len() < 3 {
        return Err(SupportError::Degenerate);
    }
    if !strictly_inside_hull(points, com)? {
        return Err(SupportError::Tips);
    }
    let scale = points.iter().map(|p| (p - com).norm()).fold(0.0, f64::max);
    let phi: Vec<[f64; 3]> = points
        .iter()
        .map(|p| {
            let r = (p - com) / scale;
            [1.0, r.x, r.y]
        })
        .collect();
    let target = [weight, 0.0, 0.0];
    let forces =
        |l: &[f64; 3]| -> Vec<f64> { phi.iter().map(|f| (l[0] * f[0] + l[1] * f[1] + l[2] * f[2]).max(0.0)).collect() };
    let dual = |l: &[f64; 3]| -> f64 {
        let n = forces(l);
        0.5 * n.iter().map(|x| x * x).sum::<f64>() - (l[0] * target[0] + l[1] * target[1] + l[2] * target[2])
    };
    // Start with every foot loaded equally.
    let mut lambda = [weight / points.len() as f64, 0.0, 0.0];
    for _ in 0..MAX_ITERATIONS {
        let n = forces(&lambda);
        let mut grad = [-target[0], -target[1], -target[2]];
        let mut hess = nalgebra::Matrix3::<f64>::zeros();
        for (f, ni) in phi.iter().zip(&n) {
            if *ni > 0.0 {
                for a in 0..3 {
                    grad[a] += ni * f[a];
                    for b in 0..3 {
                        hess[(a, b)] += f[a] * f[b];
                    }
                }
            }
        }
        let residual = grad.iter().map(|g| g.abs()).fold(0.0, f64::max);
        if residual <= BALANCE_TOLERANCE * weight {
            return Ok(n);
        }
        // The active feet may not span the plane mid-iteration: a small ridge keeps the step
        // defined, and the line search keeps it a descent step.
        let ridge = 1e-12 * hess.trace().max(1.0);
        let h = hess + nalgebra::Matrix3::identity() * ridge;
        let g = nalgebra::Vector3::new(grad[0], grad[1], grad[2]);
        let step = h.lu().solve(&(-g)).ok_or(SupportError::NoSolution)?;
        let f0 = dual(&lambda);
        let slope = g.dot(&step);
        let mut t = 1.0;
        loop {
            let trial = [lambda[0] + t * step.x, lambda[1] + t * step.y, lambda[2] + t * step.z];
            if dual(&trial) <= f0 + 1e-4 * t * slope || t < 1e-12 {
                lambda = trial;
                break;
            }
            t *= 0.5;
        }
    }
    let n = forces(&lambda);
    // Accept a solve that ran out of iterations only if it balances to a tight tolerance.
    let (mut fz, mut mx, mut my) = (0.0, 0.0, 0.0);
    for (p, ni) in points.iter().zip(&n) {
        fz += ni;
        mx += ni * (p.x - com.x);
        my += ni * (p.y - com.y);
    }
    if (fz - weight).abs() <= 1e-9 * weight && mx.abs().max(my.abs()) <= 1e-9 * weight * scale {
        Ok(n)
    } else {
        Err(SupportError::NoSolution)
    }
}

/// Whether `p` lies strictly inside the convex hull of `points` (by more than a relative
/// 1e-9 of the hull's size); `Degenerate` when the hull has no area.
pub fn strictly_inside_hull(points: &[Vec2], p: Vec2) -> Result<bool, SupportError> {
    Ok(hull_margin(points, p)? > 0.0)
}

/// Signed distance \[m\] from `p` to the boundary of the convex hull of `points`, positive
/// inside (less a relative 1e-9 of the hull's size); `Degenerate` when the hull has no area.
pub fn hull_margin(points: &[Vec2], p: Vec2) -> Result<f64, SupportError> {
    let hull = crate::geometry::convex_hull(points);
    if hull.len() < 3 {
        return Err(SupportError::Degenerate);
    }
    let size = hull.iter().map(|h| (h - hull[0]).norm()).fold(0.0, f64::max);
    let mut margin = f64::INFINITY;
    for k in 0..hull.len() {
        let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
        let e = b - a;
        // Counter-clockwise hull: the interior is to the left of each edge.
        let d = (e.x * (p.y - a.y) - e.y * (p.x - a.x)) / e.norm();
        margin = margin.min(d);
    }
    Ok(margin - 1e-9 * size)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_symmetric_feet_share_equally() {
        let pts = [Vec2::new(1.0, 1.0), Vec2::new(-1.0, 1.0), Vec2::new(-1.0, -1.0), Vec2::new(1.0, -1.0)];
        let n = spring_normal_forces(&pts, Vec2::zeros(), 8.0).unwrap();
        for ni in n {
            assert!((ni - 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_foot_whose_spring_would_pull_lifts_off() {
        // CoM close to the edge between feet 0 and 3: a linear spring field would pull on the
        // far feet; the unilateral solution unloads one and still balances.
        let pts = [Vec2::new(1.0, 1.0), Vec2::new(-1.0, 1.0), Vec2::new(-1.0, -1.0), Vec2::new(1.0, -1.0)];
        let com = Vec2::new(0.9, 0.0);
        let n = spring_normal_forces(&pts, com, 1.0).unwrap();
        assert!(n.iter().all(|x| *x >= 0.0));
        let fz: f64 = n.iter().sum();
        let m: Vec2 = pts.iter().zip(&n).map(|(p, ni)| (p - com) * *ni).sum();
        assert!((fz - 1.0).abs() < 1e-9 && m.norm() < 1e-9, "{n:?}");
    }

    #[test]
    fn tipping_and_degenerate_feet_are_refused() {
        let tri = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0)];
        assert_eq!(spring_normal_forces(&tri, Vec2::new(0.6, 0.6), 1.0), Err(SupportError::Tips));
        let line = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(2.0, 0.0)];
        assert_eq!(spring_normal_forces(&line, Vec2::new(1.0, 0.0), 1.0), Err(SupportError::Degenerate));
        assert_eq!(spring_normal_forces(&tri[..2], Vec2::new(0.5, 0.0), 1.0), Err(SupportError::Degenerate));
    }
}
