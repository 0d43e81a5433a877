//! `hsv._hsv`, the native part of the Python package `hsv` (PyO3; `docs/python.md`).
//!
//! Every function here is a thin front end over the library, like the CLI: a scenario is read by
//! `hsv_scenario::load_scenario` with `--set`-style overrides, flown by `hsv_scenario::run` /
//! `run_with` on the engine's one step (`hsv_sim::Simulation::step`), and reported with the types
//! that write `summary.json` (`hsv_scenario::output::Summary`) and print `hsv trim --json` /
//! `hsv linearize --json` (`hsv_scenario::linear`).
//!
//! - Runs release the GIL (`Python::detach`); a component written in Python (an observer, a
//!   controller) takes it back only inside its callback (`Python::attach`).
//! - A callback that raises stores its exception and the run stops at that control step (the
//!   command is made NaN, which the engine ends a run on); the function then raises that
//!   exception. Nothing is written to disk by any function but `hsv.campaign`.
//! - Every problem of a scenario, vehicle or campaign file raises `hsv.ScenarioError` (a
//!   `ValueError`) with the CLI's message (file:line, key, suggestion), but located at the
//!   override (`overrides["run.t-final-s"] = 'abc'`) when the value came from `overrides` or
//!   `seed`, with the serde type names said in Python's (`str`, `float`), and without the problems
//!   that only follow from another one (a bound stated in terms of a key that is itself wrong).
//!   Its `problems` attribute lists them as dicts. An argument of the wrong Python type raises
//!   `TypeError`, one out of range `ValueError`, both naming the argument.
//! - Native runs poll for signals (Ctrl-C raises `KeyboardInterrupt` within about 0.1 s) and call
//!   an optional `progress(t, t_final)` at the same cadence, both from the control step.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hsv_core::{
    BoxedChannelObserver, BoxedFahvController, ChannelSignals, Command, ControlTelemetry,
    Controller, Measurement, Observer, Reference, StateNotExposed,
};
use hsv_scenario::output::Summary;
use hsv_scenario::runner::FahvSimulation;
use hsv_scenario::{LoadError, RunOutput, Settings};
use hsv_sim::{MeasurementNoise, NoRecorder, ReferenceGenerator};
use numpy::{PyArray1, PyArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

create_exception!(
    hsv,
    ScenarioError,
    PyValueError,
    "A scenario, vehicle, campaign or override that cannot be used; the message is the CLI's (file:line, key, suggestion)."
);

/// The observer channels, in the order of `Settings::observers`.
const CHANNELS: [&str; 4] = ["v", "gamma", "alpha", "q"];

fn scenario_error(e: impl std::fmt::Display) -> PyErr {
    ScenarioError::new_err(e.to_string())
}

/// The Python name of a value's type (`str`, `float`, `numpy.ndarray`).
fn type_name(v: &Bound<'_, PyAny>) -> String {
    let t = v.get_type();
    let name = t.name().map(|n| n.to_string()).unwrap_or_default();
    match t.module().map(|m| m.to_string()) {
        Ok(m) if m != "builtins" => format!("{m}.{name}"),
        _ => name,
    }
}

fn repr(v: &Bound<'_, PyAny>) -> String {
    v.repr().map(|r| r.to_string()).unwrap_or_default()
}

/// A `seed`-like argument: `None`, or an int in 0..=2⁶⁴−1.
fn seed_arg(v: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<u64>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    if v.is_instance_of::<PyBool>() || !(v.is_instance_of::<PyInt>() || v.hasattr("__index__")?) {
        return Err(PyTypeError::new_err(format!(
            "{name}: expected an int, found {} {}",
            type_name(v),
            repr(v)
        )));
    }
    let i = v.call_method0("__index__")?;
    i.extract::<u64>().map(Some).map_err(|_| {
        PyValueError::new_err(format!(
            "{name}: expected an int from 0 to 2**64 - 1, found {}",
            repr(&i)
        ))
    })
}

/// A Python value as the text of a `--set key=value` (a `str` is taken as that text).
fn override_text(key: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<PyString>() {
        return v.extract::<String>();
    }
    toml_text(key, v, false)
}

fn toml_text(key: &str, v: &Bound<'_, PyAny>, quote_strings: bool) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(if v.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    // an int (or a numpy integer): its digits (TOML reports one beyond 64 bits, as for `--set`)
    if v.is_instance_of::<PyInt>() || (!v.is_instance_of::<PyFloat>() && v.hasattr("__index__")?) {
        return Ok(v.call_method0("__index__")?.str()?.to_string());
    }
    if v.is_instance_of::<PyString>() {
        let s: String = v.extract()?;
        return Ok(if quote_strings {
            toml::Value::String(s).to_string()
        } else {
            s
        });
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<String>> =
            v.try_iter()?.map(|i| toml_text(key, &i?, true)).collect();
        return Ok(format!("[{}]", items?.join(", ")));
    }
    // float, numpy scalars and anything else with __float__
    let x: f64 = v.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "overrides[{key:?}]: expected a bool, int, float, str or list, found {}",
            type_name(v)
        ))
    })?;
    if x.is_nan() {
        return Err(ScenarioError::new_err(format!(
            "overrides[{key:?}] = nan: expected a number, found NaN (a scenario value must be a number)"
        )));
    }
    // Rust's shortest round-trip form is a TOML float (`1e-7`, `12.0`, `inf`)
    Ok(format!("{x:?}"))
}

/// The `--set` list of `overrides` (then `seed=`), and where each key came from (its Python
/// spelling, for the messages).
struct Overrides {
    sets: Vec<String>,
    /// (key, the location a message shows: `overrides["k"] = 1.5` or `seed=-1`).
    origin: Vec<(String, String)>,
}

fn override_list(overrides: Option<&Bound<'_, PyDict>>, seed: Option<u64>) -> PyResult<Overrides> {
    let mut out = Overrides {
        sets: Vec::new(),
        origin: Vec::new(),
    };
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "overrides: keys must be str, found {} {}",
                    type_name(&k),
                    repr(&k)
                ))
            })?;
            out.sets.push(format!("{key}={}", override_text(&key, &v)?));
            out.origin
                .push((key.clone(), format!("overrides[{key:?}] = {}", repr(&v))));
        }
    }
    if let Some(s) = seed {
        out.sets.push(format!("seed={s}"));
        out.origin.push(("seed".into(), format!("seed={s}")));
    }
    Ok(out)
}

/// serde's words for a type, in Python's.
fn python_type_words(s: &str) -> String {
    let found = [
        ("string ", "str "),
        ("integer ", "int "),
        ("floating point ", "float "),
        ("boolean ", "bool "),
        ("sequence", "list"),
        ("map", "dict"),
    ];
    let expected = [
        ("f64", "a float"),
        ("f32", "a float"),
        ("u64", "an int >= 0"),
        ("usize", "an int >= 0"),
        ("u32", "an int >= 0"),
        ("i64", "an int"),
        ("a string", "a str"),
        ("a boolean", "a bool"),
        ("a sequence", "a list"),
    ];
    let Some(rest) = s.strip_prefix("invalid type: ") else {
        return s.to_string();
    };
    let Some((f, e)) = rest.split_once(", expected ") else {
        return s.to_string();
    };
    let mut f = f.to_string();
    for (a, b) in found {
        if let Some(x) = f.strip_prefix(a) {
            f = format!("{b}{x}");
            break;
        }
        if f == a.trim_end() {
            f = b.trim_end().to_string();
            break;
        }
    }
    let e = expected
        .iter()
        .find(|(a, _)| *a == e)
        .map(|(_, b)| b.to_string())
        .unwrap_or_else(|| e.to_string());
    format!("expected {e}, found {f}")
}

/// A load error in Python terms (module docs): located at the override when the key came from
/// `overrides` or `seed`, follow-on problems left out, the problems as a list of dicts.
fn load_error(py: Python<'_>, e: LoadError, origin: &[(String, String)]) -> PyErr {
    let LoadError::Invalid { path, problems } = &e else {
        return scenario_error(e);
    };
    // a problem stated in terms of another key that has its own problem follows from it
    let keys: Vec<&str> = problems
        .iter()
        .map(|p| p.key.as_str())
        .filter(|k| !k.is_empty())
        .collect();
    let kept: Vec<&hsv_scenario::Problem> = problems
        .iter()
        .filter(|p| {
            !keys
                .iter()
                .any(|k| *k != p.key && p.message.contains(&format!("{k} ")))
        })
        .collect();
    let mut lines = Vec::new();
    let list = PyList::empty(py);
    for p in &kept {
        let mut message = p.message.clone();
        let from = origin
            .iter()
            .find(|(k, _)| !p.key.is_empty() && *k == p.key);
        if let Some(i) = message.find(" (from --set ") {
            message.truncate(i);
        }
        if from.is_some() {
            message = python_type_words(&message);
        }
        let line = match from {
            Some((_, at)) => format!("{at}: {message}"),
            None => {
                let mut l = path.display().to_string();
                if let Some((a, b)) = p.location {
                    l.push_str(&format!(":{a}:{b}"));
                }
                l.push_str(": ");
                if !p.key.is_empty() {
                    l.push_str(&format!("key `{}`: ", p.key));
                }
                l + &message
            }
        };
        lines.push(line);
        let d = PyDict::new(py);
        let _ = d.set_item("key", &p.key);
        let _ = d.set_item("message", &message);
        let _ = d.set_item("source", if from.is_some() { "override" } else { "file" });
        let _ = d.set_item("file", path.display().to_string());
        // an override's problem has no line: the file's line is that of the value it replaced
        let at = p.location.filter(|_| from.is_none());
        let _ = d.set_item("line", at.map(|l| l.0));
        let _ = d.set_item("column", at.map(|l| l.1));
        let _ = list.append(d);
    }
    let err = ScenarioError::new_err(lines.join("\n"));
    let _ = err.value(py).setattr("problems", list);
    err
}

fn load(py: Python<'_>, path: &std::path::Path, o: &Overrides) -> PyResult<Settings> {
    py.detach(|| hsv_scenario::load_scenario(path, &o.sets))
        .map_err(|e: LoadError| load_error(py, e, &o.origin))
}

/// The exception of the first Python callback that raised, shared by a run's components.
#[derive(Clone, Default)]
struct ErrorSlot(Arc<Mutex<Option<PyErr>>>);

impl ErrorSlot {
    fn failed(&self) -> bool {
        self.0.lock().map(|g| g.is_some()).unwrap_or(true)
    }
    fn store(&self, e: PyErr) {
        if let Ok(mut g) = self.0.lock() {
            if g.is_none() {
                *g = Some(e);
            }
        }
    }
    fn take(&self) -> Option<PyErr> {
        self.0.lock().ok().and_then(|mut g| g.take())
    }
}

/// What a Python observer's `update(dt, signals)` receives (`hsv_core::ChannelSignals`), in the
/// channel's units (`docs/extending.md` §3).
#[pyclass(module = "hsv", name = "ChannelSignals", frozen, get_all)]
struct Signals {
    /// The channel: `v`, `gamma`, `alpha` or `q`.
    channel: &'static str,
    /// Tracking error e = z − z_d.
    e: f64,
    /// Sliding surface s.
    s: f64,
    /// Measured channel state z.
    z: f64,
    /// Nominal model rate f + g·u at the applied input.
    model_rate: f64,
}

#[pymethods]
impl Signals {
    fn __repr__(&self) -> String {
        format!(
            "ChannelSignals(channel={:?}, e={}, s={}, z={}, model_rate={})",
            self.channel, self.e, self.s, self.z, self.model_rate
        )
    }
}

/// An observer written in Python: `update(self, dt, signals) -> float` (and `reset(self)`, if it
/// has one, when the run starts).
struct PyObserver {
    obj: Py<PyAny>,
    channel: &'static str,
    err: ErrorSlot,
}

impl Observer for PyObserver {
    type Input = ChannelSignals;
    type Estimate = f64;
    fn update(&mut self, dt: f64, i: &ChannelSignals) -> f64 {
        if self.err.failed() {
            return f64::NAN;
        }
        Python::attach(|py| {
            let sig = Signals {
                channel: self.channel,
                e: i.e,
                s: i.s,
                z: i.z,
                model_rate: i.model_rate,
            };
            let channel = self.channel;
            let r = self
                .obj
                .call_method1(py, "update", (dt, sig))
                .and_then(|r| {
                    let r = r.bind(py);
                    if r.is_instance_of::<PyString>() {
                        return Err(wrong_estimate(channel, r));
                    }
                    r.extract::<f64>().map_err(|_| wrong_estimate(channel, r))
                });
            r.unwrap_or_else(|e| {
                self.err.store(e);
                f64::NAN
            })
        })
    }
    fn reset(&mut self) {
        call_reset(&self.obj, &self.err);
    }
}

fn wrong_estimate(channel: &str, r: &Bound<'_, PyAny>) -> PyErr {
    PyTypeError::new_err(format!(
        "observers[{channel:?}].update returned {} {}, expected a float (the estimate D̂ of channel {channel})",
        type_name(r),
        repr(r)
    ))
}

fn call_reset(obj: &Py<PyAny>, err: &ErrorSlot) {
    Python::attach(|py| {
        let o = obj.bind(py);
        if o.hasattr("reset").unwrap_or(false) {
            if let Err(e) = o.call_method0("reset") {
                err.store(e);
            }
        }
    })
}

/// (φ, δe) from a tuple, list or numpy array of two numbers.
fn two_floats(v: &Bound<'_, PyAny>, what: &str) -> PyResult<(f64, f64)> {
    if let Ok(t) = v.extract::<(f64, f64)>() {
        return Ok(t);
    }
    match v.extract::<Vec<f64>>() {
        Ok(x) if x.len() == 2 => Ok((x[0], x[1])),
        _ => Err(PyTypeError::new_err(format!(
            "{what}: expected (phi, delta_e), two numbers, found {} {}",
            type_name(v),
            repr(v)
        ))),
    }
}

/// The reference a Python controller reads.
#[pyclass(module = "hsv", name = "Reference", frozen, get_all)]
struct PyReference {
    /// V_d \[ft/s\].
    v: f64,
    /// V̇_d \[ft/s²\].
    v_dot: f64,
    /// V̈_d \[ft/s³\].
    v_ddot: f64,
    /// h_d \[ft\].
    h: f64,
    /// ḣ_d \[ft/s\].
    h_dot: f64,
    /// ḧ_d \[ft/s²\].
    h_ddot: f64,
}

/// The measurement a Python controller reads.
#[pyclass(module = "hsv", name = "Measurement", frozen, get_all)]
struct PyMeasurement {
    /// t \[s\].
    t: f64,
    /// V \[ft/s\].
    v: f64,
    /// γ \[rad\].
    gamma: f64,
    /// h \[ft\].
    h: f64,
    /// α \[rad\].
    alpha: f64,
    /// q \[rad/s\].
    q: f64,
    /// φ applied over the last control period \[-\].
    phi: f64,
    /// δe applied over the last control period \[rad\].
    delta_e: f64,
}

/// A controller written in Python: `control(self, dt, reference, measurement) -> (phi, delta_e)`.
struct PyController {
    obj: Py<PyAny>,
    err: ErrorSlot,
}

impl Controller for PyController {
    type Reference = Reference;
    type Measurement = Measurement;
    type Command = Command;
    fn control(&mut self, dt: f64, r: &Reference, y: &Measurement) -> Command {
        let nan = Command {
            phi: f64::NAN,
            delta_e: f64::NAN,
        };
        if self.err.failed() {
            return nan;
        }
        Python::attach(|py| {
            let rr = PyReference {
                v: r.v,
                v_dot: r.v_dot,
                v_ddot: r.v_ddot,
                h: r.h,
                h_dot: r.h_dot,
                h_ddot: r.h_ddot,
            };
            let m = PyMeasurement {
                t: y.t,
                v: y.x.v,
                gamma: y.x.gamma,
                h: y.x.h,
                alpha: y.x.alpha,
                q: y.x.q,
                phi: y.u_applied.phi,
                delta_e: y.u_applied.delta_e,
            };
            let out = self
                .obj
                .call_method1(py, "control", (dt, rr, m))
                .and_then(|c| two_floats(c.bind(py), "controller.control returned"));
            match out {
                Ok((phi, delta_e)) => Command { phi, delta_e },
                Err(e) => {
                    self.err.store(e);
                    nan
                }
            }
        })
    }
    fn name(&self) -> String {
        "python".into()
    }
    fn reset(&mut self) {
        call_reset(&self.obj, &self.err);
    }
}

/// Wall time between two signal checks (and `progress` calls) of a native run.
const POLL_EVERY: Duration = Duration::from_millis(100);
/// Control steps between two looks at the clock.
const POLL_STEPS: u32 = 64;

/// The periodic look of a native run at Python: pending signals (Ctrl-C) and the `progress`
/// callback, every [`POLL_EVERY`] of wall time, from the control step.
struct Watch {
    progress: Option<Py<PyAny>>,
    t_final: f64,
    steps: u32,
    last: Instant,
}

impl Watch {
    fn new(progress: Option<Py<PyAny>>, t_final: f64) -> Self {
        Watch {
            progress,
            t_final,
            steps: 0,
            last: Instant::now(),
        }
    }
    fn poll(&mut self, t: f64, err: &ErrorSlot) {
        self.steps += 1;
        if self.steps < POLL_STEPS {
            return;
        }
        self.steps = 0;
        if self.last.elapsed() < POLL_EVERY {
            return;
        }
        self.last = Instant::now();
        Python::attach(|py| {
            // only the main thread receives signals; elsewhere this returns Ok
            if let Err(e) = py.check_signals() {
                err.store(e);
            } else if let Some(p) = &self.progress {
                if let Err(e) = p.call1(py, (t, self.t_final)) {
                    err.store(e);
                }
            }
        })
    }
}

/// The controller of every native run: the scenario's (or the Python one) behind a check for
/// signals and the progress callback ([`Watch`]); its command becomes NaN once a callback has
/// raised (or Ctrl-C was pressed), so that the engine ends the run there.
struct Guard {
    inner: BoxedFahvController,
    err: ErrorSlot,
    watch: Watch,
}

impl Controller for Guard {
    type Reference = Reference;
    type Measurement = Measurement;
    type Command = Command;
    fn control(&mut self, dt: f64, r: &Reference, y: &Measurement) -> Command {
        self.watch.poll(y.t, &self.err);
        if self.err.failed() {
            return Command {
                phi: f64::NAN,
                delta_e: f64::NAN,
            };
        }
        let c = self.inner.control(dt, r, y);
        if self.err.failed() {
            return Command {
                phi: f64::NAN,
                delta_e: f64::NAN,
            };
        }
        c
    }
    fn telemetry(&self) -> ControlTelemetry {
        self.inner.telemetry()
    }
    fn name(&self) -> String {
        self.inner.name()
    }
    fn reset(&mut self) {
        self.inner.reset()
    }
    fn save_state(&self, out: &mut Vec<f64>) -> Result<(), StateNotExposed> {
        self.inner.save_state(out)
    }
    fn load_state(&mut self, input: &mut &[f64]) -> Result<(), StateNotExposed> {
        self.inner.load_state(input)
    }
}

/// The result of `hsv.run`: `summary` (the content of `summary.json`), `trace` (the columns of
/// `trace.csv` as float64 arrays), `termination` (`completed`, `envelope` or `non-finite`).
#[pyclass(module = "hsv", frozen)]
struct Run {
    #[pyo3(get)]
    summary: Py<PyDict>,
    #[pyo3(get)]
    trace: Py<PyDict>,
    #[pyo3(get)]
    termination: String,
}

#[pymethods]
impl Run {
    /// The trace as a `pandas.DataFrame` (pandas must be installed).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("pandas")?
            .call_method1("DataFrame", (self.trace.bind(py),))
    }
    fn __repr__(&self, py: Python<'_>) -> String {
        let name = self
            .summary
            .bind(py)
            .get_item("scenario")
            .ok()
            .flatten()
            .map(|s| s.to_string())
            .unwrap_or_default();
        let rows = self
            .trace
            .bind(py)
            .get_item("t")
            .ok()
            .flatten()
            .and_then(|t| t.len().ok())
            .unwrap_or(0);
        format!("<hsv.Run {name}: {}, {rows} trace rows>", self.termination)
    }
}

fn json_to_py<'py>(py: Python<'py>, json: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (json,))
}

/// The trace of a run as named columns (transposed without the GIL).
fn trace_dict<'py>(py: Python<'py>, out: &RunOutput) -> PyResult<Bound<'py, PyDict>> {
    let n = out.columns.len();
    let cols: Vec<Vec<f64>> = py.detach(|| {
        let rows = out.rows();
        let mut cols = vec![Vec::with_capacity(rows); n];
        for row in out.trace.chunks_exact(n.max(1)) {
            for (c, v) in cols.iter_mut().zip(row) {
                c.push(*v);
            }
        }
        cols
    });
    let d = PyDict::new(py);
    for (name, c) in out.columns.iter().zip(cols) {
        d.set_item(name, PyArray1::from_vec(py, c))?;
    }
    Ok(d)
}

/// The Python observers of `hsv.run`, checked: (channel index, observer) in the dict's order.
fn python_observer_list(
    observers: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<(usize, Py<PyAny>)>> {
    let mut python_observers: Vec<(usize, Py<PyAny>)> = Vec::new();
    if let Some(d) = observers {
        for (k, v) in d.iter() {
            let name: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "observers: keys must be channel names (str), found {} {}",
                    type_name(&k),
                    repr(&k)
                ))
            })?;
            let Some(i) = CHANNELS.iter().position(|c| *c == name) else {
                return Err(PyValueError::new_err(format!(
                    "observers[{name:?}]: {}",
                    hsv_scenario::parse::one_of_message(&name, &CHANNELS)
                )));
            };
            if !v.hasattr("update")? {
                return Err(PyTypeError::new_err(format!(
                    "observers[{name:?}]: expected an object with update(self, dt, signals) -> float, found {}",
                    type_name(&v)
                )));
            }
            python_observers.push((i, v.unbind()));
        }
    }
    Ok(python_observers)
}

/// Checks the Python controller of `hsv.run`: it has `control`, and comes without Python observers.
fn check_controller(
    py: Python<'_>,
    controller: Option<&Py<PyAny>>,
    python_observers: &[(usize, Py<PyAny>)],
) -> PyResult<()> {
    if let Some(c) = controller {
        if !c.bind(py).hasattr("control")? {
            return Err(PyTypeError::new_err(format!(
                "controller: expected an object with control(self, dt, reference, measurement) -> (phi, delta_e), found {}",
                type_name(c.bind(py))
            )));
        }
        if !python_observers.is_empty() {
            return Err(PyValueError::new_err(
                "observers, controller: give one or the other, not both (a Python controller has its own estimates)",
            ));
        }
    }
    Ok(())
}

/// Runs a scenario file and returns its summary, trace and termination.
///
/// `overrides` maps the keys of `--set` to values (a `str` is the text after `=`); `seed`
/// overrides the scenario's seed; `observers` maps channels (`v`, `gamma`, `alpha`, `q`) to
/// Python observers; `controller` is a Python controller in place of the scenario's; `progress`
/// is called as `progress(t, t_final)` about every 0.1 s of wall time and once at the end.
#[pyfunction]
#[pyo3(signature = (scenario, overrides=None, *, seed=None, observers=None, controller=None, progress=None))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    scenario: PathBuf,
    overrides: Option<&Bound<'_, PyDict>>,
    seed: Option<&Bound<'_, PyAny>>,
    observers: Option<&Bound<'_, PyDict>>,
    controller: Option<Py<PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Run> {
    let seed = seed_arg(seed, "seed")?;
    let progress = progress.filter(|p| !p.is_none(py));
    if let Some(p) = &progress {
        if !p.bind(py).is_callable() {
            return Err(PyTypeError::new_err(format!(
                "progress: expected a callable progress(t, t_final), found {}",
                type_name(p.bind(py))
            )));
        }
    }
    let sets = override_list(overrides, seed)?;
    let python_observers = python_observer_list(observers)?;
    check_controller(py, controller.as_ref(), &python_observers)?;
    let s = load(py, &scenario, &sets)?;
    let err = ErrorSlot::default();
    let build_error = |e: hsv_scenario::BuildError| {
        ScenarioError::new_err(format!(
            "building the controller of {}: {e}",
            scenario.display()
        ))
    };
    let inner: BoxedFahvController = if let Some(c) = controller {
        Box::new(PyController {
            obj: c,
            err: err.clone(),
        })
    } else if !python_observers.is_empty() {
        let mut obs: [BoxedChannelObserver; 4] =
            hsv_scenario::runner::build_observers(&s).map_err(build_error)?;
        for (i, o) in &python_observers {
            obs[*i] = Box::new(PyObserver {
                obj: o.clone_ref(py),
                channel: CHANNELS[*i],
                err: err.clone(),
            });
        }
        py.detach(|| hsv_scenario::build_controller_with(&s, obs))
            .map_err(build_error)?
    } else {
        py.detach(|| hsv_scenario::build_controller(&s))
            .map_err(build_error)?
    };
    let guard = Guard {
        inner,
        err: err.clone(),
        watch: Watch::new(progress.as_ref().map(|p| p.clone_ref(py)), s.t_final),
    };
    let out = py
        .detach(|| hsv_scenario::run_with(&s, Box::new(guard)))
        .map_err(build_error);
    if let Some(e) = err.take() {
        return Err(e);
    }
    let out = out?;
    if let Some(p) = &progress {
        let t_end = out.final_time;
        p.call1(py, (t_end, s.t_final))?;
    }
    let mut summary = Summary::new(&s, &out);
    for (i, _) in &python_observers {
        summary.observers[*i] = "python".into();
    }
    let json = serde_json::to_string(&summary).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let summary = json_to_py(py, &json)?.cast_into::<PyDict>()?.unbind();
    Ok(Run {
        summary,
        trace: trace_dict(py, &out)?.unbind(),
        termination: out.termination.kind().to_string(),
    })
}

fn vehicle(py: Python<'_>, path: &std::path::Path) -> PyResult<hsv_aero::Vehicle> {
    py.detach(|| hsv_scenario::load_vehicle(path))
        .map_err(scenario_error)
}

/// The level-cruise trim of a vehicle file: the fields of `hsv trim --json`.
#[pyfunction]
fn trim<'py>(
    py: Python<'py>,
    vehicle_file: PathBuf,
    velocity_ft_s: f64,
    altitude_ft: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let veh = vehicle(py, &vehicle_file)?;
    let rep = py
        .detach(|| hsv_scenario::linear::trim_report(&veh, velocity_ft_s, altitude_ft))
        .map_err(scenario_error)?;
    let json = serde_json::to_string(&rep).map_err(|e| PyValueError::new_err(e.to_string()))?;
    json_to_py(py, &json)
}

fn complex_list<'py>(
    py: Python<'py>,
    z: &[hsv_scenario::linear::Cplx],
) -> PyResult<Bound<'py, PyArray1<numpy::Complex64>>> {
    let v: Vec<numpy::Complex64> = z
        .iter()
        .map(|c| numpy::Complex64::new(c.re, c.im))
        .collect();
    Ok(PyArray1::from_vec(py, v))
}

/// A sequence of `n` numbers, or a `TypeError` / `ValueError` naming `what`.
fn floats(v: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let x: Vec<f64> = if v.is_instance_of::<PyString>() {
        None
    } else {
        v.extract().ok()
    }
    .ok_or_else(|| {
        PyTypeError::new_err(format!(
            "{what}: expected a sequence of {n} numbers, found {}",
            type_name(v)
        ))
    })?;
    if x.len() != n {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {n} numbers, found {}",
            x.len()
        )));
    }
    if let Some(i) = x.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}]: expected a finite number, found {}",
            x[i]
        )));
    }
    Ok(x)
}

/// The linearisation of the truth plant (nominal coefficients), at the level trim of
/// (`velocity_ft_s`, `altitude_ft`) or at `state` (11 values) and `input` (φ, δe \[rad\]): A, B
/// (numpy), the eigenvalues, the SISO zeros and the state and input names, as `hsv linearize
/// --json` reports them. `hsv.linearize` wraps it in `hsv.Linearization`.
#[pyfunction]
#[pyo3(signature = (vehicle_file, velocity_ft_s=None, altitude_ft=None, *, state=None, input=None))]
fn linearize_report<'py>(
    py: Python<'py>,
    vehicle_file: PathBuf,
    velocity_ft_s: Option<f64>,
    altitude_ft: Option<f64>,
    state: Option<&Bound<'py, PyAny>>,
    input: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let point = match (velocity_ft_s, altitude_ft, state, input) {
        (Some(_), Some(_), None, None) => None,
        (None, None, Some(x), Some(u)) => {
            let x = floats(x, 11, "state")?;
            let u = floats(u, 2, "input")?;
            let mut xs = [0.0; 11];
            xs.copy_from_slice(&x);
            Some((
                xs,
                Command {
                    phi: u[0],
                    delta_e: u[1],
                },
            ))
        }
        (None, None, Some(_), None) => {
            return Err(PyTypeError::new_err(
                "linearize: state= needs input= (phi, delta_e) too",
            ));
        }
        (None, None, None, Some(_)) => {
            return Err(PyTypeError::new_err(
                "linearize: input= needs state= (11 values) too",
            ));
        }
        (Some(_), None, None, None) | (None, Some(_), None, None) => {
            return Err(PyTypeError::new_err(
                "linearize: the trim needs both velocity_ft_s and altitude_ft",
            ));
        }
        (None, None, None, None) => {
            return Err(PyTypeError::new_err(
                "linearize: give velocity_ft_s and altitude_ft (the level trim), or state= and input=",
            ));
        }
        _ => {
            return Err(PyTypeError::new_err(
                "linearize: give velocity_ft_s and altitude_ft (the level trim) or state= and input=, not both",
            ));
        }
    };
    let veh = vehicle(py, &vehicle_file)?;
    let at_trim = point.is_none();
    let rep = match point {
        Some((x, u)) => py.detach(|| hsv_scenario::linear::linear_report(&veh, &x, &u)),
        None => {
            let (v, h) = (
                velocity_ft_s.unwrap_or_default(),
                altitude_ft.unwrap_or_default(),
            );
            py.detach(|| hsv_scenario::linear::linear_report_at_trim(&veh, v, h))
                .map_err(scenario_error)?
        }
    };
    let d = PyDict::new(py);
    let mat = |m: &[Vec<f64>]| {
        PyArray2::from_vec2(py, m).map_err(|e| PyValueError::new_err(e.to_string()))
    };
    d.set_item("vehicle", &rep.vehicle)?;
    d.set_item("at_trim", at_trim)?;
    d.set_item("A", mat(&rep.a)?)?;
    d.set_item("B", mat(&rep.b)?)?;
    d.set_item("state_names", rep.state_order.clone())?;
    d.set_item("input_names", rep.input_order.to_vec())?;
    d.set_item("state", PyArray1::from_vec(py, rep.state.clone()))?;
    d.set_item("input", PyArray1::from_vec(py, rep.input.to_vec()))?;
    d.set_item("eigenvalues", complex_list(py, &rep.eigenvalues)?)?;
    d.set_item(
        "zeros_delta_e_to_h",
        complex_list(py, &rep.zeros_delta_e_to_h)?,
    )?;
    d.set_item(
        "relative_degree_delta_e_to_h",
        rep.relative_degree_delta_e_to_h,
    )?;
    d.set_item("zeros_phi_to_v", complex_list(py, &rep.zeros_phi_to_v)?)?;
    d.set_item("relative_degree_phi_to_v", rep.relative_degree_phi_to_v)?;
    Ok(d)
}

/// The controller of the step-wise `Simulation`: it returns the command Python gave.
struct Held {
    cmd: Command,
}

impl Controller for Held {
    type Reference = Reference;
    type Measurement = Measurement;
    type Command = Command;
    fn control(&mut self, _dt: f64, _r: &Reference, _y: &Measurement) -> Command {
        self.cmd
    }
    fn name(&self) -> String {
        "python-step".into()
    }
}

/// A scenario's closed loop stepped from Python, one control period per `step`,
/// by the engine's own step (`hsv_sim::Simulation::step`). The scenario's controller is replaced
/// by the command given to `step`; its plant, reference, limits, envelope and noise stay.
#[pyclass(module = "hsv", name = "Simulation")]
struct PySimulation {
    settings: Settings,
    sim: FahvSimulation<Held>,
    noise: Option<MeasurementNoise>,
    ended: Option<String>,
}

impl PySimulation {
    fn fresh(s: &Settings) -> PyResult<(FahvSimulation<Held>, Option<MeasurementNoise>)> {
        let held = Held {
            cmd: s.trim.input(),
        };
        // `new` refused other plant kinds and actuators; the error stays an error all the same
        let sim = hsv_scenario::simulation_with(s, held).map_err(scenario_error)?;
        Ok((sim, hsv_scenario::runner::noise(s)))
    }
    fn measurement<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let x = hsv_core::FlightPlant::rigid(self.sim.plant(), self.sim.state());
        let x = match &mut self.noise {
            None => x,
            Some(n) => n.apply(x),
        };
        PyArray1::from_vec(py, vec![x.v, x.gamma, x.h, x.alpha, x.q])
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (scenario, overrides=None, *, seed=None))]
    fn new(
        py: Python<'_>,
        scenario: PathBuf,
        overrides: Option<&Bound<'_, PyDict>>,
        seed: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let seed = seed_arg(seed, "seed")?;
        let sets = override_list(overrides, seed)?;
        let settings = load(py, &scenario, &sets)?;
        if settings.plant.kind() != "fahv" {
            return Err(ScenarioError::new_err(format!(
                "{}: hsv.Simulation steps the FAHV; plant kind `{}` is flown by hsv.run",
                scenario.display(),
                settings.plant.kind()
            )));
        }
        if settings.actuators.any() {
            // the stepped loop is the bare FAHV: refuse rather than silently drop the actuators
            return Err(ScenarioError::new_err(format!(
                "{}: hsv.Simulation steps the bare FAHV; the FAHV behind [actuator.*] is flown by hsv.run",
                scenario.display()
            )));
        }
        let (sim, noise) = Self::fresh(&settings)?;
        Ok(PySimulation {
            settings,
            sim,
            noise,
            ended: None,
        })
    }

    /// Back to t = 0 at the scenario's initial state with the trim input held; returns the
    /// measurement \[V ft/s, γ rad, h ft, α rad, q rad/s\].
    fn reset<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (sim, noise) = Self::fresh(&self.settings)?;
        self.sim = sim;
        self.noise = noise;
        self.ended = None;
        Ok(self.measurement(py))
    }

    /// Holds `command` = (φ, δe \[rad\]) (saturated by the engine) for one control period;
    /// returns (measurement, t, terminated).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        command: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool)> {
        let (phi, delta_e) = two_floats(command, "Simulation.step")?;
        self.sim.controller_mut().cmd = Command { phi, delta_e };
        let every = self.sim.config().control_every;
        let steps = self.sim.config().steps;
        for _ in 0..every {
            if self.ended.is_some() {
                break;
            }
            self.ended = self.sim.step(&mut NoRecorder).map(|t| t.kind().to_string());
        }
        // at t-final the engine's next step ends the run without integrating: take it now
        if self.ended.is_none() && self.sim.steps_taken() >= steps {
            self.ended = self.sim.step(&mut NoRecorder).map(|t| t.kind().to_string());
        }
        let t = self.sim.time();
        Ok((self.measurement(py), t, self.ended.is_some()))
    }

    /// The time t \[s\].
    #[getter]
    fn t(&self) -> f64 {
        self.sim.time()
    }
    /// The full plant state (11 values, `state_names` order).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.sim.state().to_vec())
    }
    /// The state names.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        hsv_core::FlightPlant::state_names(self.sim.plant())
    }
    /// The names of the measurement's components.
    #[getter]
    fn measurement_names(&self) -> Vec<&'static str> {
        vec!["v", "gamma", "h", "alpha", "q"]
    }
    /// The reference now: \[V_d, V̇_d, V̈_d, h_d, ḣ_d, ḧ_d\].
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let r = self.sim.reference().reference();
        PyArray1::from_vec(py, vec![r.v, r.v_dot, r.v_ddot, r.h, r.h_dot, r.h_ddot])
    }
    /// The input held now (φ, δe \[rad\]), after saturation.
    #[getter]
    fn applied(&self) -> (f64, f64) {
        let u = self.sim.applied();
        (u.phi, u.delta_e)
    }
    /// The trim input (φ, δe \[rad\]) the run starts with.
    #[getter]
    fn trim_input(&self) -> (f64, f64) {
        let u = self.settings.trim.input();
        (u.phi, u.delta_e)
    }
    /// The input limits ((φ_min, φ_max), (δe_min, δe_max) \[rad\]).
    #[getter]
    fn limits(&self) -> ((f64, f64), (f64, f64)) {
        (self.settings.limits.phi, self.settings.limits.delta_e)
    }
    /// The control period \[s\] (one `step`).
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.sim.config().control_period()
    }
    /// The duration of the run \[s\].
    #[getter]
    fn t_final_s(&self) -> f64 {
        self.settings.t_final
    }
    /// How the run ended (`completed`, `envelope`, `non-finite`), or `None` while it runs.
    #[getter]
    fn termination(&self) -> Option<String> {
        self.ended.clone()
    }
    /// The metrics so far, as in `summary.json`.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = hsv_scenario::metrics::MetricsRecord::from(&self.sim.metrics());
        let json = serde_json::to_string(&m).map_err(|e| PyValueError::new_err(e.to_string()))?;
        json_to_py(py, &json)
    }
}

/// A campaign error in Python terms: an argument out of range is a `ValueError` naming the
/// argument (`runs`, `jobs`, `shard`), anything else a `ScenarioError`.
fn campaign_error(e: hsv_campaign::CampaignError, file: &std::path::Path) -> PyErr {
    match e {
        hsv_campaign::CampaignError::Argument { what, message } => {
            PyValueError::new_err(format!("{}: {message}", what.trim_start_matches('-')))
        }
        e => ScenarioError::new_err(format!("campaign {}: {e}", file.display())),
    }
}

/// Flies a Monte Carlo campaign file and writes `flights.csv` and `summary.json` into `out`
/// (`hsv campaign`); returns the summary. Ctrl-C stops it as it stops `hsv campaign` (the flights
/// flown are written, `interrupted` true), then raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (campaign_file, runs, out, *, jobs=None, seed=None, shard=None, overrides=None))]
#[allow(clippy::too_many_arguments)]
fn campaign<'py>(
    py: Python<'py>,
    campaign_file: PathBuf,
    runs: &Bound<'py, PyAny>,
    out: PathBuf,
    jobs: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    shard: Option<&Bound<'py, PyAny>>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let runs = seed_arg(Some(runs), "runs")?.unwrap_or(0) as usize;
    let jobs = seed_arg(jobs, "jobs")?.map(|j| j as usize);
    let seed = seed_arg(seed, "seed")?;
    let shard = match shard.filter(|s| !s.is_none()) {
        None => hsv_campaign::Shard::WHOLE,
        Some(s) => {
            let text: String = if let Ok((i, n)) = s.extract::<(usize, usize)>() {
                format!("{i}/{n}")
            } else if s.is_instance_of::<PyString>() {
                s.extract()?
            } else {
                return Err(PyTypeError::new_err(format!(
                    "shard: expected \"i/N\" or (i, N), found {} {}",
                    type_name(s),
                    repr(s)
                )));
            };
            hsv_campaign::Shard::parse(&text).map_err(|e| campaign_error(e, &campaign_file))?
        }
    };
    let sets = override_list(overrides, None)?;
    let c = py
        .detach(|| hsv_campaign::Campaign::load(&campaign_file, &sets.sets))
        .map_err(|e| campaign_error(e, &campaign_file))?;
    let o = hsv_campaign::RunOptions {
        runs,
        seed: seed.unwrap_or(c.seed),
        jobs: jobs.unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        }),
        shard,
        progress: false,
    };
    let stop = AtomicBool::new(false);
    let mut interrupt: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            let worker = scope.spawn(|| hsv_campaign::run_and_write(&c, &o, &stop, &out));
            // this thread polls for Ctrl-C while the campaign flies; the campaign stops as
            // `hsv campaign` does on Ctrl-C
            while !worker.is_finished() {
                std::thread::sleep(Duration::from_millis(20));
                if interrupt.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        interrupt = Some(e);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            }
            worker.join()
        })
    });
    let summary = match result {
        Ok(r) => r.map_err(|e| campaign_error(e, &campaign_file))?,
        Err(_) => return Err(PyValueError::new_err("campaign: a flight panicked")),
    };
    if let Some(e) = interrupt {
        return Err(e);
    }
    let json = serde_json::to_string(&summary).map_err(|e| PyValueError::new_err(e.to_string()))?;
    json_to_py(py, &json)
}

/// `params` of `hsv.tune`: a list of `"KEY=lo:hi[:log]"`, or a dict `{key: (lo, hi)}` /
/// `{key: (lo, hi, "log")}`.
fn param_specs(params: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let bad = || {
        PyTypeError::new_err(format!(
            "params: expected a list of \"KEY=lo:hi[:log]\" strings or a dict {{key: (lo, hi[, \"log\"])}}, found {} {}",
            type_name(params),
            repr(params)
        ))
    };
    if params.is_instance_of::<PyString>() {
        return Err(bad());
    }
    if let Ok(d) = params.cast::<PyDict>() {
        let mut out = Vec::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| bad())?;
            let text = if let Ok((lo, hi)) = v.extract::<(f64, f64)>() {
                format!("{key}={lo:?}:{hi:?}")
            } else if let Ok((lo, hi, scale)) = v.extract::<(f64, f64, String)>() {
                format!("{key}={lo:?}:{hi:?}:{scale}")
            } else {
                return Err(PyTypeError::new_err(format!(
                    "params[{key:?}]: expected (lo, hi) or (lo, hi, \"log\"), found {} {}",
                    type_name(&v),
                    repr(&v)
                )));
            };
            out.push(text);
        }
        return Ok(out);
    }
    let items = params.try_iter().map_err(|_| bad())?;
    let mut out = Vec::new();
    for (i, item) in items.enumerate() {
        let item = item?;
        if !item.is_instance_of::<PyString>() {
            return Err(PyTypeError::new_err(format!(
                "params[{i}]: expected a \"KEY=lo:hi[:log]\" str, found {} {}",
                type_name(&item),
                repr(&item)
            )));
        }
        out.push(item.extract()?);
    }
    Ok(out)
}

/// A fair tuning search (`hsv tune`): `params` are `KEY=lo:hi[:log]` boxes (or a dict `{key:
/// (lo, hi[, "log"])}`), `budget` candidates (default 64), `seed` (default 1); returns the whole
/// record (every candidate, its cost and metrics) with `best_values`. Writes nothing.
#[pyfunction]
#[pyo3(signature = (scenario, params, budget=None, *, overrides=None, seed=None, method="lhs", jobs=None, cost="smooth"))]
#[allow(clippy::too_many_arguments)]
fn tune<'py>(
    py: Python<'py>,
    scenario: PathBuf,
    params: &Bound<'py, PyAny>,
    budget: Option<&Bound<'py, PyAny>>,
    overrides: Option<&Bound<'py, PyDict>>,
    seed: Option<&Bound<'py, PyAny>>,
    method: &str,
    jobs: Option<&Bound<'py, PyAny>>,
    cost: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let params = param_specs(params)?;
    let budget = seed_arg(budget, "budget")?.unwrap_or(64) as usize;
    if budget == 0 {
        return Err(PyValueError::new_err(
            "budget: expected at least 1 candidate, found 0",
        ));
    }
    let seed = seed_arg(seed, "seed")?.unwrap_or(1);
    let jobs = seed_arg(jobs, "jobs")?.map(|j| j as usize);
    let sets = override_list(overrides, None)?;
    let space: Vec<hsv_tune::ParamSpec> = params
        .iter()
        .enumerate()
        .map(|(i, p)| {
            hsv_tune::ParamSpec::parse(p)
                .map_err(|e| ScenarioError::new_err(format!("params[{i}]: {e}")))
        })
        .collect::<PyResult<_>>()?;
    // the scenario and its overrides checked first, so that their problems are located as for
    // hsv.run
    load(py, &scenario, &sets)?;
    let sets = sets.sets;
    let method = match method {
        "lhs" => hsv_tune::SearchMethod::LatinHypercube,
        "random" => hsv_tune::SearchMethod::Random,
        m => {
            return Err(PyValueError::new_err(format!(
                "method={m:?}: {}",
                hsv_scenario::parse::one_of_message(m, &["lhs", "random"])
            )));
        }
    };
    let kind = match cost {
        "smooth" => hsv_tune::CostKind::Smooth,
        "tracking" => hsv_tune::CostKind::Tracking,
        c => {
            return Err(PyValueError::new_err(format!(
                "cost={c:?}: {}",
                hsv_scenario::parse::one_of_message(c, &["smooth", "tracking"])
            )));
        }
    };
    let options = hsv_tune::TuneOptions {
        budget,
        seed,
        method,
        jobs: jobs
            .unwrap_or_else(|| {
                std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1)
            })
            .max(1),
        weights: kind.weights(),
        progress: false,
    };
    let record = py
        .detach(|| hsv_tune::tune_with(&scenario, &sets, &space, &options))
        .map_err(scenario_error)?;
    let json = serde_json::to_string(&record).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let d = json_to_py(py, &json)?;
    let best = PyDict::new(py);
    for (k, v) in record.best_values() {
        best.set_item(k, v)?;
    }
    d.set_item("best_values", best)?;
    Ok(d)
}

/// The native module `hsv._hsv` (re-exported by the package `hsv`).
#[pymodule]
fn _hsv(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Run>()?;
    m.add_class::<Signals>()?;
    m.add_class::<PyReference>()?;
    m.add_class::<PyMeasurement>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(trim, m)?)?;
    m.add_function(wrap_pyfunction!(linearize_report, m)?)?;
    m.add_function(wrap_pyfunction!(campaign, m)?)?;
    m.add_function(wrap_pyfunction!(tune, m)?)?;
    Ok(())
}
