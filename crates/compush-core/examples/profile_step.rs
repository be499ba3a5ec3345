//! A fixed workload for instruction counting: `valgrind --tool=callgrind` on it gives repeatable
//! per-step costs where wall-clock timing is noisy.
//!
//! `cargo build --release -p compush-core --example profile_step`, then
//! `valgrind --tool=callgrind target/release/examples/profile_step <TIER|reset-TIER> [n] [dt_physics]`
//! (TIER: `cubature`, `fast`, `grid`, `decoupled`, `ellipsoid`):
//! builds the bench scenario (`paper-sim`, `phase_time_limit = 1e5`, headings alternating
//! ±0.3 rad as in `benches/physics.rs`), warms up, then runs `n` env steps (or `n` resets with
//! fresh seeds and `task.com_sampling` at 30 mm, so a new CoM is drawn each time). Subtract a run with `n = 0` and divide by `n`
//! for the per-step count; the example prints a checksum of the trajectory so that a change of
//! arithmetic shows.

use std::hint::black_box;
use std::sync::Arc;

use compush_core::spec::FrictionTier;
use compush_core::{Episode, Model, Scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.first().map_or("cubature", String::as_str);
    let n: usize = args.get(1).map_or(Ok(1000), |a| a.parse())?;
    let dt_physics: f64 = args.get(2).map_or(Ok(0.01), |a| a.parse())?;
    let (name, reset) = match mode.strip_prefix("reset-") {
        Some(name) => (name, true),
        None => (mode, false),
    };
    let tier: FrictionTier = serde_json::from_value(serde_json::Value::from(name))
        .map_err(|_| "mode: TIER or reset-TIER, TIER one of cubature | fast | grid | decoupled | ellipsoid")?;
    let mut s = Scenario::preset("paper-sim")?;
    s.floor.tier = tier;
    s.floor.grid_cells = 16;
    s.timing.dt_control = 0.02;
    s.timing.dt_physics = dt_physics;
    s.task.phase_time_limit = 1e5;
    if reset {
        // A CoM drawn per episode, so that every reset rebuilds the body.
        s.task.com_sampling = Some(compush_core::spec::ComSampling { radius: 0.03 });
    }
    let model = Arc::new(Model::new(s)?);
    let mut episode = Episode::new(model, 0)?;
    let mut sign = 1.0;
    for _ in 0..100 {
        sign = -sign;
        episode.step(0.3 * sign)?;
    }
    let mut checksum = 0.0;
    for i in 0..n {
        if reset {
            let obs = episode.reset(Some(i as u64 + 1), None)?;
            checksum += episode.body().mass.inertia + obs.heading;
        } else {
            sign = -sign;
            let out = episode.step(black_box(0.3 * sign))?;
            checksum += out.observation.rotation_over_window + out.reward.total();
        }
    }
    let p = episode.payload();
    println!("{mode} n={n}: checksum {checksum:.17e}, yaw {:.17e}, x {:.17e}", p.yaw, p.position.x);
    Ok(())
}
