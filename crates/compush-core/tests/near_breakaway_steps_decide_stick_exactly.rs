//! On the grid tier, a payload at rest pushed just below breakaway is a band the step's cheap
//! stick bounds cannot decide, and Newton only approaches the kink at ξ = 0 (left to Newton,
//! every step would run it to its cap and then the smoothed fallback: ~1600 passes over the
//! grid, 3 ms a step against 20 µs while sliding). The step decides that band by the limit
//! surface's load factor. This test pushes a payload at rest across the whole band, from
//! well inside the limit surface to well outside, and checks that the step's answer is still
//! the minimiser of its convex problem, zero included, and that both answers occur.

mod common;

use compush_core::friction::dynamics::{solve_twist, step_objective, Push};
use compush_core::Vec2;
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

#[test]
fn a_payload_at_rest_near_breakaway_gets_the_minimiser() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for cells in [8, 16] {
        let sim = common::simulator(json!({
            "floor": {"tier": "grid", "mu": 0.3, "grid_cells": cells},
            "payload": {"com": [0.02, -0.015]},
        }));
        let body = sim.body().clone();
        let f_max = compush_core::LimitSurface::new(&body).max_force();
        let (mut stuck, mut moved) = (0, 0);
        for case in 0..300 {
            let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let heading: f64 = rng.random_range(-1.5..1.5);
            let point = Vec2::new(0.086 * angle.cos(), 0.086 * angle.sin()) - body.mass.com;
            let normal = -Vec2::new(angle.cos(), angle.sin());
            let direction = compush_core::model::rotate(normal, heading);
            // Force limits from half to twice the largest friction force: the band where the
            // payload may or may not break loose depending on where and how it is pushed.
            let max_force = f_max * rng.random_range(0.5..2.0);
            let push = Push::Regulated { point, direction, speed: 0.02, gain: 1e4, max_force };
            let h = [0.01, 0.001][case % 2];
            let xi0 = Vector3::zeros();
            let xi = solve_twist(&body, xi0, push, h);
            if xi == Vector3::zeros() {
                stuck += 1;
            } else {
                moved += 1;
            }
            let f = step_objective(&body, xi0, push, h, xi);
            let scale = xi.norm().max(1e-6);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for eps in [1e-2, 1e-4, 1e-7] {
                            let d = Vector3::new(dx as f64, dy as f64, 10.0 * dz as f64) * (eps * scale);
                            let g = step_objective(&body, xi0, push, h, xi + d);
                            assert!(
                                g >= f - 1e-9 * f.abs().max(1e-15),
                                "{cells} cells, case {case}: the twist {xi:?} is not a minimiser: moving by \
                                 {d:?} lowers the objective from {f} to {g}"
                            );
                        }
                    }
                }
            }
        }
        assert!(stuck > 30 && moved > 30, "{cells} cells: the band was not crossed ({stuck} stuck, {moved} moved)");
    }
}
