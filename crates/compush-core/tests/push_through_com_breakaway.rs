//! A push through the CoM below the breakaway force μ·m·g does not move the payload at all (no
//! creep: the implicit friction step returns exactly zero while the wrench is inside the limit
//! surface); above it the payload translates without turning at (F − μ·m·g)/m.

mod common;

use serde_json::json;

const MASS: f64 = 0.18;
const BREAKAWAY: f64 = 0.12 * MASS * 9.81;

#[test]
fn sub_breakaway_push_does_not_move_the_payload_at_all() {
    for tier in ["grid", "ellipsoid"] {
        for fraction in [0.5, 0.99] {
            let mut sim = common::simulator(json!({"floor": {"tier": tier}}));
            let before = sim.state();
            sim.push(0.0, fraction * BREAKAWAY, 5.0).unwrap();
            let after = sim.state();
            assert_eq!(
                (after.x, after.y, after.theta),
                (before.x, before.y, before.theta),
                "{tier} at {fraction}·breakaway crept"
            );
            assert_eq!((after.vx, after.vy, after.omega), (0.0, 0.0, 0.0), "{tier} at {fraction}·breakaway moves");
        }
    }
}

#[test]
fn above_breakaway_push_translates_at_net_force_over_mass() {
    for tier in ["grid", "ellipsoid"] {
        let mut sim = common::simulator(json!({"floor": {"tier": tier}}));
        let force = 0.4;
        sim.push(0.0, force, 0.5).unwrap();
        let s = sim.state();
        let expected = (force - BREAKAWAY) / MASS;
        let a = s.vx.hypot(s.vy) / s.t;
        assert!((a - expected).abs() <= 0.01 * expected, "{tier}: accelerated at {a} m/s², expected {expected}");
        // Attached at 0°, heading 0 pushes along −x through the centroid (= CoM here).
        assert!(s.vx < 0.0 && s.vy.abs() < 1e-12, "{tier}: moved along ({}, {})", s.vx, s.vy);
        assert!(s.omega.abs() < 1e-12 && s.theta.abs() < 1e-12, "{tier}: turned at {} rad/s", s.omega);
    }
}

#[test]
fn push_through_an_offset_com_does_not_turn_the_payload() {
    // With the CoM offset, the heading through it (from the attachment at 0°) is still a pure
    // translation: the max-entropy pressure field puts the centre of friction at the CoM.
    let com: [f64; 2] = [0.02268, -0.01512];
    for tier in ["grid", "ellipsoid"] {
        let mut sim = common::simulator(json!({"floor": {"tier": tier}, "payload": {"com": com}}));
        let r: [f64; 2] = [0.086, 0.0];
        // Heading from the inward normal (−1, 0), at angle π, towards the CoM, wrapped to ±π.
        let towards = (com[1] - r[1]).atan2(com[0] - r[0]);
        let to_com = (towards - std::f64::consts::PI).sin().atan2((towards - std::f64::consts::PI).cos());
        sim.push(to_com, 0.4, 1.0).unwrap();
        let s = sim.state();
        assert!(s.omega.abs() < 1e-9, "{tier}: push through the CoM turned the payload at {} rad/s", s.omega);
        assert!(s.vx.hypot(s.vy) > 0.1, "{tier}: did not move");
    }
}
