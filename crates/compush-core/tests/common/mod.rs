//! Shared helpers of the integration tests: scenario patches, a scripted search, trajectory hashing.
#![allow(dead_code)]

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

use compush_core::{Episode, Model, Observation, Scenario, Simulator};
use serde_json::Value;

/// Deep-merges `patch` into `base` (objects merge key by key, anything else replaces; a tagged
/// object whose `kind` changes is replaced whole, since its other fields belong to the old kind).
pub fn merge(base: &mut Value, patch: Value) {
    match (base, patch) {
        (Value::Object(b), Value::Object(p)) if p.get("kind").is_none_or(|k| b.get("kind") == Some(k)) => {
            for (k, v) in p {
                merge(b.entry(k).or_insert(Value::Null), v);
            }
        }
        (b, p) => *b = p,
    }
}

/// The named preset with `patch` deep-merged over it.
pub fn scenario_from(preset: &str, patch: Value) -> Scenario {
    let mut base = serde_json::to_value(Scenario::preset(preset).unwrap()).unwrap();
    merge(&mut base, patch);
    serde_json::from_value(base).unwrap()
}

/// `paper-sim` with `patch` deep-merged over it.
pub fn scenario(patch: Value) -> Scenario {
    scenario_from("paper-sim", patch)
}

/// A validated model of `paper-sim` patched.
pub fn model(patch: Value) -> Arc<Model> {
    Arc::new(Model::new(scenario(patch)).unwrap())
}

/// A simulator on `paper-sim` patched.
pub fn simulator(patch: Value) -> Simulator {
    Simulator::new(model(patch))
}

/// The study's binary search (Algorithms 1 and 2), acting on observations only.
#[derive(Clone, Copy)]
pub struct BinarySearch {
    theta_max: f64,
    lower: f64,
    upper: f64,
    heading: f64,
    rotation_at_update: f64,
    phase_fraction: f64,
}

impl BinarySearch {
    /// A search with the study's trigger rotation `theta_max` [rad].
    pub fn new(theta_max: f64) -> Self {
        BinarySearch {
            theta_max,
            lower: -FRAC_PI_2,
            upper: FRAC_PI_2,
            heading: 0.0,
            rotation_at_update: 0.0,
            phase_fraction: 0.0,
        }
    }

    /// Copies another search's memory (bounds, heading, rotation at the last update).
    pub fn clone_from_agent(&mut self, other: &BinarySearch) {
        *self = BinarySearch { ..*other };
    }

    /// The heading to apply after observing `obs`.
    pub fn act(&mut self, obs: &Observation) -> f64 {
        if obs.phase_fraction != self.phase_fraction {
            *self = BinarySearch { phase_fraction: obs.phase_fraction, ..BinarySearch::new(self.theta_max) };
            return self.heading;
        }
        let theta = obs.rotation_since_phase_start - self.rotation_at_update;
        if theta.abs() > self.theta_max {
            if theta > 0.0 {
                self.lower = self.heading;
            } else {
                self.upper = self.heading;
            }
            self.heading = 0.5 * (self.lower + self.upper);
            self.rotation_at_update = obs.rotation_since_phase_start;
        }
        self.heading
    }
}

/// FNV-1a over the bits of a stream of f64 values.
pub struct Fnv(pub u64);

impl Fnv {
    pub fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    pub fn add(&mut self, x: f64) {
        for b in x.to_bits().to_le_bytes() {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Hashes everything an episode exposes after a step: true state, measurement, observation.
pub fn hash_step(h: &mut Fnv, ep: &Episode, obs: &Observation) {
    let p = ep.payload();
    for x in [p.position.x, p.position.y, p.yaw, p.velocity.x, p.velocity.y, p.omega] {
        h.add(x);
    }
    let m = ep.measurement();
    for x in [m.pose.x, m.pose.y, m.pose.yaw, f64::from(u8::from(m.valid))] {
        h.add(x);
    }
    for x in obs.to_array() {
        h.add(f64::from(x));
    }
}

/// A fresh episode of `model` reset with `seed` and the CoM at (−10, 12) mm, searched by the
/// binary search for at most 3000 steps: the hash of its trajectory (the determinism tests').
pub fn run_seeded(model: &Arc<Model>, seed: u64) -> u64 {
    let mut e = Episode::new(Arc::clone(model), seed).unwrap();
    e.reset(Some(seed), Some(compush_core::Vec2::new(-0.01, 0.012))).unwrap();
    run_binary_search(&mut e, 3000)
}

/// Runs the binary search to the end (or `max_steps`), hashing every step.
pub fn run_binary_search(ep: &mut Episode, max_steps: usize) -> u64 {
    let mut agent = BinarySearch::new(ep.model().scenario.task.theta_max_deg.to_radians());
    let mut h = Fnv::new();
    let mut obs = ep.observation();
    for _ in 0..max_steps {
        let heading = agent.act(&obs);
        let out = ep.step(heading).unwrap();
        obs = out.observation;
        hash_step(&mut h, ep, &obs);
        if out.terminated {
            break;
        }
    }
    h.0
}
