//! Golden trajectory: a seeded `paper-lab` episode (every noise model on) driven by the scripted
//! binary search hashes to a fixed value. Any change to physics, sensing, slip, attitude, RNG
//! streams or the task changes the hash. When a change is deliberate, update GOLDEN with the
//! printed value AND bump the environment version (`ComPush-v0` → `-v1`): published results
//! are only comparable within one version. The hash covers x86-64 Linux builds; another libm
//! (sin, cos, exp) may differ in the last bit.

mod common;

use std::sync::Arc;

use compush_core::{Episode, Model, Scenario, Vec2};

const GOLDEN: u64 = 0xd2de_5baa_0a37_4f41;

#[test]
fn seeded_paper_lab_episode_matches_the_golden_hash() {
    let model = Arc::new(Model::new(Scenario::preset("paper-lab").unwrap()).unwrap());
    let mut episode = Episode::new(model, 7).unwrap();
    episode.reset(Some(7), Some(Vec2::new(0.0, 0.0))).unwrap();
    let hash = common::run_binary_search(&mut episode, 20_000);
    assert!(episode.is_done(), "the scripted search did not finish");
    assert_eq!(
        hash, GOLDEN,
        "paper-lab golden trajectory changed: got {hash:#018x}. If the change is deliberate, set GOLDEN to it and bump the env version."
    );
}
