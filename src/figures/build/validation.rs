//! The models against each other and against measured positions: the validation figure and
//! the fit residuals.

use super::{FigureError, Parts};
use crate::figures::palette as pal;
use crate::figures::{Axis, Corner, Heatmap, Item, Mark, MarkKind, Panel, Scale, Series, Shape};
use crate::model::fit::Landscape;
use crate::model::params::ParamSpec;
use crate::model::robot::{Gait, Robot, RobotPose};
use crate::model::tower::TowerError;
use crate::model::validate::{Measurement, compare};

pub(super) fn validation(
    robot: &Robot,
    measured: Option<&[Measurement]>,
) -> Result<Parts, FigureError> {
    let step_axis = || Axis::new("gait step", "step");
    let mut exp = Panel::new(
        "forward expansion per step",
        step_axis(),
        Axis::new("y (mm)", "y_mm"),
    );
    let mut err = Panel::new(
        "error per step",
        step_axis(),
        Axis::new("error (% of Y_max)", "error_pct"),
    );
    let tables: Vec<_> = Gait::ALL
        .into_iter()
        .map(|g| Ok((g, robot.gait(g)?)))
        .collect::<Result<_, TowerError>>()?;
    for ((g, table), colour) in tables.iter().zip(pal::GAITS) {
        let pts = |f: &dyn Fn(usize) -> f64| (0..table.len()).map(|k| [k as f64, f(k)]).collect();
        exp.series.push(Series::line(
            format!("{}, dynamic", g.name()),
            colour,
            pts(&|k| table[k].dynamic.y_mm),
        ));
        exp.series.push(Series::dashed(
            format!("{}, kinematic", g.name()),
            colour,
            pts(&|k| table[k].kinematic.y_mm),
        ));
    }
    let caption = match measured {
        Some(m) => {
            let errors = compare(robot, m).map_err(|e| FigureError::Input {
                message: format!("measurements: {e}"),
                fields: vec!["measurements".into()],
            })?;
            for (g, colour) in Gait::ALL.into_iter().zip(pal::GAITS) {
                let of_gait: Vec<_> = m
                    .iter()
                    .zip(&errors)
                    .filter(|(mm, _)| mm.gait == g)
                    .collect();
                if of_gait.is_empty() {
                    continue;
                }
                exp.series.push(Series::points(
                    format!("{}, measured", g.name()),
                    colour,
                    Shape::Diamond,
                    of_gait
                        .iter()
                        .map(|(mm, _)| [mm.step as f64, mm.y_mm])
                        .collect(),
                ));
                // Errors at the measured steps only: markers (a gait measured at one step has
                // no line to draw).
                err.series.push(Series::points(
                    format!("{}, dynamic", g.name()),
                    colour,
                    Shape::Circle,
                    of_gait
                        .iter()
                        .map(|(mm, e)| [mm.step as f64, e.dyn_error_pct])
                        .collect(),
                ));
                err.series.push(Series::points(
                    format!("{}, kinematic", g.name()),
                    colour,
                    Shape::Square,
                    of_gait
                        .iter()
                        .map(|(mm, e)| [mm.step as f64, e.kin_error_pct])
                        .collect(),
                ));
            }
            let worst = |f: fn(&crate::model::validate::StepError) -> f64| {
                errors.iter().map(f).fold(0.0, f64::max)
            };
            format!(
                "Model against {} measured positions: error |P_model − P_measured| / Y_max up to {:.1} % (dynamic) and {:.1} % (kinematic).",
                m.len(),
                worst(|e| e.dyn_error_pct),
                worst(|e| e.kin_error_pct)
            )
        }
        None => {
            // Without measurements: how far the kinematic model is from the dynamic one, on the
            // same scale (% of the largest dynamic forward expansion).
            let y_max = tables
                .iter()
                .flat_map(|(_, t)| t.iter().map(|s| s.dynamic.y_mm))
                .fold(0.0, f64::max)
                .max(1e-12);
            for ((g, table), colour) in tables.iter().zip(pal::GAITS) {
                err.series.push(Series::line(
                    format!("{}, kinematic − dynamic", g.name()),
                    colour,
                    table
                        .iter()
                        .enumerate()
                        .map(|(k, s)| {
                            let d = (s.kinematic.x_mm - s.dynamic.x_mm)
                                .hypot(s.kinematic.y_mm - s.dynamic.y_mm);
                            [k as f64, 100.0 * d / y_max]
                        })
                        .collect(),
                ));
            }
            "No measurements given (peri figures --measurements FILE.csv adds them): the error panel shows the kinematic model's distance from the dynamic one, in % of the largest dynamic expansion.".into()
        }
    };
    Ok((
        "Dynamic and kinematic models per gait step".into(),
        caption,
        vec![exp, err],
    ))
}

/// The dynamic model's front-plate position per gait step against the measured one, and the
/// residual |model − measured| in mm: what `peri fit` minimises (docs/model.md §11).
pub(super) fn fit_residuals(
    robot: &Robot,
    measured: Option<&[Measurement]>,
    landscape: Option<&Landscape>,
) -> Result<Parts, FigureError> {
    let step_axis = || Axis::new("gait step", "step");
    let mut ys = Panel::new(
        "forward position y per step",
        step_axis(),
        Axis::new("y (mm)", "y_mm"),
    );
    let mut xs = Panel::new(
        "lateral position x per step",
        step_axis(),
        Axis::new("x (mm)", "x_mm"),
    );
    let mut res = Panel::new(
        "residual per step",
        step_axis(),
        Axis::new("|model − measured| (mm)", "residual_mm"),
    );
    let tables: Vec<_> = Gait::ALL
        .into_iter()
        .map(|g| Ok((g, robot.gait(g)?)))
        .collect::<Result<_, TowerError>>()?;
    for ((g, table), colour) in tables.iter().zip(pal::GAITS) {
        let line = |f: &dyn Fn(&RobotPose) -> f64| {
            table
                .iter()
                .enumerate()
                .map(|(k, s)| [k as f64, f(&s.dynamic)])
                .collect()
        };
        ys.series.push(Series::line(
            format!("{}, model", g.name()),
            colour,
            line(&|p| p.y_mm),
        ));
        xs.series.push(Series::line(
            format!("{}, model", g.name()),
            colour,
            line(&|p| p.x_mm),
        ));
        let Some(m) = measured else { continue };
        let of_gait: Vec<(&Measurement, RobotPose)> = m
            .iter()
            .filter(|mm| mm.gait == *g)
            .filter_map(|mm| table.get(mm.step).map(|s| (mm, s.dynamic)))
            .collect();
        if of_gait.is_empty() {
            continue;
        }
        let pts = |f: &dyn Fn(&Measurement, &RobotPose) -> f64| {
            of_gait
                .iter()
                .map(|(mm, p)| [mm.step as f64, f(mm, p)])
                .collect()
        };
        let name = format!("{}, measured", g.name());
        ys.series.push(Series::points(
            name.clone(),
            colour,
            Shape::Diamond,
            pts(&|mm, _| mm.y_mm),
        ));
        xs.series.push(Series::points(
            name,
            colour,
            Shape::Diamond,
            pts(&|mm, _| mm.x_mm),
        ));
        res.series.push(Series::points(
            format!("{}, residual", g.name()),
            colour,
            Shape::Circle,
            pts(&|mm, p| (p.x_mm - mm.x_mm).hypot(p.y_mm - mm.y_mm)),
        ));
    }
    let caption = match measured {
        Some(m) => {
            let ssr: f64 = res
                .series
                .iter()
                .flat_map(|s| s.xy().iter().map(|p| p[1] * p[1]))
                .sum();
            format!(
                "The dynamic model against {} measured positions: RMS residual {:.3} mm over their x and y (what peri fit minimises).",
                m.len(),
                (ssr / (2 * m.len()).max(1) as f64).sqrt()
            )
        }
        None => "No measurements given (peri figures --measurements FILE.csv, or a fit in the window, adds them): the dynamic model's positions only.".into(),
    };
    let mut panels = vec![ys, xs];
    if !res.series.is_empty() {
        panels.push(res);
    }
    let mut caption = caption;
    if let Some(l) = landscape {
        panels.push(landscape_panel(l));
        caption.push_str(
            " The last panel: the fit's RMS residual over its two leading free parameters (the \
             others at their fitted values), with the scan's points, the refinements' paths and \
             the result.",
        );
    }
    Ok(("Model against measured positions".into(), caption, panels))
}

/// The objective over a fit's two leading free parameters: a heat map of log₁₀ of the RMS
/// residual, the scan's points, each refinement's path and the result.
pub(super) fn landscape_panel(l: &Landscape) -> Panel {
    let axis = |i: usize| {
        let (symbol, unit) =
            ParamSpec::find(&l.keys[i]).map_or((l.keys[i].as_str(), ""), |s| (s.symbol, s.unit));
        let unit = if unit.is_empty() { "1" } else { unit };
        if l.log[i] {
            Axis::new(
                format!("log₁₀ {symbol} ({symbol} in {unit})"),
                format!("log10_{}", l.keys[i]),
            )
        } else {
            Axis::new(format!("{symbol} ({unit})"), l.keys[i].clone())
        }
    };
    let at = |i: usize, v: f64| if l.log[i] { v.log10() } else { v };
    let xy = |p: &[f64; 2]| [at(0, p[0]), at(1, p[1])];
    let mut panel = Panel::new("RMS residual over the free parameters", axis(0), axis(1));
    let values: Vec<f64> = l
        .rms_mm
        .iter()
        .map(|v| v.map_or(f64::NAN, |v| v.max(1e-6).log10()))
        .collect();
    let finite = values.iter().copied().filter(|v| v.is_finite());
    let lo = finite.clone().fold(f64::INFINITY, f64::min);
    let hi = finite.fold(f64::NEG_INFINITY, f64::max);
    let range = if lo < hi {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    };
    let value = Axis::new("log₁₀ RMS residual (RMS in mm)", "log10_rms_mm");
    panel.series.push(Series {
        name: value.label.clone(),
        colour: pal::CURRENT,
        item: Item::Heatmap(Heatmap {
            x: l.x.iter().map(|&v| at(0, v)).collect(),
            y: l.y.iter().map(|&v| at(1, v)).collect(),
            outlined: vec![false; values.len()],
            values,
            value,
            scale: Scale::Sequential,
            range: if range.0.is_finite() {
                range
            } else {
                (0.0, 1.0)
            },
        }),
    });
    panel.series.push(Series {
        name: "scan points".into(),
        colour: pal::DOMINATED,
        item: Item::Points {
            points: l.scan.iter().map(xy).collect(),
            shape: Shape::Circle,
            radius: 1.2,
            filled: true,
        },
    });
    for (k, path) in l.paths.iter().enumerate() {
        let colour = pal::VARIANTS[(k + 1) % pal::VARIANTS.len()];
        let mut s = Series::line(
            format!("refinement {}", k + 1),
            colour,
            path.iter().map(xy).collect(),
        );
        if let Item::Line { width, .. } = &mut s.item {
            *width = 1.5;
        }
        panel.series.push(s);
    }
    let r = xy(&l.result);
    panel
        .marks
        .push(Mark::point(MarkKind::Current, "fitted", r[0], r[1]));
    panel.legend = Corner::UpperRight;
    panel
}
