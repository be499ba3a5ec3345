//! Batch stepping: N independent episodes in one call over contiguous buffers, in parallel above a size threshold.
//!
//! Episodes share nothing mutable, so the result of a batch step is the same whatever the
//! chunking or thread count: each episode is stepped exactly as it would be alone.

use std::sync::Arc;

use rayon::prelude::*;

use crate::geometry::Vec2;
use crate::model::Model;
use crate::spec::{ConfigError, SimError};
use crate::task::{Episode, StepOutcome, OBS_SIZE};

/// Below this many episodes a batch is stepped on the calling thread: rayon's fork-join costs
/// more than it saves there.
pub const PARALLEL_THRESHOLD: usize = 64;

/// N episodes, each with its own model (scenario parameters may differ) and RNG streams.
#[derive(Debug, Clone)]
pub struct Batch {
    episodes: Vec<Episode>,
    parallel_threshold: usize,
}

/// One lane of [`Batch::reset_lanes`]: episode `index` reset with `seed` (and `com`, when
/// given), onto `model` when given (as [`Episode::reset_on`]), else on its own model.
#[derive(Debug, Clone)]
pub struct LaneReset {
    /// Which episode of the batch.
    pub index: usize,
    /// The reset's seed (every RNG stream of the episode).
    pub seed: u64,
    /// The CoM \[m\], payload frame from the centroid; `None` draws or takes the scenario's.
    pub com: Option<Vec2>,
    /// The scenario to run from now on; `None` keeps the episode's.
    pub model: Option<Arc<Model>>,
}

/// Output buffers of one batch step, borrowed from the caller (e.g. numpy arrays).
pub struct BatchOutput<'a> {
    /// Observations, `N × OBS_SIZE`, row-major.
    pub observations: &'a mut [f32],
    /// Total reward per episode.
    pub rewards: &'a mut [f64],
    /// Error term of the reward per episode.
    pub reward_error: &'a mut [f64],
    /// Time term of the reward per episode.
    pub reward_time: &'a mut [f64],
    /// Whether the episode ended with this step.
    pub terminated: &'a mut [bool],
    /// Whether a phase ended with this step.
    pub phase_ended: &'a mut [bool],
}

impl Batch {
    /// `models.len()` episodes, episode i on `models[i]` seeded with `seeds[i]`.
    /// A seed count other than the model count is a bad argument
    /// ([`SimError::BufferLength`] for `seeds`), not a bad scenario.
    pub fn new(models: Vec<Arc<Model>>, seeds: &[u64]) -> Result<Batch, BatchError> {
        check_len("seeds", seeds.len(), models.len())?;
        Ok(Batch::of(models, seeds)?)
    }

    /// Episode i on `models[i]` seeded with `seeds[i]`, the lengths being equal.
    fn of(models: Vec<Arc<Model>>, seeds: &[u64]) -> Result<Batch, ConfigError> {
        let episodes = models.into_iter().zip(seeds).map(|(m, s)| Episode::new(m, *s)).collect::<Result<_, _>>()?;
        Ok(Batch { episodes, parallel_threshold: PARALLEL_THRESHOLD })
    }

    /// A batch of already-built episodes (restored from snapshots, say), in order.
    pub fn from_episodes(episodes: Vec<Episode>) -> Batch {
        Batch { episodes, parallel_threshold: PARALLEL_THRESHOLD }
    }

    /// `n` episodes of one model, seeds `seed, seed + 1, …`.
    pub fn uniform(model: Arc<Model>, n: usize, seed: u64) -> Result<Batch, ConfigError> {
        let seeds: Vec<u64> = (0..n as u64).map(|i| seed.wrapping_add(i)).collect();
        Batch::of(vec![model; n], &seeds)
    }

    /// Sets the batch size above which steps run on rayon's pool (tests use it to prove that
    /// results do not depend on it).
    pub fn set_parallel_threshold(&mut self, threshold: usize) {
        self.parallel_threshold = threshold;
    }

    /// Number of episodes.
    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    /// Whether the batch is empty.
    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }

    /// Episode `i`.
    pub fn episode(&self, i: usize) -> Result<&Episode, SimError> {
        let len = self.episodes.len();
        self.episodes.get(i).ok_or(SimError::Index { index: i, len })
    }

    /// All episodes.
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// Resets episode `i` (see [`Episode::reset`]) and writes its observation into row `i`.
    pub fn reset(
        &mut self,
        i: usize,
        seed: Option<u64>,
        com: Option<Vec2>,
        observations: &mut [f32],
    ) -> Result<(), BatchError> {
        let len = self.episodes.len();
        check_len("observations", observations.len(), len * OBS_SIZE)?;
        let episode = self.episodes.get_mut(i).ok_or(SimError::Index { index: i, len })?;
        let obs = episode.reset(seed, com)?;
        observations[i * OBS_SIZE..(i + 1) * OBS_SIZE].copy_from_slice(&obs.to_array());
        Ok(())
    }

    /// Resets episode `i` onto `model` (see [`Episode::reset_on`]: the lane then runs `model` as
    /// a fresh episode seeded with `seed`) and writes its observation into row `i`. The other
    /// episodes keep their models.
    pub fn reset_on(
        &mut self,
        i: usize,
        model: Arc<Model>,
        seed: u64,
        com: Option<Vec2>,
        observations: &mut [f32],
    ) -> Result<(), BatchError> {
        let len = self.episodes.len();
        check_len("observations", observations.len(), len * OBS_SIZE)?;
        let episode = self.episodes.get_mut(i).ok_or(SimError::Index { index: i, len })?;
        let obs = episode.reset_on(model, seed, com)?;
        observations[i * OBS_SIZE..(i + 1) * OBS_SIZE].copy_from_slice(&obs.to_array());
        Ok(())
    }

    /// Resets several episodes in one call, in parallel when there are two or more (a reset
    /// rebuilds the payload's body: on the `cubature` tier it costs hundreds of steps, so a
    /// vector env's autoresets and its first reset are worth spreading over the cores). Each
    /// lane is reset exactly as [`Batch::reset`] or [`Batch::reset_on`] would reset it alone,
    /// whatever the thread count. Indices are checked before any lane is reset; a lane whose
    /// reset fails (a CoM outside the payload, say) is reported by its error, the first in
    /// lane order, and leaves the other lanes reset.
    pub fn reset_lanes(&mut self, lanes: &[LaneReset], observations: &mut [f32]) -> Result<(), BatchError> {
        let n = self.episodes.len();
        check_len("observations", observations.len(), n * OBS_SIZE)?;
        let mut plan: Vec<Option<&LaneReset>> = vec![None; n];
        for lane in lanes {
            let slot = plan.get_mut(lane.index).ok_or(SimError::Index { index: lane.index, len: n })?;
            if slot.is_some() {
                let range = "the indices not yet named (each lane at most once)".to_string();
                return Err(SimError::OutOfRange { what: "lanes", value: lane.index as f64, range }.into());
            }
            *slot = Some(lane);
        }
        let reset = |(e, o, lane): (&mut Episode, &mut [f32], Option<&LaneReset>)| -> Result<(), ConfigError> {
            let Some(l) = lane else { return Ok(()) };
            let obs = match &l.model {
                Some(m) => e.reset_on(Arc::clone(m), l.seed, l.com)?,
                None => e.reset(Some(l.seed), l.com)?,
            };
            o.copy_from_slice(&obs.to_array());
            Ok(())
        };
        let results: Vec<Result<(), ConfigError>> = if lanes.len() >= 2 {
            self.episodes
                .par_iter_mut()
                .zip(observations.par_chunks_mut(OBS_SIZE))
                .zip(plan.into_par_iter())
                .map(|((e, o), l)| reset((e, o, l)))
                .collect()
        } else {
            self.episodes
                .iter_mut()
                .zip(observations.chunks_mut(OBS_SIZE))
                .zip(plan)
                .map(|((e, o), l)| reset((e, o, l)))
                .collect()
        };
        results.into_iter().collect::<Result<(), _>>()?;
        Ok(())
    }

    /// Steps every episode with its heading \[rad\]; validates all inputs before stepping any.
    pub fn step(&mut self, headings: &[f64], out: BatchOutput<'_>) -> Result<(), SimError> {
        self.step_where(headings, None, out)
    }

    /// Steps the episodes where `active[i]` holds (all of them for `None`) with their headings
    /// \[rad\]; the others are not stepped, may have ended, and their rows of `out` and headings
    /// are left untouched. Validates all inputs before stepping any. A vector env's
    /// next-step autoreset uses it to step the rest of the batch while it resets the ended
    /// episodes, instead of stepping those first.
    pub fn step_where(
        &mut self,
        headings: &[f64],
        active: Option<&[bool]>,
        out: BatchOutput<'_>,
    ) -> Result<(), SimError> {
        let n = self.episodes.len();
        check_len("headings", headings.len(), n)?;
        if let Some(a) = active {
            check_len("active", a.len(), n)?;
        }
        check_len("observations", out.observations.len(), n * OBS_SIZE)?;
        check_len("rewards", out.rewards.len(), n)?;
        check_len("reward_error", out.reward_error.len(), n)?;
        check_len("reward_time", out.reward_time.len(), n)?;
        check_len("terminated", out.terminated.len(), n)?;
        check_len("phase_ended", out.phase_ended.len(), n)?;
        let is_active = |i: usize| active.is_none_or(|a| a[i]);
        for (i, (h, e)) in headings.iter().zip(&self.episodes).enumerate() {
            if !is_active(i) {
                continue;
            }
            crate::spec::check::finite_input("heading", *h)?;
            if e.is_done() {
                return Err(SimError::EpisodeOver);
            }
        }
        // Whether an episode diverged (its state left as before the step; see `step_one`).
        let step = |i: usize, e: &mut Episode, h: f64, o: &mut [f32], outputs: Outputs<'_>| -> bool {
            is_active(i) && step_one(e, h, o, outputs)
        };
        let diverged = if n >= self.parallel_threshold {
            self.episodes
                .par_iter_mut()
                .enumerate()
                .zip(headings.par_iter())
                .zip(out.observations.par_chunks_mut(OBS_SIZE))
                .zip(out.rewards.par_iter_mut())
                .zip(out.reward_error.par_iter_mut())
                .zip(out.reward_time.par_iter_mut())
                .zip(out.terminated.par_iter_mut())
                .zip(out.phase_ended.par_iter_mut())
                .map(|((((((((i, e), h), o), r), re), rt), term), phase)| step(i, e, *h, o, (r, re, rt, term, phase)))
                .reduce(|| false, |a, b| a || b)
        } else {
            self.episodes
                .iter_mut()
                .enumerate()
                .zip(headings.iter())
                .zip(out.observations.chunks_mut(OBS_SIZE))
                .zip(out.rewards.iter_mut())
                .zip(out.reward_error.iter_mut())
                .zip(out.reward_time.iter_mut())
                .zip(out.terminated.iter_mut())
                .zip(out.phase_ended.iter_mut())
                .fold(false, |any, ((((((((i, e), h), o), r), re), rt), term), phase)| {
                    step(i, e, *h, o, (r, re, rt, term, phase)) || any
                })
        };
        if diverged {
            return Err(SimError::Diverged { what: "an episode's payload pose or velocity" });
        }
        Ok(())
    }
}

/// Where each episode of a batch stands, written by [`Batch::write_clocks`]: what a vector env
/// reports and truncates on, read from the episodes rather than mirrored beside them.
pub struct BatchClocks<'a> {
    /// Simulated time since the episode began \[s\], settling included ([`Episode::time`]).
    pub time: &'a mut [f64],
    /// Index of the current phase ([`Episode::phase`]).
    pub phase: &'a mut [i64],
    /// Control steps since the episode began ([`Episode::steps`]).
    pub steps: &'a mut [i64],
}

impl Batch {
    /// Writes every episode's time, phase and step count (or only row `only`) into `clocks`.
    pub fn write_clocks(&self, clocks: BatchClocks<'_>, only: Option<usize>) -> Result<(), SimError> {
        let n = self.episodes.len();
        check_len("time", clocks.time.len(), n)?;
        check_len("phase", clocks.phase.len(), n)?;
        check_len("steps", clocks.steps.len(), n)?;
        let range = match only {
            Some(i) if i >= n => return Err(SimError::Index { index: i, len: n }),
            Some(i) => i..i + 1,
            None => 0..n,
        };
        for i in range {
            let e = &self.episodes[i];
            clocks.time[i] = e.time();
            clocks.phase[i] = e.phase() as i64;
            clocks.steps[i] = e.steps() as i64;
        }
        Ok(())
    }
}

/// One episode's scalar outputs: total reward, its error and time terms, terminated, phase ended.
type Outputs<'a> = (&'a mut f64, &'a mut f64, &'a mut f64, &'a mut bool, &'a mut bool);

/// Steps one episode and writes its outputs; inputs were validated by the caller. Returns
/// whether the episode diverged (its outputs are then those of an ended episode).
fn step_one(
    episode: &mut Episode,
    heading: f64,
    obs: &mut [f32],
    (reward, reward_error, reward_time, terminated, phase_ended): Outputs<'_>,
) -> bool {
    let step = episode.step(heading);
    let diverged = matches!(step, Err(SimError::Diverged { .. }));
    match step {
        Ok(StepOutcome { observation, reward: terms, terminated: t, phase_ended: p }) => {
            obs.copy_from_slice(&observation.to_array());
            *reward = terms.total();
            *reward_error = terms.error;
            *reward_time = terms.time;
            *terminated = t;
            *phase_ended = p;
        }
        // Divergence, or (unreachable after validation) an ended episode: reported as terminated.
        Err(_) => {
            obs.copy_from_slice(&episode.observation().to_array());
            *reward = 0.0;
            *reward_error = 0.0;
            *reward_time = 0.0;
            *terminated = true;
            *phase_ended = false;
        }
    }
    diverged
}

fn check_len(what: &'static str, actual: usize, expected: usize) -> Result<(), SimError> {
    if actual == expected {
        Ok(())
    } else {
        Err(SimError::BufferLength { what, expected, actual })
    }
}

/// Why a batch construction or reset failed: a bad scenario or CoM (configuration) or a bad call.
#[derive(Debug, Clone, PartialEq)]
pub enum BatchError {
    /// The CoM or scenario was rejected.
    Config(ConfigError),
    /// The call was refused.
    Sim(SimError),
}

impl From<ConfigError> for BatchError {
    fn from(e: ConfigError) -> Self {
        BatchError::Config(e)
    }
}

impl From<SimError> for BatchError {
    fn from(e: SimError) -> Self {
        BatchError::Sim(e)
    }
}

impl std::fmt::Display for BatchError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BatchError::Config(e) => e.fmt(f),
            BatchError::Sim(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for BatchError {}
