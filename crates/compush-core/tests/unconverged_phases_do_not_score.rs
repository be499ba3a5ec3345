//! A policy that never lets the stop rule accept a line cannot score: the estimate comes from
//! accepted lines only. (Before, on `paper-sim-3pt` with the CoM at the centroid, holding ±90°
//! converged 0 of 3 phases, left three tangents that meet at the centroid by symmetry, and
//! scored an error of 2e-14 mm and a success.)

mod common;

use std::sync::Arc;

use common::scenario_from;
use compush_core::{Episode, Model, Vec2};
use serde_json::json;

#[test]
fn holding_a_tangent_in_every_phase_scores_no_estimate() {
    for heading in [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
        let scenario = scenario_from("paper-sim-3pt", json!({"task": {"phase_time_limit": 10.0}}));
        let error_weight = scenario.reward.error_weight;
        let mut e = Episode::new(Arc::new(Model::new(scenario).unwrap()), 0).unwrap();
        e.reset(Some(0), Some(Vec2::zeros())).unwrap();
        let mut last = None;
        while !e.is_done() {
            last = Some(e.step(heading).unwrap());
        }
        let r = e.result().unwrap();
        assert_eq!(r.phases_converged, 0);
        assert_eq!(r.com_estimate, None, "an estimate from unaccepted lines");
        assert!(!r.success);
        assert_eq!(last.unwrap().reward.error, -error_weight, "the full error penalty");
    }
}

#[test]
fn the_v0_presets_keep_counting_every_line() {
    // `fast-push-3pt` reproduces v0's published numbers, gameable as they were.
    let scenario = scenario_from("fast-push-3pt", json!({"task": {"phase_time_limit": 10.0}}));
    let mut e = Episode::new(Arc::new(Model::new(scenario).unwrap()), 0).unwrap();
    e.reset(Some(0), Some(Vec2::zeros())).unwrap();
    while !e.is_done() {
        e.step(std::f64::consts::FRAC_PI_2).unwrap();
    }
    let r = e.result().unwrap();
    assert_eq!(r.phases_converged, 0);
    assert!(r.com_estimate.is_some(), "v0 intersects the timed-out lines too");
}
