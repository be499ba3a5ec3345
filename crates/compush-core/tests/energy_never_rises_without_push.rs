//! Without a push, kinetic energy never rises and the state stays finite, over many random
//! seeded scenes (shapes, CoM offsets, μ fields, tiers, initial twists, time steps). The
//! implicit friction step is a proximal step of a convex dissipation, which is non-expansive in
//! the mass norm; this test guards that property against solver changes, on every tier. It
//! asserts the solver itself: the step applies no energy clamp (no rescaling of the twist when
//! round-off raises the energy), so a solver that added energy would fail here.

mod common;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

#[test]
fn kinetic_energy_never_rises_without_push_over_random_scenes() {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    for scene in 0..60 {
        let tier = ["grid", "ellipsoid", "cubature", "decoupled"][rng.random_range(0..4)];
        // Every other cubature scene on the fast tier (its supports, another solve); the draws
        // stay those of the four exact tiers.
        let tier = if tier == "cubature" && scene % 2 == 1 { "fast" } else { tier };
        let shape = if rng.random::<bool>() {
            json!({"kind": "disk", "radius": rng.random_range(0.03..0.2)})
        } else {
            json!({"kind": "polygon", "vertices": [[0.0, 0.0], [0.2, 0.0], [0.2, 0.06], [0.06, 0.06], [0.06, 0.15], [0.0, 0.15]]})
        };
        let field = if rng.random::<bool>() {
            json!({"kind": "uniform"})
        } else {
            json!({"kind": "halves", "angle_deg": rng.random_range(0.0..360.0), "ratio": rng.random_range(0.3..3.0)})
        };
        let dt = [0.02, 0.01, 0.005, 0.001][rng.random_range(0..4)];
        let mut sim = common::simulator(json!({
            "payload": {"shape": shape, "mass": rng.random_range(0.05..2.0)},
            "floor": {"tier": tier, "mu": rng.random_range(0.05..1.0), "mu_field": field},
            "timing": {"dt_control": 0.02, "dt_physics": dt}
        }));
        let com = [rng.random_range(-0.01..0.01), rng.random_range(-0.01..0.01)];
        // The L-shape's centroid is near its corner; keep the CoM where the shape is.
        if sim.reset(Some(compush_core::Vec2::new(com[0], com[1]))).is_err() {
            sim.reset(None).unwrap();
        }
        sim.set_velocity(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-20.0..20.0))
            .unwrap();
        let h = sim.model().dt_physics();
        let mut energy = sim.kinetic_energy();
        // At most 20 s: the slowest scene (μ 0.05, |v| ≈ 1.4 m/s) stops within 3 s.
        let max_steps = (20.0 / h) as usize;
        for step in 0..max_steps {
            sim.free(h).unwrap();
            let s = sim.state();
            assert!(
                [s.x, s.y, s.theta, s.vx, s.vy, s.omega].iter().all(|v| v.is_finite()),
                "scene {scene} step {step}: non-finite state {s:?}"
            );
            let e = sim.kinetic_energy();
            assert!(e <= energy, "scene {scene} ({tier}) step {step}: energy rose from {energy} to {e}");
            energy = e;
            if e == 0.0 {
                break;
            }
        }
        assert_eq!(energy, 0.0, "scene {scene} ({tier}): not at rest after 20 s");
    }
}
