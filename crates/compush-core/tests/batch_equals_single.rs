//! A batch of N episodes equals N episodes stepped one by one, bit for bit, whatever the
//! parallel threshold and the thread count, with per-episode scenarios and seeds. The native
//! vector env rests on this.

mod common;

use std::sync::Arc;

use compush_core::runners::batch::BatchOutput;
use compush_core::{Batch, BatchError, Episode, Model, Scenario, SimError, OBS_SIZE};

fn models(n: usize) -> Vec<Arc<Model>> {
    let sim = Arc::new(Model::new(Scenario::preset("paper-sim").unwrap()).unwrap());
    let lab = Arc::new(Model::new(Scenario::preset("paper-lab").unwrap()).unwrap());
    let grid = common::model(serde_json::json!({"floor": {"tier": "grid"}}));
    (0..n).map(|i| [&sim, &lab, &grid][i % 3].clone()).collect()
}

/// Headings that vary per episode and step, so that episodes differ.
fn heading(i: usize, step: usize) -> f64 {
    0.8 * ((i as f64) * 0.37 + (step as f64) * 0.01).sin()
}

/// Owned output buffers of a batch step, filled with `fill` so that untouched rows show.
struct Buffers {
    obs: Vec<f32>,
    r: Vec<f64>,
    re: Vec<f64>,
    rt: Vec<f64>,
    term: Vec<bool>,
    phase: Vec<bool>,
}

impl Buffers {
    fn new(n: usize, fill: f64, flag: bool) -> Buffers {
        Buffers {
            obs: vec![fill as f32; n * OBS_SIZE],
            r: vec![fill; n],
            re: vec![fill; n],
            rt: vec![fill; n],
            term: vec![flag; n],
            phase: vec![flag; n],
        }
    }

    fn out(&mut self) -> BatchOutput<'_> {
        BatchOutput {
            observations: &mut self.obs,
            rewards: &mut self.r,
            reward_error: &mut self.re,
            reward_time: &mut self.rt,
            terminated: &mut self.term,
            phase_ended: &mut self.phase,
        }
    }
}

fn run_batch(n: usize, steps: usize, threshold: usize) -> Vec<f32> {
    let seeds: Vec<u64> = (0..n as u64).map(|i| 100 + i).collect();
    let mut batch = Batch::new(models(n), &seeds).unwrap();
    batch.set_parallel_threshold(threshold);
    let mut buf = Buffers::new(n, 0.0, false);
    let mut trace = Vec::new();
    for step in 0..steps {
        let headings: Vec<f64> = (0..n).map(|i| heading(i, step)).collect();
        batch.step(&headings, buf.out()).unwrap();
        trace.extend_from_slice(&buf.obs);
        trace.extend(buf.r.iter().map(|&x| x as f32));
    }
    trace
}

fn run_singles(n: usize, steps: usize) -> Vec<f32> {
    let mut episodes: Vec<Episode> =
        models(n).into_iter().enumerate().map(|(i, m)| Episode::new(m, 100 + i as u64).unwrap()).collect();
    let mut trace = Vec::new();
    for step in 0..steps {
        let mut rewards = Vec::new();
        for (i, e) in episodes.iter_mut().enumerate() {
            let out = e.step(heading(i, step)).unwrap();
            trace.extend_from_slice(&out.observation.to_array());
            rewards.push(out.reward.total() as f32);
        }
        trace.extend(rewards);
    }
    trace
}

#[test]
fn batch_step_equals_single_episodes_bit_for_bit() {
    let (n, steps) = (70, 150);
    let singles = run_singles(n, steps);
    let sequential = run_batch(n, steps, usize::MAX);
    let parallel = run_batch(n, steps, 1);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&sequential), bits(&singles), "sequential batch differs from single episodes");
    assert_eq!(bits(&parallel), bits(&singles), "parallel batch differs from single episodes");
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| run_batch(n, steps, 1));
    assert_eq!(bits(&one_thread), bits(&singles), "one-thread pool differs");
}

#[test]
fn batch_rejects_wrong_buffer_lengths_and_non_finite_headings() {
    let mut batch = Batch::new(models(3), &[1, 2, 3]).unwrap();
    let mut buf = Buffers::new(3, 0.0, false);
    let mut out = |headings: &[f64]| batch.step(headings, buf.out());
    assert!(out(&[0.0, 0.0]).is_err(), "two headings for three episodes accepted");
    let err = out(&[0.0, f64::NAN, 0.0]).unwrap_err();
    assert!(err.to_string().contains("heading"), "message does not name the heading: {err}");
    assert!(out(&[0.0, 0.0, 0.0]).is_ok());
}

/// `step_where` steps exactly the active episodes, as if alone, and leaves the others (and
/// their output rows) untouched; an inactive episode may have ended and its heading may be
/// NaN. Sequential and parallel paths agree.
#[test]
fn step_where_steps_only_the_active_episodes() {
    let n = 70;
    let active: Vec<bool> = (0..n).map(|i| i % 4 != 1).collect();
    for threshold in [usize::MAX, 1] {
        let seeds: Vec<u64> = (0..n as u64).map(|i| 100 + i).collect();
        let mut batch = Batch::new(models(n), &seeds).unwrap();
        batch.set_parallel_threshold(threshold);
        let mut singles: Vec<Episode> =
            models(n).into_iter().enumerate().map(|(i, m)| Episode::new(m, 100 + i as u64).unwrap()).collect();
        let mut buf = Buffers::new(n, -7.0, true);
        for step in 0..40 {
            let headings: Vec<f64> = (0..n).map(|i| if active[i] { heading(i, step) } else { f64::NAN }).collect();
            batch.step_where(&headings, Some(&active), buf.out()).unwrap();
            for i in (0..n).filter(|&i| active[i]) {
                let want = singles[i].step(headings[i]).unwrap();
                let row = &buf.obs[i * OBS_SIZE..(i + 1) * OBS_SIZE];
                assert_eq!(row, &want.observation.to_array()[..], "episode {i} step {step}");
                assert_eq!(buf.r[i].to_bits(), want.reward.total().to_bits());
            }
        }
        for i in (0..n).filter(|&i| !active[i]) {
            assert!(buf.obs[i * OBS_SIZE..(i + 1) * OBS_SIZE].iter().all(|&x| x == -7.0), "row {i} was written");
            let b = &buf;
            assert_eq!((b.r[i], b.re[i], b.rt[i], b.term[i], b.phase[i]), (-7.0, -7.0, -7.0, true, true));
            assert_eq!(batch.episode(i).unwrap().time(), 0.0, "inactive episode {i} was stepped");
        }
    }
}

/// A mask of the wrong length is refused naming it, before any episode is stepped.
#[test]
fn step_where_refuses_a_mask_of_the_wrong_length() {
    let n = 3;
    let mut batch = Batch::new(models(n), &[1, 2, 3]).unwrap();
    let mut buf = Buffers::new(n, 0.0, false);
    let err = batch.step_where(&[0.0; 3], Some(&[true, false]), buf.out()).unwrap_err();
    assert!(err.to_string().contains("active"), "{err}");
    assert!(batch.episodes().iter().all(|e| e.time() == 0.0));
}

/// Regression: a seed list of the wrong length was reported as an invalid *scenario* field
/// `seeds` (a `ConfigError`, Python's `ConfigError`); it is a bad argument, like a buffer of the
/// wrong length.
#[test]
fn a_seed_list_of_the_wrong_length_is_an_argument_error() {
    let err = Batch::new(models(2), &[0]).unwrap_err();
    assert_eq!(err, BatchError::Sim(SimError::BufferLength { what: "seeds", expected: 2, actual: 1 }));
    assert_eq!(err.to_string(), "seeds has length 1, expected 2");
    // One seed per model builds.
    assert!(matches!(Batch::new(models(2), &[0, 1]), Ok(b) if b.len() == 2));
}

/// `Batch::reset_lanes` (the vector env's resets, in parallel) leaves every lane it names as a
/// lone `reset`/`reset_on` of the same episode would, bit for bit, and touches no other lane;
/// a lane named twice or outside the batch is refused before anything is reset.
#[test]
fn reset_lanes_equals_resetting_each_episode_alone() {
    use compush_core::{LaneReset, Vec2};
    let n = 6;
    let seeds: Vec<u64> = (0..n as u64).map(|i| 40 + i).collect();
    let mut batch = Batch::new(models(n), &seeds).unwrap();
    let mut lone: Vec<Episode> = models(n).into_iter().zip(&seeds).map(|(m, s)| Episode::new(m, *s).unwrap()).collect();
    // Some steps first, so that a reset has state to discard.
    let mut buffers = Buffers::new(n, 0.0, false);
    for step in 0..20 {
        let headings: Vec<f64> = (0..n).map(|i| heading(i, step)).collect();
        batch.step(&headings, buffers.out()).unwrap();
        for (i, e) in lone.iter_mut().enumerate() {
            e.step(heading(i, step)).unwrap();
        }
    }
    let lab = Arc::new(Model::new(Scenario::preset("paper-lab").unwrap()).unwrap());
    let lanes = vec![
        LaneReset { index: 4, seed: 7, com: Some(Vec2::new(0.01, -0.02)), model: None },
        LaneReset { index: 0, seed: 8, com: None, model: Some(Arc::clone(&lab)) },
        LaneReset { index: 2, seed: 9, com: None, model: None },
    ];
    let before: Vec<String> = batch.episodes().iter().map(Episode::snapshot).collect();
    let mut obs = vec![f32::NAN; n * OBS_SIZE];
    let twice = [lanes[0].clone(), lanes[0].clone()];
    assert!(matches!(
        batch.reset_lanes(&twice, &mut obs),
        Err(BatchError::Sim(SimError::OutOfRange { what: "lanes", .. }))
    ));
    let outside = [lanes[1].clone(), LaneReset { index: n, seed: 1, com: None, model: None }];
    assert!(matches!(batch.reset_lanes(&outside, &mut obs), Err(BatchError::Sim(SimError::Index { .. }))));
    let unchanged: Vec<String> = batch.episodes().iter().map(Episode::snapshot).collect();
    assert_eq!(before, unchanged, "a refused call reset nothing");
    assert!(obs.iter().all(|v| v.is_nan()));

    batch.reset_lanes(&lanes, &mut obs).unwrap();
    for lane in &lanes {
        let e = &mut lone[lane.index];
        let expected = match &lane.model {
            Some(m) => e.reset_on(Arc::clone(m), lane.seed, lane.com).unwrap(),
            None => e.reset(Some(lane.seed), lane.com).unwrap(),
        };
        let row = &obs[lane.index * OBS_SIZE..(lane.index + 1) * OBS_SIZE];
        assert_eq!(row.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), expected.to_array().map(f32::to_bits));
    }
    for (i, (b, e)) in batch.episodes().iter().zip(&lone).enumerate() {
        assert_eq!(b.snapshot(), e.snapshot(), "lane {i}");
        if !lanes.iter().any(|l| l.index == i) {
            assert!(obs[i * OBS_SIZE..(i + 1) * OBS_SIZE].iter().all(|v| v.is_nan()), "row {i} was written");
        }
    }
}
