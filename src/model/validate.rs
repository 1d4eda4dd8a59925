//! Comparison of both models with measured front-plate positions (PHYSICS.md §8).

use super::robot::{GAIT_STEPS, Gait, PosePair, Robot};
use super::tower::TowerError;

/// One measured position: gait, Table-1 step and the front-plate centroid, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    pub gait: Gait,
    pub step: usize,
    pub x_mm: f64,
    pub y_mm: f64,
}

/// Error of both models at one measurement, % of the largest measured forward expansion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepError {
    pub gait: Gait,
    pub step: usize,
    pub dyn_error_pct: f64,
    pub kin_error_pct: f64,
}

/// Why a comparison could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidateError {
    #[error("no measurement has a positive forward expansion y_mm, so errors cannot be scaled")]
    NoExpansion,
    #[error(transparent)]
    Model(#[from] TowerError),
}

/// Per-step errors, in the order of the measurements.
pub fn compare(robot: &Robot, measured: &[Measurement]) -> Result<Vec<StepError>, ValidateError> {
    let y_max = measured
        .iter()
        .map(|m| m.y_mm)
        .fold(f64::NEG_INFINITY, f64::max);
    if y_max.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(ValidateError::NoExpansion);
    }
    let mut tables: Vec<(Gait, Vec<PosePair>)> = Vec::new();
    let mut out = Vec::with_capacity(measured.len());
    for m in measured {
        debug_assert!(m.step <= GAIT_STEPS);
        if !tables.iter().any(|(g, _)| *g == m.gait) {
            tables.push((m.gait, robot.gait(m.gait)?));
        }
        let table = &tables
            .iter()
            .find(|(g, _)| *g == m.gait)
            .map(|(_, t)| t)
            .ok_or(ValidateError::NoExpansion)?;
        let pair = table[m.step];
        let err = |x: f64, y: f64| (x - m.x_mm).hypot(y - m.y_mm) / y_max * 100.0;
        out.push(StepError {
            gait: m.gait,
            step: m.step,
            dyn_error_pct: err(pair.dynamic.x_mm, pair.dynamic.y_mm),
            kin_error_pct: err(pair.kinematic.x_mm, pair.kinematic.y_mm),
        });
    }
    Ok(out)
}
