//! `peri robust`: one design as built, over its fabrication tolerances: the distributions of
//! D, ψ and κ and the probabilities of the events behind them.

use super::output::{object, r6};
use super::{CliError, CliResult, Format};
use crate::io::atomic::Target;
use crate::model::params::{Field, Params};
use crate::model::robust::{
    DEFAULT_SAMPLES, DEFAULT_SEED, Metric, Probability, Robust, RobustError, Sample, Stat, Stats,
    check_samples, robust,
};
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Samples of the design as built (scrambled Sobol points of its tolerances), 2..=65536.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_SAMPLES)]
    pub samples: usize,
    /// Seed of the Sobol scrambling: the same seed gives the same samples on every machine.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_SEED)]
    pub seed: u32,
    /// Also write every sample (its toleranced parameters and what it did) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub samples_out: Option<PathBuf>,
}

#[derive(Debug, Serialize)]
struct Nominal {
    forward_mm: Option<f64>,
    heading_deg: Option<f64>,
    curvature_per_m: Option<f64>,
    /// Why the design as designed fails, if it does.
    error: Option<String>,
}

#[derive(Debug, Serialize)]
struct Snap {
    /// Position in the deployment order, from 1.
    order: usize,
    /// The cell number (1..6) at that position.
    cell: usize,
    #[serde(flatten)]
    p: Probability,
}

#[derive(Debug, Serialize)]
struct Summary {
    samples: usize,
    seed: u32,
    /// The tolerances the samples were drawn from (those not zero), as `--set` takes them.
    tolerances: serde_json::Map<String, serde_json::Value>,
    nominal: Nominal,
    /// Samples whose run failed (left out of every statistic below).
    failed: Probability,
    forward_mm: Stats,
    heading_deg: Stats,
    curvature_per_m: Stats,
    snap: Vec<Snap>,
    stall: Probability,
    loop_open: Probability,
}

fn rounded(s: &Stats) -> Stats {
    Stats {
        n: s.n,
        mean: r6(s.mean),
        mean_se: r6(s.mean_se),
        sd: r6(s.sd),
        sd_se: r6(s.sd_se),
        p10: r6(s.p10),
        p10_se: r6(s.p10_se),
        p50: r6(s.p50),
        p50_se: r6(s.p50_se),
        p90: r6(s.p90),
        p90_se: r6(s.p90_se),
        min: r6(s.min),
        max: r6(s.max),
    }
}

fn prob(p: &Probability) -> Probability {
    Probability {
        p: r6(p.p),
        se: r6(p.se),
        n: p.n,
    }
}

/// Checks `--samples-out` before any work.
fn check_samples_out(path: &Path) -> Result<(), CliError> {
    let csv = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if !csv {
        return Err(CliError::Input(format!(
            "--samples-out = {}: expected a file ending in .csv",
            crate::escape::path(path)
        )));
    }
    crate::io::atomic::check_target(path, Target::File).map_err(|why| {
        CliError::Input(format!(
            "--samples-out = {}: cannot write there: {why}",
            crate::escape::path(path)
        ))
    })
}

/// The toleranced real parameters of a design (the columns of `--samples-out`).
fn toleranced(p: &Params) -> Vec<&'static crate::model::params::ParamSpec> {
    p.tolerance
        .iter()
        .filter(|(spec, t)| {
            let Field::Real { get, .. } = spec.field else {
                return false;
            };
            t.width(get(p)) > 0.0
        })
        .map(|(spec, _)| spec)
        .collect()
}

/// Every sample as CSV: its index, its toleranced parameters, D, ψ, κ, the events and the
/// error of a sample that failed.
fn samples_csv(p: &Params, samples: &[Sample]) -> Result<Vec<u8>, csv::Error> {
    let cols = toleranced(p);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head = vec!["sample".to_string()];
    head.extend(cols.iter().map(|s| s.name()));
    head.extend(
        [
            "forward_mm",
            "heading_deg",
            "curvature_per_m",
            "cells_snapped",
            "stalled",
            "loop_open",
            "error",
        ]
        .map(String::from),
    );
    w.write_record(&head)?;
    for (i, s) in samples.iter().enumerate() {
        let mut row = vec![i.to_string()];
        for spec in &cols {
            let Field::Real { get, .. } = spec.field else {
                continue;
            };
            row.push(r6(get(&s.params)).to_string());
        }
        match &s.result {
            Ok(e) => {
                let m = &e.metrics;
                row.push(r6(m.forward_mm).to_string());
                row.push(r6(m.heading_rad.to_degrees()).to_string());
                row.push(r6(m.curvature_per_m).to_string());
                row.push(
                    e.snapped
                        .iter()
                        .flatten()
                        .filter(|&&s| s)
                        .count()
                        .to_string(),
                );
                row.push(e.stalled.to_string());
                row.push(e.loop_open.to_string());
                row.push(String::new());
            }
            Err(err) => {
                row.extend(std::iter::repeat_n(String::new(), 6));
                row.push(err.to_string());
            }
        }
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    check_samples(a.samples).map_err(|e| CliError::Input(format!("--samples: {e}")))?;
    if let Some(path) = &a.samples_out {
        check_samples_out(path)?;
    }
    let bar = indicatif::ProgressBar::new(a.samples as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} samples, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix("as built");
    let result = robust(
        p,
        a.samples,
        a.seed,
        a.samples_out.is_some(),
        &|| bar.inc(1),
        &|| false,
    );
    bar.finish_and_clear();
    let (r, samples) = result.map_err(|e| match e {
        RobustError::Param(pe) => CliError::Input(pe.to_string()),
        RobustError::Cancelled => CliError::Failure(e.to_string()),
    })?;
    if let Some(path) = &a.samples_out {
        let bytes = samples_csv(p, &samples)
            .map_err(|e| CliError::Failure(format!("cannot write --samples-out: {e}")))?;
        crate::io::write_atomic(path, &bytes)
            .map_err(|e| super::output::write_error("--samples-out", path, e))?;
    }
    let tolerances = toleranced(p)
        .into_iter()
        .filter_map(|spec| {
            let t = p.tolerance.get(&spec.name())?;
            Some((spec.name(), t.text(spec).into()))
        })
        .collect();
    let nominal = match &r.nominal {
        Ok(e) => Nominal {
            forward_mm: Some(r6(e.metrics.forward_mm)),
            heading_deg: Some(r6(e.metrics.heading_rad.to_degrees())),
            curvature_per_m: Some(r6(e.metrics.curvature_per_m)),
            error: None,
        },
        Err(e) => Nominal {
            forward_mm: None,
            heading_deg: None,
            curvature_per_m: None,
            error: Some(e.to_string()),
        },
    };
    let order = p.drive.snap_order;
    let summary = Summary {
        samples: r.samples,
        seed: r.seed,
        tolerances,
        nominal,
        failed: prob(&r.failed),
        forward_mm: rounded(&r.forward_mm),
        heading_deg: rounded(&r.heading_deg),
        curvature_per_m: rounded(&r.curvature_per_m),
        snap: r
            .snaps
            .iter()
            .enumerate()
            .map(|(k, pr)| Snap {
                order: k + 1,
                cell: order[k] as usize,
                p: prob(pr),
            })
            .collect(),
        stall: prob(&r.stall),
        loop_open: prob(&r.loop_open),
    };
    object(format, &summary, out)
}

/// `--samples`, `--stat` and `--seed` of the commands that evaluate many designs (`peri
/// sweep`, `peri map`, `peri figures`).
#[derive(Debug, Clone, clap::Args)]
pub struct StatArgs {
    /// Which number of each design to use: as designed (nominal), or a statistic of the design
    /// as built over its tolerances (mean, p10, p50, p90, sd, mean-minus-sd, p-stall)
    /// [default: nominal; mean when --samples is given].
    #[arg(long, value_enum, value_name = "STAT")]
    pub stat: Option<Stat>,
    /// Samples per design for a statistic as built, 2..=65536 [default: 64].
    #[arg(long = "samples", value_name = "N")]
    pub samples: Option<usize>,
    /// Seed of the Sobol scrambling (the same samples offsets for every design).
    #[arg(long = "seed", value_name = "S", default_value_t = DEFAULT_SEED)]
    pub seed: u32,
}

/// Samples per design of a sweep or a map as built, unless told otherwise.
pub const BATCH_SAMPLES: usize = 64;

/// What [`StatArgs`] ask for: the statistic, and for one as built the samples and the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatChoice {
    pub stat: Stat,
    pub samples: usize,
    pub seed: u32,
}

impl StatArgs {
    /// The choice, checked: `--samples` with `--stat nominal` is refused (nothing would be
    /// sampled).
    pub fn choice(&self) -> Result<StatChoice, CliError> {
        let stat = self.stat.unwrap_or(if self.samples.is_some() {
            Stat::Mean
        } else {
            Stat::Nominal
        });
        if stat == Stat::Nominal && self.samples.is_some() {
            return Err(CliError::Input(
                "--samples: --stat nominal is the design as designed and takes no samples; \
                 give --stat mean, p10, p50, p90, sd, mean-minus-sd or p-stall"
                    .into(),
            ));
        }
        let samples = self.samples.unwrap_or(BATCH_SAMPLES);
        check_samples(samples).map_err(|e| CliError::Input(format!("--samples: {e}")))?;
        Ok(StatChoice {
            stat,
            samples,
            seed: self.seed,
        })
    }
}

/// A row of a sweep or a map as built: where the design lies (the swept value, or x and y of
/// a map), the statistic's metrics, and the spread of the design. Only the position fields of
/// its kind are written (the same for every row of one table).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct BuiltRow {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub y: Option<f64>,
    pub forward_mm: f64,
    pub heading_deg: f64,
    /// Empty / null under a spread, or when the statistic's κ is 0.
    pub radius_mm: Option<f64>,
    pub curvature_per_m: f64,
    pub pareto: bool,
    pub forward_mm_se: f64,
    pub forward_mm_p10: f64,
    pub forward_mm_p90: f64,
    pub curvature_per_m_se: f64,
    pub curvature_per_m_p10: f64,
    pub curvature_per_m_p90: f64,
    pub p_stall: f64,
    /// Share of the samples whose run failed.
    pub failed: f64,
}

/// Where a row's design lies: a sweep's value, or a map's (x, y).
pub enum At {
    Value(f64),
    Xy(f64, f64),
}

impl BuiltRow {
    pub fn new(at: At, r: &Robust, stat: Stat, pareto: bool) -> BuiltRow {
        let m = r.metrics(stat);
        let (value, x, y) = match at {
            At::Value(v) => (Some(r6(v)), None, None),
            At::Xy(x, y) => (None, Some(r6(x)), Some(r6(y))),
        };
        BuiltRow {
            value,
            x,
            y,
            forward_mm: r6(m.forward_mm),
            heading_deg: r6(m.heading_rad.to_degrees()),
            radius_mm: m.radius_mm.is_finite().then(|| r6(m.radius_mm)),
            curvature_per_m: r6(m.curvature_per_m),
            pareto,
            forward_mm_se: r6(r.value(Metric::Forward, stat).1),
            forward_mm_p10: r6(r.forward_mm.p10),
            forward_mm_p90: r6(r.forward_mm.p90),
            curvature_per_m_se: r6(r.value(Metric::Curvature, stat).1),
            curvature_per_m_p10: r6(r.curvature_per_m.p10),
            curvature_per_m_p90: r6(r.curvature_per_m.p90),
            p_stall: r6(r.stall.p),
            failed: r6(r.failed.p),
        }
    }
}

/// A sweep's or a map's designs as built, with a progress bar on stderr: each design's
/// statistics, and which are on the front in `choice`'s statistic. `prefix` names the work
/// on the bar.
pub fn batch(
    designs: &[Params],
    choice: StatChoice,
    prefix: String,
) -> Result<(Vec<Robust>, Vec<bool>), CliError> {
    crate::model::robust::check_batch(designs.len(), choice.samples)
        .map_err(|e| CliError::Input(format!("--samples: {e}")))?;
    let bar = indicatif::ProgressBar::new((designs.len() * (choice.samples + 1)) as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} evaluations, {eta} left",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix(prefix);
    let result = crate::model::robust::robust_batch(
        designs,
        choice.samples,
        choice.seed,
        &|| bar.inc(1),
        &|| false,
    );
    bar.finish_and_clear();
    let robust = result.map_err(|e| CliError::Input(e.to_string()))?;
    let front = choice.stat.front();
    let pareto = crate::model::design::pareto_designs(
        &robust.iter().map(|r| r.metrics(front)).collect::<Vec<_>>(),
    );
    Ok((robust, pareto))
}

/// The JSON keys a table as built adds: the statistic, the samples and the seed.
pub fn extra(choice: StatChoice) -> serde_json::Map<String, serde_json::Value> {
    let mut extra = serde_json::Map::new();
    extra.insert("stat".into(), choice.stat.name().into());
    extra.insert("samples".into(), choice.samples.into());
    extra.insert("seed".into(), choice.seed.into());
    extra
}
