//! Throughput of the push physics and the task on the `paper-sim` preset.
//!
//! `cargo bench -p compush-core --bench physics`; `benchmarks/summarize_criterion.py` turns the
//! results into the table of docs/performance.md. Every episode runs with
//! `task.phase_time_limit = 1e5` and headings alternating ±0.3 rad, so no phase ever converges or
//! times out during a measurement (an episode that ends anyway is reset).

use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

use compush_core::friction::dynamics::{self, PayloadState, Push};
use compush_core::spec::FrictionTier;
use compush_core::{Batch, BatchOutput, Episode, Model, Scenario, OBS_SIZE};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

/// Alternating headings: the heading never holds, so the stop rule never fires.
const HEADING: f64 = 0.3;

fn scenario(tier: FrictionTier, grid_cells: usize, dt_physics: f64) -> Scenario {
    let mut s = Scenario::preset("paper-sim").expect("the preset exists");
    s.floor.tier = tier;
    s.floor.grid_cells = grid_cells;
    s.timing.dt_control = 0.02;
    s.timing.dt_physics = dt_physics;
    s.task.phase_time_limit = 1e5;
    s
}

fn model(tier: FrictionTier, grid_cells: usize, dt_physics: f64) -> Arc<Model> {
    Arc::new(Model::new(scenario(tier, grid_cells, dt_physics)).expect("the bench scenario is valid"))
}

/// The v0 fast tier, v1's fast tier (the presets' default), the opt-in `fast` tier (cubature's
/// supports, cheaper solve), the opt-in `reweighted` tier (supports fixed per shape) and the
/// reference tier.
fn tiers() -> [(&'static str, FrictionTier); 5] {
    [
        ("ellipsoid", FrictionTier::Ellipsoid),
        ("cubature", FrictionTier::Cubature),
        ("fast", FrictionTier::Fast),
        ("reweighted", FrictionTier::Reweighted),
        ("grid", FrictionTier::Grid),
    ]
}

/// One physics substep (`dynamics::step`) on a payload pushed steadily through its first
/// attachment point, 0.1 rad off the inward normal (so it slides and turns).
fn physics_substep(c: &mut Criterion) {
    let mut group = c.benchmark_group("substep");
    group.throughput(Throughput::Elements(1));
    for (name, tier) in tiers() {
        let model = model(tier, 16, 0.01);
        let body = model.nominal_body.clone();
        let attachment = model.attachments[0];
        let push = Push::Regulated {
            point: attachment.point - body.mass.com,
            direction: attachment.direction(0.1),
            // The preset's P gain alone (without the PI integral that an episode adds) cannot
            // overcome friction at its identified 3.5 mm/s: ask for 20 mm/s.
            speed: 0.02,
            gain: model.scenario.pusher.gain,
            max_force: model.force_limit,
        };
        let h = model.dt_physics();
        let mut state = PayloadState::at_rest(body.mass.com, 0.0);
        // Reach steady sliding first.
        for _ in 0..500 {
            dynamics::step(&mut state, &body, push, h);
        }
        assert!(!state.is_at_rest(), "the bench push must move the payload");
        group.bench_function(name, |b| b.iter(|| dynamics::step(black_box(&mut state), &body, black_box(push), h)));
    }
    group.finish();
}

/// Steps `episode` with alternating headings, resetting it if it ends.
fn step_episode(episode: &mut Episode, sign: &mut f64) {
    *sign = -*sign;
    let out = episode.step(black_box(HEADING * *sign)).expect("the episode is running");
    if out.terminated {
        episode.reset(None, None).expect("reset works");
    }
    black_box(out);
}

fn bench_episode(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    m: Arc<Model>,
) {
    let mut episode = Episode::new(m, 0).expect("the episode starts");
    let mut sign = 1.0;
    for _ in 0..100 {
        step_episode(&mut episode, &mut sign);
    }
    group.bench_function(id, |b| b.iter(|| step_episode(&mut episode, &mut sign)));
}

/// One control step (`Episode::step`, 2 substeps at the preset's timing) per tier.
fn env_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("env_step");
    group.throughput(Throughput::Elements(1));
    for (name, tier) in tiers() {
        bench_episode(&mut group, BenchmarkId::from_parameter(name), model(tier, 16, 0.01));
    }
    group.finish();
}

/// Output buffers for a batch of `n`.
struct Buffers {
    observations: Vec<f32>,
    rewards: Vec<f64>,
    reward_error: Vec<f64>,
    reward_time: Vec<f64>,
    terminated: Vec<bool>,
    phase_ended: Vec<bool>,
}

impl Buffers {
    fn new(n: usize) -> Self {
        Buffers {
            observations: vec![0.0; n * OBS_SIZE],
            rewards: vec![0.0; n],
            reward_error: vec![0.0; n],
            reward_time: vec![0.0; n],
            terminated: vec![false; n],
            phase_ended: vec![false; n],
        }
    }

    fn out(&mut self) -> BatchOutput<'_> {
        BatchOutput {
            observations: &mut self.observations,
            rewards: &mut self.rewards,
            reward_error: &mut self.reward_error,
            reward_time: &mut self.reward_time,
            terminated: &mut self.terminated,
            phase_ended: &mut self.phase_ended,
        }
    }
}

fn step_batch(batch: &mut Batch, headings: &mut [f64], buffers: &mut Buffers) {
    headings.iter_mut().for_each(|h| *h = -*h);
    batch.step(black_box(headings), buffers.out()).expect("the batch is running");
    if buffers.terminated.iter().any(|t| *t) {
        for i in 0..batch.len() {
            if buffers.terminated[i] {
                batch.reset(i, None, None, &mut buffers.observations).expect("reset works");
            }
        }
    }
}

/// `Batch::step` over N episodes (parallel on rayon's pool from 64 episodes), per episode.
fn batch_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("batch_step");
    let cases: [(&str, FrictionTier, &[usize]); 5] = [
        ("ellipsoid", FrictionTier::Ellipsoid, &[1, 64, 1024, 16384]),
        ("cubature", FrictionTier::Cubature, &[1, 64, 1024, 16384]),
        ("fast", FrictionTier::Fast, &[1, 64, 1024, 16384]),
        ("reweighted", FrictionTier::Reweighted, &[1, 64, 1024, 16384]),
        ("grid", FrictionTier::Grid, &[1, 1024]),
    ];
    for (name, tier, sizes) in cases {
        let m = model(tier, 16, 0.01);
        for &n in sizes {
            let mut batch = Batch::uniform(Arc::clone(&m), n, 0).expect("the batch starts");
            let mut headings = vec![HEADING; n];
            let mut buffers = Buffers::new(n);
            for _ in 0..20 {
                step_batch(&mut batch, &mut headings, &mut buffers);
            }
            group.throughput(Throughput::Elements(n as u64));
            group.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter(|| step_batch(&mut batch, &mut headings, &mut buffers))
            });
        }
    }
    group.finish();
}

/// Cost growth of the grid tier's env step with `floor.grid_cells`.
fn grid_resolution(c: &mut Criterion) {
    let mut group = c.benchmark_group("grid_cells");
    group.throughput(Throughput::Elements(1));
    for cells in [8, 16, 32] {
        bench_episode(&mut group, BenchmarkId::from_parameter(cells), model(FrictionTier::Grid, cells, 0.01));
    }
    group.finish();
}

/// The grid tier at rest near breakaway against the same tier sliding: at `floor.mu` 0.3 a
/// push 0.3·π/2 off the normal cannot break the payload loose, one 0.6 off slides it. Deciding
/// stick by the load factor keeps a step of the first near the cost of one of the second
/// (Newton alone would take ~150× as long).
fn near_breakaway(c: &mut Criterion) {
    let mut group = c.benchmark_group("grid_near_breakaway");
    group.throughput(Throughput::Elements(1));
    for (name, action) in [("at_rest", 0.3), ("sliding", 0.6)] {
        let mut s = scenario(FrictionTier::Grid, 16, 0.01);
        s.floor.mu = 0.3;
        let mut episode = Episode::new(Arc::new(Model::new(s).expect("valid")), 0).expect("the episode starts");
        let heading = action * std::f64::consts::FRAC_PI_2;
        for _ in 0..50 {
            episode.step(heading).expect("the episode is running");
        }
        group.bench_function(name, |b| {
            b.iter(|| {
                if episode.step(black_box(heading)).expect("the episode is running").terminated {
                    episode.reset(None, None).expect("reset works");
                }
            })
        });
    }
    group.finish();
}

/// Cost growth of the env step with the number of substeps (`dt_physics` at `dt_control` 0.02).
fn substeps(c: &mut Criterion) {
    let mut group = c.benchmark_group("substeps");
    group.throughput(Throughput::Elements(1));
    for (name, tier) in tiers() {
        for dt in [0.02, 0.01, 0.005, 0.0025] {
            let m = model(tier, 16, dt);
            let id = BenchmarkId::new(name, format!("{}", m.substeps));
            bench_episode(&mut group, id, m);
        }
    }
    group.finish();
}

/// `Episode::reset` with a CoM drawn per reset (`task.com_sampling` 30 mm), so that every
/// reset rebuilds the body (mass properties, pressure field and, on `cubature`, its compression).
fn reset(c: &mut Criterion) {
    let mut group = c.benchmark_group("reset");
    group.throughput(Throughput::Elements(1));
    for (name, tier) in tiers() {
        let mut s = scenario(tier, 16, 0.01);
        s.task.com_sampling = Some(compush_core::spec::ComSampling { radius: 0.03 });
        let m = Arc::new(Model::new(s).expect("the bench scenario is valid"));
        let mut episode = Episode::new(m, 0).expect("the episode starts");
        let mut seed = 0u64;
        group.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                episode.reset(Some(black_box(seed)), None).expect("reset works")
            })
        });
    }
    group.finish();
}

/// `Batch::reset_lanes` over all N lanes of a `cubature` batch (the vector env's first reset),
/// parallel on rayon's pool; per lane.
fn reset_lanes(c: &mut Criterion) {
    let mut group = c.benchmark_group("reset_lanes");
    let mut s = scenario(FrictionTier::Cubature, 16, 0.01);
    s.task.com_sampling = Some(compush_core::spec::ComSampling { radius: 0.03 });
    let m = Arc::new(Model::new(s).expect("the bench scenario is valid"));
    for n in [1usize, 64] {
        let mut batch = Batch::uniform(Arc::clone(&m), n, 0).expect("the batch starts");
        let mut observations = vec![0.0; n * OBS_SIZE];
        let mut seed = 0u64;
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::new("cubature", n), |b| {
            b.iter(|| {
                let lanes: Vec<compush_core::LaneReset> = (0..n)
                    .map(|index| {
                        seed += 1;
                        compush_core::LaneReset { index, seed, com: None, model: None }
                    })
                    .collect();
                batch.reset_lanes(&lanes, &mut observations).expect("reset works")
            })
        });
    }
    group.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1000))
}

criterion_group! {
    name = benches;
    config = config();
    targets = physics_substep, env_step, batch_step, grid_resolution, near_breakaway, substeps, reset, reset_lanes
}
criterion_main!(benches);
