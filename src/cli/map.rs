//! `peri map`: forward locomotion and turning over a grid of two parameters, with the
//! Pareto-optimal designs of the grid marked.

use super::output::{r6, rows, shown};
use super::robust::{At, BuiltRow};
use super::{CliError, CliResult, Format};
use crate::figures::FigureError;
use crate::figures::axes::{axis_range, explored};
use crate::figures::build::MapSpec;
use crate::model::design::{MapError, design_map};
use crate::model::params::Params;
use serde::Serialize;
use std::io::Write;

/// The arguments; what is not given is the default map's ([`MapSpec::default`]), an axis's
/// range its parameter's exploration range from the parameter table (see [`spec`]).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Parameter along x, as SECTION.KEY.
    #[arg(long, value_name = "SECTION.KEY", default_value = MapSpec::DEFAULT_KEYS.0)]
    pub x: String,
    #[arg(
        long,
        value_name = "A:B",
        allow_hyphen_values = true,
        help = range_help("x", MapSpec::DEFAULT_KEYS.0)
    )]
    pub x_range: Option<String>,
    /// Parameter along y, as SECTION.KEY.
    #[arg(long, value_name = "SECTION.KEY", default_value = MapSpec::DEFAULT_KEYS.1)]
    pub y: String,
    #[arg(
        long,
        value_name = "A:B",
        allow_hyphen_values = true,
        help = range_help("y", MapSpec::DEFAULT_KEYS.1)
    )]
    pub y_range: Option<String>,
    #[arg(long, value_name = "NX,NY", help = steps_help())]
    pub steps: Option<String>,
    #[command(flatten)]
    pub stat: super::robust::StatArgs,
}

/// The help of `--x-range` or `--y-range`, with the default it takes for `key`.
fn range_help(axis: &str, key: &str) -> String {
    let (a, b) = explored(key);
    format!(
        "Range of {axis}, A:B (both ends included) [default: the parameter's exploration range \
         from the parameter table, narrowed to what the design allows; {a}:{b} for {key}]"
    )
}

fn steps_help() -> String {
    let (nx, ny) = MapSpec::DEFAULT_STEPS;
    format!("Points along x and y, NX,NY (or one N for both) [default: {nx},{ny}]")
}

/// One design of a map as designed, as printed (values rounded by [`r6`]).
#[derive(Debug, Serialize)]
pub struct Row {
    pub x: f64,
    pub y: f64,
    pub forward_mm: f64,
    pub heading_deg: f64,
    /// Empty / null when the gait does not turn (infinite radius).
    pub radius_mm: Option<f64>,
    pub curvature_per_m: f64,
    pub pareto: bool,
}

/// A range `A:B` given to `flag`.
pub(super) fn range(flag: &str, s: &str) -> Result<(f64, f64), CliError> {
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

/// The map the arguments describe for design `p`, the defaults filled in (unchecked). An axis
/// without a range spans its parameter's exploration range, narrowed to what `p` allows as
/// the window narrows a new axis (where nothing is left, the whole exploration range, which
/// the check then refuses with the reason).
pub fn spec(a: &Args, p: &Params) -> Result<MapSpec, CliError> {
    let axis = |flag: &str, key: &str, given: &Option<String>| match given {
        Some(s) => range(flag, s),
        None => Ok(axis_range(p, key, None).unwrap_or_else(|_| explored(key))),
    };
    Ok(MapSpec {
        x_key: a.x.clone(),
        x_range: axis("--x-range", &a.x, &a.x_range)?,
        y_key: a.y.clone(),
        y_range: axis("--y-range", &a.y, &a.y_range)?,
        steps: a
            .steps
            .as_deref()
            .map_or(Ok(MapSpec::DEFAULT_STEPS), steps)?,
    })
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let spec = spec(a, p)?;
    spec.check(p).map_err(|e| match &e {
        FigureError::Input { message, fields } => {
            let f = fields.first().map_or("", |f| f.as_str());
            let rest = message.strip_prefix(&format!("{f}: ")).unwrap_or(message);
            CliError::Input(format!("{} {rest}", flag(f)))
        }
        FigureError::Cancelled => CliError::Failure(e.to_string()),
    })?;
    let choice = a.stat.choice()?;
    let (xs, ys) = (spec.xs(), spec.ys());
    if choice.stat.sampled() {
        return run_as_built(&spec, p, choice, format, out);
    }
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

/// The map as built: each design's statistic over its tolerances, the same sample offsets for
/// every design, and the front non-dominated in that statistic.
fn run_as_built(
    spec: &MapSpec,
    p: &Params,
    choice: super::robust::StatChoice,
    format: Format,
    out: &mut impl Write,
) -> CliResult {
    let (xs, ys) = (spec.xs(), spec.ys());
    let designs: Vec<Params> = ys
        .iter()
        .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
        .map(|(x, y)| p.with_value(&spec.x_key, x)?.with_value(&spec.y_key, y))
        .collect::<Result<_, _>>()
        .map_err(|pe| CliError::Input(format!("--x-range / --y-range: {pe}")))?;
    let (robust, pareto) = super::robust::batch(
        &designs,
        choice,
        format!("map {} × {} as built", spec.x_key, spec.y_key),
    )?;
    let table: Vec<BuiltRow> = robust
        .iter()
        .zip(pareto)
        .enumerate()
        .map(|(k, (r, pareto))| {
            let at = At::Xy(xs[k % xs.len()], ys[k / xs.len()]);
            BuiltRow::new(at, r, choice.stat, pareto)
        })
        .collect();
    let mut extra = super::robust::extra(choice);
    extra.insert("x".into(), spec.x_key.clone().into());
    extra.insert("y".into(), spec.y_key.clone().into());
    rows(format, &table, extra, out)
}
