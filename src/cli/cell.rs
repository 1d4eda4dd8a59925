//! `peri cell`: the Kresling cell's derived numbers and free-twist curve.

use super::output::{object, r6, rows};
use super::{CliError, CliResult, Format};
use crate::model::drive::{free_twist_curve, free_twist_summary};
use crate::model::params::Params;
use crate::model::robot::Robot;
use serde::Serialize;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Add the free-twist force curve (rows s_mm, force_n, twist_deg, energy_mj).
    #[arg(long)]
    pub curve: bool,
    /// Number of intervals of the curve between the stable states.
    #[arg(long, default_value_t = 100, value_name = "N")]
    pub samples: usize,
}

/// One point of the free-twist curve.
#[derive(Debug, Serialize)]
pub struct CurveRow {
    pub s_mm: f64,
    pub force_n: f64,
    pub twist_deg: f64,
    pub energy_mj: f64,
}

#[derive(Debug, Serialize)]
struct CellOut {
    theta2_deg: f64,
    twist_per_cell_deg: f64,
    deployed_height_mm: f64,
    stroke_mm: f64,
    a0_mm: f64,
    b0_mm: f64,
    edge_mm: f64,
    snap_height_mm: f64,
    peak_force_n: f64,
    min_force_n: f64,
    barrier_mj: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    curve: Option<Vec<CurveRow>>,
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    if !(1..=100_000).contains(&a.samples) {
        return Err(CliError::Input(format!(
            "--samples = {}: allowed 1..=100000",
            a.samples
        )));
    }
    let robot = Robot::new(p);
    let c = robot.tower.cell();
    let s = free_twist_summary(c);
    let curve = a.curve.then(|| {
        free_twist_curve(c, a.samples)
            .into_iter()
            .map(|pt| CurveRow {
                s_mm: r6(pt.h_mm - c.h1_mm),
                force_n: r6(pt.force_n),
                twist_deg: r6(pt.theta_rad.to_degrees()),
                energy_mj: r6(pt.energy_mj),
            })
            .collect::<Vec<_>>()
    });
    if let (Format::Csv, Some(curve)) = (format, &curve) {
        return rows(format, curve, Default::default(), out);
    }
    let o = CellOut {
        theta2_deg: r6(c.theta2_rad.to_degrees()),
        twist_per_cell_deg: r6(c.twist_rad().to_degrees()),
        deployed_height_mm: r6(c.h2_mm),
        stroke_mm: r6(c.stroke_mm()),
        a0_mm: r6(c.a0_mm),
        b0_mm: r6(c.b0_mm),
        edge_mm: r6(c.edge_mm()),
        snap_height_mm: r6(s.snap_height_mm),
        peak_force_n: r6(s.peak_force_n),
        min_force_n: r6(s.min_force_n),
        barrier_mj: r6(s.barrier_mj),
        curve,
    };
    object(format, &o, out)
}
