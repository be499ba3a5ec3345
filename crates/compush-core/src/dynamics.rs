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
        PayloadState {
            position,
            yaw,
            velocity: Vec2::zeros(),
            omega: 0.0,
        }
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
    Vector3::new(
        direction.x,
        direction.y,
        point.x * direction.y - point.y * direction.x,
    )
}

/// Most Newton iterations per step; the solve is 3-D and converges in a handful.
const MAX_NEWTON: usize = 40;

struct Problem<'a> {
    m: Vector3<f64>,
    xi0: Vector3<f64>,
    h: f64,
    contact: &'a Contact,
    /// Ellipsoid tier: Q with D(ξ) = sqrt(ξᵀ Q ξ).
    q: Matrix3<f64>,
    push: PushTerm,
}

#[derive(Clone, Copy)]
enum PushTerm {
    None,
    Huber {
        a: Vector3<f64>,
        speed: f64,
        gain: f64,
        max_force: f64,
    },
    Linear {
        a: Vector3<f64>,
        force: f64,
    },
}

impl PushTerm {
    /// Potential, its derivative along `a` (minus the force), and curvature.
    fn eval(&self, xi: &Vector3<f64>) -> (f64, Vector3<f64>, Matrix3<f64>) {
        match *self {
            PushTerm::None => (0.0, Vector3::zeros(), Matrix3::zeros()),
            PushTerm::Linear { a, force } => (-force * a.dot(xi), -force * a, Matrix3::zeros()),
            PushTerm::Huber {
                a,
                speed,
                gain,
                max_force,
            } => {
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

    /// The pusher's force on the payload at `ξ = 0`, as a wrench.
    fn wrench_at_rest(&self) -> Vector3<f64> {
        match *self {
            PushTerm::None => Vector3::zeros(),
            PushTerm::Linear { a, force } => a * force,
            PushTerm::Huber {
                a,
                speed,
                gain,
                max_force,
            } => a * (gain * speed).clamp(-max_force, max_force),
        }
    }
}

impl Problem<'_> {
    fn dissipation(&self, xi: &Vector3<f64>) -> f64 {
        match self.contact {
            Contact::Ellipsoid { .. } => xi.dot(&(self.q * xi)).max(0.0).sqrt(),
            Contact::Grid { points, bounds, .. } => points
                .iter()
                .zip(bounds)
                .map(|(r, b)| b * (xi.x - xi.z * r.y).hypot(xi.y + xi.z * r.x))
                .sum(),
        }
    }

    fn objective(&self, xi: &Vector3<f64>) -> f64 {
        let d = xi - self.xi0;
        0.5 * d.component_mul(&self.m).dot(&d)
            + self.h * (self.dissipation(xi) + self.push.eval(xi).0)
    }

    /// Gradient and Hessian of the objective at a twist where it is differentiable; at the
    /// kinks of the grid tier (an element at rest) the zero subgradient and a bounded curvature
    /// are used, which only slows Newton down there.
    fn derivatives(&self, xi: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
        let (_, pg, ph) = self.push.eval(xi);
        let mut grad = (xi - self.xi0).component_mul(&self.m) + pg * self.h;
        let mut hess = Matrix3::from_diagonal(&self.m) + ph * self.h;
        match self.contact {
            Contact::Ellipsoid { .. } => {
                let qx = self.q * xi;
                let d = xi.dot(&qx).max(0.0).sqrt();
                if d > 0.0 {
                    grad += qx * (self.h / d);
                    hess += (self.q - qx * qx.transpose() / (d * d)) * (self.h / d);
                }
            }
            Contact::Grid { points, bounds, .. } => {
                let scale = xi.x.abs() + xi.y.abs() + 0.1 * xi.z.abs();
                let floor = 1e-9 * scale.max(1e-12);
                for (r, b) in points.iter().zip(bounds) {
                    let vx = xi.x - xi.z * r.y;
                    let vy = xi.y + xi.z * r.x;
                    let s = vx.hypot(vy);
                    // J = [[1, 0, -r_y], [0, 1, r_x]]; the element's force is -b·n.
                    if s > 0.0 {
                        let (nx, ny) = (vx / s, vy / s);
                        grad += Vector3::new(nx, ny, -r.y * nx + r.x * ny) * (self.h * b);
                    }
                    // Curvature b (I − n nᵀ) / s through J: the tangent t = (−n_y, n_x).
                    let s_eff = s.max(floor);
                    let (tx, ty) = if s > 0.0 {
                        (-vy / s, vx / s)
                    } else {
                        (0.0, 0.0)
                    };
                    let jt = Vector3::new(tx, ty, -r.y * tx + r.x * ty);
                    hess += jt * jt.transpose() * (self.h * b / s_eff);
                }
            }
        }
        (grad, hess)
    }

    /// Whether `ξ = 0` is the minimiser, decided exactly where the limit surface has a closed
    /// form (ellipsoid) and by the outer bound otherwise (`None`: undecided).
    fn sticks(&self) -> Option<bool> {
        // At ξ = 0 the smooth part's negative gradient, divided by h, is the wrench friction
        // must resist: the applied impulse M ξ₀ / h plus the pusher's force at rest.
        let w = self.xi0.component_mul(&self.m) / self.h + self.push.wrench_at_rest();
        match self.contact {
            Contact::Ellipsoid { .. } => {
                // L = {w : wᵀ Q⁻¹ w ≤ 1}.
                let inv = self.q.try_inverse()?;
                Some(w.dot(&(inv * w)) <= 1.0)
            }
            Contact::Grid {
                f_max,
                m_max_about_com,
                ..
            } => {
                if w.x.hypot(w.y) > *f_max || w.z.abs() > *m_max_about_com {
                    Some(false)
                } else {
                    None
                }
            }
        }
    }
}

/// The ellipsoid tier's `Q`: `D(ξ)² = ξᵀ Q ξ = f²·|v_cof|² + m²·ω²` with `v_cof = u + ω ẑ × c`.
fn ellipsoid_q(f_max: f64, m_max: f64, cof: Vec2) -> Matrix3<f64> {
    let t = Matrix3::new(1.0, 0.0, -cof.y, 0.0, 1.0, cof.x, 0.0, 0.0, 1.0);
    let a = Matrix3::from_diagonal(&Vector3::new(f_max * f_max, f_max * f_max, m_max * m_max));
    t.transpose() * a * t
}

/// Solves one implicit step for the body-frame twist. Returns the new twist.
pub fn solve_twist(body: &Body, xi0: Vector3<f64>, push: Push, h: f64) -> Vector3<f64> {
    let m = Vector3::new(body.mass.mass, body.mass.mass, body.mass.inertia);
    let q = match &body.contact {
        Contact::Ellipsoid { f_max, m_max, cof } => ellipsoid_q(*f_max, *m_max, *cof),
        Contact::Grid { .. } => Matrix3::zeros(),
    };
    let push_term = match push {
        Push::None => PushTerm::None,
        Push::Regulated {
            point,
            direction,
            speed,
            gain,
            max_force,
        } => PushTerm::Huber {
            a: push_row(point, direction),
            speed,
            gain,
            max_force,
        },
        Push::Constant {
            point,
            direction,
            force,
        } => PushTerm::Linear {
            a: push_row(point, direction),
            force,
        },
    };
    let problem = Problem {
        m,
        xi0,
        h,
        contact: &body.contact,
        q,
        push: push_term,
    };
    if problem.sticks() == Some(true) {
        return Vector3::zeros();
    }
    // Start from the explicit prediction without friction (never zero once sliding is possible).
    let mut xi = xi0 + problem.push.wrench_at_rest().component_div(&m) * h;
    if xi == Vector3::zeros() {
        return xi;
    }
    let scale = xi.component_mul(&m).norm() + h * (problem.push.wrench_at_rest().norm() + 1e-300);
    let mut f = problem.objective(&xi);
    for _ in 0..MAX_NEWTON {
        let (grad, hess) = problem.derivatives(&xi);
        if grad.norm() <= 1e-13 * scale {
            break;
        }
        let step = match hess.cholesky() {
            Some(c) => -c.solve(&grad),
            None => -grad.component_div(&m),
        };
        // Backtracking (Armijo) keeps every iterate a descent on the strongly convex objective.
        let slope = grad.dot(&step);
        let mut t = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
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
    let u = Vec2::new(
        c * state.velocity.x + s * state.velocity.y,
        -s * state.velocity.x + c * state.velocity.y,
    );
    let xi0 = Vector3::new(u.x, u.y, state.omega);
    let mut xi = solve_twist(body, xi0, push, h);
    if matches!(push, Push::None) {
        // Guard the non-expansiveness that holds in exact arithmetic against round-off.
        let e0 = xi0
            .component_mul(&Vector3::new(
                body.mass.mass,
                body.mass.mass,
                body.mass.inertia,
            ))
            .dot(&xi0);
        let e1 = xi
            .component_mul(&Vector3::new(
                body.mass.mass,
                body.mass.mass,
                body.mass.inertia,
            ))
            .dot(&xi);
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
