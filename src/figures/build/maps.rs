//! The maps over two variables: the heading over both servo angles, and forward locomotion
//! and turning over two parameters.

use super::common::{d_axis, deg, designs_as_built, k_axis, param_axis, servo_axis};
use super::{Cancel, FigureError, FigureInputs, MapSpec, Parts};
use crate::figures::palette as pal;
use crate::figures::{Axis, Heatmap, Item, Mark, MarkKind, Panel, Pick, Scale, Series, Shape};
use crate::model::design::{
    DesignMap, MetricsMemo, design_map_resumable, pareto_designs, sweep_values, turning_map,
};
use crate::model::params::Params;
use crate::model::robot::DesignMetrics;
use crate::model::robot::{GAIT_STEPS, Gait, Robot};
use crate::model::robust::{RobustError, Stat, StatSpec, TurningBuilt, turning_as_built};

pub(super) fn turning(
    robot: &Robot,
    inp: &FigureInputs,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    let n = inp.turning_steps;
    if !(2..=256).contains(&n) {
        return Err(FigureError::input(
            "turning_steps",
            format!("{n}: allowed 2..=256"),
        ));
    }
    let max = robot.tower.max_phi();
    let angles = sweep_values(0.0, max, n);
    let stat = inp.stat;
    // The heading panel's values, axis, scale and range, the residual panel's values and
    // title, and what the caption says of them.
    let (psi, value, scale, range, residual, residual_title, said) = if stat.stat.sampled() {
        let built = as_built_turning(inp, &angles, stat, cancel, memo)?;
        let psi: Vec<f64> = (0..n * n).map(|k| built.value(k, stat.stat)).collect();
        let top = psi.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-9);
        let (value, scale, range) = match stat.stat {
            Stat::PStall => (
                Axis::new("probability of a stall (0–1)", "p_stall"),
                Scale::Sequential,
                (0.0, 1.0),
            ),
            Stat::Sd => (
                Axis::new("σ of heading ψ as built (°)", "heading_sd_deg"),
                Scale::Sequential,
                (0.0, top),
            ),
            s => (
                Axis::new(
                    format!("heading ψ, {} (°), left turn > 0", s.label()),
                    "heading_deg",
                ),
                Scale::Diverging,
                (-top, top),
            ),
        };
        let said = match stat.stat {
            Stat::PStall => format!(
                "the probability that a driven tower stalls (its plate does not move at all) up to {top:.2}"
            ),
            Stat::Sd => format!("σ of ψ up to {top:.2}°"),
            s => format!("|ψ| ({}) up to {top:.1}°", s.label()),
        };
        // Samples left out of a cell: a servo range that ends short of its angle (a built
        // robot whose cells twist less), or a run the model gave up.
        let short = built.failed.iter().filter(|f| f.p > 0.0).count();
        let most = built.failed.iter().map(|f| f.p).fold(0.0, f64::max);
        let said = if short > 0 {
            format!(
                "{said}; at {short} cells some samples cannot be driven there (a servo range that ends short, or a run the model gave up) and are left out, at most {:.0} % of them",
                100.0 * most
            )
        } else {
            said
        };
        (
            psi,
            value,
            scale,
            range,
            built.residual_max_mm,
            format!("loop residual, largest of {} samples", stat.samples),
            said,
        )
    } else {
        let map = turning_map(robot, &angles, cancel)?.ok_or(FigureError::Cancelled)?;
        let psi: Vec<f64> = map.heading_rad.iter().map(|h| deg(*h)).collect();
        let top = psi.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-9);
        (
            psi,
            Axis::new("heading ψ (°), left turn > 0", "heading_deg"),
            Scale::Diverging,
            (-top, top),
            map.residual_mm,
            "loop residual".to_string(),
            format!("|ψ| up to {top:.1}°"),
        )
    };
    let centres: Vec<f64> = angles.iter().map(|a| deg(*a)).collect();
    let worst = residual.iter().fold(0.0f64, |m, v| m.max(*v));
    let panel = |title: &str, values: Vec<f64>, value: Axis, scale, range| {
        let mut p = Panel::new(
            title,
            servo_axis("left servo φL"),
            servo_axis("right servo φR"),
        );
        p.y.key = "servo_r_deg".into();
        p.x.key = "servo_l_deg".into();
        p.equal_aspect = true;
        p.series.push(Series {
            name: value.label.clone(),
            colour: pal::CURRENT,
            item: Item::Heatmap(Heatmap {
                x: centres.clone(),
                y: centres.clone(),
                outlined: vec![false; values.len()],
                values,
                value,
                scale,
                range,
            }),
        });
        for (g, colour) in Gait::ALL.into_iter().zip(pal::GAITS) {
            p.series.push(Series {
                name: format!("{} gait steps", g.name()),
                colour,
                item: Item::Points {
                    points: (0..=GAIT_STEPS)
                        .map(|k| {
                            let (l, r) = g.step_deg(k);
                            [l, r]
                        })
                        .collect(),
                    shape: Shape::Circle,
                    radius: 3.0,
                    filled: true,
                },
            });
        }
        p.marks.push(Mark::point(
            MarkKind::Current,
            "servo angles now",
            inp.phi_l_deg,
            inp.phi_r_deg,
        ));
        p.pick = Some(Pick::Servos);
        p
    };
    let (which, built) = if stat.stat.sampled() {
        (
            format!(", {} ({} samples)", stat.stat.label(), stat.samples),
            format!(
                " Each cell over the same {} samples of the design's tolerances (seed {}).",
                stat.samples, stat.seed
            ),
        )
    } else {
        (String::new(), String::new())
    };
    let title = match stat.stat {
        Stat::PStall => format!("probability of a stall ({} samples)", stat.samples),
        Stat::Sd => format!("heading ψ, σ as built ({} samples)", stat.samples),
        _ => format!("heading ψ{which}"),
    };
    let mut heading = panel(&title, psi, value, scale, range);
    let contour = match inp.turning_radius_mm {
        Some(r) => radius_contour(robot, r, &mut heading, cancel)?,
        None => String::new(),
    };
    let residual = panel(
        &residual_title,
        residual,
        Axis::new("loop residual (mm)", "residual_mm"),
        Scale::Sequential,
        (0.0, worst.max(1e-9)),
    );
    Ok((
        format!("Turning map: heading over both servo angles{which}"),
        format!(
            "Both servos driven from rest to (φL, φR) on a {n} × {n} grid; {said}, loop residual up to {worst:.3} mm (the loop closes where it is 0).{built} Dots: the Table-1 gait steps; cross: the servo angles now.{contour}"
        ),
        vec![heading, residual],
    ))
}

/// Final angles per servo of the crawl-cycle table the radius contour is drawn from.
pub const CONTOUR_GRID: usize = 24;

/// Draws on `panel` where crawl cycles (staged primitives, docs/model.md §14, on a
/// `CONTOUR_GRID`² table of final angles) turn with radius `r_mm` (positive left, negative
/// right), as small dots along the level line of the signed curvature, and marks the cycle
/// `peri inverse --radius-mm` gives (the most travel). Returns what the caption says of it.
fn radius_contour(
    robot: &Robot,
    r_mm: f64,
    panel: &mut Panel,
    cancel: Cancel,
) -> Result<String, FigureError> {
    use crate::model::plan::{Schedule, Want, inverse};
    if !(r_mm.is_finite() && r_mm.abs() >= 1.0 && r_mm.abs() <= 1e6) {
        return Err(FigureError::input(
            "turning_radius_mm",
            format!("{r_mm}: allowed 1..=1e6 mm either way (negative: a right turn)"),
        ));
    }
    let n = CONTOUR_GRID;
    let table = robot
        .primitive_table(n, Schedule::Staged, &|| cancel())
        .map_err(|e| FigureError::input("turning_radius_mm", e.to_string()))?
        .ok_or(FigureError::Cancelled)?;
    let max = deg(robot.tower.max_phi());
    let at = |i: usize| max * (i + 1) as f64 / n as f64;
    // Signed curvature minus the one wanted: zero on the contour.
    let want = 1.0 / r_mm;
    let g: Vec<f64> = table
        .iter()
        .map(|p| {
            let r = p.radius_mm();
            let k = if r.is_finite() && r > 0.0 {
                p.heading_rad().signum() / r
            } else {
                0.0
            };
            k - want
        })
        .collect();
    // Marching squares: each cell edge whose ends differ in sign is crossed once (linearly);
    // a cell crossed twice gets its segment, dotted.
    let mut dots = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let corner = |di: usize, dj: usize| {
                let k = (j + dj) * n + i + di;
                ([at(i + di), at(j + dj)], g[k])
            };
            let c = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
            let mut hits = Vec::new();
            for e in 0..4 {
                let ((pa, ga), (pb, gb)) = (c[e], c[(e + 1) % 4]);
                if ga.is_finite() && gb.is_finite() && (ga < 0.0) != (gb < 0.0) {
                    let t = ga / (ga - gb);
                    hits.push([pa[0] + t * (pb[0] - pa[0]), pa[1] + t * (pb[1] - pa[1])]);
                }
            }
            for pair in hits.chunks_exact(2) {
                for s in 0..=4 {
                    let t = s as f64 / 4.0;
                    dots.push([
                        pair[0][0] + t * (pair[1][0] - pair[0][0]),
                        pair[0][1] + t * (pair[1][1] - pair[0][1]),
                    ]);
                }
            }
        }
    }
    let side = if r_mm > 0.0 { "left" } else { "right" };
    let name = format!("cycles of radius {:.0} mm ({side})", r_mm.abs());
    panel.series.push(Series {
        name: name.clone(),
        colour: pal::CURRENT,
        item: Item::Points {
            points: dots,
            shape: Shape::Circle,
            radius: 1.2,
            filled: true,
        },
    });
    let best = inverse(
        robot,
        &table,
        n,
        Want::Radius {
            mm: r_mm.abs(),
            left: r_mm > 0.0,
        },
    )
    .map_err(|e| FigureError::input("turning_radius_mm", e.to_string()))?;
    Ok(match best {
        Some(p) => {
            panel.marks.push(Mark::point(
                MarkKind::Stable,
                format!(
                    "radius {:.0} mm, most travel: φL {:.1}°, φR {:.1}° ({:.1} mm per cycle)",
                    r_mm.abs(),
                    p.phi_deg[0],
                    p.phi_deg[1],
                    p.travel_mm()
                ),
                p.phi_deg[0],
                p.phi_deg[1],
            ));
            format!(
                " Small dots: the final angles of crawl cycles (staged, {n} × {n} table) that turn {side} with radius {:.0} mm; filled circle: the one that travels furthest, φL {:.1}°, φR {:.1}°, {:.2} mm per cycle (peri inverse --radius-mm); click near it to load those angles.",
                r_mm.abs(),
                p.phi_deg[0],
                p.phi_deg[1],
                p.travel_mm()
            )
        }
        None => format!(
            " No crawl cycle of this design turns {side} with radius {:.0} mm.",
            r_mm.abs()
        ),
    })
}

/// The turning map of the design as built under `stat`, its progress counted in samples.
fn as_built_turning(
    inp: &FigureInputs,
    angles: &[f64],
    stat: StatSpec,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<TurningBuilt, FigureError> {
    memo.expect_of(stat.samples, "samples");
    turning_as_built(
        &inp.params,
        angles,
        stat.samples,
        stat.seed,
        &memo.turning,
        &|| memo.tick(),
        cancel,
    )
    .map_err(|e| match e {
        RobustError::Cancelled => FigureError::Cancelled,
        RobustError::Param(pe) => pe.into(),
    })
}

pub(super) fn design(
    p: &Params,
    spec: &MapSpec,
    stat: StatSpec,
    cancel: Cancel,
    memo: &MetricsMemo,
) -> Result<Parts, FigureError> {
    spec.check(p)?;
    let (xs, ys) = (spec.xs(), spec.ys());
    let map = if stat.stat.sampled() {
        // Each design as built: the statistic of its samples, the front non-dominated in it.
        let designs: Vec<Params> = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
            .map(|(x, y)| p.with_value(&spec.x_key, x)?.with_value(&spec.y_key, y))
            .collect::<Result<_, _>>()
            .map_err(|e| FigureError::input(&spec.x_key, e.to_string()))?;
        let robust = designs_as_built(&designs, stat, &spec.x_key, memo, cancel)?;
        let metrics: Vec<DesignMetrics> = robust.iter().map(|r| r.metrics(stat.stat)).collect();
        let front: Vec<DesignMetrics> = robust
            .iter()
            .map(|r| r.metrics(stat.stat.front()))
            .collect();
        DesignMap {
            x_key: spec.x_key.clone(),
            y_key: spec.y_key.clone(),
            xs: xs.clone(),
            ys: ys.clone(),
            pareto: pareto_designs(&front),
            metrics,
        }
    } else {
        design_map_resumable(
            p,
            (&spec.x_key, &xs),
            (&spec.y_key, &ys),
            &|| {},
            cancel,
            memo,
        )?
    };
    let which = if stat.stat.sampled() {
        format!(", {} ({} samples)", stat.stat.label(), stat.samples)
    } else {
        String::new()
    };
    let here = [
        p.value_of(&spec.x_key).unwrap_or(f64::NAN),
        p.value_of(&spec.y_key).unwrap_or(f64::NAN),
    ];
    let panel = |title: &str, values: Vec<f64>, value: Axis| {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let range = if lo < hi {
            (lo, hi)
        } else {
            (lo - 0.5, lo + 0.5)
        };
        let mut panel = Panel::new(title, param_axis(&spec.x_key), param_axis(&spec.y_key));
        panel.series.push(Series {
            name: value.label.clone(),
            colour: pal::CURRENT,
            item: Item::Heatmap(Heatmap {
                x: xs.clone(),
                y: ys.clone(),
                values,
                value,
                scale: Scale::Sequential,
                range,
                outlined: map.pareto.clone(),
            }),
        });
        panel.marks.push(Mark::point(
            MarkKind::Current,
            "this design",
            here[0],
            here[1],
        ));
        panel.pick = Some(Pick::Design {
            x_key: spec.x_key.clone(),
            y_key: spec.y_key.clone(),
        });
        panel
    };
    let d = panel(
        &format!("forward locomotion D{which}"),
        map.metrics.iter().map(|m| m.forward_mm).collect(),
        d_axis(),
    );
    let k = panel(
        &format!("turning curvature κ{which}"),
        map.metrics.iter().map(|m| m.curvature_per_m).collect(),
        k_axis(),
    );
    let n_opt = map.pareto.iter().filter(|b| **b).count();
    Ok((
        "Design map: forward locomotion and turning over two parameters".into(),
        format!(
            "{} × {} designs; outlined: the {n_opt} Pareto-optimal ones (no other design has both more D and more κ); cross: this design.",
            xs.len(),
            ys.len()
        ),
        vec![d, k],
    ))
}
