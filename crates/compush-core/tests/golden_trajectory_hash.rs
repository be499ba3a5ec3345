//! Golden trajectory: a seeded `paper-lab` episode (every noise model on) driven by the scripted
//! binary search hashes to a fixed value. Any change to physics, sensing, slip, attitude, RNG
//! streams or the task changes the hash. When a change is deliberate, update GOLDEN with the
//! printed value AND bump the environment version (v1 → v2): published results are only
//! comparable within one version. The v0 hash must never change (its ids stay registered).
//! v1 bumped it (cubature tier, PI regulator, identified push speed, unbounded rotation
//! observation: docs/fidelity.md); v2 has its own (the spread stop rule, the lab's slip and
//! floor as identified in docs/fidelity.md), and v1's stays. The hash covers x86-64 Linux builds; another libm
//! (sin, cos, exp) may differ in the last bit.

mod common;

use std::sync::Arc;

use compush_core::{Episode, Model, Scenario, Vec2};

/// `fast-push-lab`, the v0 `paper-lab` (`ComPushLab-v0`): unchanged since v0.
const GOLDEN_V0: u64 = 0xd2de_5baa_0a37_4f41;
/// `paper-lab` of v1 (`ComPushLab-v1`): the identified regime (cubature tier, PI regulator).
const GOLDEN_V1: u64 = 0x2fa6_366a_db42_49a1;
/// `paper-lab-v2` (`ComPushLab-v2`): the spread stop rule, no floor map, μ jitter, the
/// identified slip (docs/fidelity.md).
const GOLDEN_V2: u64 = 0xe6ab_9fc7_257b_3e9a;

fn hash_of(preset: &str) -> u64 {
    let model = Arc::new(Model::new(Scenario::preset(preset).unwrap()).unwrap());
    let mut episode = Episode::new(model, 7).unwrap();
    episode.reset(Some(7), Some(Vec2::new(0.0, 0.0))).unwrap();
    let hash = common::run_binary_search(&mut episode, 20_000);
    assert!(episode.is_done(), "the scripted search did not finish on {preset}");
    hash
}

#[test]
fn seeded_v0_lab_episode_matches_the_golden_hash() {
    let hash = hash_of("fast-push-lab");
    assert_eq!(
        hash, GOLDEN_V0,
        "fast-push-lab (ComPushLab-v0) golden trajectory changed: got {hash:#018x}. v0 must stay reproducible: find what changed it."
    );
}

#[test]
fn seeded_v1_lab_episode_matches_the_golden_hash() {
    let hash = hash_of("paper-lab");
    assert_eq!(
        hash, GOLDEN_V1,
        "paper-lab golden trajectory changed: got {hash:#018x}. If the change is deliberate, set GOLDEN_V1 to it and bump the env version (ComPushLab-v1 -> -v2)."
    );
}

#[test]
fn seeded_v2_lab_episode_matches_the_golden_hash() {
    let hash = hash_of("paper-lab-v2");
    assert_eq!(
        hash, GOLDEN_V2,
        "paper-lab-v2 golden trajectory changed: got {hash:#018x}. If the change is deliberate, set GOLDEN_V2 to it and bump the env version (ComPushLab-v2 -> -v3)."
    );
}
