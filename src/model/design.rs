//! Design sweeps over one parameter with Pareto marking (docs/model.md §7).

use super::params::{ParamError, Params};
use super::robot::{DesignMetrics, Robot};
use super::tower::TowerError;
use rayon::prelude::*;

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
    // Validate every value before spending time on any.
    let designs: Vec<Params> = values
        .iter()
        .map(|&v| base.with_value(key, v))
        .collect::<Result<_, _>>()?;
    let metrics: Vec<DesignMetrics> = designs
        .par_iter()
        .zip(values.par_iter())
        .map(|(p, &v)| {
            let metrics = Robot::new(p).metrics();
            done();
            metrics.map_err(|source| SweepError::Model {
                key: key.to_string(),
                value: v,
                source,
            })
        })
        .collect::<Result<_, _>>()?;
    let pareto = pareto_front(
        &metrics
            .iter()
            .map(|m| (m.forward_mm, m.curvature_per_m))
            .collect::<Vec<_>>(),
    );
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
