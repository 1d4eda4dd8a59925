//! Scenes of the model's standard situations: a pose, a gait step.

use super::state::{RobotShape, SceneState};
use crate::model::robot::{Gait, Robot, TraceSample};
use crate::model::tower::TowerError;

/// Sampling interval of the front-plate path drawn on the floor, s (that of every timeline).
use crate::model::timeline::TIMELINE_DT_S as TRACE_DT_S;

fn path(rows: &[TraceSample]) -> Vec<[f64; 2]> {
    rows.iter().map(|r| r.pose.solved.centroid_mm).collect()
}

/// Both servos from rest to (φL, φR) (rad): the dynamic pose, the path of the front plate on
/// the way, and optionally the kinematic pose as a ghost.
pub fn pose_scene(
    robot: &Robot,
    phi_l: f64,
    phi_r: f64,
    ghost: bool,
) -> Result<SceneState, TowerError> {
    let rows = robot.trace(&[(phi_l, phi_r)], TRACE_DT_S)?;
    let pair = robot.pose_pair(phi_l, phi_r)?;
    Ok(SceneState {
        robot: RobotShape::from_pose(robot, &pair.dynamic, phi_l, phi_r),
        ghost: ghost.then(|| RobotShape::from_pose(robot, &pair.kinematic, phi_l, phi_r)),
        trace_mm: path(&rows),
    })
}

/// A Table-1 gait after `step` (0..=4) stop-and-stare steps.
pub fn gait_scene(
    robot: &Robot,
    gait: Gait,
    step: usize,
    ghost: bool,
) -> Result<SceneState, TowerError> {
    let table = robot.gait_prefix(gait, step)?;
    let step = table.len() - 1;
    let (l, r) = gait.step_deg(step);
    let (phi_l, phi_r) = (l.to_radians(), r.to_radians());
    let schedule = &gait.schedule_rad()[..step];
    let trace = if schedule.is_empty() {
        Vec::new()
    } else {
        path(&robot.trace(schedule, TRACE_DT_S)?)
    };
    Ok(SceneState {
        robot: RobotShape::from_pose(robot, &table[step].dynamic, phi_l, phi_r),
        ghost: ghost.then(|| RobotShape::from_pose(robot, &table[step].kinematic, phi_l, phi_r)),
        trace_mm: trace,
    })
}
