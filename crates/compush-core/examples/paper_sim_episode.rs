//! Runs one `paper-sim` episode with a hand-written version of the study's binary search
//! (its Algorithms 1 and 2, as docs/method.md describes them) and prints the lines of action
//! and the CoM estimate.
//!
//! `cargo run -p compush-core --example paper_sim_episode -- [com_x_mm com_y_mm]`

use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

use compush_core::{Episode, Model, Scenario, Vec2};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args().skip(1).map(|a| a.parse()).collect::<Result<_, _>>()?;
    let com = match args.as_slice() {
        [x, y] => Vec2::new(x / 1000.0, y / 1000.0),
        [] => Vec2::new(0.02268, -0.01512),
        _ => return Err("expected no arguments or two: com_x_mm com_y_mm".into()),
    };
    let scenario = Scenario::preset("paper-sim")?;
    let theta_max = scenario.task.theta_max_deg.to_radians();
    let model = Arc::new(Model::new(scenario)?);
    let mut episode = Episode::new(model, 0)?;
    episode.reset(Some(0), Some(com))?;

    // Bounds at ±90° from the inward normal; their bisector is singular, so the first heading is
    // the tie-break: along −r, which is the inward normal (heading 0) on a disk.
    let (mut lower, mut upper, mut heading) = (-FRAC_PI_2, FRAC_PI_2, 0.0);
    let mut rotation_at_update = 0.0;
    let mut phase = episode.phase();
    loop {
        let out = episode.step(heading)?;
        let obs = out.observation;
        if out.terminated {
            break;
        }
        if episode.phase() != phase {
            phase = episode.phase();
            (lower, upper, heading, rotation_at_update) = (-FRAC_PI_2, FRAC_PI_2, 0.0, 0.0);
            continue;
        }
        let theta = obs.rotation_since_phase_start - rotation_at_update;
        if theta.abs() > theta_max {
            if theta > 0.0 {
                lower = heading;
            } else {
                upper = heading;
            }
            // Unit bisector of two directions within ±90° of the normal: the mean angle.
            heading = 0.5 * (lower + upper);
            rotation_at_update = obs.rotation_since_phase_start;
        }
    }
    let result = episode.result().expect("the episode has ended");
    for (i, line) in result.lines.iter().enumerate() {
        println!(
            "phase {i}: point ({:7.2}, {:7.2}) mm, heading {:7.3} deg, converged {}, {:6.2} s",
            line.point.x * 1e3,
            line.point.y * 1e3,
            line.heading.to_degrees(),
            line.converged,
            line.duration
        );
    }
    println!("true CoM     ({:7.2}, {:7.2}) mm", result.com_true.x * 1e3, result.com_true.y * 1e3);
    match (result.com_estimate, result.error, result.error_pct) {
        (Some(e), Some(err), Some(pct)) => {
            println!("estimate     ({:7.2}, {:7.2}) mm", e.x * 1e3, e.y * 1e3);
            println!(
                "error        {:.2} mm = {:.2} % of the diameter, {:.1} s simulated",
                err * 1e3,
                pct,
                result.elapsed
            );
        }
        _ => println!("degenerate: the lines are parallel"),
    }
    Ok(())
}
