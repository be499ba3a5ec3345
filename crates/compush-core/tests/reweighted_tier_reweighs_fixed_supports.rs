//! The `reweighted` tier fixes its point supports once per shape (a positive rule for the bare
//! underside) and only reweights them at a reset or a floor-map refresh. These tests hold what
//! that must keep: the nodes do not move with the CoM, the CoM, the total friction bound and the
//! centre of friction stay exact, the mass properties agree with the integration grid's, a CoM
//! the nodes cannot carry falls back to the `fast` tier's supports exactly, point masses and the
//! floor map act on the nodes, a push below breakaway sticks, and a seed is one trajectory.
//! Its turning rate against the grid tier is held in `tests/fast_tier_turns_like_the_grid.rs`.

mod common;

use std::sync::Arc;

use compush_core::friction::body::{Body, Contact, GridSolver};
use compush_core::{Episode, Model, Vec2};
use serde_json::{json, Value};

const G: f64 = 9.81;

fn reweighted(preset: &str, patch: Value) -> Arc<Model> {
    let mut p = json!({"floor": {"tier": "reweighted"}});
    common::merge(&mut p, patch);
    Arc::new(Model::new(common::scenario_from(preset, p)).unwrap())
}

fn with_tier(model: &Model, tier: &str) -> Arc<Model> {
    let mut s = model.scenario.clone();
    s.floor.tier = serde_json::from_value(json!(tier)).unwrap();
    Arc::new(Model::new(s).unwrap())
}

/// The contact's supports (from the centroid) and bounds.
fn supports(body: &Body) -> (Vec<Vec2>, Vec<f64>) {
    match &body.contact {
        Contact::Grid { points, bounds, .. } => (points.iter().map(|p| p + body.mass.com).collect(), bounds.clone()),
        other => panic!("not a point-support contact: {other:?}"),
    }
}

#[test]
fn the_nodes_stay_put_and_the_com_weight_and_centre_of_friction_stay_exact() {
    let model = reweighted("paper-sim", json!({}));
    let rule = model.grids.reweighted.as_ref().expect("the reweighted tier prepared no rule");
    assert!(rule.nodes.len() <= 28 && rule.nodes.len() >= 10, "{} nodes", rule.nodes.len());
    let fast = with_tier(&model, "fast");
    let (mass, mu) = (model.scenario.payload.mass, model.scenario.floor.mu);
    for (x, y) in [(0.0, 0.0), (0.02, -0.015), (-0.025, 0.01), (0.0, 0.028)] {
        let com = Vec2::new(x, y);
        let body = model.body(com, "com").unwrap();
        let (points, bounds) = supports(&body);
        assert_eq!(points.len(), rule.nodes.len(), "CoM {com:?}: not the rule's nodes");
        for (p, node) in points.iter().zip(&rule.nodes) {
            assert!((p - node.center).norm() < 1e-15, "CoM {com:?}: a node moved from {:?} to {p:?}", node.center);
        }
        assert!((body.mass.com - com).norm() < 1e-12, "CoM {com:?}: the body's CoM is {:?}", body.mass.com);
        let total: f64 = bounds.iter().sum();
        assert!((total / (mu * mass * G) - 1.0).abs() < 1e-12, "CoM {com:?}: Σ bounds {total}");
        assert!((body.cof - com).norm() < 1e-12, "CoM {com:?}: uniform floor, centre of friction {:?}", body.cof);
        // The fixed rule's inertia against the integration grid's (the fast tier's body).
        let exact = fast.body(com, "com").unwrap().mass.inertia;
        assert!(
            (body.mass.inertia / exact - 1.0).abs() < 0.01,
            "CoM {com:?}: inertia {} against {exact}",
            body.mass.inertia
        );
    }
}

#[test]
fn a_com_the_nodes_do_not_surround_gets_the_fast_tier_s_body_exactly() {
    let model = reweighted("paper-sim", json!({}));
    let rule = model.grids.reweighted.as_ref().unwrap();
    let fast = with_tier(&model, "fast");
    // Walk out along +x until the nodes' hull no longer holds the CoM; the integration grid still does.
    let com = (0..600)
        .map(|k| Vec2::new(0.06 + 0.00005 * k as f64, 0.0))
        .find(|c| rule.max_entropy.weights(*c).is_err())
        .expect("every CoM up to 90 mm fits the nodes' hull");
    assert!(fast.grids.integration_max_entropy.weights(com).is_ok(), "{com:?} is outside the integration grid too");
    let body = model.body(com, "com").unwrap();
    let fast_body = fast.body(com, "com").unwrap();
    // The fast tier's supports, mass and centre of friction, stepped by the reweighted tier's solver.
    let Contact::Grid { solver, .. } = &body.contact else { panic!("CoM {com:?}: not point supports") };
    assert_eq!(*solver, GridSolver::FastContinued, "CoM {com:?}: the fallback is not stepped by the tier's solver");
    assert_eq!(
        (supports(&body), body.mass, body.cof),
        (supports(&fast_body), fast_body.mass, fast_body.cof),
        "CoM {com:?}: the fallback is not the fast tier's body"
    );
    assert!(supports(&body).0.iter().any(|p| rule.nodes.iter().all(|n| (n.center - p).norm() > 1e-9)));
}

#[test]
fn point_masses_move_the_pressure_on_the_nodes_to_the_total_com() {
    // paper-lab carries a 100 g point mass at (60, -40) mm; its floor map off for an exact check.
    let model = reweighted("paper-lab", json!({"floor": {"mu_map": null}}));
    let fast = with_tier(&model, "fast");
    let body_com = Vec2::new(-0.01, 0.012);
    let (body, exact) = (model.body(body_com, "com").unwrap(), fast.body(body_com, "com").unwrap());
    assert_eq!(supports(&body).0.len(), model.grids.reweighted.as_ref().unwrap().nodes.len());
    assert!((body.mass.com - exact.mass.com).norm() < 1e-12, "{:?} against {:?}", body.mass.com, exact.mass.com);
    assert_eq!(body.mass.mass, exact.mass.mass);
    assert!((body.cof - body.mass.com).norm() < 1e-12, "the pressure's mean is not the total CoM");
    let total: f64 = supports(&body).1.iter().sum();
    assert!((total / (model.scenario.floor.mu * body.mass.mass * G) - 1.0).abs() < 1e-12);
    assert!((body.mass.inertia / exact.mass.inertia - 1.0).abs() < 0.01);
}

#[test]
fn a_push_through_the_com_below_breakaway_leaves_the_payload_exactly_at_rest() {
    let breakaway = 0.12 * 0.18 * G;
    for fraction in [0.5, 0.99] {
        let mut sim = common::simulator(json!({"floor": {"tier": "reweighted"}}));
        let before = sim.state();
        sim.push(0.0, fraction * breakaway, 5.0).unwrap();
        let after = sim.state();
        assert_eq!((after.x, after.y, after.theta), (before.x, before.y, before.theta), "{fraction}·breakaway crept");
        assert_eq!((after.vx, after.vy, after.omega), (0.0, 0.0, 0.0), "{fraction}·breakaway moves");
    }
}

#[test]
fn the_same_seed_gives_the_same_trajectory_bit_for_bit_on_the_lab() {
    let model = reweighted("paper-lab", json!({}));
    assert_eq!(common::run_seeded(&model, 5), common::run_seeded(&model, 5), "same seed, different trajectories");
    assert_eq!(
        common::run_seeded(&reweighted("paper-lab", json!({})), 5),
        common::run_seeded(&model, 5),
        "a second model steps differently"
    );
    assert_ne!(common::run_seeded(&model, 5), common::run_seeded(&model, 6), "different seeds, same trajectory");
    assert_ne!(
        common::run_seeded(&model, 5),
        common::run_seeded(&with_tier(&model, "fast"), 5),
        "the reweighted tier reproduced fast's bits"
    );
}

/// On the floor map the nodes carry the map's factor: the centre of friction at reset lands
/// where the integration grid puts it (within a millimetre), a push through the CoM turns the
/// payload, and the friction follows the payload as it moves.
#[test]
fn the_floor_map_acts_on_the_nodes() {
    let patch = json!({"payload": {"point_masses": []}, "task": {"t_check": 30.0}, "pusher": {"speed": 0.03}});
    let model = reweighted("paper-lab", patch);
    let fast = with_tier(&model, "fast");
    for seed in 1..=4 {
        let start = |m: &Arc<Model>| {
            let mut e = Episode::new(Arc::clone(m), seed).unwrap();
            e.reset(Some(seed), Some(Vec2::zeros())).unwrap();
            e
        };
        let (mut e, exact) = (start(&model), start(&fast));
        let cof_start = e.body().cof;
        assert!(cof_start.norm() > 1e-3, "seed {seed}: the map moved the centre of friction only {cof_start:?}");
        let gap = (cof_start - exact.body().cof).norm();
        assert!(gap < 1e-3, "seed {seed}: centre of friction {cof_start:?}, integration grid {:?}", exact.body().cof);
        let mut max_yaw: f64 = 0.0;
        for _ in 0..600 {
            e.step(0.0).unwrap();
            max_yaw = max_yaw.max(e.payload().yaw.abs());
        }
        assert!(
            max_yaw > 3f64.to_radians(),
            "seed {seed}: the map turned the payload by only {}°",
            max_yaw.to_degrees()
        );
        assert!((e.body().cof - cof_start).norm() > 1e-4, "seed {seed}: the friction was not refreshed");
    }
}

/// On a floor map the episode keeps the body's node fields from one refresh to the next (they
/// depend on the CoM only): a reset to another CoM must solve them afresh, so that a used
/// episode's body after the reset, and after the map's refreshes that follow, is bit for bit a
/// fresh episode's. Regression guard for the memo: a stale memo would keep the old CoM's
/// density under the new CoM's mass properties.
#[test]
fn a_reset_to_another_com_on_the_floor_map_solves_the_node_fields_afresh() {
    let model = reweighted("paper-lab", json!({}));
    let (first, second) = (Vec2::new(0.02, -0.01), Vec2::new(-0.015, 0.012));
    let mut used = Episode::new(Arc::clone(&model), 5).unwrap();
    used.reset(Some(5), Some(first)).unwrap();
    for _ in 0..300 {
        used.step(0.4).unwrap();
    }
    let before = used.body().clone();
    used.reset(Some(6), Some(second)).unwrap();
    assert_ne!(before.mass.com, used.body().mass.com, "the reset did not change the CoM");
    let mut fresh = Episode::new(Arc::clone(&model), 6).unwrap();
    fresh.reset(Some(6), Some(second)).unwrap();
    assert_eq!(used.body(), fresh.body(), "the body after the reset");
    for step in 0..600 {
        used.step(-0.3).unwrap();
        fresh.step(-0.3).unwrap();
        assert_eq!(used.body(), fresh.body(), "the body at step {step} after the reset");
    }
}
