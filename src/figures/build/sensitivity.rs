//! How forward locomotion and turning change with ±10 % of each parameter.

use super::{Cancel, FigureError, Parts};
use crate::figures::palette as pal;
use crate::figures::{Axis, BAR_OFFSET, Corner, Item, Panel, Series};
use crate::model::design::MetricsMemo;
use crate::model::params::{PARAMS, ParamSpec, Params};

/// Relative change of D and κ, %, for −10 % and +10 % of every real parameter.
pub(super) fn sensitivity(
    p: &Params,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    // Memo indices: 0 the design itself, 1 + 2j + i parameter j at −10 % (i = 0) or +10 %.
    let real = |s: &&ParamSpec| matches!(s.field, crate::model::params::Field::Real { .. });
    memo.expect(1 + 2 * PARAMS.iter().filter(real).count());
    let base = memo.metrics(0, p)?;
    struct Row {
        label: String,
        d: [f64; 2],
        k: [f64; 2],
    }
    let mut rows = Vec::new();
    let mut skipped = Vec::new();
    for (j, spec) in PARAMS.iter().enumerate() {
        if !matches!(spec.field, crate::model::params::Field::Real { .. }) {
            continue;
        }
        if cancel() {
            return Err(FigureError::Cancelled);
        }
        let Some(v) = spec.get(p) else { continue };
        let name = spec.name();
        let mut d = [f64::NAN; 2];
        let mut k = [f64::NAN; 2];
        for (i, f) in [0.9, 1.1].into_iter().enumerate() {
            // A value outside the allowed range (or a zero, which ±10 % leaves unchanged) is
            // not a design: that side of the bar is left out and named in the caption.
            let Ok(q) = p.with_value(&name, v * f) else {
                skipped.push(format!(
                    "{} {}",
                    spec.symbol,
                    if f < 1.0 { "−10 %" } else { "+10 %" }
                ));
                continue;
            };
            if v == 0.0 {
                continue;
            }
            let m = memo.metrics(1 + 2 * j + i, &q)?;
            let rel = |a: f64, b: f64| {
                if b != 0.0 {
                    100.0 * (a - b) / b.abs()
                } else {
                    f64::NAN
                }
            };
            d[i] = rel(m.forward_mm, base.forward_mm);
            k[i] = rel(m.curvature_per_m, base.curvature_per_m);
        }
        rows.push(Row {
            label: spec.label(),
            d,
            k,
        });
    }
    let tornado = |title: &str, what: fn(&Row) -> [f64; 2], axis: Axis| {
        let mut order: Vec<&Row> = rows.iter().collect();
        let size = |r: &Row| {
            what(r)
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        // Largest effect on top (the last row is drawn highest).
        order.sort_by(|a, b| size(a).total_cmp(&size(b)));
        let mut panel = Panel::new(title, axis, Axis::new("parameter", "parameter"));
        panel.categories = order.iter().map(|r| r.label.clone()).collect();
        panel.legend = Corner::LowerRight;
        for (i, (name, colour)) in [("−10 %", pal::DYNAMIC), ("+10 %", pal::RIGHT)]
            .into_iter()
            .enumerate()
        {
            let dy = if i == 0 { -BAR_OFFSET } else { BAR_OFFSET };
            panel.series.push(Series {
                name: format!("parameter {name}"),
                colour,
                item: Item::HBars {
                    bars: order
                        .iter()
                        .enumerate()
                        .filter(|(_, r)| what(r)[i].is_finite())
                        .map(|(row, r)| [what(r)[i], row as f64 + dy])
                        .collect(),
                },
            });
        }
        panel
    };
    let d = tornado("D", |r| r.d, Axis::new("change of D (%)", "d_change_pct"));
    let k = tornado(
        "κ",
        |r| r.k,
        Axis::new("change of κ (%)", "kappa_change_pct"),
    );
    let top = rows
        .iter()
        .max_by(|a, b| {
            let s = |r: &Row| {
                r.d.iter()
                    .filter(|v| v.is_finite())
                    .fold(0.0f64, |m, v| m.max(v.abs()))
            };
            s(a).total_cmp(&s(b))
        })
        .map_or(String::new(), |r| r.label.clone());
    let mut caption = format!(
        "Relative change of D = {:.2} mm and κ = {:.2} 1/m for ±10 % of each parameter; D depends most on {top}.",
        base.forward_mm, base.curvature_per_m
    );
    if !skipped.is_empty() {
        caption.push_str(&format!(
            " Outside the allowed range, left out: {}.",
            skipped.join(", ")
        ));
    }
    Ok((
        "Sensitivity of forward locomotion and turning".into(),
        caption,
        vec![d, k],
    ))
}
