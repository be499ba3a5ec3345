//! Halving `dt_physics` changes the end state of a 10 s regulated, off-CoM push by a bounded and
//! shrinking amount: the scheme converges (first order: backward Euler in the velocity). The
//! printed table (run with `--nocapture`) is the one docs/physics.md quotes for the default step.

mod common;

use serde_json::json;

fn end_state(dt: f64) -> [f64; 3] {
    let mut sim = common::simulator(json!({
        "payload": {"com": [0.02268, -0.01512]},
        "timing": {"dt_control": 0.04, "dt_physics": dt}
    }));
    sim.push_regulated(0.15, 10.0).unwrap();
    let s = sim.state();
    [s.x, s.y, s.theta]
}

fn distance(a: [f64; 3], b: [f64; 3]) -> (f64, f64) {
    ((a[0] - b[0]).hypot(a[1] - b[1]), (a[2] - b[2]).abs())
}

#[test]
fn halving_dt_physics_shrinks_the_end_state_change() {
    let dts = [0.02, 0.01, 0.005, 0.0025, 0.00125, 0.000625];
    let states: Vec<[f64; 3]> = dts.iter().map(|&dt| end_state(dt)).collect();
    let reference = *states.last().unwrap();
    println!("dt_physics [s] | position error [mm] | yaw error [deg]  (vs dt = {} s)", dts[dts.len() - 1]);
    let mut changes = Vec::new();
    for (i, (dt, s)) in dts.iter().zip(&states).enumerate() {
        let (dp, dy) = distance(*s, reference);
        println!("{dt:>14} | {:>19.4} | {:>15.4}", dp * 1e3, dy.to_degrees());
        if i + 1 < states.len() {
            let (cp, cy) = distance(*s, states[i + 1]);
            changes.push(cp + 0.086 * cy);
        }
    }
    for w in changes.windows(2) {
        assert!(w[1] < 0.8 * w[0], "halving dt did not shrink the change: {changes:?}");
    }
    // Bounded: even the coarsest step stays within 5 mm and 2° of the converged end state
    // after about 0.3 m of pushing.
    let (dp, dy) = distance(states[0], reference);
    assert!(dp < 5e-3 && dy.to_degrees() < 2.0, "dt = 0.02 s is off by {} mm, {}°", dp * 1e3, dy.to_degrees());
}
