//! The CoM search measures one quantity: how fast the payload turns per unit of push speed
//! when the push line misses the CoM by a moment arm m. Its error is set by the stop rule's
//! acceptance band, |m| < c²·(θ_min/t_check)/v, so a friction tier that gets c wrong near pure
//! translation gets the benchmark's error wrong by the same factor. This file holds the fast
//! tiers to the exact Coulomb patch (the `grid` tier) there:
//!
//! - on the grid tier, a uniform disk's quasi-static turning rate per unit of moment arm tends
//!   to 4v/R² as m → 0 (the limit surface's curvature at the translation pole: ∫p(r·û)² = R²/4);
//! - the `cubature` and `fast` tiers turn within 2 % of the grid tier for |m| ≤ 10 mm and
//!   within 10 % up to R/2, at the study's five CoM positions and attachment points, and on a
//!   rectangle and an L-shape with offset CoMs (`--nocapture` prints each case's worst errors);
//! - the v0 `ellipsoid` tier turns (R/2)²/(2R/3)² = 0.5625 times as fast near translation on a
//!   uniform disk: the documented reason it is no longer the benchmark's tier.
//!
//! Quasi-static twists come from the implicit step's fixed point: iterating `solve_twist` from a
//! twist under a stiff speed regulator until it no longer changes gives the twist at which the
//! floor's friction balances the push wrench, whatever the step length.

use compush_core::friction::dynamics::{solve_twist, Push};
use compush_core::model::rotate;
use compush_core::{Model, Vec2};
use nalgebra::Vector3;
use serde_json::{json, Value};

mod common;

const R: f64 = 0.086;
const SPEED: f64 = 0.01;

fn model(patch: Value) -> Model {
    Model::new(common::scenario(patch)).unwrap()
}

/// Quasi-static (ω, speed of the point along the push) for a push along `direction` at `point`
/// (payload frame, from the centroid) of the model's nominal body.
fn quasi_static_turn(model: &Model, point: Vec2, direction: Vec2) -> (f64, f64) {
    let body = &model.nominal_body;
    let arm_point = point - body.mass.com;
    let push = Push::Regulated { point: arm_point, direction, speed: SPEED, gain: 1e3, max_force: 1e3 };
    let mut xi = Vector3::zeros();
    for _ in 0..400 {
        let next = solve_twist(body, xi, push, 0.5);
        let change = (next - xi).norm();
        xi = next;
        if change <= 1e-13 * xi.norm() {
            break;
        }
    }
    let along = direction.x * (xi.x - xi.z * arm_point.y) + direction.y * (xi.y + xi.z * arm_point.x);
    (xi.z, along)
}

/// The unit push direction through the attachment `point` whose moment arm about `com` is `arm`.
fn direction_with_arm(point: Vec2, inward: Vec2, com: Vec2, arm: f64) -> Option<Vec2> {
    let p = point - com;
    // p × d = |p| sin(θ_d − θ_p) = arm, with d pointing into the shape.
    let ratio = arm / p.norm();
    if ratio.abs() >= 1.0 {
        return None;
    }
    let d = rotate(p.normalize() * -1.0, -ratio.asin());
    let cross = p.x * d.y - p.y * d.x;
    assert!((cross - arm).abs() < 1e-12, "arm {cross} != {arm}");
    (d.dot(&inward) > 0.2).then_some(d)
}

/// Worst relative turning-rate error of `tier` against the grid tier over small and large arms.
fn worst_errors(patch: Value, tier: &str, attachments_deg: &[f64], large_arm: f64) -> (f64, f64) {
    let with_tier = |t: &str| {
        let mut p = patch.clone();
        common::merge(&mut p, json!({ "floor": { "tier": t } }));
        model(p)
    };
    let (fast, grid) = (with_tier(tier), with_tier("grid"));
    let com = grid.nominal_body.mass.com;
    let (mut small, mut large) = (0.0f64, 0.0f64);
    for deg in attachments_deg {
        let (point, inward) = grid.shape.boundary_point(deg.to_radians()).unwrap();
        for arm in [0.5e-3, 2e-3, 5e-3, 10e-3, 0.5 * large_arm, large_arm] {
            for sign in [1.0, -1.0] {
                let Some(d) = direction_with_arm(point, inward, com, sign * arm) else { continue };
                let (w_fast, v_fast) = quasi_static_turn(&fast, point, d);
                let (w_grid, v_grid) = quasi_static_turn(&grid, point, d);
                let error = ((w_fast / v_fast) / (w_grid / v_grid) - 1.0).abs();
                if arm <= 10e-3 {
                    small = small.max(error);
                }
                large = large.max(error);
            }
        }
    }
    (small, large)
}

#[test]
fn grid_tier_turns_at_4v_over_r_squared_per_unit_arm_on_a_uniform_disk() {
    let grid = model(json!({ "floor": { "tier": "grid" } }));
    let (point, inward) = grid.shape.boundary_point(0.0).unwrap();
    for arm in [0.25e-3, 0.5e-3] {
        let d = direction_with_arm(point, inward, Vec2::zeros(), arm).unwrap();
        let (w, v) = quasi_static_turn(&grid, point, d);
        let slope = w / (v * arm);
        let expected = 4.0 / (R * R);
        assert!((slope / expected - 1.0).abs() < 0.015, "arm {arm}: ω/(v·m) = {slope}, 4/R² = {expected}");
    }
}

/// Both tiers held to the grid's turning rate at the study's five CoM positions.
fn tier_turns_like_the_grid_at_the_study_positions(tier: &str) {
    let positions_mm = [(0.0, 0.0), (22.68, -15.12), (18.90, 18.90), (-15.12, 7.56), (-11.34, -17.01)];
    for (x, y) in positions_mm {
        let patch = json!({ "payload": { "com": [x * 1e-3, y * 1e-3] } });
        let (small, large) = worst_errors(patch, tier, &[0.0, 90.0, 180.0], R / 2.0);
        println!(
            "{tier}, CoM ({x}, {y}) mm: {:.3} % for |m| <= 10 mm, {:.3} % up to R/2",
            100.0 * small,
            100.0 * large
        );
        assert!(small <= 0.02, "{tier}, CoM ({x}, {y}) mm: worst error {:.2} % for |m| ≤ 10 mm", 100.0 * small);
        assert!(large <= 0.10, "{tier}, CoM ({x}, {y}) mm: worst error {:.2} % up to R/2", 100.0 * large);
    }
}

/// Both tiers held to the grid's turning rate on a rectangle and an L-shape with offset CoMs.
fn tier_turns_like_the_grid_on_a_rectangle_and_an_l_shape(tier: &str) {
    let rectangle = json!({ "payload": {
        "shape": { "kind": "rectangle", "width": 0.16, "height": 0.10 }, "com": [0.02, -0.01] }, "attachments_deg": [30.0, 120.0] });
    let l_shape = json!({ "payload": {
        "shape": { "kind": "polygon", "vertices": [[0.0, 0.0], [0.15, 0.0], [0.15, 0.07], [0.07, 0.07], [0.07, 0.15], [0.0, 0.15]] },
        "com": [-0.005, -0.004] }, "attachments_deg": [30.0, 120.0] });
    for (name, patch, large_arm) in [("rectangle", rectangle, 0.04), ("L-shape", l_shape, 0.04)] {
        let (small, large) = worst_errors(patch, tier, &[30.0, 120.0, 200.0, 300.0], large_arm);
        println!("{tier}, {name}: {:.3} % for |m| <= 10 mm, {:.3} % up to {large_arm} m", 100.0 * small, 100.0 * large);
        assert!(small <= 0.02, "{tier}, {name}: worst error {:.2} % for |m| ≤ 10 mm", 100.0 * small);
        assert!(large <= 0.10, "{tier}, {name}: worst error {:.2} % up to {large_arm} m", 100.0 * large);
    }
}

#[test]
fn cubature_tier_turns_like_the_grid_at_the_study_positions() {
    tier_turns_like_the_grid_at_the_study_positions("cubature");
}

#[test]
fn cubature_tier_turns_like_the_grid_on_a_rectangle_and_an_l_shape() {
    tier_turns_like_the_grid_on_a_rectangle_and_an_l_shape("cubature");
}

#[test]
fn fast_tier_turns_like_the_grid_at_the_study_positions() {
    tier_turns_like_the_grid_at_the_study_positions("fast");
}

#[test]
fn fast_tier_turns_like_the_grid_on_a_rectangle_and_an_l_shape() {
    tier_turns_like_the_grid_on_a_rectangle_and_an_l_shape("fast");
}

#[test]
fn ellipsoid_tier_turns_too_slowly_near_translation_on_a_uniform_disk() {
    let ellipsoid = model(json!({ "floor": { "tier": "ellipsoid" } }));
    let grid = model(json!({ "floor": { "tier": "grid" } }));
    let (point, inward) = grid.shape.boundary_point(0.0).unwrap();
    let d = direction_with_arm(point, inward, Vec2::zeros(), 0.5e-3).unwrap();
    let (we, ve) = quasi_static_turn(&ellipsoid, point, d);
    let (wg, vg) = quasi_static_turn(&grid, point, d);
    let ratio = (we / ve) / (wg / vg);
    assert!((ratio - 0.5625).abs() < 0.01, "ellipsoid/grid turning ratio {ratio}, expected (3/4)² = 0.5625");
}

#[test]
fn reweighted_tier_turns_like_the_grid_at_the_study_positions() {
    tier_turns_like_the_grid_at_the_study_positions("reweighted");
}

#[test]
fn reweighted_tier_turns_like_the_grid_on_a_rectangle_and_an_l_shape() {
    tier_turns_like_the_grid_on_a_rectangle_and_an_l_shape("reweighted");
}
