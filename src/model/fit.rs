//! Fitting free parameters to measured front-plate positions (docs/model.md §11).
//!
//! The residuals are, per measurement, the dynamic model's front-plate centroid minus the
//! measured one, x and y, in mm (the positions [`compare`] scores). They are minimised over
//! the chosen free parameters by Levenberg–Marquardt (the `levenberg-marquardt` crate on
//! nalgebra) with a finite-difference Jacobian: the model is a black box.
//!
//! **Bounds by reparameterisation.** The optimiser has no bounds, so each free parameter p with
//! allowed range [lo, hi] (from [`ParamSpec::bounds`] at the starting design) is written as a
//! logistic map of an unbounded coordinate u,
//!
//! `p = lo + (hi − lo) / (1 + e^(−u))`,
//!
//! and the optimiser moves u. Every trial point is then strictly inside the range. Near the
//! lower end of a wide range (k_t in [0.1, 10⁴] N·mm/rad) the map is nearly exponential, so a
//! step in u is a relative change of p. A starting value on a bound is moved inside by
//! [`EDGE`] of the range.
//!
//! **Discrete events.** Whether a cell completes its snap before its hand-over is a discrete
//! event, so the objective is only piecewise smooth. The fit therefore evaluates a coarse grid
//! of starts around the starting design, evenly spaced in u, and refines the best
//! [`REFINED_STARTS`] of them with Levenberg–Marquardt; the refinement with the smallest sum of
//! squares wins, and the report names its start.
//!
//! **Failures.** A trial point where the model fails (a [`TowerError`]) or whose combination of
//! values is invalid does not abort the fit: every residual there is [`FAILED_RESIDUAL_MM`],
//! so the optimiser rejects the step and shrinks its trust region; a difference quotient
//! reaching such a point falls back to the one-sided quotient on the other side.
//!
//! **Budget.** At most [`MAX_STARTS`] starts and [`LM_EVALUATIONS`] model evaluations (each
//! runs every measured gait once) per refinement, Jacobians included; see
//! [`max_evaluations`].
//!
//! **Standard errors** are the linearised ones at the optimum: Cov(u) = σ² (JᵀJ)⁻¹ with
//! σ² = SSR / (m − p), m residuals and p free parameters, carried to parameter units by the
//! chain rule, SE(p_i) = |dp_i/du_i| · √Cov(u)_ii. Correlations are those of Cov(u) (the same
//! as those of Cov(p): the map is diagonal).
//!
//! Pure: no threads, no clock, no files. Progress and cancellation go through a callback.

use super::params::{Field, PARAMS, ParamError, ParamSpec, Params, fmt_num, name_hint};
use super::robot::{Gait, PosePair, Robot};
use super::tower::TowerError;
use super::validate::{Measurement, StepError, ValidateError, compare};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};
use std::cell::RefCell;

/// The parameters fitted when none are named: the two calibrated ones (docs/model.md §10).
pub const DEFAULT_FREE: [&str; 2] = ["drive.stiffness_nmm_per_rad", "bellows.preload_mm"];

/// Most grid points per free parameter.
pub const GRID_POINTS: usize = 5;
/// Most starts (grid points plus the starting design).
pub const MAX_STARTS: usize = 64;
/// How many of the best starts are refined.
pub const REFINED_STARTS: usize = 3;
/// Most model evaluations of one refinement (residuals and Jacobians together).
pub const LM_EVALUATIONS: usize = 200;
/// The grid spans u0 ± this in the fitting coordinate (e.g. k_t from 11.5 to 4.2–31 N·mm/rad).
pub const GRID_HALF_WIDTH_U: f64 = 1.0;
/// Difference step of the Jacobian, in u (central differences; about 0.1 % of k_t).
pub const FD_STEP_U: f64 = 1e-3;
/// Correlations above this (in magnitude) flag a pair as weakly identifiable.
pub const WEAK_CORRELATION: f64 = 0.9;
/// Every residual at a point where the model fails, mm.
pub const FAILED_RESIDUAL_MM: f64 = 1e4;
/// A starting value on a bound is moved this fraction of the range inside it.
pub const EDGE: f64 = 1e-4;

/// Most model evaluations of a fit with `free` parameters: the starts, the refinements, the
/// optimum and its Jacobian for the standard errors (1 + 2p), and the comparisons before (the
/// positions and `compare`'s errors, 2) and after (`compare`, 1).
pub fn max_evaluations(free: usize) -> usize {
    MAX_STARTS + REFINED_STARTS * LM_EVALUATIONS + 2 * free + 4
}

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error("no free parameter; name at least one, e.g. {}", DEFAULT_FREE.join(","))]
    NoFree,
    #[error("an empty name in the list (two commas in a row, or one at an end)")]
    EmptyName,
    #[error(
        "`{key}` is not a parameter{hint}; the parameters that can be fitted are {}",
        fittable_names()
    )]
    Unknown { key: String, hint: String },
    #[error(
        "`{key}` cannot be fitted: {why}; the parameters that can be fitted are {}",
        fittable_names()
    )]
    NotFittable { key: String, why: String },
    #[error("`{key}` is named twice")]
    Duplicate { key: String },
    #[error(
        "{measured} measured point(s) for {free} free parameter(s): at least one measured point \
         (its x and y, two residuals) is needed per free parameter"
    )]
    TooFew { measured: usize, free: usize },
    #[error("`{key}` = {value} cannot vary: its allowed range here is [{lo}, {hi}]")]
    NoRoom {
        key: String,
        value: String,
        lo: String,
        hi: String,
    },
    #[error(transparent)]
    Measurements(ValidateError),
    #[error("the model fails at every start of the grid (at the starting design: {0})")]
    NoStart(String),
    #[error("cancelled")]
    Cancelled,
}

/// Can a parameter be fitted? Real-valued ones only: integers (cell.sides) and the snap order
/// have no derivative.
pub fn is_fittable(spec: &ParamSpec) -> bool {
    matches!(spec.field, Field::Real { .. })
}

/// The names of every fittable parameter, comma-separated.
pub fn fittable_names() -> String {
    PARAMS
        .iter()
        .filter(|s| is_fittable(s))
        .map(ParamSpec::name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks a list of free parameter names (as typed, trimmed here).
pub fn free_parameters(names: &[&str]) -> Result<Vec<&'static ParamSpec>, FitError> {
    let names: Vec<&str> = names.iter().map(|n| n.trim()).collect();
    if names.iter().all(|n| n.is_empty()) {
        return Err(FitError::NoFree);
    }
    let mut out: Vec<&'static ParamSpec> = Vec::new();
    for name in names {
        if name.is_empty() {
            return Err(FitError::EmptyName);
        }
        let spec = ParamSpec::find(name).ok_or_else(|| FitError::Unknown {
            key: name.to_string(),
            hint: name_hint(name),
        })?;
        match spec.field {
            Field::Real { .. } => {}
            Field::Integer { .. } => {
                return Err(FitError::NotFittable {
                    key: spec.name(),
                    why: "it is an integer, and least squares needs a continuous parameter".into(),
                });
            }
            Field::Order { .. } => {
                return Err(FitError::NotFittable {
                    key: spec.name(),
                    why: "it is not a number (a permutation of the cells)".into(),
                });
            }
        }
        if out.iter().any(|s| std::ptr::eq(*s, spec)) {
            return Err(FitError::Duplicate { key: spec.name() });
        }
        out.push(spec);
    }
    Ok(out)
}

/// One fitted parameter.
#[derive(Debug, Clone)]
pub struct FittedParam {
    pub spec: &'static ParamSpec,
    /// The value in the starting design.
    pub start: f64,
    pub value: f64,
    /// Linearised standard error, in the parameter's unit; `None` where JᵀJ is singular (the
    /// measurements do not determine the parameter).
    pub std_error: Option<f64>,
    /// The range the fit kept it in.
    pub lower: f64,
    pub upper: f64,
}

/// One measurement against the model at some design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepFit {
    pub measured: Measurement,
    /// Dynamic model's front-plate centroid, mm; `None` where the model failed.
    pub model_mm: Option<(f64, f64)>,
    /// |model − measured|, mm.
    pub error_mm: Option<f64>,
    /// The error of `compare` (% of the largest measured forward expansion).
    pub error_pct: Option<f64>,
}

/// One start that was refined.
#[derive(Debug, Clone, PartialEq)]
pub struct Refinement {
    /// Index into [`FitReport::starts`].
    pub start: usize,
    /// Sum of squared residuals at the start and at the end, mm².
    pub ssr_start: f64,
    pub ssr: f64,
    /// Model evaluations it took.
    pub evaluations: usize,
    /// Why the optimiser stopped.
    pub termination: String,
}

/// The outcome of a fit.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// The starting design with the fitted values.
    pub params: Params,
    pub fitted: Vec<FittedParam>,
    /// Correlation matrix of the fitted parameters (free-parameter order); `None` where JᵀJ is
    /// singular.
    pub correlation: Option<Vec<Vec<f64>>>,
    /// Why the standard errors (and the correlation) are undefined, naming the parameters;
    /// `None` where they are given.
    pub uncertainty: Option<String>,
    /// Pairs (i, j, r) with |r| > [`WEAK_CORRELATION`]: weakly identifiable together.
    pub weak_pairs: Vec<(usize, usize, f64)>,
    /// Every measurement at the starting design and at the fitted one.
    pub before: Vec<StepFit>,
    pub after: Vec<StepFit>,
    /// Sum of squared residuals, mm² (`None` before where the model fails at the start).
    pub ssr_before: Option<f64>,
    pub ssr_after: f64,
    /// Residuals m = 2 × measurements, and m − p.
    pub residuals: usize,
    pub dof: usize,
    /// σ = √(SSR / (m − p)), mm.
    pub sigma_mm: f64,
    /// The free values of every start (start 0 is the starting design), and the sum of squares
    /// at each (`None` where the model failed).
    pub starts: Vec<(Vec<f64>, Option<f64>)>,
    pub refinements: Vec<Refinement>,
    /// Index into `refinements` of the one that won.
    pub winner: usize,
    /// Model evaluations made, and the most the fit could have made.
    pub evaluations: usize,
    pub budget: usize,
}

impl FitReport {
    /// The start the winning refinement began at.
    pub fn winning_start(&self) -> usize {
        self.refinements[self.winner].start
    }

    /// RMS residual over the coordinates, mm, at the start (`None` where the model failed) and
    /// at the fit.
    pub fn rms_mm(&self) -> (Option<f64>, f64) {
        let rms = |ssr: f64| (ssr / self.residuals as f64).sqrt();
        (self.ssr_before.map(rms), rms(self.ssr_after))
    }

    /// One line for a status bar: every value with its error, the RMS residual before and
    /// after, the winning start, and the weakly identifiable pairs.
    pub fn summary(&self) -> String {
        let values: Vec<String> = self
            .fitted
            .iter()
            .map(|f| {
                let unit = if f.spec.unit.is_empty() {
                    String::new()
                } else {
                    format!(" {}", f.spec.unit)
                };
                match f.std_error {
                    Some(se) => format!("{} = {:.4} ± {se:.2e}{unit}", f.spec.symbol, f.value),
                    None => format!("{} = {:.4}{unit} (undetermined)", f.spec.symbol, f.value),
                }
            })
            .collect();
        let (before, after) = self.rms_mm();
        let before = before.map_or("model failed".into(), |b| format!("{b:.3}"));
        let mut text = format!(
            "{}; RMS residual {before} mm, now {after:.3} mm (start {} of {}, {} evaluations)",
            values.join(", "),
            self.winning_start(),
            self.starts.len(),
            self.evaluations
        );
        if let Some(why) = &self.uncertainty {
            text.push_str(&format!("; {why}"));
        }
        for &(a, b, r) in &self.weak_pairs {
            text.push_str(&format!(
                "; {} and {} weakly identifiable (r = {r:.3})",
                self.fitted[a].spec.symbol, self.fitted[b].spec.symbol
            ));
        }
        text
    }
}

/// One free parameter's map u ↦ p.
#[derive(Debug, Clone, Copy)]
struct Axis {
    set: fn(&mut Params, f64),
    lo: f64,
    hi: f64,
}

impl Axis {
    fn value(&self, u: f64) -> f64 {
        let s = 1.0 / (1.0 + (-u).exp());
        // Strictly inside the range, also where s rounds to 0 or 1.
        (self.lo + (self.hi - self.lo) * s).clamp(self.lo, self.hi)
    }
    /// dp/du.
    fn slope(&self, u: f64) -> f64 {
        let s = 1.0 / (1.0 + (-u).exp());
        (self.hi - self.lo) * s * (1.0 - s)
    }
    fn coordinate(&self, p: f64) -> f64 {
        let s = ((p - self.lo) / (self.hi - self.lo)).clamp(EDGE, 1.0 - EDGE);
        (s / (1.0 - s)).ln()
    }
}

/// Stop the fit: the evaluation budget of a refinement is spent, or the caller cancelled.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stop {
    Budget,
    Cancelled,
}

/// The model against the measurements, counting and reporting evaluations.
struct Evaluator<'a> {
    base: Params,
    axes: Vec<Axis>,
    measured: &'a [Measurement],
    /// Each measured gait and the last step measured in it.
    gaits: Vec<(Gait, usize)>,
    done: usize,
    total: usize,
    /// Evaluations allowed before `Stop::Budget` (the current refinement's end).
    limit: usize,
    progress: &'a mut dyn FnMut(usize, usize) -> bool,
    /// Best point of the current refinement: (SSR, u).
    best: Option<(f64, DVector<f64>)>,
    /// Why evaluations stopped, once they have.
    stopped: Option<Stop>,
}

impl Evaluator<'_> {
    fn params_at(&self, u: &DVector<f64>) -> Result<Params, ParamError> {
        let mut p = self.base.clone();
        for (axis, &ui) in self.axes.iter().zip(u.iter()) {
            (axis.set)(&mut p, axis.value(ui));
        }
        p.validate()?;
        Ok(p)
    }

    /// The dynamic model's position at every measurement.
    fn positions(&self, p: &Params) -> Result<Vec<(f64, f64)>, TowerError> {
        let robot = Robot::new(p);
        let tables: Vec<Vec<PosePair>> = self
            .gaits
            .iter()
            .map(|&(g, last)| robot.gait_prefix(g, last))
            .collect::<Result<_, _>>()?;
        Ok(self
            .measured
            .iter()
            .map(|m| {
                let k = self.gaits.iter().position(|(g, _)| *g == m.gait);
                let pose = k.and_then(|k| tables[k].get(m.step));
                pose.map_or((f64::NAN, f64::NAN), |p| (p.dynamic.x_mm, p.dynamic.y_mm))
            })
            .collect())
    }

    fn tick(&mut self) -> Result<(), Stop> {
        if let Some(s) = self.stopped {
            return Err(s);
        }
        if self.done >= self.limit {
            self.stopped = Some(Stop::Budget);
            return Err(Stop::Budget);
        }
        self.done += 1;
        if (self.progress)(self.done, self.total) {
            Ok(())
        } else {
            self.stopped = Some(Stop::Cancelled);
            Err(Stop::Cancelled)
        }
    }

    /// Residuals at u (`None` where the model fails there), counted as one evaluation.
    fn eval(&mut self, u: &DVector<f64>) -> Result<Option<DVector<f64>>, Stop> {
        self.tick()?;
        let Ok(p) = self.params_at(u) else {
            return Ok(None);
        };
        let Ok(pos) = self.positions(&p) else {
            return Ok(None);
        };
        let mut r = DVector::zeros(2 * self.measured.len());
        for (k, (m, (x, y))) in self.measured.iter().zip(pos).enumerate() {
            r[2 * k] = x - m.x_mm;
            r[2 * k + 1] = y - m.y_mm;
        }
        if !r.iter().all(|v| v.is_finite()) {
            return Ok(None);
        }
        let ssr = r.norm_squared();
        if self.best.as_ref().is_none_or(|(b, _)| ssr < *b) {
            self.best = Some((ssr, u.clone()));
        }
        Ok(Some(r))
    }

    /// Central-difference Jacobian in u at `u`, where the residuals are `r0`.
    fn jacobian(&mut self, u: &DVector<f64>, r0: &DVector<f64>) -> Result<DMatrix<f64>, Stop> {
        let (m, n) = (r0.len(), u.len());
        let mut j = DMatrix::zeros(m, n);
        for i in 0..n {
            let mut up = u.clone();
            up[i] += FD_STEP_U;
            let mut down = u.clone();
            down[i] -= FD_STEP_U;
            let plus = self.eval(&up)?;
            let minus = self.eval(&down)?;
            let column = match (plus, minus) {
                (Some(a), Some(b)) => (a - b) / (2.0 * FD_STEP_U),
                (Some(a), None) => (a - r0) / FD_STEP_U,
                (None, Some(b)) => (r0 - b) / FD_STEP_U,
                (None, None) => DVector::zeros(m),
            };
            j.set_column(i, &column);
        }
        Ok(j)
    }
}

/// The least-squares problem one refinement hands to the optimiser.
struct Problem<'e, 'a> {
    eval: &'e RefCell<Evaluator<'a>>,
    u: DVector<f64>,
    /// Residuals at `u`: `Some(None)` where the model failed there, `None` once stopped.
    r: Option<Option<DVector<f64>>>,
}

impl Problem<'_, '_> {
    fn failed(&self) -> DVector<f64> {
        let m = 2 * self.eval.borrow().measured.len();
        DVector::from_element(m, FAILED_RESIDUAL_MM)
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_, '_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, u: &DVector<f64>) {
        self.u.copy_from(u);
        self.r = self.eval.borrow_mut().eval(u).ok();
    }

    fn params(&self) -> DVector<f64> {
        self.u.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        match &self.r {
            Some(Some(r)) => Some(r.clone()),
            Some(None) => Some(self.failed()),
            None => None,
        }
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let r0 = match &self.r {
            Some(Some(r)) => r.clone(),
            _ => return None,
        };
        // A stop inside the Jacobian ends the refinement at its best point so far.
        self.eval.borrow_mut().jacobian(&self.u, &r0).ok()
    }
}

fn termination_text(t: &TerminationReason, stop: Option<Stop>) -> String {
    match (stop, t) {
        (Some(Stop::Budget), _) => format!("evaluation budget ({LM_EVALUATIONS}) spent"),
        (_, TerminationReason::User(_)) => format!("evaluation budget ({LM_EVALUATIONS}) spent"),
        (_, TerminationReason::ResidualsZero) => "residuals zero".into(),
        (_, TerminationReason::Orthogonal) => "converged (gradient)".into(),
        (_, TerminationReason::Converged { .. }) => "converged".into(),
        (_, TerminationReason::LostPatience) => "iteration limit".into(),
        (_, other) => format!("{other:?}"),
    }
}

/// The starts: the starting design u0, then a grid of k^p points evenly spaced in
/// u0 ± [`GRID_HALF_WIDTH_U`] with the largest k ≤ [`GRID_POINTS`] that keeps the total within
/// [`MAX_STARTS`]; where even k = 2 is too many (7 or more free parameters), u0 ± the half
/// width along each axis.
fn grid(u0: &DVector<f64>) -> Vec<DVector<f64>> {
    let p = u0.len();
    let fits = |k: usize| {
        u32::try_from(p)
            .ok()
            .and_then(|e| k.checked_pow(e))
            .is_some_and(|n| n < MAX_STARTS)
    };
    let k = (2..=GRID_POINTS).rev().find(|&k| fits(k));
    let mut out = vec![u0.clone()];
    match k {
        Some(k) => {
            let total = k.pow(p as u32);
            for index in 0..total {
                let mut u = u0.clone();
                let mut rest = index;
                for i in 0..p {
                    let j = rest % k;
                    rest /= k;
                    u[i] += GRID_HALF_WIDTH_U * (2.0 * j as f64 / (k - 1) as f64 - 1.0);
                }
                if u != *u0 {
                    out.push(u);
                }
            }
        }
        None => {
            for i in 0..p {
                for sign in [-1.0, 1.0] {
                    let mut u = u0.clone();
                    u[i] += sign * GRID_HALF_WIDTH_U;
                    out.push(u);
                }
            }
        }
    }
    out.truncate(MAX_STARTS);
    out
}

fn step_fits(
    measured: &[Measurement],
    positions: Option<&[(f64, f64)]>,
    errors: Option<&[StepError]>,
) -> Vec<StepFit> {
    measured
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let model_mm = positions.map(|p| p[k]);
            StepFit {
                measured: *m,
                model_mm,
                error_mm: model_mm.map(|(x, y)| (x - m.x_mm).hypot(y - m.y_mm)),
                error_pct: errors.map(|e| e[k].dyn_error_pct),
            }
        })
        .collect()
}

/// Fits the `free` parameters of `start` to `measured`.
///
/// `progress(done, total)` is called after every model evaluation, with `total` the budget
/// [`max_evaluations`]; returning `false` cancels the fit ([`FitError::Cancelled`]).
pub fn fit(
    start: &Params,
    free: &[&'static ParamSpec],
    measured: &[Measurement],
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<FitReport, FitError> {
    if free.is_empty() {
        return Err(FitError::NoFree);
    }
    for (i, spec) in free.iter().enumerate() {
        if !is_fittable(spec) {
            return Err(free_parameters(&[spec.name().as_str()]).unwrap_err());
        }
        if free[..i].iter().any(|s| std::ptr::eq(*s, *spec)) {
            return Err(FitError::Duplicate { key: spec.name() });
        }
    }
    if measured.len() < free.len() {
        return Err(FitError::TooFew {
            measured: measured.len(),
            free: free.len(),
        });
    }
    let budget = max_evaluations(free.len());
    let mut axes = Vec::with_capacity(free.len());
    for spec in free {
        let (Field::Real { set, .. }, Some((lo, hi)), Some(v)) =
            (spec.field, spec.bounds(start), spec.get(start))
        else {
            unreachable!("fittable parameters are real-valued");
        };
        if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
            return Err(FitError::NoRoom {
                key: spec.name(),
                value: fmt_num(v),
                lo: fmt_num(lo),
                hi: fmt_num(hi),
            });
        }
        axes.push(Axis { set, lo, hi });
    }
    let mut gaits: Vec<(Gait, usize)> = Vec::new();
    for m in measured {
        match gaits.iter_mut().find(|(g, _)| *g == m.gait) {
            Some((_, last)) => *last = (*last).max(m.step),
            None => gaits.push((m.gait, m.step)),
        }
    }
    let ev = RefCell::new(Evaluator {
        base: start.clone(),
        axes: axes.clone(),
        measured,
        gaits,
        done: 0,
        total: budget,
        limit: budget,
        progress,
        best: None,
        stopped: None,
    });
    let cancelled = |s: Stop| match s {
        Stop::Cancelled => FitError::Cancelled,
        Stop::Budget => unreachable!("the budget covers every evaluation outside refinements"),
    };

    // Before: `compare` checks the measurements (steps, a positive expansion) first.
    ev.borrow_mut().tick().map_err(cancelled)?;
    let (before_errors, start_failure) = match compare(&Robot::new(start), measured) {
        Ok(e) => (Some(e), None),
        Err(ValidateError::Model(e)) => (None, Some(e.to_string())),
        Err(e) => return Err(FitError::Measurements(e)),
    };
    let before_positions = match &before_errors {
        Some(_) => {
            ev.borrow_mut().tick().map_err(cancelled)?;
            ev.borrow().positions(start).ok()
        }
        None => None,
    };
    let before = step_fits(
        measured,
        before_positions.as_deref(),
        before_errors.as_deref(),
    );
    let ssr_before = before_positions.as_ref().map(|p| {
        p.iter()
            .zip(measured)
            .map(|((x, y), m)| (x - m.x_mm).powi(2) + (y - m.y_mm).powi(2))
            .sum::<f64>()
    });

    // The grid.
    let u0 = DVector::from_iterator(
        free.len(),
        free.iter()
            .zip(&axes)
            .map(|(s, a)| a.coordinate(s.get(start).unwrap_or(a.lo))),
    );
    let points = grid(&u0);
    let mut starts: Vec<(Vec<f64>, Option<f64>)> = Vec::with_capacity(points.len());
    for u in &points {
        let r = ev.borrow_mut().eval(u).map_err(cancelled)?;
        let values = axes.iter().zip(u.iter()).map(|(a, &ui)| a.value(ui));
        starts.push((values.collect(), r.map(|r| r.norm_squared())));
    }
    let mut order: Vec<usize> = (0..starts.len())
        .filter(|&i| starts[i].1.is_some())
        .collect();
    order.sort_by(|&a, &b| {
        let key = |i: usize| starts[i].1.unwrap_or(f64::INFINITY);
        key(a).total_cmp(&key(b)).then(a.cmp(&b))
    });
    if order.is_empty() {
        return Err(FitError::NoStart(
            start_failure.unwrap_or_else(|| "the model runs there".into()),
        ));
    }

    // Refinements.
    let lm = LevenbergMarquardt::new()
        .with_ftol(1e-12)
        .with_xtol(1e-10)
        .with_gtol(1e-12)
        .with_patience(10 * LM_EVALUATIONS);
    let mut refinements = Vec::new();
    let mut best_u: Vec<DVector<f64>> = Vec::new();
    for &index in order.iter().take(REFINED_STARTS) {
        let first = ev.borrow().done;
        {
            let mut e = ev.borrow_mut();
            e.limit = first + LM_EVALUATIONS;
            e.best = None;
        }
        let mut problem = Problem {
            eval: &ev,
            u: points[index].clone(),
            r: None,
        };
        problem.set_params(&points[index].clone());
        let (_, report) = lm.minimize(problem);
        let stopped = ev.borrow_mut().stopped.take();
        if stopped == Some(Stop::Cancelled) {
            return Err(FitError::Cancelled);
        }
        let (ssr, u) = ev.borrow_mut().best.take().unwrap_or_else(|| {
            (
                starts[index].1.unwrap_or(f64::INFINITY),
                points[index].clone(),
            )
        });
        refinements.push(Refinement {
            start: index,
            ssr_start: starts[index].1.unwrap_or(f64::INFINITY),
            ssr,
            evaluations: ev.borrow().done - first,
            termination: termination_text(&report.termination, stopped),
        });
        best_u.push(u);
    }
    let winner = (0..refinements.len())
        .min_by(|&a, &b| refinements[a].ssr.total_cmp(&refinements[b].ssr))
        .unwrap_or(0);
    let u = best_u[winner].clone();

    // At the optimum: residuals, Jacobian, covariance.
    {
        let mut e = ev.borrow_mut();
        e.limit = e.done + 2 * free.len() + 2;
    }
    let r = ev
        .borrow_mut()
        .eval(&u)
        .map_err(cancelled)?
        .expect("the optimum was evaluated before");
    let j = ev.borrow_mut().jacobian(&u, &r).map_err(cancelled)?;
    let (m, p) = (r.len(), free.len());
    let ssr = r.norm_squared();
    let dof = m - p;
    let sigma2 = ssr / dof as f64;
    let uncertainty = why_undetermined(&j, free);
    let cov_u = (j.transpose() * &j)
        .try_inverse()
        .filter(|_| uncertainty.is_none())
        .map(|inv| inv * sigma2)
        .filter(|c| c.iter().all(|v| v.is_finite()) && (0..p).all(|i| c[(i, i)] >= 0.0));
    let uncertainty = match (&uncertainty, &cov_u) {
        (None, None) => Some(format!(
            "standard errors undefined: the measurements do not determine {} together (JᵀJ \
             is singular)",
            symbols(free)
        )),
        _ => uncertainty,
    };
    let params = ev
        .borrow()
        .params_at(&u)
        .expect("the optimum is a valid design");
    let fitted: Vec<FittedParam> = free
        .iter()
        .zip(&axes)
        .enumerate()
        .map(|(i, (spec, axis))| FittedParam {
            spec,
            start: spec.get(start).unwrap_or(f64::NAN),
            value: axis.value(u[i]),
            std_error: cov_u
                .as_ref()
                .map(|c| axis.slope(u[i]).abs() * c[(i, i)].sqrt()),
            lower: axis.lo,
            upper: axis.hi,
        })
        .collect();
    let correlation = cov_u.as_ref().and_then(|c| {
        let rows: Vec<Vec<f64>> = (0..p)
            .map(|a| {
                (0..p)
                    .map(|b| {
                        if a == b {
                            1.0
                        } else {
                            c[(a, b)] / (c[(a, a)] * c[(b, b)]).sqrt()
                        }
                    })
                    .collect()
            })
            .collect();
        rows.iter().flatten().all(|v| v.is_finite()).then_some(rows)
    });
    let mut weak_pairs = Vec::new();
    if let Some(c) = &correlation {
        for (a, row) in c.iter().enumerate() {
            for (b, &r) in row.iter().enumerate().skip(a + 1) {
                if r.abs() > WEAK_CORRELATION {
                    weak_pairs.push((a, b, r));
                }
            }
        }
    }

    // After.
    ev.borrow_mut().tick().map_err(cancelled)?;
    let after_errors = compare(&Robot::new(&params), measured).ok();
    let after_positions: Vec<(f64, f64)> = (0..measured.len())
        .map(|k| (r[2 * k] + measured[k].x_mm, r[2 * k + 1] + measured[k].y_mm))
        .collect();
    let after = step_fits(measured, Some(&after_positions), after_errors.as_deref());
    let evaluations = ev.borrow().done;
    Ok(FitReport {
        params,
        fitted,
        correlation,
        uncertainty,
        weak_pairs,
        before,
        after,
        ssr_before,
        ssr_after: ssr,
        residuals: m,
        dof,
        sigma_mm: sigma2.sqrt(),
        starts,
        refinements,
        winner,
        evaluations,
        budget,
    })
}

/// The symbols of `free`, for messages: "k_t and y0", "k_t, y0 and μ".
fn symbols(free: &[&ParamSpec]) -> String {
    let names: Vec<String> = free
        .iter()
        .map(|s| format!("{} (`{}`)", s.symbol, s.name()))
        .collect();
    match names.split_last() {
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
        None => String::new(),
    }
}

/// Why the linearised standard errors are undefined at the optimum with Jacobian `j` (rows:
/// residuals, columns: free parameters), or `None`:
/// - a free parameter that moves no residual has no effect on these measurements;
/// - with no more informative residuals (rows some parameter moves) than free parameters the
///   fit passes through them exactly, and what is left over says nothing about the scatter.
fn why_undetermined(j: &DMatrix<f64>, free: &[&ParamSpec]) -> Option<String> {
    let biggest = j.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let moves = |v: f64| v.abs() > 1e-12 * biggest && v != 0.0;
    let idle: Vec<&ParamSpec> = (0..j.ncols())
        .filter(|&c| !j.column(c).iter().any(|&v| moves(v)))
        .map(|c| free[c])
        .collect();
    if !idle.is_empty() {
        let (verb, also) = if idle.len() == 1 {
            ("has", "it")
        } else {
            ("have", "them")
        };
        return Some(format!(
            "standard errors undefined: {} {verb} no effect on these measurements (leave \
             {also} out of the free parameters)",
            symbols(&idle)
        ));
    }
    let informative = (0..j.nrows())
        .filter(|&r| j.row(r).iter().any(|&v| moves(v)))
        .count();
    (informative <= j.ncols()).then(|| {
        format!(
            "standard errors undefined: the fit is exactly determined ({informative} \
             residuals that the free parameters move, for {} free parameters: nothing is \
             left to estimate the scatter from); measure more steps",
            j.ncols()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::robot::GAIT_STEPS;

    fn kt() -> &'static ParamSpec {
        ParamSpec::find("drive.stiffness_nmm_per_rad").unwrap()
    }

    fn synthetic(p: &Params) -> Vec<Measurement> {
        let robot = Robot::new(p);
        Gait::ALL
            .into_iter()
            .flat_map(|g| {
                let poses = robot.gait(g).unwrap();
                (1..=GAIT_STEPS)
                    .map(move |k| Measurement {
                        gait: g,
                        step: k,
                        x_mm: poses[k].dynamic.x_mm,
                        y_mm: poses[k].dynamic.y_mm,
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    #[test]
    fn the_logistic_map_stays_inside_and_inverts() {
        let a = Axis {
            set: |p, v| p.feet.mu = v,
            lo: 0.0,
            hi: 2.0,
        };
        for p in [0.0, 1e-9, 0.51, 1.0, 1.999, 2.0] {
            let v = a.value(a.coordinate(p));
            assert!((0.0..=2.0).contains(&v));
            assert!((v - p).abs() <= 2.0 * EDGE + 1e-12, "{p} -> {v}");
        }
        for u in [-800.0, -40.0, 0.0, 40.0, 800.0] {
            assert!((0.0..=2.0).contains(&a.value(u)));
        }
        // The slope is the derivative of the map.
        let (u, h) = (0.3, 1e-6);
        let fd = (a.value(u + h) - a.value(u - h)) / (2.0 * h);
        assert!((fd - a.slope(u)).abs() < 1e-8);
    }

    #[test]
    fn the_grid_is_bounded_and_starts_at_the_design() {
        for p in 1..=13 {
            let u0 = DVector::from_element(p, 0.5);
            let g = grid(&u0);
            assert!(g.len() <= MAX_STARTS && g.len() > 1, "{p}: {}", g.len());
            assert_eq!(g[0], u0);
            for u in &g {
                assert!(
                    u.iter()
                        .all(|v| (v - 0.5).abs() <= GRID_HALF_WIDTH_U + 1e-12)
                );
            }
        }
        assert_eq!(grid(&DVector::from_element(1, 0.0)).len(), 5);
        assert_eq!(grid(&DVector::from_element(2, 0.0)).len(), 25);
    }

    #[test]
    fn the_free_list_is_checked() {
        assert_eq!(free_parameters(&[""]).unwrap_err(), FitError::NoFree);
        assert_eq!(free_parameters(&[" ", ""]).unwrap_err(), FitError::NoFree);
        assert_eq!(
            free_parameters(&["feet.mu", ""]).unwrap_err(),
            FitError::EmptyName
        );
        let e = free_parameters(&["drive.stifness_nmm_per_rad"]).unwrap_err();
        assert!(
            e.to_string()
                .contains("did you mean `drive.stiffness_nmm_per_rad`?"),
            "{e}"
        );
        for key in ["cell.sides", "drive.snap_order"] {
            let e = free_parameters(&[key]).unwrap_err();
            assert!(matches!(e, FitError::NotFittable { .. }), "{e}");
        }
        assert_eq!(
            free_parameters(&["feet.mu", " feet.mu "]).unwrap_err(),
            FitError::Duplicate {
                key: "feet.mu".into()
            }
        );
        let ok = free_parameters(&DEFAULT_FREE).unwrap();
        assert_eq!(ok.len(), 2);
    }

    #[test]
    fn one_parameter_is_recovered_and_cancel_stops() {
        let truth = Params::defaults()
            .with_value("drive.stiffness_nmm_per_rad", 11.2)
            .unwrap();
        let measured = synthetic(&truth);
        let mut calls = 0;
        let r = fit(&Params::defaults(), &[kt()], &measured, &mut |d, t| {
            calls += 1;
            assert!(d <= t);
            true
        })
        .unwrap();
        assert!((r.fitted[0].value - 11.2).abs() < 1e-4, "{:?}", r.fitted);
        assert!(r.ssr_after < 1e-6 && r.ssr_before.unwrap() > 1.0);
        assert_eq!(calls, r.evaluations);
        assert!(r.evaluations <= r.budget);
        let mut n = 0;
        let e = fit(&Params::defaults(), &[kt()], &measured, &mut |_, _| {
            n += 1;
            n < 10
        });
        assert_eq!(e.unwrap_err(), FitError::Cancelled);
        assert_eq!(n, 10);
    }

    #[test]
    fn trial_points_the_model_refuses_do_not_abort_the_fit() {
        // A bellows just longer than its preload: the grid's shorter free lengths are below
        // y0, a combination the parameter gate refuses; those starts count as failed.
        let start = Params::defaults()
            .with_value("bellows.free_length_mm", 35.0)
            .unwrap();
        let truth = start.with_value("bellows.preload_mm", 30.0).unwrap();
        let free = free_parameters(&["bellows.preload_mm", "bellows.free_length_mm"]).unwrap();
        let r = fit(&start, &free, &synthetic(&truth), &mut |_, _| true).unwrap();
        assert!(
            r.starts.iter().any(|(_, ssr)| ssr.is_none()),
            "{:?}",
            r.starts
        );
        assert!(r.starts.iter().any(|(_, ssr)| ssr.is_some()));
        assert!((r.fitted[0].value - 30.0).abs() < 1e-3, "{:?}", r.fitted);
        assert!(r.params.validate().is_ok());
        assert!(r.fitted[1].value >= r.fitted[0].value);
        assert!(r.evaluations <= r.budget);
    }

    #[test]
    fn bad_measurements_and_counts_are_refused() {
        let p = Params::defaults();
        let m = Measurement {
            gait: Gait::Forward,
            step: 4,
            x_mm: 0.0,
            y_mm: 10.0,
        };
        let two = [kt(), ParamSpec::find("feet.mu").unwrap()];
        assert_eq!(
            fit(&p, &two, &[m], &mut |_, _| true).unwrap_err(),
            FitError::TooFew {
                measured: 1,
                free: 2
            }
        );
        let flat = Measurement { y_mm: 0.0, ..m };
        assert_eq!(
            fit(&p, &[kt()], &[flat], &mut |_, _| true).unwrap_err(),
            FitError::Measurements(ValidateError::NoExpansion)
        );
    }
}
