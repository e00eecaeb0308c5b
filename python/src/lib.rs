//! `dtfel._dtfel`: the Python package's native part (PyO3). It calls the
//! dtfel library directly; the pure-Python layer (`dtfel/__init__.py`) gives
//! the results their documented shapes.
//!
//! Every long call releases the GIL and runs on a worker thread while the
//! calling thread watches for Ctrl-C (`KeyboardInterrupt`); a study stops at
//! its next point when interrupted.

use dtfel::gains::design::{DesignSettings, Requirement, design as lib_design};
use dtfel::gains::{ErrorModel, Feedthrough, GridAxis, classify_point};
use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, analyse};
use dtfel::report;
use dtfel::sim::spec::{ChannelScenarioSpec, GeneralScenarioSpec};
use dtfel::sim::sweep::sweep_target;
use dtfel::sim::{
    ChannelScenario, GeneralRow, GeneralScenario, GeneralSink, Scenario, ScenarioFamily,
    ScenarioSpec, TraceRow, TraceSink, parse_toml_table, run, run_channels, run_general,
    scenario_family, scenario_family_of_table,
};
use dtfel::study::{Shard, Study, Target, Vary};
use dtfel::text::tidy;
use numpy::PyArray1;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

create_exception!(
    dtfel,
    ConfigError,
    PyValueError,
    "Bad input: a scenario, argument or value dtfel refuses (the command line's message)."
);

/// A library error as a Python exception: numerical failures are
/// `RuntimeError`, everything the caller gave is `ConfigError`.
fn to_py(prefix: Option<&str>, e: dtfel::Error) -> PyErr {
    use dtfel::Error as E;
    let msg = match prefix {
        Some(p) => format!("{p}: {e}"),
        None => e.to_string(),
    };
    match e {
        E::NotConverged(_) | E::IllConditioned(_) => PyRuntimeError::new_err(msg),
        E::Invalid { field, .. } => with_path(ConfigError::new_err(tidy(&msg)), &field),
        _ => ConfigError::new_err(tidy(&msg)),
    }
}

/// A `ConfigError` with the field it names as `path`: a tuple of the field
/// path's segments, names and keys as `str`, indices as `int`
/// (`("plant", "basis", 1)` for `plant.basis[1]`, the second entry: list
/// entries count from 0). Errors raised without a field keep the class's
/// `path = None`.
fn with_path(err: PyErr, field: &dtfel::FieldPath) -> PyErr {
    use dtfel::Segment;
    Python::attach(|py| {
        let items: Vec<Bound<'_, PyAny>> = field
            .segments()
            .iter()
            .map(|s| match s {
                Segment::Field(n) | Segment::Key(n) => {
                    n.as_str().into_pyobject(py).map(Bound::into_any)
                }
                Segment::Index(i) => i.into_pyobject(py).map(Bound::into_any),
            })
            .collect::<Result<_, _>>()
            .unwrap_or_default();
        if let Ok(t) = PyTuple::new(py, items) {
            let _ = err.value(py).setattr("path", t);
        }
    });
    err
}

fn config(msg: impl Into<String>) -> PyErr {
    ConfigError::new_err(tidy(&msg.into()))
}

/// Most numbers a coefficient list or gain vector may hold: the command
/// line's limit (higher degrees take minutes to analyse).
const MAX_LIST: usize = 200;

fn check_list(name: &str, v: &[f64]) -> PyResult<()> {
    if v.len() > MAX_LIST {
        return Err(config(format!(
            "{name}: {} values (at most {MAX_LIST})",
            v.len()
        )));
    }
    Ok(())
}

/// Runs `f` without the GIL on a worker thread; the calling thread checks for
/// signals meanwhile. On Ctrl-C, `cancel` is set, the worker is awaited and the
/// `KeyboardInterrupt` is raised.
fn interruptible<T: Send>(
    py: Python<'_>,
    f: impl FnOnce(&AtomicBool) -> PyResult<T> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = std::sync::mpsc::channel();
            let cancel = &cancel;
            s.spawn(move || {
                let r = f(cancel);
                let _ = tx.send(r);
            });
            let mut interrupted: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(Duration::from_millis(50)) {
                    Ok(r) => return interrupted.map_or(r, Err),
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                        if interrupted.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                cancel.store(true, Ordering::Relaxed);
                                interrupted = Some(e);
                            }
                        }
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                        return Err(interrupted.unwrap_or_else(|| {
                            PyRuntimeError::new_err("internal: the worker stopped")
                        }));
                    }
                }
            }
        })
    })
}

// ---------------------------------------------------------------------------
// Scenarios: a path, TOML text or a dict

/// A scenario as given: its TOML table, how errors name it, and the folder
/// CSV references are relative to.
struct Source {
    table: toml::Table,
    shown: String,
    dir: PathBuf,
    /// The spec of a `discrete` or `continuous` plant (docs/plants.md), or of
    /// a normal-form plant with channels; None for the one-channel normal form.
    general: Option<Family>,
}

/// The spec of a scenario with channels.
enum Family {
    /// A `discrete` or `continuous` plant.
    General(Box<GeneralScenarioSpec>),
    /// A normal-form plant with `order` a list (docs/scenario-format.md, "Channels").
    Channels(Box<ChannelScenarioSpec>),
}

/// A validated scenario of either plant family.
enum Built {
    Normal(Box<Scenario>),
    General(Box<GeneralScenario>),
    Channels(Box<ChannelScenario>),
}

/// A scenario file's text, read and checked as the command line reads it.
fn read_text(path: &Path) -> PyResult<String> {
    dtfel_files::read_scenario_text(path).map_err(|e| config(format!("{}: {e}", path.display())))
}

/// Parses scenario text as the command line does (the messages carry line
/// numbers), by the plant family it declares.
fn from_text(text: &str, shown: String, dir: PathBuf) -> PyResult<Source> {
    let general = match scenario_family(text) {
        ScenarioFamily::NormalForm => {
            ScenarioSpec::from_toml_str(text).map_err(|e| to_py(Some(&shown), e))?;
            None
        }
        ScenarioFamily::General => Some(Family::General(Box::new(
            GeneralScenarioSpec::from_toml_str(text).map_err(|e| to_py(Some(&shown), e))?,
        ))),
        ScenarioFamily::Channels => Some(Family::Channels(Box::new(
            ChannelScenarioSpec::from_toml_str(text).map_err(|e| to_py(Some(&shown), e))?,
        ))),
    };
    let table = parse_toml_table(text).map_err(|e| to_py(Some(&shown), e))?;
    Ok(Source {
        table,
        shown,
        dir,
        general,
    })
}

/// `kind` is "path", "text" or "dict" (decided by the Python layer).
fn source(kind: &str, obj: &Bound<'_, PyAny>) -> PyResult<Source> {
    match kind {
        "path" => {
            let p: PathBuf = obj.extract()?;
            let text = read_text(&p)?;
            let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
            from_text(&text, p.display().to_string(), dir)
        }
        "text" => {
            let text: String = obj.extract()?;
            from_text(&text, "scenario".into(), PathBuf::new())
        }
        "dict" => {
            let shown = "scenario".to_string();
            let v = to_toml(obj, "")?;
            let toml::Value::Table(table) = v else {
                return Err(config("scenario: a dict is needed"));
            };
            let general = match scenario_family_of_table(&table) {
                ScenarioFamily::NormalForm => None,
                ScenarioFamily::General => Some(Family::General(Box::new(
                    GeneralScenarioSpec::from_toml_table(table.clone())
                        .map_err(|e| to_py(Some(&shown), e))?,
                ))),
                ScenarioFamily::Channels => Some(Family::Channels(Box::new(
                    ChannelScenarioSpec::from_toml_table(table.clone())
                        .map_err(|e| to_py(Some(&shown), e))?,
                ))),
            };
            Ok(Source {
                table,
                shown,
                dir: PathBuf::new(),
                general,
            })
        }
        other => Err(PyValueError::new_err(format!(
            "internal: source kind {other}"
        ))),
    }
}

/// A Python value (dict, list, tuple, bool, int, float, str, numpy array or
/// scalar) as TOML; `path` names it in errors.
fn to_toml(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    let here = |p: &str| {
        if p.is_empty() {
            "scenario".to_string()
        } else {
            format!("scenario: {p}")
        }
    };
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| config(format!("{}: keys must be strings", here(path))))?;
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            t.insert(key, to_toml(&v, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<pyo3::types::PyInt>() {
        let i: i64 = obj
            .extract()
            .map_err(|_| config(format!("{}: integer out of range", here(path))))?;
        return Ok(toml::Value::Integer(i));
    }
    if obj.is_instance_of::<pyo3::types::PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(to_toml(&v?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(a));
    }
    // numpy arrays and scalars: through their Python equivalents.
    if obj.hasattr("tolist")? {
        let v = obj.call_method0("tolist")?;
        if !v.is(obj) {
            return to_toml(&v, path);
        }
    }
    Err(config(format!(
        "{}: a {} cannot be a scenario value (dict, list, number, bool or str)",
        here(path),
        obj.get_type().name()?
    )))
}

/// Largest trace `simulate` keeps in memory (8 GiB).
const MAX_TRACE_MEMORY_BYTES: u64 = 8 << 30;

impl Source {
    fn scenario(&self) -> PyResult<Scenario> {
        let spec = ScenarioSpec::from_toml_table(self.table.clone())
            .map_err(|e| to_py(Some(&self.shown), e))?;
        let read = |file: &str| dtfel_files::read_csv_bytes(&self.dir, file);
        Scenario::from_spec_reading(&spec, &read).map_err(|e| {
            // The command line's advice when d is undefined for the gains.
            match dtfel::text::d_undefined_hint(&e, "d", "d = \"paper\"", "d = \"spr\"") {
                Some(h) => config(format!("{}: {e}; {h}", self.shown)),
                None => to_py(Some(&self.shown), e),
            }
        })
    }

    /// The scenario validated as the command line validates it, of either family.
    fn build(&self) -> PyResult<Built> {
        match &self.general {
            None => Ok(Built::Normal(Box::new(self.scenario()?))),
            Some(Family::General(spec)) => {
                let loader = dtfel_files::csv_loader(self.dir.clone());
                GeneralScenario::from_spec(spec, &loader)
                    .map(|s| Built::General(Box::new(s)))
                    .map_err(|e| to_py(Some(&self.shown), e))
            }
            Some(Family::Channels(spec)) => {
                let loader = dtfel_files::csv_loader(self.dir.clone());
                ChannelScenario::from_spec(spec, &loader)
                    .map(|s| Built::Channels(Box::new(s)))
                    .map_err(|e| to_py(Some(&self.shown), e))
            }
        }
    }
}

impl Built {
    /// The scenario as the study engine's target.
    fn target(self) -> Target {
        match self {
            Built::Normal(s) => Target::Normal(s),
            Built::General(s) => Target::General(s),
            Built::Channels(s) => Target::Channels(s),
        }
    }
}

// ---------------------------------------------------------------------------
// Analysis

/// The exact PR/SPR test of `num/den` (descending powers of z): `spr --json`'s object as JSON text.
#[pyfunction]
fn spr_json(py: Python<'_>, num: Vec<f64>, den: Vec<f64>) -> PyResult<String> {
    check_list("num", &num)?;
    check_list("den", &den)?;
    let h = TransferFunction::with_names(&num, &den, "num", "den").map_err(|e| match e {
        dtfel::Error::Improper { num, den } => config(format!(
            "num: degree {num} exceeds the degree {den} of den (H must be proper)"
        )),
        other => to_py(None, other),
    })?;
    let v = interruptible(py, |_| {
        analyse(&h, &SprSettings::default()).map_err(|e| to_py(None, e))
    })?;
    Ok(report::verdict_json(&v).to_string())
}

fn list_text(k: &[f64]) -> String {
    k.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// One gain vector: `gains --json`'s object as JSON text.
#[pyfunction]
fn gains_json(py: Python<'_>, gains: Vec<f64>, d: &str) -> PyResult<String> {
    check_list("gains", &gains)?;
    let choice = Feedthrough::parse("d", d).map_err(|e| to_py(None, e))?;
    let model = ErrorModel::with_name(&gains, "gains").map_err(|e| to_py(None, e))?;
    let a = interruptible(py, |_| {
        model.analyse(choice, &SprSettings::default()).map_err(|e| match e {
            dtfel::Error::SingularFeedthrough => config(format!(
                "d: paper's d = c (A + I)^-1 b is undefined for gains [{}]: A + I is singular (pole at z = -1); use d=\"spr\" or a number",
                list_text(&gains)
            )),
            dtfel::Error::UnitCirclePoles { .. } => config(format!(
                "d: d* is undefined for gains [{}]: poles on the unit circle; use d=\"paper\" or a number",
                list_text(&gains)
            )),
            other => to_py(None, other),
        })
    })?;
    Ok(report::analysis_json(&a).to_string())
}

/// Gains designed for a requirement: `design --json`'s object as JSON text.
#[pyfunction]
fn design_json(py: Python<'_>, taps: usize, d: &str, require: &str) -> PyResult<String> {
    let choice = Feedthrough::parse("d", d).map_err(|e| to_py(None, e))?;
    let require = Requirement::parse("require", require).map_err(|e| to_py(None, e))?;
    if taps == 0 || taps > 8 {
        return Err(config("taps: between 1 and 8"));
    }
    interruptible(py, |_| {
        let settings = DesignSettings::new(taps, choice, require);
        let found = lib_design(&settings).map_err(|e| to_py(None, e))?;
        let (analysis, holds) =
            report::verify_design(&found, choice, require).map_err(|e| to_py(None, e))?;
        if !holds {
            return Err(PyRuntimeError::new_err(
                "internal: the designed gains fail the verification",
            ));
        }
        Ok(report::design_json(&found, choice, require, &analysis, holds).to_string())
    })
}

/// The exact regions over `kd x kp`: four flat bool lists, row-major `[i_kd, i_kp]`.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn regions<'py>(
    py: Python<'py>,
    kp: Vec<f64>,
    kd: Vec<f64>,
    d: &str,
) -> PyResult<Vec<Bound<'py, PyArray1<bool>>>> {
    let choice = Feedthrough::parse("d", d).map_err(|e| to_py(None, e))?;
    dtfel::check_finite("kp", &kp).map_err(|e| to_py(None, e))?;
    dtfel::check_finite("kd", &kd).map_err(|e| to_py(None, e))?;
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let cells = interruptible(py, |cancel| {
        let rows: Vec<Option<Vec<dtfel::gains::RegionCell>>> = kd
            .par_iter()
            .map(|&d| {
                if cancel.load(Ordering::Relaxed) {
                    return None;
                }
                Some(
                    kp.iter()
                        .map(|&p| classify_point(p, d, choice, &settings))
                        .collect(),
                )
            })
            .collect();
        rows.into_iter()
            .collect::<Option<Vec<_>>>()
            .map(|r| r.into_iter().flatten().collect::<Vec<_>>())
            .ok_or_else(|| PyRuntimeError::new_err("interrupted"))
    })?;
    let col = |f: fn(&dtfel::gains::RegionCell) -> bool| {
        PyArray1::from_vec(py, cells.iter().map(f).collect())
    };
    Ok(vec![
        col(|c| c.schur),
        col(|c| c.paper),
        col(|c| c.pr),
        col(|c| c.spr),
    ])
}

// ---------------------------------------------------------------------------
// Simulation

/// Trace columns as `trace.csv` has them (an empty cell is NaN).
struct Columns {
    k: Vec<u64>,
    cols: Vec<Vec<f64>>,
}

impl TraceSink for Columns {
    fn record(&mut self, r: &TraceRow<'_>) {
        let fin = |x: f64| if x.is_finite() { x } else { f64::NAN };
        let opt = |x: Option<f64>| x.map(fin).unwrap_or(f64::NAN);
        self.k.push(r.k);
        let mut c = self.cols.iter_mut();
        for x in [r.xd, r.y, r.e, r.u, r.u_ff, r.u_fb, r.u_ad] {
            c.next().unwrap().push(fin(x));
        }
        c.next().unwrap().push(opt(r.e1));
        c.next().unwrap().push(opt(r.v));
        for &t in r.theta_hat {
            c.next().unwrap().push(fin(t));
        }
        c.next().unwrap().push(opt(r.lyapunov));
        c.next().unwrap().push(opt(r.lyapunov_change));
    }
}

/// A general plant's trace columns, as `trace.csv` has them (an empty cell
/// is NaN).
struct GeneralColumns {
    k: Vec<u64>,
    cols: Vec<Vec<f64>>,
}

impl GeneralSink for GeneralColumns {
    fn record(&mut self, r: &GeneralRow<'_>) {
        self.k.push(r.k);
        let mut c = self.cols.iter_mut();
        r.for_each_value(|v| {
            if let Some(col) = c.next() {
                col.push(v.filter(|x| x.is_finite()).unwrap_or(f64::NAN));
            }
        });
    }
}

/// Refuses up front a trace that could not be kept in memory (the command
/// line streams it to disk and checks the free space instead), rather than
/// abort the interpreter on a failed allocation; returns the rows to reserve.
fn trace_rows(shown: &str, steps: u64, every: u64, columns: usize) -> PyResult<usize> {
    let rows = (steps / every.max(1)).saturating_add(2);
    let bytes = rows.saturating_mul(columns as u64).saturating_mul(8);
    if bytes > MAX_TRACE_MEMORY_BYTES {
        return Err(config(format!(
            "{shown}: steps: the trace would need {bytes} bytes of memory ({rows} rows x {columns} columns), more than the {MAX_TRACE_MEMORY_BYTES} allowed; keep fewer rows with [output] every"
        )));
    }
    Ok(rows as usize)
}

/// What `simulate` hands the Python layer: `(summary JSON text, column
/// names with "k" first, k, the other columns)`.
type Simulated<'py> = (
    String,
    Vec<String>,
    Bound<'py, PyArray1<u64>>,
    Vec<Bound<'py, PyArray1<f64>>>,
);

fn summary_text<T: serde::Serialize>(summary: &T) -> PyResult<String> {
    serde_json::to_string(summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A run's `(summary JSON text, column names, k, the other columns)`.
type Traced = (String, Vec<String>, Vec<u64>, Vec<Vec<f64>>);

/// A `discrete`, `continuous` or multi-channel scenario's run into
/// [`GeneralColumns`] (`names` with "k" first; `(steps, every)` size the
/// columns): `(summary JSON text, names, k, columns)`.
fn general_trace<R: serde::Serialize>(
    py: Python<'_>,
    shown: &str,
    names: Vec<String>,
    (steps, every): (u64, u64),
    run: impl FnOnce(&mut GeneralColumns) -> dtfel::Result<R> + Send,
) -> PyResult<Traced> {
    let rows = trace_rows(shown, steps, every, names.len())?;
    let (summary, cols) = interruptible(py, |_| {
        let mut sink = GeneralColumns {
            k: Vec::with_capacity(rows),
            cols: (1..names.len()).map(|_| Vec::with_capacity(rows)).collect(),
        };
        let summary = run(&mut sink).map_err(|e| to_py(Some(shown), e))?;
        Ok((summary_text(&summary)?, sink))
    })?;
    Ok((summary, names, cols.k, cols.cols))
}

/// Simulates a scenario of either plant family: `(summary JSON text, column
/// names, k, columns)` with `trace.csv`'s columns and `summary.json`'s object.
#[pyfunction]
fn simulate<'py>(py: Python<'py>, kind: &str, obj: &Bound<'py, PyAny>) -> PyResult<Simulated<'py>> {
    let src = source(kind, obj)?;
    let (summary, names, k, cols) = match src.build()? {
        Built::Normal(scenario) => {
            let nb = scenario.controller.basis.len();
            let mut names: Vec<String> =
                ["k", "xd", "y", "e", "u", "u_ff", "u_fb", "u_ad", "e1", "v"]
                    .iter()
                    .map(|s| s.to_string())
                    .collect();
            names.extend((1..=nb).map(|i| format!("theta_hat_{i}")));
            names.push("V".into());
            names.push("dV".into());
            let rows = trace_rows(&src.shown, scenario.steps, scenario.every, names.len())?;
            let (summary, cols) = interruptible(py, |_| {
                let mut sink = Columns {
                    k: Vec::with_capacity(rows),
                    cols: (1..names.len()).map(|_| Vec::with_capacity(rows)).collect(),
                };
                let r = run(&scenario, &mut sink).map_err(|e| to_py(Some(&src.shown), e))?;
                // The command line's summary.json object (its null rule included).
                Ok((summary_text(&r.summary.to_json())?, sink))
            })?;
            (summary, names, cols.k, cols.cols)
        }
        Built::General(scenario) => general_trace(
            py,
            &src.shown,
            scenario.columns(),
            (scenario.steps, scenario.every),
            |sink| run_general(&scenario, sink).map(|r| r.summary),
        )?,
        Built::Channels(scenario) => general_trace(
            py,
            &src.shown,
            scenario.columns(),
            (scenario.steps, scenario.every),
            |sink| run_channels(&scenario, sink).map(|r| r.summary),
        )?,
    };
    Ok((
        summary,
        names,
        PyArray1::from_vec(py, k),
        cols.into_iter()
            .map(|c| PyArray1::from_vec(py, c))
            .collect(),
    ))
}

/// A (Kp, Kd) sweep of the two gains of one channel of a scenario of any
/// kind (`channel` 1-based, as the command line's `--channel`): `map.csv`'s
/// columns `(kp, kd, outcome, rms_tail, diverged_at, growth_rate)` (NaN for
/// an empty cell).
#[pyfunction]
#[pyo3(signature = (kind, obj, kp, kd, tol, channel=None))]
#[allow(clippy::type_complexity)]
fn sweep<'py>(
    py: Python<'py>,
    kind: &str,
    obj: &Bound<'py, PyAny>,
    kp: &str,
    kd: &str,
    tol: f64,
    channel: Option<i64>,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Vec<&'static str>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    let src = source(kind, obj)?;
    let target = src.build()?.target();
    let kpa = GridAxis::parse("kp", kp).map_err(|e| to_py(None, e))?;
    let kda = GridAxis::parse("kd", kd).map_err(|e| to_py(None, e))?;
    if !tol.is_finite() || tol <= 0.0 || tol > 10.0 {
        return Err(config(
            "tol: must be a positive number at most 10 (the bounded multiple)",
        ));
    }
    let channel = channel
        .map(|i| {
            usize::try_from(i)
                .map_err(|_| config(format!("channel: {i} is not a channel number (1, 2, ..)")))
        })
        .transpose()?;
    // `channel`'s own errors name the argument; a channel without two taps
    // is an error of the scenario's gains.
    let ch = target
        .sweep_channel("channel", channel)
        .map_err(|e| match &e {
            dtfel::Error::Invalid { field, .. } if field == "channel" => to_py(None, e),
            _ => to_py(Some(&src.shown), e),
        })?;
    let (map, _) = interruptible(py, |_| {
        // The shared outcome rules, with `tol` as the converged tolerance.
        let rules = dtfel::sim::OutcomeRules {
            converged_tol: tol,
            ..dtfel::sim::OutcomeRules::default()
        };
        sweep_target(target, ch, &kpa, &kda, &rules, Shard::ALL, &|_| {})
            .map_err(|e| to_py(None, e))
    })?;
    let n = map.kp.len();
    let m = map.points.len();
    Ok((
        PyArray1::from_vec(py, (0..m).map(|i| map.kp[i % n]).collect()),
        PyArray1::from_vec(py, (0..m).map(|i| map.kd[i / n]).collect()),
        map.points.iter().map(|p| p.outcome.name()).collect(),
        PyArray1::from_vec(
            py,
            map.points
                .iter()
                .map(|p| p.rms_tail.unwrap_or(f64::NAN))
                .collect(),
        ),
        PyArray1::from_vec(
            py,
            map.points
                .iter()
                .map(|p| p.diverged_at.map(|k| k as f64).unwrap_or(f64::NAN))
                .collect(),
        ),
        PyArray1::from_vec(
            py,
            map.points
                .iter()
                .map(|p| p.growth_rate.unwrap_or(f64::NAN))
                .collect(),
        ),
    ))
}

/// A study (or one shard of it): a dict of `study.csv`'s columns plus `index`.
#[pyfunction]
#[pyo3(signature = (kind, obj, vary, samples, seed, tol, shard_index, shard_count))]
#[allow(clippy::too_many_arguments)]
fn study<'py>(
    py: Python<'py>,
    kind: &str,
    obj: &Bound<'py, PyAny>,
    vary: Vec<(String, String)>,
    samples: Option<u64>,
    seed: u64,
    tol: f64,
    shard_index: u64,
    shard_count: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let src = source(kind, obj)?;
    // Validated as the command line validates it, whatever its kind.
    src.build()?;
    let vs = vary
        .iter()
        .map(|(p, t)| Vary::from_parts(&format!("vary {p}"), p, t))
        .collect::<dtfel::Result<Vec<_>>>()
        .map_err(|e| to_py(None, e))?;
    if shard_count == 0 || shard_index >= shard_count {
        return Err(config("shard: need 0 <= I < N"));
    }
    let shard = Shard {
        index: shard_index,
        count: shard_count,
    };
    let st = Study::new(src.table.clone(), vs, samples, seed, tol).map_err(|e| match e {
        dtfel::Error::Invalid { field, reason } => match field.to_string().as_str() {
            "vary" | "samples" | "tol" => config(format!("{field}: {reason}")),
            _ => config(format!("{}: vary {field}: {reason}", src.shown)),
        },
        other => config(format!("{}: vary: {other}", src.shown)),
    })?;
    // Files read as the command line reads them, each reference's own `header` rule.
    let loader = dtfel_files::csv_loader(src.dir.clone());
    let points = interruptible(py, |cancel| {
        st.run(shard, &loader, &|_| {}, &|| cancel.load(Ordering::Relaxed))
            .map_err(|e| to_py(None, e))
    })?;
    let out = PyDict::new(py);
    out.set_item(
        "index",
        PyArray1::from_vec(py, points.iter().map(|p| p.index).collect()),
    )?;
    for (j, v) in st.vary.iter().enumerate() {
        out.set_item(
            v.path.as_str(),
            PyArray1::from_vec(py, points.iter().map(|p| p.values[j]).collect()),
        )?;
    }
    let nan = |x: Option<f64>| x.filter(|x| x.is_finite()).unwrap_or(f64::NAN);
    out.set_item(
        "outcome",
        points.iter().map(|p| p.outcome.name()).collect::<Vec<_>>(),
    )?;
    out.set_item(
        "rms_tail",
        PyArray1::from_vec(py, points.iter().map(|p| nan(p.rms_tail)).collect()),
    )?;
    out.set_item(
        "max_abs_error",
        PyArray1::from_vec(py, points.iter().map(|p| nan(p.max_abs_error)).collect()),
    )?;
    out.set_item(
        "diverged_at",
        PyArray1::from_vec(
            py,
            points
                .iter()
                .map(|p| p.diverged_at.map(|k| k as f64).unwrap_or(f64::NAN))
                .collect(),
        ),
    )?;
    for i in 0..st.n_theta {
        out.set_item(
            format!("theta_hat_{}", i + 1),
            PyArray1::from_vec(
                py,
                points
                    .iter()
                    .map(|p| nan(p.theta_hat_final.get(i).copied()))
                    .collect(),
            ),
        )?;
    }
    out.set_item("points", st.points())?;
    Ok(out)
}

/// The native module.
#[pymodule]
fn _dtfel(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let config_error = m.py().get_type::<ConfigError>();
    // The field a ConfigError names, set on each error that names one.
    config_error.setattr("path", m.py().None())?;
    m.add("ConfigError", config_error)?;
    m.add_function(wrap_pyfunction!(spr_json, m)?)?;
    m.add_function(wrap_pyfunction!(gains_json, m)?)?;
    m.add_function(wrap_pyfunction!(design_json, m)?)?;
    m.add_function(wrap_pyfunction!(regions, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(study, m)?)?;
    Ok(())
}
