//! A uniform disk that slides and spins at once stops both motions at the same instant, whatever
//! the initial ratio (Farkas, Bartels, Unger & Weidman 2003, "Frictional coupling between
//! sliding and spinning motion", PRL 90). Friction couples them: a spinning disk slides further
//! and a sliding disk spins longer than either alone. The grid tier must show this (within 2 %);
//! an uncoupled model (force and moment saturating separately) stops them at different times.

mod common;

use serde_json::json;

fn stop_times(v0: f64, omega0: f64) -> (f64, f64) {
    let mut sim = common::simulator(json!({
        "floor": {"tier": "grid", "grid_cells": 32},
        "timing": {"dt_control": 0.02, "dt_physics": 0.0005}
    }));
    sim.set_velocity(v0, 0.0, omega0).unwrap();
    let h = sim.model().dt_physics();
    let (mut t_slide, mut t_spin) = (None, None);
    for _ in 0..200_000 {
        sim.free(h).unwrap();
        let s = sim.state();
        if t_slide.is_none() && s.vx.hypot(s.vy) <= 1e-3 * v0 {
            t_slide = Some(s.t);
        }
        if t_spin.is_none() && s.omega.abs() <= 1e-3 * omega0 {
            t_spin = Some(s.t);
        }
        if t_slide.is_some() && t_spin.is_some() {
            break;
        }
    }
    (t_slide.expect("never stopped sliding"), t_spin.expect("never stopped spinning"))
}

#[test]
fn sliding_and_spinning_stop_at_the_same_instant() {
    let radius = 0.086;
    for ratio in [0.3, 1.0, 3.0] {
        let v0 = 0.2;
        let omega0 = ratio * v0 / radius;
        let (t_slide, t_spin) = stop_times(v0, omega0);
        let t = t_slide.max(t_spin);
        assert!(
            (t_slide - t_spin).abs() <= 0.02 * t,
            "ratio {ratio}: sliding stopped at {t_slide} s, spinning at {t_spin} s"
        );
        // Coupling: the spinning disk slides longer than a purely sliding one would.
        assert!(t_slide > v0 / (0.12 * 9.81), "ratio {ratio}: no coupling, stopped at {t_slide} s");
    }
}
