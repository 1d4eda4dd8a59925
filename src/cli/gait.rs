//! `peri gait`: Table-1 gaits step by step, or crawled over several cycles.

use super::output::{r6, rows};
use super::{CliError, CliResult, Format};
use crate::model::params::Params;
use crate::model::robot::Gait;
use crate::model::robot::Robot;
use crate::model::timeline::Cycles;
use serde::Serialize;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which gait of Table 1.
    #[arg(long, value_enum)]
    pub preset: Gait,
    /// Instead of the steps, crawl N cycles and give the back plate's floor pose after each.
    #[arg(long, value_name = "N", value_parser = super::cycles_arg)]
    pub cycles: Option<Cycles>,
}

#[derive(Debug, Serialize)]
struct StepRow {
    step: usize,
    phi_l_deg: f64,
    phi_r_deg: f64,
    dyn_x_mm: f64,
    dyn_y_mm: f64,
    dyn_heading_deg: f64,
    kin_x_mm: f64,
    kin_y_mm: f64,
    kin_heading_deg: f64,
}

#[derive(Debug, Serialize)]
struct CycleRow {
    cycle: usize,
    x_mm: f64,
    y_mm: f64,
    heading_deg: f64,
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let robot = Robot::new(p);
    let gait = a.preset;
    if let Some(n) = a.cycles {
        let path = robot.crawl(gait, n.get())?;
        let table: Vec<CycleRow> = path
            .iter()
            .enumerate()
            .map(|(i, f)| CycleRow {
                cycle: i + 1,
                x_mm: r6(f.x_mm),
                y_mm: r6(f.y_mm),
                heading_deg: r6(f.heading_rad.to_degrees()),
            })
            .collect();
        return rows(format, &table, Default::default(), out);
    }
    let table: Vec<StepRow> = robot
        .gait(gait)?
        .iter()
        .enumerate()
        .map(|(k, pp)| {
            let (l, r) = gait.step_deg(k);
            StepRow {
                step: k,
                phi_l_deg: r6(l),
                phi_r_deg: r6(r),
                dyn_x_mm: r6(pp.dynamic.x_mm),
                dyn_y_mm: r6(pp.dynamic.y_mm),
                dyn_heading_deg: r6(pp.dynamic.heading_rad.to_degrees()),
                kin_x_mm: r6(pp.kinematic.x_mm),
                kin_y_mm: r6(pp.kinematic.y_mm),
                kin_heading_deg: r6(pp.kinematic.heading_rad.to_degrees()),
            }
        })
        .collect();
    rows(format, &table, Default::default(), out)
}

#[derive(Debug, clap::Args)]
pub struct TimeArgs {
    #[arg(long, value_enum, default_value = "forward")]
    pub preset: Gait,
    #[arg(long, default_value_t = 200)]
    pub runs: usize,
}

/// Median wall time of one full gait (both towers, both models), printed as JSON.
pub fn time(a: &TimeArgs, p: &Params, out: &mut impl Write) -> CliResult {
    let robot = Robot::new(p);
    let mut times: Vec<f64> = (0..a.runs.max(1))
        .map(|_| {
            let t0 = std::time::Instant::now();
            let r = robot.gait(a.preset);
            let dt = t0.elapsed().as_secs_f64();
            std::hint::black_box(r).map(|_| dt)
        })
        .collect::<Result<_, _>>()?;
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    writeln!(
        out,
        "{{\"median_us\": {:.3}, \"runs\": {}}}",
        median * 1e6,
        times.len()
    )
    .map_err(|e| CliError::Failure(e.to_string()))
}
