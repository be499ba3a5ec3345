//! Point supports carry the weight as statics says, and the limit-surface maps invert each other.

mod common;

use common::scenario_from;
use compush_core::friction::body::Contact;
use compush_core::{ConfigError, LimitSurface, Model};
use serde_json::json;

/// Zhou et al.'s triangle (legs 150 mm, CoM at the centroid) on three feet, object frame.
fn triangle_on_feet(feet: serde_json::Value, tier: &str) -> serde_json::Value {
    json!({
        "payload": {"shape": {"kind": "polygon", "vertices": [[-0.05, -0.05], [-0.05, 0.10], [0.10, -0.05]]},
                    "mass": 1.518},
        "floor": {"mu": 0.3, "tier": tier, "support": {"kind": "points", "points": feet}}
    })
}

fn model(patch: serde_json::Value) -> Result<Model, ConfigError> {
    Model::new(scenario_from("paper-sim", patch))
}

fn grid_bounds(m: &Model) -> (Vec<[f64; 2]>, Vec<f64>) {
    match &m.nominal_body.contact {
        Contact::Grid { points, bounds, .. } => (points.iter().map(|p| [p.x, p.y]).collect(), bounds.clone()),
        other => panic!("expected point contacts, got {other:?}"),
    }
}

#[test]
fn three_feet_carry_the_statically_determinate_forces() {
    // Feet (−40, −40), (40, −20), (−40, 80) mm about the CoM. By hand: vertical balance
    // N1 + N2 + N3 = W; moment about y: −0.04 N1 + 0.04 N2 − 0.04 N3 = 0, so N2 = N1 + N3;
    // moment about x: −0.04 N1 − 0.02 N2 + 0.08 N3 = 0, so N1 = N3: (W/4, W/2, W/4).
    let feet = json!([[-0.04, -0.04], [0.04, -0.02], [-0.04, 0.08]]);
    for tier in ["grid", "cubature", "fast"] {
        let m = model(triangle_on_feet(feet.clone(), tier)).unwrap();
        let (points, bounds) = grid_bounds(&m);
        let w = 1.518 * 9.81;
        let expected = [0.25 * 0.3 * w, 0.5 * 0.3 * w, 0.25 * 0.3 * w];
        assert_eq!(points.len(), 3, "{tier}: one contact per foot");
        for (b, e) in bounds.iter().zip(expected) {
            assert!((b - e).abs() < 1e-9 * e, "{tier}: bound {b} against μ·N = {e}");
        }
    }
}

#[test]
fn more_feet_than_three_balance_like_equal_springs() {
    // Four feet at the corners of a 100 mm square, CoM 10 mm off along x: equal springs give a
    // linear load N_i = a + b·x_i (x from the centroid), fixed by balance.
    let patch = json!({
        "payload": {"shape": {"kind": "rectangle", "width": 0.12, "height": 0.12}, "mass": 1.0,
                    "com": [0.01, 0.0]},
        "floor": {"mu": 0.5, "tier": "grid",
                  "support": {"kind": "points", "points": [[0.05, 0.05], [-0.05, 0.05], [-0.05, -0.05], [0.05, -0.05]]}}
    });
    let m = model(patch).unwrap();
    let (points, bounds) = grid_bounds(&m);
    let w = 9.81 * 0.5;
    // Σ N = W; Σ N·(x − 0.01) = 0 with N = a + b·x: 4a = W, b·4·0.0025 = 0.01·W → b = W.
    for (p, b) in points.iter().zip(&bounds) {
        let x = p[0] + m.nominal_body.mass.com.x; // back to the centroid frame
        let expected = w / 4.0 + w * x;
        assert!((b - expected).abs() < 1e-9, "foot at x = {x}: {b} against {expected}");
    }
}

#[test]
fn bad_feet_are_config_errors_naming_the_field() {
    let field = |r: Result<Model, ConfigError>| r.err().and_then(|e| e.field().map(str::to_string));
    // A foot outside the triangle.
    let outside = model(triangle_on_feet(json!([[-0.04, -0.04], [0.09, 0.0], [-0.04, 0.08]]), "grid"));
    assert_eq!(field(outside).as_deref(), Some("floor.support.points[1]"));
    // All the feet on one side of the CoM: the payload tips.
    let tips = model(triangle_on_feet(json!([[-0.04, -0.04], [0.0, -0.04], [-0.04, 0.0]]), "grid"));
    let err = tips.unwrap_err();
    assert_eq!(err.field(), Some("floor.support.points"));
    assert!(err.to_string().contains("tip"), "{err}");
    // Collinear feet.
    let line = model(triangle_on_feet(json!([[-0.04, -0.04], [0.0, -0.04], [0.04, -0.04]]), "grid"));
    assert_eq!(field(line).as_deref(), Some("floor.support.points"));
    // Two feet.
    let two = model(triangle_on_feet(json!([[-0.04, -0.04], [0.04, -0.02]]), "grid"));
    assert_eq!(field(two).as_deref(), Some("floor.support.points"));
    // A CoM sampling disk that reaches past the hull.
    let mut patch = triangle_on_feet(json!([[-0.02, -0.02], [0.0133, -0.0067], [-0.0067, 0.0133]]), "grid");
    patch["task"] = json!({"com_sampling": {"radius": 0.02}});
    assert_eq!(field(model(patch)).as_deref(), Some("task.com_sampling.radius"));
}

fn every_tier_surface(feet: Option<serde_json::Value>) -> Vec<(String, LimitSurface)> {
    ["grid", "cubature", "fast", "ellipsoid", "decoupled"]
        .iter()
        .map(|tier| {
            let patch = match &feet {
                Some(f) => triangle_on_feet(f.clone(), tier),
                None => json!({"floor": {"tier": tier}, "payload": {"com": [0.02, -0.01]}}),
            };
            (tier.to_string(), LimitSurface::new(&model(patch).unwrap().nominal_body))
        })
        .collect()
}

fn angle(a: [f64; 3], b: [f64; 3], rho: f64) -> f64 {
    let a = [a[0], a[1], a[2] * rho];
    let b = [b[0], b[1], b[2] * rho];
    let dot: f64 = (0..3).map(|i| a[i] * b[i]).sum();
    let na = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let nb = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    (dot / (na * nb)).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Loads spread over the sphere (force ~1 N, moment ~ length · 1 N).
fn loads(length: f64) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for i in 0..24 {
        let z = -0.95 + 1.9 * (i as f64 + 0.5) / 24.0;
        let phi = 2.399963 * i as f64;
        let r = (1.0 - z * z).sqrt();
        out.push([r * phi.cos(), r * phi.sin(), z * length]);
    }
    out
}

#[test]
fn wrench_of_the_twist_of_a_load_is_the_load_on_the_surface() {
    let feet = json!([[-0.04, -0.04], [0.04, -0.02], [-0.04, 0.08]]);
    for surfaces in [every_tier_surface(Some(feet)), every_tier_surface(None)] {
        for (tier, ls) in surfaces {
            let l = ls.length();
            for w in loads(l) {
                let motion = ls.twist(w);
                assert!(motion.load_factor > 0.0, "{tier}: {w:?}");
                let back = ls.wrench(motion.twist);
                let on_surface = w.map(|x| x / motion.load_factor);
                if motion.pivots || tier == "decoupled" {
                    // A pivot (or an edge of the cylinder) is a face of the surface: the load
                    // must still be supported by that twist, wᵀξ = D(ξ) on the surface.
                    let power: f64 = (0..3).map(|i| on_surface[i] * motion.twist[i]).sum();
                    assert!((power - ls.dissipation(motion.twist)).abs() < 1e-6, "{tier}: {w:?}");
                } else {
                    let err: f64 = (0..3)
                        .map(|i| (back[i] - on_surface[i]).powi(2) * if i == 2 { 1.0 / (l * l) } else { 1.0 })
                        .sum();
                    assert!(err.sqrt() < 1e-6 * ls.max_force(), "{tier}: {w:?} → {back:?} vs {on_surface:?}");
                }
                // Every load the surface sees, scaled inside, sticks; scaled outside, slides.
                assert!(ls.twist(on_surface.map(|x| x * 0.99)).sticks, "{tier}");
                assert!(!ls.twist(on_surface.map(|x| x * 1.01)).sticks, "{tier}");
            }
        }
    }
}

#[test]
fn twist_of_the_wrench_of_a_twist_is_that_twist() {
    for (tier, ls) in every_tier_surface(None) {
        if tier == "decoupled" {
            continue; // its loads lose the twist's direction within each face
        }
        let l = ls.length();
        for w in loads(l) {
            // Use loads as twist directions too (any direction of (v, ω·l) will do).
            let xi = [w[0] * 0.01, w[1] * 0.01, w[2] / l * 0.01];
            let back = ls.twist(ls.wrench(xi));
            assert!(angle(back.twist, xi, l) < 1e-4, "{tier}: {xi:?} → {:?}", back.twist);
            assert!((back.load_factor - 1.0).abs() < 1e-9, "{tier}: on the surface");
        }
    }
}

#[test]
fn a_symmetric_layout_gives_mirrored_predictions() {
    // Feet symmetric about the x axis on a square payload: a load and its mirror image
    // (f_x, −f_y, −m) give mirrored twists on every tier.
    let patch = |tier: &str| {
        json!({
            "payload": {"shape": {"kind": "rectangle", "width": 0.15, "height": 0.15}, "mass": 1.0},
            "floor": {"mu": 0.4, "tier": tier,
                      "support": {"kind": "points", "points": [[0.05, 0.0], [-0.04, 0.05], [-0.04, -0.05]]}}
        })
    };
    for tier in ["grid", "cubature", "fast", "ellipsoid", "decoupled"] {
        let m = model(patch(tier)).unwrap();
        assert!(m.nominal_body.mass.com.y.abs() < 1e-15);
        let ls = LimitSurface::new(&m.nominal_body);
        for w in loads(ls.length()) {
            let a = ls.twist(w);
            let b = ls.twist([w[0], -w[1], -w[2]]);
            let mirrored = [a.twist[0], -a.twist[1], -a.twist[2]];
            let err = angle(mirrored, b.twist, ls.length());
            assert!(err < 1e-4, "{tier}: {w:?}: {err} deg, pivots {} {}", a.pivots, b.pivots);
            assert!((a.load_factor - b.load_factor).abs() < 1e-9 * a.load_factor.max(1.0), "{tier}");
        }
    }
}

#[test]
fn pure_force_and_pure_spin_meet_the_surface_at_its_extremes() {
    for (tier, ls) in every_tier_surface(Some(json!([[-0.04, -0.04], [0.04, -0.02], [-0.04, 0.08]]))) {
        let mu_w = 0.3 * 1.518 * 9.81;
        assert!((ls.max_force() - mu_w).abs() < 1e-9, "{tier}");
        // Pure translation needs the whole μ·W along the motion (any tier).
        let w = ls.wrench([0.01, 0.0, 0.0]);
        assert!((w[0] - mu_w).abs() < 1e-9 && w[1].abs() < 1e-9, "{tier}: {w:?}");
    }
}

#[test]
fn point_masses_press_where_they_stand_with_plate_and_point_masses() {
    let patch = json!({
        "payload": {"point_masses": [{"mass": 0.1, "position": [0.04, 0.0]}]},
        "floor": {"tier": "grid", "support": {"kind": "plate_and_point_masses"}}
    });
    let m = model(patch).unwrap();
    let (points, bounds) = grid_bounds(&m);
    let com = m.nominal_body.mass.com;
    let mu = m.scenario.floor.mu;
    // The point load: one contact at the weight's position with μ·m·g.
    let k = points.iter().position(|p| ((p[0] + com.x) - 0.04).abs() < 1e-12 && (p[1] + com.y).abs() < 1e-12).unwrap();
    assert!((bounds[k] - mu * 0.1 * 9.81).abs() < 1e-12);
    // The centre of pressure is the total CoM: Σ b·r (from the CoM) = 0.
    let first: f64 = points.iter().zip(&bounds).map(|(p, b)| p[0] * b).sum();
    assert!(first.abs() < 1e-9, "{first}");
}

mod point_pusher {
    use super::*;
    use compush_core::robot::point_pusher::{ComPose, ContactMode, PointPusher};
    use compush_core::Vec2;

    /// A 100 mm square (CoM at its centre) on the max-entropy (uniform) face, cubature tier.
    fn square(contact_mu: f64) -> PointPusher {
        let m = model(json!({
            "payload": {"shape": {"kind": "rectangle", "width": 0.1, "height": 0.1}, "mass": 1.0},
            "floor": {"tier": "cubature"},
            "pusher": {"contact_mu": contact_mu}
        }))
        .unwrap();
        PointPusher::new(&m)
    }

    /// The pusher moves +x from 1 mm outside the left edge (x = −0.05) at height `y` for `travel`.
    fn push(p: &PointPusher, y: f64, travel: f64) -> Vec<(ComPose, ContactMode)> {
        let path: Vec<Vec2> = (0..=100).map(|i| Vec2::new(-0.051 + (travel + 0.001) * i as f64 / 100.0, y)).collect();
        p.replay(ComPose { x: 0.0, y: 0.0, yaw: 0.0 }, &path).unwrap()
    }

    #[test]
    fn a_push_through_the_com_translates_by_the_pushers_travel() {
        let out = push(&square(0.5), 0.0, 0.01);
        let (end, mode) = out.last().unwrap();
        assert_eq!(*mode, ContactMode::Sticking);
        assert!((end.x - 0.01).abs() < 1e-9 && end.y.abs() < 1e-9 && end.yaw.abs() < 1e-8, "{end:?}");
        // Before it reaches the edge the pusher moves freely.
        assert_eq!(out[1].1, ContactMode::Free);
        assert_eq!(out[1].0, ComPose { x: 0.0, y: 0.0, yaw: 0.0 });
    }

    #[test]
    fn an_off_centre_push_turns_the_payload_away_and_a_frictionless_pin_slides() {
        // Pushing +x below the CoM turns the payload counter-clockwise.
        for mu in [0.0, 0.5, 5.0] {
            let out = push(&square(mu), -0.03, 0.01);
            let (end, mode) = out.last().unwrap();
            assert!(end.yaw > 0.0, "mu {mu}: {end:?}");
            if mu == 0.0 {
                assert_eq!(*mode, ContactMode::Sliding, "a frictionless pin cannot hold tangentially");
            }
        }
        // The turn slides the contact point along the edge (−y here); a pin that grips pushes
        // back along +y, whose moment about the CoM opposes the turn: friction at the pin turns
        // the payload less per millimetre than a frictionless pin does, until it sticks; beyond
        // that more friction changes nothing.
        let yaw = |mu: f64| push(&square(mu), -0.03, 0.01).last().unwrap().0.yaw;
        let (y0, y3, y5, y50) = (yaw(0.0), yaw(0.3), yaw(0.5), yaw(5.0));
        assert!(y0 > y3 && y3 > y5, "{y0} {y3} {y5}");
        assert!((y5 - y50).abs() < 1e-8, "{y5} {y50}");
    }

    #[test]
    fn an_endless_or_broken_path_is_refused_not_run() {
        let p = square(0.5);
        let start = ComPose { x: 0.0, y: 0.0, yaw: 0.0 };
        assert!(p.replay(start, &[Vec2::new(0.0, 0.0), Vec2::new(1e6, 0.0)]).is_err(), "a 1000 km path");
        assert!(p.replay(start, &[Vec2::new(0.0, 0.0), Vec2::new(f64::NAN, 0.0)]).is_err());
        assert_eq!(p.replay(start, &[]).unwrap().len(), 0);
    }

    #[test]
    fn a_path_that_starts_inside_the_payload_is_refused() {
        // Regression: a pin placed at the CoM and moved 1 cm along +x "pushed" on the nearest
        // edge from inside and carried the payload 8.6 cm along -x.
        let p = square(0.5);
        let start = ComPose { x: 0.0, y: 0.0, yaw: 0.0 };
        let err = p.replay(start, &[Vec2::new(0.0, 0.0), Vec2::new(0.01, 0.0)]).unwrap_err();
        assert!(err.to_string().contains("path[0]'s depth inside the payload"), "{err}");
        // On the edge (within rounding) and outside are fine.
        let edge = p.replay(start, &[Vec2::new(-0.05, 0.0), Vec2::new(-0.04, 0.0)]).unwrap();
        assert!(edge.last().unwrap().0.x > 0.0, "the pin pushes the payload along +x");
    }

    #[test]
    fn a_sticking_contact_follows_the_pusher() {
        // With a very sticky pin the payload's contact point stays under the pusher: the
        // pusher's end position, seen in the payload frame, is the first contact point.
        let p = square(10.0);
        let out = push(&p, -0.02, 0.01);
        let (end, mode) = *out.last().unwrap();
        assert_eq!(mode, ContactMode::Sticking);
        let pusher = Vec2::new(-0.051 + 0.011, -0.02);
        let local = compush_core::model::rotate(pusher - Vec2::new(end.x, end.y), -end.yaw);
        assert!((local.x + 0.05).abs() < 2e-6 && (local.y + 0.02).abs() < 2e-6, "{local:?}");
    }
}
