//! A uniform-pressure disk spinning in place about its centre decelerates at 4μg/(3R): the
//! friction moment of a uniform disk is μ·m·g·(2R/3) and its inertia m·R²/2. The grid tier
//! integrates the moment over its support elements; within 2 % of the continuum is the bar.

mod common;

use serde_json::json;

fn spin(tier: &str, cells: usize) -> f64 {
    let mut sim = common::simulator(json!({
        "floor": {"tier": tier, "grid_cells": cells},
        "timing": {"dt_control": 0.02, "dt_physics": 0.001}
    }));
    let omega0 = 10.0;
    sim.set_velocity(0.0, 0.0, omega0).unwrap();
    let h = sim.model().dt_physics();
    // Deceleration over the first 0.2 s (well before the stop).
    sim.free(0.2).unwrap();
    let s = sim.state();
    assert!(s.x.abs() < 1e-12 && s.y.abs() < 1e-12, "{tier}: the spinning disk drifted to ({}, {})", s.x, s.y);
    let _ = h;
    (omega0 - s.omega) / s.t
}

#[test]
fn grid_tier_spin_down_matches_4mug_over_3r() {
    let expected = 4.0 * 0.12 * 9.81 / (3.0 * 0.086);
    for cells in [16, 32] {
        let alpha = spin("grid", cells);
        assert!((alpha - expected).abs() <= 0.02 * expected, "grid {cells}: {alpha} rad/s², expected {expected}");
    }
}

#[test]
fn ellipsoid_tier_spin_down_matches_4mug_over_3r() {
    let expected = 4.0 * 0.12 * 9.81 / (3.0 * 0.086);
    let alpha = spin("ellipsoid", 16);
    assert!((alpha - expected).abs() <= 0.02 * expected, "ellipsoid: {alpha} rad/s², expected {expected}");
}

#[test]
fn spinning_disk_comes_to_rest_in_finite_time() {
    let mut sim = common::simulator(json!({"floor": {"tier": "grid"}}));
    sim.set_velocity(0.0, 0.0, 10.0).unwrap();
    let expected = 10.0 / (4.0 * 0.12 * 9.81 / (3.0 * 0.086));
    sim.free(expected * 1.1).unwrap();
    assert_eq!(sim.state().omega, 0.0, "still spinning at {} rad/s", sim.state().omega);
}
