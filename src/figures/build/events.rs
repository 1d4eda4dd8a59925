//! Where D and κ jump along a sweep of one parameter, and which event of the tower runs or of
//! the vector loop changes there (docs/model.md §7, "Where the metrics jump").

use super::common::{d_axis, k_axis, param_axis};
use super::{Cancel, FigureError, MAX_DESIGNS, Parts, SweepSpec};
use crate::figures::palette as pal;
use crate::figures::{Axis, Corner, Item, Mark, MarkKind, Panel, Pick, Rgb, Series, Shape};
use crate::model::design::MetricsMemo;
use crate::model::events::{EventKind, Jump, Metric, find_jumps};
use crate::model::params::{Field, PARAMS, ParamSpec, Params, fmt_num};
use crate::model::robot::{DesignMetrics, Robot};
use rayon::prelude::*;

/// The values of the sweep: `steps` from one end of the range to the other, evenly spaced on
/// a logarithmic scale for a parameter explored over decades (so that each decade is resolved
/// alike), else linearly.
pub fn event_values(spec: &SweepSpec) -> Vec<f64> {
    let (a, b) = spec.range;
    let n = spec.steps;
    if log_scale(spec) {
        (0..n)
            .map(|i| a * (b / a).powf(i as f64 / (n.max(2) - 1) as f64))
            .collect()
    } else {
        crate::model::design::sweep_values(a, b, n)
    }
}

/// Whether the sweep is spaced (and drawn) on a logarithmic scale.
fn log_scale(spec: &SweepSpec) -> bool {
    let (a, b) = spec.range;
    ParamSpec::find(&spec.key)
        .and_then(ParamSpec::explore)
        .is_some_and(|e| e.log)
        && a > 0.0
        && b > a
}

/// The colour and legend name of the jumps labelled by an event kind (none: no event differs).
fn look(kind: Option<EventKind>) -> (Rgb, &'static str) {
    match kind {
        Some(EventKind::Loop) => (pal::RIGHT, "jump: the loop closes or not"),
        Some(EventKind::LoopBranch) => (pal::SECOND, "jump: the loop changes root or nearest pose"),
        Some(EventKind::Stall) => (pal::LEFT, "jump: stall at the servo stop"),
        Some(EventKind::ActiveSnap) => (pal::SNAP, "jump: a cell snaps within its step"),
        Some(EventKind::Snap) => (pal::SNAP, "jump: snap completed before the hand-over"),
        Some(EventKind::Momentum) => (pal::KINEMATIC, "jump: momentum at a hand-over"),
        Some(EventKind::ActiveCell) => (pal::KINEMATIC, "jump: another cell active"),
        Some(EventKind::Fold) => (pal::EXTREMUM, "jump: a fold of the twist"),
        Some(EventKind::Deployed) => (pal::EXTREMUM, "jump: full deployment"),
        Some(EventKind::Slips) => (pal::EXTREMUM, "jump: the plate slips"),
        None => (pal::MEASURED, "jump: no event changes"),
    }
}

/// Checks the sweep: a real parameter, a range it allows, 2 to [`MAX_DESIGNS`] steps.
fn check(p: &Params, spec: &SweepSpec) -> Result<(), FigureError> {
    if !ParamSpec::find(&spec.key).is_some_and(|s| matches!(s.field, Field::Real { .. })) {
        let real: Vec<String> = PARAMS
            .iter()
            .filter(|s| matches!(s.field, Field::Real { .. }))
            .map(ParamSpec::name)
            .collect();
        return Err(FigureError::input(
            "key",
            format!(
                "{:?} is not a real parameter; allowed: {}",
                spec.key,
                real.join(", ")
            ),
        ));
    }
    let (a, b) = spec.range;
    if !(a.is_finite() && b.is_finite()) || a >= b {
        return Err(FigureError::input(
            "range",
            format!("{a}:{b} is not a range: give A:B with finite A < B"),
        ));
    }
    p.with_value(&spec.key, a)?;
    p.with_value(&spec.key, b)?;
    if spec.steps < 2 || spec.steps > MAX_DESIGNS {
        return Err(FigureError::input(
            "steps",
            format!("{}: allowed 2..={MAX_DESIGNS} designs", spec.steps),
        ));
    }
    Ok(())
}

pub(super) fn events(
    p: &Params,
    spec: &SweepSpec,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    check(p, spec)?;
    let values = event_values(spec);
    let designs: Vec<Params> = values
        .iter()
        .map(|&v| p.with_value(&spec.key, v))
        .collect::<Result<_, _>>()?;
    memo.expect(designs.len());
    let metrics: Vec<Option<DesignMetrics>> = designs
        .par_iter()
        .enumerate()
        .map(|(i, q)| {
            if cancel() {
                return Err(FigureError::Cancelled);
            }
            // A design whose run fails has no point (a gap in the lines), not an error.
            Ok(memo.metrics(i, q).ok())
        })
        .collect::<Result<_, _>>()?;
    let jumps =
        find_jumps(p, &spec.key, &values, &metrics, cancel).ok_or(FigureError::Cancelled)?;
    let current = Robot::new(p).metrics()?;
    let log = log_scale(spec);
    let x_of = |v: f64| if log { v.log10() } else { v };
    let spec_sym = ParamSpec::find(&spec.key).map_or(spec.key.as_str(), |s| s.symbol);
    let x_axis = || {
        let a = param_axis(&spec.key);
        if log {
            Axis::new(format!("log₁₀ of {}", a.label), format!("log10_{}", a.key))
        } else {
            a
        }
    };
    let here = p.value_of(&spec.key).unwrap_or(f64::NAN);
    let panel = |metric: Metric, axis: Axis, colour: Rgb| {
        let mut panel = Panel::new(
            format!("{} over {spec_sym}", metric.symbol()),
            x_axis(),
            axis,
        )
        .legend(Corner::UpperRight);
        let pts: Vec<[f64; 2]> = values
            .iter()
            .zip(&metrics)
            .filter_map(|(&v, m)| m.as_ref().map(|m| [x_of(v), metric.of(m)]))
            .collect();
        panel
            .series
            .push(Series::line(metric.symbol(), colour, pts.clone()));
        let mine: Vec<&Jump> = jumps.iter().filter(|j| j.metric == metric).collect();
        let steep: Vec<[f64; 2]> = mine
            .iter()
            .filter(|j| !j.discontinuous)
            .map(|j| [x_of(j.at()), 0.5 * (j.value_below + j.value_above)])
            .collect();
        if !steep.is_empty() {
            panel.series.push(Series::points(
                "steep stretch (continuous)",
                pal::DOMINATED,
                Shape::Diamond,
                steep,
            ));
        }
        let mut kinds: Vec<Option<EventKind>> = mine
            .iter()
            .filter(|j| j.discontinuous)
            .map(|j| j.leading().map(|c| c.kind))
            .collect();
        kinds.sort();
        kinds.dedup();
        for kind in kinds {
            let (c, name) = look(kind);
            let at: Vec<[f64; 2]> = mine
                .iter()
                .filter(|j| j.discontinuous && j.leading().map(|c| c.kind) == kind)
                .flat_map(|j| {
                    let x = x_of(j.at());
                    [[x, j.value_below], [x, j.value_above]]
                })
                .collect();
            panel
                .series
                .push(Series::points(name, c, Shape::Triangle, at));
        }
        for j in mine.iter().filter(|j| j.discontinuous) {
            panel.marks.push(Mark::vline(
                MarkKind::Jump,
                "jump (discontinuity)",
                x_of(j.at()),
            ));
        }
        panel.marks.push(Mark::point(
            MarkKind::Current,
            "this design",
            x_of(here),
            metric.of(&current),
        ));
        panel.pick = Some(Pick::Sweep {
            key: spec.key.clone(),
            values: values
                .iter()
                .zip(&metrics)
                .filter(|(_, m)| m.is_some())
                .map(|(&v, _)| v)
                .collect(),
            points: pts,
        });
        panel
    };
    let d = panel(Metric::Forward, d_axis(), pal::DYNAMIC);
    let k = panel(Metric::Curvature, k_axis(), pal::SECOND);
    let mut panels = vec![d, k];
    for (metric, axis) in [
        (
            Metric::Forward,
            Axis::new("jump of D (mm / cycle)", "d_jump_mm"),
        ),
        (
            Metric::Curvature,
            Axis::new("jump of κ (1/m)", "kappa_jump_per_m"),
        ),
    ] {
        if let Some(bars) = jump_bars(&jumps, metric, axis, spec_sym) {
            panels.push(bars);
        }
    }
    let count = |m: Metric| {
        jumps
            .iter()
            .filter(|j| j.metric == m && j.discontinuous)
            .count()
    };
    let steep = jumps.iter().filter(|j| !j.discontinuous).count();
    let unit = ParamSpec::find(&spec.key).map_or("", |s| s.unit);
    let largest = jumps
        .iter()
        .filter(|j| j.discontinuous)
        .max_by(|a, b| a.size().abs().total_cmp(&b.size().abs()))
        .map_or(String::new(), |j| {
            format!(
                " Largest: {} {:+.2} {} at {spec_sym} = {} {unit} ({}).",
                j.metric.symbol(),
                j.size(),
                j.metric.unit(),
                place(j.at()),
                j.leading().map_or_else(
                    || "no event changes".to_string(),
                    |c| format!("{}: below, {}; above, {}", c.place(), c.below, c.above)
                )
            )
        });
    let spacing = if log { "log-spaced" } else { "evenly spaced" };
    Ok((
        format!(
            "Where forward locomotion and turning jump over {}",
            param_axis(&spec.key).label
        ),
        format!(
            "{} designs {spacing} from {spec_sym} = {} to {} {unit}: {} jumps of D and {} of κ \
             (bracketed to 1e-7 relative, marked and labelled by the event that differs across \
             them), {steep} steep but continuous stretches.{largest}",
            values.len(),
            fmt_num(spec.range.0),
            fmt_num(spec.range.1),
            count(Metric::Forward),
            count(Metric::Curvature),
        ),
        panels,
    ))
}

/// Most jumps a bar chart lists (the largest).
const MAX_BARS: usize = 16;

/// The jumps of one metric as bars, largest on top, each row named by where it is and the
/// event that differs there (none where the metric has no jump).
fn jump_bars(jumps: &[Jump], metric: Metric, axis: Axis, sym: &str) -> Option<Panel> {
    let mut mine: Vec<&Jump> = jumps
        .iter()
        .filter(|j| j.metric == metric && j.discontinuous)
        .collect();
    if mine.is_empty() {
        return None;
    }
    mine.sort_by(|a, b| b.size().abs().total_cmp(&a.size().abs()));
    mine.truncate(MAX_BARS);
    // The largest on top: the last row is drawn highest.
    mine.reverse();
    let mut panel = Panel::new(
        format!("jumps of {}", metric.symbol()),
        axis,
        Axis::new("where, and the event that differs", "jump"),
    )
    .legend(Corner::LowerRight);
    panel.categories = mine.iter().map(|j| jump_label(j, sym)).collect();
    let mut kinds: Vec<Option<EventKind>> =
        mine.iter().map(|j| j.leading().map(|c| c.kind)).collect();
    kinds.sort();
    kinds.dedup();
    for kind in kinds {
        let (colour, name) = look(kind);
        panel.series.push(Series {
            name: name.to_string(),
            colour,
            item: Item::HBars {
                bars: mine
                    .iter()
                    .enumerate()
                    .filter(|(_, j)| j.leading().map(|c| c.kind) == kind)
                    .map(|(row, j)| [j.size(), row as f64])
                    .collect(),
            },
        });
    }
    Some(panel)
}

/// A jump's row: where it is and the event that differs there, e.g. "k_t = 13.74036: loop
/// (loop 4)".
fn jump_label(j: &Jump, sym: &str) -> String {
    let what = j
        .leading()
        .map_or_else(|| "no event changes".to_string(), |c| c.short());
    format!("{sym} = {}: {what}", place(j.at()))
}

/// A jump's place to 8 significant digits (its bracket is 1e-7 wide).
fn place(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return fmt_num(v);
    }
    let decimals = (7 - v.abs().log10().floor() as i64).clamp(0, 12) as usize;
    format!("{v:.decimals$}")
}
