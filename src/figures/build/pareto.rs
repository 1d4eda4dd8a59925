//! The trade-off of forward locomotion and turning over one parameter (the paper's Pareto
//! fronts).

use super::common::{d_axis, k_axis, param_axis};
use super::{Cancel, FigureError, Parts, SweepSpec};
use crate::figures::palette as pal;
use crate::figures::{Mark, MarkKind, Panel, Pick, Series, Shape};
use crate::model::design::{MetricsMemo, sweep_resumable};
use crate::model::params::{ParamSpec, Params};
use crate::model::robot::Robot;

pub(super) fn pareto(
    p: &Params,
    spec: &SweepSpec,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    let values = spec.values();
    let points = sweep_resumable(p, &spec.key, &values, &|| {}, cancel, memo)?;
    if cancel() {
        return Err(FigureError::Cancelled);
    }
    let current = Robot::new(p).metrics()?;
    let here = p.value_of(&spec.key).unwrap_or(f64::NAN);
    let sym = ParamSpec::find(&spec.key).map_or(spec.key.as_str(), |s| s.symbol);
    let mut front = Panel::new(format!("Pareto front over {sym}"), d_axis(), k_axis());
    let dk: Vec<[f64; 2]> = points
        .iter()
        .map(|pt| [pt.metrics.forward_mm, pt.metrics.curvature_per_m])
        .collect();
    front.series.push(Series::points(
        "designs",
        pal::DOMINATED,
        Shape::Circle,
        dk.iter()
            .zip(&points)
            .filter(|(_, pt)| !pt.pareto)
            .map(|(q, _)| *q)
            .collect(),
    ));
    let mut optimal: Vec<[f64; 2]> = dk
        .iter()
        .zip(&points)
        .filter(|(_, pt)| pt.pareto)
        .map(|(q, _)| *q)
        .collect();
    optimal.sort_by(|a, b| a[0].total_cmp(&b[0]));
    front
        .series
        .push(Series::line("Pareto front", pal::PARETO, optimal.clone()));
    front.series.push(Series::points(
        "non-dominated",
        pal::PARETO,
        Shape::Circle,
        optimal,
    ));
    front.marks.push(Mark::point(
        MarkKind::Current,
        "this design",
        current.forward_mm,
        current.curvature_per_m,
    ));
    front.pick = Some(Pick::Sweep {
        key: spec.key.clone(),
        values: values.clone(),
        points: dk,
    });
    let mut vs_d = Panel::new(format!("D over {sym}"), param_axis(&spec.key), d_axis());
    vs_d.series.push(Series::line(
        "D",
        pal::DYNAMIC,
        points
            .iter()
            .map(|pt| [pt.value, pt.metrics.forward_mm])
            .collect(),
    ));
    vs_d.marks.push(Mark::point(
        MarkKind::Current,
        "this design",
        here,
        current.forward_mm,
    ));
    let mut vs_k = Panel::new(format!("κ over {sym}"), param_axis(&spec.key), k_axis());
    vs_k.series.push(Series::line(
        "κ",
        pal::SECOND,
        points
            .iter()
            .map(|pt| [pt.value, pt.metrics.curvature_per_m])
            .collect(),
    ));
    vs_k.marks.push(Mark::point(
        MarkKind::Current,
        "this design",
        here,
        current.curvature_per_m,
    ));
    let n_opt = points.iter().filter(|pt| pt.pareto).count();
    // The overall trend: the sign of the least-squares slope over the sweep.
    let trend = |f: fn(&crate::model::robot::DesignMetrics) -> f64| {
        let n = points.len() as f64;
        let (mx, my) = points.iter().fold((0.0, 0.0), |(a, b), pt| {
            (a + pt.value / n, b + f(&pt.metrics) / n)
        });
        let slope: f64 = points
            .iter()
            .map(|pt| (pt.value - mx) * (f(&pt.metrics) - my))
            .sum();
        let monotone = points
            .windows(2)
            .all(|w| (f(&w[1].metrics) - f(&w[0].metrics)) * slope >= 0.0);
        let word = if slope > 0.0 {
            "more"
        } else if slope < 0.0 {
            "less"
        } else {
            "the same"
        };
        if monotone {
            word.to_string()
        } else {
            format!("{word} (not monotonically)")
        }
    };
    Ok((
        format!(
            "Trade-off of forward locomotion and turning over {}",
            param_axis(&spec.key).label
        ),
        format!(
            "{} designs from {sym} = {} to {}: {n_opt} non-dominated; higher {sym} gives {} D and {} κ overall.",
            points.len(),
            spec.range.0,
            spec.range.1,
            trend(|m| m.forward_mm),
            trend(|m| m.curvature_per_m)
        ),
        vec![front, vs_d, vs_k],
    ))
}
