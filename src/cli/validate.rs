//! `peri validate`: both models against a CSV of measured front-plate positions.

use super::input::read_text;
use super::output::{r6, rows};
use super::{CliError, CliResult, Format};
use crate::model::params::Params;
use crate::model::robot::Robot;
use crate::model::validate::{ValidateError, compare, parse_measurements};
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
