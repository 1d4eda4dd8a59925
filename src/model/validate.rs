//! Comparison of both models with measured front-plate positions (docs/model.md §8).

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
    #[error("{} step {step} does not exist; a Table-1 gait has steps 0..={max}", gait.name())]
    NoSuchStep { gait: Gait, step: usize, max: usize },
    #[error(transparent)]
    Model(#[from] TowerError),
}

/// Per-step errors, in the order of the measurements. Any input is answered: steps beyond
/// the gait give `NoSuchStep`, an empty list or one without a positive y_mm `NoExpansion`.
pub fn compare(robot: &Robot, measured: &[Measurement]) -> Result<Vec<StepError>, ValidateError> {
    if let Some(m) = measured.iter().find(|m| m.step > GAIT_STEPS) {
        return Err(ValidateError::NoSuchStep {
            gait: m.gait,
            step: m.step,
            max: GAIT_STEPS,
        });
    }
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
        let index = match tables.iter().position(|(g, _)| *g == m.gait) {
            Some(i) => i,
            None => {
                tables.push((m.gait, robot.gait(m.gait)?));
                tables.len() - 1
            }
        };
        let pair = *tables[index]
            .1
            .get(m.step)
            .ok_or(ValidateError::NoSuchStep {
                gait: m.gait,
                step: m.step,
                max: tables[index].1.len().saturating_sub(1),
            })?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Params;

    fn at(gait: Gait, step: usize, y_mm: f64) -> Measurement {
        Measurement {
            gait,
            step,
            x_mm: 0.0,
            y_mm,
        }
    }

    #[test]
    fn steps_beyond_the_gait_are_an_error_not_a_panic() {
        let robot = Robot::new(&Params::defaults());
        for step in [GAIT_STEPS + 1, 17, usize::MAX] {
            let input = [at(Gait::Forward, 1, 5.0), at(Gait::Left, step, 3.0)];
            let e = compare(&robot, &input).unwrap_err();
            assert_eq!(
                e,
                ValidateError::NoSuchStep {
                    gait: Gait::Left,
                    step,
                    max: GAIT_STEPS
                }
            );
            let text = e.to_string();
            assert!(text.contains(&format!("left step {step}")) && text.contains("0..=4"));
        }
    }

    #[test]
    fn any_number_of_measurements_is_answered() {
        let robot = Robot::new(&Params::defaults());
        assert_eq!(compare(&robot, &[]), Err(ValidateError::NoExpansion));
        assert_eq!(
            compare(&robot, &[at(Gait::Right, 2, f64::NAN)]),
            Err(ValidateError::NoExpansion)
        );
        let all: Vec<_> = Gait::ALL
            .into_iter()
            .flat_map(|g| (0..=GAIT_STEPS).map(move |k| at(g, k, 1.0 + k as f64)))
            .collect();
        let errors = compare(&robot, &all).unwrap();
        assert_eq!(errors.len(), all.len());
        for (e, m) in errors.iter().zip(&all) {
            assert_eq!((e.gait, e.step), (m.gait, m.step));
            assert!(e.dyn_error_pct.is_finite() && e.kin_error_pct.is_finite());
        }
        // Repeated measurements of one step are compared one by one.
        let twice = [at(Gait::Forward, 3, 4.0), at(Gait::Forward, 3, 4.0)];
        let e = compare(&robot, &twice).unwrap();
        assert_eq!(e[0], e[1]);
    }
}
