//! The figures of one cell and one tower: the free-twist force and energy, one cell's
//! expansion with and without the bellows and friction, and the kinematic cell heights.

use super::common::{deg, hand_overs, sample, servo_axis};
use super::{FigureError, Parts};
use crate::figures::palette as pal;
use crate::figures::{Axis, Corner, Mark, MarkKind, Panel, Series};
use crate::model::drive::{free_twist_curve, free_twist_summary};
use crate::model::params::Params;
use crate::model::robot::Robot;

/// Points of the free-twist curve between the stable states.
const CURVE_SAMPLES: usize = 400;

pub(super) fn free_twist(robot: &Robot) -> Parts {
    let c = robot.tower.cell();
    let curve = free_twist_curve(c, CURVE_SAMPLES);
    let sum = free_twist_summary(c);
    let s = |h: f64| h - c.h1_mm;
    let s_axis = || Axis::new("extension s = H − H1 (mm)", "extension_mm");
    let mut force = Panel::new(
        "free-twist force",
        s_axis(),
        Axis::new("F_zt = dE/dH (N), > 0 resists extension", "force_n"),
    )
    .legend(Corner::LowerLeft);
    force.series.push(Series::line(
        "F_zt",
        pal::DYNAMIC,
        curve.iter().map(|p| [s(p.h_mm), p.force_n]).collect(),
    ));
    let stroke = c.stroke_mm();
    force.marks = vec![
        Mark::point(MarkKind::Stable, "folded (stable)", 0.0, 0.0),
        Mark::point(MarkKind::Stable, "deployed (stable)", stroke, 0.0),
        Mark::point(
            MarkKind::Unstable,
            "snap-through (unstable)",
            s(sum.snap_height_mm),
            0.0,
        ),
        Mark::point(
            MarkKind::Extremum,
            "largest resisting force",
            s(sum.peak_h_mm),
            sum.peak_force_n,
        ),
        Mark::point(
            MarkKind::Extremum,
            "largest pulling force",
            s(sum.min_h_mm),
            sum.min_force_n,
        ),
    ];
    let mut energy = Panel::new(
        "truss energy",
        s_axis(),
        Axis::new("E(H, θ_zt) (mJ)", "energy_mj"),
    )
    .legend(Corner::UpperRight);
    energy.series.push(Series::line(
        "E",
        pal::SECOND,
        curve.iter().map(|p| [s(p.h_mm), p.energy_mj]).collect(),
    ));
    let e_end = curve.last().map_or(0.0, |p| p.energy_mj);
    energy.marks = vec![
        Mark::point(MarkKind::Stable, "folded (stable)", 0.0, curve[0].energy_mj),
        Mark::point(MarkKind::Stable, "deployed (stable)", stroke, e_end),
        Mark::point(
            MarkKind::Unstable,
            "energy barrier (unstable)",
            s(sum.snap_height_mm),
            sum.barrier_mj,
        ),
    ];
    (
        "Free-twist force and energy of one Kresling cell".into(),
        format!(
            "Pulled with one end free to rotate: zero force at the stable states s = 0 and s = {stroke:.3} mm and at the snap-through s = {:.3} mm; barrier {:.3} mJ.",
            s(sum.snap_height_mm),
            sum.barrier_mj
        ),
        vec![force, energy],
    )
}

pub(super) fn cell_expansion(p: &Params) -> Result<Parts, FigureError> {
    let dtheta = Robot::new(p).tower.cell().twist_rad();
    let variants = [
        ("origami only", 0.0, 0.0),
        ("+ bellows", p.bellows.stiffness_n_per_m, 0.0),
        ("+ friction", 0.0, p.feet.mu),
        ("all", p.bellows.stiffness_n_per_m, p.feet.mu),
    ];
    let mut panel = Panel::new(
        "one cell, servo from 0 to Δθ",
        servo_axis("servo rotation φ"),
        Axis::new("half-plate expansion y (mm)", "expansion_mm"),
    );
    for (i, (name, kb, mu)) in variants.into_iter().enumerate() {
        let q = p
            .with_value("bellows.stiffness_n_per_m", kb)?
            .with_value("feet.mu", mu)?;
        let robot = Robot::new(&q);
        let rows = sample(&robot, &[(dtheta, dtheta)], 600)?;
        panel.series.push(Series::line(
            name,
            pal::VARIANTS[i],
            rows.iter()
                .map(|r| [deg(r.left.phi_rad), r.left.y_mm])
                .collect(),
        ));
    }
    let robot = Robot::new(p);
    let kin: Vec<[f64; 2]> = (0..=100)
        .map(|i| {
            let phi = dtheta * i as f64 / 100.0;
            [
                deg(phi),
                robot.tower.kinematic_cells(phi).ext_mm.iter().sum(),
            ]
        })
        .collect();
    panel
        .series
        .push(Series::dashed("kinematic", pal::KINEMATIC, kin));
    Ok((
        "Single-cell expansion: origami, bellows and friction".into(),
        format!(
            "One tower turned through one cell's twist Δθ = {:.1}° and held until the plate rests; bellows k_b = {} N/m preloaded {} mm, friction μ = {}.",
            deg(dtheta),
            p.bellows.stiffness_n_per_m,
            p.bellows.preload_mm,
            p.feet.mu
        ),
        vec![panel],
    ))
}

pub(super) fn cell_heights(robot: &Robot) -> Parts {
    let t = &robot.tower;
    let c = t.cell();
    let max = t.max_phi();
    let n = 600;
    let cells: Vec<_> = (0..=n)
        .map(|i| {
            let phi = max * i as f64 / n as f64;
            (deg(phi), t.kinematic_cells(phi))
        })
        .collect();
    let mut panel = Panel::new(
        "kinematic model",
        servo_axis("servo rotation φ"),
        Axis::new("cell height H (mm)", "height_mm"),
    );
    for (k, &cell) in t.order.iter().enumerate() {
        panel.series.push(Series::line(
            format!("cell {} (deploys {})", cell + 1, ordinal(k + 1)),
            pal::cell_colour(k),
            cells
                .iter()
                .map(|(phi, s)| [*phi, c.h1_mm + s.ext_mm[cell]])
                .collect(),
        ));
    }
    panel.marks = hand_overs(robot, max);
    (
        "Kinematic cell heights over the servo rotation".into(),
        format!(
            "Each cell deploys from H1 = {:.2} mm to H2 = {:.2} mm over its Δθ = {:.1}°, one at a time in snap order.",
            c.h1_mm,
            c.h2_mm,
            deg(c.twist_rad())
        ),
        vec![panel],
    )
}

pub(super) fn ordinal(k: usize) -> String {
    match k {
        1 => "1st".into(),
        2 => "2nd".into(),
        3 => "3rd".into(),
        k => format!("{k}th"),
    }
}
