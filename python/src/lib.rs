//! `peri._peri`: Peri Studio's model for Python, numpy arrays in and out.
//!
//! Nothing here computes physics: designs are the `peri` crate's [`Params`] (parsed and checked
//! by its parameter table, with its messages), and every number comes from the functions the
//! command line calls. What this file adds is the conversion to and from Python, per-row errors
//! for batches, and long work run with the GIL released, with progress and Ctrl+C.

use numpy::{IntoPyArray, PyArray1, PyArrayMethods};
use peri::figures::FigureId;
use peri::model::design::pareto_designs;
use peri::model::params::{Field, PARAMS, Params, fmt_num};
use peri::model::robot::{DesignMetrics, Evaluation, GAIT_STEPS, Gait, Robot};
use peri::model::robust::{Metric, Robust, Stat, check_batch, check_samples, robust_batch};
use peri::model::tower::TowerError;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

create_exception!(
    peri,
    PeriError,
    PyValueError,
    "Base of every error the model raises (a ValueError)."
);
create_exception!(
    peri,
    ParameterError,
    PeriError,
    "A parameter, tolerance or argument outside what is allowed; the message names the field, \
     the value and what is allowed."
);
create_exception!(
    peri,
    ModelError,
    PeriError,
    "The model could not run a design (it never came to rest, or ran out of its step budget); \
     the message says what to change."
);

fn param_err(e: impl std::fmt::Display) -> PyErr {
    ParameterError::new_err(e.to_string())
}

fn model_err(e: TowerError) -> PyErr {
    ModelError::new_err(e.to_string())
}

/// A Python value as the text of a `section.key=value` override (the command line's `--set`):
/// numbers as the shortest text that reads back to the same float, lists as `[a,b]`, strings
/// as given (a tolerance such as `10%`).
fn value_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(ParameterError::new_err(format!(
            "{}: a boolean is not a parameter value",
            v.repr()?
        )));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(i.to_string());
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(if x.is_finite() {
            format!("{x:?}")
        } else if x.is_nan() {
            "nan".into()
        } else if x > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        });
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(s);
    }
    if let Ok(items) = v.extract::<Vec<Bound<'_, PyAny>>>() {
        let parts: PyResult<Vec<String>> = items.iter().map(value_text).collect();
        return Ok(format!("[{}]", parts?.join(",")));
    }
    Err(ParameterError::new_err(format!(
        "{}: expected a number, a list of whole numbers or a text",
        v.repr()?
    )))
}

/// A keyword argument's name as a parameter key: `drive__speed_rpm` is `drive.speed_rpm`.
fn key_text(k: &str) -> String {
    k.replace("__", ".")
}

/// `section.key=value` overrides from a mapping and keyword arguments, in that order.
fn overrides(
    mapping: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<String>> {
    let mut sets = Vec::new();
    if let Some(m) = mapping {
        let d = m.cast::<PyDict>().map_err(|_| {
            ParameterError::new_err("the overrides must be a dict of parameter key → value")
        })?;
        for (k, v) in d.iter() {
            sets.push(format!("{}={}", k.extract::<String>()?, value_text(&v)?));
        }
    }
    if let Some(d) = kwargs {
        for (k, v) in d.iter() {
            sets.push(format!(
                "{}={}",
                key_text(&k.extract::<String>()?),
                value_text(&v)?
            ));
        }
    }
    Ok(sets)
}

/// One design of Peri: every parameter of the parameter table and its tolerances.
///
/// `Design()` is the defaults; `Design({"drive.stiffness_nmm_per_rad": 20})` or
/// `Design(drive__stiffness_nmm_per_rad=20)` overrides parameters as `--set` does (keys as in
/// the parameter file, `tolerance.SECTION.KEY` for a tolerance such as `"10%"`). A value
/// outside what is allowed raises ParameterError naming it.
#[pyclass(module = "peri", name = "Design", frozen, from_py_object, eq)]
#[derive(Clone, PartialEq)]
pub struct Design {
    pub params: Params,
}

impl Design {
    fn load(base: Option<&Params>, sets: &[String]) -> PyResult<Design> {
        let text = base.map(|p| p.to_toml_string());
        let file = text.as_deref().map(|t| ("design", t));
        Params::load(file, sets)
            .map(|params| Design { params })
            .map_err(param_err)
    }
}

#[pymethods]
impl Design {
    #[new]
    #[pyo3(signature = (overrides=None, **kwargs))]
    fn new(
        overrides: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Design> {
        let sets = self::overrides(overrides, kwargs)?;
        Design::load(None, &sets)
    }

    /// A copy with some parameters (or tolerances) changed, as the constructor takes them.
    #[pyo3(signature = (overrides=None, **kwargs))]
    fn replace(
        &self,
        overrides: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Design> {
        let sets = self::overrides(overrides, kwargs)?;
        Design::load(Some(&self.params), &sets)
    }

    /// A design from the text of a parameter file (TOML; keys it omits keep their defaults).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Design> {
        Params::from_toml_str(text)
            .map(|params| Design { params })
            .map_err(param_err)
    }

    /// The design as a parameter file (every parameter and tolerance); reads back exactly.
    fn to_toml(&self) -> String {
        self.params.to_toml_string()
    }

    /// The design of a design link (a whole URL, or the fragment after its `#`).
    #[staticmethod]
    fn from_link(text: &str) -> PyResult<Design> {
        peri::link::parse(text)
            .map(|l| Design { params: l.params })
            .map_err(param_err)
    }

    /// A design link to this design (the window and the page open it), on `base`.
    #[pyo3(signature = (base=peri::link::DEFAULT_BASE))]
    fn to_link(&self, base: &str) -> String {
        let link = peri::link::Link {
            params: self.params.clone(),
            ..Default::default()
        };
        peri::link::url(base, &link)
    }

    /// The value of one numeric parameter, by its key (`bellows.stiffness_n_per_m`).
    fn __getitem__(&self, key: &str) -> PyResult<f64> {
        self.params.value_of(key).ok_or_else(|| {
            pyo3::exceptions::PyKeyError::new_err(format!(
                "{key}: not a numeric parameter; the keys are those of peri.parameters()"
            ))
        })
    }

    /// Every numeric parameter, key → value.
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for spec in PARAMS {
            if let Some(v) = spec.get(&self.params) {
                d.set_item(spec.name(), v)?;
            }
        }
        Ok(d)
    }

    /// Every tolerance, key → its text (`10%`, `0.2 normal`; `0` where exact).
    fn tolerances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (spec, tol) in self.params.tolerance.iter() {
            d.set_item(spec.name(), tol.text(spec))?;
        }
        Ok(d)
    }

    /// The parameters and tolerances that differ from the defaults, as `key=value` overrides.
    fn changed(&self) -> Vec<String> {
        peri::link::changed_parameters(&self.params)
    }

    fn __repr__(&self) -> String {
        let parts: Vec<String> = self
            .changed()
            .iter()
            .map(|kv| {
                let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
                format!("{k:?}: {v}")
            })
            .collect();
        if parts.is_empty() {
            "peri.Design()".into()
        } else {
            format!("peri.Design({{{}}})", parts.join(", "))
        }
    }

    /// Pickles as its parameter file, which reads back exactly (so that a Dask worker gets the
    /// same design bit for bit).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let from = py.get_type::<Design>().getattr("from_toml")?;
        Ok((from, (self.to_toml(),)))
    }
}

/// The parameter table: one dict per parameter (key, section, symbol, words, unit, kind,
/// default, min, max, doc, range_why).
#[pyfunction]
fn parameters<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let d = Params::defaults();
    let list = PyList::empty(py);
    for spec in PARAMS {
        let row = PyDict::new(py);
        row.set_item("key", spec.name())?;
        row.set_item("section", spec.section)?;
        row.set_item("symbol", spec.symbol)?;
        row.set_item("words", spec.words)?;
        row.set_item("unit", spec.unit)?;
        let kind = match spec.field {
            Field::Real { .. } => "real",
            Field::Integer { .. } => "integer",
            Field::Order { .. } => "order",
        };
        row.set_item("kind", kind)?;
        match spec.field {
            Field::Order { get, .. } => row.set_item("default", get(&d).to_vec())?,
            _ => row.set_item("default", spec.default_value())?,
        }
        let (lo, hi) = spec.bounds(&d).unzip();
        row.set_item("min", lo)?;
        row.set_item("max", hi)?;
        row.set_item("range", spec.range_text())?;
        row.set_item("doc", spec.doc)?;
        row.set_item("range_why", spec.range_why)?;
        list.append(row)?;
    }
    Ok(list)
}

fn gait_named(name: &str) -> PyResult<Gait> {
    Gait::from_name(name).ok_or_else(|| {
        ParameterError::new_err(format!("preset = {name:?}: allowed forward, left or right"))
    })
}

/// A dict of named 1-D arrays.
fn columns<'py>(py: Python<'py>, cols: Vec<(&str, Vec<f64>)>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, values) in cols {
        d.set_item(name, values.into_pyarray(py))?;
    }
    Ok(d)
}

/// Steps 0..=4 of a Table-1 gait, as `peri gait` prints them: a dict of arrays step,
/// phi_l_deg, phi_r_deg, dyn_x_mm, dyn_y_mm, dyn_heading_deg, kin_x_mm, kin_y_mm,
/// kin_heading_deg (the dynamic and the kinematic model's front-plate pose after each step).
#[pyfunction]
#[pyo3(signature = (design, preset="forward"))]
fn gait<'py>(py: Python<'py>, design: &Design, preset: &str) -> PyResult<Bound<'py, PyDict>> {
    let g = gait_named(preset)?;
    let p = design.params.clone();
    let poses = py
        .detach(move || Robot::new(&p).gait(g))
        .map_err(model_err)?;
    let mut cols: Vec<(&str, Vec<f64>)> = [
        "step",
        "phi_l_deg",
        "phi_r_deg",
        "dyn_x_mm",
        "dyn_y_mm",
        "dyn_heading_deg",
        "kin_x_mm",
        "kin_y_mm",
        "kin_heading_deg",
    ]
    .into_iter()
    .map(|n| (n, Vec::with_capacity(GAIT_STEPS + 1)))
    .collect();
    for (k, pp) in poses.iter().enumerate() {
        let (l, r) = g.step_deg(k);
        let row = [
            k as f64,
            l,
            r,
            pp.dynamic.x_mm,
            pp.dynamic.y_mm,
            pp.dynamic.heading_rad.to_degrees(),
            pp.kinematic.x_mm,
            pp.kinematic.y_mm,
            pp.kinematic.heading_rad.to_degrees(),
        ];
        for (c, v) in cols.iter_mut().zip(row) {
            c.1.push(v);
        }
    }
    let d = columns(py, cols)?;
    let steps: Vec<i64> = (0..poses.len() as i64).collect();
    d.set_item("step", steps.into_pyarray(py))?;
    Ok(d)
}

/// Rows a trace may have, as `peri trace` allows.
const MAX_TRACE_ROWS: usize = 2_000_000;

/// The dynamic model's time series, as `peri trace` prints them, sampled every `dt_ms`: a dict
/// of arrays t_s, phi_l_deg, phi_r_deg, y_l_mm, y_r_mm, v_l_mm_s, v_r_mm_s, active_l,
/// active_r, stuck_l, stuck_r, x_mm, y_mm, heading_deg, torque_l_nmm, torque_r_nmm. Give a
/// gait `preset`, or both servo angles (degrees) for one move from rest.
#[pyfunction]
#[pyo3(signature = (design, preset=None, phi_l_deg=None, phi_r_deg=None, dt_ms=1.0))]
fn trace<'py>(
    py: Python<'py>,
    design: &Design,
    preset: Option<&str>,
    phi_l_deg: Option<f64>,
    phi_r_deg: Option<f64>,
    dt_ms: f64,
) -> PyResult<Bound<'py, PyDict>> {
    if !(dt_ms.is_finite() && dt_ms > 0.0) {
        return Err(ParameterError::new_err(format!(
            "dt_ms = {dt_ms}: must be a positive number of milliseconds"
        )));
    }
    let p = design.params.clone();
    let schedule = match (preset, phi_l_deg, phi_r_deg) {
        (Some(g), None, None) => gait_named(g)?.schedule_rad(),
        (None, Some(l), Some(r)) => {
            let max = Robot::new(&p).tower.max_phi().to_degrees();
            for (name, v) in [("phi_l_deg", l), ("phi_r_deg", r)] {
                if !(v.is_finite() && (0.0..=max).contains(&v)) {
                    return Err(ParameterError::new_err(format!(
                        "{name} = {v}: allowed 0..={} degrees for this design",
                        fmt_num(max)
                    )));
                }
            }
            vec![(l.to_radians(), r.to_radians())]
        }
        _ => {
            return Err(ParameterError::new_err(
                "give a preset (forward, left or right), or both phi_l_deg and phi_r_deg",
            ));
        }
    };
    let dt = dt_ms * 1e-3;
    let result = py.detach(move || -> Result<Vec<[f64; 16]>, PyErrText> {
        let robot = Robot::new(&p);
        let timeline = robot.simulate(&schedule).map_err(PyErrText::model)?;
        let n = timeline.sample_count(dt);
        if n > MAX_TRACE_ROWS {
            return Err(PyErrText::Param(format!(
                "dt_ms = {dt_ms}: too fine for a motion of {:.3} s simulated (more than \
                 {MAX_TRACE_ROWS} rows); raise dt_ms to at least {:.3e}",
                timeline.duration_s,
                timeline.duration_s / MAX_TRACE_ROWS as f64 * 1e3
            )));
        }
        let mut rows = Vec::with_capacity(n);
        robot.sample_timeline(&timeline, timeline.sample_times(dt), |s| {
            rows.push([
                s.t_s,
                s.left.phi_rad.to_degrees(),
                s.right.phi_rad.to_degrees(),
                s.left.y_mm,
                s.right.y_mm,
                s.left.v_mm_s,
                s.right.v_mm_s,
                s.left.active_cell as f64,
                s.right.active_cell as f64,
                f64::from(u8::from(s.left.stuck)),
                f64::from(u8::from(s.right.stuck)),
                s.pose.x_mm,
                s.pose.y_mm,
                s.pose.heading_rad.to_degrees(),
                s.left.torque_nmm,
                s.right.torque_nmm,
            ])
        });
        Ok(rows)
    });
    let rows = result.map_err(PyErrText::into_py)?;
    const NAMES: [&str; 16] = [
        "t_s",
        "phi_l_deg",
        "phi_r_deg",
        "y_l_mm",
        "y_r_mm",
        "v_l_mm_s",
        "v_r_mm_s",
        "active_l",
        "active_r",
        "stuck_l",
        "stuck_r",
        "x_mm",
        "y_mm",
        "heading_deg",
        "torque_l_nmm",
        "torque_r_nmm",
    ];
    let d = PyDict::new(py);
    for (j, name) in NAMES.iter().enumerate() {
        let col: Vec<f64> = rows.iter().map(|r| r[j]).collect();
        match *name {
            "active_l" | "active_r" => {
                let v: Vec<i64> = col.iter().map(|&x| x as i64).collect();
                d.set_item(name, v.into_pyarray(py))?
            }
            "stuck_l" | "stuck_r" => {
                let v: Vec<bool> = col.iter().map(|&x| x != 0.0).collect();
                d.set_item(name, v.into_pyarray(py))?
            }
            _ => d.set_item(name, col.into_pyarray(py))?,
        }
    }
    Ok(d)
}

/// An error made where Python is not attached, raised once it is.
enum PyErrText {
    Param(String),
    Model(String),
}

impl PyErrText {
    fn model(e: TowerError) -> PyErrText {
        PyErrText::Model(e.to_string())
    }

    fn into_py(self) -> PyErr {
        match self {
            PyErrText::Param(m) => ParameterError::new_err(m),
            PyErrText::Model(m) => ModelError::new_err(m),
        }
    }
}

/// Runs `work(done, cancel)` on its own thread while this one, with the GIL released, wakes
/// every 100 ms to call `progress(done, total)` and to check for Ctrl+C (which cancels the
/// work and raises KeyboardInterrupt once it has stopped). `threads` bounds the worker threads
/// (all cores when None).
fn run_batch<T: Send>(
    py: Python<'_>,
    total: usize,
    threads: Option<usize>,
    progress: Option<Py<PyAny>>,
    work: impl FnOnce(&AtomicUsize, &AtomicBool) -> T + Send,
) -> PyResult<T> {
    let pool = match threads {
        Some(0) => {
            return Err(ParameterError::new_err(
                "threads = 0: allowed a positive number of threads, or None for every core",
            ));
        }
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PeriError::new_err(format!("threads = {n}: {e}")))?,
        ),
        None => None,
    };
    let done = AtomicUsize::new(0);
    let cancel = AtomicBool::new(false);
    let report = |py: Python<'_>| -> PyResult<()> {
        py.check_signals()?;
        if let Some(cb) = &progress {
            cb.bind(py).call1((done.load(Ordering::Relaxed), total))?;
        }
        Ok(())
    };
    py.detach(|| {
        std::thread::scope(|scope| {
            let (finished, wait) = std::sync::mpsc::channel::<()>();
            let (done, cancel, pool) = (&done, &cancel, &pool);
            let job = scope.spawn(move || {
                let out = match pool {
                    Some(pool) => pool.install(|| work(done, cancel)),
                    None => work(done, cancel),
                };
                // The waiting thread may have stopped listening; nothing is lost then.
                let _ = finished.send(());
                out
            });
            let mut failure: Option<PyErr> = None;
            while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                wait.recv_timeout(Duration::from_millis(100))
            {
                if failure.is_none()
                    && let Err(e) = Python::attach(report)
                {
                    cancel.store(true, Ordering::Relaxed);
                    failure = Some(e);
                }
            }
            let out = job
                .join()
                .map_err(|_| PeriError::new_err("the computation panicked"))?;
            match failure {
                Some(e) => Err(e),
                None => {
                    Python::attach(report)?;
                    Ok(out)
                }
            }
        })
    })
}

/// Designs given to a batch: a list of Design, or a mapping key → 1-D array of values over a
/// base design (one design per index; a value the table refuses makes that row an error).
fn batch_designs(
    designs: &Bound<'_, PyAny>,
    base: Option<&Design>,
) -> PyResult<Vec<Result<Params, String>>> {
    if let Ok(list) = designs.extract::<Vec<Design>>() {
        return Ok(list.into_iter().map(|d| Ok(d.params)).collect());
    }
    let base = base.map_or_else(Params::defaults, |d| d.params.clone());
    let mapping = designs.cast::<PyDict>().map_err(|_| {
        ParameterError::new_err(
            "designs: expected a list of peri.Design or a dict of parameter key → 1-D array",
        )
    })?;
    let mut cols: Vec<(String, Vec<f64>)> = Vec::new();
    for (k, v) in mapping.iter() {
        let key = key_text(&k.extract::<String>()?);
        let values: Vec<f64> = v.extract().map_err(|_| {
            ParameterError::new_err(format!("designs[{key:?}]: expected a 1-D array of numbers"))
        })?;
        cols.push((key, values));
    }
    let n = cols.first().map_or(0, |c| c.1.len());
    if let Some((key, c)) = cols.iter().find(|c| c.1.len() != n) {
        return Err(ParameterError::new_err(format!(
            "designs[{key:?}]: {} values where {:?} has {n}; every column must have as many",
            c.len(),
            cols[0].0
        )));
    }
    Ok((0..n)
        .map(|i| {
            cols.iter().try_fold(base.clone(), |p, (key, values)| {
                p.with_value(key, values[i]).map_err(|e| e.to_string())
            })
        })
        .collect())
}

/// Evaluates designs in parallel: D, ψ, κ and what happened on the way, per row.
///
/// `designs` is a list of Design, or a mapping key → 1-D array over `base` (default: the
/// defaults). Returns a dict of arrays: forward_mm, heading_deg, radius_mm (inf where the gait
/// does not turn), curvature_per_m, stalled, loop_open, ok, and `error`, a list holding None or
/// the message of each row that could not be evaluated (its values are NaN). The GIL is
/// released; `progress(done, total)` is called about every 100 ms; Ctrl+C stops it promptly.
#[pyfunction]
#[pyo3(signature = (designs, base=None, progress=None, threads=None))]
fn evaluate<'py>(
    py: Python<'py>,
    designs: &Bound<'py, PyAny>,
    base: Option<&Design>,
    progress: Option<Py<PyAny>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    use rayon::prelude::*;
    let rows = batch_designs(designs, base)?;
    let total = rows.len();
    let results: Option<Vec<Result<Evaluation, String>>> =
        run_batch(py, total, threads, progress, |done, cancel| {
            rows.par_iter()
                .map(|row| {
                    if cancel.load(Ordering::Relaxed) {
                        return None;
                    }
                    let r = match row {
                        Ok(p) => Robot::new(p).evaluate().map_err(|e| e.to_string()),
                        Err(e) => Err(e.clone()),
                    };
                    done.fetch_add(1, Ordering::Relaxed);
                    Some(r)
                })
                .collect()
        })?;
    let results = results.ok_or_else(|| PeriError::new_err("cancelled"))?;
    let nan = f64::NAN;
    let pick = |f: &dyn Fn(&DesignMetrics) -> f64| -> Vec<f64> {
        results
            .iter()
            .map(|r| r.as_ref().map_or(nan, |e| f(&e.metrics)))
            .collect()
    };
    let flag = |f: &dyn Fn(&Evaluation) -> bool| -> Vec<bool> {
        results.iter().map(|r| r.as_ref().is_ok_and(f)).collect()
    };
    let d = columns(
        py,
        vec![
            ("forward_mm", pick(&|m| m.forward_mm)),
            ("heading_deg", pick(&|m| m.heading_rad.to_degrees())),
            ("radius_mm", pick(&|m| m.radius_mm)),
            ("curvature_per_m", pick(&|m| m.curvature_per_m)),
        ],
    )?;
    d.set_item("stalled", flag(&|e| e.stalled).into_pyarray(py))?;
    d.set_item("loop_open", flag(&|e| e.loop_open).into_pyarray(py))?;
    d.set_item("ok", flag(&|_| true).into_pyarray(py))?;
    d.set_item("front_forward_mm", pick(&|m| m.forward_mm).into_pyarray(py))?;
    d.set_item(
        "front_curvature_per_m",
        pick(&|m| m.curvature_per_m).into_pyarray(py),
    )?;
    let ran: Vec<DesignMetrics> = results
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .map(|e| e.metrics)
        .collect();
    d.set_item(
        "pareto",
        spread(&flag(&|_| true), &pareto_designs(&ran)).into_pyarray(py),
    )?;
    let errors: Vec<Option<String>> = results.iter().map(|r| r.clone().err()).collect();
    d.set_item("error", errors)?;
    Ok(d)
}

/// Flags of the rows that ran (`ran`, in order) spread over every row (false elsewhere).
fn spread(ran: &[bool], flags: &[bool]) -> Vec<bool> {
    let mut it = flags.iter();
    ran.iter()
        .map(|&r| r && it.next().copied().unwrap_or(false))
        .collect()
}

fn stat_named(name: &str) -> PyResult<Stat> {
    <Stat as clap::ValueEnum>::from_str(name, false).map_err(|_| {
        let names: Vec<&str> = Stat::ALL.iter().map(|s| s.name()).collect();
        ParameterError::new_err(format!("stat = {name:?}: allowed {}", names.join(", ")))
    })
}

/// The statistics of one metric as a dict.
fn stats_dict<'py>(
    py: Python<'py>,
    s: &peri::model::robust::Stats,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("n", s.n)?;
    for (k, v) in [
        ("mean", s.mean),
        ("mean_se", s.mean_se),
        ("sd", s.sd),
        ("sd_se", s.sd_se),
        ("p10", s.p10),
        ("p10_se", s.p10_se),
        ("p50", s.p50),
        ("p50_se", s.p50_se),
        ("p90", s.p90),
        ("p90_se", s.p90_se),
        ("min", s.min),
        ("max", s.max),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}

fn probability<'py>(
    py: Python<'py>,
    p: &peri::model::robust::Probability,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("p", p.p)?;
    d.set_item("se", p.se)?;
    d.set_item("n", p.n)?;
    Ok(d)
}

/// One design as built: `samples` draws of its tolerances (scrambled Sobol points, seeded; the
/// same offsets for every design), as `peri robust` gives them. Returns a dict: nominal (D,
/// ψ, κ as designed, or the error), samples, seed, forward_mm / heading_deg /
/// curvature_per_m (each a dict of n, mean, sd, p10, p50, p90, min, max and their standard
/// errors), snaps (per cell in deployment order: p, se, n), stall, loop_open, failed.
#[pyfunction]
#[pyo3(signature = (design, samples=256, seed=0, progress=None, threads=None))]
fn robust<'py>(
    py: Python<'py>,
    design: &Design,
    samples: usize,
    seed: u32,
    progress: Option<Py<PyAny>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    check_samples(samples).map_err(|e| ParameterError::new_err(format!("samples: {e}")))?;
    let p = design.params.clone();
    let out = run_batch(py, samples, threads, progress, |done, cancel| {
        peri::model::robust::robust(
            &p,
            samples,
            seed,
            false,
            &|| {
                done.fetch_add(1, Ordering::Relaxed);
            },
            &|| cancel.load(Ordering::Relaxed),
        )
    })?;
    let (r, _) = out.map_err(|e| PeriError::new_err(e.to_string()))?;
    robust_dict(py, &r)
}

fn robust_dict<'py>(py: Python<'py>, r: &Robust) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let nominal = PyDict::new(py);
    match &r.nominal {
        Ok(e) => {
            nominal.set_item("forward_mm", e.metrics.forward_mm)?;
            nominal.set_item("heading_deg", e.metrics.heading_rad.to_degrees())?;
            nominal.set_item("curvature_per_m", e.metrics.curvature_per_m)?;
            nominal.set_item("error", py.None())?;
        }
        Err(e) => nominal.set_item("error", e.to_string())?,
    }
    d.set_item("nominal", nominal)?;
    d.set_item("samples", r.samples)?;
    d.set_item("seed", r.seed)?;
    d.set_item("forward_mm", stats_dict(py, &r.forward_mm)?)?;
    d.set_item("heading_deg", stats_dict(py, &r.heading_deg)?)?;
    d.set_item("curvature_per_m", stats_dict(py, &r.curvature_per_m)?)?;
    let snaps = PyList::empty(py);
    for s in &r.snaps {
        snaps.append(probability(py, s)?)?;
    }
    d.set_item("snaps", snaps)?;
    d.set_item("stall", probability(py, &r.stall)?)?;
    d.set_item("loop_open", probability(py, &r.loop_open)?)?;
    d.set_item("failed", probability(py, &r.failed)?)?;
    Ok(d)
}

/// Many designs as built, each from the same `samples` offsets of its own tolerances (common
/// random numbers), as `peri sweep`/`peri map --samples N --stat S` compute them. Returns a
/// dict of arrays: forward_mm, heading_deg, curvature_per_m (the statistic `stat`), their
/// `_se`, `_p10`, `_p90` (forward_mm and curvature_per_m), p_stall, failed, ok, and `error`
/// (None or the message of a row whose design is not allowed).
#[pyfunction]
#[pyo3(signature = (designs, samples=64, seed=0, stat="mean", base=None, progress=None, threads=None))]
#[allow(clippy::too_many_arguments)]
fn evaluate_robust<'py>(
    py: Python<'py>,
    designs: &Bound<'py, PyAny>,
    samples: usize,
    seed: u32,
    stat: &str,
    base: Option<&Design>,
    progress: Option<Py<PyAny>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let stat = stat_named(stat)?;
    if !stat.sampled() {
        return Err(ParameterError::new_err(
            "stat = \"nominal\": a batch as built needs a statistic of the samples; use \
             peri.evaluate for the designs as designed",
        ));
    }
    let rows = batch_designs(designs, base)?;
    let good: Vec<Params> = rows
        .iter()
        .filter_map(|r| r.as_ref().ok().cloned())
        .collect();
    check_batch(good.len(), samples)
        .map_err(|e| ParameterError::new_err(format!("samples: {e}")))?;
    let total = good.len() * (samples + 1);
    let out = run_batch(py, total, threads, progress, |done, cancel| {
        robust_batch(
            &good,
            samples,
            seed,
            &|| {
                done.fetch_add(1, Ordering::Relaxed);
            },
            &|| cancel.load(Ordering::Relaxed),
        )
    })?;
    let robust = out.map_err(|e| PeriError::new_err(e.to_string()))?;
    let mut it = robust.iter();
    let per_row: Vec<Option<&Robust>> = rows
        .iter()
        .map(|r| if r.is_ok() { it.next() } else { None })
        .collect();
    let nan = f64::NAN;
    let col = |f: &dyn Fn(&Robust) -> f64| -> Vec<f64> {
        per_row.iter().map(|r| r.map_or(nan, f)).collect()
    };
    let d = columns(
        py,
        vec![
            ("forward_mm", col(&|r| r.metrics(stat).forward_mm)),
            ("forward_mm_se", col(&|r| r.value(Metric::Forward, stat).1)),
            ("forward_mm_p10", col(&|r| r.forward_mm.p10)),
            ("forward_mm_p90", col(&|r| r.forward_mm.p90)),
            ("heading_deg", col(&|r| r.value(Metric::Heading, stat).0)),
            ("heading_deg_se", col(&|r| r.value(Metric::Heading, stat).1)),
            ("radius_mm", col(&|r| r.metrics(stat).radius_mm)),
            ("curvature_per_m", col(&|r| r.metrics(stat).curvature_per_m)),
            (
                "curvature_per_m_se",
                col(&|r| r.value(Metric::Curvature, stat).1),
            ),
            ("curvature_per_m_p10", col(&|r| r.curvature_per_m.p10)),
            ("curvature_per_m_p90", col(&|r| r.curvature_per_m.p90)),
            ("p_stall", col(&|r| r.stall.p)),
            ("failed", col(&|r| r.failed.p)),
        ],
    )?;
    let ok: Vec<bool> = per_row.iter().map(|r| r.is_some()).collect();
    d.set_item("ok", ok.into_pyarray(py))?;
    // The front over the rows that ran, in the statistic (in the mean for σ and P(stall)).
    let front = stat.front();
    d.set_item(
        "front_forward_mm",
        col(&|r| r.metrics(front).forward_mm).into_pyarray(py),
    )?;
    d.set_item(
        "front_curvature_per_m",
        col(&|r| r.metrics(front).curvature_per_m).into_pyarray(py),
    )?;
    let fronted = pareto_designs(&robust.iter().map(|r| r.metrics(front)).collect::<Vec<_>>());
    d.set_item(
        "pareto",
        spread(
            &per_row.iter().map(|r| r.is_some()).collect::<Vec<_>>(),
            &fronted,
        )
        .into_pyarray(py),
    )?;
    let errors: Vec<Option<String>> = rows.iter().map(|r| r.clone().err()).collect();
    d.set_item("error", errors)?;
    Ok(d)
}

/// Which designs are Pareto-optimal (most forward travel D and most curvature κ, neither
/// bettered by another design), as the maps and sweeps mark them. NaN rows are never optimal.
#[pyfunction]
fn pareto<'py>(
    py: Python<'py>,
    forward_mm: Vec<f64>,
    curvature_per_m: Vec<f64>,
) -> PyResult<Bound<'py, PyArray1<bool>>> {
    if forward_mm.len() != curvature_per_m.len() {
        return Err(ParameterError::new_err(format!(
            "forward_mm has {} values and curvature_per_m {}: they must have as many",
            forward_mm.len(),
            curvature_per_m.len()
        )));
    }
    let finite: Vec<bool> = forward_mm
        .iter()
        .zip(&curvature_per_m)
        .map(|(d, k)| d.is_finite() && k.is_finite())
        .collect();
    let metrics: Vec<DesignMetrics> = forward_mm
        .iter()
        .zip(&curvature_per_m)
        .filter(|(d, k)| d.is_finite() && k.is_finite())
        .map(|(&d, &k)| DesignMetrics {
            forward_mm: d,
            heading_rad: 0.0,
            radius_mm: f64::INFINITY,
            curvature_per_m: k,
        })
        .collect();
    Ok(spread(&finite, &pareto_designs(&metrics)).into_pyarray(py))
}

/// The robot drawn by the headless renderer, as an (H, W, 4) uint8 RGBA array: at rest, after
/// step `step` of a gait `preset`, or at the servo angles `phi_l_deg`, `phi_r_deg`; seen from
/// `camera` (iso, top or side); `ghost` adds the kinematic pose, `links` the vector loop.
#[pyfunction]
#[pyo3(signature = (design, width=1280, height=720, preset=None, step=4, phi_l_deg=None, phi_r_deg=None, camera="iso", ghost=false, links=false))]
#[allow(clippy::too_many_arguments)]
fn render<'py>(
    py: Python<'py>,
    design: &Design,
    width: u32,
    height: u32,
    preset: Option<&str>,
    step: usize,
    phi_l_deg: Option<f64>,
    phi_r_deg: Option<f64>,
    camera: &str,
    ghost: bool,
    links: bool,
) -> PyResult<Bound<'py, PyAny>> {
    use peri::scene::camera::CameraPreset;
    use peri::scene::compose::{gait_scene, pose_scene};
    use peri::scene::{SceneData, SceneOptions, build_with};
    peri::render::headless::check_size(width, height, 8192).map_err(param_err)?;
    let cam = <CameraPreset as clap::ValueEnum>::from_str(camera, false).map_err(|_| {
        ParameterError::new_err(format!("camera = {camera:?}: allowed iso, top or side"))
    })?;
    let p = design.params.clone();
    let robot = Robot::new(&p);
    let state = match (preset, phi_l_deg, phi_r_deg) {
        (Some(g), None, None) => {
            if step > GAIT_STEPS {
                return Err(ParameterError::new_err(format!(
                    "step = {step}: allowed 0..={GAIT_STEPS}"
                )));
            }
            gait_scene(&robot, gait_named(g)?, step, ghost).map_err(model_err)?
        }
        (None, Some(l), Some(r)) => {
            let max = robot.tower.max_phi().to_degrees();
            for (name, v) in [("phi_l_deg", l), ("phi_r_deg", r)] {
                if !(v.is_finite() && (0.0..=max).contains(&v)) {
                    return Err(ParameterError::new_err(format!(
                        "{name} = {v}: allowed 0..={} degrees for this design",
                        fmt_num(max)
                    )));
                }
            }
            pose_scene(&robot, l, r, ghost).map_err(model_err)?
        }
        (None, None, None) => gait_scene(&robot, Gait::Forward, 0, ghost).map_err(model_err)?,
        _ => {
            return Err(ParameterError::new_err(
                "give a preset (with step), or both phi_l_deg and phi_r_deg, or neither",
            ));
        }
    };
    let rgba = py
        .detach(move || -> Result<Vec<u8>, String> {
            let mut data = SceneData::default();
            let options = SceneOptions {
                links,
                ..SceneOptions::default()
            };
            build_with(&state, &options, &mut data);
            let camera = peri::cli::render::camera(cam, &data, &state, (width, height));
            let mut gpu = peri::render::Headless::new(width, height).map_err(|e| e.to_string())?;
            let mut rgba = gpu.render(&data, &camera).map_err(|e| e.to_string())?;
            peri::record::overlay::scale_label(&mut rgba, width, height, &data, &camera);
            Ok(rgba)
        })
        .map_err(PeriError::new_err)?;
    Ok(rgba
        .into_pyarray(py)
        .reshape([height as usize, width as usize, 4])?
        .into_any())
}

/// A figure of `peri figures` (by its name: expansion, cell, pareto-bellows, map, …) for this
/// design, as SVG text; `width`, `height` in pixels (default: the figure's own size).
#[pyfunction]
#[pyo3(signature = (name, design, width=None, height=None))]
fn figure_svg(
    py: Python<'_>,
    name: &str,
    design: &Design,
    width: Option<u32>,
    height: Option<u32>,
) -> PyResult<String> {
    use peri::figures::build::{FigureInputs, build};
    use peri::figures::file;
    let id = FigureId::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = FigureId::ALL.iter().map(|f| f.name()).collect();
        ParameterError::new_err(format!("name = {name:?}: allowed {}", names.join(", ")))
    })?;
    design.params.validate().map_err(param_err)?;
    let inputs = FigureInputs::new(design.params.clone());
    py.detach(move || -> Result<String, PyErrText> {
        let fig = build(id, &inputs, &|| false)
            .map_err(|e| PyErrText::Param(format!("figure {name}: {e}")))?;
        let size = match (width, height) {
            (None, None) => file::default_size(&fig),
            (Some(w), Some(h)) => (w, h),
            _ => {
                return Err(PyErrText::Param(
                    "give both width and height, or neither".into(),
                ));
            }
        };
        let (w, h) = size;
        if w.min(h) < file::MIN_SIZE || w.max(h) > file::MAX_SIZE {
            return Err(PyErrText::Param(format!(
                "size = {w}x{h}: each side {}..={} pixels for a figure",
                file::MIN_SIZE,
                file::MAX_SIZE
            )));
        }
        file::svg(&fig, size).map_err(|e| PyErrText::Param(format!("figure {name}: {e}")))
    })
    .map_err(PyErrText::into_py)
}

/// The values a map or sweep axis over `key` takes, as `peri map` and `peri sweep` space them:
/// `steps` evenly spaced values over `range` (both ends included; whole numbers for a whole
/// parameter), or over the parameter's exploration range narrowed to what `design` allows
/// when `range` is None.
#[pyfunction]
#[pyo3(signature = (key, steps, range=None, design=None))]
fn axis_values<'py>(
    py: Python<'py>,
    key: &str,
    steps: usize,
    range: Option<(f64, f64)>,
    design: Option<&Design>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    use peri::figures::axes::{axis_range, explored};
    let p = design.map_or_else(Params::defaults, |d| d.params.clone());
    let spec = peri::model::params::ParamSpec::find(key)
        .filter(|s| s.is_numeric())
        .ok_or_else(|| {
            ParameterError::new_err(format!(
                "key = {key:?}: not a numeric parameter; the keys are those of peri.parameters()"
            ))
        })?;
    if !(1..=peri::figures::build::MAX_DESIGNS).contains(&steps) {
        return Err(ParameterError::new_err(format!(
            "steps = {steps}: allowed 1..={}",
            peri::figures::build::MAX_DESIGNS
        )));
    }
    let range = match range {
        Some((a, b)) => {
            if !(a.is_finite() && b.is_finite() && a <= b) {
                return Err(ParameterError::new_err(format!(
                    "range = ({a}, {b}): expected two finite numbers, the first not above the second"
                )));
            }
            (a, b)
        }
        None => axis_range(&p, &spec.name(), None).unwrap_or_else(|_| explored(&spec.name())),
    };
    Ok(peri::figures::axes::axis_values(&spec.name(), range, steps).into_pyarray(py))
}

/// A map's columns (those of :func:`design_map`, gathered from anywhere) as the CSV text
/// `peri map --format csv` prints for it: the same rows, rounding and number format. `as_built`
/// picks the table as built (with the standard errors, percentiles, P(stall) and failures).
#[pyfunction]
fn map_csv(columns: &Bound<'_, PyDict>, as_built: bool) -> PyResult<String> {
    use peri::cli::Format;
    use peri::cli::map::Row;
    use peri::cli::output::{r6, rows};
    use peri::cli::robust::BuiltRow;
    let col = |name: &str| -> PyResult<Vec<f64>> {
        columns
            .get_item(name)?
            .ok_or_else(|| ParameterError::new_err(format!("columns: no column {name:?}")))?
            .extract()
    };
    let (x, y) = (col("x")?, col("y")?);
    let pareto: Vec<bool> = columns
        .get_item("pareto")?
        .ok_or_else(|| ParameterError::new_err("columns: no column \"pareto\""))?
        .extract()?;
    let (d, h, rad, k) = (
        col("forward_mm")?,
        col("heading_deg")?,
        col("radius_mm")?,
        col("curvature_per_m")?,
    );
    let n = x.len();
    if [y.len(), pareto.len(), d.len(), h.len(), rad.len(), k.len()]
        .iter()
        .any(|&m| m != n)
    {
        return Err(ParameterError::new_err(
            "columns: every column must have as many values",
        ));
    }
    let radius = |i: usize| rad[i].is_finite().then(|| r6(rad[i]));
    let mut out = Vec::new();
    let written = if as_built {
        let extra: Vec<Vec<f64>> = [
            "forward_mm_se",
            "forward_mm_p10",
            "forward_mm_p90",
            "curvature_per_m_se",
            "curvature_per_m_p10",
            "curvature_per_m_p90",
            "p_stall",
            "failed",
        ]
        .iter()
        .map(|name| col(name))
        .collect::<PyResult<_>>()?;
        if extra.iter().any(|c| c.len() != n) {
            return Err(ParameterError::new_err(
                "columns: every column must have as many values",
            ));
        }
        let table: Vec<BuiltRow> = (0..n)
            .map(|i| BuiltRow {
                value: None,
                x: Some(r6(x[i])),
                y: Some(r6(y[i])),
                forward_mm: r6(d[i]),
                heading_deg: r6(h[i]),
                radius_mm: radius(i),
                curvature_per_m: r6(k[i]),
                pareto: pareto[i],
                forward_mm_se: r6(extra[0][i]),
                forward_mm_p10: r6(extra[1][i]),
                forward_mm_p90: r6(extra[2][i]),
                curvature_per_m_se: r6(extra[3][i]),
                curvature_per_m_p10: r6(extra[4][i]),
                curvature_per_m_p90: r6(extra[5][i]),
                p_stall: r6(extra[6][i]),
                failed: r6(extra[7][i]),
            })
            .collect();
        rows(Format::Csv, &table, Default::default(), &mut out)
    } else {
        let table: Vec<Row> = (0..n)
            .map(|i| Row {
                x: r6(x[i]),
                y: r6(y[i]),
                forward_mm: r6(d[i]),
                heading_deg: r6(h[i]),
                radius_mm: radius(i),
                curvature_per_m: r6(k[i]),
                pareto: pareto[i],
            })
            .collect();
        rows(Format::Csv, &table, Default::default(), &mut out)
    };
    written.map_err(|e| PeriError::new_err(e.to_string()))?;
    String::from_utf8(out).map_err(|e| PeriError::new_err(e.to_string()))
}

/// The statistic names a batch as built accepts.
#[pyfunction]
fn stats() -> Vec<&'static str> {
    Stat::ALL.iter().map(|s| s.name()).collect()
}

#[pymodule]
fn _peri(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("PeriError", py.get_type::<PeriError>())?;
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add_class::<Design>()?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add_function(wrap_pyfunction!(gait, m)?)?;
    m.add_function(wrap_pyfunction!(trace, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(robust, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_robust, m)?)?;
    m.add_function(wrap_pyfunction!(pareto, m)?)?;
    m.add_function(wrap_pyfunction!(render, m)?)?;
    m.add_function(wrap_pyfunction!(figure_svg, m)?)?;
    m.add_function(wrap_pyfunction!(stats, m)?)?;
    m.add_function(wrap_pyfunction!(axis_values, m)?)?;
    m.add_function(wrap_pyfunction!(map_csv, m)?)?;
    Ok(())
}
