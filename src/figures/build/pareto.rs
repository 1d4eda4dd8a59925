//! The trade-off of forward locomotion and turning over one parameter (the paper's Pareto
//! fronts).

use super::common::{d_axis, designs_as_built, k_axis, param_axis};
use super::{Cancel, FigureError, Parts, SweepSpec};
use crate::figures::palette::{self as pal, Rgb};
use crate::figures::{Mark, MarkKind, Panel, Pick, Series, Shape};
use crate::model::design::{MetricsMemo, SweepPoint, pareto_designs, sweep_resumable};
use crate::model::params::{ParamSpec, Params};
use crate::model::robot::DesignMetrics;
use crate::model::robot::Robot;
use crate::model::robust::StatSpec;

/// P10 and P90 of D and of κ of each swept design as built.
struct Bands {
    d: Vec<[f64; 2]>,
    k: Vec<[f64; 2]>,
}

/// The swept designs as built under `stat`: the statistic's metrics of each, the front
/// non-dominated in it, the P10–P90 bands, and the current design's metrics.
fn as_built(
    p: &Params,
    spec: &SweepSpec,
    values: &[f64],
    stat: StatSpec,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<(Vec<SweepPoint>, Bands, DesignMetrics), FigureError> {
    let mut designs: Vec<Params> = values
        .iter()
        .map(|&v| p.with_value(&spec.key, v))
        .collect::<Result<_, _>>()
        .map_err(|e| FigureError::input(&spec.key, e.to_string()))?;
    designs.push(p.clone());
    let mut robust = designs_as_built(&designs, stat, &spec.key, memo, cancel)?;
    let current = robust.pop().map(|r| r.metrics(stat.stat));
    let front = pareto_designs(
        &robust
            .iter()
            .map(|r| r.metrics(stat.stat.front()))
            .collect::<Vec<_>>(),
    );
    let points = values
        .iter()
        .zip(&robust)
        .zip(front)
        .map(|((&value, r), pareto)| SweepPoint {
            value,
            metrics: r.metrics(stat.stat),
            pareto,
        })
        .collect();
    let band = |s: &crate::model::robust::Stats| [s.p10, s.p90];
    let bands = Bands {
        d: robust.iter().map(|r| band(&r.forward_mm)).collect(),
        k: robust.iter().map(|r| band(&r.curvature_per_m)).collect(),
    };
    Ok((
        points,
        bands,
        current.unwrap_or(DesignMetrics {
            forward_mm: f64::NAN,
            heading_rad: f64::NAN,
            radius_mm: f64::NAN,
            curvature_per_m: f64::NAN,
        }),
    ))
}

/// The P10 and P90 edges of a metric's band over the sweep, as dashed lines.
fn band_series(points: &[SweepPoint], band: &[[f64; 2]], metric: &str, colour: Rgb) -> [Series; 2] {
    [(0, "P10"), (1, "P90")].map(|(i, q)| {
        Series::dashed(
            format!("{metric} {q} as built"),
            colour,
            points
                .iter()
                .zip(band)
                .map(|(pt, b)| [pt.value, b[i]])
                .collect(),
        )
    })
}

pub(super) fn pareto(
    p: &Params,
    spec: &SweepSpec,
    stat: StatSpec,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    let values = spec.values();
    let (points, bands, current) = if stat.stat.sampled() {
        let (points, bands, current) = as_built(p, spec, &values, stat, cancel, memo)?;
        (points, Some(bands), current)
    } else {
        let points = sweep_resumable(p, &spec.key, &values, &|| {}, cancel, memo)?;
        (points, None, Robot::new(p).metrics()?)
    };
    if cancel() {
        return Err(FigureError::Cancelled);
    }
    let here = p.value_of(&spec.key).unwrap_or(f64::NAN);
    let sym = ParamSpec::find(&spec.key).map_or(spec.key.as_str(), |s| s.symbol);
    let which = if stat.stat.sampled() {
        format!(", {} ({} samples)", stat.stat.label(), stat.samples)
    } else {
        String::new()
    };
    let mut front = Panel::new(
        format!("Pareto front over {sym}{which}"),
        d_axis(),
        k_axis(),
    );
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
    let metric = |m: &str| {
        if stat.stat.sampled() {
            format!("{m}, {}", stat.stat.label())
        } else {
            m.to_string()
        }
    };
    vs_d.series.push(Series::line(
        metric("D"),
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
    if let Some(b) = &bands {
        vs_d.series
            .extend(band_series(&points, &b.d, "D", pal::DYNAMIC));
    }
    let mut vs_k = Panel::new(format!("κ over {sym}"), param_axis(&spec.key), k_axis());
    if let Some(b) = &bands {
        vs_k.series
            .extend(band_series(&points, &b.k, "κ", pal::SECOND));
    }
    vs_k.series.push(Series::line(
        metric("κ"),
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
            "{} designs from {sym} = {} to {}{which}: {n_opt} non-dominated; higher {sym} gives {} D and {} κ overall.",
            points.len(),
            spec.range.0,
            spec.range.1,
            trend(|m| m.forward_mm),
            trend(|m| m.curvature_per_m)
        ),
        vec![front, vs_d, vs_k],
    ))
}
