//! Crawl animations, for recordings and for an interactive window alike: the frames of crawl
//! cycles in simulation time, made one at a time on demand, and the bounds a fixed camera
//! must frame to show a whole crawl.
//!
//! Each cycle is the gait's expansion (back feet grip, front plate moves) followed by its
//! perfect reversal as the contraction (front feet grip, back plate follows), so the body
//! advances by the cycle's rigid motion. The halves of the moving plate that slide (their
//! tower is not held by friction in the trace) are marked.

use super::camera::{Follow, FollowBuilder};
use super::mesh::{Bounds, SceneData};
use super::state::{RobotShape, SceneState};
use crate::model::robot::{FloorPose, GAIT_STEPS, Gait, Robot, TraceSample};
use crate::model::tower::TowerError;
use glam::Vec3;

/// One frame: the robot as drawn, where its front-plate centroid is on the floor, and where
/// the frame is in the crawl.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimFrame {
    pub robot: RobotShape,
    pub front_mm: [f64; 2],
    /// Simulation time since the start of the crawl, s (each contraction lasts as long as its
    /// expansion).
    pub t_s: f64,
    /// Servo angles (φL, φR), degrees.
    pub phi_deg: [f64; 2],
    /// Crawl cycle, 1-based.
    pub cycle: usize,
    /// The gait step under way, 0 (rest) to `GAIT_STEPS`: while expanding, the step whose
    /// servo targets are being approached or held; while contracting, the same step played
    /// backwards.
    pub step: usize,
}

impl AnimFrame {
    /// A one-line caption: "t = 0.412 s  φL = 50.0°  φR = 100.0°  cycle 1  step 2  expanding".
    pub fn caption(&self) -> String {
        format!(
            "t = {:.3} s  φL = {:.1}°  φR = {:.1}°  cycle {}  step {}  {}",
            self.t_s,
            self.phi_deg[0],
            self.phi_deg[1],
            self.cycle,
            self.step,
            if self.robot.expanding {
                "expanding"
            } else {
                "contracting"
            }
        )
    }
}

/// The Table-1 step a pair of servo angles is at or moving to, given the angles at the end of
/// the expansion (step `GAIT_STEPS`): every Table-1 gait moves each servo by equal increments.
fn gait_step(phi: [f64; 2], end: [f64; 2]) -> usize {
    let steps = GAIT_STEPS as f64;
    let k = (0..2)
        .filter(|&i| end[i].abs() > 1e-9)
        .map(|i| (phi[i] / end[i] * steps - 1e-6).ceil())
        .fold(0.0, f64::max);
    (k.max(0.0) as usize).min(GAIT_STEPS)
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

/// Duration of one expansion of `gait` (the whole schedule), s: from a trace sampled only at
/// its ends, so it is cheap to know before choosing a sampling rate.
pub fn expansion_s(robot: &Robot, gait: Gait) -> Result<f64, TowerError> {
    let rows = robot.trace(&gait.schedule_rad(), 1e9)?;
    Ok(rows.last().map_or(0.0, |r| r.t_s))
}

/// Frames of `cycles` crawl cycles whose expansion lasts `expansion_s`, one every `dt_s`:
/// what `Crawl::new(..).len()` will be, known before the simulation is sampled.
pub fn frame_count(expansion_s: f64, cycles: usize, dt_s: f64) -> usize {
    let rows = crate::model::robot::sample_count(expansion_s, dt_s);
    rows.saturating_mul(2)
        .saturating_sub(1)
        .saturating_mul(cycles)
}

/// `cycles` crawl cycles of a gait sampled every `dt_s` of simulation time. Holds one traced
/// expansion; frames are made on demand, so a long crawl costs no more memory than one cycle.
#[derive(Debug, Clone)]
pub struct Crawl<'a> {
    robot: &'a Robot,
    rows: std::borrow::Cow<'a, [TraceSample]>,
    /// The back plate's pose on the floor at the start of each cycle.
    backs: Vec<FloorPose>,
    /// The front plate, in the back plate's frame, at the end of the expansion.
    expanded_front: FloorPose,
}

impl<'a> Crawl<'a> {
    pub fn new(robot: &'a Robot, gait: Gait, cycles: usize, dt_s: f64) -> Result<Self, TowerError> {
        let rows = robot.trace(&gait.schedule_rad(), dt_s)?;
        Ok(Self::with_rows(robot, rows.into(), cycles))
    }

    /// The crawl of an expansion already sampled (e.g. a simulation snapshot's timeline).
    pub fn from_rows(robot: &'a Robot, rows: &'a [TraceSample], cycles: usize) -> Self {
        Self::with_rows(robot, rows.into(), cycles)
    }

    fn with_rows(
        robot: &'a Robot,
        rows: std::borrow::Cow<'a, [TraceSample]>,
        cycles: usize,
    ) -> Self {
        let (rest_front, expanded_front) = match (rows.first(), rows.last()) {
            (Some(first), Some(last)) => (front_pose(first), front_pose(last)),
            _ => (FloorPose::IDENTITY, FloorPose::IDENTITY),
        };
        // The back plate at the start of each cycle: where the previous cycles took it.
        let per_cycle = expanded_front.compose(&rest_front.inverse());
        let backs: Vec<FloorPose> = std::iter::once(FloorPose::IDENTITY)
            .chain(FloorPose::IDENTITY.repeated(per_cycle, cycles.saturating_sub(1)))
            .take(cycles)
            .collect();
        Crawl {
            robot,
            rows,
            backs,
            expanded_front,
        }
    }

    /// Frames of one cycle: the expansion's samples, then the same reversed without repeating
    /// the turning point.
    pub fn frames_per_cycle(&self) -> usize {
        (2 * self.rows.len()).saturating_sub(1)
    }

    pub fn len(&self) -> usize {
        self.frames_per_cycle() * self.backs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The trace sample frame `j` of a cycle shows, and whether it is in the expansion.
    fn sample(&self, j: usize) -> (&TraceSample, bool) {
        let n = self.rows.len();
        if j < n {
            (&self.rows[j], true)
        } else {
            (&self.rows[2 * n - 2 - j], false)
        }
    }

    /// Frame `i` (0-based) of the whole crawl, if there is one.
    pub fn frame(&self, i: usize) -> Option<AnimFrame> {
        let per = self.frames_per_cycle();
        if per == 0 {
            return None;
        }
        let cycle = i / per;
        let back = *self.backs.get(cycle)?;
        let (s, expanding) = self.sample(i % per);
        let shape = RobotShape::from_pose(self.robot, &s.pose, s.left.phi_rad, s.right.phi_rad)
            .with_sliding(!s.left.stuck, !s.right.stuck);
        let expansion_s = self.expansion_s();
        let in_cycle_s = if expanding {
            s.t_s
        } else {
            2.0 * expansion_s - s.t_s
        };
        let phi_deg = [s.left.phi_rad.to_degrees(), s.right.phi_rad.to_degrees()];
        let end = self.rows.last().map_or([0.0; 2], |r| {
            [r.left.phi_rad.to_degrees(), r.right.phi_rad.to_degrees()]
        });
        let (robot, front_mm) = if expanding {
            (
                shape.placed(back, true),
                world_point(&back, s.pose.solved.centroid_mm),
            )
        } else {
            // Contraction: the expansion played backwards with the front plate held where it
            // ended, so the back plate moves instead.
            let front_world = back.compose(&self.expanded_front);
            let b = front_world.compose(&front_pose(s).inverse());
            (shape.placed(b, false), [front_world.x_mm, front_world.y_mm])
        };
        Some(AnimFrame {
            robot,
            front_mm,
            t_s: cycle as f64 * 2.0 * expansion_s + in_cycle_s,
            phi_deg,
            cycle: cycle + 1,
            step: gait_step(phi_deg, end),
        })
    }

    /// Duration of one expansion (and of one contraction), s.
    pub fn expansion_s(&self) -> f64 {
        self.rows.last().map_or(0.0, |r| r.t_s)
    }

    /// Every frame in order.
    pub fn frames(&self) -> impl Iterator<Item = AnimFrame> + '_ {
        (0..self.len()).map_while(|i| self.frame(i))
    }

    /// A camera following the robot through the whole crawl (iso angles, close up), for
    /// images of `aspect` = width / height. Builds every frame's robot once.
    pub fn follow(&self, aspect: f32) -> Follow {
        self.follow_with(Follow::builder(aspect))
    }

    /// As `follow`, from a builder with other angles or smoothing.
    pub fn follow_with(&self, mut builder: FollowBuilder) -> Follow {
        let mut scratch = Scratch::default();
        for i in 0..self.len() {
            self.add_to_follow(i, &mut builder, &mut scratch);
        }
        builder.finish()
    }

    /// Adds frame `i` to a following camera's builder (what `follow_with` does for every
    /// frame; a caller that cannot wait for all of them does a few at a time).
    pub fn add_to_follow(&self, i: usize, builder: &mut FollowBuilder, scratch: &mut Scratch) {
        let Some(f) = self.frame(i) else {
            return;
        };
        // The body's heading: halfway between the back and the front plate's.
        let heading = f.robot.back.heading_rad + 0.5 * f.robot.psi_rad;
        let data = scratch.build(f.robot);
        let points = data
            .opaque
            .iter()
            .chain(&data.translucent)
            .map(|v| Vec3::from_array(v.position));
        builder.add(f.t_s, heading, points);
    }

    /// What a fixed camera must frame to show the whole crawl: the robot in every fourth
    /// frame and the last, and the front plate's whole path.
    pub fn view_bounds(&self) -> Bounds {
        let mut bounds = Bounds::EMPTY;
        let mut scratch = Scratch::default();
        for i in 0..self.len() {
            self.add_to_bounds(i, &mut bounds, &mut scratch);
        }
        bounds
    }

    /// Adds what frame `i` contributes to `view_bounds`.
    pub fn add_to_bounds(&self, i: usize, bounds: &mut Bounds, scratch: &mut Scratch) {
        let Some(f) = self.frame(i) else {
            return;
        };
        bounds.add(Vec3::new(f.front_mm[0] as f32, f.front_mm[1] as f32, 0.0));
        if i.is_multiple_of(4) || i + 1 == self.len() {
            let data = scratch.build(f.robot);
            *bounds = bounds.union(&data.robot_bounds.unwrap_or(Bounds::EMPTY));
        }
    }
}

/// Buffers reused from frame to frame when frames' scenes are built one after another.
#[derive(Default)]
pub struct Scratch {
    data: SceneData,
    state: Option<SceneState>,
}

impl Scratch {
    /// The scene of `robot` alone (no ghost, no trace).
    fn build(&mut self, robot: RobotShape) -> &SceneData {
        match &mut self.state {
            Some(s) => s.robot = robot,
            None => {
                self.state = Some(SceneState {
                    robot,
                    ghost: None,
                    trace_mm: Vec::new(),
                })
            }
        }
        if let Some(s) = &self.state {
            super::build(s, &mut self.data);
        }
        &self.data
    }
}

/// Every frame of `cycles` crawl cycles of `gait`, one every `dt_s` of simulation time (for
/// short crawls; `Crawl` makes them one at a time).
pub fn crawl_frames(
    robot: &Robot,
    gait: Gait,
    cycles: usize,
    dt_s: f64,
) -> Result<Vec<AnimFrame>, TowerError> {
    Ok(Crawl::new(robot, gait, cycles, dt_s)?.frames().collect())
}
