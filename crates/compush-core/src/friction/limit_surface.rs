//! The payload's planar limit surface: the friction wrench for a body twist, and the twist for a wrench.
//!
//! Quasi-static sliding (Goyal, Ruina & Papadopoulos 1991): a payload sliding with body twist
//! `ξ = (v_x, v_y, ω)` (velocity of the CoM \[m/s\] and rate \[rad/s\], payload frame) dissipates
//! `D(ξ) = Σ μ_i·N_i·|v_i(ξ)|` (each contact point's Coulomb bound times its speed; the tiers
//! of `friction/body.rs` approximate this sum). By the principle of maximal dissipation the friction
//! wrench is `−∇D(ξ)`, so the wrench that must be *applied* to keep it sliding, the *load*
//! `w = (f_x, f_y, m_z)` (force \[N\] and moment about the CoM \[N·m\], payload frame), is `∇D(ξ)`;
//! the loads friction can resist form the convex limit surface's interior, and `D` is its
//! support function. Both maps here use loads, the convention of Zhou et al.'s data: the floor's
//! friction wrench is the load's negative.
//!
//! - [`LimitSurface::wrench`]: `ξ ↦ ∇D(ξ)`, a load on the surface (independent of `|ξ|`).
//! - [`LimitSurface::twist`]: a load `w` ↦ the direction in which it slides the payload (the
//!   surface's normal where the ray through `w` crosses it), and its load factor `g`, the
//!   gauge of `w` (`w/g` lies on the surface): `g < 1` sticks. Computed as the maximiser of
//!   `wᵀξ` subject to `D(ξ) ≤ 1` (the dual pair of the support function), solved as
//!   `min D(ξ)` on the plane `wᵀξ = 1`: `g = 1 / min D`.
//!
//! On point contacts (`grid`, `cubature`, feet) `D` has a kink wherever the instantaneous centre
//! of rotation is a contact point: a whole face of loads there turns the payload about that
//! point (the payload pivots on a foot), and `twist` returns that pivot exactly.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::body::{Body, Contact};
use crate::geometry::Vec2;
use crate::spec::SimError;

/// The limit surface of one body on the floor (one CoM, one μ distribution).
#[derive(Debug, Clone, PartialEq)]
pub struct LimitSurface {
    contact: Contact,
    /// Length \[m\] that makes moments and rates commensurate with forces and speeds in the solve
    /// (the friction measure's radius of gyration about the CoM).
    length: f64,
}

/// What [`LimitSurface::twist`] returns for one load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Body twist `(v_x, v_y, ω)` \[m/s, m/s, rad/s\], payload frame, CoM, scaled to unit
    /// dissipation `D(ξ) = 1` \[W\]: only its direction is physical in quasi-static sliding.
    pub twist: [f64; 3],
    /// Gauge of the load: `w / load_factor` lies on the limit surface. Below 1 the load is
    /// resisted by friction and the payload does not move.
    pub load_factor: f64,
    /// Whether friction resists the load (`load_factor < 1`).
    pub sticks: bool,
    /// Whether the motion is a pivot about a contact point (a kink of `D`).
    pub pivots: bool,
}

/// Newton iterations of the smooth solve on the plane `wᵀξ = 1`.
const MAX_NEWTON: usize = 80;

impl LimitSurface {
    /// The surface of `body`'s friction contact.
    pub fn new(body: &Body) -> LimitSurface {
        let length = match &body.contact {
            Contact::Grid { points, bounds, f_max, .. } => gyration_length(points, bounds, *f_max),
            Contact::Ellipsoid { f_max, m_max, .. } => m_max / f_max,
            Contact::Decoupled { f_max, m_spin } => m_spin / f_max,
        };
        LimitSurface { contact: body.contact.clone(), length: length.max(1e-9) }
    }

    /// Largest friction force `Σ μ_i·N_i` \[N\] (the surface's extent along pure force).
    pub fn max_force(&self) -> f64 {
        match &self.contact {
            Contact::Grid { f_max, .. } | Contact::Ellipsoid { f_max, .. } | Contact::Decoupled { f_max, .. } => *f_max,
        }
    }

    /// Largest friction moment about the CoM \[N·m\] (the surface's extent along pure moment):
    /// the load of a pure spin about the CoM.
    pub fn max_moment(&self) -> f64 {
        self.wrench([0.0, 0.0, 1.0])[2]
    }

    /// The friction measure's radius of gyration about the CoM \[m\] (for the grid-like tiers;
    /// `m/f` for the ellipsoid and decoupled ones): a natural length to compare moments with
    /// forces.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Dissipation rate `D(ξ)` \[W\] of the body twist `ξ` (the surface's support function).
    pub fn dissipation(&self, xi: [f64; 3]) -> f64 {
        let xi = Vector3::from(xi);
        match &self.contact {
            Contact::Ellipsoid { q, .. } => xi.dot(&(q * xi)).max(0.0).sqrt(),
            Contact::Decoupled { f_max, m_spin } => f_max * xi.x.hypot(xi.y) + m_spin * xi.z.abs(),
            Contact::Grid { points, bounds, .. } => grid_dissipation(points, bounds, &xi),
        }
    }

    /// The load on the surface that slides the payload with body twist `xi` \[m/s, m/s, rad/s\]
    /// (payload frame, CoM): `∇D(ξ)`, force \[N\] and moment about the CoM \[N·m\]. The friction
    /// wrench is its negative. Zero for a zero twist; where `D` has a kink (the twist pivots on a
    /// contact point, or `ω = 0` or `v = 0` on the decoupled tier) the loads form a set and the
    /// one returned gives that point (that degree of freedom) no share.
    pub fn wrench(&self, xi: [f64; 3]) -> [f64; 3] {
        let xi = Vector3::from(xi);
        let w = match &self.contact {
            Contact::Ellipsoid { q, .. } => {
                let qx = q * xi;
                let d = xi.dot(&qx).max(0.0).sqrt();
                if d > 0.0 {
                    qx / d
                } else {
                    Vector3::zeros()
                }
            }
            Contact::Decoupled { f_max, m_spin } => {
                let s = xi.x.hypot(xi.y);
                let (fx, fy) = if s > 0.0 { (f_max * xi.x / s, f_max * xi.y / s) } else { (0.0, 0.0) };
                let m = if xi.z != 0.0 { m_spin * xi.z.signum() } else { 0.0 };
                Vector3::new(fx, fy, m)
            }
            Contact::Grid { points, bounds, .. } => grid_derivatives(points, bounds, &xi, None).1,
        };
        [w.x, w.y, w.z]
    }

    /// The motion a load `w` (force \[N\], moment about the CoM \[N·m\], payload frame) produces, and
    /// its load factor; see [`Motion`]. A zero load sticks with a zero twist.
    pub fn twist(&self, w: [f64; 3]) -> Motion {
        let w = Vector3::from(w);
        if !(w.iter().all(|x| x.is_finite())) || w == Vector3::zeros() {
            return Motion { twist: [0.0; 3], load_factor: 0.0, sticks: true, pivots: false };
        }
        let (xi, pivots) = match &self.contact {
            Contact::Ellipsoid { q_inv, .. } => (q_inv * w, false),
            Contact::Decoupled { f_max, m_spin } => {
                // The cylinder |F| ≤ f, |m| ≤ m_spin: the ray leaves through the side (slides
                // without turning), the caps (spins in place), or their rim (both at once).
                let (a, b) = (w.x.hypot(w.y) / f_max, w.z.abs() / m_spin);
                let slide = Vector3::new(w.x, w.y, 0.0) / (f_max * w.x.hypot(w.y)).max(f64::MIN_POSITIVE);
                let spin = Vector3::new(0.0, 0.0, w.z.signum() / m_spin);
                if a > b {
                    (slide, false)
                } else if b > a {
                    (spin, false)
                } else {
                    (slide + spin, false)
                }
            }
            Contact::Grid { points, bounds, .. } => grid_twist(points, bounds, self.length, &w),
        };
        let d = self.dissipation([xi.x, xi.y, xi.z]);
        let wx = w.dot(&xi);
        let (twist, load_factor) = if d > 0.0 && wx > 0.0 { (xi / d, wx / d) } else { (Vector3::zeros(), 0.0) };
        Motion { twist: [twist.x, twist.y, twist.z], load_factor, sticks: load_factor < 1.0, pivots }
    }
}

/// The exponent `k` with `2^k ≤ max|v_i| < 2^(k+1)`, `None` for a zero or non-finite vector.
/// [`LimitSurface::wrench_of`], [`LimitSurface::dissipation_of`] and [`LimitSurface::twist_of`]
/// scale their input by `2^-k` (exact) before solving: squares of 1e±155 overflow or vanish,
/// and the solvers' tolerances are absolute, so without it the direction of a twist depended
/// on its magnitude (by 1e-6 between a load and 2^31 times it on the cubature tier).
fn scale_exponent(v: &[f64; 3]) -> Option<i32> {
    let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if !(m.is_finite() && m > 0.0) {
        return None;
    }
    Some(m.log2().floor() as i32)
}

/// `x · 2^k`, exact where the result is representable (two factors, each within range).
fn times_pow2(x: f64, k: i32) -> f64 {
    let half = k / 2;
    x * 2f64.powi(half) * 2f64.powi(k - half)
}

/// `f` over `rows`, refusing a non-finite entry (`what` names the array) and asking `interrupt`
/// before each row whether to stop: a grid-tier row takes up to half a second, so a long call
/// must stop on Ctrl-C ([`SimError::Interrupted`]).
fn map_rows<R>(
    rows: &[[f64; 3]],
    what: &'static str,
    interrupt: &mut dyn FnMut() -> bool,
    f: impl Fn([f64; 3]) -> R,
) -> Result<Vec<R>, SimError> {
    if let Some(bad) = rows.iter().flatten().find(|x| !x.is_finite()) {
        return Err(SimError::NonFinite { what, value: *bad });
    }
    let mut out = Vec::with_capacity(rows.len());
    for row in rows {
        if interrupt() {
            return Err(SimError::Interrupted);
        }
        out.push(f(*row));
    }
    Ok(out)
}

impl LimitSurface {
    /// [`LimitSurface::wrench_of`] over rows of twists: a non-finite entry is refused, and
    /// `interrupt` is asked before each row whether to stop ([`SimError::Interrupted`]).
    pub fn wrench_rows(
        &self,
        twists: &[[f64; 3]],
        interrupt: &mut dyn FnMut() -> bool,
    ) -> Result<Vec<[f64; 3]>, SimError> {
        map_rows(twists, "twists", interrupt, |xi| self.wrench_of(xi))
    }

    /// [`LimitSurface::dissipation_of`] over rows of twists, as [`LimitSurface::wrench_rows`].
    pub fn dissipation_rows(
        &self,
        twists: &[[f64; 3]],
        interrupt: &mut dyn FnMut() -> bool,
    ) -> Result<Vec<f64>, SimError> {
        map_rows(twists, "twists", interrupt, |xi| self.dissipation_of(xi))
    }

    /// [`LimitSurface::twist_of`] over rows of loads, as [`LimitSurface::wrench_rows`].
    pub fn twist_rows(
        &self,
        wrenches: &[[f64; 3]],
        interrupt: &mut dyn FnMut() -> bool,
    ) -> Result<Vec<Motion>, SimError> {
        map_rows(wrenches, "wrenches", interrupt, |w| self.twist_of(w))
    }

    /// [`LimitSurface::wrench`] for a twist of any finite magnitude: the load depends on the
    /// twist's direction only, so the twist is first scaled by an exact power of two to a
    /// largest component in [1, 2) (1e-200 and 1e-10 along x give the same load, bit for bit).
    pub fn wrench_of(&self, xi: [f64; 3]) -> [f64; 3] {
        match scale_exponent(&xi) {
            None => self.wrench(xi),
            Some(k) => self.wrench(xi.map(|x| times_pow2(x, -k))),
        }
    }

    /// [`LimitSurface::dissipation`] for a twist of any finite magnitude (it is homogeneous of
    /// degree one: computed on the scaled twist and scaled back).
    pub fn dissipation_of(&self, xi: [f64; 3]) -> f64 {
        match scale_exponent(&xi) {
            None => self.dissipation(xi),
            Some(k) => times_pow2(self.dissipation(xi.map(|x| times_pow2(x, -k))), k),
        }
    }

    /// [`LimitSurface::twist`] for a load of any finite magnitude: the twist's direction and
    /// the pivot do not depend on it, the load factor scales with it.
    pub fn twist_of(&self, w: [f64; 3]) -> Motion {
        match scale_exponent(&w) {
            None => self.twist(w),
            Some(k) => {
                let m = self.twist(w.map(|x| times_pow2(x, -k)));
                let load_factor = times_pow2(m.load_factor, k);
                Motion { load_factor, sticks: load_factor < 1.0, ..m }
            }
        }
    }
}

/// `argmin D(ξ)` on the plane `wᵀξ = 1` for point contacts (`length`: the scale of moments, see
/// [`LimitSurface::length`]): the best of every pivot (each
/// contact point as the centre of rotation) and of a damped Newton descent on the smooth
/// part started from the best pivot and from the ellipsoidal guess. `D` is convex, so the
/// minimum is either a smooth stationary point or a pivot.
fn grid_twist(points: &[Vec2], bounds: &[f64], length: f64, w: &Vector3<f64>) -> (Vector3<f64>, bool) {
    let l = length;
    // Scaled coordinates: ξ_s = (v_x, v_y, ω·l), w_s = (f_x, f_y, m/l); wᵀξ is unchanged.
    let ws = Vector3::new(w.x, w.y, w.z / l);
    let unscale = |z: Vector3<f64>| Vector3::new(z.x, z.y, z.z / l);
    let d_of = |xs: &Vector3<f64>| -> f64 { grid_dissipation(points, bounds, &unscale(*xs)) };
    let mut best: Option<(f64, Vector3<f64>, bool)> = None;
    let consider = |xs: Vector3<f64>, pivot: bool, best: &mut Option<(f64, Vector3<f64>, bool)>| {
        let d = d_of(&xs);
        if d.is_finite() && best.as_ref().is_none_or(|(bd, _, _)| d < *bd) {
            *best = Some((d, xs, pivot));
        }
    };
    for r in points {
        // Rotation about r: ξ = ω·(r_y, −r_x, 1), scaled (ω r_y, −ω r_x, ω l).
        let dir = Vector3::new(r.y, -r.x, l);
        let den = ws.dot(&dir);
        if den.abs() > 1e-12 * ws.norm() * dir.norm() {
            consider(dir / den, true, &mut best);
        }
    }
    // The best pivot is the minimiser exactly when a subgradient there is parallel to w:
    // ∇D_rest(ξ_j) + b_j·J_jᵀ s = λ·w for some |s| ≤ 1 (J_jᵀ s = (s_x, s_y, r_j × s)), a
    // 3×3 linear system in (s, λ). Then no descent is needed.
    if let Some((_, xs, true)) = &best {
        let xi = unscale(*xs);
        let at_rest = 1e-13 * (xi.x.abs() + xi.y.abs() + (xi.z * l).abs());
        if let Some(j) = points.iter().position(|r| contact_speed(&xi, r) <= at_rest) {
            let (_, g_rest, _) = grid_derivatives(points, bounds, &xi, Some(j));
            let r = points[j];
            let bj = bounds[j];
            let a = Matrix3::new(bj, 0.0, -w.x, 0.0, bj, -w.y, -r.y * bj, r.x * bj, -w.z);
            if let Some(sol) = a.lu().solve(&(-g_rest)) {
                if sol.x.hypot(sol.y) <= 1.0 + 1e-9 {
                    return (xi, true);
                }
            }
        }
    }
    // The plane wᵀξ = 1 as ξ = p + B·z with p the point nearest the origin, B orthonormal.
    let p = ws / ws.norm_squared();
    let n = ws.normalize();
    let seed = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let b1 = (seed - n * n.dot(&seed)).normalize();
    let b2 = n.cross(&b1);
    let to_plane = |xs: &Vector3<f64>| Vector2::new(b1.dot(&(xs - p)), b2.dot(&(xs - p)));
    let from_plane = |z: &Vector2<f64>| p + b1 * z.x + b2 * z.y;
    let mut starts = vec![Vector2::zeros()];
    if let Some((_, xs, _)) = &best {
        starts.push(to_plane(xs) * 0.999);
    }
    let f_scale: f64 = bounds.iter().sum();
    for z0 in starts {
        let mut z = z0;
        let mut f = d_of(&from_plane(&z));
        for _ in 0..MAX_NEWTON {
            let xs = from_plane(&z);
            let (_, g3, h3) = grid_derivatives(points, bounds, &unscale(xs), None);
            // Chain rule through the scaling ξ = S ξ_s, S = diag(1, 1, 1/l).
            let gs = Vector3::new(g3.x, g3.y, g3.z / l);
            let s = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / l));
            let hs = s * h3 * s;
            let g = Vector2::new(b1.dot(&gs), b2.dot(&gs));
            if g.norm() <= 1e-13 * f_scale {
                break;
            }
            let hb = Matrix2::new(b1.dot(&(hs * b1)), b1.dot(&(hs * b2)), b2.dot(&(hs * b1)), b2.dot(&(hs * b2)));
            let step = match (hb + Matrix2::identity() * (1e-14 * hb.trace().abs().max(1e-300))).try_inverse() {
                Some(inv) => -(inv * g),
                None => -g,
            };
            // Converged when the Newton decrement is below rounding of D.
            if -g.dot(&step) <= 1e-15 * f {
                break;
            }
            let mut t = 1.0;
            let mut moved = false;
            while t > 1e-10 {
                let trial = z + step * t;
                let ft = d_of(&from_plane(&trial));
                if ft < f {
                    z = trial;
                    f = ft;
                    moved = true;
                    break;
                }
                t *= 0.5;
            }
            if !moved || (step * t).norm() <= 1e-13 * (1.0 + z.norm()) {
                break;
            }
        }
        consider(from_plane(&z), false, &mut best);
    }
    match best {
        Some((_, xs, pivot)) => (unscale(xs), pivot),
        None => (Vector3::zeros(), false),
    }
}

/// Radius of gyration \[m\] of point contacts' friction bounds about the CoM.
fn gyration_length(points: &[Vec2], bounds: &[f64], f_max: f64) -> f64 {
    (points.iter().zip(bounds).map(|(r, b)| b * r.norm_squared()).sum::<f64>() / f_max).sqrt()
}

/// Load factor of the load `w` (force \[N\], moment about the CoM \[N·m\]) on point contacts:
/// `wᵀξ / D(ξ)` at the twist [`LimitSurface::twist`] finds, the largest such ratio to the
/// solver's accuracy (a lower bound on the gauge in any case). For the implicit step's stick
/// test where its cheap inner and outer bounds cannot decide.
pub(crate) fn grid_load_factor(points: &[Vec2], bounds: &[f64], f_max: f64, w: &Vector3<f64>) -> f64 {
    if !w.iter().all(|x| x.is_finite()) || *w == Vector3::zeros() {
        return 0.0;
    }
    let (xi, _) = grid_twist(points, bounds, gyration_length(points, bounds, f_max).max(1e-9), w);
    let d = grid_dissipation(points, bounds, &xi);
    let wx = w.dot(&xi);
    if d > 0.0 && wx > 0.0 {
        wx / d
    } else {
        0.0
    }
}

/// `|(x, y)|` by the plain square root: speeds here are far from overflow, and `hypot`'s care
/// costs several times more in these inner loops.
#[inline]
fn speed(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}

/// Speed of the contact point `r` (from the CoM) under the body twist `xi`: `|u + ω ẑ × r|`.
#[inline]
fn contact_speed(xi: &Vector3<f64>, r: &Vec2) -> f64 {
    speed(xi.x - xi.z * r.y, xi.y + xi.z * r.x)
}

/// `D(ξ) = Σ b_i·|v_i(ξ)|` for point contacts at `points` (from the CoM) with bounds `bounds`.
fn grid_dissipation(points: &[Vec2], bounds: &[f64], xi: &Vector3<f64>) -> f64 {
    points.iter().zip(bounds).map(|(r, b)| b * contact_speed(xi, r)).sum()
}

/// `D`, `∇D` and `∇²D` for point contacts at `points` (from the CoM) with bounds `bounds`, at
/// twist `xi`, without contact `skip` if given; a contact at rest contributes nothing to the
/// derivatives.
fn grid_derivatives(
    points: &[Vec2],
    bounds: &[f64],
    xi: &Vector3<f64>,
    skip: Option<usize>,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let mut d = 0.0;
    let mut g = Vector3::zeros();
    let mut h = Matrix3::zeros();
    for (i, (r, b)) in points.iter().zip(bounds).enumerate() {
        if Some(i) == skip {
            continue;
        }
        let (vx, vy) = (xi.x - xi.z * r.y, xi.y + xi.z * r.x);
        let s = speed(vx, vy);
        d += b * s;
        if s > 0.0 {
            let (nx, ny) = (vx / s, vy / s);
            g += Vector3::new(nx, ny, -r.y * nx + r.x * ny) * *b;
            let t = Vector3::new(-ny, nx, -r.y * (-ny) + r.x * nx);
            h += t * t.transpose() * (b / s);
        }
    }
    (d, g, h)
}
