//! Design sweeps over one parameter with Pareto marking (docs/model.md §7).

use super::params::{ParamError, Params};
use super::robot::{DesignMetrics, Robot};
use super::tower::TowerError;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

/// Why a sweep point could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("at {key} = {value}: {source}")]
    Model {
        key: String,
        value: f64,
        source: TowerError,
    },
    #[error("abandoned: the inputs changed")]
    Cancelled,
}

/// The metrics of the designs of one batch (a sweep, a map) computed so far, by their index in
/// the batch. A batch cut short by its `cancel` and started again with the same memo computes
/// only the designs still missing: this is how a browser page, which has one thread, spreads a
/// map over many frames. One memo serves one batch: the same designs at the same indices.
#[derive(Debug, Default)]
pub struct MetricsMemo {
    slots: Mutex<Vec<Option<Result<DesignMetrics, TowerError>>>>,
    done: AtomicUsize,
    total: AtomicUsize,
    /// The evaluations of a design's samples as built (a figure of its distributions).
    pub evaluations: crate::model::robust::EvaluationMemo,
    /// The designs of a batch as built (a sweep or a map of a statistic as built).
    pub built: crate::model::robust::BatchMemo,
    /// The samples of a turning map as built.
    pub turning: crate::model::robust::TurningMemo,
    /// What [`MetricsMemo::progress`] counts, if not designs.
    unit: Mutex<Option<&'static str>>,
}

impl MetricsMemo {
    /// The metrics of design `i` of the batch, `p`: kept from an earlier attempt, or computed
    /// now and kept.
    pub fn metrics(&self, i: usize, p: &Params) -> Result<DesignMetrics, TowerError> {
        let lock = || self.slots.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(Some(kept)) = lock().get(i) {
            return kept.clone();
        }
        let m = Robot::new(p).metrics();
        let mut slots = lock();
        if slots.len() <= i {
            slots.resize(i + 1, None);
        }
        if slots[i].replace(m.clone()).is_none() {
            self.done.fetch_add(1, Ordering::Relaxed);
        }
        m
    }

    /// Says how many designs the batch has (for [`MetricsMemo::progress`]).
    pub fn expect(&self, total: usize) {
        self.total.store(total, Ordering::Relaxed);
    }

    /// Says how many pieces of work of another kind than designs the batch has, and what
    /// they are (`evaluations`, `samples`), counted by [`MetricsMemo::tick`].
    pub fn expect_of(&self, total: usize, unit: &'static str) {
        *self.unit.lock().unwrap_or_else(PoisonError::into_inner) = Some(unit);
        self.expect(total);
    }

    /// Counts one piece of the work [`MetricsMemo::expect_of`] announced as done.
    pub fn tick(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }

    /// What [`MetricsMemo::progress`] counts: `designs` unless told otherwise.
    pub fn unit(&self) -> &'static str {
        self.unit
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .unwrap_or("designs")
    }

    /// Designs computed so far and designs expected.
    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::Relaxed),
            self.total.load(Ordering::Relaxed),
        )
    }
}

/// One point of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    pub value: f64,
    pub metrics: DesignMetrics,
    /// Not dominated in (forward locomotion, curvature), both maximised.
    pub pareto: bool,
}

/// The values of an inclusive linear sweep with `steps` points.
pub fn sweep_values(from: f64, to: f64, steps: usize) -> Vec<f64> {
    if steps == 1 {
        return vec![from];
    }
    (0..steps)
        .map(|i| from + (to - from) * i as f64 / (steps - 1) as f64)
        .collect()
}

/// Evaluates D and κ at each value of `key`, in parallel across cores.
pub fn sweep(base: &Params, key: &str, values: &[f64]) -> Result<Vec<SweepPoint>, SweepError> {
    sweep_with_progress(base, key, values, &|| {})
}

/// As `sweep`, calling `done` once per finished point (from any thread), e.g. for a progress bar.
pub fn sweep_with_progress(
    base: &Params,
    key: &str,
    values: &[f64],
    done: &(dyn Fn() + Sync),
) -> Result<Vec<SweepPoint>, SweepError> {
    sweep_resumable(base, key, values, done, &|| false, &MetricsMemo::default())
}

/// As `sweep_with_progress`, keeping each design's metrics in `memo` and giving up
/// (`SweepError::Cancelled`) once `cancel` says so; called again with the same memo it goes on
/// where it stopped.
pub fn sweep_resumable(
    base: &Params,
    key: &str,
    values: &[f64],
    done: &(dyn Fn() + Sync),
    cancel: &(dyn Fn() -> bool + Sync),
    memo: &MetricsMemo,
) -> Result<Vec<SweepPoint>, SweepError> {
    // Validate every value before spending time on any.
    let designs: Vec<Params> = values
        .iter()
        .map(|&v| base.with_value(key, v))
        .collect::<Result<_, _>>()?;
    memo.expect(designs.len());
    let metrics: Vec<DesignMetrics> = designs
        .par_iter()
        .zip(values.par_iter())
        .enumerate()
        .map(|(i, (p, &v))| {
            if cancel() {
                return Err(SweepError::Cancelled);
            }
            let metrics = memo.metrics(i, p);
            done();
            metrics.map_err(|source| SweepError::Model {
                key: key.to_string(),
                value: v,
                source,
            })
        })
        .collect::<Result<_, _>>()?;
    let pareto = pareto_designs(&metrics);
    Ok(values
        .iter()
        .zip(metrics)
        .zip(pareto)
        .map(|((&value, metrics), pareto)| SweepPoint {
            value,
            metrics,
            pareto,
        })
        .collect())
}

/// Marks the designs no other design beats in both forward locomotion and curvature.
pub fn pareto_designs(metrics: &[DesignMetrics]) -> Vec<bool> {
    pareto_front(
        &metrics
            .iter()
            .map(|m| (m.forward_mm, m.curvature_per_m))
            .collect::<Vec<_>>(),
    )
}

/// Marks the points not dominated by any other when both coordinates are maximised.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(a, b)| {
            !points
                .iter()
                .any(|&(c, d)| c >= a && d >= b && (c > a || d > b))
        })
        .collect()
}

/// Why a design map was not computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error("at {x_key} = {x}, {y_key} = {y}: {source}")]
    Model {
        x_key: String,
        x: f64,
        y_key: String,
        y: f64,
        source: TowerError,
    },
    #[error("abandoned: the inputs changed")]
    Cancelled,
}

/// D and κ over a grid of two parameters: `ys.len()` rows of `xs.len()` designs (row-major,
/// row = y index), with the Pareto-optimal designs of the whole grid marked.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignMap {
    pub x_key: String,
    pub y_key: String,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub metrics: Vec<DesignMetrics>,
    pub pareto: Vec<bool>,
}

/// Evaluates every design of the grid `xs` × `ys` of parameters `x_key`, `y_key`, in parallel,
/// calling `done` per design and giving up (`MapError::Cancelled`) once `cancel` says so. Every
/// design is validated before any is computed.
pub fn design_map(
    base: &Params,
    x: (&str, &[f64]),
    y: (&str, &[f64]),
    done: &(dyn Fn() + Sync),
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<DesignMap, MapError> {
    design_map_resumable(base, x, y, done, cancel, &MetricsMemo::default())
}

/// As `design_map`, keeping each design's metrics in `memo`: called again with the same memo
/// after a cancel it goes on where it stopped.
pub fn design_map_resumable(
    base: &Params,
    (x_key, xs): (&str, &[f64]),
    (y_key, ys): (&str, &[f64]),
    done: &(dyn Fn() + Sync),
    cancel: &(dyn Fn() -> bool + Sync),
    memo: &MetricsMemo,
) -> Result<DesignMap, MapError> {
    let designs: Vec<(f64, f64, Params)> = ys
        .iter()
        .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
        .map(|(x, y)| Ok((x, y, base.with_value(x_key, x)?.with_value(y_key, y)?)))
        .collect::<Result<_, ParamError>>()?;
    memo.expect(designs.len());
    let metrics: Vec<DesignMetrics> = designs
        .par_iter()
        .enumerate()
        .map(|(i, (x, y, p))| {
            if cancel() {
                return Err(MapError::Cancelled);
            }
            let m = memo.metrics(i, p);
            done();
            m.map_err(|source| MapError::Model {
                x_key: x_key.to_string(),
                x: *x,
                y_key: y_key.to_string(),
                y: *y,
                source,
            })
        })
        .collect::<Result<_, _>>()?;
    let pareto = pareto_designs(&metrics);
    Ok(DesignMap {
        x_key: x_key.to_string(),
        y_key: y_key.to_string(),
        xs: xs.to_vec(),
        ys: ys.to_vec(),
        metrics,
        pareto,
    })
}

/// Heading ψ and loop residual of "both servos from rest to (φL, φR)" over a grid of servo
/// angles (rad), row-major (row = φR index). Each tower's motion depends only on its own servo,
/// so one run per angle serves a whole row and a whole column: n runs and n² loop solves.
#[derive(Debug, Clone, PartialEq)]
pub struct TurningMap {
    pub angles_rad: Vec<f64>,
    pub heading_rad: Vec<f64>,
    pub residual_mm: Vec<f64>,
}

/// Computes the turning map of `robot` at `angles` (rad, each within the servo range).
pub fn turning_map(
    robot: &Robot,
    angles: &[f64],
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<Option<TurningMap>, TowerError> {
    let Some(cells) = angles
        .par_iter()
        .map(|&phi| {
            if cancel() {
                return Ok(None);
            }
            let s = robot.tower_run(&[phi])?;
            Ok(Some(robot.tower.cells(&s[0])))
        })
        .collect::<Result<Option<Vec<_>>, TowerError>>()?
    else {
        return Ok(None);
    };
    let poses: Vec<(f64, f64)> = (0..angles.len() * angles.len())
        .into_par_iter()
        .map(|k| {
            let (ir, il) = (k / angles.len(), k % angles.len());
            let pose = robot.pose(&cells[il], &cells[ir], None);
            (pose.heading_rad, pose.residual_mm)
        })
        .collect();
    let (heading_rad, residual_mm) = poses.into_iter().unzip();
    Ok(Some(TurningMap {
        angles_rad: angles.to_vec(),
        heading_rad,
        residual_mm,
    }))
}
