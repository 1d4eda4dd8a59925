//! What the window's drive and plan ask of the simulation thread, and what it answers: the
//! primitives a design can crawl (a table of final angles, reduced to the planner's actions,
//! each expansion traced for playback), and a plan to a goal around obstacles. Pure
//! functions; the thread schedules them (`Stage::Drive`), latest request wins.

use crate::model::params::Params;
use crate::model::plan::{
    Footprint, Goal, Limits, Obstacle, Plan, PlanError, Primitive, Schedule, actions, plan,
};
use crate::model::robot::{FloorPose, Robot, TraceSample};
use crate::model::timeline::TIMELINE_DT_S;

/// Final angles per servo of the table the window's actions are chosen from (as `peri plan
/// --grid`'s default).
pub const DRIVE_GRID: usize = 16;
/// Turning cycles each way (as `peri plan --turns`' default).
pub const DRIVE_TURNS: usize = 4;

/// What the drive needs computed.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveRequest {
    pub schedule: Schedule,
    pub grid: usize,
    pub turns: usize,
    /// A plan wanted to this goal around these obstacles.
    pub plan: Option<PlanQuery>,
}

/// A plan asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanQuery {
    pub goal: Goal,
    pub obstacles: Vec<Obstacle>,
    pub max_cycles: usize,
}

/// The primitives of a design the drive and the planner use.
#[derive(Debug, Clone)]
pub struct Actions {
    pub params: Params,
    pub schedule: Schedule,
    pub grid: usize,
    pub turns: usize,
    /// The straightest cycle first, then turns left and right (`plan::actions`).
    pub prims: Vec<Primitive>,
    /// Each primitive's expansion sampled every `TIMELINE_DT_S`, for playback.
    pub rows: Vec<Vec<TraceSample>>,
    pub foot: Footprint,
    /// The design's robot (its crawl is built from it).
    pub robot: Robot,
    /// How long the table and the traces took, s.
    pub compute_s: f64,
}

impl Actions {
    /// Whether these are the actions `req` asks for of `params`.
    pub fn answers(&self, params: &Params, req: &DriveRequest) -> bool {
        self.params == *params
            && self.schedule == req.schedule
            && self.grid == req.grid
            && self.turns == req.turns
    }

    /// The action a drive key picks: `turn` = 0 for the straightest cycle, k > 0 for the k-th
    /// turn left (of `turns`), k < 0 right: the primitive whose heading change is nearest to
    /// k / turns of the largest turn, the straightest if there is none that way.
    pub fn pick(&self, turn: i32) -> Option<usize> {
        let max = self
            .prims
            .iter()
            .map(|p| p.heading_rad().abs())
            .fold(0.0, f64::max);
        let want = max * turn as f64 / self.turns.max(1) as f64;
        let side = |p: &Primitive| match turn.signum() {
            0 => true,
            s => p.heading_rad() * s as f64 > 0.0,
        };
        self.prims
            .iter()
            .enumerate()
            .filter(|(_, p)| side(p))
            .min_by(|(_, a), (_, b)| {
                (a.heading_rad() - want)
                    .abs()
                    .total_cmp(&(b.heading_rad() - want).abs())
            })
            .map(|(k, _)| k)
            .or((!self.prims.is_empty()).then_some(0))
    }
}

/// The actions of `params` as `req` asks (the same primitives `peri plan` plans with);
/// `Ok(None)` if `cancel()` became true.
pub fn compute_actions(
    params: &Params,
    req: &DriveRequest,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<Option<Actions>, String> {
    let t0 = web_time::Instant::now();
    params.validate().map_err(|e| e.to_string())?;
    let robot = Robot::new(params);
    let Some(table) = robot
        .primitive_table(req.grid, req.schedule, cancel)
        .map_err(|e| e.to_string())?
    else {
        return Ok(None);
    };
    let prims = actions(&table, req.turns);
    let mut rows = Vec::with_capacity(prims.len());
    for p in &prims {
        if cancel() {
            return Ok(None);
        }
        rows.push(
            robot
                .trace(&p.schedule_rad(), TIMELINE_DT_S)
                .map_err(|e| e.to_string())?,
        );
    }
    Ok(Some(Actions {
        params: params.clone(),
        schedule: req.schedule,
        grid: req.grid,
        turns: req.turns,
        prims,
        rows,
        foot: Footprint::of(&robot),
        robot,
        compute_s: t0.elapsed().as_secs_f64(),
    }))
}

/// A plan's outcome: the query it answers, the plan or why there is none, and its time.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    pub query: PlanQuery,
    pub plan: Result<Plan, PlanError>,
    pub compute_s: f64,
}

/// Plans `q` with `actions` from the origin, as `peri plan` does.
pub fn compute_plan(actions: &Actions, q: &PlanQuery, cancel: &dyn Fn() -> bool) -> PlanOutcome {
    let t0 = web_time::Instant::now();
    let limits = Limits {
        max_cycles: q.max_cycles,
        ..Limits::default()
    };
    let plan = plan(
        FloorPose::IDENTITY,
        &q.goal,
        &q.obstacles,
        &actions.prims,
        &actions.foot,
        &limits,
        cancel,
    );
    PlanOutcome {
        query: q.clone(),
        plan,
        compute_s: t0.elapsed().as_secs_f64(),
    }
}

/// What the thread published for the drive: the newest actions, and the newest plan of them.
#[derive(Debug, Clone)]
pub struct DriveSnapshot {
    pub version: u64,
    pub actions: Result<std::sync::Arc<Actions>, String>,
    /// The plan of these actions, if one was asked for (`None` while it is computed).
    pub plan: Option<std::sync::Arc<PlanOutcome>>,
}
