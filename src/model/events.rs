//! What happens in each step of a design's two tower runs, and where along a one-parameter sweep
//! the design metrics jump and which of these events changes there (docs/model.md §7).
//!
//! A design's metrics come from two tower runs (§7): the *fast* tower (servo targets 50°, 100°,
//! 150°, 200°: both towers of the forward gait and the right tower of the left gait) and the
//! *slow* tower (25°, 50°, 75°, 100°: the left tower of the left gait). The event signature of a
//! run step says which cell is active at its end, which cells were handed over during it and
//! how (after their snap or part-way, with the plate held or still sliding), whether the plate
//! was held by the feet when the servo stopped, whether the twist folded, whether the tower is
//! fully deployed; for the left gait, whether the vector loop closes. Everything is read from
//! the states and the recorded steps the runs produce; nothing here changes how they are
//! integrated.

use super::drive::free_twist_summary;
use super::ode::Tolerances;
use super::params::{CELLS_PER_TOWER, Params};
use super::robot::{DesignMetrics, GAIT_STEPS, Gait, Robot};
use super::tower::{TowerError, TowerState, TraceStep};
use rayon::prelude::*;

/// A move of θ* larger than this between consecutive recorded states is a fold of the twist
/// (the tower's own criterion, docs/model.md §3).
const FOLD_RAD: f64 = 0.2;

/// A loop closed to less than this is closed (it closes to rounding wherever it can), mm.
pub const LOOP_CLOSED_MM: f64 = 1e-6;

/// Closed loops whose middle links differ in heading by more than this across a narrow
/// bracket are on different roots of the loop equation, rad.
const BRANCH_RAD: f64 = 0.01;

/// A plate faster than this at a hand-over carries momentum into the next cell, mm/s.
const SLIDING_MM_S: f64 = 1e-9;

/// One cell handed over during a run step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandOver {
    /// Cell number 1..=6.
    pub cell: usize,
    /// Its extension when frozen, mm.
    pub ext_mm: f64,
    /// It had passed its snap-through extension (the energy maximum of the free-twist curve,
    /// §2) when it was handed over: it completed its snap within its range.
    pub snapped: bool,
    /// The plate was still sliding at the hand-over, so its momentum goes into the next cell.
    pub sliding: bool,
}

/// What happened in one step of a tower run.
#[derive(Debug, Clone, PartialEq)]
pub struct StepEvents {
    /// Servo target of the step, degrees.
    pub target_deg: f64,
    /// Active cell number 1..=6 at the end of the step, 0 when every cell is handed over.
    pub active_cell: usize,
    /// The active cell's extension at the end of the step, mm (0 when none is active).
    pub active_ext_mm: f64,
    /// The active cell has passed its snap-through extension at the end of the step.
    pub active_snapped: bool,
    /// The cells handed over during the step, in order.
    pub hand_overs: Vec<HandOver>,
    /// How often the plate started to slide during the step.
    pub slips: usize,
    /// How often the twist θ* jumped at a fold (§3).
    pub folds: usize,
    /// The feet held the plate when the servo stopped: the step ended in a stall (the drive
    /// spring wound up without moving the plate).
    pub held_at_stop: bool,
    /// Servo rotation during which the feet held the plate, degrees.
    pub held_deg: f64,
    /// Every cell is handed over: the tower is fully deployed and rigid.
    pub deployed: bool,
}

/// The event signature of a design: each step of its fast and slow tower runs, and whether the
/// vector loop of each left-gait step closes.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignEvents {
    /// The fast tower (50° steps): the forward gait and the left gait's right tower.
    pub fast: Vec<StepEvents>,
    /// The slow tower (25° steps): the left gait's left tower.
    pub slow: Vec<StepEvents>,
    /// Closure error of the left gait's loop after each step, mm.
    pub loop_residual_mm: Vec<f64>,
    /// Heading of the middle links β of the left gait's loop after each step, rad.
    pub loop_beta_rad: Vec<f64>,
}

/// Which of the two tower runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Run {
    Fast,
    Slow,
}

impl Run {
    pub fn name(self) -> &'static str {
        match self {
            Run::Fast => "fast tower",
            Run::Slow => "slow tower",
        }
    }
}

/// The kind of event that differs between two signatures, in the order in which a change is
/// named (the first is the one a jump is labelled by).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EventKind {
    /// A different number of cells handed over: another cell active at the end of the step.
    ActiveCell,
    /// A cell handed over after its snap in one, part-way in the other.
    Snap,
    /// The plate still sliding at a hand-over (momentum into the next cell) in one, held in the
    /// other.
    Momentum,
    /// The feet hold the plate when the servo stops (a stall) in one, not in the other.
    Stall,
    /// The twist folds a different number of times.
    Fold,
    /// The tower fully deployed in one, not in the other.
    Deployed,
    /// The active cell past its snap-through extension at the end of the step in one only.
    ActiveSnap,
    /// The plate starts to slide a different number of times.
    Slips,
    /// The vector loop closes in one, not in the other.
    Loop,
    /// The loop closes in both on different roots, or closes in neither with its nearest
    /// admissible pose at another minimum: its middle links at another heading.
    LoopBranch,
}

impl EventKind {
    /// A short name for a figure's mark.
    pub fn short(self) -> &'static str {
        match self {
            EventKind::ActiveCell => "hand-over",
            EventKind::Snap => "snap",
            EventKind::Momentum => "momentum",
            EventKind::Stall => "stall",
            EventKind::Fold => "fold",
            EventKind::Deployed => "deployed",
            EventKind::ActiveSnap => "active snap",
            EventKind::Slips => "slip",
            EventKind::Loop => "loop",
            EventKind::LoopBranch => "loop branch",
        }
    }
}

/// One difference between the signatures below and above a point of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct EventChange {
    /// The tower run it is in (none for the vector loop).
    pub run: Option<Run>,
    /// Step 1..=4 of the run (or of the left gait).
    pub step: usize,
    pub kind: EventKind,
    /// What happens below and above.
    pub below: String,
    pub above: String,
}

impl EventChange {
    /// E.g. "slow tower step 3: cell 2 handed over part-way → cell 2 handed over after its
    /// snap".
    pub fn label(&self) -> String {
        format!("{}: {} → {}", self.place(), self.below, self.above)
    }

    /// Where it is: "slow tower step 3", "left gait step 4" (the loop).
    pub fn place(&self) -> String {
        let run = self.run.map_or("left gait", Run::name);
        format!("{run} step {}", self.step)
    }

    /// E.g. "snap (slow 3)": the kind, the run and the step.
    pub fn short(&self) -> String {
        let run = match self.run {
            Some(Run::Fast) => "fast",
            Some(Run::Slow) => "slow",
            None => "left gait",
        };
        format!("{} ({run} {})", self.kind.short(), self.step)
    }
}

/// The signature of one tower run through `targets` (rad), from the settled rest.
pub fn run_events(robot: &Robot, targets: &[f64]) -> Result<Vec<StepEvents>, TowerError> {
    Ok(traced_run(robot, snap_extension(robot), targets)?.1)
}

/// A tower run with its states after each step and each step's events.
fn traced_run(
    robot: &Robot,
    snap_ext: f64,
    targets: &[f64],
) -> Result<(Vec<TowerState>, Vec<StepEvents>), TowerError> {
    let tower = &robot.tower;
    let mut s = tower.rest_state()?;
    let mut states = Vec::with_capacity(targets.len());
    let mut events = Vec::with_capacity(targets.len());
    let mut trace: Vec<TraceStep> = Vec::new();
    for &target in targets {
        let before = s.clone();
        trace.clear();
        tower.advance(&mut s, target, Some(&mut trace))?;
        events.push(step_events(robot, snap_ext, &before, &s, &trace, target));
        states.push(s.clone());
    }
    Ok((states, events))
}

/// The events of one move from `before` to `after` with its recorded steps.
fn step_events(
    robot: &Robot,
    snap_ext: f64,
    before: &TowerState,
    after: &TowerState,
    trace: &[TraceStep],
    target: f64,
) -> StepEvents {
    let tower = &robot.tower;
    let order = tower.order;
    let t_stop = before.t_s + (target - before.phi_rad).max(0.0) / tower.omega_rad_s;
    let hand_overs = (before.pos..after.pos.min(CELLS_PER_TOWER))
        .map(|p| {
            let c = order[p];
            let ext_mm = after.frozen_ext_mm[c];
            // The plate's state just before the hand-over: the last recorded step of that cell.
            let sliding = trace
                .iter()
                .rev()
                .find(|ts| ts.pos == p)
                .is_some_and(|ts| !ts.stuck && ts.step.y1[1] > SLIDING_MM_S);
            HandOver {
                cell: c + 1,
                ext_mm,
                snapped: ext_mm >= snap_ext,
                sliding,
            }
        })
        .collect();
    let mut slips = 0;
    let mut folds = 0;
    let mut held_rad = 0.0;
    let mut was_stuck = before.stuck;
    let mut prev: Option<&TraceStep> = None;
    for ts in trace {
        if was_stuck && !ts.stuck {
            slips += 1;
        }
        was_stuck = ts.stuck;
        if ts.stuck {
            let (a, b) = (ts.step.t0.min(t_stop), ts.step.t1().min(t_stop));
            held_rad += (ts.servo.phi(b) - ts.servo.phi(a)).max(0.0);
        }
        if let Some(p) = prev
            && p.pos == ts.pos
            && (ts.theta_ref - p.theta_ref).abs() > FOLD_RAD
        {
            folds += 1;
        }
        prev = Some(ts);
    }
    if let Some(p) = prev
        && p.pos == after.pos
        && after.pos < CELLS_PER_TOWER
        && (after.theta_ref - p.theta_ref).abs() > FOLD_RAD
    {
        folds += 1;
    }
    // The recorded step in which the servo stopped: the last one starting before it.
    let held_at_stop = if t_stop > before.t_s {
        trace
            .iter()
            .rev()
            .find(|ts| ts.step.t0 < t_stop)
            .is_none_or(|ts| ts.stuck)
    } else {
        before.stuck
    };
    let (active_cell, active_ext_mm) = if after.pos < CELLS_PER_TOWER {
        (order[after.pos] + 1, after.x[0] - after.frozen_mm)
    } else {
        (0, 0.0)
    };
    StepEvents {
        target_deg: target.to_degrees(),
        active_cell,
        active_ext_mm,
        active_snapped: active_cell > 0 && active_ext_mm >= snap_ext,
        hand_overs,
        slips,
        folds,
        held_at_stop,
        held_deg: held_rad.to_degrees(),
        deployed: after.pos >= CELLS_PER_TOWER,
    }
}

/// The event signature of a design (the runs behind [`Robot::metrics`]).
pub fn design_events(robot: &Robot) -> Result<DesignEvents, TowerError> {
    design_events_at(robot, snap_extension(robot))
}

/// A cell's snap-through extension: where its free-twist force crosses zero, H_snap − H1, mm.
fn snap_extension(robot: &Robot) -> f64 {
    let cell = robot.tower.cell();
    free_twist_summary(cell).snap_height_mm - cell.h1_mm
}

/// As [`design_events`], with the cell's snap-through extension known.
fn design_events_at(robot: &Robot, snap_ext: f64) -> Result<DesignEvents, TowerError> {
    let (slow_t, fast_t): (Vec<f64>, Vec<f64>) = Gait::Left.schedule_rad().into_iter().unzip();
    let (fast_s, fast) = traced_run(robot, snap_ext, &fast_t)?;
    let (slow_s, slow) = traced_run(robot, snap_ext, &slow_t)?;
    let tower = &robot.tower;
    let rest = tower.cells(&tower.rest_state()?);
    let mut prev = robot.pose(&rest, &rest, None);
    let mut loop_residual_mm = Vec::with_capacity(GAIT_STEPS);
    let mut loop_beta_rad = Vec::with_capacity(GAIT_STEPS);
    for (l, r) in slow_s.iter().zip(&fast_s) {
        prev = robot.pose(&tower.cells(l), &tower.cells(r), Some(&prev));
        loop_residual_mm.push(prev.residual_mm);
        loop_beta_rad.push(prev.beta_rad);
    }
    Ok(DesignEvents {
        fast,
        slow,
        loop_residual_mm,
        loop_beta_rad,
    })
}

fn cells(h: &[HandOver]) -> String {
    let list: Vec<String> = h.iter().map(|h| h.cell.to_string()).collect();
    match list.len() {
        0 => "no cell handed over".into(),
        1 => format!("cell {} handed over", list[0]),
        _ => format!("cells {} handed over", list.join(", ")),
    }
}

fn active(s: &StepEvents) -> String {
    if s.deployed {
        "every cell handed over".into()
    } else {
        format!("cell {} active", s.active_cell)
    }
}

/// The differences between the events of two steps of the same run.
fn step_changes(run: Run, step: usize, a: &StepEvents, b: &StepEvents, out: &mut Vec<EventChange>) {
    let mut push = |kind, below: String, above: String| {
        out.push(EventChange {
            run: Some(run),
            step,
            kind,
            below,
            above,
        })
    };
    if a.active_cell != b.active_cell || a.hand_overs.len() != b.hand_overs.len() {
        push(
            EventKind::ActiveCell,
            format!("{}, {}", cells(&a.hand_overs), active(a)),
            format!("{}, {}", cells(&b.hand_overs), active(b)),
        );
    }
    for (ha, hb) in a.hand_overs.iter().zip(&b.hand_overs) {
        let how = |h: &HandOver| {
            if h.snapped {
                format!(
                    "cell {} handed over after its snap ({:.2} mm)",
                    h.cell, h.ext_mm
                )
            } else {
                format!("cell {} handed over part-way ({:.2} mm)", h.cell, h.ext_mm)
            }
        };
        if ha.cell == hb.cell && ha.snapped != hb.snapped {
            push(EventKind::Snap, how(ha), how(hb));
        }
        let moving = |h: &HandOver| {
            if h.sliding {
                format!("plate sliding at cell {}'s hand-over", h.cell)
            } else {
                format!("plate held at cell {}'s hand-over", h.cell)
            }
        };
        if ha.cell == hb.cell && ha.sliding != hb.sliding {
            push(EventKind::Momentum, moving(ha), moving(hb));
        }
    }
    let held = |s: &StepEvents| {
        if s.held_at_stop {
            "plate held when the servo stops".to_string()
        } else {
            "plate sliding when the servo stops".to_string()
        }
    };
    if a.held_at_stop != b.held_at_stop {
        push(EventKind::Stall, held(a), held(b));
    }
    if a.folds != b.folds {
        push(
            EventKind::Fold,
            format!("{} twist folds", a.folds),
            format!("{} twist folds", b.folds),
        );
    }
    if a.deployed != b.deployed {
        push(EventKind::Deployed, active(a), active(b));
    }
    let snapped = |s: &StepEvents| {
        if s.active_snapped {
            format!(
                "cell {} past its snap ({:.2} mm)",
                s.active_cell, s.active_ext_mm
            )
        } else {
            format!(
                "cell {} short of its snap ({:.2} mm)",
                s.active_cell, s.active_ext_mm
            )
        }
    };
    if a.active_cell == b.active_cell && a.active_cell > 0 && a.active_snapped != b.active_snapped {
        push(EventKind::ActiveSnap, snapped(a), snapped(b));
    }
    if a.slips != b.slips {
        push(
            EventKind::Slips,
            format!("plate starts sliding {} times", a.slips),
            format!("plate starts sliding {} times", b.slips),
        );
    }
}

impl DesignEvents {
    /// Every difference from `above`'s signature, run by run and step by step; the earliest
    /// step of each run first, and within a step in the order of [`EventKind`].
    pub fn changes(&self, above: &DesignEvents) -> Vec<EventChange> {
        let mut out = Vec::new();
        for (run, a, b) in [
            (Run::Fast, &self.fast, &above.fast),
            (Run::Slow, &self.slow, &above.slow),
        ] {
            for (k, (sa, sb)) in a.iter().zip(b).enumerate() {
                step_changes(run, k + 1, sa, sb, &mut out);
            }
        }
        let towers_alike = out.is_empty();
        for (k, (&ra, &rb)) in self
            .loop_residual_mm
            .iter()
            .zip(&above.loop_residual_mm)
            .enumerate()
        {
            let closed = |r: f64| r <= LOOP_CLOSED_MM;
            let beta = |e: &DesignEvents| e.loop_beta_rad.get(k).copied().unwrap_or(f64::NAN);
            let (ba, bb) = (beta(self), beta(above));
            // With the same tower events on both sides the links hardly differ, and a closed
            // loop whose middle links swing is on another root.
            // Where it does not close, its nearest admissible pose may move to another minimum.
            if towers_alike && closed(ra) == closed(rb) && (ba - bb).abs() > BRANCH_RAD {
                let what = |b: f64| {
                    if closed(ra) {
                        format!("the loop closes with β = {:.2}°", b.to_degrees())
                    } else {
                        format!("the loop's nearest pose has β = {:.2}°", b.to_degrees())
                    }
                };
                out.push(EventChange {
                    run: None,
                    step: k + 1,
                    kind: EventKind::LoopBranch,
                    below: what(ba),
                    above: what(bb),
                });
            }
            if closed(ra) != closed(rb) {
                let what = |r: f64, b: f64| {
                    if closed(r) {
                        format!("the loop closes (β = {:.2}°)", b.to_degrees())
                    } else {
                        format!(
                            "the loop does not close ({r:.3} mm, β = {:.2}°)",
                            b.to_degrees()
                        )
                    }
                };
                out.push(EventChange {
                    run: None,
                    step: k + 1,
                    kind: EventKind::Loop,
                    below: what(ra, ba),
                    above: what(rb, bb),
                });
            }
        }
        out
    }
}

/// The change a jump is labelled by: of the earliest step where the signatures differ (later
/// steps differ in consequence), the first in the order of [`EventKind`]; the run that moves the
/// metric first (the fast run for D, which only it decides).
pub fn leading(changes: &[EventChange], metric: Metric) -> Option<&EventChange> {
    let relevant = |c: &&EventChange| match metric {
        Metric::Forward => c.run == Some(Run::Fast),
        Metric::Curvature => true,
    };
    changes
        .iter()
        .filter(relevant)
        .min_by_key(|c| (c.step, c.kind, c.run != Some(Run::Slow)))
}

/// A design metric a sweep is audited for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Forward locomotion D, mm.
    Forward,
    /// Turning curvature κ, 1/m.
    Curvature,
}

impl Metric {
    pub fn of(self, m: &DesignMetrics) -> f64 {
        match self {
            Metric::Forward => m.forward_mm,
            Metric::Curvature => m.curvature_per_m,
        }
    }

    pub fn symbol(self) -> &'static str {
        match self {
            Metric::Forward => "D",
            Metric::Curvature => "κ",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Metric::Forward => "mm",
            Metric::Curvature => "1/m",
        }
    }

    /// The smallest step between neighbours that counts as a jump at all (well above the
    /// integrator's tolerance): 0.05 mm of D, 0.1 1/m of κ.
    fn floor(self) -> f64 {
        match self {
            Metric::Forward => 0.05,
            Metric::Curvature => 0.1,
        }
    }
}

/// A place along a sweep where a metric changes much faster than around it.
#[derive(Debug, Clone, PartialEq)]
pub struct Jump {
    pub metric: Metric,
    /// The bracket it was narrowed to: the parameter values on either side.
    pub below: f64,
    pub above: f64,
    /// The metric there.
    pub value_below: f64,
    pub value_above: f64,
    /// The step between the sweep's neighbours where it was found.
    pub step_found: f64,
    /// The step stayed as the bracket was narrowed: a discontinuity, not a steep stretch.
    pub discontinuous: bool,
    /// What differs between the signatures at the bracket's ends.
    pub changes: Vec<EventChange>,
}

impl Jump {
    /// Where it is: the middle of the bracket.
    pub fn at(&self) -> f64 {
        0.5 * (self.below + self.above)
    }

    /// The step across the bracket.
    pub fn size(&self) -> f64 {
        self.value_above - self.value_below
    }

    /// The change the jump is labelled by.
    pub fn leading(&self) -> Option<&EventChange> {
        leading(&self.changes, self.metric)
    }

    /// E.g. "κ −4.03 1/m: snap (slow 3)".
    pub fn label(&self) -> String {
        let what = self
            .leading()
            .map_or_else(|| "no event changes".to_string(), EventChange::short);
        let kind = if self.discontinuous { "" } else { " (steep)" };
        format!(
            "{} {:+.2} {}{kind}: {what}",
            self.metric.symbol(),
            self.size(),
            self.metric.unit()
        )
    }
}

/// How finely jumps are bracketed: relative to the parameter's value (or a thousandth of the
/// sweep's span, for a value near 0).
pub const BRACKET_REL: f64 = 1e-7;

/// Most candidate steps one sweep refines, of each metric (the largest first), to bound the
/// work: one per 8 designs of the sweep, at least 4 and at most 96.
pub const MAX_CANDIDATES: usize = 96;

/// Most model evaluations spent on refining one candidate step.
const MAX_EVALUATIONS: usize = 240;

/// Neighbours on each side whose steps set the local trend.
const TREND_WINDOW: usize = 8;

/// A step counts as a candidate where it exceeds this many times the local trend (the median
/// step of its neighbours)…
const TREND_FACTOR: f64 = 6.0;

/// … or, where the neighbours scatter as much, this many times the metric's floor.
const TREND_CAP: f64 = 10.0;

/// The neighbour steps of a sweep worth refining: indices i of steps from `values[i]` to
/// `values[i + 1]` where |Δf| exceeds the metric's floor and either 6 × the median |Δf| of the
/// 8 steps on either side (the local trend) or 10 × the floor (where the neighbours scatter as
/// much, as where κ is erratic, every large step is looked at). At most one per 8 designs (at
/// least 4, at most [`MAX_CANDIDATES`]), the largest. Points without metrics are left out (a
/// step touching one is not a candidate).
pub fn candidates(metrics: &[Option<DesignMetrics>], metric: Metric) -> Vec<usize> {
    let f: Vec<Option<f64>> = metrics
        .iter()
        .map(|m| m.as_ref().map(|m| metric.of(m)).filter(|v| v.is_finite()))
        .collect();
    let steps: Vec<Option<f64>> = f
        .windows(2)
        .map(|w| match (w[0], w[1]) {
            (Some(a), Some(b)) => Some((b - a).abs()),
            _ => None,
        })
        .collect();
    let mut out: Vec<usize> = (0..steps.len())
        .filter(|&i| {
            let Some(d) = steps[i] else { return false };
            if d <= metric.floor() {
                return false;
            }
            let lo = i.saturating_sub(TREND_WINDOW);
            let hi = (i + TREND_WINDOW + 1).min(steps.len());
            let mut around: Vec<f64> = (lo..hi)
                .filter(|&j| j != i)
                .filter_map(|j| steps[j])
                .collect();
            if around.is_empty() {
                return true;
            }
            around.sort_by(f64::total_cmp);
            let trend = TREND_FACTOR * around[around.len() / 2];
            d > trend.min(TREND_CAP * metric.floor())
        })
        .collect();
    let most = (metrics.len() / 8).clamp(4, MAX_CANDIDATES);
    if out.len() > most {
        out.sort_by(|&a, &b| steps[b].unwrap_or(0.0).total_cmp(&steps[a].unwrap_or(0.0)));
        out.truncate(most);
        out.sort_unstable();
    }
    out
}

/// The design `base` with `key` = `v`, and its metrics (none where it is not a design or its
/// run fails).
fn metrics_at(base: &Params, key: &str, v: f64, tol: Option<Tolerances>) -> Option<DesignMetrics> {
    robot_at(base, key, v, tol)?.metrics().ok()
}

/// The events of design `base` with `key` = `v`; `snap_ext` the cells' snap-through extension
/// where the swept parameter leaves the cell as it is.
fn events_at(
    base: &Params,
    key: &str,
    v: f64,
    tol: Option<Tolerances>,
    snap_ext: Option<f64>,
) -> Option<DesignEvents> {
    let robot = robot_at(base, key, v, tol)?;
    let snap = snap_ext.unwrap_or_else(|| snap_extension(&robot));
    design_events_at(&robot, snap).ok()
}

/// The robot of design `base` with `key` = `v`, integrated at `tol` if given (the settled rest
/// stays the one at the model's own tolerances).
fn robot_at(base: &Params, key: &str, v: f64, tol: Option<Tolerances>) -> Option<Robot> {
    let p = base.with_value(key, v).ok()?;
    let mut robot = Robot::new(&p);
    if let Some(t) = tol {
        robot.tower.tol = t;
    }
    Some(robot)
}

/// What a candidate step is refined with.
struct Refine<'a> {
    base: &'a Params,
    key: &'a str,
    metric: Metric,
    /// The sweep's width (the scale of the bracket for values near 0).
    span: f64,
    cancel: &'a (dyn Fn() -> bool + Sync),
    evaluations: usize,
    /// Integrator tolerances other than the model's, for a check.
    tol: Option<Tolerances>,
    /// The cells' snap-through extension, where the swept parameter does not change the cell.
    snap_ext: Option<f64>,
}

/// The cells' snap-through extension of every design of a sweep of `key` from `base`, where the
/// parameter is not one of the cell's (then it is the same for all), mm.
fn common_snap(base: &Params, key: &str) -> Option<f64> {
    (!key.starts_with("cell.")).then(|| snap_extension(&Robot::new(base)))
}

impl Refine<'_> {
    fn width(&self, a: f64, b: f64) -> f64 {
        BRACKET_REL * a.abs().max(b.abs()).max(1e-3 * self.span)
    }

    /// The brackets inside [a, b] across which the metric still steps by more than its floor
    /// once they are [`BRACKET_REL`] wide: each half whose step exceeds the floor is halved
    /// again, so every discontinuity inside is found, and a steep but continuous stretch stops
    /// being halved once its halves step by less than the floor. `None` when cancelled.
    fn brackets(
        &mut self,
        (a, fa): (f64, f64),
        (b, fb): (f64, f64),
        out: &mut Vec<[(f64, f64); 2]>,
    ) -> Option<()> {
        if (fb - fa).abs() <= self.metric.floor() {
            return Some(());
        }
        let m = 0.5 * (a + b);
        if b - a <= self.width(a, b) || m <= a || m >= b || self.evaluations >= MAX_EVALUATIONS {
            out.push([(a, fa), (b, fb)]);
            return Some(());
        }
        if (self.cancel)() {
            return None;
        }
        self.evaluations += 1;
        // A point without metrics splits nothing: the bracket stays as it is.
        let Some(fm) = metrics_at(self.base, self.key, m, self.tol).map(|x| self.metric.of(&x))
        else {
            out.push([(a, fa), (b, fb)]);
            return Some(());
        };
        self.brackets((a, fa), (m, fm), out)?;
        self.brackets((m, fm), (b, fb), out)
    }
}

/// The jumps inside one candidate step from `a` to `b` (with the metric there): its
/// discontinuities, or, where none is left once the brackets are narrow, one steep stretch over
/// the whole step.
fn refine(r: &mut Refine, (a, fa): (f64, f64), (b, fb): (f64, f64)) -> Option<Vec<Jump>> {
    let mut found = Vec::new();
    r.brackets((a, fa), (b, fb), &mut found)?;
    let jump = |(lo, flo): (f64, f64), (hi, fhi): (f64, f64), discontinuous: bool| {
        let changes = match (
            events_at(r.base, r.key, lo, r.tol, r.snap_ext),
            events_at(r.base, r.key, hi, r.tol, r.snap_ext),
        ) {
            (Some(ea), Some(eb)) => ea.changes(&eb),
            _ => Vec::new(),
        };
        Jump {
            metric: r.metric,
            below: lo,
            above: hi,
            value_below: flo,
            value_above: fhi,
            step_found: fb - fa,
            discontinuous,
            changes,
        }
    };
    let narrow: Vec<Jump> = found
        .iter()
        .filter(|[(lo, _), (hi, _)]| hi - lo <= r.width(*lo, *hi))
        .map(|&[lo, hi]| jump(lo, hi, true))
        .collect();
    Some(if narrow.is_empty() {
        vec![jump((a, fa), (b, fb), false)]
    } else {
        narrow
    })
}

/// The jumps of D and κ along a sweep of `key` over `values` (increasing) whose metrics are
/// `metrics` (none where a point has none): each candidate step ([`candidates`]) refined by
/// bisection into its discontinuities (or found a steep, continuous stretch) and labelled by
/// the events that differ across it. Candidates are refined in parallel; `cancel` is asked
/// between evaluations (then `None`).
pub fn find_jumps(
    base: &Params,
    key: &str,
    values: &[f64],
    metrics: &[Option<DesignMetrics>],
    cancel: &(dyn Fn() -> bool + Sync),
) -> Option<Vec<Jump>> {
    let span = match (values.first(), values.last()) {
        (Some(a), Some(b)) => (b - a).abs(),
        _ => return Some(Vec::new()),
    };
    let snap_ext = common_snap(base, key);
    let work: Vec<(Metric, usize)> = [Metric::Forward, Metric::Curvature]
        .into_iter()
        .flat_map(|m| candidates(metrics, m).into_iter().map(move |i| (m, i)))
        .collect();
    let jumps: Vec<Option<Vec<Jump>>> = work
        .par_iter()
        .map(|&(metric, i)| {
            let (Some(&va), Some(&vb), Some(Some(ma)), Some(Some(mb))) = (
                values.get(i),
                values.get(i + 1),
                metrics.get(i),
                metrics.get(i + 1),
            ) else {
                return Some(Vec::new());
            };
            // Only an increasing step is a bracket.
            if vb <= va {
                return Some(Vec::new());
            }
            let mut r = Refine {
                base,
                key,
                metric,
                span,
                cancel,
                evaluations: 0,
                tol: None,
                snap_ext,
            };
            refine(&mut r, (va, metric.of(ma)), (vb, metric.of(mb)))
        })
        .collect();
    if cancel() {
        return None;
    }
    let mut out: Vec<Jump> = jumps.into_iter().flatten().flatten().collect();
    out.sort_by(|a, b| a.at().total_cmp(&b.at()));
    Some(out)
}

/// The same jump looked for again with other integrator tolerances (e.g. 1000 times tighter),
/// within `window_rel` of its place: the discontinuities found there. A jump of the model, not
/// of its integration, is found again at nearly the same place with nearly the same size.
pub fn recheck(
    base: &Params,
    key: &str,
    jump: &Jump,
    tol: Tolerances,
    window_rel: f64,
) -> Option<Vec<Jump>> {
    let at = jump.at();
    let half = window_rel * at.abs().max(1e-12);
    let (a, b) = (at - half, at + half);
    let never = || false;
    let mut r = Refine {
        base,
        key,
        metric: jump.metric,
        span: b - a,
        cancel: &never,
        evaluations: 0,
        tol: Some(tol),
        snap_ext: common_snap(base, key),
    };
    let fa = jump.metric.of(&metrics_at(base, key, a, Some(tol))?);
    let fb = jump.metric.of(&metrics_at(base, key, b, Some(tol))?);
    let found = refine(&mut r, (a, fa), (b, fb))?;
    Some(found.into_iter().filter(|j| j.discontinuous).collect())
}
