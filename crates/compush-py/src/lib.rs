//! `compush._core`: the Python extension module over `compush-core`.
//!
//! Every method converts its arguments, calls the core once and converts the answer back; the
//! physics, the task and all validation live in the core. The typed facade users import is the
//! `compush` package (`envs/compush`); its `_core.pyi` documents this module and is checked
//! against it by `mypy.stubtest`.

mod convert;
mod errors;

use std::collections::HashMap;
use std::sync::Arc;

use compush_core::robot::point_pusher::{ComPose, ContactMode, PointPusher as CorePointPusher};
use compush_core::spec::PRESETS as CORE_PRESETS;
use compush_core::spec::{PayloadFamilySpec, Split, FAMILIES as CORE_FAMILIES};
use compush_core::PayloadFamily as CorePayloadFamily;
use compush_core::{
    Batch as CoreBatch, BatchClocks, BatchOutput, Episode as CoreEpisode, LimitSurface as CoreLimitSurface,
    Model as CoreModel, Scenario, Simulator as CoreSimulator, HEADING_LIMIT, OBS_HIGH, OBS_LOW, OBS_NAMES,
};
use numpy::PyArray1;
use pyo3::exceptions::{PyIndexError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use compush_core::Vec2;
use convert::vec2;
use errors::py as core;

/// A validated scenario and what is derived from it (`compush_core::Model`): built once, shared
/// by every episode, batch, simulator, limit surface and point pusher made from it.
#[pyclass(frozen, module = "compush._core")]
struct Model {
    inner: Arc<CoreModel>,
}

#[pymethods]
impl Model {
    #[new]
    fn new(py: Python<'_>, scenario_json: &str) -> PyResult<Self> {
        let model = core(py.detach(|| CoreModel::from_json(scenario_json)))?;
        Ok(Model { inner: Arc::new(model) })
    }

    #[getter]
    fn scenario_json(&self) -> String {
        self.inner.scenario.to_json()
    }

    #[getter]
    fn n_phases(&self) -> usize {
        self.inner.attachments.len()
    }

    #[getter]
    fn dt_control(&self) -> f64 {
        self.inner.scenario.timing.dt_control
    }

    #[getter]
    fn diameter(&self) -> f64 {
        self.inner.diameter
    }

    #[allow(clippy::type_complexity)]
    fn observation_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (low, high) = self.inner.observation_bounds();
        (PyArray1::from_slice(py, &low), PyArray1::from_slice(py, &high))
    }

    fn __reduce__(&self, py: Python<'_>) -> PyResult<(Py<PyAny>, (String,))> {
        Ok((py.get_type::<Model>().into_any().unbind(), (self.scenario_json(),)))
    }

    fn __repr__(&self) -> String {
        format!("Model({:?}, n_phases={})", self.inner.scenario.name, self.n_phases())
    }
}

/// The model of a scenario argument: a `Model` (shared as it is) or JSON text (validated now).
fn model_of(scenario: &Bound<'_, PyAny>) -> PyResult<Arc<CoreModel>> {
    if let Ok(m) = scenario.cast::<Model>() {
        return Ok(Arc::clone(&m.get().inner));
    }
    if let Ok(text) = scenario.extract::<&str>() {
        return Ok(Arc::new(core(CoreModel::from_json(text))?));
    }
    Err(PyTypeError::new_err(format!(
        "scenario must be a compush._core.Model or scenario JSON text, got {}",
        scenario.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
    )))
}

/// One CoM-search episode (`compush_core::Episode`).
#[pyclass(module = "compush._core")]
struct Episode {
    inner: CoreEpisode,
}

#[pymethods]
impl Episode {
    #[new]
    fn new(scenario: &Bound<'_, PyAny>, seed: u64) -> PyResult<Self> {
        let inner = core(CoreEpisode::new(model_of(scenario)?, seed))?;
        Ok(Episode { inner })
    }

    #[pyo3(signature = (seed=None, com=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        com: Option<(f64, f64)>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = core(self.inner.reset(seed, vec2(com)))?;
        Ok(convert::observation(py, obs.to_array()))
    }

    #[pyo3(signature = (model, seed, com=None))]
    fn reset_on<'py>(
        &mut self,
        py: Python<'py>,
        model: &Model,
        seed: u64,
        com: Option<(f64, f64)>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = core(self.inner.reset_on(Arc::clone(&model.inner), seed, vec2(com)))?;
        Ok(convert::observation(py, obs.to_array()))
    }

    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        heading: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, f64, bool, bool)> {
        let out = core(self.inner.step(heading))?;
        Ok((
            convert::observation(py, out.observation.to_array()),
            out.reward.error,
            out.reward.time,
            out.terminated,
            out.phase_ended,
        ))
    }

    /// One Gymnasium step: `(observation, reward, terminated, truncated, info)` with the
    /// per-step info entries; the env adds the final-step entries.
    #[allow(clippy::type_complexity)]
    fn env_step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
        time_limit_s: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool, Bound<'py, PyDict>)> {
        let out = core(self.inner.step_action(convert::action(action)?))?;
        let truncated = self.inner.past_time_limit(time_limit_s);
        let info = convert::step_info(py, self.inner.phase(), out.phase_ended, self.inner.time(), &out.reward)?;
        Ok((
            convert::observation(py, out.observation.to_array()),
            out.reward.error + out.reward.time,
            out.terminated,
            truncated,
            info,
        ))
    }

    fn result(&self) -> Option<convert::Outcome> {
        self.inner.result().map(|r| convert::result(self.inner.model(), r))
    }

    fn snapshot(&self) -> String {
        self.inner.snapshot()
    }

    #[staticmethod]
    fn restore(snapshot: &str) -> PyResult<Episode> {
        let inner = core(CoreEpisode::restore(snapshot))?;
        Ok(Episode { inner })
    }

    fn scene(&self) -> convert::Scene {
        convert::scene(&self.inner)
    }

    #[getter]
    fn model(&self) -> Model {
        Model { inner: Arc::clone(self.inner.model()) }
    }

    #[getter]
    fn phase(&self) -> usize {
        self.inner.phase()
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    #[getter]
    fn n_phases(&self) -> usize {
        self.inner.model().attachments.len()
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    #[getter]
    fn done(&self) -> bool {
        self.inner.is_done()
    }

    #[getter]
    fn diameter(&self) -> f64 {
        self.inner.model().diameter
    }

    #[getter]
    fn dt_control(&self) -> f64 {
        self.inner.model().scenario.timing.dt_control
    }

    #[getter]
    fn scenario_json(&self) -> String {
        self.inner.model().scenario.to_json()
    }

    #[allow(clippy::type_complexity)]
    fn observation_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (low, high) = self.inner.model().observation_bounds();
        (PyArray1::from_slice(py, &low), PyArray1::from_slice(py, &high))
    }
}

/// N episodes stepped in one call (`compush_core::Batch`).
#[pyclass(module = "compush._core")]
struct Batch {
    inner: CoreBatch,
}

impl Batch {
    fn index(&self, index: isize) -> PyResult<usize> {
        let len = self.inner.len();
        usize::try_from(index)
            .ok()
            .filter(|&i| i < len)
            .ok_or_else(|| PyIndexError::new_err(format!("index {index} is outside the batch of {len}")))
    }

    fn episode(&self, index: isize) -> PyResult<&CoreEpisode> {
        let i = self.index(index)?;
        core(self.inner.episode(i))
    }
}

/// The borrowed clock buffers of `Batch.step` and `Batch.reset`: all three or none.
type Clocks<'py> =
    (numpy::PyReadwriteArray1<'py, f64>, numpy::PyReadwriteArray1<'py, i64>, numpy::PyReadwriteArray1<'py, i64>);

impl Batch {
    fn clock_buffers<'py>(
        &self,
        time: Option<&Bound<'py, PyAny>>,
        phase: Option<&Bound<'py, PyAny>>,
        steps: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Option<Clocks<'py>>> {
        let n = self.inner.len();
        match (time, phase, steps) {
            (None, None, None) => Ok(None),
            (Some(t), Some(p), Some(s)) => Ok(Some((
                convert::writeable_1d::<f64>(t, "time", "float64", n)?,
                convert::writeable_1d::<i64>(p, "phase", "int64", n)?,
                convert::writeable_1d::<i64>(s, "steps", "int64", n)?,
            ))),
            _ => Err(pyo3::exceptions::PyValueError::new_err("time, phase and steps must be given together")),
        }
    }

    /// Writes the episodes' clocks (all, or row `only`) into the buffers, when given.
    fn write_clocks(
        &self,
        time: Option<&Bound<'_, PyAny>>,
        phase: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
        only: Option<usize>,
    ) -> PyResult<()> {
        let Some((mut t, mut p, mut s)) = self.clock_buffers(time, phase, steps)? else {
            return Ok(());
        };
        let contiguous =
            |what: &str, e: numpy::AsSliceError| pyo3::exceptions::PyValueError::new_err(format!("{what}: {e}"));
        let clocks = BatchClocks {
            time: t.as_slice_mut().map_err(|e| contiguous("time", e))?,
            phase: p.as_slice_mut().map_err(|e| contiguous("phase", e))?,
            steps: s.as_slice_mut().map_err(|e| contiguous("steps", e))?,
        };
        core(self.inner.write_clocks(clocks, only))
    }
}

#[pymethods]
impl Batch {
    #[new]
    fn new(scenarios: Vec<Bound<'_, PyAny>>, seeds: Vec<u64>) -> PyResult<Self> {
        // A Model is shared as it is; identical scenario texts share one model too: a
        // 16384-env batch of one scenario builds it once.
        let mut cache: HashMap<String, Arc<CoreModel>> = HashMap::new();
        let mut models = Vec::with_capacity(scenarios.len());
        for scenario in &scenarios {
            let model = match scenario.cast::<Model>() {
                Ok(m) => Arc::clone(&m.get().inner),
                Err(_) => {
                    let text: String = scenario.extract().map_err(|_| {
                        PyTypeError::new_err("scenarios must hold compush._core.Model objects or scenario JSON text")
                    })?;
                    match cache.get(&text) {
                        Some(m) => Arc::clone(m),
                        None => {
                            let m = model_of(scenario)?;
                            cache.insert(text, Arc::clone(&m));
                            m
                        }
                    }
                }
            };
            models.push(model);
        }
        let inner = core(CoreBatch::new(models, &seeds))?;
        Ok(Batch { inner })
    }

    /// A batch continuing the episodes of `snapshots` (from `snapshot(i)`), in order; episodes
    /// whose scenarios are equal share one model.
    #[staticmethod]
    fn restore(py: Python<'_>, snapshots: Vec<String>) -> PyResult<Batch> {
        let episodes = py.detach(|| {
            let mut models: Vec<Arc<CoreModel>> = Vec::new();
            let mut episodes = Vec::with_capacity(snapshots.len());
            for text in &snapshots {
                let shared = models.iter().find_map(|m| CoreEpisode::restore_with_model(Arc::clone(m), text).ok());
                let episode = match shared {
                    Some(e) => e,
                    None => {
                        let e = CoreEpisode::restore(text)?;
                        models.push(Arc::clone(e.model()));
                        e
                    }
                };
                episodes.push(episode);
            }
            Ok::<_, compush_core::SimError>(episodes)
        });
        Ok(Batch { inner: CoreBatch::from_episodes(core(episodes)?) })
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    #[pyo3(signature = (index, seed, com, observations, *, time=None, phase=None, steps=None))]
    #[allow(clippy::too_many_arguments)]
    fn reset(
        &mut self,
        index: isize,
        seed: Option<u64>,
        com: Option<(f64, f64)>,
        observations: &Bound<'_, PyAny>,
        time: Option<&Bound<'_, PyAny>>,
        phase: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let i = self.index(index)?;
        let mut obs = convert::observations_2d(observations, "observations", self.inner.len())?;
        let slice =
            obs.as_slice_mut().map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("observations: {e}")))?;
        core(self.inner.reset(i, seed, vec2(com), slice))?;
        self.write_clocks(time, phase, steps, Some(i))
    }

    /// Resets the episodes `lanes` (seeds, CoMs and models per lane), in parallel with the GIL
    /// released, and writes their observations and clocks.
    #[pyo3(signature = (lanes, seeds, observations, coms=None, models=None, *, time=None, phase=None, steps=None))]
    #[allow(clippy::too_many_arguments)]
    fn reset_lanes(
        &mut self,
        py: Python<'_>,
        lanes: Vec<isize>,
        seeds: Vec<u64>,
        observations: &Bound<'_, PyAny>,
        coms: Option<Vec<Option<(f64, f64)>>>,
        models: Option<Vec<Option<PyRef<'_, Model>>>>,
        time: Option<&Bound<'_, PyAny>>,
        phase: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let k = lanes.len();
        let per_lane = |what: &str, len: usize| {
            if len == k {
                Ok(())
            } else {
                Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "{what} must have one entry per lane ({k}), got {len}"
                )))
            }
        };
        per_lane("seeds", seeds.len())?;
        if let Some(c) = &coms {
            per_lane("coms", c.len())?;
        }
        if let Some(m) = &models {
            per_lane("models", m.len())?;
        }
        self.clock_buffers(time, phase, steps)?;
        let mut resets = Vec::with_capacity(k);
        for (j, (lane, seed)) in lanes.iter().zip(seeds).enumerate() {
            resets.push(compush_core::LaneReset {
                index: self.index(*lane)?,
                seed,
                com: vec2(coms.as_ref().and_then(|c| c[j])),
                model: models.as_ref().and_then(|m| m[j].as_ref().map(|m| Arc::clone(&m.inner))),
            });
        }
        let mut obs = convert::observations_2d(observations, "observations", self.inner.len())?;
        let slice =
            obs.as_slice_mut().map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("observations: {e}")))?;
        let batch = &mut self.inner;
        core(py.detach(move || batch.reset_lanes(&resets, slice)))?;
        drop(obs);
        self.write_clocks(time, phase, steps, None)
    }

    #[pyo3(signature = (index, model, seed, com, observations, *, time=None, phase=None, steps=None))]
    #[allow(clippy::too_many_arguments)]
    fn reset_on(
        &mut self,
        index: isize,
        model: &Model,
        seed: u64,
        com: Option<(f64, f64)>,
        observations: &Bound<'_, PyAny>,
        time: Option<&Bound<'_, PyAny>>,
        phase: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let i = self.index(index)?;
        let mut obs = convert::observations_2d(observations, "observations", self.inner.len())?;
        let slice =
            obs.as_slice_mut().map_err(|e| pyo3::exceptions::PyValueError::new_err(format!("observations: {e}")))?;
        core(self.inner.reset_on(i, Arc::clone(&model.inner), seed, vec2(com), slice))?;
        self.write_clocks(time, phase, steps, Some(i))
    }

    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (
        headings, observations, rewards, reward_error, reward_time, terminated, phase_ended, active=None,
        *, time=None, phase=None, steps=None
    ))]
    fn step(
        &mut self,
        py: Python<'_>,
        headings: &Bound<'_, PyAny>,
        observations: &Bound<'_, PyAny>,
        rewards: &Bound<'_, PyAny>,
        reward_error: &Bound<'_, PyAny>,
        reward_time: &Bound<'_, PyAny>,
        terminated: &Bound<'_, PyAny>,
        phase_ended: &Bound<'_, PyAny>,
        active: Option<&Bound<'_, PyAny>>,
        time: Option<&Bound<'_, PyAny>>,
        phase: Option<&Bound<'_, PyAny>>,
        steps: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let n = self.inner.len();
        // The clock buffers are checked before anything is stepped.
        self.clock_buffers(time, phase, steps)?;
        let headings = convert::readonly_1d::<f64>(headings, "headings", "float64", n)?;
        let active = active.map(|a| convert::readonly_1d::<bool>(a, "active", "bool", n)).transpose()?;
        let mut obs = convert::observations_2d(observations, "observations", n)?;
        let mut rew = convert::writeable_1d::<f64>(rewards, "rewards", "float64", n)?;
        let mut r_err = convert::writeable_1d::<f64>(reward_error, "reward_error", "float64", n)?;
        let mut r_time = convert::writeable_1d::<f64>(reward_time, "reward_time", "float64", n)?;
        let mut term = convert::writeable_1d::<bool>(terminated, "terminated", "bool", n)?;
        let mut ended = convert::writeable_1d::<bool>(phase_ended, "phase_ended", "bool", n)?;
        let contiguous =
            |what: &str, e: numpy::AsSliceError| pyo3::exceptions::PyValueError::new_err(format!("{what}: {e}"));
        let headings = headings.as_slice().map_err(|e| contiguous("headings", e))?;
        let active = active.as_ref().map(|a| a.as_slice().map_err(|e| contiguous("active", e))).transpose()?;
        let out = BatchOutput {
            observations: obs.as_slice_mut().map_err(|e| contiguous("observations", e))?,
            rewards: rew.as_slice_mut().map_err(|e| contiguous("rewards", e))?,
            reward_error: r_err.as_slice_mut().map_err(|e| contiguous("reward_error", e))?,
            reward_time: r_time.as_slice_mut().map_err(|e| contiguous("reward_time", e))?,
            terminated: term.as_slice_mut().map_err(|e| contiguous("terminated", e))?,
            phase_ended: ended.as_slice_mut().map_err(|e| contiguous("phase_ended", e))?,
        };
        let batch = &mut self.inner;
        core(py.detach(move || batch.step_where(headings, active, out)))?;
        self.write_clocks(time, phase, steps, None)
    }

    fn result(&self, index: isize) -> PyResult<Option<convert::Outcome>> {
        let e = self.episode(index)?;
        Ok(e.result().map(|r| convert::result(e.model(), r)))
    }

    fn scene(&self, index: isize) -> PyResult<convert::Scene> {
        Ok(convert::scene(self.episode(index)?))
    }

    fn model(&self, index: isize) -> PyResult<Model> {
        Ok(Model { inner: Arc::clone(self.episode(index)?.model()) })
    }

    fn snapshot(&self, index: isize) -> PyResult<String> {
        Ok(self.episode(index)?.snapshot())
    }

    fn set_parallel_threshold(&mut self, n: usize) {
        self.inner.set_parallel_threshold(n);
    }
}

/// A payload family over a base scenario (`compush_core::PayloadFamily`): the scenarios of its
/// train and test splits, each model built on first use and shared from then on.
#[pyclass(frozen, module = "compush._core")]
struct PayloadFamily {
    inner: Arc<CorePayloadFamily>,
}

/// The split a Python string names.
fn split_of(split: &str) -> PyResult<Split> {
    Split::parse(split).ok_or_else(|| {
        pyo3::exceptions::PyValueError::new_err(format!("split must be 'train' or 'test', got {split:?}"))
    })
}

#[pymethods]
impl PayloadFamily {
    #[new]
    fn new(py: Python<'_>, spec_json: &str, base: &Bound<'_, PyAny>) -> PyResult<Self> {
        let base = model_of(base)?.scenario.clone();
        let inner = core(py.detach(|| CorePayloadFamily::new(PayloadFamilySpec::from_json(spec_json)?, base)))?;
        Ok(PayloadFamily { inner: Arc::new(inner) })
    }

    #[getter]
    fn spec_json(&self) -> String {
        self.inner.spec().to_json()
    }

    #[getter]
    fn base_json(&self) -> String {
        self.inner.base().to_json()
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.spec().name.clone()
    }

    #[getter]
    fn n_train(&self) -> usize {
        self.inner.len(Split::Train)
    }

    #[getter]
    fn n_test(&self) -> usize {
        self.inner.len(Split::Test)
    }

    fn split_len(&self, split: &str) -> PyResult<usize> {
        Ok(self.inner.len(split_of(split)?))
    }

    fn split_seed(&self, split: &str, index: usize) -> PyResult<u64> {
        Ok(self.inner.spec().split_seed(split_of(split)?, index))
    }

    fn model(&self, py: Python<'_>, split: &str, index: isize) -> PyResult<Model> {
        let split = split_of(split)?;
        let len = self.inner.len(split);
        let i = usize::try_from(index)
            .ok()
            .filter(|&i| i < len)
            .ok_or_else(|| PyIndexError::new_err(format!("index {index} is outside the {split} split of {len}")))?;
        let family = &self.inner;
        Ok(Model { inner: core(py.detach(|| family.model(split, i)))? })
    }

    fn draw(&self, py: Python<'_>, seed: u64) -> PyResult<Model> {
        let family = &self.inner;
        let model = core(py.detach(|| family.spec().draw_model(family.base(), seed)))?;
        Ok(Model { inner: Arc::new(model) })
    }

    fn __reduce__(&self, py: Python<'_>) -> PyResult<(Py<PyAny>, (String, String))> {
        Ok((py.get_type::<PayloadFamily>().into_any().unbind(), (self.spec_json(), self.base_json())))
    }

    fn __repr__(&self) -> String {
        format!("PayloadFamily({:?}, n_train={}, n_test={})", self.inner.spec().name, self.n_train(), self.n_test())
    }
}

/// The push physics without the task (`compush_core::Simulator`).
#[pyclass(module = "compush._core")]
struct Simulator {
    inner: CoreSimulator,
}

impl Simulator {
    /// Wraps a core simulator whose long calls stop on a pending signal (Ctrl-C).
    fn interruptible(mut inner: CoreSimulator) -> Simulator {
        inner.set_interrupt(Some(errors::signal_pending));
        Simulator { inner }
    }
}

#[pymethods]
impl Simulator {
    #[new]
    fn new(scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Simulator::interruptible(CoreSimulator::new(model_of(scenario)?)))
    }

    #[pyo3(signature = (com=None))]
    fn reset(&mut self, com: Option<(f64, f64)>) -> PyResult<()> {
        core(self.inner.reset(vec2(com)))
    }

    fn set_velocity(&mut self, vx: f64, vy: f64, omega: f64) -> PyResult<()> {
        core(self.inner.set_velocity(vx, vy, omega))
    }

    fn push(&mut self, heading: f64, force: f64, duration: f64) -> PyResult<()> {
        core(self.inner.push(heading, force, duration))
    }

    fn free(&mut self, duration: f64) -> PyResult<()> {
        core(self.inner.free(duration))
    }

    fn attach(&mut self, angle_deg: f64) -> PyResult<()> {
        core(self.inner.attach(angle_deg))
    }

    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.state();
        let d = PyDict::new(py);
        d.set_item("x", s.x)?;
        d.set_item("y", s.y)?;
        d.set_item("theta", s.theta)?;
        d.set_item("vx", s.vx)?;
        d.set_item("vy", s.vy)?;
        d.set_item("omega", s.omega)?;
        d.set_item("t", s.t)?;
        Ok(d)
    }

    #[getter]
    fn scenario_json(&self) -> String {
        self.inner.model().scenario.to_json()
    }

    fn snapshot(&self) -> String {
        self.inner.snapshot()
    }

    #[staticmethod]
    fn restore(snapshot: &str) -> PyResult<Simulator> {
        Ok(Simulator::interruptible(core(CoreSimulator::restore(snapshot))?))
    }
}

/// The limit surface of a scenario's payload on its floor (`compush_core::LimitSurface`).
#[pyclass(module = "compush._core")]
struct LimitSurface {
    inner: CoreLimitSurface,
}

#[pymethods]
impl LimitSurface {
    #[new]
    #[pyo3(signature = (scenario, com=None))]
    fn new(scenario: &Bound<'_, PyAny>, com: Option<(f64, f64)>) -> PyResult<Self> {
        let model = model_of(scenario)?;
        let body = match vec2(com) {
            Some(c) => core(model.body(c, "com"))?,
            None => model.nominal_body.clone(),
        };
        Ok(LimitSurface { inner: CoreLimitSurface::new(&body) })
    }

    fn wrench<'py>(&self, py: Python<'py>, twists: &Bound<'py, PyAny>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let xs = convert::rows::<3>(twists, "twists")?;
        let out = core(py.detach(|| self.inner.wrench_rows(&xs, &mut errors::signal_check())))?;
        let out: Vec<Vec<f64>> = out.iter().map(|w| w.to_vec()).collect();
        Ok(numpy::PyArray2::from_vec2(py, &out)?)
    }

    fn dissipation<'py>(&self, py: Python<'py>, twists: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let xs = convert::rows::<3>(twists, "twists")?;
        let out = core(py.detach(|| self.inner.dissipation_rows(&xs, &mut errors::signal_check())))?;
        Ok(PyArray1::from_vec(py, out))
    }

    #[allow(clippy::type_complexity)]
    fn twist<'py>(
        &self,
        py: Python<'py>,
        wrenches: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, numpy::PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let ws = convert::rows::<3>(wrenches, "wrenches")?;
        let motions = core(py.detach(|| self.inner.twist_rows(&ws, &mut errors::signal_check())))?;
        let twists: Vec<Vec<f64>> = motions.iter().map(|m| m.twist.to_vec()).collect();
        Ok((
            numpy::PyArray2::from_vec2(py, &twists)?,
            PyArray1::from_vec(py, motions.iter().map(|m| m.load_factor).collect()),
            PyArray1::from_vec(py, motions.iter().map(|m| m.sticks).collect()),
            PyArray1::from_vec(py, motions.iter().map(|m| m.pivots).collect()),
        ))
    }

    #[getter]
    fn max_force(&self) -> f64 {
        self.inner.max_force()
    }

    #[getter]
    fn max_moment(&self) -> f64 {
        self.inner.max_moment()
    }

    #[getter]
    fn length(&self) -> f64 {
        self.inner.length()
    }
}

/// A point pusher replayed quasi-statically (`compush_core::robot::point_pusher::PointPusher`).
#[pyclass(module = "compush._core")]
struct PointPusher {
    inner: CorePointPusher,
}

#[pymethods]
impl PointPusher {
    #[new]
    fn new(scenario: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PointPusher { inner: CorePointPusher::new(&*model_of(scenario)?) })
    }

    #[allow(clippy::type_complexity)]
    fn replay<'py>(
        &self,
        py: Python<'py>,
        start: (f64, f64, f64),
        path: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, numpy::PyArray2<f64>>, Bound<'py, PyArray1<u8>>)> {
        let points = convert::rows::<2>(path, "path")?;
        if !(start.0.is_finite() && start.1.is_finite() && start.2.is_finite())
            || points.iter().flatten().any(|v| !v.is_finite())
        {
            return Err(pyo3::exceptions::PyValueError::new_err("start and path must be finite numbers"));
        }
        let path: Vec<Vec2> = points.iter().map(|p| Vec2::new(p[0], p[1])).collect();
        let start = ComPose { x: start.0, y: start.1, yaw: start.2 };
        let out = core(py.detach(|| self.inner.replay_interruptible(start, &path, &mut errors::signal_pending)))?;
        let poses: Vec<Vec<f64>> = out.iter().map(|(p, _)| vec![p.x, p.y, p.yaw]).collect();
        let modes: Vec<u8> = out
            .iter()
            .map(|(_, m)| match m {
                ContactMode::Free => 0,
                ContactMode::Sticking => 1,
                ContactMode::Sliding => 2,
            })
            .collect();
        let poses = if poses.is_empty() {
            numpy::PyArray2::zeros(py, [0, 3], false)
        } else {
            numpy::PyArray2::from_vec2(py, &poses)?
        };
        Ok((poses, PyArray1::from_vec(py, modes)))
    }
}

/// The JSON text of a shipped preset, every default filled in.
#[pyfunction]
fn preset_json(name: &str) -> PyResult<String> {
    Ok(core(Scenario::preset(name))?.to_json())
}

/// The JSON text of a shipped payload family, every default filled in.
#[pyfunction]
fn family_json(name: &str) -> PyResult<String> {
    Ok(core(PayloadFamilySpec::named(name))?.to_json())
}

/// Validates a scenario (as `Model::new` does) and returns it re-serialised with every default.
#[pyfunction]
fn validate_scenario(scenario_json: &str) -> PyResult<String> {
    let model = core(CoreModel::from_json(scenario_json))?;
    Ok(model.scenario.to_json())
}

/// The least-squares intersection of lines (`compush_core::task::intersect_lines`): what the
/// episode's estimate is.
#[pyfunction]
fn intersect_lines(lines: Vec<((f64, f64), (f64, f64))>) -> PyResult<Option<(f64, f64)>> {
    if lines.iter().any(|((px, py), (dx, dy))| ![px, py, dx, dy].iter().all(|v| v.is_finite())) {
        return Err(pyo3::exceptions::PyValueError::new_err("lines must hold finite numbers"));
    }
    let lines: Vec<(Vec2, Vec2)> =
        lines.iter().map(|((px, py), (dx, dy))| (Vec2::new(*px, *py), Vec2::new(*dx, *dy))).collect();
    Ok(compush_core::task::intersect_lines(&lines).map(convert::pair))
}

/// The scenario (JSON text) and reset CoM that realise the true CoM `com`
/// (`compush_core::model::scenario_for_com`).
#[pyfunction]
fn scenario_for_com(scenario_json: &str, com: (f64, f64)) -> PyResult<(String, Option<(f64, f64)>)> {
    if !(com.0.is_finite() && com.1.is_finite()) {
        return Err(pyo3::exceptions::PyValueError::new_err(format!("com must be two finite numbers, got {com:?}")));
    }
    let scenario = core(Scenario::from_json(scenario_json))?;
    let (moved, reset) = compush_core::model::scenario_for_com(&scenario, Vec2::new(com.0, com.1));
    Ok((moved.to_json(), reset.map(convert::pair)))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let config_error = py.get_type::<errors::ConfigError>();
    // The class default, for a ConfigError raised from Python without a field.
    config_error.setattr("field", py.None())?;
    m.add("ConfigError", config_error)?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    let presets: Vec<&str> = CORE_PRESETS.iter().map(|(name, _)| *name).collect();
    m.add("PRESETS", presets)?;
    let families: Vec<&str> = CORE_FAMILIES.iter().map(|(name, _)| *name).collect();
    m.add("FAMILIES", families)?;
    m.add("OBS_NAMES", OBS_NAMES.to_vec())?;
    m.add("OBS_LOW", PyArray1::from_slice(py, &OBS_LOW))?;
    m.add("OBS_HIGH", PyArray1::from_slice(py, &OBS_HIGH))?;
    m.add("HEADING_LIMIT", HEADING_LIMIT)?;
    m.add("REGION_CHI2_95", compush_core::task::estimate::REGION_CHI2_95)?;
    m.add_function(wrap_pyfunction!(preset_json, m)?)?;
    m.add_function(wrap_pyfunction!(family_json, m)?)?;
    m.add_function(wrap_pyfunction!(validate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(intersect_lines, m)?)?;
    m.add_function(wrap_pyfunction!(scenario_for_com, m)?)?;
    m.add_class::<Model>()?;
    m.add_class::<PayloadFamily>()?;
    m.add_class::<convert::Line>()?;
    m.add_class::<convert::Outcome>()?;
    m.add_class::<convert::Scene>()?;
    m.add_class::<Episode>()?;
    m.add_class::<Batch>()?;
    m.add_class::<Simulator>()?;
    m.add_class::<LimitSurface>()?;
    m.add_class::<PointPusher>()?;
    Ok(())
}
