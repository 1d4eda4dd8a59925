//! `peri map`: forward locomotion and turning over a grid of two parameters, with the
//! Pareto-optimal designs of the grid marked.

use super::output::{r6, rows, shown};
use super::{CliError, CliResult, Format};
use crate::figures::FigureError;
use crate::figures::build::MapSpec;
use crate::model::design::{MapError, design_map};
use crate::model::params::Params;
use serde::Serialize;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter along x, as SECTION.KEY.
    #[arg(
        long,
        value_name = "SECTION.KEY",
        default_value = "bellows.stiffness_n_per_m"
    )]
    pub x: String,
    /// Range of x, A:B (both ends included).
    #[arg(
        long,
        value_name = "A:B",
        default_value = "0:50",
        allow_hyphen_values = true
    )]
    pub x_range: String,
    /// Parameter along y, as SECTION.KEY.
    #[arg(long, value_name = "SECTION.KEY", default_value = "feet.mu")]
    pub y: String,
    /// Range of y, A:B.
    #[arg(
        long,
        value_name = "A:B",
        default_value = "0.1:1",
        allow_hyphen_values = true
    )]
    pub y_range: String,
    /// Points along x and y, NX,NY (or one N for both).
    #[arg(long, value_name = "NX,NY", default_value = "64,64")]
    pub steps: String,
}

#[derive(Debug, Serialize)]
struct Row {
    x: f64,
    y: f64,
    forward_mm: f64,
    heading_deg: f64,
    /// Empty / null when the gait does not turn (infinite radius).
    radius_mm: Option<f64>,
    curvature_per_m: f64,
    pareto: bool,
}

fn range(flag: &str, s: &str) -> Result<(f64, f64), CliError> {
    let bad = |why: &str| {
        CliError::Input(format!(
            "{flag} = {}: {why}; expected A:B, e.g. 0:50",
            shown(s)
        ))
    };
    let (a, b) = s.split_once(':').ok_or_else(|| bad("no `:`"))?;
    let num = |t: &str| t.trim().parse::<f64>().map_err(|_| bad("not a number"));
    Ok((num(a)?, num(b)?))
}

fn steps(s: &str) -> Result<(usize, usize), CliError> {
    let bad = |why: &str| {
        CliError::Input(format!(
            "--steps = {}: {why}; expected NX,NY (or N), e.g. 64,64",
            shown(s)
        ))
    };
    let num = |t: &str| {
        t.trim()
            .parse::<usize>()
            .map_err(|_| bad("not a whole number"))
    };
    match s.split_once(',') {
        Some((a, b)) => Ok((num(a)?, num(b)?)),
        None => {
            let n = num(s)?;
            Ok((n, n))
        }
    }
}

/// The flag a map spec field is given by.
fn flag(field: &str) -> &str {
    match field {
        "x_key" => "--x",
        "y_key" => "--y",
        "x_range" => "--x-range",
        "y_range" => "--y-range",
        "steps" => "--steps",
        other => other,
    }
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let spec = MapSpec {
        x_key: a.x.clone(),
        x_range: range("--x-range", &a.x_range)?,
        y_key: a.y.clone(),
        y_range: range("--y-range", &a.y_range)?,
        steps: steps(&a.steps)?,
    };
    spec.check(p).map_err(|e| match &e {
        FigureError::Input { message, fields } => {
            let f = fields.first().map_or("", |f| f.as_str());
            let rest = message.strip_prefix(&format!("{f}: ")).unwrap_or(message);
            CliError::Input(format!("{} {rest}", flag(f)))
        }
        FigureError::Cancelled => CliError::Failure(e.to_string()),
    })?;
    let (xs, ys) = (spec.xs(), spec.ys());
    let total = xs.len() * ys.len();
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} designs, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(format!("map {} × {}", spec.x_key, spec.y_key));
    let result = design_map(
        p,
        (&spec.x_key, &xs),
        (&spec.y_key, &ys),
        &|| bar.inc(1),
        &|| false,
    );
    bar.finish_and_clear();
    let map = result.map_err(|e| match e {
        MapError::Param(pe) => CliError::Input(format!("--x-range / --y-range: {pe}")),
        other => CliError::Input(other.to_string()),
    })?;
    let table: Vec<Row> = map
        .metrics
        .iter()
        .zip(&map.pareto)
        .enumerate()
        .map(|(k, (m, &pareto))| Row {
            x: r6(xs[k % xs.len()]),
            y: r6(ys[k / xs.len()]),
            forward_mm: r6(m.forward_mm),
            heading_deg: r6(m.heading_rad.to_degrees()),
            radius_mm: m.radius_mm.is_finite().then(|| r6(m.radius_mm)),
            curvature_per_m: r6(m.curvature_per_m),
            pareto,
        })
        .collect();
    let mut extra = serde_json::Map::new();
    extra.insert("x".into(), spec.x_key.clone().into());
    extra.insert("y".into(), spec.y_key.clone().into());
    rows(format, &table, extra, out)
}
