//! What the Python layer reads from the core instead of re-deriving it: Eq. 1 solved for a
//! point mass, the lines the estimate uses, the heading limit, and a batch's clocks.

use std::sync::Arc;

use compush_core::friction::body::{composite_com, first_point_mass_for_com};
use compush_core::model::scenario_for_com;
use compush_core::runners::batch::{BatchClocks, BatchOutput};
use compush_core::spec::EstimateLines;
use compush_core::{Batch, Episode, Model, Scenario, Vec2, HEADING_LIMIT, OBS_SIZE};

#[test]
fn the_point_mass_eq_1_places_gives_the_target_composite_com() {
    let lab = Scenario::preset("paper-lab").unwrap();
    assert!(!lab.payload.point_masses.is_empty(), "paper-lab carries a weight");
    let target = Vec2::new(0.0227, -0.0151);
    let (moved, reset) = scenario_for_com(&lab, target);
    assert_eq!(reset, None, "with a weight the CoM is realised by the scenario, not the reset");
    assert!(moved.task.com_sampling.is_none());
    let body_com = Vec2::new(moved.payload.com[0], moved.payload.com[1]);
    let (mass, com) = composite_com(&moved.payload, body_com);
    assert!((com - target).norm() < 1e-15, "{com:?}");
    assert_eq!(mass, lab.payload.mass + lab.payload.point_masses.iter().map(|m| m.mass).sum::<f64>());
    // The model of the moved payload has that true CoM.
    let model = Arc::new(Model::new(moved).unwrap());
    let episode = Episode::new(model, 0).unwrap();
    assert!((episode.body().mass.com - target).norm() < 1e-12);
    // Without point masses, nothing moves and the reset takes the CoM.
    let sim = Scenario::preset("paper-sim").unwrap();
    assert_eq!(first_point_mass_for_com(&sim.payload, Vec2::zeros(), target), None);
    assert_eq!(scenario_for_com(&sim, target), (sim.clone(), Some(target)));
}

#[test]
fn the_estimate_uses_the_lines_the_model_says() {
    for (mode, all) in [(EstimateLines::Accepted, false), (EstimateLines::All, true)] {
        let mut scenario = Scenario::preset("paper-sim").unwrap();
        scenario.task.estimate_lines = mode;
        scenario.task.phase_time_limit = 4.0;
        let model = Arc::new(Model::new(scenario).unwrap());
        let mut episode = Episode::new(Arc::clone(&model), 0).unwrap();
        // Past the limit: the tangent heading is clipped to it and never converges.
        while !episode.is_done() {
            episode.step(10.0).unwrap();
        }
        let result = episode.result().unwrap();
        assert!(result.lines.iter().all(|l| !l.converged && (l.heading == HEADING_LIMIT)));
        assert!(result.lines.iter().all(|l| model.line_in_estimate(l) == all));
        assert_eq!(result.com_estimate.is_some(), all);
    }
}

#[test]
fn batch_clocks_are_the_episodes_own() {
    let model = Arc::new(Model::new(Scenario::preset("paper-sim").unwrap()).unwrap());
    let n = 3;
    let mut batch = Batch::uniform(Arc::clone(&model), n, 5).unwrap();
    let mut singles: Vec<Episode> = (0..n as u64).map(|i| Episode::new(Arc::clone(&model), 5 + i).unwrap()).collect();
    let (mut obs, mut r, mut re, mut rt) = (vec![0.0f32; n * OBS_SIZE], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut term, mut phase_ended) = (vec![false; n], vec![false; n]);
    let (mut time, mut phase, mut steps) = (vec![-1.0; n], vec![-1i64; n], vec![-1i64; n]);
    for k in 0..400 {
        let headings: Vec<f64> = (0..n).map(|i| 0.3 * ((i + k) as f64 * 0.1).sin()).collect();
        let out = BatchOutput {
            observations: &mut obs,
            rewards: &mut r,
            reward_error: &mut re,
            reward_time: &mut rt,
            terminated: &mut term,
            phase_ended: &mut phase_ended,
        };
        batch.step(&headings, out).unwrap();
        batch.write_clocks(BatchClocks { time: &mut time, phase: &mut phase, steps: &mut steps }, None).unwrap();
        for (i, e) in singles.iter_mut().enumerate() {
            if !e.is_done() {
                e.step(headings[i]).unwrap();
            }
            assert_eq!((time[i], phase[i], steps[i]), (e.time(), e.phase() as i64, e.steps() as i64));
        }
    }
    assert!(steps.iter().all(|&s| s == 400));
    batch.reset(1, Some(9), None, &mut obs).unwrap();
    batch.write_clocks(BatchClocks { time: &mut time, phase: &mut phase, steps: &mut steps }, Some(1)).unwrap();
    assert_eq!((time[1], phase[1], steps[1]), (0.0, 0, 0));
    assert_eq!(steps[0], 400, "only row 1 is written");
    let bad = batch.write_clocks(BatchClocks { time: &mut time[..2], phase: &mut phase, steps: &mut steps }, None);
    assert!(bad.is_err());
    assert!(batch
        .write_clocks(BatchClocks { time: &mut time, phase: &mut phase, steps: &mut steps }, Some(3))
        .is_err());
}

#[test]
fn the_step_count_survives_a_snapshot() {
    let model = Arc::new(Model::new(Scenario::preset("paper-sim").unwrap()).unwrap());
    let mut episode = Episode::new(model, 1).unwrap();
    for _ in 0..17 {
        episode.step(0.1).unwrap();
    }
    let restored = Episode::restore(&episode.snapshot()).unwrap();
    assert_eq!((episode.steps(), restored.steps()), (17, 17));
    episode.reset(None, None).unwrap();
    assert_eq!(episode.steps(), 0);
}
