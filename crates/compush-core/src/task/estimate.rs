//! How sure a CoM estimate is: each accepted line's offset from the CoM, and the covariance and 95 % region of the lines' intersection.
//!
//! A line of action the stop rule accepts is not the zero-rotation line itself but one that
//! turns the payload slowly enough: over the stop window of `T = task.t_check` seconds the
//! measured yaw ranged less than `θ_min`, so the payload turned at `|ω| < θ_min / T`. Three
//! things put the accepted line off the CoM, each a perpendicular offset at the CoM:
//!
//! 1. **The acceptance band.** Pushed with a small moment arm `m` about the centre of
//!    friction, a payload sliding at speed `v` along the push turns at `ω = v·m / I∥`, where
//!    `I∥ = Σ bᵢ ((rᵢ − c)·d)² / Σ bᵢ` is the friction measure's second moment along the push
//!    direction `d` about the centre of friction `c` (the exact limit surface's curvature at
//!    pure translation: a turn `ω` slips each support `rᵢ` sideways by `ω·(rᵢ − c)·d`, whose
//!    friction moment `μ·n·(ω/v)·((rᵢ − c)·d)²` balances the push's `f·m`; Goyal, Ruina &
//!    Papadopoulos 1991 give the limit surface, and for a uniform disk of radius R this is the
//!    grid tier's slope `ω/(v·m) → 4/R²`). The stop rule therefore accepts any arm with
//!    `|m| < θ_min·I∥ / (T·v)`, `v` being the payload's measured mean speed over the hold.
//!    An agent's accepted arm is taken as uniform in that band: standard deviation `band/√3`.
//!    The ellipsoid tier's limit surface has `I∥ = (m_max/f_max)²`; the decoupled tier does
//!    not turn at all while `|m| < m_spin/f_max`, which is then the band.
//! 2. **The heading tolerance.** The window holds the heading within `heading_tol` of the
//!    recorded one; at distance `r` from the attachment point that tilts the line by up to
//!    `r·heading_tol`, uniform: standard deviation `r·heading_tol/√3`.
//! 3. **The floor's μ map** (`floor.mu_map`, σ = amplitude, ℓ = correlation length). Under
//!    `μ = μ̄·exp(σg − σ²/2)` the centre of friction moves off the CoM by
//!    `δ ≈ σ·Σ bⱼ gⱼ (rⱼ − c) / Σ bⱼ` (first order in σ), whose component along the line's
//!    normal `n` has variance `σ²·Σⱼ Σₖ bⱼ bₖ (rⱼ−c)·n (rₖ−c)·n exp(−|rⱼ−rₖ|²/(2ℓ²)) / (Σ b)²`
//!    over the floor's draws (the field's correlation, `friction/floor_map.rs`).
//!
//! The three are independent and add in quadrature. The estimate is the unweighted
//! least-squares intersection `x̂ = A⁻¹ Σ Pᵢ pᵢ` with `A = Σ nᵢnᵢᵀ` (task::intersect_lines), so a
//! perpendicular offset `eᵢ` of line i moves it by `A⁻¹ nᵢ eᵢ`, and its covariance is
//! `A⁻¹ (Σ sᵢ² nᵢnᵢᵀ) A⁻¹`. The 95 % region is the ellipse where `(x − x̂)ᵀ Σ⁻¹ (x − x̂) ≤ χ²₂(0.95)`.
//!
//! What the region does not cover, by design: a μ field over the payload's own underside
//! (`floor.mu_field`) moves the centre of friction off the CoM by a fixed amount an agent
//! pushing from the edge cannot tell from the CoM; wheel slip and sensing noise during the
//! window are not modelled (noise only widens the measured yaw range, so it makes the rule
//! stricter). The evaluator's coverage tells how true the region is on each track.

use nalgebra::Matrix2;

use crate::friction::body::Contact;
use crate::geometry::{Cell, Vec2};

/// χ²₂ quantile at 0.95, `−2·ln 0.05`: the 95 % region is `(x − x̂)ᵀ Σ⁻¹ (x − x̂) ≤ REGION_CHI2_95`.
pub const REGION_CHI2_95: f64 = 5.991_464_547_107_979;

/// Slowest measured hold speed for which a band is stated \[m/s\]: 1 µm/s. A payload that did
/// not move (a push below breakaway) does not turn at any heading, so its line says nothing.
const MIN_SPEED: f64 = 1e-6;

/// The stop rule and floor quantities a line's uncertainty depends on.
#[derive(Debug, Clone, Copy)]
pub struct Tolerances {
    /// `task.theta_min` \[rad\].
    pub theta_min: f64,
    /// The stop window's length, `task.t_check` \[s\].
    pub window: f64,
    /// `task.heading_tol` \[rad\].
    pub heading_tol: f64,
    /// `floor.mu_map`'s `(amplitude, correlation_length)` \[1, m\], when the map is on.
    pub mu_map: Option<(f64, f64)>,
}

/// One accepted line as the uncertainty sees it (payload frame, from the centroid).
#[derive(Debug, Clone, Copy)]
pub struct LineSample {
    /// Attachment point \[m\].
    pub point: Vec2,
    /// Unit direction of the push.
    pub direction: Vec2,
    /// Measured mean speed of the payload over the final hold \[m/s\].
    pub speed: f64,
}

/// Half-width of the band of moment arms the stop rule accepts on `line` \[m\] (item 1 of the
/// module doc); `None` when the payload did not move.
fn arm_band(contact: &Contact, t: &Tolerances, line: &LineSample) -> Option<f64> {
    let rate_band = t.theta_min / t.window;
    let per_speed =
        |i_par: f64| (line.speed.is_finite() && line.speed > MIN_SPEED).then(|| rate_band * i_par / line.speed);
    match contact {
        Contact::Grid { points, bounds, f_max, cof, .. } => {
            let d = line.direction;
            let i_par = points.iter().zip(bounds).map(|(r, b)| b * (r - cof).dot(&d).powi(2)).sum::<f64>() / f_max;
            per_speed(i_par)
        }
        Contact::Ellipsoid { f_max, m_max, .. } => per_speed((m_max / f_max).powi(2)),
        Contact::Decoupled { f_max, m_spin } => Some(m_spin / f_max),
    }
}

/// Standard deviation of the centre of friction's offset along `normal` over the floor's μ-map
/// draws \[m\] (item 3 of the module doc), for a friction measure of points and weights.
fn floor_offset_sd(measure: &[(Vec2, f64)], normal: Vec2, amplitude: f64, correlation_length: f64) -> f64 {
    let total: f64 = measure.iter().map(|(_, w)| w).sum();
    if total <= 0.0 || amplitude == 0.0 {
        return 0.0;
    }
    let c = measure.iter().map(|(r, w)| r * *w).sum::<Vec2>() / total;
    let along: Vec<f64> = measure.iter().map(|(r, w)| w * (r - c).dot(&normal)).collect();
    let inv_two_l2 = 0.5 / (correlation_length * correlation_length);
    let mut s = 0.0;
    for (j, (rj, _)) in measure.iter().enumerate() {
        for (k, (rk, _)) in measure.iter().enumerate() {
            s += along[j] * along[k] * (-(rj - rk).norm_squared() * inv_two_l2).exp();
        }
    }
    amplitude * s.max(0.0).sqrt() / total
}

/// The friction measure the floor term integrates: the grid and cubature tiers' supports; for
/// the other tiers, which keep only totals, the integration cells weighted by area (a uniform
/// pressure, which the floor term needs only to first order).
fn friction_measure(contact: &Contact, cells: &[Cell]) -> Vec<(Vec2, f64)> {
    match contact {
        Contact::Grid { points, bounds, .. } => points.iter().copied().zip(bounds.iter().copied()).collect(),
        _ => cells.iter().map(|c| (c.center, c.area)).collect(),
    }
}

/// Standard deviation of each line's perpendicular offset from the CoM \[m\] (the module doc's
/// three terms in quadrature), for an estimate `estimate`; `None` for a line whose payload did
/// not move.
pub fn line_offset_sds(
    contact: &Contact,
    cells: &[Cell],
    t: &Tolerances,
    lines: &[LineSample],
    estimate: Vec2,
) -> Vec<Option<f64>> {
    let measure = t.mu_map.map(|_| friction_measure(contact, cells));
    lines
        .iter()
        .map(|line| {
            let band = arm_band(contact, t, line)?;
            let normal = Vec2::new(-line.direction.y, line.direction.x);
            let reach = (estimate - line.point).norm();
            let heading = reach * t.heading_tol;
            let floor = match (t.mu_map, &measure) {
                (Some((amplitude, length)), Some(m)) => floor_offset_sd(m, normal, amplitude, length),
                _ => 0.0,
            };
            Some(((band * band + heading * heading) / 3.0 + floor * floor).sqrt())
        })
        .collect()
}

/// Covariance of the unweighted least-squares intersection of `lines` (unit directions) whose
/// perpendicular offsets have standard deviations `sds` \[m²\]: `A⁻¹ (Σ sᵢ² nᵢnᵢᵀ) A⁻¹`.
/// `None` when a line has no stated uncertainty or the lines are parallel.
pub fn intersection_covariance(directions: &[Vec2], sds: &[Option<f64>]) -> Option<Matrix2<f64>> {
    let (mut a, mut m) = (Matrix2::zeros(), Matrix2::zeros());
    for (d, s) in directions.iter().zip(sds) {
        let n = Vec2::new(-d.y, d.x) / d.norm();
        let nn = n * n.transpose();
        a += nn;
        m += nn * s.as_ref()?.powi(2);
    }
    let inv = a.try_inverse()?;
    let cov = inv * m * inv;
    // Symmetric by construction; the mean of the off-diagonals removes rounding's asymmetry.
    let off = 0.5 * (cov[(0, 1)] + cov[(1, 0)]);
    Some(Matrix2::new(cov[(0, 0)], off, off, cov[(1, 1)]))
}

/// Whether `point` lies in the 95 % region about `center` of covariance `cov`; `None` when the
/// covariance is singular.
pub fn in_region(center: Vec2, cov: &Matrix2<f64>, point: Vec2) -> Option<bool> {
    let e = point - center;
    let inv = cov.try_inverse()?;
    let q = (e.transpose() * inv * e)[(0, 0)];
    q.is_finite().then_some(q <= REGION_CHI2_95)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(radius: f64, n: usize) -> Contact {
        let points = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                Vec2::new(radius * a.cos(), radius * a.sin())
            })
            .collect();
        Contact::grid(points, vec![1.0; n])
    }

    #[test]
    fn band_is_theta_over_window_times_second_moment_over_speed() {
        // A ring of radius R has I∥ = R²/2 along any direction.
        let t = Tolerances { theta_min: 0.05, window: 3.0, heading_tol: 0.0, mu_map: None };
        let line = LineSample { point: Vec2::new(-0.1, 0.0), direction: Vec2::new(1.0, 0.0), speed: 0.01 };
        let band = arm_band(&ring(0.1, 64), &t, &line).unwrap();
        let expected = 0.05 / 3.0 * (0.1f64.powi(2) / 2.0) / 0.01;
        assert!((band - expected).abs() < 1e-12 * expected, "{band} vs {expected}");
        // Twice the speed halves the band; a payload at rest has none.
        let fast = LineSample { speed: 0.02, ..line };
        assert!((arm_band(&ring(0.1, 64), &t, &fast).unwrap() - expected / 2.0).abs() < 1e-12);
        assert!(arm_band(&ring(0.1, 64), &t, &LineSample { speed: 0.0, ..line }).is_none());
    }

    #[test]
    fn two_perpendicular_lines_have_their_own_variances_on_their_normals() {
        let dirs = [Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0)];
        let cov = intersection_covariance(&dirs, &[Some(0.002), Some(0.001)]).unwrap();
        // Line along x is uncertain across it, in y; the line along y, in x.
        assert!((cov[(1, 1)] - 4e-6).abs() < 1e-18 && (cov[(0, 0)] - 1e-6).abs() < 1e-18);
        assert!(cov[(0, 1)].abs() < 1e-18);
        assert!(intersection_covariance(&dirs, &[Some(0.002), None]).is_none());
        assert!(intersection_covariance(&[dirs[0], dirs[0]], &[Some(1.0), Some(1.0)]).is_none());
    }

    #[test]
    fn region_holds_points_within_the_chi_square_radius() {
        let cov = Matrix2::new(1e-6, 0.0, 0.0, 4e-6);
        let c = Vec2::zeros();
        let r = REGION_CHI2_95.sqrt();
        assert_eq!(in_region(c, &cov, Vec2::new(0.99 * r * 1e-3, 0.0)), Some(true));
        assert_eq!(in_region(c, &cov, Vec2::new(1.01 * r * 1e-3, 0.0)), Some(false));
        assert_eq!(in_region(c, &cov, Vec2::new(0.0, 0.99 * r * 2e-3)), Some(true));
    }

    #[test]
    fn floor_term_grows_with_amplitude_and_vanishes_without_a_map() {
        let m: Vec<(Vec2, f64)> = (0..16)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / 16.0;
                (Vec2::new(0.08 * a.cos(), 0.08 * a.sin()), 1.0)
            })
            .collect();
        let n = Vec2::new(0.0, 1.0);
        assert_eq!(floor_offset_sd(&m, n, 0.0, 0.1), 0.0);
        let a = floor_offset_sd(&m, n, 0.2, 0.1);
        let b = floor_offset_sd(&m, n, 0.4, 0.1);
        assert!(a > 0.0 && (b - 2.0 * a).abs() < 1e-12);
        // A field much longer than the payload hardly varies under it: the offset shrinks as R/ℓ.
        assert!(floor_offset_sd(&m, n, 0.2, 100.0) < 0.01 * a);
    }
}
