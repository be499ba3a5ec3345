//! The core's typed errors as named Python exceptions, variant by variant.
//!
//! The orphan rule forbids `impl From<compush_core::ConfigError> for PyErr` here, so every core
//! error passes through the [`CoreError`] newtype; `?` on a core result inside a `PyResult`
//! function then converts it in one step. Messages are the core's `Display` text, which names
//! the field or input and its value.

use compush_core::{BatchError, ConfigError as CoreConfigError, SimError};
use pyo3::create_exception;
use pyo3::exceptions::{PyIndexError, PyRuntimeError, PyValueError};
use pyo3::types::PyAnyMethods;
use pyo3::PyErr;

create_exception!(
    compush._core,
    ConfigError,
    PyValueError,
    "A scenario (or a CoM, or a preset name) the simulator cannot accept; the message names the field and its value."
);

create_exception!(
    compush._core,
    SimulationError,
    PyRuntimeError,
    "A simulation call refused in its context: stepping an ended episode, or a snapshot that does not decode."
);

/// Any error of the core, on its way to becoming a Python exception.
pub enum CoreError {
    /// An invalid scenario or CoM.
    Config(CoreConfigError),
    /// A refused simulation call.
    Sim(SimError),
}

impl From<CoreConfigError> for CoreError {
    fn from(e: CoreConfigError) -> Self {
        CoreError::Config(e)
    }
}

impl From<SimError> for CoreError {
    fn from(e: SimError) -> Self {
        CoreError::Sim(e)
    }
}

impl From<BatchError> for CoreError {
    fn from(e: BatchError) -> Self {
        match e {
            BatchError::Config(c) => CoreError::Config(c),
            BatchError::Sim(s) => CoreError::Sim(s),
        }
    }
}

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> PyErr {
        match e {
            CoreError::Config(c) => config_error(&c),
            CoreError::Sim(s) => sim_error(&s),
        }
    }
}

/// A `ConfigError` whose `field` attribute is the core's field path (`floor.mu`; `scenario`
/// for the document as a whole; `preset` for an unknown preset name).
fn config_error(e: &CoreConfigError) -> PyErr {
    config_error_saying(e.to_string(), e)
}

/// A `ConfigError` for `e` with the message `message` (which says where the scenario came from).
fn config_error_saying(message: String, e: &CoreConfigError) -> PyErr {
    let err = ConfigError::new_err(message);
    let field = e.field().map(str::to_string);
    pyo3::Python::attach(|py| {
        // Setting an attribute on a fresh exception instance cannot fail short of memory
        // exhaustion; the error then still carries the field in its message.
        let _ = err.value(py).setattr("field", field);
    });
    err
}

fn sim_error(e: &SimError) -> PyErr {
    match e {
        // A bad argument is the caller's value, not the simulation's state: the exception users
        // already catch for bad values.
        SimError::NonFinite { .. } | SimError::OutOfRange { .. } | SimError::BufferLength { .. } => {
            PyValueError::new_err(e.to_string())
        }
        SimError::Index { .. } => PyIndexError::new_err(e.to_string()),
        // The check that stopped the call saw a signal whose handler raised: re-raise that
        // exception (KeyboardInterrupt for Ctrl-C).
        SimError::Interrupted => PENDING_SIGNAL
            .with(|pending| pending.borrow_mut().take())
            .unwrap_or_else(|| pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string())),
        SimError::EpisodeOver | SimError::Snapshot { .. } | SimError::Diverged { .. } => {
            SimulationError::new_err(e.to_string())
        }
        // A snapshot's scenario that fails validation is a scenario error, field and all.
        SimError::SnapshotScenario(c) => config_error_saying(e.to_string(), c),
    }
}

thread_local! {
    /// The exception a signal handler raised inside [`signal_pending`], until the interrupted
    /// call returns and re-raises it.
    static PENDING_SIGNAL: std::cell::RefCell<Option<PyErr>> = const { std::cell::RefCell::new(None) };
}

/// The interrupt check of long core calls: runs Python's pending signal handlers (taking the
/// GIL if the call released it) and says whether one raised.
pub fn signal_pending() -> bool {
    pyo3::Python::attach(|py| match py.check_signals() {
        Ok(()) => false,
        Err(err) => {
            PENDING_SIGNAL.with(|pending| *pending.borrow_mut() = Some(err));
            true
        }
    })
}

/// An interrupt check for calls made of many short steps: [`signal_pending`] at most every
/// 20 ms (it takes the GIL), so Ctrl-C stops the call within about that.
pub fn signal_check() -> impl FnMut() -> bool {
    let mut last = std::time::Instant::now();
    move || {
        if last.elapsed() < std::time::Duration::from_millis(20) {
            return false;
        }
        last = std::time::Instant::now();
        signal_pending()
    }
}

/// Shorthand for `Result<T, CoreError>` converted at the boundary.
pub fn py<T, E: Into<CoreError>>(r: Result<T, E>) -> pyo3::PyResult<T> {
    r.map_err(|e| PyErr::from(e.into()))
}
