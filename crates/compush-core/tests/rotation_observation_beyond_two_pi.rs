//! Observation entry 0, the rotation since the phase began, is how an agent measures rotation
//! from a remembered moment (the study's search differences it). Clipped at ±2π, an agent goes
//! blind once a phase has turned the payload a full turn (as on `fast-push-lab`'s 120 s
//! phases). By default it is bounded at 2π rad/s over a whole phase; the `fast-push*` presets
//! (`ComPush-v0`) set `task.rotation_observation_limit` to 2π, the clip their published numbers
//! were measured with.

use std::sync::Arc;

use compush_core::{Episode, Model, Vec2, OBS_HIGH, OBS_LOW};
use serde_json::json;

mod common;

/// Entry 0 after pushing near the tangent for 40 s at 30 mm/s (more than a full turn).
fn rotation_after_a_long_turn(preset: &str) -> (f32, f64, Arc<Model>) {
    let scenario = common::scenario_from(preset, json!({"pusher": {"speed": 0.03}}));
    let model = Arc::new(Model::new(scenario).unwrap());
    let mut episode = Episode::new(Arc::clone(&model), 1).unwrap();
    episode.reset(Some(1), Some(Vec2::zeros())).unwrap();
    let mut obs = [0.0f32; 8];
    for _ in 0..2000 {
        let out = episode.step(1.4).unwrap();
        assert!(!out.phase_ended, "{preset}: the phase ended while the payload was turning");
        obs = out.observation.to_array();
    }
    (obs[0], episode.payload().yaw, model)
}

#[test]
fn v1_reports_rotations_beyond_a_full_turn() {
    let (entry, yaw, model) = rotation_after_a_long_turn("paper-sim");
    assert!(yaw.abs() > 2.5 * std::f64::consts::PI, "the payload turned only {yaw} rad: the test proves nothing");
    assert!(f64::from(entry).abs() > 2.0 * std::f64::consts::PI, "entry 0 = {entry} with the payload at {yaw} rad");
    assert!((f64::from(entry) - yaw).abs() < 1e-3, "entry 0 = {entry} is not the rotation {yaw}");
    let (low, high) = model.observation_bounds();
    let bound = (std::f64::consts::TAU * model.scenario.task.phase_time_limit) as f32;
    assert_eq!((low[0], high[0]), (-bound, bound));
    assert_eq!((OBS_LOW[0], OBS_HIGH[0]), (f32::NEG_INFINITY, f32::INFINITY));
}

#[test]
fn v0_presets_keep_the_clip_at_two_pi() {
    let (entry, yaw, model) = rotation_after_a_long_turn("fast-push");
    assert!(yaw.abs() > 2.5 * std::f64::consts::PI, "the payload turned only {yaw} rad: the test proves nothing");
    let two_pi = 2.0 * std::f32::consts::PI;
    assert_eq!(entry.abs(), two_pi, "entry 0 = {entry} on fast-push");
    let (low, high) = model.observation_bounds();
    assert_eq!((low[0], high[0]), (-two_pi, two_pi));
}
