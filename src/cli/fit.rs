//! `peri fit`: free parameters fitted to measured front-plate positions (docs/model.md §11).

use super::input::read_text;
use super::output::{r6, rows};
use super::{CliError, CliResult, Format};
use crate::escape;
use crate::model::fit::{
    DEFAULT_FREE, FitError, FitOptions, FitReport, StepFit, fit_with, free_parameters,
};
use crate::model::params::Params;
use crate::model::validate::parse_measurements;
use serde::Serialize;
use serde_json::{Map, Value, json};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// CSV with header gait,step,x_mm,y_mm, as `peri validate` reads.
    #[arg(long, value_name = "FILE.csv")]
    pub measurements: PathBuf,
    /// Parameters to fit, comma-separated SECTION.KEY names of real-valued parameters
    /// [default: drive.stiffness_nmm_per_rad,bellows.preload_mm].
    #[arg(long, value_name = "KEY,KEY,…")]
    pub free: Option<String>,
    /// Write the fitted design as a parameter file (TOML), for `--params` and the window.
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// The measurement noise, mm: the standard deviation of each measured coordinate. The fit
    /// explained the measurements where its RMS residual is at most three times it; without
    /// it, 1 % of the largest measured distance from the start.
    #[arg(long, value_name = "MM")]
    pub noise_mm: Option<f64>,
}

/// One fitted parameter (a row of the output).
#[derive(Debug, Serialize)]
struct Row {
    key: String,
    unit: &'static str,
    start: f64,
    fitted: f64,
    /// Null (JSON) / empty (CSV) where the measurements do not determine it.
    std_error: Option<f64>,
    lower: f64,
    upper: f64,
}

#[derive(Debug, Serialize)]
struct Step {
    gait: &'static str,
    step: usize,
    x_mm: f64,
    y_mm: f64,
    before_x_mm: Option<f64>,
    before_y_mm: Option<f64>,
    before_error_mm: Option<f64>,
    before_dyn_error_pct: Option<f64>,
    after_x_mm: Option<f64>,
    after_y_mm: Option<f64>,
    after_error_mm: Option<f64>,
    after_dyn_error_pct: Option<f64>,
}

fn step_row(before: &StepFit, after: &StepFit) -> Step {
    let m = before.measured;
    let o = |v: Option<f64>| v.map(r6);
    Step {
        gait: m.gait.name(),
        step: m.step,
        x_mm: r6(m.x_mm),
        y_mm: r6(m.y_mm),
        before_x_mm: o(before.model_mm.map(|p| p.0)),
        before_y_mm: o(before.model_mm.map(|p| p.1)),
        before_error_mm: o(before.error_mm),
        before_dyn_error_pct: o(before.error_pct),
        after_x_mm: o(after.model_mm.map(|p| p.0)),
        after_y_mm: o(after.model_mm.map(|p| p.1)),
        after_error_mm: o(after.error_mm),
        after_dyn_error_pct: o(after.error_pct),
    }
}

/// The parameter file of a fitted design: the window's design header, a comment with the fit,
/// then every parameter.
pub fn fitted_toml(report: &FitReport, measurements: &str, saved_at: &str) -> String {
    let mut text = crate::io::design_header(saved_at);
    text.push_str(&format!(
        "# Fitted by `peri fit` to {} measured positions in {measurements}:\n",
        report.before.len()
    ));
    for f in &report.fitted {
        let se = f
            .std_error
            .map_or("undefined".to_string(), |s| format!("{s:.3e}"));
        let unit = if f.spec.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", f.spec.unit)
        };
        text.push_str(&format!(
            "#   {} = {:.6} ± {se}{unit} (from {})\n",
            f.spec.name(),
            f.value,
            f.start
        ));
    }
    if let Some(why) = &report.uncertainty {
        text.push_str(&format!("# {why}.\n"));
    }
    text.push_str(&format!("# {}.\n", report.verdict.text()));
    text.push_str(&format!(
        "# RMS residual {:.3e} mm over {} coordinates.\n\n",
        (report.ssr_after / report.residuals as f64).sqrt(),
        report.residuals
    ));
    text + &report.params.to_toml_string()
}

fn max_pct(steps: &[StepFit]) -> Option<f64> {
    steps
        .iter()
        .map(|s| s.error_pct)
        .try_fold(0.0, |a: f64, e| e.map(|e| a.max(e)))
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let names: Vec<&str> = match &a.free {
        Some(list) => list.split(',').collect(),
        None => DEFAULT_FREE.to_vec(),
    };
    let free = free_parameters(&names).map_err(|e| {
        CliError::Input(format!(
            "--free = {}: {e}",
            super::output::shown(a.free.as_deref().unwrap_or(""))
        ))
    })?;
    let noise_mm = crate::model::fit::check_noise(a.noise_mm)
        .map_err(|e| CliError::Input(format!("--noise-mm: {e}")))?;
    if let Some(path) = &a.out {
        super::render::check_out(path, &["toml"])?;
    }
    let text = read_text("--measurements", &a.measurements)?;
    let name = format!("--measurements {}", escape::path(&a.measurements));
    let measured = parse_measurements(&name, &text)?;

    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} evaluations (at most)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_prefix("fit");
    let t0 = std::time::Instant::now();
    let options = FitOptions { noise_mm };
    let result = fit_with(p, &free, &measured, options, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        true
    });
    let wall_s = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let report = result.map_err(|e| match e {
        FitError::TooFew { .. } | FitError::Measurements(_) => {
            CliError::Input(format!("{name}: {e}"))
        }
        FitError::NoRoom { .. } => CliError::Input(format!("--free: {e}")),
        FitError::Cancelled => CliError::Failure(e.to_string()),
        other => CliError::Input(other.to_string()),
    })?;

    if let Some(path) = &a.out {
        let stamp = crate::io::local_time_now().shown();
        let toml = fitted_toml(&report, &escape::path(&a.measurements), &stamp);
        crate::io::write_atomic(path, toml.as_bytes())
            .map_err(|e| super::output::write_error("--out", path, e))?;
    }

    let table: Vec<Row> = report
        .fitted
        .iter()
        .map(|f| Row {
            key: f.spec.name(),
            unit: f.spec.unit,
            start: r6(f.start),
            fitted: r6(f.value),
            std_error: f.std_error.map(r6),
            lower: r6(f.lower),
            upper: r6(f.upper),
        })
        .collect();
    let keys: Vec<String> = report.fitted.iter().map(|f| f.spec.name()).collect();
    let win = &report.refinements[report.winner];
    let start_values: Map<String, Value> = keys
        .iter()
        .zip(&report.scan[win.start].0)
        .map(|(k, v)| (k.clone(), Value::from(r6(*v))))
        .collect();
    let rms = |ssr: f64| r6((ssr / report.residuals as f64).sqrt());
    let mut extra = Map::new();
    // First, so that a reader sees it before the values: did the fit explain the data?
    let v = &report.verdict;
    extra.insert("verdict".into(), v.word().into());
    extra.insert("verdict_text".into(), v.text().into());
    extra.insert("noise_mm".into(), r6(v.noise_mm).into());
    extra.insert(
        "noise".into(),
        (if v.noise_stated {
            "stated"
        } else {
            "estimated"
        })
        .into(),
    );
    extra.insert("rms_per_noise".into(), r6(v.ratio).into());
    extra.insert(
        "correlation".into(),
        json!({
            "keys": keys,
            "matrix": report.correlation.as_ref().map(|c| c
                .iter()
                .map(|row| row.iter().map(|v| r6(*v)).collect::<Vec<_>>())
                .collect::<Vec<_>>()),
        }),
    );
    extra.insert(
        "weakly_identifiable".into(),
        Value::from(
            report
                .weak_pairs
                .iter()
                .map(|&(i, j, r)| json!({"a": keys[i], "b": keys[j], "r": r6(r)}))
                .collect::<Vec<_>>(),
        ),
    );
    let steps: Vec<Step> = report
        .before
        .iter()
        .zip(&report.after)
        .map(|(b, a)| step_row(b, a))
        .collect();
    extra.insert(
        "steps".into(),
        serde_json::to_value(&steps).unwrap_or_default(),
    );
    extra.insert("rms_before_mm".into(), report.ssr_before.map(rms).into());
    extra.insert("rms_after_mm".into(), rms(report.ssr_after).into());
    extra.insert(
        "max_dyn_error_pct_before".into(),
        max_pct(&report.before).map(r6).into(),
    );
    extra.insert(
        "max_dyn_error_pct_after".into(),
        max_pct(&report.after).map(r6).into(),
    );
    extra.insert("sigma_mm".into(), r6(report.sigma_mm).into());
    // Why `std_error` is null (naming the parameters), or null where the errors are given.
    extra.insert("std_error_note".into(), report.uncertainty.clone().into());
    extra.insert("residuals".into(), report.residuals.into());
    extra.insert("dof".into(), report.dof.into());
    extra.insert(
        "winning_start".into(),
        json!({
            "index": win.start,
            "values": start_values,
            "ssr_start_mm2": win.ssr_start,
            "ssr_mm2": win.ssr,
            "evaluations": win.evaluations,
            "termination": win.termination,
        }),
    );
    extra.insert("scan_points".into(), report.scan.len().into());
    extra.insert(
        "refined".into(),
        Value::from(
            report
                .refinements
                .iter()
                .map(|r| {
                    json!({
                        "start": r.start,
                        "start_values": keys
                            .iter()
                            .zip(&report.scan[r.start].0)
                            .map(|(k, v)| (k.clone(), Value::from(r6(*v))))
                            .collect::<Map<String, Value>>(),
                        "ssr_start_mm2": r.ssr_start,
                        "ssr_mm2": r.ssr,
                        "evaluations": r.evaluations,
                        "termination": r.termination,
                    })
                })
                .collect::<Vec<_>>(),
        ),
    );
    extra.insert("evaluations".into(), report.evaluations.into());
    extra.insert("budget".into(), report.budget.into());
    extra.insert("wall_s".into(), ((wall_s * 1e3).round() / 1e3).into());
    extra.insert(
        "out".into(),
        a.out.as_deref().map(|p: &Path| escape::path(p)).into(),
    );
    if format == Format::Csv {
        super::output::err_line(format_args!("verdict: {}", report.verdict.text()));
        super::output::err_line(format_args!(
            "rms_before_mm = {}, rms_after_mm = {:.6}, winning start: scan point {} of {}, {} \
             evaluations (budget {}), {:.3} s",
            report
                .ssr_before
                .map_or("null".into(), |s| format!("{:.6}", rms(s))),
            rms(report.ssr_after),
            win.start,
            report.scan.len(),
            report.evaluations,
            report.budget,
            wall_s
        ));
        if let Some(why) = &report.uncertainty {
            super::output::err_line(format_args!("{why}"));
        }
        for &(i, j, r) in &report.weak_pairs {
            super::output::err_line(format_args!(
                "weakly identifiable: {} and {} (correlation {r:.3})",
                keys[i], keys[j]
            ));
        }
    }
    rows(format, &table, extra, out)
}
