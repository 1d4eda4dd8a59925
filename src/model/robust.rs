//! Designs as built (docs/model.md §12): a design's metrics over its fabrication tolerances,
//! as distributions with standard errors, and the probabilities of the events behind them.
//!
//! Every statistic of a design comes from the same scrambled Sobol samples
//! ([`tolerance::samples`]); every design of a sweep or a map uses the same sample offsets
//! (common random numbers), so neighbouring designs differ by the design, not by the sampling.

use super::design::SweepError;
use super::params::{CELLS_PER_TOWER, ParamError, Params};
use super::robot::{DesignMetrics, Evaluation, Robot};
use super::tolerance;
use super::tower::TowerError;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Samples of one design's distribution unless told otherwise.
pub const DEFAULT_SAMPLES: usize = 256;
/// The seed of the Sobol scrambling unless told otherwise.
pub const DEFAULT_SEED: u32 = 0;

/// Which number of a distribution a sweep, a map or a front uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, clap::ValueEnum)]
pub enum Stat {
    /// The design as designed: no tolerance.
    #[default]
    Nominal,
    /// The expected value as built.
    Mean,
    /// The 10th percentile: nine in ten built robots do at least this well.
    P10,
    /// The median.
    P50,
    /// The 90th percentile.
    P90,
    /// The standard deviation: how widely built robots scatter.
    Sd,
    /// Mean minus one standard deviation (a cautious expected value).
    MeanMinusSd,
    /// The probability that a tower stalls in some step (the same for every metric).
    PStall,
}

impl Stat {
    pub const ALL: [Stat; 8] = [
        Stat::Nominal,
        Stat::Mean,
        Stat::P10,
        Stat::P50,
        Stat::P90,
        Stat::Sd,
        Stat::MeanMinusSd,
        Stat::PStall,
    ];

    /// The name the command line and files use.
    pub fn name(self) -> &'static str {
        match self {
            Stat::Nominal => "nominal",
            Stat::Mean => "mean",
            Stat::P10 => "p10",
            Stat::P50 => "p50",
            Stat::P90 => "p90",
            Stat::Sd => "sd",
            Stat::MeanMinusSd => "mean-minus-sd",
            Stat::PStall => "p-stall",
        }
    }

    /// A label for axes and legends.
    pub fn label(self) -> &'static str {
        match self {
            Stat::Nominal => "as designed",
            Stat::Mean => "mean as built",
            Stat::P10 => "P10 as built",
            Stat::P50 => "median as built",
            Stat::P90 => "P90 as built",
            Stat::Sd => "σ as built",
            Stat::MeanMinusSd => "mean − σ as built",
            Stat::PStall => "P(stall)",
        }
    }

    /// Whether the statistic needs samples.
    pub fn sampled(self) -> bool {
        self != Stat::Nominal
    }

    /// Whether the statistic is a spread or a probability, not a value of the metric (it has
    /// no Pareto front of its own: more is not better).
    pub fn is_spread(self) -> bool {
        matches!(self, Stat::Sd | Stat::PStall)
    }

    /// Which statistic a front is non-dominated in: this one, or for a spread (σ, P(stall)),
    /// where more is not better, the mean.
    pub fn front(self) -> Stat {
        if self.is_spread() { Stat::Mean } else { self }
    }
}

/// Which number of each design a figure, a sweep or a map uses, and for one as built the
/// samples per design and the seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct StatSpec {
    pub stat: Stat,
    pub samples: usize,
    pub seed: u32,
}

impl Default for StatSpec {
    /// As designed.
    fn default() -> StatSpec {
        StatSpec {
            stat: Stat::Nominal,
            samples: 64,
            seed: DEFAULT_SEED,
        }
    }
}

/// Mean, spread and percentiles of one metric over the samples that ran, each with its
/// standard error.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Samples the statistics are over.
    pub n: usize,
    pub mean: f64,
    pub mean_se: f64,
    pub sd: f64,
    pub sd_se: f64,
    pub p10: f64,
    pub p10_se: f64,
    pub p50: f64,
    pub p50_se: f64,
    pub p90: f64,
    pub p90_se: f64,
    pub min: f64,
    pub max: f64,
}

impl Stats {
    /// The statistics of `values` (NaN everywhere for none).
    pub fn of(values: &[f64]) -> Stats {
        let mut v: Vec<f64> = values.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let (mean, mean_se) = tolerance::mean_and_se(&v);
        let sd = mean_se * (n as f64).sqrt();
        let (p10, p10_se) = percentile(&v, 0.1);
        let (p50, p50_se) = percentile(&v, 0.5);
        let (p90, p90_se) = percentile(&v, 0.9);
        Stats {
            n,
            mean,
            mean_se,
            sd: if n >= 2 { sd } else { f64::NAN },
            // The standard deviation of a sample of n is known to about σ/√(2(n − 1)).
            sd_se: if n >= 2 {
                sd / (2.0 * (n as f64 - 1.0)).sqrt()
            } else {
                f64::INFINITY
            },
            p10,
            p10_se,
            p50,
            p50_se,
            p90,
            p90_se,
            min: v.first().copied().unwrap_or(f64::NAN),
            max: v.last().copied().unwrap_or(f64::NAN),
        }
    }

    /// The statistic `stat` (NaN for [`Stat::Nominal`] and [`Stat::PStall`], which are not
    /// statistics of this metric) and its standard error.
    pub fn get(&self, stat: Stat) -> (f64, f64) {
        match stat {
            Stat::Mean => (self.mean, self.mean_se),
            Stat::P10 => (self.p10, self.p10_se),
            Stat::P50 => (self.p50, self.p50_se),
            Stat::P90 => (self.p90, self.p90_se),
            Stat::Sd => (self.sd, self.sd_se),
            Stat::MeanMinusSd => (self.mean - self.sd, self.mean_se.hypot(self.sd_se)),
            Stat::Nominal | Stat::PStall => (f64::NAN, f64::NAN),
        }
    }
}

/// The `q` quantile of sorted `v` (linear between order statistics) and its standard error,
/// distribution-free: half the distance between the order statistics one binomial standard
/// deviation, √(n q (1 − q)), either side of rank n q.
fn percentile(v: &[f64], q: f64) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let at = |r: f64| {
        let r = r.clamp(0.0, (n - 1) as f64);
        let (i, f) = (r.floor() as usize, r - r.floor());
        let j = (i + 1).min(n - 1);
        v[i] + f * (v[j] - v[i])
    };
    let rank = q * (n - 1) as f64;
    let half = (n as f64 * q * (1.0 - q)).sqrt();
    let se = if n >= 2 {
        0.5 * (at(rank + half) - at(rank - half))
    } else {
        f64::INFINITY
    };
    (at(rank), se)
}

/// A probability estimated from samples, with its standard error √(p(1 − p)/n).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Probability {
    pub p: f64,
    pub se: f64,
    /// Samples it is over.
    pub n: usize,
}

impl Probability {
    fn of(hits: usize, n: usize) -> Probability {
        if n == 0 {
            return Probability {
                p: f64::NAN,
                se: f64::NAN,
                n,
            };
        }
        let p = hits as f64 / n as f64;
        Probability {
            p,
            se: (p * (1.0 - p) / n as f64).sqrt(),
            n,
        }
    }
}

/// One design as built: its nominal metrics and their distributions over its tolerances.
#[derive(Debug, Clone, PartialEq)]
pub struct Robust {
    /// The design as designed.
    pub nominal: Result<Evaluation, TowerError>,
    pub samples: usize,
    pub seed: u32,
    /// Samples whose run failed (the model gave up or the plate never came to rest).
    pub failed: Probability,
    /// Forward locomotion D per cycle, mm.
    pub forward_mm: Stats,
    /// Heading change ψ per cycle of the left gait, degrees.
    pub heading_deg: Stats,
    /// Turning curvature κ, 1/m.
    pub curvature_per_m: Stats,
    /// By position in the deployment order: the probability that the cell snaps within its
    /// step of the forward gait (over the samples whose gait reaches it).
    pub snaps: Vec<Probability>,
    /// The probability that a tower stalls in some step.
    pub stall: Probability,
    /// The probability that a loop solve does not close.
    pub loop_open: Probability,
}

/// A design's metric the robust statistics are about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Metric {
    /// Forward locomotion D, mm.
    Forward,
    /// Heading change ψ of the left gait, degrees.
    Heading,
    /// Turning curvature κ, 1/m.
    Curvature,
}

impl Metric {
    fn nominal(self, m: &DesignMetrics) -> f64 {
        match self {
            Metric::Forward => m.forward_mm,
            Metric::Heading => m.heading_rad.to_degrees(),
            Metric::Curvature => m.curvature_per_m,
        }
    }
}

impl Robust {
    /// The distribution of one metric.
    pub fn stats(&self, metric: Metric) -> &Stats {
        match metric {
            Metric::Forward => &self.forward_mm,
            Metric::Heading => &self.heading_deg,
            Metric::Curvature => &self.curvature_per_m,
        }
    }

    /// The value of `metric` under `stat` and its standard error (0 for the nominal value; NaN
    /// where the nominal design fails or no sample ran).
    pub fn value(&self, metric: Metric, stat: Stat) -> (f64, f64) {
        match stat {
            Stat::Nominal => self
                .nominal
                .as_ref()
                .map_or((f64::NAN, f64::NAN), |e| (metric.nominal(&e.metrics), 0.0)),
            Stat::PStall => (self.stall.p, self.stall.se),
            s => self.stats(metric).get(s),
        }
    }

    /// The metrics under `stat` as one [`DesignMetrics`] (the turning radius from κ), for the
    /// code that draws and marks fronts of designs.
    pub fn metrics(&self, stat: Stat) -> DesignMetrics {
        let kappa = self.value(Metric::Curvature, stat).0;
        DesignMetrics {
            forward_mm: self.value(Metric::Forward, stat).0,
            heading_rad: self.value(Metric::Heading, stat).0.to_radians(),
            // A spread of κ has no radius.
            radius_mm: if kappa > 0.0 && !stat.is_spread() {
                1000.0 / kappa
            } else {
                f64::INFINITY
            },
            curvature_per_m: kappa,
        }
    }
}

/// One sample of a design as built: its perturbed design and what it did.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub params: Params,
    pub result: Result<Evaluation, TowerError>,
}

/// Why a robust evaluation could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobustError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("abandoned: the inputs changed")]
    Cancelled,
}

impl From<RobustError> for SweepError {
    fn from(e: RobustError) -> SweepError {
        match e {
            RobustError::Param(p) => SweepError::Param(p),
            RobustError::Cancelled => SweepError::Cancelled,
        }
    }
}

/// Checks a number of samples: at least 2 (a spread needs two), at most
/// [`tolerance::MAX_SAMPLES`].
pub fn check_samples(n: usize) -> Result<usize, ParamError> {
    if (2..=tolerance::MAX_SAMPLES).contains(&n) {
        Ok(n)
    } else {
        Err(ParamError::Range {
            field: "samples".into(),
            value: n.to_string(),
            allowed: format!("2..={} samples", tolerance::MAX_SAMPLES),
        })
    }
}

/// The statistics of one design from its samples' results.
fn summarise(
    nominal: Result<Evaluation, TowerError>,
    results: &[Result<Evaluation, TowerError>],
    seed: u32,
) -> Robust {
    let ok: Vec<&Evaluation> = results.iter().filter_map(|r| r.as_ref().ok()).collect();
    let col =
        |f: &dyn Fn(&Evaluation) -> f64| Stats::of(&ok.iter().map(|e| f(e)).collect::<Vec<_>>());
    let reached = ok
        .iter()
        .map(|e| e.snapped.iter().take_while(|s| s.is_some()).count())
        .max()
        .unwrap_or(0);
    let snaps = (0..reached.min(CELLS_PER_TOWER))
        .map(|k| {
            let over: Vec<bool> = ok.iter().filter_map(|e| e.snapped[k]).collect();
            Probability::of(over.iter().filter(|&&s| s).count(), over.len())
        })
        .collect();
    Robust {
        nominal,
        samples: results.len(),
        seed,
        failed: Probability::of(results.len() - ok.len(), results.len()),
        forward_mm: col(&|e| e.metrics.forward_mm),
        heading_deg: col(&|e| e.metrics.heading_rad.to_degrees()),
        curvature_per_m: col(&|e| e.metrics.curvature_per_m),
        snaps,
        stall: Probability::of(ok.iter().filter(|e| e.stalled).count(), ok.len()),
        loop_open: Probability::of(ok.iter().filter(|e| e.loop_open).count(), ok.len()),
    }
}

/// One design as built from `n` samples of its own tolerances (`params.tolerance`), in
/// parallel; `done` is called once per finished sample, and `cancel` gives up. With
/// `keep_samples` the samples themselves come back too (for `--samples-out`).
pub fn robust(
    params: &Params,
    n: usize,
    seed: u32,
    keep_samples: bool,
    done: &(dyn Fn() + Sync),
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<(Robust, Vec<Sample>), RobustError> {
    check_samples(n)?;
    let designs = tolerance::samples(params, &params.tolerance, n, seed)?;
    let nominal = Robot::new(params).evaluate();
    let stop = AtomicBool::new(false);
    let results: Vec<Result<Evaluation, TowerError>> = designs
        .par_iter()
        .map(|q| {
            if stop.load(Ordering::Relaxed) || cancel() {
                stop.store(true, Ordering::Relaxed);
                return None;
            }
            let r = Robot::new(q).evaluate();
            done();
            Some(r)
        })
        .collect::<Option<_>>()
        .ok_or(RobustError::Cancelled)?;
    let robust = summarise(nominal, &results, seed);
    let samples = if keep_samples {
        designs
            .into_iter()
            .zip(results)
            .map(|(params, result)| Sample { params, result })
            .collect()
    } else {
        Vec::new()
    };
    Ok((robust, samples))
}

/// The evaluations of one design's samples made so far, kept across attempts: a
/// [`robust_resumable`] cancelled part-way (a browser page's frame budget spent) goes on from
/// them the next time, and computes only the samples still missing. One memo serves one
/// design, sample count and seed.
#[derive(Debug, Default)]
pub struct EvaluationMemo {
    slots: std::sync::Mutex<Vec<Option<Result<Evaluation, TowerError>>>>,
    done: std::sync::atomic::AtomicUsize,
    total: std::sync::atomic::AtomicUsize,
}

impl EvaluationMemo {
    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<Option<Result<Evaluation, TowerError>>>> {
        self.slots
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The evaluation of sample `i`, `p`: kept from an earlier attempt, or made now and kept.
    fn evaluation(&self, i: usize, p: &Params) -> Result<Evaluation, TowerError> {
        if let Some(Some(kept)) = self.lock().get(i) {
            return kept.clone();
        }
        let e = Robot::new(p).evaluate();
        let mut slots = self.lock();
        if slots.len() <= i {
            slots.resize(i + 1, None);
        }
        // The nominal design, after the samples, is not one of them.
        if slots[i].replace(e.clone()).is_none() && i < self.total.load(Ordering::Relaxed) {
            self.done.fetch_add(1, Ordering::Relaxed);
        }
        e
    }

    /// Samples evaluated so far and samples in all (0 until the first attempt starts).
    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }
}

/// As [`robust`] (without the samples), keeping each sample's evaluation in `memo`: after
/// [`RobustError::Cancelled`] the same call with the same memo goes on where it stopped.
pub fn robust_resumable(
    params: &Params,
    n: usize,
    seed: u32,
    memo: &EvaluationMemo,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<Robust, RobustError> {
    robust_evaluations(params, n, seed, memo, cancel).map(|(r, _)| r)
}

/// As [`robust_resumable`], with each sample's evaluation (in sample order) beside the
/// statistics (for a histogram).
pub fn robust_evaluations(
    params: &Params,
    n: usize,
    seed: u32,
    memo: &EvaluationMemo,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<(Robust, Vec<Result<Evaluation, TowerError>>), RobustError> {
    check_samples(n)?;
    let designs = tolerance::samples(params, &params.tolerance, n, seed)?;
    memo.total.store(n, Ordering::Relaxed);
    let stop = AtomicBool::new(false);
    // Index n is the nominal design.
    let mut results: Vec<Result<Evaluation, TowerError>> = (0..=n)
        .into_par_iter()
        .map(|i| {
            if stop.load(Ordering::Relaxed) || cancel() {
                stop.store(true, Ordering::Relaxed);
                return None;
            }
            Some(memo.evaluation(i, designs.get(i).unwrap_or(params)))
        })
        .collect::<Option<_>>()
        .ok_or(RobustError::Cancelled)?;
    let nominal = match results.pop() {
        Some(r) => r,
        None => Robot::new(params).evaluate(),
    };
    Ok((summarise(nominal, &results, seed), results))
}

/// Most design evaluations one batch may ask for (designs × (samples + 1)): about an hour on
/// two cores at the defaults.
pub const MAX_BATCH_EVALUATIONS: usize = 1 << 24;

/// Checks the work of a batch of `designs` designs of `n` samples each: `n` as
/// [`check_samples`] allows and at most [`MAX_BATCH_EVALUATIONS`] evaluations in all.
pub fn check_batch(designs: usize, n: usize) -> Result<(), ParamError> {
    check_samples(n)?;
    let total = designs.saturating_mul(n + 1);
    if total > MAX_BATCH_EVALUATIONS {
        return Err(ParamError::Range {
            field: "samples".into(),
            value: n.to_string(),
            allowed: format!(
                "at most {MAX_BATCH_EVALUATIONS} evaluations in all (designs × (samples + 1)); \
                 {designs} designs × {} is {total}",
                n + 1
            ),
        });
    }
    Ok(())
}

/// Many designs as built, each from `n` samples of its own tolerances with the same Sobol
/// offsets (common random numbers): the work of a sweep or a map, spread over every core by
/// design (each design's samples are made as it is reached, so memory stays that of a few
/// designs). `done` is called once per finished evaluation. The result is each design's
/// [`robust`] bit for bit.
pub fn robust_batch(
    designs: &[Params],
    n: usize,
    seed: u32,
    done: &(dyn Fn() + Sync),
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<Robust>, RobustError> {
    robust_batch_resumable(designs, n, seed, &BatchMemo::default(), done, cancel)
}

/// What a batch as built has computed so far, by design index: a design's evaluations while
/// it is under way, its statistics once it is done. A [`robust_batch_resumable`] cut short by
/// its `cancel` goes on from here the next time, evaluating only what is still missing (a
/// browser page spreads a batch over many frames so). One memo serves one batch: the same
/// designs at the same indices, the same sample count and seed.
#[derive(Debug, Default)]
pub struct BatchMemo {
    slots: std::sync::Mutex<std::collections::HashMap<usize, BatchSlot>>,
}

#[derive(Debug)]
enum BatchSlot {
    /// The evaluations of the first samples, in sample order.
    Partial(Vec<Result<Evaluation, TowerError>>),
    Done(Box<Robust>),
}

impl BatchMemo {
    fn lock(&self) -> std::sync::MutexGuard<'_, std::collections::HashMap<usize, BatchSlot>> {
        self.slots
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// As [`robust_batch`], keeping what it computed in `memo`: after [`RobustError::Cancelled`]
/// the same call with the same memo goes on where it stopped (a design part-way through its
/// samples goes on from the sample it reached).
pub fn robust_batch_resumable(
    designs: &[Params],
    n: usize,
    seed: u32,
    memo: &BatchMemo,
    done: &(dyn Fn() + Sync),
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<Robust>, RobustError> {
    check_batch(designs.len(), n)?;
    for p in designs {
        p.validate()?;
        p.tolerance.validate()?;
    }
    let stop = AtomicBool::new(false);
    designs
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let stopped = || {
                let s = stop.load(Ordering::Relaxed) || cancel();
                if s {
                    stop.store(true, Ordering::Relaxed);
                }
                s
            };
            let kept = memo.lock().remove(&i);
            let mut results = match kept {
                Some(BatchSlot::Done(r)) => {
                    let r = (*r).clone();
                    memo.lock().insert(i, BatchSlot::Done(Box::new(r.clone())));
                    return Ok(r);
                }
                Some(BatchSlot::Partial(v)) => v,
                None => Vec::with_capacity(n),
            };
            let keep = |results: Vec<Result<Evaluation, TowerError>>| {
                memo.lock().insert(i, BatchSlot::Partial(results));
                Err(RobustError::Cancelled)
            };
            if stopped() {
                return keep(results);
            }
            let perturbed = tolerance::samples(p, &p.tolerance, n, seed)?;
            for q in &perturbed[results.len()..] {
                if stopped() {
                    return keep(results);
                }
                results.push(Robot::new(q).evaluate());
                done();
            }
            if stopped() {
                return keep(results);
            }
            let nominal = Robot::new(p).evaluate();
            done();
            let r = summarise(nominal, &results, seed);
            memo.lock().insert(i, BatchSlot::Done(Box::new(r.clone())));
            Ok(r)
        })
        .collect()
}

/// The heading of one design's turning map as built: for every cell (φL, φR) of the grid, the
/// distribution of the front plate's heading over the design's tolerance samples (the same
/// Sobol offsets for every cell: common random numbers), the probability that a driven tower
/// stalls, and the largest loop residual. Row-major, row = φR index, as
/// [`TurningMap`](super::design::TurningMap).
#[derive(Debug, Clone, PartialEq)]
pub struct TurningBuilt {
    pub angles_rad: Vec<f64>,
    pub samples: usize,
    pub seed: u32,
    /// Heading ψ, degrees (left turn > 0), over the samples whose towers ran to the cell.
    pub heading_deg: Vec<Stats>,
    /// A tower driven to a servo angle above 0 whose plate did not move at all.
    pub stall: Vec<Probability>,
    /// The largest loop residual over the samples, mm.
    pub residual_max_mm: Vec<f64>,
    /// Samples whose run to the cell failed (the model gave up).
    pub failed: Vec<Probability>,
}

impl TurningBuilt {
    /// The statistic `stat` of cell `k`'s heading (degrees), or its probability of a stall;
    /// NaN for [`Stat::Nominal`], which is not a statistic of the samples.
    pub fn value(&self, k: usize, stat: Stat) -> f64 {
        match stat {
            Stat::PStall => self.stall[k].p,
            s => self.heading_deg[k].get(s).0,
        }
    }
}

/// Most loop solves one turning map as built may ask for (cells × (samples + 1)), as
/// [`MAX_BATCH_EVALUATIONS`] for a batch of designs.
pub const MAX_TURNING_SOLVES: usize = 1 << 24;

/// Checks the work of a turning map as built of `cells` cells and `n` samples: `n` as
/// [`check_samples`] allows and at most [`MAX_TURNING_SOLVES`] loop solves in all.
pub fn check_turning(cells: usize, n: usize) -> Result<(), ParamError> {
    check_samples(n)?;
    let total = cells.saturating_mul(n + 1);
    if total > MAX_TURNING_SOLVES {
        return Err(ParamError::Range {
            field: "samples".into(),
            value: n.to_string(),
            allowed: format!(
                "at most {MAX_TURNING_SOLVES} loop solves in all (turning-map cells × (samples \
                 + 1)); {cells} cells × {} is {total}",
                n + 1
            ),
        });
    }
    Ok(())
}

/// One tower run of a turning map as built: the cells it leaves and whether it stalled.
type TurningRun = Result<(crate::model::tower::CellSet, bool), TowerError>;

/// What a turning map as built has computed so far: the sample robots, each sample's tower
/// run to each angle, and each sample's rows of loop solves. A [`turning_as_built`] cut short
/// by its `cancel` goes on from here. One memo serves one map: the same design, angles,
/// sample count and seed.
#[derive(Debug, Default)]
pub struct TurningMemo {
    robots: std::sync::Mutex<Option<std::sync::Arc<Vec<Robot>>>>,
    runs: std::sync::Mutex<std::collections::HashMap<(usize, usize), TurningRun>>,
    /// (sample, row index) → the row.
    rows: std::sync::Mutex<std::collections::HashMap<(usize, usize), TurningRow>>,
}

/// One row of one sample's turning map: per cell, the heading (rad) and the loop residual
/// (mm), or none where a tower run failed.
type TurningRow = Vec<Option<(f64, f64)>>;

fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The turning map of `params` as built over `angles` (rad, each within the servo range): `n`
/// samples of its tolerances (the same offsets for every cell), each sample's towers run once
/// per angle and its loop solved per cell, in parallel. `done` is called once per finished
/// sample; `cancel` gives up, keeping the work done in `memo` for the next attempt. Refused
/// before any work where the map is too large ([`check_turning`]).
pub fn turning_as_built(
    params: &Params,
    angles: &[f64],
    n: usize,
    seed: u32,
    memo: &TurningMemo,
    done: &(dyn Fn() + Sync),
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<TurningBuilt, RobustError> {
    let m = angles.len();
    check_turning(m.saturating_mul(m), n)?;
    params.validate()?;
    params.tolerance.validate()?;
    let robots = {
        let kept = lock(&memo.robots).clone();
        match kept {
            Some(r) => r,
            None => {
                let designs = tolerance::samples(params, &params.tolerance, n, seed)?;
                let r = std::sync::Arc::new(designs.par_iter().map(Robot::new).collect());
                *lock(&memo.robots) = Some(std::sync::Arc::clone(&r));
                r
            }
        }
    };
    let stop = AtomicBool::new(false);
    let stopped = || {
        let s = stop.load(Ordering::Relaxed) || cancel();
        if s {
            stop.store(true, Ordering::Relaxed);
        }
        s
    };
    // Each sample's towers, once per angle.
    (0..n * m)
        .into_par_iter()
        .map(|k| {
            let key = (k / m, k % m);
            if lock(&memo.runs).contains_key(&key) {
                return Some(());
            }
            if stopped() {
                return None;
            }
            let robot = &robots[key.0];
            let phi = angles[key.1];
            let run = robot.tower.rest_state().and_then(|rest| {
                let s = robot.tower_run(&[phi])?;
                let stalled = phi > 0.0 && s[0].x[0] == rest.x[0];
                Ok((robot.tower.cells(&s[0]), stalled))
            });
            lock(&memo.runs).insert(key, run);
            Some(())
        })
        .collect::<Option<Vec<()>>>()
        .ok_or(RobustError::Cancelled)?;
    let runs = lock(&memo.runs).clone();
    // Each sample's loop, row by row (row = φR index).
    (0..n * m)
        .into_par_iter()
        .map(|k| {
            let (s, ir) = (k / m, k % m);
            if lock(&memo.rows).contains_key(&(s, ir)) {
                return Some(());
            }
            if stopped() {
                return None;
            }
            let robot = &robots[s];
            let row: TurningRow = (0..m)
                .map(|il| match (&runs[&(s, il)], &runs[&(s, ir)]) {
                    (Ok((l, _)), Ok((r, _))) => {
                        let pose = robot.pose(l, r, None);
                        Some((pose.heading_rad, pose.residual_mm))
                    }
                    _ => None,
                })
                .collect();
            let mut rows = lock(&memo.rows);
            rows.insert((s, ir), row);
            if (0..m).all(|r| rows.contains_key(&(s, r))) {
                done();
            }
            Some(())
        })
        .collect::<Option<Vec<()>>>()
        .ok_or(RobustError::Cancelled)?;
    let rows = lock(&memo.rows);
    let cells = m * m;
    let mut heading_deg = Vec::with_capacity(cells);
    let mut stall = Vec::with_capacity(cells);
    let mut residual_max_mm = Vec::with_capacity(cells);
    let mut failed = Vec::with_capacity(cells);
    for k in 0..cells {
        let (ir, il) = (k / m, k % m);
        let mut psi = Vec::with_capacity(n);
        let (mut stalls, mut worst) = (0, 0.0f64);
        for s in 0..n {
            if let (Some((h, res)), Ok((_, sl)), Ok((_, sr))) =
                (rows[&(s, ir)][il], &runs[&(s, il)], &runs[&(s, ir)])
            {
                psi.push(h.to_degrees());
                worst = worst.max(res);
                stalls += usize::from(*sl || *sr);
            }
        }
        stall.push(Probability::of(stalls, psi.len()));
        failed.push(Probability::of(n - psi.len(), n));
        residual_max_mm.push(if psi.is_empty() { f64::NAN } else { worst });
        heading_deg.push(Stats::of(&psi));
    }
    Ok(TurningBuilt {
        angles_rad: angles.to_vec(),
        samples: n,
        seed,
        heading_deg,
        stall,
        residual_max_mm,
        failed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_a_known_sample() {
        let v: Vec<f64> = (0..=100).map(f64::from).collect();
        let s = Stats::of(&v);
        assert_eq!((s.p10, s.p50, s.p90), (10.0, 50.0, 90.0));
        assert_eq!((s.min, s.max, s.mean), (0.0, 100.0, 50.0));
        // √(101 · 0.5 · 0.5) ≈ 5.02 ranks either side of the median, one unit apart each.
        assert!(
            (s.p50_se - 101f64.sqrt() / 2.0).abs() < 1e-9,
            "{}",
            s.p50_se
        );
    }

    #[test]
    fn a_probability_and_its_standard_error() {
        let p = Probability::of(25, 100);
        assert_eq!(p.p, 0.25);
        assert!((p.se - (0.25f64 * 0.75 / 100.0).sqrt()).abs() < 1e-15);
        assert!(Probability::of(0, 0).p.is_nan());
    }
}
