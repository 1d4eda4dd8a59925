//! Fitting free parameters to measured front-plate positions (docs/model.md §11).
//!
//! The residuals are, per measurement, the dynamic model's front-plate centroid minus the
//! measured one, x and y, in mm (the positions [`compare`] scores). The model is a black box
//! whose output jumps where a discrete event changes (a cell completes its snap within its step
//! or is handed over part-way, a plate stalls): the sum of squares is only piecewise smooth,
//! and the piece that holds the answer can be a fraction of a per cent of a parameter wide. The
//! fit therefore searches in stages:
//!
//! 1. **Global scan.** [`scan_points`] scrambled Sobol points (the `sobol_burley` crate, a fixed
//!    seed) over every free parameter's search range ([`Span`]: its exploration range narrowed
//!    to what the design allows, on a log scale where the slider is logarithmic), and the
//!    starting design. A dense low-discrepancy scan rather than CMA-ES or differential
//!    evolution: it needs no tuning, covers the whole range evenly whatever the jumps, every
//!    point is independent (evaluated in parallel with rayon, the same result on every thread
//!    count), its budget is fixed in advance, and its points draw the objective's landscape.
//! 2. **Screening.** The scan's coordinates are cut into [`NICHES`] cells; the best scan point
//!    of each gets a short shrinking box search ([`SCREEN_ROUNDS`] rounds of Sobol points
//!    around it). The best points overall often lie on a broad plateau, while the answer lies
//!    in a valley narrower than the scan's spacing that only the niche's best point touches.
//! 3. **Refinement** of the best [`REFINED_STARTS`] screened points that lie apart from each
//!    other: Levenberg–Marquardt (the `levenberg-marquardt` crate on nalgebra, a
//!    finite-difference Jacobian), then the valley search ([`valley_search`]: boxes of Sobol
//!    points aligned with the local principal directions, long along the valley and thin
//!    across it, that follow the valley across the jumps a local optimiser stops at), then
//!    Levenberg–Marquardt again. The box searches are written here (a few lines on the Sobol
//!    sampler) because they reuse the scan's sampler and its parallel batches, where a
//!    Nelder–Mead or CMA-ES crate evaluates one point at a time with its own random numbers.
//!    A refinement that matches the measurements to [`EXACT_MM`] ends the search.
//!
//! The refinement with the smallest sum of squares wins.
//!
//! **Bounds by reparameterisation.** Levenberg–Marquardt has no bounds, so each free parameter
//! p with allowed range [lo, hi] (from [`ParamSpec::bounds`] at the starting design) is written
//! as a logistic map of an unbounded coordinate u,
//!
//! `p = lo + (hi − lo) / (1 + e^(−u))`,
//!
//! and the optimiser moves u. Every trial point is then strictly inside the range. Near the
//! lower end of a wide range (k_t in [0.1, 10⁴] N·mm/rad) the map is nearly exponential, so a
//! step in u is a relative change of p. A value on a bound is moved inside by [`EDGE`] of the
//! range.
//!
//! **Failures.** A trial point where the model fails (a [`TowerError`]) or whose combination of
//! values is invalid does not abort the fit: the scan and the boxes skip it, and for the
//! optimiser every residual there is [`FAILED_RESIDUAL_MM`], so it rejects the step and shrinks
//! its trust region; a difference quotient reaching such a point falls back to the one-sided
//! quotient on the other side.
//!
//! **Budget.** [`max_evaluations`] model evaluations at most (each runs every measured gait
//! once). For two free parameters: 4097 scan points, 64 × 3 × 16 screening points, three
//! refinements of at most 2 × [`LM_EVALUATIONS`] optimiser evaluations and [`VALLEY_ROUNDS`]
//! × (4 + 32) valley points each, and 6 more: 12 697 in all, a few seconds on two cores
//! (noise-free measurements end after the first refinement, about 7600).
//!
//! **Verdict.** The fit explained the measurements when the RMS residual is at most
//! [`EXPLAINED_FACTOR`] times the measurement noise: the noise stated with the measurements
//! (`peri fit --noise-mm`), or else estimated as [`NOISE_FRACTION`] of the largest measured
//! distance from the start. Otherwise the report says that the fit did not explain them,
//! whatever the optimiser's stop.
//!
//! **Standard errors** are the linearised ones at the optimum: Cov(u) = σ² (JᵀJ)⁻¹ with
//! σ² = SSR / (m − p), m residuals and p free parameters, carried to parameter units by the
//! chain rule, SE(p_i) = |dp_i/du_i| · √Cov(u)_ii. Correlations are those of Cov(u) (the same
//! as those of Cov(p): the map is diagonal).
//!
//! No clock and no files. Progress and cancellation go through a callback, called on the
//! calling thread between batches of parallel evaluations.

use super::params::{Field, PARAMS, ParamError, ParamSpec, Params, fmt_num, name_hint};
use super::robot::{Gait, PosePair, Robot};
use super::tower::TowerError;
use super::validate::{Measurement, StepError, ValidateError, compare};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::storage::Owned;
use nalgebra::{DMatrix, DVector, Dyn};
use rayon::prelude::*;
use std::cell::RefCell;

/// The parameters fitted when none are named: the two calibrated ones (docs/model.md §10).
pub const DEFAULT_FREE: [&str; 2] = ["drive.stiffness_nmm_per_rad", "bellows.preload_mm"];

/// Scan points per free parameter, and the most in all (see [`scan_points`]).
pub const SCAN_POINTS_PER_PARAM: usize = 2048;
pub const MAX_SCAN_POINTS: usize = 8192;
/// How many of the best scan points (apart from each other) are refined.
pub const REFINED_STARTS: usize = 3;
/// Most model evaluations of one Levenberg–Marquardt run (residuals and Jacobians together);
/// each refinement runs it twice.
pub const LM_EVALUATIONS: usize = 200;
/// The scan's coordinates are cut into at most this many niches (cells of a grid), and the
/// best scan point of each is screened.
pub const NICHES: usize = 64;
/// Rounds of the screening box search of every niche's best, how its box shrinks per round,
/// and its points per round and free parameter (at most [`MAX_BOX_POINTS`]).
pub const SCREEN_ROUNDS: usize = 3;
pub const SCREEN_SHRINK: f64 = 0.5;
pub const SCREEN_POINTS_PER_PARAM: usize = 8;
/// A refinement that matches the measurements to this RMS residual, mm, ends the search.
pub const EXACT_MM: f64 = 1e-4;
/// The valley search: stages, rounds per stage, how its box shrinks per round, the difference
/// step of its Jacobian and its narrowest and longest half widths (in the scan's coordinates,
/// the longest in scan spacings).
pub const VALLEY_ROUNDS: usize = 40;
pub const VALLEY_MISSES: usize = 12;
pub const VALLEY_FD_STEP: f64 = 1e-5;
pub const VALLEY_MIN_WIDTH: f64 = 1e-7;
pub const VALLEY_LONGEST: f64 = 4.0;
/// Box points per round and free parameter, and the most per round.
pub const BOX_POINTS_PER_PARAM: usize = 16;
pub const MAX_BOX_POINTS: usize = 128;
/// Seed of the scrambled Sobol points of the scan (the boxes use the following seeds).
pub const SCAN_SEED: u32 = 0x5045_5249;
/// Evaluations run in parallel between two progress reports.
const BATCH: usize = 64;
/// Difference step of the Jacobian, in u (central differences; about 0.1 % of k_t).
pub const FD_STEP_U: f64 = 1e-3;
/// Correlations above this (in magnitude) flag a pair as weakly identifiable.
pub const WEAK_CORRELATION: f64 = 0.9;
/// Every residual at a point where the model fails, mm.
pub const FAILED_RESIDUAL_MM: f64 = 1e4;
/// A value on a bound is moved this fraction of the range inside it.
pub const EDGE: f64 = 1e-4;
/// The fit explained the measurements where its RMS residual is at most this many times the
/// measurement noise. With 2 × 12 coordinates an RMS three times the noise is a χ² nine times
/// its degrees of freedom: not scatter.
pub const EXPLAINED_FACTOR: f64 = 3.0;
/// Without a stated noise: the noise estimated as this fraction of the largest measured
/// distance of the front plate from its start (a position read off a photograph or a ruler is
/// good to about 1 % of the travel), and at least [`MIN_NOISE_MM`].
pub const NOISE_FRACTION: f64 = 0.01;
pub const MIN_NOISE_MM: f64 = 0.01;
/// The largest measurement noise `--noise-mm` accepts, mm.
pub const MAX_NOISE_MM: f64 = 100.0;

/// Scan points of a fit with `free` parameters: [`SCAN_POINTS_PER_PARAM`] per parameter, at
/// most [`MAX_SCAN_POINTS`] (4096 for two).
pub fn scan_points(free: usize) -> usize {
    (SCAN_POINTS_PER_PARAM * free).min(MAX_SCAN_POINTS)
}

/// Box points per round of a refinement of a fit with `free` parameters (32 for two).
pub fn box_points(free: usize) -> usize {
    (BOX_POINTS_PER_PARAM * free).min(MAX_BOX_POINTS)
}

/// Box points per round of the screening (16 for two free parameters).
pub fn screen_points(free: usize) -> usize {
    (SCREEN_POINTS_PER_PARAM * free).min(MAX_BOX_POINTS)
}

/// Cells per coordinate of the niches: the most g with g^d ≤ [`NICHES`], at least 2.
fn niche_cells(d: usize) -> usize {
    let fits = |g: usize| {
        u32::try_from(d)
            .ok()
            .and_then(|e| g.checked_pow(e))
            .is_some_and(|n| n <= NICHES)
    };
    (2..=NICHES).rev().find(|&g| fits(g)).unwrap_or(2)
}

/// Most model evaluations of a fit with `free` parameters: the comparisons before (the
/// positions and `compare`'s errors, 2), the starting design and the scan, the refinements,
/// the optimum and its Jacobian for the standard errors (1 + 2p), and the comparison after
/// (`compare`, 1).
pub fn max_evaluations(free: usize) -> usize {
    2 + 1
        + scan_points(free)
        + NICHES * SCREEN_ROUNDS * screen_points(free)
        + REFINED_STARTS * (2 * LM_EVALUATIONS + VALLEY_ROUNDS * (2 * free + box_points(free)))
        + 1
        + 2 * free
        + 1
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
    #[error(
        "the measurement noise {value} mm is not allowed: it must be a number above 0 and at \
         most {MAX_NOISE_MM} mm"
    )]
    BadNoise { value: String },
    #[error(transparent)]
    Measurements(ValidateError),
    #[error("the model fails at every point of the scan (at the starting design: {0})")]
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

/// Checks a stated measurement noise, mm (`None`: estimated from the measurements).
pub fn check_noise(noise_mm: Option<f64>) -> Result<Option<f64>, FitError> {
    match noise_mm {
        Some(v) if !(v > 0.0 && v <= MAX_NOISE_MM) => Err(FitError::BadNoise { value: fmt_num(v) }),
        other => Ok(other),
    }
}

/// What the fit knows of the measurements besides the positions.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FitOptions {
    /// The measurement noise (standard deviation of each coordinate), mm, where stated.
    pub noise_mm: Option<f64>,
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
    /// The range the global scan covered.
    pub search: (f64, f64),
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
    /// Why the last Levenberg–Marquardt run stopped.
    pub termination: String,
    /// The free values of every improvement it made, from its start to its end.
    pub path: Vec<Vec<f64>>,
}

/// How well the fitted model explains the measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// RMS residual ≤ [`EXPLAINED_FACTOR`] × the noise.
    pub explained: bool,
    /// The measurement noise compared with, mm.
    pub noise_mm: f64,
    /// Whether it was stated with the measurements (else estimated).
    pub noise_stated: bool,
    /// RMS residual / noise.
    pub ratio: f64,
}

impl Verdict {
    /// "explained" or "not explained" (the CLI's `verdict`).
    pub fn word(&self) -> &'static str {
        if self.explained {
            "explained"
        } else {
            "not explained"
        }
    }

    /// One sentence.
    pub fn text(&self) -> String {
        let noise = format!(
            "the {} measurement noise {:.3} mm",
            if self.noise_stated {
                "stated"
            } else {
                "estimated"
            },
            self.noise_mm
        );
        if self.explained {
            format!(
                "the fit explains the measurements: RMS residual {:.2} × {noise}",
                self.ratio
            )
        } else {
            format!(
                "the fit did not explain the measurements: RMS residual {:.1} × {noise} (more \
                 than {EXPLAINED_FACTOR}×); no values of the free parameters make this model \
                 match them",
                self.ratio
            )
        }
    }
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
    pub verdict: Verdict,
    /// Every point of the global scan (point 0 is the starting design): the free values, and
    /// the sum of squares there (`None` where the model failed).
    pub scan: Vec<(Vec<f64>, Option<f64>)>,
    /// The points refined (indices into `scan`), and each refinement.
    pub starts: Vec<usize>,
    pub refinements: Vec<Refinement>,
    /// Index into `refinements` of the one that won.
    pub winner: usize,
    /// Model evaluations made, and the most the fit could have made.
    pub evaluations: usize,
    pub budget: usize,
}

impl FitReport {
    /// The scan point the winning refinement began at.
    pub fn winning_start(&self) -> usize {
        self.refinements[self.winner].start
    }

    /// RMS residual over the coordinates, mm, at the start (`None` where the model failed) and
    /// at the fit.
    pub fn rms_mm(&self) -> (Option<f64>, f64) {
        let rms = |ssr: f64| (ssr / self.residuals as f64).sqrt();
        (self.ssr_before.map(rms), rms(self.ssr_after))
    }

    /// One line for a status bar: the verdict where the fit did not explain the measurements,
    /// every value with its error, the RMS residual before and after, the winning start, and
    /// the weakly identifiable pairs.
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
        let mut text = String::new();
        if !self.verdict.explained {
            text.push_str(&self.verdict.text());
            text.push_str("; best found: ");
        }
        text.push_str(&format!(
            "{}; RMS residual {before} mm, now {after:.3} mm (scan point {} of {}, {} \
             evaluations)",
            values.join(", "),
            self.winning_start(),
            self.scan.len(),
            self.evaluations
        ));
        if self.verdict.explained {
            text.push_str(&format!("; {}", self.verdict.text()));
        }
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

/// One free parameter's search range for the scan and the boxes: t ∈ [0, 1] ↦ a value,
/// linear or logarithmic; a value outside the allowed range (a box reaching past the search
/// range) is moved onto its bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
    /// The allowed range.
    pub bounds: (f64, f64),
}

impl Span {
    /// The search range of `spec` at design `p`: its exploration range narrowed to what `p`
    /// allows ([`ParamSpec::explore_in`]); logarithmic where its slider is and the range is
    /// positive.
    pub fn of(spec: &ParamSpec, p: &Params) -> Option<Span> {
        let bounds = spec.bounds(p)?;
        let (lo, hi) = spec.explore_in(p)?;
        let log = spec.explore().is_some_and(|e| e.log) && lo > 0.0;
        Some(Span {
            lo,
            hi,
            log,
            bounds,
        })
    }

    pub fn value(&self, t: f64) -> f64 {
        let v = if self.log {
            (self.lo.ln() + t * (self.hi / self.lo).ln()).exp()
        } else {
            self.lo + t * (self.hi - self.lo)
        };
        let (a, b) = self.bounds;
        v.clamp(a, b)
    }

    pub fn coordinate(&self, v: f64) -> f64 {
        if self.log {
            if v <= 0.0 {
                return 0.0;
            }
            (v / self.lo).ln() / (self.hi / self.lo).ln()
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }
}

/// The point `index` of a scrambled Sobol sequence in [0, 1)^d (seeded), each coordinate the
/// centre of its cell of the sampler's 2⁻²³ grid.
fn sobol(index: usize, d: usize, seed: u32) -> Vec<f64> {
    (0..d)
        .map(|j| {
            let s = sobol_burley::sample(index as u32, j as u32, seed);
            f64::from(s) + 0.5 / f64::from(1u32 << 23)
        })
        .collect()
}

/// Stop the fit: the evaluation budget of a run is spent, or the caller cancelled.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stop {
    Budget,
    Cancelled,
}

/// The model against the measurements: residuals at given free values (any thread).
struct Target<'a> {
    base: Params,
    axes: Vec<Axis>,
    measured: &'a [Measurement],
    /// Each measured gait and the last step measured in it.
    gaits: Vec<(Gait, usize)>,
}

impl Target<'_> {
    fn params_with(&self, values: &[f64]) -> Result<Params, ParamError> {
        let mut p = self.base.clone();
        for (axis, &v) in self.axes.iter().zip(values) {
            (axis.set)(&mut p, v);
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

    /// Residuals at the free values `values` (`None` where the model fails there).
    fn residuals(&self, values: &[f64]) -> Option<DVector<f64>> {
        let p = self.params_with(values).ok()?;
        let pos = self.positions(&p).ok()?;
        let mut r = DVector::zeros(2 * self.measured.len());
        for (k, (m, (x, y))) in self.measured.iter().zip(pos).enumerate() {
            r[2 * k] = x - m.x_mm;
            r[2 * k + 1] = y - m.y_mm;
        }
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    /// The free values at the optimiser's coordinate u.
    fn values_at(&self, u: &DVector<f64>) -> Vec<f64> {
        self.axes
            .iter()
            .zip(u.iter())
            .map(|(a, &ui)| a.value(ui))
            .collect()
    }

    fn coordinate(&self, values: &[f64]) -> DVector<f64> {
        DVector::from_iterator(
            values.len(),
            self.axes.iter().zip(values).map(|(a, &v)| a.coordinate(v)),
        )
    }
}

/// The end of a run: its best point (SSR, free values) and why it stopped.
type RunEnd = ((f64, Vec<f64>), Option<Stop>);

/// Counts and reports evaluations, and keeps the best point of the current run.
struct Evaluator<'a> {
    target: Target<'a>,
    done: usize,
    total: usize,
    /// Evaluations allowed before `Stop::Budget` (the current run's end).
    limit: usize,
    progress: &'a mut dyn FnMut(usize, usize) -> bool,
    /// Best point of the current run: (SSR, free values).
    best: Option<(f64, Vec<f64>)>,
    /// The free values of each improvement of the current run.
    path: Vec<Vec<f64>>,
    /// Why evaluations stopped, once they have.
    stopped: Option<Stop>,
}

impl Evaluator<'_> {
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

    fn improve(&mut self, ssr: f64, values: &[f64]) {
        if self.best.as_ref().is_none_or(|(b, _)| ssr < *b) {
            self.best = Some((ssr, values.to_vec()));
            self.path.push(values.to_vec());
        }
    }

    /// Residuals at u (`None` where the model fails there), counted as one evaluation.
    fn eval(&mut self, u: &DVector<f64>) -> Result<Option<DVector<f64>>, Stop> {
        self.tick()?;
        let values = self.target.values_at(u);
        let r = self.target.residuals(&values);
        if let Some(r) = &r {
            self.improve(r.norm_squared(), &values);
        }
        Ok(r)
    }

    /// The sums of squares at many points, evaluated in parallel in batches of [`BATCH`]
    /// (progress and cancellation between batches; the order of the results is that of the
    /// points, whatever the thread count).
    fn batch(&mut self, points: &[Vec<f64>]) -> Result<Vec<Option<f64>>, Stop> {
        let mut out = Vec::with_capacity(points.len());
        for chunk in points.chunks(BATCH) {
            let target = &self.target;
            let ssr: Vec<Option<f64>> = chunk
                .par_iter()
                .map(|v| target.residuals(v).map(|r| r.norm_squared()))
                .collect();
            for _ in chunk {
                self.tick()?;
            }
            out.extend(ssr);
        }
        Ok(out)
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

    /// Starts a run of at most `evaluations` evaluations from the point `values` (SSR `ssr`).
    fn begin(&mut self, evaluations: usize, values: &[f64], ssr: f64) {
        self.limit = self.done + evaluations;
        self.best = Some((ssr, values.to_vec()));
        self.path.clear();
    }

    /// Ends a run: its best point and why it stopped (`Err` where the caller cancelled).
    fn end(&mut self) -> Result<RunEnd, FitError> {
        let stopped = self.stopped.take();
        if stopped == Some(Stop::Cancelled) {
            return Err(FitError::Cancelled);
        }
        let best = self
            .best
            .take()
            .unwrap_or((f64::INFINITY, vec![f64::NAN; self.target.axes.len()]));
        Ok((best, stopped))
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
        let m = 2 * self.eval.borrow().target.measured.len();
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
        // A stop inside the Jacobian ends the run at its best point so far.
        self.eval.borrow_mut().jacobian(&self.u, &r0).ok()
    }
}

fn termination_text(t: &TerminationReason, stop: Option<Stop>) -> String {
    match (stop, t) {
        (Some(Stop::Budget), _) | (_, TerminationReason::User(_)) => {
            format!("Levenberg–Marquardt: evaluation budget ({LM_EVALUATIONS}) spent")
        }
        (_, TerminationReason::ResidualsZero) => "Levenberg–Marquardt: residuals zero".into(),
        (_, TerminationReason::Orthogonal) => {
            "Levenberg–Marquardt: local minimum (gradient)".into()
        }
        (_, TerminationReason::Converged { .. }) => "Levenberg–Marquardt: local minimum".into(),
        (_, TerminationReason::LostPatience) => "Levenberg–Marquardt: iteration limit".into(),
        (_, other) => format!("Levenberg–Marquardt: {other:?}"),
    }
}

/// One Levenberg–Marquardt run from `values` (SSR `ssr`): its best point and why it stopped.
fn lm_run(
    ev: &RefCell<Evaluator<'_>>,
    values: &[f64],
    ssr: f64,
) -> Result<(f64, Vec<f64>, String), FitError> {
    let lm = LevenbergMarquardt::new()
        .with_ftol(1e-12)
        .with_xtol(1e-10)
        .with_gtol(1e-12)
        .with_patience(10 * LM_EVALUATIONS);
    let u = ev.borrow().target.coordinate(values);
    ev.borrow_mut().begin(LM_EVALUATIONS, values, ssr);
    let mut problem = Problem {
        eval: ev,
        u: u.clone(),
        r: None,
    };
    problem.set_params(&u);
    let (_, report) = lm.minimize(problem);
    let ((ssr, best), stopped) = ev.borrow_mut().end()?;
    Ok((ssr, best, termination_text(&report.termination, stopped)))
}

/// One shrinking box: its best point so far and the path of its improvements.
#[derive(Debug, Clone)]
struct BoxSearch {
    ssr: f64,
    values: Vec<f64>,
    path: Vec<Vec<f64>>,
}

/// Shrinking box searches from several points at once, in the scan's coordinates. Round k
/// samples `points` scrambled Sobol points (seed [`SCAN_SEED`] + 1 + k, the same offsets in
/// every box) in the box of half width `width` × `shrink`^k around each box's best point so
/// far, all boxes' points in one parallel batch; a better point moves the box there.
fn boxes(
    ev: &RefCell<Evaluator<'_>>,
    spans: &[Span],
    mut boxes: Vec<BoxSearch>,
    rounds: usize,
    points: usize,
    width: f64,
    shrink: f64,
) -> Result<Vec<BoxSearch>, FitError> {
    let d = spans.len();
    {
        let mut e = ev.borrow_mut();
        e.limit = e.done + rounds * points * boxes.len();
    }
    let mut w = width;
    for round in 0..rounds {
        let offsets: Vec<Vec<f64>> = (0..points)
            .map(|i| sobol(i, d, SCAN_SEED.wrapping_add(1 + round as u32)))
            .collect();
        let trial: Vec<Vec<f64>> = boxes
            .iter()
            .flat_map(|b| {
                let centre: Vec<f64> = spans
                    .iter()
                    .zip(&b.values)
                    .map(|(s, &v)| s.coordinate(v))
                    .collect();
                offsets.iter().map(move |t| {
                    spans
                        .iter()
                        .zip(&centre)
                        .zip(t)
                        .map(|((s, &c), &t)| s.value(c + w * (2.0 * t - 1.0)))
                        .collect()
                })
            })
            .collect();
        let ssr = ev
            .borrow_mut()
            .batch(&trial)
            .map_err(|_| FitError::Cancelled)?;
        for (k, b) in boxes.iter_mut().enumerate() {
            let best = (k * points..(k + 1) * points)
                .filter_map(|i| ssr[i].map(|s| (i, s)))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            if let Some((i, s)) = best
                && s < b.ssr
            {
                b.ssr = s;
                b.values = trial[i].clone();
                b.path.push(trial[i].clone());
            }
        }
        w *= shrink;
    }
    Ok(boxes)
}

/// The valley search from `start`: up to [`VALLEY_ROUNDS`] rounds of [`box_points`] scrambled
/// Sobol points in a box aligned with the objective's local principal directions (the
/// eigenvectors of JᵀJ, J the Jacobian of the residuals in the scan's coordinates by central
/// differences of [`VALLEY_FD_STEP`]) and as long along each as moves the sum of squares by
/// about its value (half width √(SSR/λ), between [`VALLEY_MIN_WIDTH`] and `longest`): long
/// along a valley, thin across it. A better point moves the box there and turns it to the
/// principal directions there; a round without one halves the box, and [`VALLEY_MISSES`] in a
/// row end the search. So the search follows a narrow, curved valley whose floor the jumps cut
/// into pieces, the way CMA-ES adapts its covariance, in a fixed budget.
fn valley_search(
    ev: &RefCell<Evaluator<'_>>,
    spans: &[Span],
    start: BoxSearch,
    longest: f64,
) -> Result<BoxSearch, FitError> {
    let d = spans.len();
    let n = box_points(d);
    let at = |t: &[f64]| -> Vec<f64> { spans.iter().zip(t).map(|(s, &t)| s.value(t)).collect() };
    let t_of =
        |v: &[f64]| -> Vec<f64> { spans.iter().zip(v).map(|(s, &v)| s.coordinate(v)).collect() };
    let mut best = start;
    let mut frame: Option<(DMatrix<f64>, Vec<f64>)> = None;
    let mut scale = 1.0;
    let mut misses = 0;
    for round in 0..VALLEY_ROUNDS {
        let centre = t_of(&best.values);
        if frame.is_none() {
            // The Jacobian in t: 2d points, one batch.
            let mut probes = Vec::with_capacity(2 * d);
            for i in 0..d {
                for sign in [1.0, -1.0] {
                    let mut t = centre.clone();
                    t[i] += sign * VALLEY_FD_STEP;
                    probes.push(at(&t));
                }
            }
            {
                let mut e = ev.borrow_mut();
                e.limit = e.done + 2 * d;
            }
            let residuals: Vec<Option<DVector<f64>>> = {
                let e = ev.borrow();
                let target = &e.target;
                probes.par_iter().map(|v| target.residuals(v)).collect()
            };
            for _ in 0..probes.len() {
                ev.borrow_mut().tick().map_err(|_| FitError::Cancelled)?;
            }
            let m = 2 * ev.borrow().target.measured.len();
            let mut j = DMatrix::zeros(m, d);
            for i in 0..d {
                let column = match (&residuals[2 * i], &residuals[2 * i + 1]) {
                    (Some(a), Some(b)) => (a - b) / (2.0 * VALLEY_FD_STEP),
                    _ => DVector::zeros(m),
                };
                j.set_column(i, &column);
            }
            let eigen = (j.transpose() * &j).symmetric_eigen();
            let floor = best.ssr.max(1e-12);
            let widths: Vec<f64> = eigen
                .eigenvalues
                .iter()
                .map(|&l| {
                    let w = if l > 0.0 { (floor / l).sqrt() } else { longest };
                    w.clamp(VALLEY_MIN_WIDTH, longest)
                })
                .collect();
            frame = Some((eigen.eigenvectors, widths));
        }
        let Some((axes, widths)) = &frame else {
            break;
        };
        let seed = SCAN_SEED.wrapping_add(1000 + round as u32);
        let trial: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let s = sobol(i, d, seed);
                let mut t = centre.clone();
                for (k, (&sk, &wk)) in s.iter().zip(widths).enumerate() {
                    let step = scale * wk * (2.0 * sk - 1.0);
                    for (ti, vi) in t.iter_mut().zip(axes.column(k).iter()) {
                        *ti += step * vi;
                    }
                }
                at(&t)
            })
            .collect();
        {
            let mut e = ev.borrow_mut();
            e.limit = e.done + n;
        }
        let ssr = ev
            .borrow_mut()
            .batch(&trial)
            .map_err(|_| FitError::Cancelled)?;
        let round_best = ssr
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|s| (i, s)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        match round_best {
            Some((i, s)) if s < best.ssr => {
                best.ssr = s;
                best.values = trial[i].clone();
                best.path.push(trial[i].clone());
                frame = None;
                scale = 1.0;
                misses = 0;
            }
            _ => {
                scale *= 0.5;
                misses += 1;
                if misses == VALLEY_MISSES {
                    break;
                }
            }
        }
    }
    Ok(best)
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

/// The measurement noise without a stated one: [`NOISE_FRACTION`] of the largest measured
/// distance from the start, at least [`MIN_NOISE_MM`].
pub fn estimated_noise_mm(measured: &[Measurement]) -> f64 {
    let largest = measured
        .iter()
        .map(|m| m.x_mm.hypot(m.y_mm))
        .fold(0.0, f64::max);
    (NOISE_FRACTION * largest).max(MIN_NOISE_MM)
}

/// The checked free parameters and their maps, or why they cannot be fitted at `start`.
fn prepare(
    start: &Params,
    free: &[&'static ParamSpec],
    measured: &[Measurement],
) -> Result<(Vec<Axis>, Vec<Span>), FitError> {
    if free.is_empty() {
        return Err(FitError::NoFree);
    }
    for (i, spec) in free.iter().enumerate() {
        if !is_fittable(spec) {
            return Err(free_parameters(&[spec.name().as_str()])
                .err()
                .unwrap_or(FitError::NoFree));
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
    let mut axes = Vec::with_capacity(free.len());
    let mut spans = Vec::with_capacity(free.len());
    for spec in free {
        let (Field::Real { set, .. }, Some((lo, hi)), Some(v), Some(span)) = (
            spec.field,
            spec.bounds(start),
            spec.get(start),
            Span::of(spec, start),
        ) else {
            return Err(FitError::NotFittable {
                key: spec.name(),
                why: "it is not a real-valued parameter".into(),
            });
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
        spans.push(span);
    }
    Ok((axes, spans))
}

fn gaits_of(measured: &[Measurement]) -> Vec<(Gait, usize)> {
    let mut gaits: Vec<(Gait, usize)> = Vec::new();
    for m in measured {
        match gaits.iter_mut().find(|(g, _)| *g == m.gait) {
            Some((_, last)) => *last = (*last).max(m.step),
            None => gaits.push((m.gait, m.step)),
        }
    }
    gaits
}

/// Fits the `free` parameters of `start` to `measured`, the noise estimated
/// ([`fit_with`] with the default options).
pub fn fit(
    start: &Params,
    free: &[&'static ParamSpec],
    measured: &[Measurement],
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<FitReport, FitError> {
    fit_with(start, free, measured, FitOptions::default(), progress)
}

/// Fits the `free` parameters of `start` to `measured`.
///
/// `progress(done, total)` is called after every model evaluation, with `total` the budget
/// [`max_evaluations`]; returning `false` cancels the fit ([`FitError::Cancelled`]).
pub fn fit_with(
    start: &Params,
    free: &[&'static ParamSpec],
    measured: &[Measurement],
    options: FitOptions,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<FitReport, FitError> {
    let noise = check_noise(options.noise_mm)?;
    let (axes, spans) = prepare(start, free, measured)?;
    let budget = max_evaluations(free.len());
    let ev = RefCell::new(Evaluator {
        target: Target {
            base: start.clone(),
            axes,
            measured,
            gaits: gaits_of(measured),
        },
        done: 0,
        total: budget,
        limit: budget,
        progress,
        best: None,
        path: Vec::new(),
        stopped: None,
    });
    let cancelled = |_| FitError::Cancelled;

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
            ev.borrow().target.positions(start).ok()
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

    // The scan: the starting design (strictly inside its range), then the Sobol points.
    let d = free.len();
    let n = scan_points(d);
    let mut points: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
    {
        let e = ev.borrow();
        let inside = e.target.coordinate(
            &free
                .iter()
                .zip(&e.target.axes)
                .map(|(s, a)| s.get(start).unwrap_or(a.lo))
                .collect::<Vec<_>>(),
        );
        points.push(e.target.values_at(&inside));
    }
    for i in 0..n {
        let t = sobol(i, d, SCAN_SEED);
        points.push(spans.iter().zip(t).map(|(s, t)| s.value(t)).collect());
    }
    let ssr = ev.borrow_mut().batch(&points).map_err(cancelled)?;
    let scan: Vec<(Vec<f64>, Option<f64>)> = points.into_iter().zip(ssr).collect();

    // The niches: the scan's coordinates cut into g^d cells, the best scan point of each
    // (the best few scan points alone may all lie on one broad plateau, far from a narrow
    // valley that holds the answer).
    let spacing = (n as f64).powf(-1.0 / d as f64);
    let t_of =
        |v: &[f64]| -> Vec<f64> { spans.iter().zip(v).map(|(s, &v)| s.coordinate(v)).collect() };
    let g = niche_cells(d);
    let mut niche_best: std::collections::BTreeMap<usize, (f64, usize)> = Default::default();
    for (i, (v, ssr)) in scan.iter().enumerate() {
        let Some(ssr) = *ssr else { continue };
        let key = t_of(v).iter().rev().fold(0usize, |k, t| {
            k * g + ((t * g as f64).floor().max(0.0) as usize).min(g - 1)
        });
        let e = niche_best.entry(key).or_insert((ssr, i));
        if ssr < e.0 {
            *e = (ssr, i);
        }
    }
    let mut seeds: Vec<(f64, usize)> = niche_best.into_values().collect();
    seeds.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    seeds.truncate(NICHES);
    if seeds.is_empty() {
        return Err(FitError::NoStart(
            start_failure.unwrap_or_else(|| "the model runs there".into()),
        ));
    }

    // Screening: a short box search from every niche's best.
    let screened = boxes(
        &ev,
        &spans,
        seeds
            .iter()
            .map(|&(ssr, i)| BoxSearch {
                ssr,
                values: scan[i].0.clone(),
                path: Vec::new(),
            })
            .collect(),
        SCREEN_ROUNDS,
        screen_points(d),
        spacing,
        SCREEN_SHRINK,
    )?;

    // The starts: the best screened points, each at least two scan spacings (in the scan's
    // coordinates, any one of them) from those taken before.
    let mut order: Vec<usize> = (0..screened.len()).collect();
    order.sort_by(|&a, &b| screened[a].ssr.total_cmp(&screened[b].ssr).then(a.cmp(&b)));
    let mut chosen: Vec<usize> = Vec::new();
    for &k in &order {
        let tk = t_of(&screened[k].values);
        let apart = chosen.iter().all(|&j| {
            t_of(&screened[j].values)
                .iter()
                .zip(&tk)
                .any(|(a, b)| (a - b).abs() > 2.0 * spacing)
        });
        if apart {
            chosen.push(k);
            if chosen.len() == REFINED_STARTS {
                break;
            }
        }
    }
    let starts: Vec<usize> = chosen.iter().map(|&k| seeds[k].1).collect();

    // Refinements: Levenberg–Marquardt, shrinking boxes, Levenberg–Marquardt.
    let mut refinements = Vec::new();
    for &k in &chosen {
        let first = ev.borrow().done;
        let (ssr_start, index) = seeds[k];
        let mut path = vec![scan[index].0.clone()];
        path.extend(screened[k].path.iter().cloned());
        let (ssr1, v1, _) = lm_run(&ev, &screened[k].values, screened[k].ssr)?;
        path.append(&mut ev.borrow_mut().path);
        let found = valley_search(
            &ev,
            &spans,
            BoxSearch {
                ssr: ssr1,
                values: v1,
                path: Vec::new(),
            },
            VALLEY_LONGEST * spacing,
        )?;
        path.extend(found.path);
        let (ssr, _, termination) = lm_run(&ev, &found.values, found.ssr)?;
        path.append(&mut ev.borrow_mut().path);
        refinements.push(Refinement {
            start: index,
            ssr_start,
            ssr,
            evaluations: ev.borrow().done - first + SCREEN_ROUNDS * screen_points(d),
            termination,
            path,
        });
        // Measurements matched to far below any noise: no other start can do better.
        if (ssr / (2 * measured.len()) as f64).sqrt() <= EXACT_MM {
            break;
        }
    }
    if refinements.is_empty() {
        return Err(FitError::NoStart(
            start_failure.unwrap_or_else(|| "the model runs there".into()),
        ));
    }
    let winner = (0..refinements.len())
        .min_by(|&a, &b| {
            refinements[a]
                .ssr
                .total_cmp(&refinements[b].ssr)
                .then(a.cmp(&b))
        })
        .unwrap_or(0);
    let best_values = refinements[winner]
        .path
        .last()
        .cloned()
        .unwrap_or_else(|| scan[refinements[winner].start].0.clone());
    let u = ev.borrow().target.coordinate(&best_values);

    // At the optimum: residuals, Jacobian, covariance.
    {
        let mut e = ev.borrow_mut();
        e.limit = e.done + 2 * free.len() + 1;
        e.best = None;
    }
    let Some(r) = ev.borrow_mut().eval(&u).map_err(cancelled)? else {
        return Err(FitError::NoStart(
            "the model fails at the best point found".into(),
        ));
    };
    let j = ev.borrow_mut().jacobian(&u, &r).map_err(cancelled)?;
    let (m, p) = (r.len(), free.len());
    let ssr = r.norm_squared();
    let dof = m - p;
    let sigma2 = ssr / dof.max(1) as f64;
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
    let guard = ev.borrow();
    let target = &guard.target;
    let params = target
        .params_with(&target.values_at(&u))
        .map_err(|e| FitError::NoStart(e.to_string()))?;
    let fitted: Vec<FittedParam> = free
        .iter()
        .zip(&target.axes)
        .zip(&spans)
        .enumerate()
        .map(|(i, ((spec, axis), span))| FittedParam {
            spec,
            start: spec.get(start).unwrap_or(f64::NAN),
            value: axis.value(u[i]),
            std_error: cov_u
                .as_ref()
                .map(|c| axis.slope(u[i]).abs() * c[(i, i)].sqrt()),
            lower: axis.lo,
            upper: axis.hi,
            search: (span.lo, span.hi),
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

    drop(guard);

    // After.
    ev.borrow_mut().limit += 1;
    ev.borrow_mut().tick().map_err(cancelled)?;
    let after_errors = compare(&Robot::new(&params), measured).ok();
    let after_positions: Vec<(f64, f64)> = (0..measured.len())
        .map(|k| (r[2 * k] + measured[k].x_mm, r[2 * k + 1] + measured[k].y_mm))
        .collect();
    let after = step_fits(measured, Some(&after_positions), after_errors.as_deref());
    let evaluations = ev.borrow().done;

    let rms = (ssr / m as f64).sqrt();
    let noise_mm = noise.unwrap_or_else(|| estimated_noise_mm(measured));
    let ratio = rms / noise_mm;
    let verdict = Verdict {
        explained: ratio <= EXPLAINED_FACTOR,
        noise_mm,
        noise_stated: noise.is_some(),
        ratio,
    };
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
        verdict,
        scan,
        starts,
        refinements,
        winner,
        evaluations,
        budget,
    })
}

/// Cells per axis of the landscape the window draws.
pub const LANDSCAPE_CELLS: usize = 48;
/// Scan points a landscape shows (the first of the scan: a Sobol sequence's prefix covers the
/// range evenly).
pub const LANDSCAPE_SCAN_POINTS: usize = 512;

/// The objective over the two leading free parameters of a fit, the others at their fitted
/// values: the RMS residual on a grid over both search ranges, with the search's points, the
/// refinements' paths and the result.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Landscape {
    /// The two parameters' `section.key` names (x, then y).
    pub keys: [String; 2],
    /// Whether each axis is logarithmic (cells evenly spaced in the logarithm).
    pub log: [bool; 2],
    /// Cell centres, in the parameters' units.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// RMS residual, mm, row-major (row = y index, from the lowest y); `None` where the model
    /// fails.
    pub rms_mm: Vec<Option<f64>>,
    /// Points of the global scan (x, y).
    pub scan: Vec<[f64; 2]>,
    /// Each refinement's path from its start to its end (x, y).
    pub paths: Vec<Vec<[f64; 2]>>,
    /// The fitted values (x, y).
    pub result: [f64; 2],
}

/// The [`Landscape`] of `report` (a fit of `free` to `measured`) on `cells` × `cells` points;
/// `None` for a single free parameter. `progress(done, total)` as in [`fit`].
pub fn landscape(
    report: &FitReport,
    measured: &[Measurement],
    cells: usize,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<Option<Landscape>, FitError> {
    let free: Vec<&'static ParamSpec> = report.fitted.iter().map(|f| f.spec).collect();
    if free.len() < 2 || cells == 0 {
        return Ok(None);
    }
    let (axes, spans) = prepare(&report.params, &free, measured)?;
    // The search ranges of the fit (those of its starting design).
    let spans: Vec<Span> = spans
        .iter()
        .zip(&report.fitted)
        .map(|(s, f)| Span {
            lo: f.search.0,
            hi: f.search.1,
            ..*s
        })
        .collect();
    let target = Target {
        base: report.params.clone(),
        axes,
        measured,
        gaits: gaits_of(measured),
    };
    let centres = |s: &Span| -> Vec<f64> {
        (0..cells)
            .map(|i| s.value((i as f64 + 0.5) / cells as f64))
            .collect()
    };
    let (x, y) = (centres(&spans[0]), centres(&spans[1]));
    let fitted: Vec<f64> = report.fitted.iter().map(|f| f.value).collect();
    let points: Vec<Vec<f64>> = y
        .iter()
        .flat_map(|&yv| {
            let fitted = &fitted;
            x.iter().map(move |&xv| {
                let mut v = fitted.clone();
                v[0] = xv;
                v[1] = yv;
                v
            })
        })
        .collect();
    let total = points.len();
    let mut rms_mm = Vec::with_capacity(total);
    for chunk in points.chunks(BATCH) {
        let rms: Vec<Option<f64>> = chunk
            .par_iter()
            .map(|v| {
                target
                    .residuals(v)
                    .map(|r| (r.norm_squared() / r.len() as f64).sqrt())
            })
            .collect();
        rms_mm.extend(rms);
        if !progress(rms_mm.len(), total) {
            return Err(FitError::Cancelled);
        }
    }
    let xy = |v: &[f64]| [v[0], v[1]];
    Ok(Some(Landscape {
        keys: [free[0].name(), free[1].name()],
        log: [spans[0].log, spans[1].log],
        x,
        y,
        rms_mm,
        scan: report
            .scan
            .iter()
            .take(LANDSCAPE_SCAN_POINTS)
            .map(|(v, _)| xy(v))
            .collect(),
        paths: report
            .refinements
            .iter()
            .map(|r| r.path.iter().map(|v| xy(v)).collect())
            .collect(),
        result: xy(&fitted),
    }))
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
    fn the_search_spans_invert_and_stay_in_bounds() {
        let p = Params::defaults();
        let s = Span::of(kt(), &p).unwrap();
        assert!(s.log && s.lo == 1.0 && s.hi == 1000.0, "{s:?}");
        for t in [0.0, 0.25, 0.5, 1.0] {
            assert!((s.coordinate(s.value(t)) - t).abs() < 1e-6);
        }
        // A box reaching past the range stays inside the allowed one.
        assert!(s.value(-10.0) >= 0.1 && s.value(10.0) <= 10_000.0);
        let y0 = Span::of(ParamSpec::find("bellows.preload_mm").unwrap(), &p).unwrap();
        assert!(!y0.log && y0.lo == 0.0 && y0.hi == 100.0, "{y0:?}");
        // The scan's points lie in [0, 1) and do not repeat.
        let pts: Vec<Vec<f64>> = (0..256).map(|i| sobol(i, 2, SCAN_SEED)).collect();
        assert!(pts.iter().flatten().all(|v| (0.0..1.0).contains(v)));
        for (i, a) in pts.iter().enumerate() {
            assert!(pts[..i].iter().all(|b| b != a));
        }
        assert_eq!(max_evaluations(2), 12_697);
        assert_eq!(
            (
                niche_cells(1),
                niche_cells(2),
                niche_cells(3),
                niche_cells(9)
            ),
            (64, 8, 4, 2)
        );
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
        assert!(r.scan.iter().any(|(_, ssr)| ssr.is_none()));
        assert!(r.scan.iter().any(|(_, ssr)| ssr.is_some()));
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
