//! The `kinematic` pusher drives the attachment point at `pusher.speed` within its documented
//! error bound (delivered force / gain, gain = KINEMATIC_STIFFNESS · m / h), whatever
//! `max_force` says and on either friction tier, also off the CoM; the `constant` pusher
//! delivers exactly min(`max_force`, traction limit): on a push through the CoM the payload
//! accelerates at (F − μmg)/m. Guards `pusher.mode` in `Episode::step` and the solver's
//! handling of an unsaturated stiff regulator (no NaN, no stall).

mod common;

use compush_core::{Episode, Vec2, KINEMATIC_STIFFNESS};
use serde_json::{json, Value};

fn episode(patch: Value) -> Episode {
    // At 30 mm/s (the v0 presets' speed) the point travels far enough in 100 steps to show the bound.
    let mut base = json!({"task": {"t_check": 30.0}, "pusher": {"speed": 0.03}});
    common::merge(&mut base, patch);
    let mut ep = Episode::new(common::model(base), 3).unwrap();
    ep.reset(Some(3), Some(Vec2::zeros())).unwrap();
    ep
}

/// Speed along the heading of the attachment point (body frame, from the CoM) of `ep`.
fn point_speed(ep: &Episode, heading: f64) -> f64 {
    let a = ep.model().attachments[ep.phase()];
    let p = ep.payload();
    let r = compush_core::model::rotate(a.point - ep.body().mass.com, p.yaw);
    let v = p.velocity + Vec2::new(-p.omega * r.y, p.omega * r.x);
    v.dot(&compush_core::model::rotate(a.direction(heading), p.yaw))
}

#[test]
fn kinematic_moves_the_point_at_the_target_speed_within_the_bound() {
    let s = common::scenario(json!({}));
    let (m, h) = (s.payload.mass, s.timing.dt_physics);
    let gain = KINEMATIC_STIFFNESS * m / h;
    let load = s.floor.mu * m * s.floor.gravity;
    for tier in ["ellipsoid", "grid"] {
        // max_force 0.05 N is far below breakaway: the kinematic drive ignores it.
        let mut ep = episode(json!({"pusher": {"mode": "kinematic", "max_force": 0.05}, "floor": {"tier": tier}}));
        for step in 0..100 {
            ep.step(0.0).unwrap();
            if step < 5 {
                continue;
            }
            let err = 0.03 - point_speed(&ep, 0.0);
            // Through the CoM the drive delivers the friction load: error load/gain, below.
            assert!(err >= 0.0 && err <= 1.01 * load / gain, "{tier}: speed error {err} m/s, bound {}", load / gain);
        }
        // Off the CoM the payload turns as it slides; the point still moves at the target.
        let mut ep = episode(json!({"pusher": {"mode": "kinematic"}, "floor": {"tier": tier}}));
        for step in 0..100 {
            ep.step(0.4).unwrap();
            let v = point_speed(&ep, 0.4);
            assert!(v.is_finite(), "{tier}: non-finite state");
            if step >= 5 {
                assert!((v / 0.03 - 1.0).abs() < 1e-4, "{tier}: off-CoM kinematic point speed {v} at step {step}");
            }
        }
        assert!(ep.payload().yaw.abs() > 0.01, "{tier}: the off-CoM push did not turn the payload");
    }
}

#[test]
fn kinematic_does_not_slip() {
    // Every step slips (rate huge) and loses all force: the kinematic drive is unaffected.
    let slip = json!({"slip": {"rate": 1e3, "force_loss": 1.0, "heading_error_deg": 20.0}});
    let mut a = episode(json!({"pusher": {"mode": "kinematic"}}));
    let mut patch = json!({"pusher": {"mode": "kinematic"}});
    common::merge(&mut patch, slip.clone());
    let mut b = episode(patch);
    for _ in 0..50 {
        a.step(0.1).unwrap();
        b.step(0.1).unwrap();
        assert_eq!(a.payload(), b.payload(), "slip acted on the kinematic drive");
    }
    // The same slip stops a force-limited pusher.
    let mut patch = json!({"pusher": {"mode": "regulated"}});
    common::merge(&mut patch, slip);
    let mut c = episode(patch);
    for _ in 0..50 {
        c.step(0.1).unwrap();
    }
    assert!(c.payload().is_at_rest(), "a pusher that lost all force moved the payload");
}

#[test]
fn constant_delivers_exactly_max_force() {
    let s = common::scenario(json!({}));
    let (m, dt) = (s.payload.mass, s.timing.dt_control);
    let load = s.floor.mu * m * s.floor.gravity;
    for force in [0.4, 0.3] {
        let mut ep = episode(json!({"pusher": {"mode": "constant", "max_force": force}}));
        let mut v = Vec::new();
        for _ in 0..50 {
            ep.step(0.0).unwrap();
            v.push(-ep.payload().velocity.x);
        }
        let accel = (v[49] - v[9]) / (40.0 * dt);
        let expected = (force - load) / m;
        assert!((accel / expected - 1.0).abs() < 0.01, "max_force {force}: acceleration {accel} vs {expected} m/s²");
        // It keeps accelerating: no speed target.
        assert!(v.windows(2).all(|w| w[1] > w[0]), "the constant push stopped accelerating");
    }
    // Below breakaway it does not move the payload at all.
    let mut ep = episode(json!({"pusher": {"mode": "constant", "max_force": 0.9 * load}}));
    for _ in 0..50 {
        ep.step(0.0).unwrap();
    }
    assert!(ep.payload().is_at_rest());
    // The traction limit caps it: robot_mass 0.05 kg, wheel_mu 0.5 → 0.245 N < max_force 0.4 N.
    let mut ep = episode(json!({"pusher": {"mode": "constant", "robot_mass": 0.05}}));
    let limit = 0.05 * s.floor.gravity * 0.5;
    let mut v = Vec::new();
    for _ in 0..30 {
        ep.step(0.0).unwrap();
        v.push(-ep.payload().velocity.x);
    }
    let accel = (v[29] - v[9]) / (20.0 * dt);
    assert!((accel / ((limit - load) / m) - 1.0).abs() < 0.01, "traction-limited acceleration {accel}");
}
