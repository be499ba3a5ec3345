//! The `regulated` pusher (PI speed regulator, the default mode) drives the attachment point at
//! its target speed, also at targets below the P-only regulator's breakaway speed
//! F_breakaway/gain; the `proportional` mode keeps its documented flaw: it runs short of the
//! target by the friction load over the gain, and below breakaway the payload never moves.
//! Guards `pusher.mode` in `Episode::step` and in `Simulator::push_regulated`, the integral's
//! update and its anti-windup clamp. Push through the CoM (`paper-sim`, attachment 0°, heading
//! 0, CoM at the centroid): the point moves with the CoM, at −x.

mod common;

use compush_core::{Episode, Vec2};
use serde_json::json;

/// μ·m·g of `paper-sim` [N].
fn friction_load() -> f64 {
    let s = common::scenario(json!({}));
    s.floor.mu * s.payload.mass * s.floor.gravity
}

/// Speeds of the point along the heading (−vₓ) after each of `steps` control steps, with the
/// episode at the end. `t_check` is long so that the stop rule does not end the phase.
fn push_through_com(mode: &str, speed: f64, steps: usize) -> (Vec<f64>, Episode) {
    let model = common::model(json!({"pusher": {"mode": mode, "speed": speed}, "task": {"t_check": 30.0}}));
    let mut ep = Episode::new(model, 1).unwrap();
    ep.reset(Some(1), Some(Vec2::zeros())).unwrap();
    let mut speeds = Vec::with_capacity(steps);
    for _ in 0..steps {
        let out = ep.step(0.0).unwrap();
        assert!(!out.phase_ended, "the phase ended while measuring");
        let p = ep.payload();
        assert!(p.velocity.y.abs() < 1e-12 && p.omega.abs() < 1e-9, "a push through the CoM turned or drifted: {p:?}");
        speeds.push(-p.velocity.x);
    }
    (speeds, ep)
}

#[test]
fn regulated_mode_reaches_each_target_within_one_percent() {
    let dt = common::scenario(json!({})).timing.dt_control;
    // Settling: the integral error shrinks by 1 − dt/T_i = 0.9 per step once the payload
    // slides; 3 s covers breakaway at the lowest target plus 100 steps of that.
    let settle = (3.0 / dt) as usize;
    for target in [0.03, 0.0075, 0.003] {
        let (speeds, ep) = push_through_com("regulated", target, settle + 100);
        for (i, v) in speeds[settle..].iter().enumerate() {
            assert!(
                (v - target).abs() <= 0.01 * target,
                "target {target} m/s: speed {v} m/s at step {} is not within 1 %",
                settle + i
            );
        }
        // In the steady state the integral carries the whole friction load.
        let load = friction_load();
        let integral = ep.pusher().integral();
        assert!((integral / load - 1.0).abs() < 0.01, "target {target}: integral {integral} N vs load {load} N");
    }
}

#[test]
fn proportional_mode_runs_short_by_the_load_over_the_gain_and_sticks_below_breakaway() {
    let s = common::scenario(json!({}));
    let gain = s.pusher.gain;
    let (speeds, _) = push_through_com("proportional", 0.03, 150);
    let v = *speeds.last().unwrap();
    let shortfall = 0.03 - v;
    let expected = friction_load() / gain;
    assert!(shortfall > 0.0, "the proportional regulator reached its target ({v} m/s)");
    assert!((shortfall / expected - 1.0).abs() < 0.1, "shortfall {shortfall} m/s, expected μmg/gain = {expected} m/s");
    // 0.003 m/s · 50 N/(m/s) = 0.15 N is below μmg ≈ 0.21 N: it never breaks away.
    assert!(0.003 * gain < friction_load());
    let (speeds, ep) = push_through_com("proportional", 0.003, 250);
    assert!(speeds.iter().all(|&v| v == 0.0), "the payload moved below breakaway");
    assert!(ep.payload().is_at_rest());
    assert_eq!(ep.payload().position, Vec2::zeros(), "the payload crept below breakaway");
}

#[test]
fn simulator_push_regulated_honours_the_mode() {
    for (mode, target) in [("regulated", 0.0075), ("regulated", 0.003)] {
        let mut sim = common::simulator(json!({"pusher": {"mode": mode, "speed": target}}));
        sim.push_regulated(0.0, 4.0).unwrap();
        let v = -sim.state().vx;
        assert!((v - target).abs() <= 0.01 * target, "{mode} at {target}: simulator speed {v}");
        // Split into calls that do not fall on control steps: the same trajectory.
        let mut split = common::simulator(json!({"pusher": {"mode": mode, "speed": target}}));
        for _ in 0..400 {
            split.push_regulated(0.0, 0.01).unwrap();
        }
        assert_eq!(split.state(), sim.state(), "control steps do not run on across push_regulated calls");
    }
    let mut sim = common::simulator(json!({"pusher": {"mode": "proportional", "speed": 0.003}}));
    sim.push_regulated(0.0, 4.0).unwrap();
    assert_eq!(sim.state().vx, 0.0, "proportional at 0.003 m/s moved in the simulator");
}
