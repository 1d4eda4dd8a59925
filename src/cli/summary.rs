//! `peri` with no subcommand: a readable overview of the current design.

use super::{CliError, CliResult};
use crate::model::drive::free_twist_summary;
use crate::model::params::Params;
use crate::model::robot::{Gait, Robot};
use std::io::Write;

pub fn run(p: &Params, out: &mut impl Write) -> CliResult {
    let robot = Robot::new(p);
    let c = robot.tower.cell();
    let s = free_twist_summary(c);
    let fwd = robot.gait(Gait::Forward)?;
    let left = robot.gait(Gait::Left)?;
    let m = robot.metrics()?;
    let io = |e: std::io::Error| CliError::Failure(format!("cannot write output: {e}"));
    let mut w = |line: String| writeln!(out, "{line}").map_err(io);
    w("Peri Studio — model of the Peri origami crawling robot".into())?;
    w(String::new())?;
    w(format!(
        "Kresling cell: n = {}, R = {} mm, H1 = {} mm → H2 = {:.3} mm, stroke {:.3} mm, twist {:.1}°",
        c.sides,
        c.radius_mm,
        c.h1_mm,
        c.h2_mm,
        c.stroke_mm(),
        c.twist_rad().to_degrees()
    ))?;
    w(format!(
        "Free-twist curve: peak {:.3} N, snap at s = {:.3} mm, minimum {:.3} N, barrier {:.3} mJ",
        s.peak_force_n,
        s.snap_height_mm - c.h1_mm,
        s.min_force_n,
        s.barrier_mj
    ))?;
    w(String::new())?;
    w("Forward gait (Table 1, stop-and-stare), forward expansion of the front plate:".into())?;
    w("  step   φL°   φR°   dynamic mm   kinematic mm   dyn/kin".into())?;
    for (k, pp) in fwd.iter().enumerate().skip(1) {
        let (l, r) = Gait::Forward.step_deg(k);
        w(format!(
            "  {k:>4} {l:>5.0} {r:>5.0} {:>12.3} {:>14.3} {:>8.0} %",
            pp.dynamic.y_mm,
            pp.kinematic.y_mm,
            100.0 * pp.dynamic.y_mm / pp.kinematic.y_mm
        ))?;
    }
    let l4 = left[4].dynamic;
    w(format!(
        "Left gait, step 4: x = {:.3} mm, y = {:.3} mm, heading {:.2}° (kinematic {:.2}°)",
        l4.x_mm,
        l4.y_mm,
        l4.heading_rad.to_degrees(),
        left[4].kinematic.heading_rad.to_degrees()
    ))?;
    let radius = if m.radius_mm.is_finite() {
        format!("{:.1} mm", m.radius_mm)
    } else {
        "∞ (no turn)".to_string()
    };
    w(format!(
        "Design metrics: forward locomotion D = {:.3} mm/cycle, turning radius ρ = {radius}, curvature κ = {:.2} 1/m",
        m.forward_mm, m.curvature_per_m
    ))?;
    w(String::new())?;
    w("More: peri --help (cell, pose, gait, trace, loop, sweep, map, figures, validate, fit, export, report).".into())
}
