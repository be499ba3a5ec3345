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
    let plane = LoadPlane::new(w, l);
    let ws = plane.ws;
    let unscale = |z: Vector3<f64>| plane.unscale(z);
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
    let mut starts = vec![Vector2::zeros()];
    if let Some((_, xs, _)) = &best {
        starts.push(plane.coordinates(xs) * 0.999);
    }
    for z0 in starts {
        let z = plane_descent(points, bounds, &plane, z0, |_, _| false);
        consider(plane.point(&z), false, &mut best);
    }
    match best {
        Some((_, xs, pivot)) => (unscale(xs), pivot),
        None => (Vector3::zeros(), false),
    }
}

/// The plane `w_sᵀξ_s = 1` on which [`grid_twist`] minimises `D`, in the scaled coordinates
/// `ξ_s = (v_x, v_y, ω·l)`, `w_s = (f_x, f_y, m/l)` (`wᵀξ` is unchanged), as `ξ_s = p + B·z`
/// with `p` its point nearest the origin and `B = (b₁, b₂)` orthonormal.
struct LoadPlane {
    /// The moments' length `l` \[m\].
    l: f64,
    /// The scaled load `w_s`.
    ws: Vector3<f64>,
    p: Vector3<f64>,
    b1: Vector3<f64>,
    b2: Vector3<f64>,
}

impl LoadPlane {
    fn new(w: &Vector3<f64>, l: f64) -> LoadPlane {
        let ws = Vector3::new(w.x, w.y, w.z / l);
        let p = ws / ws.norm_squared();
        let n = ws.normalize();
        let seed = if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        let b1 = (seed - n * n.dot(&seed)).normalize();
        let b2 = n.cross(&b1);
        LoadPlane { l, ws, p, b1, b2 }
    }

    /// The scaled twist at plane coordinates `z`.
    fn point(&self, z: &Vector2<f64>) -> Vector3<f64> {
        self.p + self.b1 * z.x + self.b2 * z.y
    }

    /// The plane coordinates of the scaled twist `xs` (projected onto the plane).
    fn coordinates(&self, xs: &Vector3<f64>) -> Vector2<f64> {
        Vector2::new(self.b1.dot(&(xs - self.p)), self.b2.dot(&(xs - self.p)))
    }

    /// The body twist of the scaled twist `xs`.
    fn unscale(&self, xs: Vector3<f64>) -> Vector3<f64> {
        Vector3::new(xs.x, xs.y, xs.z / self.l)
    }
}

/// Damped Newton on `D` restricted to `plane` from the coordinates `z0`, to the rounding of
/// `D`; returns the last iterate. `visit(ξ, D(ξ))` sees each iterate's body twist before its
/// step and ends the descent there by returning `true`.
fn plane_descent(
    points: &[Vec2],
    bounds: &[f64],
    plane: &LoadPlane,
    z0: Vector2<f64>,
    mut visit: impl FnMut(&Vector3<f64>, f64) -> bool,
) -> Vector2<f64> {
    let (l, b1, b2) = (plane.l, plane.b1, plane.b2);
    let d_of = |xs: &Vector3<f64>| -> f64 { grid_dissipation(points, bounds, &plane.unscale(*xs)) };
    let f_scale: f64 = bounds.iter().sum();
    let mut z = z0;
    let mut f = d_of(&plane.point(&z));
    for _ in 0..MAX_NEWTON {
        let xs = plane.point(&z);
        let xi = plane.unscale(xs);
        if visit(&xi, f) {
            break;
        }
        let (_, g3, h3) = grid_derivatives(points, bounds, &xi, None);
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
            let ft = d_of(&plane.point(&trial));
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
    z
}

/// Whether the load `w` lies strictly inside `1 − margin` times the limit set of point
/// contacts, shown by a dual certificate; `false` means not shown, never that it slides.
///
/// The limit set is `{Σ b_i J_iᵀ s_i : |s_i| ≤ 1}` (`J_iᵀ s = (s_x, s_y, r_i × s)`), so unit
/// vectors `s_i` whose wrench is `c·w` with `max |s_i| = κ` show that `w` lies in `κ/c` times
/// it: a load factor of at most `κ/c`. At an iterate `ξ` of the descent [`grid_twist`] runs
/// from the plane's origin, the contact directions `n_i = v_i/|v_i|` (zero at rest) have the
/// wrench `∇D(ξ)`, which at the minimiser is `D(ξ)·w` (Euler's relation on the plane
/// `wᵀξ = 1`); off it, the least correction `δ_i = J_i γ` with `G γ = D(ξ)·w − ∇D(ξ)`,
/// `G = Σ b_i J_iᵀ J_i`, makes the wrench exactly `D(ξ)·w`, and `κ = max |n_i + δ_i|`. The
/// certificate holds once `κ/D(ξ) < (1 − margin)(1 − 10⁻¹²)`; the last factor covers the
/// rounding of these sums (~1e-15 of the load), so whenever it holds the load factor that
/// [`grid_load_factor`] computes (a lower bound on the true one) is below `1 − margin` too: the
/// stick test's decision is the same, found in a few Newton steps from one start instead of
/// every pivot and two full descents. Near breakaway (or sliding) it fails, and the caller asks
/// [`grid_load_factor`].
pub(crate) fn grid_load_inside(points: &[Vec2], bounds: &[f64], f_max: f64, w: &Vector3<f64>, margin: f64) -> bool {
    if !w.iter().all(|x| x.is_finite()) || *w == Vector3::zeros() {
        return false;
    }
    let (mut b, mut bx, mut by, mut br2) = (0.0, 0.0, 0.0, 0.0);
    for (r, bi) in points.iter().zip(bounds) {
        (b, bx, by, br2) = (b + bi, bx + bi * r.x, by + bi * r.y, br2 + bi * r.norm_squared());
    }
    // G = Σ b_i J_iᵀ J_i, J_i = [[1, 0, −r_y], [0, 1, r_x]].
    let Some(g) = Matrix3::new(b, 0.0, -by, 0.0, b, bx, -by, bx, br2).cholesky() else {
        return false;
    };
    let limit = (1.0 - margin) * (1.0 - 1e-12);
    let plane = LoadPlane::new(w, gyration_length(points, bounds, f_max).max(1e-9));
    let mut shown = false;
    // The contact directions of the current iterate, kept for the correction's second pass.
    let mut directions: Vec<Vector2<f64>> = Vec::with_capacity(points.len());
    plane_descent(points, bounds, &plane, Vector2::zeros(), |xi, d| {
        directions.clear();
        directions.extend(points.iter().map(|r| {
            let (vx, vy) = (xi.x - xi.z * r.y, xi.y + xi.z * r.x);
            let s = speed(vx, vy);
            if s > 0.0 {
                Vector2::new(vx / s, vy / s)
            } else {
                Vector2::zeros()
            }
        }));
        let wrench: Vector3<f64> = points
            .iter()
            .zip(bounds)
            .zip(&directions)
            .map(|((r, bi), n)| Vector3::new(n.x, n.y, r.x * n.y - r.y * n.x) * *bi)
            .sum();
        let gamma = g.solve(&(w * d - wrench));
        let kappa2 = points.iter().zip(&directions).fold(0.0f64, |k, (r, n)| {
            let s = n + Vector2::new(gamma.x - gamma.z * r.y, gamma.y + gamma.z * r.x);
            k.max(s.norm_squared())
        });
        shown = d > 0.0 && kappa2 < (limit * d) * (limit * d);
        shown
    });
    shown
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// 28 point supports on the study's 86 mm disk (centre, rings of 6, 9 and 12), CoM off
    /// centre, bounds in proportion to the annuli they stand for (μ·m·g = 0.2 N in all).
    fn disk() -> (Vec<Vec2>, Vec<f64>) {
        let com = Vec2::new(0.02268, -0.01512);
        let mut points = vec![-com];
        let mut areas = vec![0.015f64.powi(2)];
        for (count, r, inner, outer) in
            [(6, 0.030, 0.015, 0.0425), (9, 0.055, 0.0425, 0.0665), (12, 0.078, 0.0665, 0.086)]
        {
            for k in 0..count {
                let angle = std::f64::consts::TAU * (k as f64 + 0.5 * (count % 2) as f64) / count as f64;
                points.push(Vec2::new(r * angle.cos(), r * angle.sin()) - com);
                areas.push((outer * outer - inner * inner) / count as f64);
            }
        }
        let total: f64 = areas.iter().sum();
        (points, areas.iter().map(|a| 0.2 * a / total).collect())
    }

    /// The certificate may only ever say "inside" where the full load factor is below
    /// `1 − margin` (else the stick test's decisions, and every trajectory, would change), and
    /// it must say so for most loads clearly inside (else it saves nothing): loads on the
    /// surface (the gradient of D at a random twist, some of them pivoting about a support, on
    /// a face of the surface) scaled by 0.5–1.1.
    #[test]
    fn the_dual_certificate_shows_only_loads_the_load_factor_puts_inside() {
        let (points, bounds) = disk();
        let f_max: f64 = bounds.iter().sum();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (mut inside, mut shown, mut shown_inside, mut outside_shown) = (0, 0, 0, 0);
        for case in 0..3000 {
            let xi = if case % 3 == 0 {
                let r = points[rng.random_range(0..points.len())];
                Vector3::new(r.y, -r.x, 1.0) * rng.random_range(-1.0..1.0)
            } else {
                Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-30.0..30.0))
            };
            let (_, on_surface, _) = grid_derivatives(&points, &bounds, &xi, None);
            let scale: f64 = rng.random_range(0.5..1.1);
            let w = on_surface * scale;
            let certified = grid_load_inside(&points, &bounds, f_max, &w, 1e-9);
            let factor = grid_load_factor(&points, &bounds, f_max, &w);
            if certified {
                assert!(factor < 1.0 - 1e-9, "certified {w:?} with load factor {factor}");
                shown += 1;
            }
            if factor < 0.98 {
                inside += 1;
                shown_inside += usize::from(certified);
            }
            if factor >= 1.0 && certified {
                outside_shown += 1;
            }
        }
        assert!(shown > 0);
        assert_eq!(outside_shown, 0);
        assert!(shown_inside as f64 >= 0.9 * inside as f64, "certified {shown_inside} of {inside} loads inside by 2 %");
    }
}
