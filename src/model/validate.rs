//! Comparison of both models with measured front-plate positions (docs/model.md §8).

use super::robot::{GAIT_STEPS, Gait, PosePair, Robot};
use super::tower::TowerError;
use crate::io::LineNumbers;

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
    #[error(
        "no measurement has a forward expansion y_mm of at least {MIN_EXPANSION_MM} mm, so \
         errors (% of the largest one) cannot be scaled"
    )]
    NoExpansion,
    #[error("{} step {step} does not exist; a Table-1 gait has steps 0..={max}", gait.name())]
    NoSuchStep { gait: Gait, step: usize, max: usize },
    #[error(transparent)]
    Model(#[from] TowerError),
}

/// The smallest largest-measured forward expansion that errors are scaled by, mm (1 µm, finer
/// than a camera resolves; below it the percentages overflow).
pub const MIN_EXPANSION_MM: f64 = 1e-3;

/// A measurement file that cannot be read: the message names the file, the line, the column
/// and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct MeasurementError(pub String);

const COLUMNS: [&str; 4] = ["gait", "step", "x_mm", "y_mm"];

/// Parses measurement CSV text; errors name the physical line (LF, CRLF or CR endings, blank
/// lines counted) and the column.
/// The largest measured coordinate accepted, mm: 10 m, far beyond any position a top-view camera
/// of a tabletop robot records, and small enough that every error stays finite.
pub const MAX_MEASURED_MM: f64 = 1e4;

pub fn parse_measurements(name: &str, text: &str) -> Result<Vec<Measurement>, MeasurementError> {
    // The csv reader's own line count skips blank lines and lone CRs, so the line is counted
    // here from the record's byte offset. That offset is where the reader started looking for
    // the record, i.e. before the line breaks of any blank lines it skipped: a record starts at
    // the first byte after it that is not a line break.
    let bytes = text.as_bytes();
    let mut lines = LineNumbers::new(bytes);
    let mut line_of = |pos: Option<&csv::Position>| {
        pos.map(|p| {
            let from = usize::try_from(p.byte())
                .unwrap_or(usize::MAX)
                .min(bytes.len());
            let start = bytes[from..]
                .iter()
                .position(|b| !matches!(b, b'\r' | b'\n'))
                .map_or(bytes.len(), |k| from + k);
            lines.line_of(start)
        })
        .unwrap_or(0)
    };
    let bad = |line: u64, col: usize, why: String| {
        MeasurementError(format!(
            "{name}: line {line}, column {col} ({}): {why}",
            COLUMNS.get(col - 1).unwrap_or(&"?")
        ))
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| MeasurementError(format!("{name}: line {}: {e}", line_of(e.position()))))?
        .clone();
    let header_line = line_of(headers.position());
    let got: Vec<&str> = headers.iter().collect();
    if got != COLUMNS {
        return Err(MeasurementError(format!(
            "{name}: line {header_line}: header is {:?}; expected exactly {}",
            got.join(","),
            COLUMNS.join(",")
        )));
    }
    let mut out: Vec<Measurement> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = line_of(e.position());
            MeasurementError(format!("{name}: line {line}: {e}"))
        })?;
        let line = line_of(rec.position());
        if rec.len() != 4 {
            return Err(bad(
                line,
                rec.len().clamp(1, 4),
                format!("{} fields; expected 4", rec.len()),
            ));
        }
        let gait = Gait::from_name(&rec[0]).ok_or_else(|| {
            bad(
                line,
                1,
                format!(
                    "`{}` is not a gait; expected forward, left or right",
                    &rec[0]
                ),
            )
        })?;
        let step: usize = rec[1]
            .parse()
            .ok()
            .filter(|s| *s <= GAIT_STEPS)
            .ok_or_else(|| {
                bad(
                    line,
                    2,
                    format!(
                        "`{}` is not a step; expected an integer 0..={GAIT_STEPS}",
                        &rec[1]
                    ),
                )
            })?;
        let num = |col: usize| -> Result<f64, MeasurementError> {
            rec[col]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && v.abs() <= MAX_MEASURED_MM)
                .ok_or_else(|| {
                    bad(
                        line,
                        col + 1,
                        format!(
                            "{} is not a number of mm within ±{MAX_MEASURED_MM}",
                            crate::escape::shown(&rec[col])
                        ),
                    )
                })
        };
        let (x_mm, y_mm) = (num(2)?, num(3)?);
        if out.iter().any(|m| m.gait == gait && m.step == step) {
            return Err(bad(
                line,
                1,
                format!("{} step {step} is measured twice", gait.name()),
            ));
        }
        out.push(Measurement {
            gait,
            step,
            x_mm,
            y_mm,
        });
    }
    if out.is_empty() {
        return Err(MeasurementError(format!(
            "{name}: no measurements after the header"
        )));
    }
    Ok(out)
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
    if y_max.is_nan() || y_max < MIN_EXPANSION_MM {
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
