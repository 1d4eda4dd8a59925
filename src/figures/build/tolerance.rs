//! A design as built: histograms of its forward locomotion and turning over its fabrication
//! tolerances, with the design as designed and the percentiles marked.

use super::common::{d_axis, k_axis};
use super::{Cancel, FigureError, Parts};
use crate::figures::palette as pal;
use crate::figures::{Axis, Corner, Mark, MarkKind, Panel, Series};
use crate::model::design::MetricsMemo;
use crate::model::params::Params;
use crate::model::robust::{DEFAULT_SEED, RobustError, Stats, robust_evaluations};

/// Bins of each histogram.
pub const BINS: usize = 24;

/// Histograms of D and κ over `samples` samples of the design's tolerances.
pub(super) fn tolerance(
    p: &Params,
    samples: usize,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    let (r, results) = robust_evaluations(p, samples, DEFAULT_SEED, &memo.evaluations, cancel)
        .map_err(|e| match e {
            RobustError::Cancelled => FigureError::Cancelled,
            RobustError::Param(e) => e.into(),
        })?;
    let ok: Vec<_> = results.iter().filter_map(|e| e.as_ref().ok()).collect();
    let nominal = r
        .nominal
        .as_ref()
        .map_err(|e| FigureError::from(e.clone()))?;
    let d: Vec<f64> = ok.iter().map(|e| e.metrics.forward_mm).collect();
    let k: Vec<f64> = ok.iter().map(|e| e.metrics.curvature_per_m).collect();
    let panel = |title: &str, axis: Axis, values: &[f64], stats: &Stats, at: f64, unit: &str| {
        let mut panel = Panel::new(
            format!(
                "{title}: mean {:.2} {unit} ± {:.2} (s.e.), σ {:.2} {unit}",
                stats.mean, stats.mean_se, stats.sd
            ),
            axis,
            Axis::new("samples (count)", "samples"),
        )
        // The legend in the upper corner on the side of the fewer samples.
        .legend(if stats.p50 > 0.5 * (stats.min + stats.max) {
            Corner::UpperLeft
        } else {
            Corner::UpperRight
        });
        panel.series.push(Series::line(
            "samples as built",
            pal::DYNAMIC,
            histogram(values, BINS),
        ));
        panel
            .marks
            .push(Mark::vline(MarkKind::Current, "as designed", at));
        // Each percentile's line is labelled with its value: the three lines are drawn alike,
        // and the values tell them apart in the legend.
        for (name, v) in [("P10", stats.p10), ("P50", stats.p50), ("P90", stats.p90)] {
            if v.is_finite() {
                let label = format!("{name} = {v:.2} {unit}");
                panel.marks.push(Mark::vline(MarkKind::Extremum, &label, v));
            }
        }
        panel
    };
    let pct = |p: f64| {
        if p.is_finite() {
            format!("{:.0} %", 100.0 * p)
        } else {
            "–".to_string()
        }
    };
    let snaps: Vec<String> = r.snaps.iter().map(|s| pct(s.p)).collect();
    let caption = format!(
        "D and κ of {} robots built to the design's tolerances ({} ran; the as-designed design \
         D = {:.2} mm, κ = {:.2} 1/m). P(stall) {}, P(loop open) {}, runs failed {}; each cell \
         snaps within its step (in deployment order): {}.",
        r.samples,
        ok.len(),
        nominal.metrics.forward_mm,
        nominal.metrics.curvature_per_m,
        pct(r.stall.p),
        pct(r.loop_open.p),
        pct(r.failed.p),
        if snaps.is_empty() {
            "–".to_string()
        } else {
            snaps.join(", ")
        }
    );
    Ok((
        format!(
            "As built: D and κ over the tolerances — P(stall) {}",
            pct(r.stall.p)
        ),
        caption,
        vec![
            panel(
                "D",
                d_axis(),
                &d,
                &r.forward_mm,
                nominal.metrics.forward_mm,
                "mm",
            ),
            panel(
                "κ",
                k_axis(),
                &k,
                &r.curvature_per_m,
                nominal.metrics.curvature_per_m,
                "1/m",
            ),
        ],
    ))
}

/// The outline of a histogram of `values` with `bins` equal bins over their range, as a
/// step line from 0 up and back to 0 (one bin of width 1 around a single value).
pub fn histogram(values: &[f64], bins: usize) -> Vec<[f64; 2]> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if finite.is_empty() || bins == 0 {
        return vec![[0.0, 0.0]];
    }
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for v in finite {
        let i = (((v - lo) / width).floor() as usize).min(bins - 1);
        counts[i] += 1;
    }
    let mut points = vec![[lo, 0.0]];
    for (i, c) in counts.iter().enumerate() {
        let (a, b) = (lo + i as f64 * width, lo + (i + 1) as f64 * width);
        points.push([a, *c as f64]);
        points.push([b, *c as f64]);
    }
    points.push([hi, 0.0]);
    points
}
