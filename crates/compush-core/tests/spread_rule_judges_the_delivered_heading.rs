//! `task.stop_rule = "spread"` (the v2 presets) judges the heading the robot delivers by its
//! span over the window instead of the command's distance from the current one.
//!
//! Two contracts. An agent that holds its headings exactly, on a robot that delivers them at
//! once, is judged the same under both rules: the same steps end the same phases on the same
//! lines, bit for bit, so the scripted agents score as under the v1 rule. And a policy that
//! re-decides its heading every step, jittering by ±0.4° around the line of action (what a
//! learned policy reacting to a noisy rotation rate does), ends its phases under `spread`
//! (a span of at most 2 × 0.5°), where `hold` (within 0.5° of the latest heading) never lets it.

mod common;

use std::sync::Arc;

use common::{hash_step, scenario_from, BinarySearch, Fnv};
use compush_core::{Episode, Model, Vec2};
use serde_json::{json, Value};

fn episode(preset: &str, patch: Value) -> Episode {
    Episode::new(Arc::new(Model::new(scenario_from(preset, patch)).unwrap()), 0).unwrap()
}

/// Runs the binary search on `e` from a reset with `seed` and `com`; returns the hash of every
/// step and the result's lines' headings, durations and error.
fn search(e: &mut Episode, seed: u64, com: Vec2) -> (u64, Vec<(f64, f64, bool)>, Option<f64>) {
    let mut obs = e.reset(Some(seed), Some(com)).unwrap();
    let mut agent = BinarySearch::new(e.model().scenario.task.theta_max_deg.to_radians());
    let mut h = Fnv::new();
    while !e.is_done() {
        let out = e.step(agent.act(&obs)).unwrap();
        h.add(out.reward.total());
        obs = out.observation;
        hash_step(&mut h, e, &obs);
    }
    let r = e.result().unwrap();
    (h.0, r.lines.iter().map(|l| (l.heading, l.duration, l.converged)).collect(), r.error)
}

#[test]
fn held_headings_are_judged_the_same_by_both_rules_bit_for_bit() {
    // In the ideal simulation the binary search holds each heading until the next bisection,
    // whose smallest step here is far above the rules' tolerances.
    let coms = [Vec2::new(0.02268, -0.01512), Vec2::new(-0.01134, -0.01701), Vec2::new(0.0189, 0.0189), Vec2::zeros()];
    for (k, com) in coms.iter().enumerate() {
        let seed = 7 + k as u64;
        let hold = search(&mut episode("paper-sim", json!({"task": {"stop_rule": "hold"}})), seed, *com);
        let spread = search(&mut episode("paper-sim", json!({"task": {"stop_rule": "spread"}})), seed, *com);
        assert_eq!(hold, spread, "CoM {com:?}: the rules judged a held heading differently");
        assert!(hold.1.iter().all(|l| l.2), "CoM {com:?}: a phase did not converge");
    }
}

#[test]
fn under_noise_the_binary_search_ends_the_same_phases_on_nearly_the_same_lines() {
    // In the lab the measured rotation's noise makes the search bisect in ever smaller steps
    // (0.1° and less) near the line, within both rules' tolerances: `hold` records the last
    // command, `spread` the middle of the window's span, a few hundredths of a degree apart.
    let coms = [Vec2::new(0.02268, -0.01512), Vec2::new(-0.01134, -0.01701), Vec2::new(0.0189, 0.0189)];
    for (k, com) in coms.iter().enumerate() {
        let seed = 7 + k as u64;
        let hold = search(&mut episode("paper-lab", json!({"task": {"stop_rule": "hold"}})), seed, *com);
        let spread = search(&mut episode("paper-lab", json!({"task": {"stop_rule": "spread"}})), seed, *com);
        assert_eq!(hold.1.len(), spread.1.len());
        for (h, s) in hold.1.iter().zip(&spread.1) {
            assert_eq!((h.1, h.2), (s.1, s.2), "CoM {com:?}: a phase ended at another time");
            assert!((h.0 - s.0).abs() < 0.1_f64.to_radians(), "CoM {com:?}: lines {} and {}", h.0, s.0);
        }
        let (eh, es) = (hold.2.unwrap(), spread.2.unwrap());
        assert!((eh - es).abs() < 2e-4, "CoM {com:?}: errors {eh} and {es} m");
    }
}

#[test]
fn a_heading_jittering_by_four_tenths_of_a_degree_ends_phases_under_spread_only() {
    // The study's position 1, each phase pushed along the line the binary search accepts there,
    // with ±0.4° of alternating jitter on top: a 0.8° span, 0.8° from the latest heading.
    let com = Vec2::new(0.02268, -0.01512);
    let (_, lines, _) = search(&mut episode("paper-sim", json!({})), 0, com);
    let jitter = 0.4_f64.to_radians();
    let mut ended = Vec::new();
    for rule in ["hold", "spread"] {
        let mut e = episode("paper-sim", json!({"task": {"stop_rule": rule, "phase_time_limit": 20.0}}));
        e.reset(Some(0), Some(com)).unwrap();
        let mut k = 0_u64;
        while !e.is_done() {
            let phase = e.observation().phase_fraction;
            let line = if phase == 0.0 { lines[0].0 } else { lines[1].0 };
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            e.step(line + sign * jitter).unwrap();
            k += 1;
        }
        let r = e.result().unwrap();
        ended.push(r.phases_converged);
        if rule == "spread" {
            for (l, found) in r.lines.iter().zip(&lines) {
                // The line recorded is the middle of the delivered heading's span: the line the
                // jitter is centred on.
                assert!((l.heading - found.0).abs() < 1e-12, "{} vs {}", l.heading, found.0);
            }
        }
    }
    assert_eq!(ended, [0, 2], "phases ended under hold and under spread");
}

#[test]
fn spread_waits_for_a_lagging_robot_to_deliver_the_heading() {
    // With a 2 s lag in the delivered push direction, `hold` accepted commanded headings the
    // robot had not reached yet, so the lines it recorded were never pushed along (here they
    // came out parallel: no estimate); `spread` accepts once the delivered heading spans less
    // than 2·heading_tol over the window, and records that heading.
    let com = Vec2::new(0.0189, 0.0189);
    let lag = json!({"kind": "lag", "time_constant": 2.0});
    let mut errors = Vec::new();
    for rule in ["hold", "spread"] {
        let mut e = episode("paper-sim", json!({"task": {"stop_rule": rule}, "pusher": {"response": lag}}));
        let (_, lines, error) = search(&mut e, 0, com);
        assert!(lines.iter().all(|l| l.2), "{rule}: every phase converges");
        errors.push(error);
    }
    assert!(errors[0].is_none_or(|x| x > 0.02), "hold: error {:?} m", errors[0]);
    assert!(errors[1].is_some_and(|x| x < 0.015), "spread: error {:?} m", errors[1]);
}
