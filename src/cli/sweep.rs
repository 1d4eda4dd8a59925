//! `peri sweep`: one parameter across a range, with the Pareto front of (D, κ).

use super::output::{r6, rows};
use super::robust::{At, BuiltRow};
use super::{CliError, CliResult, Format, finite};
use crate::model::design::{SweepError, sweep_values, sweep_with_progress};
use crate::model::params::{PARAMS, ParamSpec, Params};
use serde::Serialize;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter to vary, as SECTION.KEY (e.g. bellows.stiffness_n_per_m).
    #[arg(long, value_name = "SECTION.KEY")]
    pub param: String,
    /// First value.
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    pub from: f64,
    /// Last value.
    #[arg(long, value_name = "B", allow_hyphen_values = true)]
    pub to: f64,
    /// Number of values, both ends included.
    #[arg(long, value_name = "N")]
    pub steps: usize,
    #[command(flatten)]
    pub stat: super::robust::StatArgs,
}

#[derive(Debug, Serialize)]
struct Row {
    value: f64,
    forward_mm: f64,
    heading_deg: f64,
    /// Empty / null when the gait does not turn (infinite radius).
    radius_mm: Option<f64>,
    curvature_per_m: f64,
    pareto: bool,
}

/// Most points one sweep computes.
const MAX_STEPS: usize = 100_000;

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let (from, to) = (finite("--from", a.from)?, finite("--to", a.to)?);
    if !(1..=MAX_STEPS).contains(&a.steps) {
        return Err(CliError::Input(format!(
            "--steps = {}: allowed 1..={MAX_STEPS}",
            a.steps
        )));
    }
    if !ParamSpec::find(&a.param).is_some_and(ParamSpec::is_numeric) {
        let numeric: Vec<String> = PARAMS
            .iter()
            .filter(|s| s.is_numeric())
            .map(ParamSpec::name)
            .collect();
        return Err(CliError::Input(format!(
            "--param = {:?}: not a numeric parameter; allowed: {}",
            a.param,
            numeric.join(", ")
        )));
    }
    if a.steps == 1 && from != to {
        return Err(CliError::Input(format!(
            "--steps = 1 computes the single value --from = {from}, but --to = {to} differs: \
             give --to {from}, or --steps 2 or more"
        )));
    }
    let choice = a.stat.choice()?;
    if choice.stat.sampled() {
        return run_as_built(a, p, (from, to), choice, format, out);
    }
    // A progress bar on stderr (drawn only when stderr is a terminal).
    let bar = indicatif::ProgressBar::new(a.steps as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} designs, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(format!("sweep {}", a.param));
    let result = sweep_with_progress(p, &a.param, &sweep_values(from, to, a.steps), &|| {
        bar.inc(1)
    });
    bar.finish_and_clear();
    let points = result.map_err(|e| match e {
        SweepError::Param(pe) => CliError::Input(format!("--param {}: {pe}", a.param)),
        other => CliError::Input(other.to_string()),
    })?;
    let table: Vec<Row> = points
        .iter()
        .map(|pt| Row {
            value: r6(pt.value),
            forward_mm: r6(pt.metrics.forward_mm),
            heading_deg: r6(pt.metrics.heading_rad.to_degrees()),
            radius_mm: pt
                .metrics
                .radius_mm
                .is_finite()
                .then(|| r6(pt.metrics.radius_mm)),
            curvature_per_m: r6(pt.metrics.curvature_per_m),
            pareto: pt.pareto,
        })
        .collect();
    rows(format, &table, Default::default(), out)
}

/// The sweep as built: each design's statistic over its tolerances, with the same sample
/// offsets for every design, and the front non-dominated in that statistic.
fn run_as_built(
    a: &Args,
    p: &Params,
    (from, to): (f64, f64),
    choice: super::robust::StatChoice,
    format: Format,
    out: &mut impl Write,
) -> CliResult {
    let values = sweep_values(from, to, a.steps);
    let designs: Vec<Params> = values
        .iter()
        .map(|&v| p.with_value(&a.param, v))
        .collect::<Result<_, _>>()
        .map_err(|pe| CliError::Input(format!("--param {}: {pe}", a.param)))?;
    let (robust, pareto) =
        super::robust::batch(&designs, choice, format!("sweep {} as built", a.param))?;
    let table: Vec<BuiltRow> = values
        .iter()
        .zip(&robust)
        .zip(pareto)
        .map(|((&value, r), pareto)| BuiltRow::new(At::Value(value), r, choice.stat, pareto))
        .collect();
    rows(format, &table, super::robust::extra(choice), out)
}
