//! `peri validate`: both models against a CSV of measured front-plate positions.

use super::input::{LineNumbers, read_text};
use super::output::{r6, rows};
use super::{CliError, CliResult, Format};
use crate::model::params::Params;
use crate::model::robot::{GAIT_STEPS, Gait, Robot};
use crate::model::validate::{Measurement, ValidateError, compare};
use serde::Serialize;
use serde_json::{Map, Value};
use std::io::Write;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// CSV with header gait,step,x_mm,y_mm (gait: forward|left|right, step 0..4).
    #[arg(long, value_name = "FILE.csv")]
    pub measurements: PathBuf,
}

#[derive(Debug, Serialize)]
struct Row {
    gait: &'static str,
    step: usize,
    dyn_error_pct: f64,
    kin_error_pct: f64,
}

const COLUMNS: [&str; 4] = ["gait", "step", "x_mm", "y_mm"];

/// Parses measurement CSV text; errors name the physical line (LF, CRLF or CR endings, blank
/// lines counted) and the column.
pub fn parse_measurements(name: &str, text: &str) -> Result<Vec<Measurement>, CliError> {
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
        CliError::Input(format!(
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
        .map_err(|e| CliError::Input(format!("{name}: line {}: {e}", line_of(e.position()))))?
        .clone();
    let header_line = line_of(headers.position());
    let got: Vec<&str> = headers.iter().collect();
    if got != COLUMNS {
        return Err(CliError::Input(format!(
            "{name}: line {header_line}: header is {:?}; expected exactly {}",
            got.join(","),
            COLUMNS.join(",")
        )));
    }
    let mut out: Vec<Measurement> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = line_of(e.position());
            CliError::Input(format!("{name}: line {line}: {e}"))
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
        let num = |col: usize| -> Result<f64, CliError> {
            rec[col]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    bad(
                        line,
                        col + 1,
                        format!("`{}` is not a finite number (mm)", &rec[col]),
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
        return Err(CliError::Input(format!(
            "{name}: no measurements after the header"
        )));
    }
    Ok(out)
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let text = read_text("--measurements", &a.measurements)?;
    let name = format!("--measurements {}", crate::escape::path(&a.measurements));
    let measured = parse_measurements(&name, &text)?;
    let errors = compare(&Robot::new(p), &measured).map_err(|e| match e {
        ValidateError::NoExpansion | ValidateError::NoSuchStep { .. } => {
            CliError::Input(format!("{name}: {e}"))
        }
        ValidateError::Model(m) => m.into(),
    })?;
    let table: Vec<Row> = errors
        .iter()
        .map(|e| Row {
            gait: e.gait.name(),
            step: e.step,
            dyn_error_pct: r6(e.dyn_error_pct),
            kin_error_pct: r6(e.kin_error_pct),
        })
        .collect();
    let max_dyn = errors.iter().map(|e| e.dyn_error_pct).fold(0.0, f64::max);
    let max_kin = errors.iter().map(|e| e.kin_error_pct).fold(0.0, f64::max);
    let mut extra = Map::new();
    extra.insert("max_dyn_error_pct".into(), Value::from(r6(max_dyn)));
    extra.insert("max_kin_error_pct".into(), Value::from(r6(max_kin)));
    if format == Format::Csv {
        super::output::err_line(format_args!(
            "max_dyn_error_pct = {:.3}, max_kin_error_pct = {:.3}",
            max_dyn, max_kin
        ));
    }
    rows(format, &table, extra, out)
}
