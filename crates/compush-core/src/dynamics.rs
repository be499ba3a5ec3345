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

use crate::body::{Body, Contact};
use crate::geometry::Vec2;

/// Kinematic state of the payload, world frame, of its centre of mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PayloadState {
    /// CoM position [m].
    pub position: Vec2,
    /// Yaw of the payload frame, unwrapped [rad].
    pub yaw: f64,
    /// CoM velocity [m/s].
    pub velocity: Vec2,
    /// Angular velocity [rad/s].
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

    /// Kinetic energy [J] for mass `m` [kg] and inertia `i` [kg·m²].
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
        /// Attachment point relative to the CoM [m].
        point: Vec2,
        /// Unit push direction.
        direction: Vec2,
        /// Target speed of the point along `direction` [m/s].
        speed: f64,
        /// Regulator gain [N/(m/s)].
        gain: f64,
        /// Saturation [N].
        max_force: f64,
    },
    /// A constant force `force` [N] along `direction` (negative pulls).
    Constant {
        /// Attachment point relative to the CoM [m].
        point: Vec2,
        /// Unit direction.
        direction: Vec2,
        /// Force [N].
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

struct Problem<'a> {
    m: Vector3<f64>,
    xi0: Vector3<f64>,
    h: f64,
    contact: &'a Contact,
    push: PushTerm,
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
            PushTerm::Huber { a, speed, gain, max_force } => a * (gain * speed).clamp(-max_force, max_force),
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

impl Problem<'_> {
    fn dissipation(&self, xi: &Vector3<f64>) -> f64 {
        match self.contact {
            Contact::Ellipsoid { q, .. } => xi.dot(&(q * xi)).max(0.0).sqrt(),
            Contact::Grid { points, bounds, .. } => {
                points.iter().zip(bounds).map(|(r, b)| b * element_speed(xi, r).2).sum()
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
            Contact::Grid { points, bounds, .. } => {
                let scale = xi.x.abs() + xi.y.abs() + 0.1 * xi.z.abs();
                let floor = 1e-9 * scale.max(1e-12);
                // Accumulate J^T n b and b t t^T / s in scalars: the 3×3 outer products per
                // element dominate otherwise.
                let (mut g0, mut g1, mut g2) = (0.0, 0.0, 0.0);
                let (mut h00, mut h01, mut h02, mut h11, mut h12, mut h22) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
                for (r, b) in points.iter().zip(bounds) {
                    let (vx, vy, s) = element_speed(xi, r);
                    if s > 0.0 {
                        // J = [[1, 0, -r_y], [0, 1, r_x]]; the element's force is -b·n.
                        let (nx, ny) = (vx / s, vy / s);
                        g0 += b * nx;
                        g1 += b * ny;
                        g2 += b * (-r.y * nx + r.x * ny);
                        // Curvature b (I − n nᵀ) / s through J, with the tangent t = (−n_y, n_x).
                        let (tx, ty) = (-ny, nx);
                        let t2 = -r.y * tx + r.x * ty;
                        let k = b / s.max(floor);
                        h00 += k * tx * tx;
                        h01 += k * tx * ty;
                        h02 += k * tx * t2;
                        h11 += k * ty * ty;
                        h12 += k * ty * t2;
                        h22 += k * t2 * t2;
                    }
                }
                grad += Vector3::new(g0, g1, g2) * self.h;
                hess += Matrix3::new(h00, h01, h02, h01, h11, h12, h02, h12, h22) * self.h;
            }
        }
        (grad, hess)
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
}

/// Solves one implicit step for the body-frame twist, starting Newton from `xi0` (the current
/// twist, which is close to the answer whenever the motion is steady). Returns the new twist.
pub fn solve_twist(body: &Body, xi0: Vector3<f64>, push: Push, h: f64) -> Vector3<f64> {
    let m = Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia);
    let push_term = match push {
        Push::None => PushTerm::None,
        Push::Regulated { point, direction, speed, gain, max_force } => {
            PushTerm::Huber { a: push_row(point, direction), speed, gain, max_force }
        }
        Push::Constant { point, direction, force } => PushTerm::Linear { a: push_row(point, direction), force },
    };
    let problem = Problem { m, xi0, h, contact: &body.contact, push: push_term };
    if problem.sticks() == Some(true) {
        return Vector3::zeros();
    }
    // From rest, start at the explicit prediction without friction (never zero once sliding is
    // possible, since sticks() said it is).
    let mut xi = if xi0 == Vector3::zeros() { problem.push.wrench_at_rest().component_div(&m) * h } else { xi0 };
    if xi == Vector3::zeros() {
        return xi;
    }
    let mut f = problem.objective(&xi);
    for _ in 0..MAX_NEWTON {
        let (grad, hess) = problem.derivatives(&xi);
        let step = match hess.cholesky() {
            Some(c) => -c.solve(&grad),
            None => -grad.component_div(&m),
        };
        let step_norm = step.component_mul(&m).dot(&step);
        let size = xi.component_mul(&m).dot(&xi);
        if step_norm <= STEP_TOLERANCE * STEP_TOLERANCE * size {
            xi += step;
            f = problem.objective(&xi);
            break;
        }
        // Backtracking (Armijo) keeps every iterate a descent on the strongly convex objective.
        let slope = grad.dot(&step);
        let mut t = 1.0;
        let mut accepted = false;
        let relative_step = (step_norm / size).sqrt();
        while t * relative_step > STEP_TOLERANCE {
            let trial = xi + step * t;
            let ft = problem.objective(&trial);
            if ft <= f + 1e-4 * t * slope {
                xi = trial;
                f = ft;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    // The minimiser is zero when no twist beats standing still (exact where sticks() could not
    // decide; Newton only approaches the kink).
    if problem.objective(&Vector3::zeros()) <= f {
        return Vector3::zeros();
    }
    xi
}

/// Advances `state` by one physics step of `h` seconds under `push` (body frame).
pub fn step(state: &mut PayloadState, body: &Body, push: Push, h: f64) {
    let (s, c) = state.yaw.sin_cos();
    // World → body: u = Rᵀ v.
    let u = Vec2::new(c * state.velocity.x + s * state.velocity.y, -s * state.velocity.x + c * state.velocity.y);
    let xi0 = Vector3::new(u.x, u.y, state.omega);
    let mut xi = solve_twist(body, xi0, push, h);
    if matches!(push, Push::None) {
        // Guard the non-expansiveness that holds in exact arithmetic against round-off.
        let e0 = xi0.component_mul(&Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia)).dot(&xi0);
        let e1 = xi.component_mul(&Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia)).dot(&xi);
        if e1 > e0 {
            xi *= (e0 / e1).sqrt();
        }
    }
    let v_new = Vec2::new(c * xi.x - s * xi.y, s * xi.x + c * xi.y);
    state.position += (state.velocity + v_new) * (0.5 * h);
    state.yaw += (state.omega + xi.z) * 0.5 * h;
    state.velocity = v_new;
    state.omega = xi.z;
}
