//! The `decoupled` tier is the study's own reading of its simulation: Coulomb friction in x, y
//! at the CoM and a separate Coulomb friction moment about z, each with exact stick. This file
//! guards what that model implies and what its closed-form step must deliver:
//!
//! - a constant push whose moment about the CoM stays below the rotational friction `m_spin`
//!   slides the payload without turning it at all (ω exactly 0), however far off the CoM the
//!   line is, and a push above it turns it;
//! - the step's twist is the minimiser of the implicit step's objective (no perturbed twist does
//!   better), for the regulated pusher too, where the force is found by a scalar root;
//! - sliding from rest decelerates at μg and spinning at `m_spin / I`, and both stop exactly.

use compush_core::friction::body::Contact;
use compush_core::friction::dynamics::{solve_twist, step_objective, Push};
use compush_core::{Model, Vec2};
use nalgebra::Vector3;
use serde_json::json;

mod common;

fn decoupled() -> Model {
    Model::new(common::scenario(json!({ "floor": { "tier": "decoupled" } }))).unwrap()
}

fn m_spin(model: &Model) -> f64 {
    match model.nominal_body.contact {
        Contact::Decoupled { m_spin, .. } => m_spin,
        _ => panic!("not the decoupled tier"),
    }
}

#[test]
fn a_push_whose_moment_is_below_the_rotational_friction_does_not_turn() {
    let model = decoupled();
    let body = &model.nominal_body;
    let ms = m_spin(&model);
    // Uniform disk: m_spin = μ·m·g·2R/3.
    let expected = 0.12 * 0.18 * 9.81 * 2.0 * 0.086 / 3.0;
    assert!((ms / expected - 1.0).abs() < 2e-3, "m_spin {ms} vs {expected}");
    let force = 0.4;
    let point = Vec2::new(0.086, 0.0);
    for (arm, turns) in [(0.5 * ms / force, false), (0.95 * ms / force, false), (1.2 * ms / force, true)] {
        // Direction (−cos a, sin a)-like: along −x, offset so the moment about the CoM is `arm·force`.
        let direction = Vec2::new(-(1.0 - (arm / 0.086).powi(2)).sqrt(), -arm / 0.086);
        let push = Push::Constant { point, direction, force };
        let mut xi = Vector3::zeros();
        for _ in 0..50 {
            xi = solve_twist(body, xi, push, 0.01);
        }
        assert!(xi.x.hypot(xi.y) > 0.0, "arm {arm}: the payload must slide");
        if turns {
            assert!(xi.z != 0.0, "arm {arm} above m_spin/F: must turn");
        } else {
            assert_eq!(xi.z, 0.0, "arm {arm} below m_spin/F: must not turn at all");
        }
    }
}

#[test]
fn the_closed_form_step_minimises_the_objective() {
    let model = decoupled();
    let body = &model.nominal_body;
    let pushes = [
        Push::Constant {
            point: Vec2::new(0.086, 0.0),
            direction: Vec2::new(-0.9, 0.435_889_894_354_067_4),
            force: 0.4,
        },
        Push::Regulated {
            point: Vec2::new(0.0, 0.086),
            direction: Vec2::new(0.3, -0.953_939_201_416_945_7),
            speed: 0.01,
            gain: 50.0,
            max_force: 0.4,
        },
        Push::Regulated {
            point: Vec2::new(0.0, 0.086),
            direction: Vec2::new(0.0, -1.0),
            speed: 0.003,
            gain: 50.0,
            max_force: 0.4,
        },
        Push::None,
    ];
    let starts = [Vector3::zeros(), Vector3::new(0.01, -0.02, 0.3), Vector3::new(-0.001, 0.0, 0.0)];
    for push in pushes {
        for xi0 in starts {
            let xi = solve_twist(body, xi0, push, 0.01);
            let f = step_objective(body, xi0, push, 0.01, xi);
            for k in 0..3 {
                for delta in [1e-7, -1e-7, 1e-4, -1e-4] {
                    let mut other = xi;
                    other[k] += delta;
                    let g = step_objective(body, xi0, push, 0.01, other);
                    assert!(g >= f - 1e-15 * f.abs().max(1e-12), "{push:?} from {xi0:?}: {other:?} beats {xi:?}");
                }
            }
        }
    }
}

/// Time [s] until a free payload starting with twist `xi` stops exactly, in steps of `h`.
fn time_to_rest(body: &compush_core::friction::body::Body, mut xi: Vector3<f64>, h: f64) -> f64 {
    let mut steps = 0;
    while xi != Vector3::zeros() && steps < 10_000 {
        xi = solve_twist(body, xi, Push::None, h);
        steps += 1;
    }
    steps as f64 * h
}

#[test]
fn sliding_and_spinning_decelerate_separately_and_stop_exactly() {
    let model = decoupled();
    let body = &model.nominal_body;
    let (h, mu_g) = (0.001, 0.12 * 9.81);
    let t = time_to_rest(body, Vector3::new(0.05, 0.0, 0.0), h);
    assert!((t - 0.05 / mu_g).abs() <= 1.5 * h, "slide stopped after {t} s, v0/(μg) = {}", 0.05 / mu_g);
    let t = time_to_rest(body, Vector3::new(0.0, 0.0, 2.0), h);
    let expected = 2.0 * body.mass.inertia / m_spin(&model);
    assert!((t - expected).abs() <= 1.5 * h, "spin stopped after {t} s, ω0·I/m_spin = {expected}");
}
