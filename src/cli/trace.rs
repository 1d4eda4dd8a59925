//! `peri trace`: dense time history from the integrator's dense output.

use super::output::{r6, rows};
use super::{CliError, CliResult, Format, MotionArgs, finite};
use crate::model::params::Params;
use crate::model::robot::{Robot, TraceSample};
use serde::Serialize;
use std::io::Write;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// One move from rest (--phi-l, --phi-r) or a whole gait (--preset).
    #[command(flatten)]
    pub motion: MotionArgs,
    /// Sampling interval, ms.
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "X",
        allow_hyphen_values = true
    )]
    pub dt_ms: f64,
}

#[derive(Debug, Serialize)]
struct Row {
    t_s: f64,
    phi_l_deg: f64,
    phi_r_deg: f64,
    y_l_mm: f64,
    y_r_mm: f64,
    v_l_mm_s: f64,
    v_r_mm_s: f64,
    active_l: usize,
    active_r: usize,
    stuck_l: bool,
    stuck_r: bool,
    x_mm: f64,
    y_mm: f64,
    heading_deg: f64,
    torque_l_nmm: f64,
    torque_r_nmm: f64,
}

/// Most rows one trace prints.
const MAX_ROWS: usize = 2_000_000;

fn row(s: &TraceSample) -> Row {
    Row {
        t_s: r6(s.t_s),
        phi_l_deg: r6(s.left.phi_rad.to_degrees()),
        phi_r_deg: r6(s.right.phi_rad.to_degrees()),
        y_l_mm: r6(s.left.y_mm),
        y_r_mm: r6(s.right.y_mm),
        v_l_mm_s: r6(s.left.v_mm_s),
        v_r_mm_s: r6(s.right.v_mm_s),
        active_l: s.left.active_cell,
        active_r: s.right.active_cell,
        stuck_l: s.left.stuck,
        stuck_r: s.right.stuck,
        x_mm: r6(s.pose.x_mm),
        y_mm: r6(s.pose.y_mm),
        heading_deg: r6(s.pose.heading_rad.to_degrees()),
        torque_l_nmm: r6(s.left.torque_nmm),
        torque_r_nmm: r6(s.right.torque_nmm),
    }
}

pub fn run(a: &Args, p: &Params, format: Format, out: &mut impl Write) -> CliResult {
    let dt = finite("--dt-ms", a.dt_ms)?;
    if dt <= 0.0 {
        return Err(CliError::Input(format!("--dt-ms = {dt}: must be positive")));
    }
    let robot = Robot::new(p);
    let schedule = match (a.motion.preset, a.motion.angles(p)?) {
        (Some(g), _) => g.schedule_rad(),
        (None, Some(angles)) => vec![angles],
        (None, None) => {
            return Err(CliError::Input(
                "give --phi-l and --phi-r, or --preset forward|left|right".into(),
            ));
        }
    };
    let too_many = |duration_s: f64, what: &str| {
        CliError::Input(format!(
            "--dt-ms = {dt}: too fine for {what} of {duration_s:.3} s simulated (more than \
             {MAX_ROWS} rows); raise --dt-ms to at least {:.3e}",
            duration_s / MAX_ROWS as f64 * 1e3
        ))
    };
    // The servo time alone is a lower bound of the duration: refuse before integrating when it
    // already needs too many rows, then bound by the real simulated duration.
    let servo_s =
        schedule.iter().map(|&(l, r)| l.max(r)).fold(0.0, f64::max) / robot.tower.omega_rad_s;
    if servo_s / (dt * 1e-3) > MAX_ROWS as f64 {
        return Err(too_many(servo_s, "the servo time"));
    }
    let timeline = robot.simulate(&schedule)?;
    let n = timeline.sample_count(dt * 1e-3);
    if n > MAX_ROWS {
        return Err(too_many(timeline.duration_s, "a motion"));
    }
    let mut table = Vec::with_capacity(n);
    robot.sample_timeline(&timeline, timeline.sample_times(dt * 1e-3), |s| {
        table.push(row(&s))
    });
    rows(format, &table, Default::default(), out)
}
