//! The frames of a crawl animation, in simulation time: each cycle is the gait's expansion
//! (back feet grip, front plate moves) followed by its perfect reversal as the contraction
//! (front feet grip, back plate follows), so the body advances by the cycle's rigid motion.

use crate::model::robot::{FloorPose, Gait, Robot, TraceSample};
use crate::model::tower::TowerError;
use crate::scene::RobotShape;

/// One frame: the robot as drawn and where its front-plate centroid is on the floor.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimFrame {
    pub robot: RobotShape,
    pub front_mm: [f64; 2],
}

/// The front plate's frame (centroid, heading) in the back plate's frame.
fn front_pose(s: &TraceSample) -> FloorPose {
    FloorPose {
        x_mm: s.pose.solved.centroid_mm[0],
        y_mm: s.pose.solved.centroid_mm[1],
        heading_rad: s.pose.heading_rad,
    }
}

fn world_point(p: &FloorPose, local: [f64; 2]) -> [f64; 2] {
    let w = p.compose(&FloorPose {
        x_mm: local[0],
        y_mm: local[1],
        heading_rad: 0.0,
    });
    [w.x_mm, w.y_mm]
}

/// Frames of `cycles` crawl cycles of `gait`, one every `dt_s` of simulation time.
pub fn crawl_frames(
    robot: &Robot,
    gait: Gait,
    cycles: usize,
    dt_s: f64,
) -> Result<Vec<AnimFrame>, TowerError> {
    let rows = robot.trace(&gait.schedule_rad(), dt_s)?;
    let shape =
        |s: &TraceSample| RobotShape::from_pose(robot, &s.pose, s.left.phi_rad, s.right.phi_rad);
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return Ok(Vec::new());
    };
    let rest_front = front_pose(first);
    let expanded_front = front_pose(last);
    let mut frames = Vec::with_capacity(2 * rows.len() * cycles);
    let mut back = FloorPose::IDENTITY;
    for _ in 0..cycles {
        for s in &rows {
            frames.push(AnimFrame {
                robot: shape(s).placed(back, true),
                front_mm: world_point(&back, s.pose.solved.centroid_mm),
            });
        }
        // Contraction: the expansion played backwards with the front plate held where it
        // ended, so the back plate moves instead.
        let front_world = back.compose(&expanded_front);
        for s in rows.iter().rev().skip(1) {
            let b = front_world.compose(&front_pose(s).inverse());
            frames.push(AnimFrame {
                robot: shape(s).placed(b, false),
                front_mm: [front_world.x_mm, front_world.y_mm],
            });
        }
        back = front_world.compose(&rest_front.inverse());
    }
    Ok(frames)
}
