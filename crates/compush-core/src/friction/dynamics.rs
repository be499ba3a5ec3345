//! One physics step of the payload: implicit (maximal-dissipation) Coulomb friction with exact stick.
//!
//! Each step solves, in the payload's body frame, the convex problem in the CoM twist
//! `ξ = (u_x, u_y, ω)`
//!
//! ```text
//!   ξ⁺ = argmin ½ (ξ − ξ₀)ᵀ M (ξ − ξ₀) + h·D(ξ) + h·P(ξ)
//! ```
//!
//! with `M = diag(m, m, I)`, `D` the frictional dissipation (the support function of the limit
//! surface; Goyal, Ruina & Papadopoulos 1991) and `P` the pusher's potential. Its optimality
//! condition is backward-Euler momentum balance with the friction wrench chosen by the principle
//! of maximal dissipation (Moreau's proximal formulation, as in Anitescu & Potra 1997). Because
//! `D` has a kink at `ξ = 0`, the minimiser is *exactly* zero whenever the applied impulse lies
//! inside the limit surface: a sub-breakaway push does not creep, and a free payload stops in
//! finite time. The step never adds kinetic energy without a pusher (the proximal step is
//! non-expansive in the `M` norm), which the energy test checks.
//!
//! The pusher's regulated force `clamp(k·(v* − aᵀξ), −F, F)` enters as the Huber potential
//! whose gradient it is, so the regulator is integrated implicitly too and is stable for any gain.
//!
//! Positions use the trapezoidal rule, `x⁺ = x + h·(v + v⁺)/2`, which makes the sliding
//! distance of a constant deceleration exact.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use wide::f64x2;

use super::avx::OrderedKernel;
use super::body::{Body, Contact, GridSolver};
use crate::geometry::Vec2;

/// Kinematic state of the payload, world frame, of its centre of mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PayloadState {
    /// CoM position \[m\].
    pub position: Vec2,
    /// Yaw of the payload frame, unwrapped \[rad\].
    pub yaw: f64,
    /// CoM velocity \[m/s\].
    pub velocity: Vec2,
    /// Angular velocity \[rad/s\].
    pub omega: f64,
}

impl PayloadState {
    /// A payload at rest at `position` with `yaw`.
    pub fn at_rest(position: Vec2, yaw: f64) -> Self {
        PayloadState { position, yaw, velocity: Vec2::zeros(), omega: 0.0 }
    }

    /// Whether the payload is exactly at rest (the solver returns exact zeros when it sticks).
    pub fn is_at_rest(&self) -> bool {
        self.velocity == Vec2::zeros() && self.omega == 0.0
    }

    /// Whether every component is a finite number.
    pub fn is_finite(&self) -> bool {
        [self.position.x, self.position.y, self.yaw, self.velocity.x, self.velocity.y, self.omega]
            .iter()
            .all(|x| x.is_finite())
    }

    /// Kinetic energy \[J\] for mass `m` \[kg\] and inertia `i` \[kg·m²\].
    pub fn kinetic_energy(&self, m: f64, i: f64) -> f64 {
        0.5 * (m * self.velocity.norm_squared() + i * self.omega * self.omega)
    }
}

/// What the robot does at its attachment point during one step, in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Push {
    /// No contact force.
    None,
    /// Speed regulator along `direction`: force `clamp(gain · (speed − v·direction), −max_force, max_force)`.
    Regulated {
        /// Attachment point relative to the CoM \[m\].
        point: Vec2,
        /// Unit push direction.
        direction: Vec2,
        /// Target speed of the point along `direction` \[m/s\].
        speed: f64,
        /// Regulator gain \[N/(m/s)\].
        gain: f64,
        /// Saturation \[N\].
        max_force: f64,
    },
    /// A constant force `force` \[N\] along `direction` (negative pulls).
    Constant {
        /// Attachment point relative to the CoM \[m\].
        point: Vec2,
        /// Unit direction.
        direction: Vec2,
        /// Force \[N\].
        force: f64,
    },
}

/// Row mapping the CoM twist to the velocity of `point` along `direction`; also the wrench of
/// a unit force along `direction` at `point`: `(d, p × d)`.
fn push_row(point: Vec2, direction: Vec2) -> Vector3<f64> {
    Vector3::new(direction.x, direction.y, point.x * direction.y - point.y * direction.x)
}

/// Most Newton iterations per step. Warm-started from the current twist, steady pushing
/// converges in two or three; approaching a stop on the grid tier can take more.
const MAX_NEWTON: usize = 50;

/// Newton stops when its step (or a damped step) is below this fraction of the twist (mass
/// norm). Below it the objective's change is under the rounding of its value, so the line
/// search could not tell progress anyway.
const STEP_TOLERANCE: f64 = 1e-10;

/// Newton also stops when its step moves every point of the payload by less than this speed
/// \[m/s\] (mass norm). Without an absolute floor, iterates that approach a minimiser at rest
/// (the kink of the dissipation at ξ = 0, near breakaway where `sticks()` cannot decide)
/// shrink linearly and never meet the relative test, so every such step ran the iteration
/// cap, each iteration halving its line search some 80 times. 1e-16 m/s moves the payload
/// 1e-18 m in a 10 ms step; set so low that no trajectory of a published preset changes.
const REST_SPEED: f64 = 1e-16;

struct Problem<'a> {
    m: Vector3<f64>,
    xi0: Vector3<f64>,
    h: f64,
    contact: &'a Contact,
    push: PushTerm,
    /// Speed ε of the smoothed dissipation `Σ b·sqrt(|v|² + ε²)` (0: the exact, kinked one);
    /// only the fallback solver uses it.
    smoothing: f64,
}

#[derive(Clone, Copy)]
enum PushTerm {
    None,
    Huber { a: Vector3<f64>, speed: f64, gain: f64, max_force: f64 },
    Linear { a: Vector3<f64>, force: f64 },
}

impl PushTerm {
    /// Potential, its gradient (minus the pusher's wrench), and curvature.
    fn eval(&self, xi: &Vector3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
        match *self {
            PushTerm::None => (0.0, Vector3::zeros(), Matrix3::zeros()),
            PushTerm::Linear { a, force } => (-force * a.dot(xi), -force * a, Matrix3::zeros()),
            PushTerm::Huber { a, speed, gain, max_force } => {
                let e = a.dot(xi) - speed;
                if gain * e.abs() <= max_force {
                    (0.5 * gain * e * e, a * (gain * e), a * a.transpose() * gain)
                } else {
                    (
                        max_force * e.abs() - 0.5 * max_force * max_force / gain,
                        a * (max_force * e.signum()),
                        Matrix3::zeros(),
                    )
                }
            }
        }
    }

    fn value(&self, xi: &Vector3<f64>) -> f64 {
        match *self {
            PushTerm::None => 0.0,
            PushTerm::Linear { a, force } => -force * a.dot(xi),
            PushTerm::Huber { a, speed, gain, max_force } => {
                let e = a.dot(xi) - speed;
                if gain * e.abs() <= max_force {
                    0.5 * gain * e * e
                } else {
                    max_force * e.abs() - 0.5 * max_force * max_force / gain
                }
            }
        }
    }

    /// The pusher's wrench on the payload at `ξ = 0`.
    fn wrench_at_rest(&self) -> Vector3<f64> {
        match *self {
            PushTerm::None => Vector3::zeros(),
            PushTerm::Linear { a, force } => a * force,
            PushTerm::Huber { a, speed, gain, max_force } => a * (gain * speed).max(-max_force).min(max_force),
        }
    }
}

/// Speed of a support element at `r` under the twist: `|u + ω ẑ × r|`.
#[inline]
fn element_speed(xi: &Vector3<f64>, r: &Vec2) -> (f64, f64, f64) {
    let vx = xi.x - xi.z * r.y;
    let vy = xi.y + xi.z * r.x;
    // sqrt of the sum of squares, not hypot: speeds here are far from overflow, and hypot's
    // care costs several times more in this innermost loop.
    (vx, vy, (vx * vx + vy * vy).sqrt())
}

/// Support elements per SIMD pass of the grid kernels: two, one SSE2 register of f64 on the
/// default x86-64 target (four, in two registers each, spilled and cost more instructions). The
/// fast tiers' pass takes four per AVX2 register where the CPU has it (`friction/avx.rs`), adding
/// each register's halves into these two-lane sums, so the bits stay the same.
const LANES: usize = 2;

/// [`LANES`] elements' values.
type Lanes = f64x2;

/// Calls `f(r_x, r_y, b, len)` on the support elements [`LANES`] at a time, in element order;
/// `len` is how many lanes hold an element (fewer in the last pass only). Lanes past the end
/// hold an element at the origin with a zero bound, which the callers never sum.
#[inline]
fn for_element_lanes(points: &[Vec2], bounds: &[f64], mut f: impl FnMut(Lanes, Lanes, Lanes, usize)) {
    let n = points.len().min(bounds.len());
    let (points, bounds) = (&points[..n], &bounds[..n]);
    for (chunk, chunk_bounds) in points.chunks_exact(LANES).zip(bounds.chunks_exact(LANES)) {
        let rx = Lanes::new(std::array::from_fn(|l| chunk[l].x));
        let ry = Lanes::new(std::array::from_fn(|l| chunk[l].y));
        let b = Lanes::new(std::array::from_fn(|l| chunk_bounds[l]));
        f(rx, ry, b, LANES);
    }
    let tail = n % LANES;
    if tail > 0 {
        let (mut rx, mut ry, mut b) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for (l, (r, bound)) in points[n - tail..].iter().zip(&bounds[n - tail..]).enumerate() {
            (rx[l], ry[l], b[l]) = (r.x, r.y, *bound);
        }
        f(Lanes::new(rx), Lanes::new(ry), Lanes::new(b), tail);
    }
}

/// [`element_speed`] of [`LANES`] elements at once. Each lane runs the scalar form's IEEE
/// operations in the same order (`wide` maps them to packed mul, add, sub, sqrt, which round
/// exactly as the scalar instructions do, and Rust contracts nothing to FMA), so every lane is
/// bit for bit the scalar value.
#[inline]
fn element_speed_lanes(xi: &Vector3<f64>, rx: Lanes, ry: Lanes) -> (Lanes, Lanes, Lanes) {
    let (ux, uy, omega) = (Lanes::splat(xi.x), Lanes::splat(xi.y), Lanes::splat(xi.z));
    let vx = ux - omega * ry;
    let vy = uy + omega * rx;
    (vx, vy, (vx * vx + vy * vy).sqrt())
}

/// Adds the first `len` lanes of each of `terms` to its sum, lane 0 first: element order, the
/// order of the scalar loops over the elements that the exact solver's lane kernels replaced.
#[inline(always)]
fn add_lanes_in_order<const K: usize>(sums: &mut [f64; K], terms: [Lanes; K], len: usize) {
    for (sum, term) in sums.iter_mut().zip(terms) {
        for lane in &term.to_array()[..len] {
            *sum += lane;
        }
    }
}

/// The exact grid tier's per-element terms of [`Problem::eval_grid_exact`] for [`LANES`]
/// elements, in its sums' order: the dissipation `b·s`, the gradient `b·n` (n = v/s) with its
/// moment, and the Hessian's upper triangle `k·t·tᵀ` (t = ẑ × n through J, k = b / max(s,
/// floor)) as h00, h01, h02, h11, h12, h22.
///
/// Each term with the scalar form's operations and grouping (x/s a division, `k * t * t` as
/// `(k·t)·t`), so each lane is bit for bit the scalar term. An element at rest (s = 0, or NaN)
/// contributed nothing but its `b·s` to the scalar sums (`if s > 0.0`); here its gradient and
/// Hessian terms are masked to +0.0 instead, which leaves each sum's bits unchanged: these sums
/// start at +0.0 and so are never -0.0 (under round-to-nearest a sum is -0.0 only when both
/// addends are), and `x + (+0.0)` is `x` for every other `x`, NaN and infinities included.
#[inline]
fn exact_terms(xi: &Vector3<f64>, floor: Lanes, rx: Lanes, ry: Lanes, b: Lanes) -> [Lanes; 10] {
    let (vx, vy, s) = element_speed_lanes(xi, rx, ry);
    let moving = s.simd_gt(Lanes::ZERO);
    let (nx, ny) = (vx / s, vy / s);
    let minus_ry = -ry;
    let (tx, ty) = (-ny, nx);
    let t2 = minus_ry * tx + rx * ty;
    // `fast_max` is `floor < s ? s : floor`, which is `f64::max` here: `floor` is positive
    // and never NaN (a NaN `s` gives `floor` either way).
    let k = b / s.fast_max(floor);
    // While sliding every element moves, the mask is all ones and the `and` a no-op.
    let all_moving = moving.all();
    let masked = |term: Lanes| if all_moving { term } else { term & moving };
    [
        b * s,
        masked(b * nx),
        masked(b * ny),
        masked(b * (minus_ry * nx + rx * ny)),
        masked(k * tx * tx),
        masked(k * tx * ty),
        masked(k * tx * t2),
        masked(k * ty * ty),
        masked(k * ty * t2),
        masked(k * t2 * t2),
    ]
}

/// The smoothed grid problem's per-element terms of [`Problem::derivatives`] for [`LANES`]
/// elements: gradient `b·v/σ` with its moment and curvature `(b/σ)·Jᵀ(I − n nᵀ)J` (σ² = s² + ε²,
/// n = v/σ, J = [[1, 0, -r_y], [0, 1, r_x]]), in the order g0, g1, g2, h00, h01, h11, h02, h12,
/// h22. Each lane runs the scalar loop's operations in its order and grouping (`-n_x·n_y` as
/// `(-n_x)·n_y`, `s` squared after its square root), so every term is bit for bit the scalar
/// one; σ > 0 for ε > 0, so no element needs a mask.
#[inline]
fn smoothed_terms(xi: &Vector3<f64>, e2: Lanes, rx: Lanes, ry: Lanes, b: Lanes) -> [Lanes; 9] {
    let (vx, vy, s) = element_speed_lanes(xi, rx, ry);
    let sigma = (s * s + e2).sqrt();
    let (nx, ny) = (vx / sigma, vy / sigma);
    let k = b / sigma;
    let (a00, a01, a11) = (Lanes::ONE - nx * nx, -nx * ny, Lanes::ONE - ny * ny);
    let (j2x, j2y) = (-ry, rx);
    let (row0, row1) = (a00 * j2x + a01 * j2y, a01 * j2x + a11 * j2y);
    [
        b * nx,
        b * ny,
        b * (-ry * nx + rx * ny),
        k * a00,
        k * a01,
        k * a11,
        k * row0,
        k * row1,
        k * (j2x * row0 + j2y * row1),
    ]
}

impl Problem<'_> {
    fn dissipation(&self, xi: &Vector3<f64>) -> f64 {
        self.dissipation_on(xi, super::avx::enabled())
    }

    /// [`Problem::dissipation`], with the grid's elements four at a time by the AVX2 kernel
    /// (`friction/avx.rs`, the same bits) when `avx2` is set, else two at a time here.
    #[inline(always)]
    fn dissipation_on(&self, xi: &Vector3<f64>, avx2: bool) -> f64 {
        match self.contact {
            Contact::Ellipsoid { q, .. } => xi.dot(&(q * xi)).max(0.0).sqrt(),
            Contact::Decoupled { f_max, m_spin } => f_max * xi.x.hypot(xi.y) + m_spin * xi.z.abs(),
            Contact::Grid { points, bounds, .. } => {
                // The terms b·s, or b·sqrt(|v|² + ε²) when smoothed, lane-wise (each lane the
                // scalar term's operations in its order), summed in element order from -0.0
                // as the scalar `Iterator::sum` over the elements did: the same value, bit for bit.
                let smoothed = self.smoothing > 0.0;
                let e2 = self.smoothing * self.smoothing;
                let kernel = if smoothed { OrderedKernel::SmoothedDissipation(e2) } else { OrderedKernel::Dissipation };
                let mut sums = [-0.0; 10];
                let done =
                    if avx2 { super::avx::ordered_sums(kernel, points, bounds, xi, &mut sums).unwrap_or(0) } else { 0 };
                let mut dissipation = [sums[0]];
                let e2 = Lanes::splat(e2);
                for_element_lanes(&points[done..], &bounds[done..], |rx, ry, b, len| {
                    let (vx, vy, s) = element_speed_lanes(xi, rx, ry);
                    let term = if smoothed { b * (vx * vx + vy * vy + e2).sqrt() } else { b * s };
                    add_lanes_in_order(&mut dissipation, [term], len);
                });
                dissipation[0]
            }
        }
    }

    fn objective(&self, xi: &Vector3<f64>) -> f64 {
        let d = xi - self.xi0;
        0.5 * d.component_mul(&self.m).dot(&d) + self.h * (self.dissipation(xi) + self.push.value(xi))
    }

    /// Gradient and Hessian of the objective at a twist where it is differentiable; at the
    /// kinks of the grid tier (an element at rest) the zero subgradient and a bounded curvature
    /// are used, which only slows Newton down there.
    fn derivatives(&self, xi: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
        self.derivatives_on(xi, super::avx::enabled())
    }

    /// [`Problem::derivatives`], with the grid's elements four at a time by the AVX2 kernel
    /// (`friction/avx.rs`, the same bits) when `avx2` is set, else two at a time here.
    #[inline(always)]
    fn derivatives_on(&self, xi: &Vector3<f64>, avx2: bool) -> (Vector3<f64>, Matrix3<f64>) {
        // The exact grid tier shares its one pass with the objective.
        if let Some((_, grad, hess)) = self.eval_grid_exact_on(xi, avx2) {
            return (grad, hess);
        }
        let (_, pg, ph) = self.push.eval(xi);
        let mut grad = (xi - self.xi0).component_mul(&self.m) + pg * self.h;
        let mut hess = Matrix3::from_diagonal(&self.m) + ph * self.h;
        match self.contact {
            Contact::Ellipsoid { q, .. } => {
                let qx = q * xi;
                let d = xi.dot(&qx).max(0.0).sqrt();
                if d > 0.0 {
                    grad += qx * (self.h / d);
                    hess += (q - qx * qx.transpose() / (d * d)) * (self.h / d);
                }
            }
            Contact::Decoupled { f_max, m_spin } => {
                // Smooth away from the kinks (u = 0, ω = 0); the decoupled tier is solved in
                // closed form by `solve_decoupled`, this serves diagnostics only.
                let speed = xi.x.hypot(xi.y);
                if speed > 0.0 {
                    let (nx, ny) = (xi.x / speed, xi.y / speed);
                    grad += Vector3::new(nx, ny, 0.0) * (self.h * f_max);
                    let k = self.h * f_max / speed;
                    hess += Matrix3::new(k * ny * ny, -k * nx * ny, 0.0, -k * nx * ny, k * nx * nx, 0.0, 0.0, 0.0, 0.0);
                }
                if xi.z != 0.0 {
                    grad.z += self.h * m_spin * xi.z.signum();
                }
            }
            Contact::Grid { points, bounds, .. } => {
                // Only the smoothed problem gets here (the exact one returned above):
                // gradient b·v/σ, curvature b·(σ²I − v vᵀ)/σ³ with σ² = |v|² + ε², accumulated
                // in scalars (the 3×3 outer products per element dominate otherwise).
                // Each element's terms LANES at a time (`smoothed_terms`), summed one element
                // after the other in element order: the sums of the scalar loop, bit for bit.
                let e2 = self.smoothing * self.smoothing;
                let mut sums = [0.0; 10];
                let done = if avx2 {
                    let kernel = OrderedKernel::SmoothedDerivatives(e2);
                    super::avx::ordered_sums(kernel, points, bounds, xi, &mut sums).unwrap_or(0)
                } else {
                    0
                };
                let mut nine = [sums[0], sums[1], sums[2], sums[3], sums[4], sums[5], sums[6], sums[7], sums[8]];
                let e2 = Lanes::splat(e2);
                for_element_lanes(&points[done..], &bounds[done..], |rx, ry, b, len| {
                    add_lanes_in_order(&mut nine, smoothed_terms(xi, e2, rx, ry, b), len);
                });
                let [g0, g1, g2, h00, h01, h11, h02, h12, h22] = nine;
                grad += Vector3::new(g0, g1, g2) * self.h;
                hess += Matrix3::new(h00, h01, h02, h01, h11, h12, h02, h12, h22) * self.h;
            }
        }
        (grad, hess)
    }

    /// Objective, gradient and Hessian in one pass over the support elements, for the exact
    /// (unsmoothed) grid tier; `None` for any other problem. [`Problem::derivatives`] uses it
    /// for that tier; its objective is bit for bit [`Problem::objective`]'s (the same terms,
    /// summed in the same order, the dissipation from -0.0 as `Iterator::sum` does).
    fn eval_grid_exact(&self, xi: &Vector3<f64>) -> Option<(f64, Vector3<f64>, Matrix3<f64>)> {
        self.eval_grid_exact_on(xi, super::avx::enabled())
    }

    /// [`Problem::eval_grid_exact`], with the elements four at a time by the AVX2 kernel
    /// (`friction/avx.rs`, the same bits) when `avx2` is set, else two at a time here.
    #[inline(always)]
    fn eval_grid_exact_on(&self, xi: &Vector3<f64>, avx2: bool) -> Option<(f64, Vector3<f64>, Matrix3<f64>)> {
        let Contact::Grid { points, bounds, .. } = self.contact else {
            return None;
        };
        if self.smoothing != 0.0 {
            return None;
        }
        let (pv, pg, ph) = self.push.eval(xi);
        let mut grad = (xi - self.xi0).component_mul(&self.m) + pg * self.h;
        let mut hess = Matrix3::from_diagonal(&self.m) + ph * self.h;
        let scale = xi.x.abs() + xi.y.abs() + 0.1 * xi.z.abs();
        let floor = 1e-9 * scale.max(1e-12);
        let mut sums = [-0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let done = if avx2 {
            super::avx::ordered_sums(OrderedKernel::Exact(floor), points, bounds, xi, &mut sums).unwrap_or(0)
        } else {
            0
        };
        // Every element's terms are computed LANES at a time (each lane bit for bit its scalar
        // value, see `element_speed_lanes`), then summed one element after the other in
        // element order, as the scalar loop over the elements did: the sums are unchanged.
        let floor = Lanes::splat(floor);
        for_element_lanes(&points[done..], &bounds[done..], |rx, ry, b, len| {
            add_lanes_in_order(&mut sums, exact_terms(xi, floor, rx, ry, b), len);
        });
        let [dissipation, g0, g1, g2, h00, h01, h02, h11, h12, h22] = sums;
        grad += Vector3::new(g0, g1, g2) * self.h;
        hess += Matrix3::new(h00, h01, h02, h01, h11, h12, h02, h12, h22) * self.h;
        let d = xi - self.xi0;
        let f = 0.5 * d.component_mul(&self.m).dot(&d) + self.h * (dissipation + pv);
        Some((f, grad, hess))
    }

    /// The objective at `ξ = 0` (every element at rest: its speed is +0, so the dissipation
    /// is the sum of `b·0`), without the square roots.
    fn objective_at_rest(&self) -> f64 {
        let Contact::Grid { bounds, .. } = self.contact else {
            return self.objective(&Vector3::zeros());
        };
        if self.smoothing != 0.0 {
            return self.objective(&Vector3::zeros());
        }
        let xi = Vector3::zeros();
        let d = xi - self.xi0;
        let dissipation: f64 = bounds.iter().map(|b| b * 0.0).sum();
        0.5 * d.component_mul(&self.m).dot(&d) + self.h * (dissipation + self.push.value(&xi))
    }

    /// Whether `ξ = 0` is the minimiser: exact for the ellipsoid (closed-form limit surface),
    /// and for the grid decided by an inner and an outer bound of the limit set (`None`:
    /// between them, undecided).
    fn sticks(&self) -> Option<bool> {
        // At ξ = 0 the smooth part's negative gradient, divided by h, is the wrench friction
        // must resist: the applied impulse M ξ₀ / h plus the pusher's force at rest.
        let w = self.xi0.component_mul(&self.m) / self.h + self.push.wrench_at_rest();
        match self.contact {
            Contact::Ellipsoid { q_inv, .. } => Some(w.dot(&(q_inv * w)) <= 1.0),
            Contact::Decoupled { f_max, m_spin } => Some(w.x.hypot(w.y) <= *f_max && w.z.abs() <= *m_spin),
            Contact::Grid { f_max, m_max_about_com, cof, .. } => {
                let force = w.x.hypot(w.y);
                if force > *f_max || w.z.abs() > *m_max_about_com {
                    return Some(false);
                }
                // The limit set contains every translation wrench (f·u, cof × f·u) and the pure
                // spin wrenches (0, ±m), hence their convex hull: |F| ≤ f and
                // |τ − cof × F| ≤ (1 − |F|/f)·m.
                let moment_off_cof = w.z - (cof.x * w.y - cof.y * w.x);
                if moment_off_cof.abs() <= (1.0 - force / f_max) * m_max_about_com {
                    return Some(true);
                }
                None
            }
        }
    }

    /// [`Problem::sticks`], deciding the grid tier's undecided band by the load factor of the
    /// limit surface (`limit_surface::grid_load_factor`). Near breakaway the minimiser is the
    /// kink at ξ = 0, which Newton only approaches with ever shorter steps: without this test
    /// every such step ran Newton's cap and the smoothed fallback, ~1600 passes over the grid
    /// (3 ms per step against 20 µs while sliding). The gauge is computed to the solver's
    /// accuracy, so only a clear margin below 1 counts as sticking; the rest stays undecided
    /// and goes to Newton.
    fn sticks_exactly(&self) -> Option<bool> {
        let decided = self.sticks();
        match (decided, self.contact) {
            // Only from rest, where breakaway is the whole question: while sliding, the band
            // is crossed in a step or two and the test would cost more than it saves.
            (None, Contact::Grid { points, bounds, f_max, .. }) if self.xi0 == Vector3::zeros() => {
                let w = self.push.wrench_at_rest();
                // The dual certificate first (a few Newton steps; the same decision whenever it
                // holds), the full load factor only where it cannot show the load inside.
                (super::limit_surface::grid_load_inside(points, bounds, *f_max, &w, STICK_MARGIN)
                    || super::limit_surface::grid_load_factor(points, bounds, *f_max, &w) < 1.0 - STICK_MARGIN)
                    .then_some(true)
            }
            _ => decided,
        }
    }
}

/// Relative margin below a load factor of 1 at which the exact stick test trusts its gauge.
const STICK_MARGIN: f64 = 1e-9;

/// Symmetric 3×3 matrix by its upper triangle: the ellipsoid solve's matrices, without the
/// generic matrix code's overhead in this innermost kernel.
#[derive(Clone, Copy)]
struct Sym3 {
    xx: f64,
    xy: f64,
    xz: f64,
    yy: f64,
    yz: f64,
    zz: f64,
}

impl Sym3 {
    fn from_matrix(m: &Matrix3<f64>) -> Sym3 {
        Sym3 { xx: m[(0, 0)], xy: m[(0, 1)], xz: m[(0, 2)], yy: m[(1, 1)], yz: m[(1, 2)], zz: m[(2, 2)] }
    }

    fn diagonal(d: &Vector3<f64>) -> Sym3 {
        Sym3 { xx: d.x, xy: 0.0, xz: 0.0, yy: d.y, yz: 0.0, zz: d.z }
    }

    /// `self + t·a·aᵀ`.
    fn plus_outer(&self, a: &Vector3<f64>, t: f64) -> Sym3 {
        Sym3 {
            xx: self.xx + t * a.x * a.x,
            xy: self.xy + t * a.x * a.y,
            xz: self.xz + t * a.x * a.z,
            yy: self.yy + t * a.y * a.y,
            yz: self.yz + t * a.y * a.z,
            zz: self.zz + t * a.z * a.z,
        }
    }

    /// `self + t·o`.
    fn plus_scaled(&self, o: &Sym3, t: f64) -> Sym3 {
        Sym3 {
            xx: self.xx + t * o.xx,
            xy: self.xy + t * o.xy,
            xz: self.xz + t * o.xz,
            yy: self.yy + t * o.yy,
            yz: self.yz + t * o.yz,
            zz: self.zz + t * o.zz,
        }
    }

    fn mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.xx * v.x + self.xy * v.y + self.xz * v.z,
            self.xy * v.x + self.yy * v.y + self.yz * v.z,
            self.xz * v.x + self.yz * v.y + self.zz * v.z,
        )
    }

    /// The inverse by cofactors; `None` unless the determinant is positive (the matrices here
    /// are positive definite, so anything else is a degenerate body).
    fn inverse(&self) -> Option<Sym3> {
        let c_xx = self.yy * self.zz - self.yz * self.yz;
        let c_xy = self.xz * self.yz - self.xy * self.zz;
        let c_xz = self.xy * self.yz - self.xz * self.yy;
        let det = self.xx * c_xx + self.xy * c_xy + self.xz * c_xz;
        if !(det > 0.0 && det.is_finite()) {
            return None;
        }
        let r = 1.0 / det;
        Some(Sym3 {
            xx: c_xx * r,
            xy: c_xy * r,
            xz: c_xz * r,
            yy: (self.xx * self.zz - self.xz * self.xz) * r,
            yz: (self.xy * self.xz - self.xx * self.yz) * r,
            zz: (self.xx * self.yy - self.xy * self.xy) * r,
        })
    }
}

/// Most iterations of the ellipsoid tier's scalar solve before it hands over to the general solver.
const MAX_SECULAR: usize = 60;

/// The scalar Newton stops once its step is below this fraction of `λ`: convergence is
/// quadratic, so the error left after that step is of order its square, below rounding.
const SECULAR_TOLERANCE: f64 = 1e-9;

/// The scalar solve also stops once its bracket is this narrow relative to `λ` (where Newton
/// cannot be used, near a kink of the regulator): the midpoint is then within rounding of the root.
const BRACKET_TOLERANCE: f64 = 1e-14;

/// The ellipsoid tier's step at a fixed friction weight `λ`: the minimiser of
/// `½(ξ − ξ₀)ᵀM(ξ − ξ₀) + (λ/2)·ξᵀQξ + h·P(ξ)`, which is the step's minimiser when
/// `λ = h / sqrt(ξᵀQξ)` (see [`solve_ellipsoid`]).
struct Ellipsoid {
    q: Sym3,
    /// `M`, plus `h·k·a·aᵀ` for the regulator (its unsaturated curvature).
    base: Sym3,
    /// The right-hand side `Mξ₀ + h·(−∇P(0))` of the unsaturated (or only) piece.
    rhs: Vector3<f64>,
    momentum: Vector3<f64>,
    h: f64,
    push: PushTerm,
}

/// `ξ(λ)` with what the scalar Newton needs.
struct AtLambda {
    xi: Vector3<f64>,
    /// `−dξ/dλ = (A + λQ)⁻¹ Q ξ` on the piece `ξ` lies on.
    w: Vector3<f64>,
    /// `Qξ`.
    u: Vector3<f64>,
    /// `ξᵀQξ`.
    s2: f64,
    /// Whether `ξ` is clear of the regulator's kink, so that a tiny change of `λ` keeps it on
    /// its piece and the first-order update along `w` is exact to second order.
    clear_of_kink: bool,
}

impl Ellipsoid {
    fn new(m: &Vector3<f64>, xi0: &Vector3<f64>, h: f64, q: &Matrix3<f64>, push: PushTerm) -> Ellipsoid {
        let mass = Sym3::diagonal(m);
        let momentum = xi0.component_mul(m);
        let (base, rhs) = match push {
            PushTerm::None => (mass, momentum),
            PushTerm::Linear { a, force } => (mass, momentum + a * (h * force)),
            PushTerm::Huber { a, speed, gain, .. } => {
                (mass.plus_outer(&a, h * gain), momentum + a * (h * gain * speed))
            }
        };
        Ellipsoid { q: Sym3::from_matrix(q), base, rhs, momentum, h, push }
    }

    /// Solves at `λ`, resolving the regulator's piece exactly: with `K = (A + λQ)⁻¹` of the
    /// unsaturated piece, the saturated one's inverse is the Sherman–Morrison update of `K`
    /// that removes the regulator's curvature `c·a·aᵀ`, and the scalar prox of the Huber term
    /// says the minimiser saturates exactly when the unsaturated solution would, on its side.
    fn at(&self, lambda: f64) -> Option<AtLambda> {
        let k = self.base.plus_scaled(&self.q, lambda).inverse()?;
        let xi = k.mul(&self.rhs);
        let PushTerm::Huber { a, speed, gain, max_force } = self.push else {
            let u = self.q.mul(&xi);
            return Some(AtLambda { xi, w: k.mul(&u), u, s2: xi.dot(&u), clear_of_kink: true });
        };
        let e = a.dot(&xi) - speed;
        if gain * e.abs() <= max_force {
            let u = self.q.mul(&xi);
            let clear_of_kink = gain * e.abs() < max_force * (1.0 - 1e-6);
            return Some(AtLambda { xi, w: k.mul(&u), u, s2: xi.dot(&u), clear_of_kink });
        }
        // K₀ = (M + λQ)⁻¹ = K + c·(Ka)(Ka)ᵀ / (1 − c·aᵀKa), c = h·k.
        let c = self.h * gain;
        let ka = k.mul(&a);
        let denom = 1.0 - c * a.dot(&ka);
        if denom.is_nan() || denom <= 0.0 {
            return None;
        }
        let k0 = |v: &Vector3<f64>| k.mul(v) + ka * (c * ka.dot(v) / denom);
        let xi = k0(&(self.momentum - a * (self.h * max_force * e.signum())));
        let u = self.q.mul(&xi);
        let e_sat = a.dot(&xi) - speed;
        let clear_of_kink = gain * e_sat.abs() > max_force * (1.0 + 1e-6);
        Some(AtLambda { xi, w: k0(&u), u, s2: xi.dot(&u), clear_of_kink })
    }
}

/// The ellipsoid tier's step, given that it does not stick. With `s = sqrt(ξᵀQξ)` the
/// dissipation is `h·s = min over ν > 0 of h·(ξᵀQξ/(2ν) + ν/2)`, jointly convex in `(ξ, ν)`;
/// minimising over `ξ` first leaves a convex function of `ν` whose minimum is at `ν = s(ν)`.
/// In `λ = h/ν` that is the root of `φ(λ) = 1/s(λ) − λ/h`, which changes sign once (from +
/// to −) and, on each piece of the pusher's potential, is concave (Moré & Sorensen's secular
/// function, in the metric of `A`): Newton from the warm start, kept inside the bracket the
/// signs of `φ` give, converges in a few steps. `None` hands over to the general Newton
/// solver (kept for robustness; not expected).
fn solve_ellipsoid(
    m: &Vector3<f64>,
    xi0: &Vector3<f64>,
    h: f64,
    q: &Matrix3<f64>,
    push: &PushTerm,
) -> Option<Vector3<f64>> {
    let problem = Ellipsoid::new(m, xi0, h, q, *push);
    let guess = if *xi0 == Vector3::zeros() { push.wrench_at_rest().component_div(m) * h } else { *xi0 };
    let mut lambda = h / guess.dot(&problem.q.mul(&guess)).sqrt();
    if !(lambda > 0.0 && lambda.is_finite()) {
        return None;
    }
    let inv_h = 1.0 / h;
    // Bracket of the root with φ at its ends.
    let (mut lo, mut phi_lo, mut hi, mut phi_hi) = (0.0, f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let mut bisect_next = false;
    for _ in 0..MAX_SECULAR {
        let at = problem.at(lambda)?;
        if at.s2.is_nan() || at.s2 <= 0.0 {
            return None;
        }
        let s = at.s2.sqrt();
        let phi = 1.0 / s - lambda * inv_h;
        if phi > 0.0 {
            (lo, phi_lo) = (lambda, phi);
        } else {
            (hi, phi_hi) = (lambda, phi);
        }
        // d(1/s)/dλ = uᵀw / s³ on the current piece.
        let slope = at.u.dot(&at.w) / (at.s2 * s) - inv_h;
        let delta = -phi / slope;
        let next = lambda + delta;
        if slope < 0.0 && next > lo && next < hi {
            if delta.abs() <= SECULAR_TOLERANCE * lambda {
                if at.clear_of_kink {
                    // The last step's effect on ξ to first order; what is left is O(δ²).
                    return Some(at.xi - at.w * delta);
                }
                return problem.at(next).map(|a| a.xi);
            }
            lambda = next;
        } else if hi.is_finite() && lo > 0.0 {
            // Newton left the bracket (a kink of the regulator lies in it, where φ is not
            // concave): secant and bisection steps by turns (the secant alone can stall at
            // one end), then Newton again once it stays inside.
            let width = hi - lo;
            if width <= BRACKET_TOLERANCE * hi {
                return problem.at(0.5 * (lo + hi)).map(|a| a.xi);
            }
            let t = if bisect_next { 0.5 } else { (phi_lo / (phi_lo - phi_hi)).clamp(0.01, 0.99) };
            bisect_next = !bisect_next;
            lambda = lo + t * width;
        } else if hi.is_finite() {
            lambda = 0.25 * hi;
        } else {
            lambda = 4.0 * lo;
        }
    }
    None
}

/// Coulomb shrinkage of a 2-vector: the proximal map of `t·|·|`, zero inside the disk of radius `t`.
fn shrink2(x: f64, y: f64, t: f64) -> (f64, f64) {
    let n = x.hypot(y);
    if n <= t {
        (0.0, 0.0)
    } else {
        let k = 1.0 - t / n;
        (x * k, y * k)
    }
}

/// Most bracketing steps of the decoupled tier's scalar solve for the pusher force.
const MAX_FORCE_ITERATIONS: usize = 200;

/// The decoupled tier's step in closed form. The dissipation `f·|u| + m·|ω|` separates, so for a
/// given pusher force `F` along the push row `a` the minimiser is two Coulomb shrinkages
/// (exact stick per degree of freedom): `u = shrink(m·u₀ + h·F·a_u, h·f)/m`,
/// `ω = shrink(I·ω₀ + h·F·a_ω, h·m_spin)/I`. The regulator's force solves
/// `F = clamp(k·(v* − aᵀξ(F)), ±F_max)`; `aᵀξ(F)` is non-decreasing in `F` (a proximal map is
/// monotone), so `F − clamp(…)` is strictly increasing and its root is bracketed and found by
/// regula falsi (Illinois) to rounding.
fn solve_decoupled(
    m: &Vector3<f64>,
    xi0: &Vector3<f64>,
    h: f64,
    f_max: f64,
    m_spin: f64,
    push: &PushTerm,
) -> Vector3<f64> {
    let momentum = xi0.component_mul(m);
    let twist = |force: f64, a: &Vector3<f64>| {
        let (ux, uy) = shrink2(momentum.x + h * force * a.x, momentum.y + h * force * a.y, h * f_max);
        let p = momentum.z + h * force * a.z;
        let w = p.signum() * (p.abs() - h * m_spin).max(0.0);
        Vector3::new(ux / m.x, uy / m.y, w / m.z)
    };
    match *push {
        PushTerm::None => twist(0.0, &Vector3::zeros()),
        PushTerm::Linear { a, force } => twist(force, &a),
        PushTerm::Huber { a, speed, gain, max_force } => {
            let residual =
                |force: f64| force - (gain * (speed - a.dot(&twist(force, &a)))).clamp(-max_force, max_force);
            // Bracket: the root lies in [−F_max, F_max]; for an unbounded regulator grow a
            // bracket from the friction scale until the residual changes sign.
            let mut span = if max_force.is_finite() { max_force } else { f_max.max(f64::MIN_POSITIVE) };
            let (mut lo, mut hi) = (-span, span);
            let (mut r_lo, mut r_hi) = (residual(lo), residual(hi));
            while (r_lo > 0.0 || r_hi < 0.0) && span < 1e30 {
                span *= 4.0;
                (lo, hi) = (-span, span);
                (r_lo, r_hi) = (residual(lo), residual(hi));
            }
            if r_lo == 0.0 {
                return twist(lo, &a);
            }
            if r_hi == 0.0 {
                return twist(hi, &a);
            }
            let mut side = 0;
            for _ in 0..MAX_FORCE_ITERATIONS {
                let mid = (lo * r_hi - hi * r_lo) / (r_hi - r_lo);
                let mid = if mid > lo && mid < hi { mid } else { 0.5 * (lo + hi) };
                let r = residual(mid);
                if r == 0.0 || hi - lo <= 1e-15 * span {
                    return twist(mid, &a);
                }
                if r < 0.0 {
                    (lo, r_lo) = (mid, r);
                    if side == -1 {
                        r_hi *= 0.5;
                    }
                    side = -1;
                } else {
                    (hi, r_hi) = (mid, r);
                    if side == 1 {
                        r_lo *= 0.5;
                    }
                    side = 1;
                }
            }
            twist(0.5 * (lo + hi), &a)
        }
    }
}

/// Solves one implicit step for the body-frame twist, starting Newton from `xi0` (the current
/// twist, which is close to the answer whenever the motion is steady). Returns the new twist.
pub fn solve_twist(body: &Body, xi0: Vector3<f64>, push: Push, h: f64) -> Vector3<f64> {
    let m = Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia);
    let problem = Problem { m, xi0, h, contact: &body.contact, push: push_term(push), smoothing: 0.0 };
    if problem.sticks_exactly() == Some(true) {
        return Vector3::zeros();
    }
    if let Contact::Decoupled { f_max, m_spin } = body.contact {
        return solve_decoupled(&m, &xi0, h, f_max, m_spin, &problem.push);
    }
    if let Contact::Ellipsoid { q, .. } = &body.contact {
        // The ellipsoid's sticks() is exact, so the minimiser is not zero here.
        if let Some(xi) = solve_ellipsoid(&m, &xi0, h, q, &problem.push) {
            return xi;
        }
    }
    if let Contact::Grid { points, bounds, solver: solver @ (GridSolver::Fast | GridSolver::FastContinued), .. } =
        &body.contact
    {
        if let Some(xi) = solve_fast(&problem, points, bounds, *solver == GridSolver::FastContinued) {
            return xi;
        }
    }
    // From rest, start at the explicit prediction without friction (never zero once sliding is
    // possible, since sticks() said it is).
    let start = if xi0 == Vector3::zeros() { problem.push.wrench_at_rest().component_div(&m) * h } else { xi0 };
    if start == Vector3::zeros() {
        return start;
    }
    let sticks = problem.sticks();
    let (mut best, mut best_f, converged) = newton(&problem, start);
    let f_zero = problem.objective_at_rest();
    if !converged || (best_f >= f_zero && sticks == Some(false)) {
        // Newton stalled at a kink of the grid's dissipation (an element's velocity near zero):
        // follow the smoothed problem, which is smooth and strongly convex, down a continuation
        // in ε, then polish on the exact one. Rare; correctness over speed.
        let scale = (start.component_mul(&m).dot(&start) / m.x).sqrt().max(1e-9);
        let mut smoothed = Problem { smoothing: 0.0, ..problem };
        let mut x = best;
        for k in 2..=12 {
            smoothed.smoothing = scale * 10f64.powi(-k);
            x = newton(&smoothed, x).0;
        }
        let (x, fx, _) = newton(&problem, x);
        if fx < best_f {
            (best, best_f) = (x, fx);
        }
    }
    // The minimiser is zero when no twist beats standing still (exact where sticks() could not
    // decide; Newton only approaches the kink).
    if f_zero <= best_f && sticks != Some(false) {
        return Vector3::zeros();
    }
    best
}

/// The `fast` tier's Newton stops once its step is below this fraction of the twist (mass
/// norm) and takes that step unchecked: Newton converges quadratically on the smooth part
/// (on the bench workload each step is about 10× the square of the one before), so the twist
/// is then off by ~1e-9 of itself, far below the first-order error of the time step
/// (`docs/physics.md`, "Step size": 0.13 mm in 0.3 m).
const FAST_STEP_TOLERANCE: f64 = 1e-5;

/// The `fast` tier tries the secant point of a full Newton step whose directional derivative at
/// its end is positive and above this fraction of its (negative) start: an overshoot by a
/// third of the line or more.
const OVERSHOOT: f64 = 0.5;

/// Objective, gradient and Hessian of the exact point-support problem in one pass, for the
/// `fast` tier: per support one square root and one division (`1/max(s, floor)`, which gives
/// both the unit velocity `n = v/s` and the curvature weight `b/s`), the terms accumulated
/// lane-wise and the lanes added at the end. A support at rest (s below the floor, which is
/// 1e-9 of the twist's scale) gets `n = v/floor`, inside the unit disk: a subgradient of its
/// kink, as the exact solver's masked zero is.
fn eval_fast(
    problem: &Problem<'_>,
    points: &[Vec2],
    bounds: &[f64],
    xi: &Vector3<f64>,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    eval_fast_on(problem, points, bounds, xi, super::avx::enabled())
}

/// [`eval_fast`], with the supports four at a time by the AVX2 kernel (`friction/avx.rs`, the
/// same bits) when `avx2` is set, else two at a time here.
#[inline(always)]
fn eval_fast_on(
    problem: &Problem<'_>,
    points: &[Vec2],
    bounds: &[f64],
    xi: &Vector3<f64>,
    avx2: bool,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let (pv, pg, ph) = problem.push.eval(xi);
    let scale = xi.x.abs() + xi.y.abs() + 0.1 * xi.z.abs();
    let floor_speed = 1e-9 * scale.max(1e-12);
    let floor = Lanes::splat(floor_speed);
    let (ux, uy, omega) = (Lanes::splat(xi.x), Lanes::splat(xi.y), Lanes::splat(xi.z));
    let zero = Lanes::ZERO;
    let (mut dis, mut g0, mut g1, mut g2) = (zero, zero, zero, zero);
    let (mut h00, mut h01, mut h02, mut h11, mut h12, mut h22) = (zero, zero, zero, zero, zero, zero);
    let mut done = 0;
    if avx2 {
        if let Some((sums, n)) = super::avx::fast_support_sums(points, bounds, xi, floor_speed) {
            [dis, g0, g1, g2, h00, h01, h02, h11, h12, h22] = sums.map(Lanes::new);
            done = n;
        }
    }
    for_element_lanes(&points[done..], &bounds[done..], |rx, ry, b, _| {
        // Lanes past the end have b = 0 and so add +0 to every sum.
        let vx = ux - omega * ry;
        let vy = uy + omega * rx;
        let s = (vx * vx + vy * vy).sqrt();
        let inv = Lanes::ONE / s.fast_max(floor);
        let (nx, ny) = (vx * inv, vy * inv);
        // The moment arm of the unit velocity: r × n; t = ẑ × n = (−n_y, n_x) through J.
        let moment = rx * ny - ry * nx;
        let t2 = rx * nx + ry * ny;
        let k = b * inv;
        dis += b * s;
        g0 += b * nx;
        g1 += b * ny;
        g2 += b * moment;
        // k·t·tᵀ with t = (−n_y, n_x, r·n).
        let (kx, ky, kz) = (-(k * ny), k * nx, k * t2);
        h00 += kx * -ny;
        h01 += kx * nx;
        h02 += kx * t2;
        h11 += ky * nx;
        h12 += ky * t2;
        h22 += kz * t2;
    });
    assemble_lanes(problem, xi, (pv, pg, ph), [dis, g0, g1, g2, h00, h01, h02, h11, h12, h22])
}

/// The lane-wise sums over the supports of `terms(v_x, v_y, r_x, r_y, b)`, ten per support
/// ([`assemble_lanes`]'s order), with `v` the support's velocity under `xi`; each sum taken
/// chunk after chunk of [`LANES`] supports. Lanes past the end have b = 0, and every term is
/// b times something finite there, so they add +0.
#[inline]
fn sum_support_lanes(
    points: &[Vec2],
    bounds: &[f64],
    xi: &Vector3<f64>,
    terms: impl Fn(Lanes, Lanes, Lanes, Lanes, Lanes) -> [Lanes; 10],
) -> [Lanes; 10] {
    let (ux, uy, omega) = (Lanes::splat(xi.x), Lanes::splat(xi.y), Lanes::splat(xi.z));
    let mut sums = [Lanes::ZERO; 10];
    for_element_lanes(points, bounds, |rx, ry, b, _| {
        let vx = ux - omega * ry;
        let vy = uy + omega * rx;
        for (sum, term) in sums.iter_mut().zip(terms(vx, vy, rx, ry, b)) {
            *sum += term;
        }
    });
    sums
}

/// The step's objective, gradient and Hessian at `xi` from the pusher's terms `(value,
/// gradient, curvature)` and the supports' lane-wise sums `[dissipation, g0, g1, g2, h00, h01,
/// h02, h11, h12, h22]` (the gradient and the Hessian's upper triangle of the dissipation), each
/// sum's lanes added at the end: the shared tail of [`eval_fast`] and [`eval_fast_smoothed`].
#[inline(always)]
fn assemble_lanes(
    problem: &Problem<'_>,
    xi: &Vector3<f64>,
    (pv, pg, ph): (f64, Vector3<f64>, Matrix3<f64>),
    sums: [Lanes; 10],
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let [dis, g0, g1, g2, h00, h01, h02, h11, h12, h22] = sums.map(|l| l.reduce_add());
    let h = problem.h;
    let grad = (xi - problem.xi0).component_mul(&problem.m) + (pg + Vector3::new(g0, g1, g2)) * h;
    let hess =
        Matrix3::from_diagonal(&problem.m) + (ph + Matrix3::new(h00, h01, h02, h01, h11, h12, h02, h12, h22)) * h;
    let d = xi - problem.xi0;
    let f = 0.5 * d.component_mul(&problem.m).dot(&d) + h * (dis + pv);
    (f, grad, hess)
}

/// The `fast` tier's step, given that [`Problem::sticks_exactly`] did not decide it sticks:
/// damped Newton (Armijo) on [`eval_fast`] from the warm start, with the exact tiers' stick
/// rule at its end (zero when no twist beats standing still). `None` hands the step to the exact
/// solver: Newton did not converge (a kink stalled it) or stalled above standing still. With
/// `continued` (the `reweighted` tier), a stalled Newton goes on by [`solve_fast_continued`]
/// first, and only what that cannot solve goes to the exact solver.
fn solve_fast(problem: &Problem<'_>, points: &[Vec2], bounds: &[f64], continued: bool) -> Option<Vector3<f64>> {
    let m = problem.m;
    let mut xi = if problem.xi0 == Vector3::zeros() {
        problem.push.wrench_at_rest().component_div(&m) * problem.h
    } else {
        problem.xi0
    };
    if xi == Vector3::zeros() {
        return Some(xi);
    }
    let rest = m.x * REST_SPEED * REST_SPEED;
    let (mut f, mut grad, mut hess) = eval_fast(problem, points, bounds, &xi);
    let mut tried_pivot = false;
    let stalled = |xi: Vector3<f64>| if continued { solve_fast_continued(problem, points, bounds, xi) } else { None };
    for _ in 0..MAX_NEWTON {
        let Some(cholesky) = hess.cholesky() else {
            return stalled(xi);
        };
        let step = -cholesky.solve(&grad);
        let step_norm = step.component_mul(&m).dot(&step);
        let size = xi.component_mul(&m).dot(&xi).max(f64::MIN_POSITIVE);
        if step_norm <= (FAST_STEP_TOLERANCE * FAST_STEP_TOLERANCE * size).max(rest) {
            let sticks = problem.sticks();
            let f_zero = problem.objective_at_rest();
            return match sticks {
                Some(false) if f >= f_zero => stalled(xi),
                Some(false) => Some(xi + step),
                _ if f_zero <= f => Some(Vector3::zeros()),
                _ => Some(xi + step),
            };
        }
        let slope = grad.dot(&step);
        let mut t = 1.0;
        loop {
            let trial = xi + step * t;
            let (ft, gt, ht) = eval_fast(problem, points, bounds, &trial);
            if t == 1.0 && ft > f + 1e-4 * slope && !tried_pivot {
                // Newton's full step failed: the usual cause is the minimiser pivoting about
                // the slowest support, where the dissipation has a kink Newton only creeps to.
                tried_pivot = true;
                let j = slowest_support(points, &xi);
                if near_pivot(points, &xi, j) {
                    if let Some(xi) = pivot_fast(problem, points, bounds, j, xi.z) {
                        return Some(xi);
                    }
                }
            }
            if ft <= f + 1e-4 * t * slope {
                // A full step that overshoots the minimum along its line (the directional
                // derivative turned positive and large: the dissipation's curvature fell off
                // away from the warm start, as when the push swings the turning rate across
                // zero) is replaced by the secant root of that derivative, t* = s₀/(s₀ − s₁),
                // when it is lower: Newton would otherwise oscillate about the minimiser.
                let overshoot = gt.dot(&step);
                if t == 1.0 && overshoot > -OVERSHOOT * slope {
                    let t_secant = slope / (slope - overshoot);
                    let secant = xi + step * t_secant;
                    let (fs, gs, hs) = eval_fast(problem, points, bounds, &secant);
                    if fs < ft {
                        (xi, f, grad, hess) = (secant, fs, gs, hs);
                        break;
                    }
                }
                (xi, f, grad, hess) = (trial, ft, gt, ht);
                break;
            }
            t *= 0.5;
            if t * t * step_norm <= (FAST_STEP_TOLERANCE * FAST_STEP_TOLERANCE * size).max(rest) {
                return stalled(xi);
            }
        }
    }
    stalled(xi)
}

/// Smoothing speeds of [`solve_fast_continued`], as fractions of the twist's speed scale, in
/// the order they are solved: each level starts within about its predecessor's ε of its own
/// minimiser, and the last leaves the twist off the unsmoothed minimiser by at most ~1e-9 of
/// itself (the smoothing moves the minimiser by O(ε)), far below [`FAST_STEP_TOLERANCE`].
const CONTINUATION: [f64; 4] = [1e-3, 1e-5, 1e-7, 1e-9];

/// The `reweighted` tier's way on when the fast Newton stalls at `start`: the minimiser of the
/// dissipation smoothed as `Σ b·sqrt(|v|² + ε²)` (smooth and strongly convex), followed down
/// [`CONTINUATION`] by damped Newton on [`eval_fast_smoothed`], then the exact tiers' stick rule
/// on the unsmoothed objective. The stall is almost always a minimiser next to a kink: a support
/// that slides slowly while the payload nearly pivots about it (the pivot's subgradient test
/// fails by a few per cent), where the exact dissipation's curvature `b/s` grows without bound
/// across the support's path and Newton's line search shrinks to nothing. The exact solver's
/// own fallback takes the same road with ordered sums, eleven levels and tolerance 1e-10, which
/// cost about as much as all other steps together (`docs/performance.md`). `None`: a level's
/// Newton failed too, or the result is no better than standing still while `sticks()` says the
/// payload slides; the exact solver decides those.
fn solve_fast_continued(
    problem: &Problem<'_>,
    points: &[Vec2],
    bounds: &[f64],
    start: Vector3<f64>,
) -> Option<Vector3<f64>> {
    let m = problem.m;
    // The smoothing's scale: the larger of the stalled twist's speed and the step's own start
    // (the current twist, or the explicit prediction from rest), so that a Newton that crept
    // towards rest still gets an ε of the motion's size.
    let speed = |xi: &Vector3<f64>| (xi.component_mul(&m).dot(xi) / m.x).sqrt();
    let prediction = problem.push.wrench_at_rest().component_div(&m) * problem.h;
    let scale = speed(&start).max(speed(&problem.xi0)).max(speed(&prediction));
    if scale.is_nan() || scale <= REST_SPEED {
        return None;
    }
    let mut xi = start;
    for fraction in CONTINUATION {
        let epsilon = scale * fraction;
        xi = newton_smoothed(problem, points, bounds, xi, epsilon * epsilon)?;
    }
    let f = eval_fast(problem, points, bounds, &xi).0;
    let f_zero = problem.objective_at_rest();
    match problem.sticks() {
        Some(false) if f >= f_zero => None,
        Some(false) => Some(xi),
        _ if f_zero <= f => Some(Vector3::zeros()),
        _ => Some(xi),
    }
}

/// Damped Newton (Armijo) on the objective with the dissipation smoothed by `epsilon2` (ε²)
/// from `start`, to [`FAST_STEP_TOLERANCE`]; `None` if the Hessian is not positive definite
/// or the line search or the iteration cap stops it first.
fn newton_smoothed(
    problem: &Problem<'_>,
    points: &[Vec2],
    bounds: &[f64],
    start: Vector3<f64>,
    epsilon2: f64,
) -> Option<Vector3<f64>> {
    let m = problem.m;
    let rest = m.x * REST_SPEED * REST_SPEED;
    let search_floor = (m.x * 1e-6 * epsilon2).max(rest);
    let mut xi = start;
    let (mut f, mut grad, mut hess) = eval_fast_smoothed(problem, points, bounds, &xi, epsilon2);
    for _ in 0..MAX_NEWTON {
        let step = -hess.cholesky()?.solve(&grad);
        let step_norm = step.component_mul(&m).dot(&step);
        let size = xi.component_mul(&m).dot(&xi).max(f64::MIN_POSITIVE);
        let tolerance = (FAST_STEP_TOLERANCE * FAST_STEP_TOLERANCE * size).max(rest);
        if step_norm <= tolerance {
            return Some(xi + step);
        }
        let slope = grad.dot(&step);
        let mut t = 1.0;
        loop {
            let trial = xi + step * t;
            let (ft, gt, ht) = eval_fast_smoothed(problem, points, bounds, &trial, epsilon2);
            if ft <= f + 1e-4 * t * slope {
                (xi, f, grad, hess) = (trial, ft, gt, ht);
                break;
            }
            t *= 0.5;
            // The smoothed objective is smooth, so a short enough step descends: one about ε
            // long, where Newton's model of the ε-wide bend holds. Below a thousandth of that
            // the line search is rounding.
            if t * t * step_norm <= search_floor {
                return None;
            }
        }
    }
    None
}

/// [`eval_fast`] with the dissipation smoothed to `Σ b·sqrt(|v|² + ε²)` (`epsilon2` = ε² > 0):
/// gradient `b·Jᵀv/σ` and curvature `(b/σ)·Jᵀ(I − n nᵀ)J` with `σ = sqrt(|v|² + ε²)` and
/// `n = v/σ` (|n| < 1), J mapping the twist to the support's velocity.
fn eval_fast_smoothed(
    problem: &Problem<'_>,
    points: &[Vec2],
    bounds: &[f64],
    xi: &Vector3<f64>,
    epsilon2: f64,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let (pv, pg, ph) = problem.push.eval(xi);
    let e2 = Lanes::splat(epsilon2);
    let sums = sum_support_lanes(points, bounds, xi, |vx, vy, rx, ry, b| {
        let sigma = (vx * vx + vy * vy + e2).sqrt();
        let inv = Lanes::ONE / sigma;
        let (nx, ny) = (vx * inv, vy * inv);
        let k = b * inv;
        // (I − n nᵀ) through J = [[1, 0, −r_y], [0, 1, r_x]].
        let (a00, a01, a11) = (Lanes::ONE - nx * nx, -(nx * ny), Lanes::ONE - ny * ny);
        let c0 = a01 * rx - a00 * ry;
        let c1 = a11 * rx - a01 * ry;
        [
            b * sigma,
            b * nx,
            b * ny,
            b * (rx * ny - ry * nx),
            k * a00,
            k * a01,
            k * c0,
            k * a11,
            k * c1,
            k * (rx * c1 - ry * c0),
        ]
    });
    assemble_lanes(problem, xi, (pv, pg, ph), sums)
}

/// The support at rest under the twist, or the slowest one: `argmin |u + ω ẑ × r|`.
fn slowest_support(points: &[Vec2], xi: &Vector3<f64>) -> usize {
    let speed = |r: &Vec2| element_speed(xi, r).2;
    (0..points.len()).min_by(|a, b| speed(&points[*a]).total_cmp(&speed(&points[*b]))).unwrap_or(0)
}

/// Whether support `j` moves at under a tenth of the speed the twist gives a point at its
/// distance (`|u| + |ω|·|r_j|`): a twist close enough to pivoting about it to try the pivot.
fn near_pivot(points: &[Vec2], xi: &Vector3<f64>, j: usize) -> bool {
    let Some(r) = points.get(j) else { return false };
    let scale = xi.x.hypot(xi.y) + xi.z.abs() * r.norm();
    element_speed(xi, r).2 <= 0.1 * scale && scale > REST_SPEED
}

/// The step's minimiser if it pivots about support `j`, `None` if it does not (or the 1-D
/// solve fails). On the line of twists `ξ = ω·p`, `p = (r_y, −r_x, 1)`, support j is at rest
/// and the objective is smooth in ω (the other supports move); Newton in ω from `omega` finds
/// its minimum ξ*. ξ* is the minimiser of the whole convex problem exactly when 0 is in the
/// subdifferential there: the gradient G of everything but support j must be cancelled by a
/// friction force of support j within its disk, `G = −h·b_j·Jᵀn` with |n| ≤ 1. G ⟂ p at the
/// line's minimum and `Jᵀn` spans p's complement, so the test is `|(G_x, G_y)| ≤ h·b_j`
/// (the pivot's subgradient condition, as `limit_surface::grid_twist` checks it for loads).
fn pivot_fast(problem: &Problem<'_>, points: &[Vec2], bounds: &[f64], j: usize, omega: f64) -> Option<Vector3<f64>> {
    let r = *points.get(j)?;
    let b_j = *bounds.get(j)?;
    let p = Vector3::new(r.y, -r.x, 1.0);
    let mut others = bounds.to_vec();
    others[j] = 0.0;
    let mut w = omega;
    if w == 0.0 {
        return None;
    }
    let (mut f, mut g, mut hess) = eval_fast(problem, points, &others, &(p * w));
    let mut converged = false;
    for _ in 0..MAX_NEWTON {
        let (d1, d2) = (g.dot(&p), p.dot(&(hess * p)));
        if !(d2 > 0.0 && d2.is_finite()) {
            return None;
        }
        let mut delta = -d1 / d2;
        if delta.abs() <= PIVOT_TOLERANCE * w.abs() {
            converged = true;
            break;
        }
        let mut accepted = false;
        for _ in 0..MAX_PIVOT_BACKTRACKS {
            let (ft, gt, ht) = eval_fast(problem, points, &others, &(p * (w + delta)));
            if ft <= f + 1e-4 * delta * d1 {
                (w, f, g, hess) = (w + delta, ft, gt, ht);
                accepted = true;
                break;
            }
            delta *= 0.5;
        }
        // Through ω = 0 every support rests: the line's kink, which the stick rule decides.
        if !accepted || w == 0.0 {
            return None;
        }
    }
    let h_b = problem.h * b_j;
    if !converged || g.x * g.x + g.y * g.y > h_b * h_b {
        return None;
    }
    let xi = p * w;
    match problem.sticks() {
        Some(false) => Some(xi),
        _ if problem.objective_at_rest() <= f => Some(Vector3::zeros()),
        _ => Some(xi),
    }
}

/// The pivot's 1-D Newton in ω stops at a step below this fraction of ω (quadratic
/// convergence: the error left is of the order of its square).
const PIVOT_TOLERANCE: f64 = 1e-8;

/// Most halvings of the pivot's 1-D Newton step; a line that needs more is not the answer's.
const MAX_PIVOT_BACKTRACKS: usize = 20;

/// Damped Newton on `problem` from `start`: the last iterate, its objective, and whether the
/// step fell below the tolerance (false: the line search or the iteration cap stopped it).
fn newton(problem: &Problem<'_>, start: Vector3<f64>) -> (Vector3<f64>, f64, bool) {
    let m = problem.m;
    let mut xi = start;
    // On the exact grid tier the objective comes with the derivatives in one pass; the full
    // Newton step's trial point is evaluated that way, and when the line search accepts it
    // (the usual case) its derivatives are the next iteration's. Same values as separate passes.
    let fused = problem.eval_grid_exact(&xi);
    let mut f = match fused {
        Some((f, _, _)) => f,
        None => problem.objective(&xi),
    };
    let mut derivs = fused.map(|(_, g, h)| (g, h));
    for _ in 0..MAX_NEWTON {
        let (grad, hess) = match derivs.take() {
            Some(d) => d,
            None => problem.derivatives(&xi),
        };
        let step = match hess.cholesky() {
            Some(c) => -c.solve(&grad),
            None => -grad.component_div(&m),
        };
        let step_norm = step.component_mul(&m).dot(&step);
        let size = xi.component_mul(&m).dot(&xi).max(f64::MIN_POSITIVE);
        let rest = m.x * REST_SPEED * REST_SPEED;
        if step_norm <= (STEP_TOLERANCE * STEP_TOLERANCE * size).max(rest) {
            let trial = xi + step;
            let ft = problem.objective(&trial);
            if ft <= f {
                (xi, f) = (trial, ft);
            }
            return (xi, f, true);
        }
        // Backtracking (Armijo) keeps every iterate a descent on the strongly convex objective.
        let slope = grad.dot(&step);
        let mut t = 1.0;
        let mut accepted = false;
        let relative_step = (step_norm / size.max(rest / (STEP_TOLERANCE * STEP_TOLERANCE))).sqrt();
        while t * relative_step > STEP_TOLERANCE {
            let trial = xi + step * t;
            let (ft, trial_derivs) = match (t == 1.0).then(|| problem.eval_grid_exact(&trial)).flatten() {
                Some((ft, g, h)) => (ft, Some((g, h))),
                None => (problem.objective(&trial), None),
            };
            if ft <= f + 1e-4 * t * slope {
                xi = trial;
                f = ft;
                derivs = trial_derivs;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            return (xi, f, false);
        }
    }
    (xi, f, false)
}

/// The objective the step minimises, `½(ξ−ξ₀)ᵀM(ξ−ξ₀) + h·D(ξ) + h·P(ξ)`, at the twist `xi`:
/// the returned twist of [`solve_twist`] minimises it. Public as diagnostic API, not for the
/// simulation itself: the solver regression tests compare it around the solver's answer.
pub fn step_objective(body: &Body, xi0: Vector3<f64>, push: Push, h: f64, xi: Vector3<f64>) -> f64 {
    let m = Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia);
    let problem = Problem { m, xi0, h, contact: &body.contact, push: push_term(push), smoothing: 0.0 };
    problem.objective(&xi)
}

fn push_term(push: Push) -> PushTerm {
    match push {
        Push::None => PushTerm::None,
        Push::Regulated { point, direction, speed, gain, max_force } => {
            // max/min instead of clamp: a negative limit (a corrupt snapshot) must not panic.
            let max_force = max_force.max(0.0);
            PushTerm::Huber { a: push_row(point, direction), speed, gain: gain.max(f64::MIN_POSITIVE), max_force }
        }
        Push::Constant { point, direction, force } => PushTerm::Linear { a: push_row(point, direction), force },
    }
}

/// Advances `state` by one physics step of `h` seconds under `push` (body frame).
pub fn step(state: &mut PayloadState, body: &Body, push: Push, h: f64) {
    step_with_sin_cos(state, body, push, h, state.yaw.sin_cos(), &mut None);
}

/// The last step's body-frame start twist and the twist [`solve_twist`] returned for it, for
/// steps of one body, push and `h` (a control step's substeps): the solve is a pure function
/// of its inputs, so a start twist equal bit for bit to the last one has the same answer. That
/// is the case of a payload that stuck and stays stuck under the same push, whose solve near
/// breakaway (the exact stick test, `limit_surface::grid_load_factor`) is the dearest of all.
pub(crate) type LastSolve = Option<(Vector3<f64>, Vector3<f64>)>;

/// Whether two twists are equal bit for bit (signed zeros told apart, as the solver may).
fn same_bits(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
    a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// [`step`] with `state.yaw.sin_cos()` given (the caller memoises it across calls) and the last
/// solve of the same body, push and `h` (`None` when there is none), which it updates.
#[inline]
pub(crate) fn step_with_sin_cos(
    state: &mut PayloadState,
    body: &Body,
    push: Push,
    h: f64,
    (s, c): (f64, f64),
    last: &mut LastSolve,
) {
    // World → body: u = Rᵀ v.
    let u = Vec2::new(c * state.velocity.x + s * state.velocity.y, -s * state.velocity.x + c * state.velocity.y);
    let xi0 = Vector3::new(u.x, u.y, state.omega);
    let xi = match last {
        Some((start, xi)) if same_bits(start, &xi0) => *xi,
        _ => solve_twist(body, xi0, push, h),
    };
    *last = Some((xi0, xi));
    let v_new = Vec2::new(c * xi.x - s * xi.y, s * xi.x + c * xi.y);
    state.position += (state.velocity + v_new) * (0.5 * h);
    state.yaw += (state.omega + xi.z) * 0.5 * h;
    state.velocity = v_new;
    state.omega = xi.z;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::body::MassProperties;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A 0.18 kg disk of 86 mm radius (the study's) with its CoM at (22.68, −15.12) mm (its first test
    /// position) on 28 point supports: the centre and rings of 6, 9 and 12 at 30, 55 and 78 mm,
    /// bounds in proportion to the annuli they stand for, μ = 0.12; solved by `solver`.
    fn disk(solver: GridSolver) -> Body {
        let com = Vec2::new(0.02268, -0.01512);
        let (radius, mass, mu) = (0.086, 0.18, 0.12);
        let mut points = vec![Vec2::zeros()];
        let mut areas = vec![0.015f64.powi(2)];
        for (count, r, inner, outer) in
            [(6, 0.030, 0.015, 0.0425), (9, 0.055, 0.0425, 0.0665), (12, 0.078, 0.0665, radius)]
        {
            for k in 0..count {
                let angle = std::f64::consts::TAU * (k as f64 + 0.5 * (count % 2) as f64) / count as f64;
                points.push(Vec2::new(r * angle.cos(), r * angle.sin()) - com);
                areas.push((outer * outer - inner * inner) / count as f64);
            }
        }
        let total: f64 = areas.iter().sum();
        let bounds = areas.iter().map(|a| mu * mass * 9.81 * a / total).collect();
        let inertia = mass * (0.5 * radius * radius - com.norm_squared());
        let contact = Contact::grid_solved_by(points, bounds, solver);
        let Contact::Grid { cof, .. } = &contact else { unreachable!() };
        Body { mass: MassProperties { mass, com, inertia }, cof: cof + com, contact }
    }

    /// A lane-kernel test case: the twist `xi` (every fourth case pivots about support
    /// `case % n` exactly, so that support is at rest; cases 1 and 5 are the zero twist; the rest
    /// random) and the previous twist `xi0`, drawn from `rng` in that order.
    fn lane_test_twists(rng: &mut ChaCha8Rng, points: &[Vec2], case: usize) -> (Vector3<f64>, Vector3<f64>) {
        let omega: f64 = rng.random_range(-0.1..0.1);
        let xi = match case % 4 {
            0 => {
                let r = points[case % points.len()];
                Vector3::new(r.y, -r.x, 1.0) * omega
            }
            1 if case < 8 => Vector3::zeros(),
            _ => Vector3::new(rng.random_range(-0.01..0.01), rng.random_range(-0.01..0.01), omega),
        };
        let xi0 = Vector3::new(rng.random_range(-0.01..0.01), rng.random_range(-0.01..0.01), 0.0);
        (xi, xi0)
    }

    /// The study's push (`paper-sim`: 3.5 mm/s, 50 N/(m/s), at most 0.4 N) at the disk's rim,
    /// straight in along −x.
    fn rim_push(body: &Body) -> Push {
        Push::Regulated {
            point: Vec2::new(0.086, 0.0) - body.mass.com,
            direction: Vec2::new(-1.0, 0.0),
            speed: 0.0035,
            gain: 50.0,
            max_force: 0.4,
        }
    }

    /// The AVX2 kernel (four supports a pass) must give the SSE2 lanes' objective, gradient and
    /// Hessian bit for bit: at support counts with no remainder and with one, two or three left
    /// for the SSE2 code, at twists that leave some supports at rest (under the speed floor) and
    /// at the zero twist. Without AVX2 the kernel must decline, so that the SSE2 lanes run.
    #[test]
    fn avx2_fast_pass_is_the_sse2_pass_bit_for_bit() {
        let body = disk(GridSolver::Fast);
        let Contact::Grid { points, bounds, .. } = &body.contact else { unreachable!() };
        if !crate::friction::avx::enabled() {
            assert!(crate::friction::avx::fast_support_sums(points, bounds, &Vector3::x(), 1e-9).is_none());
            return;
        }
        let m = Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let bits = |(f, g, h): (f64, Vector3<f64>, Matrix3<f64>)| {
            std::iter::once(f).chain(g.iter().copied()).chain(h.iter().copied()).map(f64::to_bits).collect::<Vec<_>>()
        };
        for n in [28, 27, 26, 25, 4, 3] {
            for case in 0..200 {
                let (xi, xi0) = lane_test_twists(&mut rng, &points[..n], case);
                let push = rim_push(&body);
                let problem =
                    Problem { m, xi0, h: 0.01, contact: &body.contact, push: push_term(push), smoothing: 0.0 };
                let (sse2, avx2) = (
                    eval_fast_on(&problem, &points[..n], &bounds[..n], &xi, false),
                    eval_fast_on(&problem, &points[..n], &bounds[..n], &xi, true),
                );
                assert_eq!(bits(sse2), bits(avx2), "{n} supports at {xi:?}: {sse2:?} against {avx2:?}");
            }
        }
    }

    /// The exact solver's kernels (the `cubature` and `grid` tiers, pinned by the golden
    /// hashes) must give the same bits three ways: the scalar loops they replaced, their SSE2
    /// lanes, and the AVX2 lanes where the CPU has them. At support counts with no remainder of
    /// four and with one to three left over, at twists that leave a support exactly at rest, at
    /// the zero twist, exact and smoothed (ε from 1e-3 to 1e-12 of the speed). Fails if a lane
    /// kernel regroups an operation or adds the elements in another order.
    #[test]
    fn the_exact_solver_s_lane_kernels_are_its_scalar_loops_bit_for_bit() {
        let body = disk(GridSolver::Exact);
        let Contact::Grid { points, bounds, .. } = &body.contact else { unreachable!() };
        let m = Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let avx2 = crate::friction::avx::enabled();
        if !avx2 {
            let mut sums = [0.0; 10];
            let kernel = OrderedKernel::Dissipation;
            assert!(crate::friction::avx::ordered_sums(kernel, points, bounds, &Vector3::x(), &mut sums).is_none());
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let flat = |(g, h): (Vector3<f64>, Matrix3<f64>)| g.iter().chain(h.iter()).copied().collect::<Vec<_>>();
        let push = rim_push(&body);
        for n in [28, 27, 26, 25, 8, 5, 4, 3] {
            let contact = Contact::grid_solved_by(points[..n].to_vec(), bounds[..n].to_vec(), GridSolver::Exact);
            let Contact::Grid { points, bounds, .. } = &contact else { unreachable!() };
            for case in 0..120 {
                let (xi, xi0) = lane_test_twists(&mut rng, points, case);
                let smoothing = if case % 3 == 0 { 0.0 } else { 0.003 * 10f64.powi(-(case as i32 % 10)) };
                let problem = Problem { m, xi0, h: 0.01, contact: &contact, push: push_term(push), smoothing };
                // The scalar loops, as they stood before the lanes.
                let e2 = smoothing * smoothing;
                let dissipation: f64 = if smoothing > 0.0 {
                    points
                        .iter()
                        .zip(bounds)
                        .map(|(r, b)| {
                            let (vx, vy, _) = element_speed(&xi, r);
                            b * (vx * vx + vy * vy + e2).sqrt()
                        })
                        .sum()
                } else {
                    points.iter().zip(bounds).map(|(r, b)| b * element_speed(&xi, r).2).sum()
                };
                let sse2 = problem.dissipation_on(&xi, false);
                assert_eq!(dissipation.to_bits(), sse2.to_bits(), "{n} supports at {xi:?}, ε {smoothing}");
                assert_eq!(sse2.to_bits(), problem.dissipation_on(&xi, avx2).to_bits(), "{n} at {xi:?}");
                let sse2 = flat(problem.derivatives_on(&xi, false));
                assert_eq!(bits(&sse2), bits(&flat(problem.derivatives_on(&xi, avx2))), "{n} at {xi:?}");
                if smoothing > 0.0 {
                    let (mut g, mut hs) = ([0.0; 3], [0.0; 6]);
                    for (r, b) in points.iter().zip(bounds) {
                        let (vx, vy, s) = element_speed(&xi, r);
                        let sigma = (s * s + e2).sqrt();
                        let (nx, ny) = (vx / sigma, vy / sigma);
                        g[0] += b * nx;
                        g[1] += b * ny;
                        g[2] += b * (-r.y * nx + r.x * ny);
                        let k = b / sigma;
                        let (a00, a01, a11) = (1.0 - nx * nx, -nx * ny, 1.0 - ny * ny);
                        let (j2x, j2y) = (-r.y, r.x);
                        hs[0] += k * a00;
                        hs[1] += k * a01;
                        hs[2] += k * a11;
                        hs[3] += k * (a00 * j2x + a01 * j2y);
                        hs[4] += k * (a01 * j2x + a11 * j2y);
                        hs[5] += k * (j2x * (a00 * j2x + a01 * j2y) + j2y * (a01 * j2x + a11 * j2y));
                    }
                    let (_, pg, ph) = problem.push.eval(&xi);
                    let grad = (xi - xi0).component_mul(&m) + pg * 0.01 + Vector3::new(g[0], g[1], g[2]) * 0.01;
                    let [h00, h01, h11, h02, h12, h22] = hs;
                    let hess = Matrix3::from_diagonal(&m)
                        + ph * 0.01
                        + Matrix3::new(h00, h01, h02, h01, h11, h12, h02, h12, h22) * 0.01;
                    assert_eq!(bits(&flat((grad, hess))), bits(&sse2), "{n} supports at {xi:?}, ε {smoothing}");
                } else {
                    let exact = |avx2| {
                        let (f, g, h) = problem.eval_grid_exact_on(&xi, avx2).expect("an exact grid problem");
                        std::iter::once(f).chain(flat((g, h))).collect::<Vec<_>>()
                    };
                    assert_eq!(bits(&exact(false)), bits(&exact(avx2)), "{n} supports at {xi:?}");
                }
            }
        }
    }

    /// The `reweighted` tier's continuation must solve the steps where the fast Newton stalls
    /// (before it, every one went to the exact solver: 2 % of the sim track's steps and about
    /// half its instructions), with the exact solver's answer to the fast tier's accuracy.
    /// Steps of the study's rim push from twists pivoting about a support, where the stalls happen
    /// (about a quarter of these steps; half of those stop the payload).
    #[test]
    fn the_continuation_solves_the_fast_newton_s_stalls_as_the_exact_solver_does() {
        let body = disk(GridSolver::FastContinued);
        let exact = disk(GridSolver::Exact);
        let Contact::Grid { points, bounds, .. } = &body.contact else { unreachable!() };
        let m = Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut stalls, mut solved, mut worst) = (0, 0, 0.0f64);
        for _ in 0..4000 {
            // Start pivoting about a random support, slightly off it.
            let r = points[rng.random_range(0..points.len())];
            let omega: f64 = rng.random_range(-0.1..0.1);
            let off = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), 0.0) * 1e-4 * omega.abs();
            let xi0 = Vector3::new(r.y, -r.x, 1.0) * omega + off;
            let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let point = Vec2::new(0.086 * angle.cos(), 0.086 * angle.sin()) - body.mass.com;
            let (s, c) = rng.random_range(-1.5f64..1.5).sin_cos();
            let normal = -Vec2::new(angle.cos(), angle.sin());
            let direction = Vec2::new(c * normal.x - s * normal.y, s * normal.x + c * normal.y);
            // The study's push (`paper-sim`): 3.5 mm/s, 50 N/(m/s), at most 0.4 N.
            let push = Push::Regulated { point, direction, speed: 0.0035, gain: 50.0, max_force: 0.4 };
            let h = 0.01;
            let problem = Problem { m, xi0, h, contact: &body.contact, push: push_term(push), smoothing: 0.0 };
            if problem.sticks_exactly() == Some(true) || solve_fast(&problem, points, bounds, false).is_some() {
                continue;
            }
            let reference = solve_twist(&exact, xi0, push, h);
            let continued = solve_fast(&problem, points, bounds, true);
            stalls += 1;
            let Some(xi) = continued else { continue };
            solved += 1;
            // Within the fast tier's accuracy: its Newton stops at a relative step of 1e-5, and
            // near a kink the error left after that step is of the same order.
            let (d, size) = (xi - reference, reference.component_mul(&m).dot(&reference));
            let relative = (d.component_mul(&m).dot(&d) / size.max(m.x * 1e-18)).sqrt();
            worst = worst.max(relative);
            assert!(relative <= 10.0 * FAST_STEP_TOLERANCE, "xi0 {xi0:?}: continued {xi:?}, exact {reference:?}");
        }
        eprintln!("{solved} of {stalls} stalls solved, worst relative difference {worst:.1e}");
        assert!(stalls >= 20, "only {stalls} stalls of the fast Newton: the cases no longer test the continuation");
        // Most of the few left end at rest from a twist near breakaway; the exact solver decides those.
        assert!(solved * 10 >= stalls * 8, "the continuation solved only {solved} of {stalls} stalls");
    }
}
