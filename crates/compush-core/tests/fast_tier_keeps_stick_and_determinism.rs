//! The `fast` tier changes how the step is solved, not what it solves, so it keeps the exact
//! tiers' contracts: a push below breakaway leaves the payload exactly at rest (the load factor
//! of its limit surface decides, as on `cubature`), each step's twist is the minimiser of its
//! convex problem, one seed gives one trajectory bit for bit, and `floor.tier` accepts `"fast"`
//! and refuses near misses by name.

mod common;

use std::sync::Arc;

use compush_core::friction::dynamics::{solve_twist, step_objective, Push};
use compush_core::{Episode, LimitSurface, Model, Scenario, Vec2};
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::json;

const MASS: f64 = 0.18;
const BREAKAWAY: f64 = 0.12 * MASS * 9.81;

#[test]
fn a_push_through_the_com_below_breakaway_leaves_the_payload_exactly_at_rest() {
    for fraction in [0.5, 0.99] {
        let mut sim = common::simulator(json!({"floor": {"tier": "fast"}}));
        let before = sim.state();
        sim.push(0.0, fraction * BREAKAWAY, 5.0).unwrap();
        let after = sim.state();
        assert_eq!((after.x, after.y, after.theta), (before.x, before.y, before.theta), "{fraction}·breakaway crept");
        assert_eq!((after.vx, after.vy, after.omega), (0.0, 0.0, 0.0), "{fraction}·breakaway moves");
    }
    // Above breakaway it slides at (F − μmg)/m like the exact tiers.
    let mut sim = common::simulator(json!({"floor": {"tier": "fast"}}));
    sim.push(0.0, 0.4, 0.5).unwrap();
    let s = sim.state();
    let expected = (0.4 - BREAKAWAY) / MASS;
    let a = s.vx.hypot(s.vy) / s.t;
    assert!((a - expected).abs() <= 0.01 * expected, "accelerated at {a} m/s², expected {expected}");
}

/// Random pushes on a payload at rest across the breakaway band: the twist is exactly zero when
/// the limit surface's load factor of the push is clearly below 1, never zero when it is clearly
/// above, and always the minimiser of the step's convex problem.
#[test]
fn pushes_from_rest_stick_exactly_by_the_load_factor_and_give_the_minimiser() {
    let mut rng = ChaCha8Rng::seed_from_u64(24);
    let sim = common::simulator(json!({"floor": {"tier": "fast", "mu": 0.3}, "payload": {"com": [0.02, -0.015]}}));
    let body = sim.body().clone();
    let surface = LimitSurface::new(&body);
    let (mut stuck, mut moved) = (0, 0);
    for case in 0..300 {
        let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let heading: f64 = rng.random_range(-1.5..1.5);
        let point = Vec2::new(0.086 * angle.cos(), 0.086 * angle.sin()) - body.mass.com;
        let direction = compush_core::model::rotate(-Vec2::new(angle.cos(), angle.sin()), heading);
        let max_force = surface.max_force() * rng.random_range(0.3..2.0);
        let push = Push::Regulated { point, direction, speed: 0.02, gain: 1e4, max_force };
        let h = [0.01, 0.001][case % 2];
        let xi = solve_twist(&body, Vector3::zeros(), push, h);
        // The regulator saturates from rest (gain·speed = 200 N ≫ max_force): the load is
        // max_force along the push, (d, p × d)·F.
        let load = [
            direction.x * max_force,
            direction.y * max_force,
            (point.x * direction.y - point.y * direction.x) * max_force,
        ];
        let g = surface.twist(load).load_factor;
        if g < 0.999 {
            assert_eq!(xi, Vector3::zeros(), "case {case}: load factor {g} but the payload moved at {xi:?}");
        }
        if g > 1.001 {
            assert_ne!(xi, Vector3::zeros(), "case {case}: load factor {g} but the payload stuck");
        }
        if xi == Vector3::zeros() {
            stuck += 1;
        } else {
            moved += 1;
        }
        let f = step_objective(&body, Vector3::zeros(), push, h, xi);
        let scale = xi.norm().max(1e-6);
        for d in [Vector3::x(), Vector3::y(), Vector3::z() * 10.0, -Vector3::x(), -Vector3::y(), -Vector3::z() * 10.0] {
            for eps in [1e-2, 1e-4, 1e-7] {
                let other = step_objective(&body, Vector3::zeros(), push, h, xi + d * (eps * scale));
                assert!(
                    other >= f - 1e-9 * f.abs().max(1e-15),
                    "case {case}: {xi:?} is not the minimiser: a step of {eps} lowers {f} to {other}"
                );
            }
        }
    }
    assert!(stuck > 30 && moved > 30, "the band was not crossed ({stuck} stuck, {moved} moved)");
}

fn fast_lab() -> Arc<Model> {
    Arc::new(Model::new(common::scenario_from("paper-lab", json!({"floor": {"tier": "fast"}}))).unwrap())
}

#[test]
fn the_same_seed_gives_the_same_trajectory_bit_for_bit() {
    let model = fast_lab();
    assert_eq!(
        common::run_seeded(&model, 5),
        common::run_seeded(&model, 5),
        "same seed, different trajectories on the fast tier"
    );
    assert_eq!(
        common::run_seeded(&fast_lab(), 5),
        common::run_seeded(&model, 5),
        "a second model of the same scenario steps differently"
    );
    assert_ne!(common::run_seeded(&model, 5), common::run_seeded(&model, 6), "different seeds, same trajectory");
}

#[test]
fn the_fast_tier_is_its_own_trajectory_not_cubature_s() {
    // Opt-in: the preset (cubature) and its fast twin start alike but are different solves.
    let cubature = Arc::new(Model::new(common::scenario_from("paper-lab", json!({}))).unwrap());
    assert_eq!(cubature.scenario.floor.tier, compush_core::spec::FrictionTier::Cubature);
    assert_ne!(
        common::run_seeded(&cubature, 5),
        common::run_seeded(&fast_lab(), 5),
        "the fast tier reproduced cubature's bits: is it wired?"
    );
}

#[test]
fn floor_tier_accepts_fast_and_refuses_near_misses_by_name() {
    let mut s = Scenario::preset("paper-sim").unwrap();
    let mut json = serde_json::to_value(&s).unwrap();
    json["floor"]["tier"] = json!("fast");
    s = serde_json::from_value(json.clone()).unwrap();
    assert_eq!(s.floor.tier, compush_core::spec::FrictionTier::Fast);
    assert!(Model::new(s).is_ok(), "the fast tier's scenario does not build");
    for bad in ["Fast", "fastest", "quick"] {
        json["floor"]["tier"] = json!(bad);
        let err = Scenario::from_json(&json.to_string()).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("floor.tier") && text.contains("fast"),
            "{bad}: the error {text:?} names neither the field nor the tier"
        );
    }
    // Feet on the fast tier: the feet are their own rule, as on cubature.
    let feet = json!({"floor": {"tier": "fast", "support": {"kind": "points", "points": [[0.05, 0.0], [-0.04, 0.05], [-0.04, -0.05]]}}});
    assert!(Model::new(common::scenario(feet)).is_ok(), "the fast tier refuses feet");
}

/// Held headings far off the CoM line (the pushes that pivot the payload about one of its
/// supports, where the fast solver takes its pivot test): the fast tier's pose follows
/// cubature's, the same friction model, to well under a micrometre and a microradian.
#[test]
fn held_headings_that_pivot_the_payload_follow_cubature_s_trajectory() {
    let episode = |tier: &str| {
        let patch = json!({"floor": {"tier": tier}, "task": {"phase_time_limit": 1e5}});
        let model = Arc::new(Model::new(common::scenario_from("paper-sim", patch)).unwrap());
        let mut e = Episode::new(model, 3).unwrap();
        e.reset(Some(3), Some(Vec2::new(0.015, -0.01))).unwrap();
        e
    };
    let (mut fast, mut cubature) = (episode("fast"), episode("cubature"));
    let (mut worst, mut turned, mut steps) = ((0.0f64, 0.0f64), 0.0f64, 0);
    for heading in [0.9, -0.6, 0.3, -0.9, 0.75] {
        for _ in 0..100 {
            if fast.is_done() || cubature.is_done() {
                break;
            }
            fast.step(heading).unwrap();
            cubature.step(heading).unwrap();
            let (a, b) = (fast.payload(), cubature.payload());
            worst = (worst.0.max((a.position - b.position).norm()), worst.1.max((a.yaw - b.yaw).abs()));
            turned = turned.max(b.yaw.abs());
            steps += 1;
        }
    }
    assert!(steps >= 400 && turned > 0.05, "the pushes did not turn the payload ({steps} steps, at most {turned} rad)");
    assert!(
        worst.0 < 1e-6 && worst.1 < 1e-6,
        "the fast tier left cubature's trajectory by {:.3e} m, {:.3e} rad",
        worst.0,
        worst.1
    );
}
