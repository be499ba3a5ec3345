//! Determinism is a contract: one seed gives one trajectory bit for bit, another seed another;
//! and each noise source draws from its own stream, so switching one model off leaves the
//! others' draws unchanged (the occlusion pattern and the yaw noise do not move when wheel
//! slip is turned off, although the trajectory does).

mod common;

use std::sync::Arc;

use compush_core::{Episode, Model, Vec2};
use serde_json::{json, Value};

fn lab(patch: Value) -> Arc<Model> {
    Arc::new(Model::new(common::scenario_from("paper-lab", patch)).unwrap())
}

#[test]
fn same_seed_gives_the_same_trajectory_and_another_seed_another() {
    let model = lab(json!({}));
    assert_eq!(common::run_seeded(&model, 5), common::run_seeded(&model, 5), "same seed, different trajectories");
    assert_ne!(common::run_seeded(&model, 5), common::run_seeded(&model, 6), "different seeds, same trajectory");
}

#[test]
fn reset_without_seed_continues_the_streams_deterministically() {
    let model = lab(json!({"task": {"com_sampling": {"radius": 0.02}}}));
    let run_two = || {
        let mut e = Episode::new(Arc::clone(&model), 9).unwrap();
        let first = common::run_binary_search(&mut e, 500);
        e.reset(None, None).unwrap();
        let com = e.body().mass.com;
        (first, common::run_binary_search(&mut e, 500), com)
    };
    let (a, b) = (run_two(), run_two());
    assert_eq!(a, b);
    let mut fresh = Episode::new(Arc::clone(&model), 9).unwrap();
    fresh.reset(Some(9), None).unwrap();
    assert_ne!(fresh.body().mass.com, a.2, "the second episode redrew the first episode's CoM");
}

/// Per step: the occlusion flag and the yaw noise (measured − true, latency off).
fn sensing_draws(slip_rate: f64) -> (Vec<bool>, Vec<f64>, Vec<f64>) {
    let model = lab(json!({"sensing": {"latency_steps": 0}, "slip": {"rate": slip_rate}}));
    let mut e = Episode::new(model, 21).unwrap();
    e.reset(Some(21), Some(Vec2::new(0.0, 0.0))).unwrap();
    let (mut valid, mut noise, mut yaw) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..1500 {
        e.step(0.3 * (k as f64 * 0.02).sin()).unwrap();
        let m = e.measurement();
        valid.push(m.valid);
        if m.valid {
            noise.push(m.pose.yaw - e.payload().yaw);
        }
        yaw.push(e.payload().yaw);
    }
    (valid, noise, yaw)
}

#[test]
fn turning_slip_off_leaves_the_sensing_draws_unchanged() {
    let (valid_on, noise_on, yaw_on) = sensing_draws(2.0);
    let (valid_off, noise_off, yaw_off) = sensing_draws(0.0);
    assert_ne!(yaw_on, yaw_off, "slip did not change the trajectory: the test proves nothing");
    assert_eq!(valid_on, valid_off, "the occlusion pattern depends on the slip model");
    assert!(valid_on.iter().any(|v| !v), "no occlusion happened: the test proves nothing");
    assert_eq!(noise_on.len(), noise_off.len());
    for (k, (a, b)) in noise_on.iter().zip(&noise_off).enumerate() {
        assert!((a - b).abs() < 1e-12, "yaw noise draw {k} differs: {a} vs {b}");
    }
}
