//! The model's answer to what the window (or a test, or a browser shell) asks: a pure function
//! of the request — no threads, no clock — so every caller computes the same thing. The
//! simulation thread (`crate::sim`) only schedules it and times it.

use crate::model::params::{ParamError, Params};
use crate::model::robot::{
    DesignMetrics, FloorPose, GAIT_STEPS, Gait, PosePair, Robot, RobotPose, TraceSample,
};
use crate::model::timeline::{Cycles, TIMELINE_DT_S};
use crate::model::tower::TowerError;

/// What is asked.
#[derive(Debug, Clone, PartialEq)]
pub struct Inputs {
    pub params: Params,
    /// Servo angles φL, φR, degrees (both servos driven from rest to them).
    pub phi_l_deg: f64,
    pub phi_r_deg: f64,
    /// The gait to play and crawl with, and how many crawl cycles (as [`Cycles`] allows).
    pub gait: Gait,
    pub cycles: usize,
}

impl Default for Inputs {
    fn default() -> Self {
        Inputs {
            params: Params::defaults(),
            phi_l_deg: 0.0,
            phi_r_deg: 0.0,
            gait: Gait::Left,
            cycles: 3,
        }
    }
}

/// Everything the UI and the scene need from one set of inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    pub inputs: Inputs,
    pub robot: Robot,
    /// Both servos from rest to (φL, φR): dynamic and kinematic poses.
    pub pose: PosePair,
    /// Servo torque demand of each tower at the end of that move, N·mm.
    pub torque_nmm: [f64; 2],
    /// Path of the front-plate centroid on the way to the pose, mm (back plate frame).
    pub pose_path_mm: Vec<[f64; 2]>,
    /// The gait's steps 0..=4 (stop-and-stare), dynamic and kinematic.
    pub gait_table: Vec<PosePair>,
    /// The gait's expansion sampled every [`TIMELINE_DT_S`] (and at its end).
    pub timeline: Vec<TraceSample>,
    /// Back-plate poses on the floor after each of the crawl cycles.
    pub floor_path: Vec<FloorPose>,
    /// D, ψ, ρ, κ of the design.
    pub metrics: DesignMetrics,
}

/// Why a request has no answer: the message the CLI prints, and the controls it is about
/// (`section.key` parameters, or `phi_l`, `phi_r`, `cycles`).
#[derive(Debug, Clone, PartialEq)]
pub struct AnswerError {
    pub message: String,
    pub fields: Vec<String>,
}

impl From<&ParamError> for AnswerError {
    fn from(e: &ParamError) -> Self {
        AnswerError {
            message: e.to_string(),
            fields: e.fields(),
        }
    }
}

impl From<TowerError> for AnswerError {
    fn from(e: TowerError) -> Self {
        AnswerError {
            message: e.to_string(),
            fields: e.fields().iter().map(|s| s.to_string()).collect(),
        }
    }
}

impl Answer {
    /// Length of the crawl played back (N cycles of expansion and contraction), s.
    pub fn crawl_duration_s(&self) -> f64 {
        let expansion = self.timeline.last().map_or(0.0, |r| r.t_s);
        2.0 * expansion * self.inputs.cycles as f64
    }

    /// Where the front-plate centroid goes over the crawl cycles when each expands to
    /// `expanded`: the rest position and the position after each cycle (floor frame, mm).
    pub fn front_path_mm(&self, expanded: &RobotPose) -> Vec<[f64; 2]> {
        let rest_front = FloorPose {
            x_mm: 0.0,
            y_mm: self.robot.settled_length_mm(),
            heading_rad: 0.0,
        };
        let front = |b: FloorPose| {
            let f = b.compose(&rest_front);
            [f.x_mm, f.y_mm]
        };
        std::iter::once(FloorPose::IDENTITY)
            .chain(
                FloorPose::IDENTITY
                    .repeated(self.robot.cycle_transform(expanded), self.inputs.cycles),
            )
            .map(front)
            .collect()
    }
}

/// The model's answer to `inputs`, or why there is none. `superseded` is asked between stages;
/// when it returns true the work is abandoned (`Ok(None)`).
pub fn compute(
    inputs: &Inputs,
    superseded: &dyn Fn() -> bool,
) -> Result<Option<Answer>, AnswerError> {
    inputs
        .params
        .validate()
        .map_err(|e| AnswerError::from(&e))?;
    let robot = Robot::new(&inputs.params);
    let servo = |name: &str, v: f64| {
        robot.servo_rad(name, v).map_err(|e| AnswerError {
            message: e.to_string(),
            fields: vec![name.into()],
        })
    };
    let (l, r) = (
        servo("phi_l", inputs.phi_l_deg)?,
        servo("phi_r", inputs.phi_r_deg)?,
    );
    let cycles = Cycles::new(inputs.cycles).map_err(|e| AnswerError {
        message: e.to_string(),
        fields: vec!["cycles".into()],
    })?;
    // The pose first: it is what a dragged slider shows.
    let to_pose = robot.simulate(&[(l, r)])?;
    let (sl, sr) = &to_pose.states[0];
    let pose = PosePair {
        dynamic: robot.pose(&robot.tower.cells(sl), &robot.tower.cells(sr), None),
        kinematic: robot.kinematic_pose(l, r, None),
    };
    let mut pose_path_mm = Vec::with_capacity(to_pose.sample_count(TIMELINE_DT_S));
    robot.sample_timeline(&to_pose, to_pose.sample_times(TIMELINE_DT_S), |s| {
        pose_path_mm.push(s.pose.solved.centroid_mm)
    });
    let end = to_pose.duration_s;
    let torque_nmm = [&to_pose.left, &to_pose.right].map(|steps| {
        steps
            .last()
            .map_or(0.0, |st| robot.tower.sample(st, end).torque_nmm)
    });
    if superseded() {
        return Ok(None);
    }
    let gait_table = robot.gait(inputs.gait)?;
    let gait_timeline = robot.simulate(&inputs.gait.schedule_rad())?;
    let mut timeline = Vec::with_capacity(gait_timeline.sample_count(TIMELINE_DT_S));
    robot.sample_timeline(
        &gait_timeline,
        gait_timeline.sample_times(TIMELINE_DT_S),
        |s| timeline.push(s),
    );
    if superseded() {
        return Ok(None);
    }
    let floor_path = FloorPose::IDENTITY
        .repeated(
            robot.cycle_transform(&gait_table[GAIT_STEPS].dynamic),
            cycles.get(),
        )
        .collect();
    let metrics = robot.metrics()?;
    Ok(Some(Answer {
        inputs: inputs.clone(),
        robot,
        pose,
        torque_nmm,
        pose_path_mm,
        gait_table,
        timeline,
        floor_path,
        metrics,
    }))
}
