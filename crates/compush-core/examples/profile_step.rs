//! A fixed workload for instruction counting: `valgrind --tool=callgrind` on it gives repeatable
//! per-step costs where wall-clock timing is noisy.
//!
//! `cargo build --release -p compush-core --example profile_step`, then
//! `valgrind --tool=callgrind target/release/examples/profile_step <TIER|reset-TIER> [n] [dt_physics] [held|alternating] [PRESET]`
//! (TIER: `cubature`, `fast`, `reweighted`, `grid`, `decoupled`, `ellipsoid`):
//! builds the bench scenario (PRESET, default `paper-sim`; `paper-lab` for the floor map, `phase_time_limit = 1e5`, headings alternating
//! ±0.3 rad as in `benches/physics.rs`), warms up, then runs `n` env steps (or `n` resets with
//! fresh seeds and `task.com_sampling` at 30 mm, so a new CoM is drawn each time). Subtract a run with `n = 0` and divide by `n`
//! for the per-step count; the example prints a checksum of the trajectory (of a reset: the
//! inertia, the first observation and every support's position and bound) so that a change of
//! arithmetic shows.

use std::hint::black_box;
use std::sync::Arc;

use compush_core::friction::body::Contact;
use compush_core::spec::FrictionTier;
use compush_core::{Episode, Model, Scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mode = args.first().map_or("cubature", String::as_str);
    let n: usize = args.get(1).map_or(Ok(1000), |a| a.parse())?;
    let dt_physics: f64 = args.get(2).map_or(Ok(0.01), |a| a.parse())?;
    // `held`: each heading drawn uniformly in ±0.9 rad and held for 50 steps, the workload of
    // `benchmarks/bench_env.py` (a searching agent), instead of the bench's alternation.
    let held = args.get(3).is_some_and(|a| a == "held");
    let preset = args.get(4).map_or("paper-sim", String::as_str);
    let (name, reset) = match mode.strip_prefix("reset-") {
        Some(name) => (name, true),
        None => (mode, false),
    };
    let tier: FrictionTier = serde_json::from_value(serde_json::Value::from(name)).map_err(|_| {
        "mode: TIER or reset-TIER, TIER one of cubature | fast | reweighted | grid | decoupled | ellipsoid"
    })?;
    let mut s = Scenario::preset(preset)?;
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
            checksum += episode.body().mass.inertia + obs.heading + supports_checksum(&episode.body().contact);
        } else {
            let heading = if held {
                // A fixed linear congruential sequence (Knuth's MMIX constants): the same
                // headings on every run and tier.
                let k = (i / 50) as u64;
                let x = k.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407) >> 11;
                0.9 * (2.0 * (x as f64 / (1u64 << 53) as f64) - 1.0)
            } else {
                sign = -sign;
                0.3 * sign
            };
            if episode.is_done() {
                episode.reset(None, None)?;
            }
            let out = episode.step(black_box(heading))?;
            checksum += out.observation.rotation_over_window + out.reward.total();
        }
    }
    let p = episode.payload();
    println!("{mode} n={n}: checksum {checksum:.17e}, yaw {:.17e}, x {:.17e}", p.yaw, p.position.x);
    Ok(())
}

/// A sum over the body's supports (position and bound of each, weighted by its index, so that
/// a reordering shows too); 0 for the tiers without supports.
fn supports_checksum(contact: &Contact) -> f64 {
    match contact {
        Contact::Grid { points, bounds, .. } => points
            .iter()
            .zip(bounds)
            .enumerate()
            .map(|(i, (p, b))| (i as f64 + 1.0) * (p.x + 2.0 * p.y + 3.0 * b))
            .sum(),
        _ => 0.0,
    }
}
