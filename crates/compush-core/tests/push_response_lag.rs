//! `pusher.response`: the delivered push direction follows the commanded heading through a
//! first-order lag (a step change is 1 − e⁻¹ complete after τ) or a rate limit (it turns at
//! exactly max_rate), starts each phase at 0, drives the physics (a lagged episode moves the
//! payload exactly as an unlagged one commanded with the delivered headings), while the
//! observation keeps the commanded heading; and a snapshot taken mid-lag continues bit for bit.

mod common;

use std::sync::Arc;

use compush_core::{Episode, Model, Vec2};
use serde_json::{json, Value};

fn episode(patch: Value, seed: u64) -> Episode {
    let mut ep = Episode::new(common::model(patch), seed).unwrap();
    ep.reset(Some(seed), Some(Vec2::zeros())).unwrap();
    ep
}

#[test]
fn lag_reaches_one_minus_one_over_e_after_tau() {
    let dt = common::scenario(json!({})).timing.dt_control;
    for tau in [0.1, 0.2, 0.5] {
        let mut ep = episode(json!({"pusher": {"response": {"kind": "lag", "time_constant": tau}}}), 1);
        let change = 0.3;
        let mut reached = None;
        for n in 1..=200 {
            let out = ep.step(change).unwrap();
            assert_eq!(out.observation.heading, change, "the observation must keep the commanded heading");
            let fraction = ep.pusher().delivered_heading() / change;
            let exact = -(-(n as f64) * dt / tau).exp_m1();
            assert!((fraction - exact).abs() < 1e-12, "τ {tau}: step {n}: fraction {fraction} vs {exact}");
            if reached.is_none() && fraction >= 1.0 - (-1f64).exp() {
                reached = Some(n as f64 * dt);
            }
        }
        let t = reached.expect("the lag never reached 1 − 1/e");
        assert!((t - tau).abs() <= dt + 1e-12, "τ {tau}: 1 − 1/e reached after {t} s");
    }
}

#[test]
fn rate_limit_turns_at_exactly_max_rate() {
    let dt = common::scenario(json!({})).timing.dt_control;
    let rate_deg = 30.0;
    let step = f64::to_radians(rate_deg) * dt;
    let mut ep = episode(json!({"pusher": {"response": {"kind": "rate_limit", "max_rate_deg": rate_deg}}}), 2);
    for target in [0.3, -0.2] {
        let mut previous = ep.pusher().delivered_heading();
        let mut turning_steps = 0;
        for _ in 0..200 {
            ep.step(target).unwrap();
            let d = ep.pusher().delivered_heading();
            if (target - previous).abs() > step {
                assert!(
                    ((d - previous).abs() - step).abs() < 1e-12
                        && (d - previous).signum() == (target - previous).signum(),
                    "turned by {} rad in a step, limit {step}",
                    d - previous
                );
                turning_steps += 1;
            } else {
                assert_eq!(d, target, "within one step of the target it must arrive");
            }
            previous = d;
        }
        assert!(turning_steps > 10, "the rate limit never acted");
        assert_eq!(ep.pusher().delivered_heading(), target);
    }
}

#[test]
fn the_delivered_heading_drives_the_physics() {
    // Lagged, commanded 0.3, and no-response, commanded the delivered sequence: the same push.
    let mut lagged = episode(json!({"pusher": {"response": {"kind": "lag", "time_constant": 0.3}}}), 4);
    let mut direct = episode(json!({}), 4);
    for _ in 0..150 {
        lagged.step(0.3).unwrap();
        direct.step(lagged.pusher().delivered_heading()).unwrap();
        assert_eq!(lagged.payload(), direct.payload());
    }
    assert!(lagged.payload().yaw.abs() > 1e-3, "the push did not turn the payload");
}

#[test]
fn a_phase_starts_with_the_delivered_heading_and_integral_at_zero() {
    // Heading 0.3° (within heading_tol 0.5°) through the centroid: the stop rule ends the phase.
    let mut ep =
        episode(json!({"pusher": {"mode": "regulated", "response": {"kind": "lag", "time_constant": 0.2}}}), 5);
    let heading = 0.3f64.to_radians();
    let mut ended = false;
    for _ in 0..2000 {
        let before = *ep.pusher();
        let out = ep.step(heading).unwrap();
        if out.phase_ended {
            assert!(before.delivered_heading() > 0.5 * heading && before.integral() > 0.0);
            assert_eq!(ep.pusher().delivered_heading(), 0.0);
            assert_eq!(ep.pusher().integral(), 0.0);
            ended = true;
            break;
        }
    }
    assert!(ended, "the phase never ended");
    assert_eq!(ep.lines()[0].heading, heading, "the line of action must carry the commanded heading");
}

#[test]
fn snapshot_mid_lag_continues_bit_for_bit() {
    let mut s = common::scenario_from("paper-lab", json!({}));
    s.pusher.mode = compush_core::PusherMode::Regulated;
    s.pusher.response = compush_core::PushResponse::Lag { time_constant: 0.4 };
    let model = Arc::new(Model::new(s).unwrap());
    let mut original = Episode::new(Arc::clone(&model), 9).unwrap();
    original.reset(Some(9), Some(Vec2::new(0.01, -0.005))).unwrap();
    let heading = |k: usize| if (k / 40) % 2 == 0 { 0.4 } else { -0.25 };
    for k in 0..130 {
        original.step(heading(k)).unwrap();
    }
    // Mid-lag: the delivered heading is still on its way to the commanded one.
    let d = original.pusher().delivered_heading();
    assert!((d - heading(129)).abs() > 0.01, "not mid-lag: delivered {d}");
    assert!(original.pusher().integral() != 0.0);
    let snapshot = original.snapshot();
    let mut restored = Episode::restore(&snapshot).unwrap();
    let mut on_model = Episode::restore_with_model(model, &snapshot).unwrap();
    assert_eq!(restored.snapshot(), snapshot);
    let (mut ha, mut hb, mut hc) = (common::Fnv::new(), common::Fnv::new(), common::Fnv::new());
    for k in 130..1500 {
        let a = original.step(heading(k)).unwrap();
        let b = restored.step(heading(k)).unwrap();
        let c = on_model.step(heading(k)).unwrap();
        common::hash_step(&mut ha, &original, &a.observation);
        common::hash_step(&mut hb, &restored, &b.observation);
        common::hash_step(&mut hc, &on_model, &c.observation);
        assert_eq!(ha.0, hb.0, "restored episode diverged at step {k}");
        assert_eq!(ha.0, hc.0, "episode restored on the model diverged at step {k}");
        assert_eq!(original.pusher(), restored.pusher());
        if a.terminated {
            break;
        }
    }
    assert_eq!(original.snapshot(), restored.snapshot());
}
