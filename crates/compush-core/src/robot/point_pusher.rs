//! A point pusher that touches the payload's edge and may slide along it: quasi-static replay of a pusher path.
//!
//! The rotary joint of the environments holds one point of the payload. A point pusher (a pin
//! on a robot arm, as in Zhou et al.'s experiments) only touches: it pushes along the edge's
//! normal, can leave, and slides along the edge when the force it needs would leave the contact's
//! friction cone (Coulomb, coefficient `pusher.contact_mu`). Slow pushes are quasi-static: the
//! pusher's load lies on the limit surface, and the motion is the surface's normal there.
//! Per step this is the motion cone of Mason (1986) and Lynch & Mason (1996): the loads the
//! contact can transmit are `(f, c × f)` for `f` in the friction cone at the contact point `c`;
//! if the pusher's motion lies in the cone of contact-point velocities those loads produce, the
//! contact sticks (the payload's contact point follows the pusher); otherwise the load is on the
//! cone's edge on the side of the slip and the pusher slides along the edge.
//!
//! The path is the pusher's position in the world; the pose is the CoM's position \[m\] and the
//! payload frame's yaw \[rad\] in the world. Inertia is neglected (Zhou et al.'s pushes move at
//! 2.5 mm/s against 3–5 N of friction), so only the path, not its timing, matters, and μ of the
//! floor cancels.

use crate::friction::limit_surface::LimitSurface;
use crate::geometry::Vec2;
use crate::model::{rotate, Model};
use crate::spec::{ConfigError, SimError};

/// Longest pusher displacement of one quasi-static step \[m\]; longer path segments are split.
/// At 0.1 mm per step a 16 mm push takes 160 steps and the end pose is converged to well below
/// the data's millimetre (halving it moves Zhou et al.'s replays by under 0.01 mm).
pub const MAX_STEP: f64 = 1e-4;

/// How far inside the payload a replay's first path point may lie and still count as in
/// contact with the edge \[m\]: the real pushes' logged pin starts up to a few micrometres
/// inside their objects, and 1 mm is the motion capture's resolution there.
pub const START_INSIDE_TOLERANCE: f64 = 1e-3;

/// Most quasi-static steps one replay may take (a path of 1 km at [`MAX_STEP`]); keeps a call
/// bounded whatever path it is given.
pub const MAX_REPLAY_STEPS: f64 = 1e7;

/// Most root-finding steps on the force angle inside the friction cone when the contact sticks.
const CONE_BISECTIONS: usize = 100;

/// Pose of the payload's CoM in the world frame: the point the quasi-static replay moves (its
/// limit surface is about the CoM), where [`CentroidPose`](crate::geometry::CentroidPose)
/// holds the frame origin that motion capture tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ComPose {
    /// CoM x \[m\].
    pub x: f64,
    /// CoM y \[m\].
    pub y: f64,
    /// Yaw of the payload frame \[rad\].
    pub yaw: f64,
}

/// What the contact did during a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactMode {
    /// The pusher did not press on the payload.
    Free,
    /// The payload's contact point followed the pusher.
    Sticking,
    /// The pusher slid along the edge (the load on the friction cone's edge).
    Sliding,
}

/// A point pusher against one payload: its limit surface, its outline and the contact friction.
#[derive(Debug, Clone)]
pub struct PointPusher {
    surface: LimitSurface,
    /// Outline vertices from the CoM, payload frame, counter-clockwise.
    outline: Vec<Vec2>,
    contact_mu: f64,
}

impl PointPusher {
    /// The point pusher for `model`'s payload with its nominal CoM (`payload.com` and the point
    /// masses) and `pusher.contact_mu`.
    pub fn new(model: &Model) -> PointPusher {
        let com = model.nominal_body.mass.com;
        let outline = model.shape.outline().vertices().iter().map(|v| v - com).collect();
        PointPusher {
            surface: LimitSurface::new(&model.nominal_body),
            outline,
            contact_mu: model.scenario.pusher.contact_mu,
        }
    }

    /// The same pusher with another contact friction coefficient (≥ 0, finite).
    pub fn with_contact_mu(mut self, contact_mu: f64) -> Result<PointPusher, ConfigError> {
        crate::spec::check::non_negative("pusher.contact_mu", contact_mu, "")?;
        self.contact_mu = contact_mu;
        Ok(self)
    }

    /// The limit surface it pushes against.
    pub fn surface(&self) -> &LimitSurface {
        &self.surface
    }

    /// Moves the pusher along `path` (world positions \[m\]) from the payload at `start`, and
    /// returns the pose after each path point (the first is `start`, the pusher placed there)
    /// and the contact mode of the segment that ended there (`Free` for the first). A path
    /// needing more than [`MAX_REPLAY_STEPS`] steps, or with a non-finite point, is refused.
    ///
    /// The path must start outside the payload at `start`, or on its edge (at most
    /// [`START_INSIDE_TOLERANCE`] inside): a pin deeper inside pushes on no edge.
    pub fn replay(&self, start: ComPose, path: &[Vec2]) -> Result<Vec<(ComPose, ContactMode)>, SimError> {
        self.replay_interruptible(start, path, &mut || false)
    }

    /// [`PointPusher::replay`], asking `interrupt` every 4096 steps whether to stop (a replay
    /// may take 1e7 steps, seconds of work): when it returns true the replay ends with
    /// [`SimError::Interrupted`].
    pub fn replay_interruptible(
        &self,
        start: ComPose,
        path: &[Vec2],
        interrupt: &mut dyn FnMut() -> bool,
    ) -> Result<Vec<(ComPose, ContactMode)>, SimError> {
        if path.iter().any(|p| !(p.x.is_finite() && p.y.is_finite()))
            || !(start.x.is_finite() && start.y.is_finite() && start.yaw.is_finite())
        {
            return Err(SimError::NonFinite { what: "path or start", value: f64::NAN });
        }
        let steps: f64 = path.windows(2).map(|w| ((w[1] - w[0]).norm() / MAX_STEP).ceil().max(1.0)).sum();
        if steps > MAX_REPLAY_STEPS {
            return Err(SimError::OutOfRange {
                what: "path length",
                value: steps * MAX_STEP,
                range: format!(
                    "at most {} m ({MAX_REPLAY_STEPS:e} steps of {MAX_STEP} m)",
                    MAX_REPLAY_STEPS * MAX_STEP
                ),
            });
        }
        let mut out = Vec::with_capacity(path.len());
        let mut pose = start;
        if path.is_empty() {
            return Ok(out);
        }
        // A pin placed inside the payload has no edge it is pushing on: the nearest edge's
        // "contact" moved the payload the wrong way (a path from the CoM along +x carried the
        // payload 8.6 cm along −x). The replay starts outside the payload or on its edge.
        let first = rotate(path[0] - Vec2::new(start.x, start.y), -start.yaw);
        if let Some((_, depth)) = self.penetration(first) {
            if depth > START_INSIDE_TOLERANCE {
                return Err(SimError::OutOfRange {
                    what: "path[0]'s depth inside the payload at `start` [m]",
                    value: depth,
                    range: format!(
                        "[0, {START_INSIDE_TOLERANCE:e}] (a pin deeper inside pushes on no edge: start the path \
                         outside the payload or on its edge)"
                    ),
                });
            }
        }
        out.push((pose, ContactMode::Free));
        let mut taken = 0usize;
        for k in 1..path.len() {
            let (a, b) = (path[k - 1], path[k]);
            let n = ((b - a).norm() / MAX_STEP).ceil().max(1.0) as usize;
            let mut mode = ContactMode::Free;
            for i in 0..n {
                taken += 1;
                if taken % 4096 == 0 && interrupt() {
                    return Err(SimError::Interrupted);
                }
                let from = a + (b - a) * (i as f64 / n as f64);
                let to = a + (b - a) * ((i + 1) as f64 / n as f64);
                let (next, m) = self.step(pose, from, to);
                pose = next;
                // A segment reports the strongest thing that happened in it.
                mode = match (mode, m) {
                    (ContactMode::Sliding, _) | (_, ContactMode::Sliding) => ContactMode::Sliding,
                    (ContactMode::Sticking, _) | (_, ContactMode::Sticking) => ContactMode::Sticking,
                    _ => ContactMode::Free,
                };
            }
            out.push((pose, mode));
        }
        Ok(out)
    }

    /// One quasi-static step: the pusher moves from `from` to `to` (world \[m\]) against the
    /// payload at `pose`; returns the new pose and what the contact did.
    pub fn step(&self, pose: ComPose, from: Vec2, to: Vec2) -> (ComPose, ContactMode) {
        let com = Vec2::new(pose.x, pose.y);
        let c = rotate(from - com, -pose.yaw);
        let d = rotate(to - from, -pose.yaw);
        let end = c + d;
        // The edge nearest the pusher's end point, and how far the pusher would sink past it.
        let Some((normal, depth)) = self.penetration(end) else {
            return (pose, ContactMode::Free);
        };
        if depth <= 0.0 {
            return (pose, ContactMode::Free);
        }
        let tangent = Vec2::new(-normal.y, normal.x);
        // The contact point: the pusher's end point pulled back onto the edge.
        let contact = end - normal * depth;
        let cone = self.contact_mu.atan();
        // For a force angle φ from the normal: the twist its load produces, scaled so the
        // payload's contact point moves `depth` along the normal (the pusher stays on the edge),
        // and the slip of the pusher along the edge relative to that point.
        let motion = |phi: f64| -> Option<([f64; 3], f64)> {
            let f = normal * phi.cos() + tangent * phi.sin();
            let w = [f.x, f.y, contact.x * f.y - contact.y * f.x];
            let xi = self.surface.twist(w).twist;
            let u = Vec2::new(xi[0] - xi[2] * contact.y, xi[1] + xi[2] * contact.x);
            let un = u.dot(&normal);
            if un.is_nan() || un <= 0.0 {
                return None;
            }
            let k = depth / un;
            let slip = tangent.dot(&(d - u * k));
            Some(([xi[0] * k, xi[1] * k, xi[2] * k], slip))
        };
        // Where a cone edge is so tangential that the payload's contact point would not move
        // into the pusher, the usable part of the cone ends at the angle where it just does:
        // there the slip goes to ∓∞, so that edge still brackets the sticking angle.
        let edge = |sign: f64| -> Option<([f64; 3], f64)> {
            if let Some(m) = motion(sign * cone) {
                return Some(m);
            }
            let (mut ok, mut bad) = (0.0, sign * cone);
            let mut found = motion(0.0)?;
            for _ in 0..CONE_BISECTIONS {
                let mid = 0.5 * (ok + bad);
                match motion(mid) {
                    Some(m) => {
                        ok = mid;
                        found = m;
                    }
                    None => bad = mid,
                }
            }
            Some(found)
        };
        let (Some(left), Some(right)) = (edge(1.0), edge(-1.0)) else {
            return (pose, ContactMode::Free);
        };
        // More force along +t drags the contact point further along +t: slip falls with φ.
        let slid = |slip: f64| if slip != 0.0 { ContactMode::Sliding } else { ContactMode::Sticking };
        let (xi, mode) = if left.1 >= 0.0 {
            (left.0, slid(left.1))
        } else if right.1 <= 0.0 {
            (right.0, slid(right.1))
        } else {
            // Illinois (regula falsi that halves a stale end's value): the slip is smooth and
            // monotone in φ, so this takes a handful of solves where bisection takes dozens.
            let (mut lo, mut hi) = ((-cone, right.1), (cone, left.1));
            let mut best = left.0;
            let mut stale = 0i8;
            for _ in 0..CONE_BISECTIONS {
                // Bisect while the ends' slips differ by orders of magnitude (near a cone edge
                // where the contact point barely moves into the pusher the slip is huge), where
                // regula falsi would crawl.
                let ratio = lo.1.abs() / hi.1.abs();
                let secant = (lo.0 * hi.1 - hi.0 * lo.1) / (hi.1 - lo.1);
                let mid = if (1e-2..=1e2).contains(&ratio) && secant > lo.0 && secant < hi.0 {
                    secant
                } else {
                    0.5 * (lo.0 + hi.0)
                };
                let Some((xi, slip)) = motion(mid) else { break };
                best = xi;
                if slip.abs() <= 1e-15 * d.norm() || hi.0 - lo.0 <= 1e-13 {
                    break;
                }
                if slip > 0.0 {
                    lo = (mid, slip);
                    if stale == -1 {
                        hi.1 *= 0.5;
                    }
                    stale = -1;
                } else {
                    hi = (mid, slip);
                    if stale == 1 {
                        lo.1 *= 0.5;
                    }
                    stale = 1;
                }
            }
            (best, ContactMode::Sticking)
        };
        (advance(pose, xi), mode)
    }

    /// For a point `p` (from the CoM, payload frame) inside the outline: the inward normal of
    /// the nearest edge and the depth of `p` past it; `None` when `p` is outside the outline.
    fn penetration(&self, p: Vec2) -> Option<(Vec2, f64)> {
        let n = self.outline.len();
        let mut inside = false;
        let mut best: Option<(f64, Vec2)> = None;
        for k in 0..n {
            let (a, b) = (self.outline[k], self.outline[(k + 1) % n]);
            // Even–odd rule for containment.
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
                inside = !inside;
            }
            let e = b - a;
            let t = ((p - a).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
            let dist = (p - (a + e * t)).norm();
            if best.is_none_or(|(d, _)| dist < d) {
                // Counter-clockwise outline: the interior is to the left of each edge.
                best = Some((dist, Vec2::new(-e.y, e.x) / e.norm()));
            }
        }
        if !inside {
            return None;
        }
        best.map(|(d, normal)| (normal, d))
    }
}

/// The pose after the body displacement twist `xi` (CoM, payload frame): the exact SE(2)
/// exponential, as in Zhou et al.'s data (`c₁ = c₀ + R(θ₀)·[a·ξ₁ − b·ξ₂, b·ξ₁ + a·ξ₂]` with
/// `a = sin φ/φ`, `b = (1 − cos φ)/φ`, `φ = ξ₃`).
fn advance(pose: ComPose, xi: [f64; 3]) -> ComPose {
    let phi = xi[2];
    let (a, b) =
        if phi.abs() < 1e-9 { (1.0 - phi * phi / 6.0, phi / 2.0) } else { (phi.sin() / phi, (1.0 - phi.cos()) / phi) };
    let body = Vec2::new(a * xi[0] - b * xi[1], b * xi[0] + a * xi[1]);
    let world = rotate(body, pose.yaw);
    ComPose { x: pose.x + world.x, y: pose.y + world.y, yaw: pose.yaw + phi }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_rotation_exponential_matches_the_closed_form() {
        let p = ComPose { x: 0.0, y: 0.0, yaw: 0.3 };
        let near = advance(p, [0.01, 0.002, 1e-10]);
        let at = advance(p, [0.01, 0.002, 2e-9]);
        assert!((near.x - at.x).abs() < 1e-12 && (near.y - at.y).abs() < 1e-12);
    }
}
