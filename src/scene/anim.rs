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
use std::sync::Arc;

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
    /// On a route: its number of cycles, and the name of this cycle's primitive.
    pub of: Option<(usize, Arc<str>)>,
}

impl AnimFrame {
    /// A one-line caption: "t = 0.412 s  φL = 50.0°  φR = 100.0°  cycle 1  step 2  expanding".
    /// On a route the cycle is "cycle 3 of 14: left 7.5°/cycle (φL 150°, φR 200°)".
    pub fn caption(&self) -> String {
        let cycle = match &self.of {
            Some((n, label)) => format!("{} of {n}: {label}", self.cycle),
            None => self.cycle.to_string(),
        };
        format!(
            "t = {:.3} s  φL = {:.1}°  φR = {:.1}°  cycle {}  step {}  {}",
            self.t_s,
            self.phi_deg[0],
            self.phi_deg[1],
            cycle,
            self.step,
            if self.robot.expanding {
                "expanding"
            } else {
                "contracting"
            }
        )
    }
}

/// The step a pair of servo angles is at or moving to, given the angles at the end of an
/// expansion of `steps` stop-and-stare steps that move each servo by equal increments (every
/// Table-1 gait, and every staged or direct primitive).
fn schedule_step(phi: [f64; 2], end: [f64; 2], steps: usize) -> usize {
    let n = steps as f64;
    let k = (0..2)
        .filter(|&i| end[i].abs() > 1e-9)
        .map(|i| (phi[i] / end[i] * n - 1e-6).ceil())
        .fold(0.0, f64::max);
    (k.max(0.0) as usize).min(steps)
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

/// One kind of cycle of a crawl: its expansion sampled in time (the contraction is its
/// reversal), how many stop-and-stare steps it has, and what a caption calls it.
#[derive(Debug, Clone)]
pub struct Leg<'a> {
    pub rows: std::borrow::Cow<'a, [TraceSample]>,
    /// Stop-and-stare steps of the expansion (`GAIT_STEPS` for a Table-1 gait).
    pub steps: usize,
    /// What the caption names the cycle by (a primitive's name); `None` for a gait's crawl.
    pub label: Option<Arc<str>>,
    /// The cycle's motion and the front plate's frame when expanded, as the model computes
    /// them for a primitive (`None`: from the samples' ends). A route of primitives then ends
    /// each cycle exactly where the planner expects.
    pub exact: Option<Exact>,
}

/// A primitive's exact frames (see [`Leg::exact`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exact {
    /// The body's motion over the cycle.
    pub motion: FloorPose,
    /// The front plate in the back plate's frame, expanded.
    pub expanded_front: FloorPose,
}

impl Exact {
    pub fn of(p: &crate::model::plan::Primitive) -> Exact {
        Exact {
            motion: p.motion,
            expanded_front: *p.front.last().unwrap_or(&FloorPose::IDENTITY),
        }
    }
}

/// A leg with the plate frames its frames need.
#[derive(Debug, Clone)]
struct Traced<'a> {
    leg: Leg<'a>,
    /// The front plate, in the back plate's frame, at the end of the expansion.
    expanded_front: FloorPose,
    /// The body's motion over the cycle (the back plate after it, in its frame before).
    per_cycle: FloorPose,
    /// Servo angles at the end of the expansion, degrees.
    end_deg: [f64; 2],
}

impl<'a> Traced<'a> {
    fn new(leg: Leg<'a>) -> Self {
        let (rest_front, expanded_front) = match (leg.rows.first(), leg.rows.last()) {
            (Some(first), Some(last)) => (front_pose(first), front_pose(last)),
            _ => (FloorPose::IDENTITY, FloorPose::IDENTITY),
        };
        let end_deg = leg.rows.last().map_or([0.0; 2], |r| {
            [r.left.phi_rad.to_degrees(), r.right.phi_rad.to_degrees()]
        });
        let (per_cycle, expanded_front) = match leg.exact {
            Some(e) => (e.motion, e.expanded_front),
            None => (
                expanded_front.compose(&rest_front.inverse()),
                expanded_front,
            ),
        };
        Traced {
            per_cycle,
            expanded_front,
            end_deg,
            leg,
        }
    }

    /// Frames of one cycle: the expansion's samples, then the same reversed without repeating
    /// the turning point.
    fn frames(&self) -> usize {
        (2 * self.leg.rows.len()).saturating_sub(1)
    }

    fn expansion_s(&self) -> f64 {
        self.leg.rows.last().map_or(0.0, |r| r.t_s)
    }

    /// The trace sample frame `j` of a cycle shows, and whether it is in the expansion.
    fn sample(&self, j: usize) -> (&TraceSample, bool) {
        let n = self.leg.rows.len();
        if j < n {
            (&self.leg.rows[j], true)
        } else {
            (&self.leg.rows[2 * n - 2 - j], false)
        }
    }
}

/// Where one cycle of a crawl is: its leg, the back plate's pose on the floor as it starts,
/// its first frame and its start time.
#[derive(Debug, Clone, Copy)]
struct CycleAt {
    leg: usize,
    back: FloorPose,
    first_frame: usize,
    start_s: f64,
}

/// Crawl cycles sampled in simulation time: `cycles` cycles of one gait, or a route of cycles
/// of different kinds (a plan, a drive). Holds each kind's traced expansion once; frames are
/// made on demand, so a long crawl costs no more memory than its kinds of cycle.
#[derive(Debug, Clone)]
pub struct Crawl<'a> {
    robot: &'a Robot,
    legs: Vec<Traced<'a>>,
    cycles: Vec<CycleAt>,
    /// Frames in all.
    len: usize,
}

impl<'a> Crawl<'a> {
    pub fn new(robot: &'a Robot, gait: Gait, cycles: usize, dt_s: f64) -> Result<Self, TowerError> {
        let rows = robot.trace(&gait.schedule_rad(), dt_s)?;
        Ok(Self::gait(robot, rows.into(), cycles))
    }

    /// The crawl of an expansion already sampled (e.g. a simulation snapshot's timeline).
    pub fn from_rows(robot: &'a Robot, rows: &'a [TraceSample], cycles: usize) -> Self {
        Self::gait(robot, rows.into(), cycles)
    }

    fn gait(robot: &'a Robot, rows: std::borrow::Cow<'a, [TraceSample]>, cycles: usize) -> Self {
        let leg = Leg {
            rows,
            steps: GAIT_STEPS,
            label: None,
            exact: None,
        };
        Self::route(robot, vec![leg], &vec![0; cycles])
    }

    /// A route: cycle `k` crawls `legs[order[k]]` (an index out of range is skipped). Each
    /// cycle starts where the one before ended.
    pub fn route(robot: &'a Robot, legs: Vec<Leg<'a>>, order: &[usize]) -> Self {
        let legs: Vec<Traced<'a>> = legs.into_iter().map(Traced::new).collect();
        let uniform = legs.len() == 1;
        let mut cycles = Vec::with_capacity(order.len());
        let (mut back, mut first_frame, mut start_s) = (FloorPose::IDENTITY, 0usize, 0.0);
        for &k in order {
            let Some(leg) = legs.get(k) else {
                continue;
            };
            if uniform {
                // As one gait's crawl always was: the k-th cycle starts at k whole cycles.
                start_s = cycles.len() as f64 * 2.0 * leg.expansion_s();
            }
            cycles.push(CycleAt {
                leg: k,
                back,
                first_frame,
                start_s,
            });
            back = back.compose(&leg.per_cycle);
            first_frame = first_frame.saturating_add(leg.frames());
            start_s += 2.0 * leg.expansion_s();
        }
        Crawl {
            robot,
            legs,
            cycles,
            len: first_frame,
        }
    }

    /// Frames of one cycle of the first kind (all of a gait's crawl).
    pub fn frames_per_cycle(&self) -> usize {
        self.legs.first().map_or(0, Traced::frames)
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Crawl cycles.
    pub fn cycles(&self) -> usize {
        self.cycles.len()
    }

    /// The back plate's pose on the floor at the end of every cycle (the identity first).
    pub fn poses(&self) -> Vec<FloorPose> {
        let mut out: Vec<FloorPose> = self.cycles.iter().map(|c| c.back).collect();
        if let Some(c) = self.cycles.last() {
            out.push(c.back.compose(&self.legs[c.leg].per_cycle));
        } else {
            out.push(FloorPose::IDENTITY);
        }
        out
    }

    /// The first frame of cycle `k` (0-based; `len()` past the last).
    pub fn cycle_start(&self, k: usize) -> usize {
        self.cycles.get(k).map_or(self.len, |c| c.first_frame)
    }

    /// Simulation time at which cycle `k` (0-based) starts, s (the whole duration past the
    /// last).
    pub fn cycle_start_s(&self, k: usize) -> f64 {
        match self.cycles.get(k) {
            Some(c) => c.start_s,
            None => self.duration_s(),
        }
    }

    /// Duration of the whole crawl, s.
    pub fn duration_s(&self) -> f64 {
        self.cycles
            .last()
            .map_or(0.0, |c| c.start_s + 2.0 * self.legs[c.leg].expansion_s())
    }

    /// The frame nearest to simulation time `t_s` (clamped to the crawl).
    pub fn frame_at(&self, t_s: f64) -> usize {
        let k = self
            .cycles
            .partition_point(|c| c.start_s <= t_s)
            .saturating_sub(1);
        let Some(c) = self.cycles.get(k) else {
            return 0;
        };
        let leg = &self.legs[c.leg];
        let n = leg.leg.rows.len();
        let e = leg.expansion_s();
        let into = (t_s - c.start_s).clamp(0.0, 2.0 * e);
        // The expansion's samples are dt apart except the last; find the nearest by time.
        let nearest = |t: f64| {
            let rows = &leg.leg.rows;
            let i = rows.partition_point(|r| r.t_s < t).min(n.saturating_sub(1));
            if i > 0 && (t - rows[i - 1].t_s) <= (rows[i].t_s - t) {
                i - 1
            } else {
                i
            }
        };
        let j = if into <= e {
            nearest(into)
        } else {
            2 * n - 2 - nearest(2.0 * e - into)
        };
        (c.first_frame + j).min(self.len.saturating_sub(1))
    }

    /// Frame `i`'s cycle (0-based), where that cycle is, its leg, the trace sample shown and
    /// whether it is in the expansion.
    fn locate(&self, i: usize) -> Option<(usize, CycleAt, &Traced<'a>, &TraceSample, bool)> {
        if i >= self.len {
            return None;
        }
        let k = self
            .cycles
            .partition_point(|c| c.first_frame <= i)
            .checked_sub(1)?;
        let c = self.cycles[k];
        let leg = &self.legs[c.leg];
        let (s, expanding) = leg.sample(i - c.first_frame);
        Some((k, c, leg, s, expanding))
    }

    /// Where the front-plate centroid is on the floor in frame `i` (what `frame(i)` gives as
    /// `front_mm`, without building the robot's shape).
    pub fn front_mm(&self, i: usize) -> Option<[f64; 2]> {
        let (_, c, leg, s, expanding) = self.locate(i)?;
        Some(if expanding {
            world_point(&c.back, s.pose.solved.centroid_mm)
        } else {
            let f = c.back.compose(&leg.expanded_front);
            [f.x_mm, f.y_mm]
        })
    }

    /// Frame `i` (0-based) of the whole crawl, if there is one.
    pub fn frame(&self, i: usize) -> Option<AnimFrame> {
        let (k, c, leg, s, expanding) = self.locate(i)?;
        let shape = RobotShape::from_pose(self.robot, &s.pose, s.left.phi_rad, s.right.phi_rad)
            .with_sliding(!s.left.stuck, !s.right.stuck);
        let expansion_s = leg.expansion_s();
        let in_cycle_s = if expanding {
            s.t_s
        } else {
            2.0 * expansion_s - s.t_s
        };
        let phi_deg = [s.left.phi_rad.to_degrees(), s.right.phi_rad.to_degrees()];
        let back = c.back;
        let (robot, front_mm) = if expanding {
            (
                shape.placed(back, true),
                world_point(&back, s.pose.solved.centroid_mm),
            )
        } else {
            // Contraction: the expansion played backwards with the front plate held where it
            // ended, so the back plate moves instead.
            let front_world = back.compose(&leg.expanded_front);
            let b = front_world.compose(&front_pose(s).inverse());
            (shape.placed(b, false), [front_world.x_mm, front_world.y_mm])
        };
        Some(AnimFrame {
            robot,
            front_mm,
            t_s: c.start_s + in_cycle_s,
            phi_deg,
            cycle: k + 1,
            step: schedule_step(phi_deg, leg.end_deg, leg.leg.steps),
            of: leg.leg.label.clone().map(|l| (self.cycles.len(), l)),
        })
    }

    /// Duration of one expansion (and of one contraction) of the first kind of cycle, s.
    pub fn expansion_s(&self) -> f64 {
        self.legs.first().map_or(0.0, Traced::expansion_s)
    }
    /// The frames nearest to 0, `dt_s`, 2 `dt_s`, … up to the end (and the last frame): a
    /// uniform clock over a route, whose cycles' samples do not line up with it (each
    /// expansion's last instant is a sample of its own).
    pub fn clock(&self, dt_s: f64) -> Vec<usize> {
        let total = self.duration_s();
        let n = crate::model::robot::sample_count(total, dt_s).min(self.len.max(1) * 4);
        (0..n)
            .map(|k| self.frame_at((k as f64 * dt_s).min(total)))
            .collect()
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
            let robot = i.is_multiple_of(4) || i + 1 == self.len();
            self.add_to_bounds(i, &mut bounds, &mut scratch, robot);
        }
        bounds
    }

    /// Adds what frame `i` contributes to `view_bounds`: the front plate's position, and the
    /// robot where `robot` (`view_bounds` asks for it in every fourth frame and the last).
    pub fn add_to_bounds(&self, i: usize, bounds: &mut Bounds, scratch: &mut Scratch, robot: bool) {
        let Some(f) = self.frame(i) else {
            return;
        };
        bounds.add(Vec3::new(f.front_mm[0] as f32, f.front_mm[1] as f32, 0.0));
        if robot {
            let data = scratch.build(f.robot);
            *bounds = bounds.union(&data.robot_bounds.unwrap_or(Bounds::EMPTY));
        }
    }
}

/// The legs of a route's primitives, each expansion traced every `dt_s` and named by its
/// primitive.
pub fn primitive_legs(
    robot: &Robot,
    prims: &[crate::model::plan::Primitive],
    dt_s: f64,
) -> Result<Vec<Leg<'static>>, TowerError> {
    prims
        .iter()
        .map(|p| {
            Ok(Leg {
                rows: robot.trace(&p.schedule_rad(), dt_s)?.into(),
                steps: p.targets_deg.len(),
                label: Some(p.label().into()),
                exact: Some(Exact::of(p)),
            })
        })
        .collect()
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
