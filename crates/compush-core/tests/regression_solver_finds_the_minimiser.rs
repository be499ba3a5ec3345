//! The friction step must return the minimiser of its convex problem. Newton alone can stall at
//! a kink of the dissipation (an element of the grid at rest, or the ellipsoid's origin under
//! strong off-axis pushes) and return zero velocity although the payload slides and a moving
//! twist has a lower objective (about 0.5 % of random strong pushes); a stall falls back to a
//! smoothed continuation. This test draws many random steps
//! on both tiers and checks that no small perturbation of the returned twist lowers the
//! objective, zero included.

mod common;

use compush_core::friction::dynamics::{solve_twist, step_objective, Push};
use compush_core::Vec2;
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

#[test]
fn returned_twist_is_a_minimiser_over_random_strong_pushes() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for tier in ["grid", "ellipsoid"] {
        let sim = common::simulator(json!({"floor": {"tier": tier}, "payload": {"com": [0.02, -0.015]}}));
        let body = sim.body().clone();
        let mut worst = 0.0f64;
        for case in 0..400 {
            let xi0 =
                Vector3::new(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2), rng.random_range(-3.0..3.0))
                    * if rng.random::<bool>() { 1.0 } else { 1e-3 };
            let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let heading: f64 = rng.random_range(-1.5..1.5);
            let point = Vec2::new(0.086 * angle.cos(), 0.086 * angle.sin()) - body.mass.com;
            let normal = -Vec2::new(angle.cos(), angle.sin());
            let direction = compush_core::model::rotate(normal, heading);
            let push = Push::Regulated {
                point,
                direction,
                speed: rng.random_range(0.001..0.2),
                gain: 10f64.powf(rng.random_range(-1.0..3.0)),
                max_force: rng.random_range(0.05..2.0),
            };
            let h = [0.02, 0.01, 0.001][case % 3];
            let xi = solve_twist(&body, xi0, push, h);
            let f = step_objective(&body, xi0, push, h, xi);
            let scale = xi.norm().max(xi0.norm()).max(1e-6);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for eps in [1e-3, 1e-6] {
                            let d = Vector3::new(dx as f64, dy as f64, 10.0 * dz as f64) * (eps * scale);
                            let g = step_objective(&body, xi0, push, h, xi + d);
                            let gain = (f - g) / f.abs().max(1e-18);
                            worst = worst.max(gain);
                            assert!(
                                g >= f - 1e-9 * f.abs().max(1e-15),
                                "{tier} case {case}: the twist {xi:?} is not a minimiser: moving by {d:?} lowers the objective from {f} to {g}"
                            );
                        }
                    }
                }
            }
        }
        println!("{tier}: largest relative improvement found by a perturbation: {worst:e}");
    }
}
