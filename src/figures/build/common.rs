//! What the figure families share: axes, timelines sampled for plotting, and the hand-over
//! and snap events marked on them.

use super::{Cancel, FigureError};
use crate::figures::{Axis, Mark, MarkKind};
use crate::model::design::MetricsMemo;
use crate::model::drive::free_twist_summary;
use crate::model::params::ParamSpec;
use crate::model::params::Params;
use crate::model::robot::{Robot, RobotPose, TraceSample};
use crate::model::robust::{Robust, RobustError, StatSpec, robust_batch_resumable};
use crate::model::timeline::TIMELINE_DT_S;
use crate::model::tower::TowerError;

pub(super) fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Servo rotation axis.
pub(super) fn servo_axis(label: &str) -> Axis {
    Axis::new(format!("{label} (°)"), "servo_deg")
}

/// Samples a timeline with at most `max` samples (the duration decides the interval).
pub(super) fn sample(
    robot: &Robot,
    schedule: &[(f64, f64)],
    max: usize,
) -> Result<Vec<TraceSample>, TowerError> {
    let timeline = robot.simulate(schedule)?;
    let dt = (timeline.duration_s / max as f64).max(TIMELINE_DT_S);
    let mut rows = Vec::with_capacity(timeline.sample_count(dt));
    robot.sample_timeline(&timeline, timeline.sample_times(dt), |s| rows.push(s));
    Ok(rows)
}

/// Kinematic poses along the servo angles of a dynamic timeline (continued sample to sample).
pub(super) fn kinematic_along(robot: &Robot, rows: &[TraceSample]) -> Vec<RobotPose> {
    let mut prev: Option<RobotPose> = None;
    rows.iter()
        .map(|r| {
            let k = robot.kinematic_pose(r.left.phi_rad, r.right.phi_rad, prev.as_ref());
            prev = Some(k);
            k
        })
        .collect()
}

/// Servo angle that moves through the whole gait (the faster servo), rad.
pub(super) fn lead(r: &TraceSample) -> f64 {
    r.left.phi_rad.max(r.right.phi_rad)
}

/// Hand-over lines at multiples of Δθ up to `max_rad`.
pub(super) fn hand_overs(robot: &Robot, max_rad: f64) -> Vec<Mark> {
    let dtheta = robot.tower.cell().twist_rad();
    (1..6)
        .map(|k| k as f64 * dtheta)
        .filter(|&phi| phi < max_rad - 1e-9)
        .map(|phi| Mark::vline(MarkKind::HandOver, "hand-over", deg(phi)))
        .collect()
}

/// The samples at which a tower's active cell first passes the snap-through extension.
pub(super) fn snaps(robot: &Robot, rows: &[TraceSample], left: bool) -> Vec<usize> {
    let c = robot.tower.cell();
    let snap_ext = free_twist_summary(c).snap_height_mm - c.h1_mm;
    let mut out = Vec::new();
    let mut done = [false; 6];
    for (i, r) in rows.iter().enumerate() {
        let t = if left { &r.left } else { &r.right };
        let cell = t.active_cell.saturating_sub(1).min(5);
        if !done[cell] && t.cells.ext_mm[cell] >= snap_ext {
            done[cell] = true;
            out.push(i);
        }
    }
    out
}

pub(super) fn param_axis(key: &str) -> Axis {
    let label = ParamSpec::find(key).map_or_else(|| key.to_string(), ParamSpec::axis_label);
    Axis::new(label, key.to_string())
}

pub(super) fn d_axis() -> Axis {
    Axis::new("forward locomotion D (mm / cycle)", "forward_mm")
}

pub(super) fn k_axis() -> Axis {
    Axis::new("turning curvature κ (1/m)", "curvature_per_m")
}

/// Each of `designs` as built, from the statistic's samples, kept in `memo` and counted in its
/// progress; a parameter error is reported against `key`, the swept parameter.
pub(super) fn designs_as_built(
    designs: &[Params],
    stat: StatSpec,
    key: &str,
    memo: &MetricsMemo,
    cancel: Cancel,
) -> Result<Vec<Robust>, FigureError> {
    memo.expect_of(designs.len() * (stat.samples + 1), "evaluations");
    robust_batch_resumable(
        designs,
        stat.samples,
        stat.seed,
        &memo.built,
        &|| memo.tick(),
        cancel,
    )
    .map_err(|e| match e {
        RobustError::Cancelled => FigureError::Cancelled,
        RobustError::Param(pe) => FigureError::input(key, pe.to_string()),
    })
}
