//! The whole robot: two towers, the vector loop, Table-1 gaits, traces, crawl cycles and the
//! design metrics of docs/model.md §7.

use super::drive::snap_height_mm;
use super::linkage::{LoopPose, solve_loop};
use super::params::{CELLS_PER_TOWER, Params};
use super::tower::{CellSet, TowerError, TowerModel, TowerSample, TowerState, TraceStep};

/// A Table-1 gait (also the CLI's `--preset` value: forward, left, right).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum Gait {
    Forward,
    Left,
    Right,
}

/// A servo angle outside the tower's range (0 to six cells' twist): the servo's name, the
/// angle asked for and the largest allowed, degrees.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{name} = {}: allowed 0..={max_deg:.3} degrees (six cells of {:.3}° each)",
    super::params::fmt_num(*.deg),
    .max_deg / CELLS_PER_TOWER as f64
)]
pub struct ServoRangeError {
    pub name: String,
    pub deg: f64,
    pub max_deg: f64,
}

/// Number of non-rest steps of a Table-1 gait.
pub const GAIT_STEPS: usize = 4;

impl Gait {
    pub const ALL: [Gait; 3] = [Gait::Forward, Gait::Left, Gait::Right];

    pub fn name(self) -> &'static str {
        match self {
            Gait::Forward => "forward",
            Gait::Left => "left",
            Gait::Right => "right",
        }
    }

    pub fn from_name(name: &str) -> Option<Gait> {
        Gait::ALL.into_iter().find(|g| g.name() == name)
    }

    /// Servo angles (φL, φR) of step k = 0..=4, degrees (Table 1).
    pub fn step_deg(self, k: usize) -> (f64, f64) {
        let k = k as f64;
        match self {
            Gait::Forward => (50.0 * k, 50.0 * k),
            Gait::Left => (25.0 * k, 50.0 * k),
            Gait::Right => (50.0 * k, 25.0 * k),
        }
    }

    /// Steps 1..=4 as (φL, φR) in radians.
    pub fn schedule_rad(self) -> Vec<(f64, f64)> {
        (1..=GAIT_STEPS)
            .map(|k| {
                let (l, r) = self.step_deg(k);
                (l.to_radians(), r.to_radians())
            })
            .collect()
    }
}

/// One tower's share of a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TowerPose {
    /// Link lengths r1, r2, r3, mm.
    pub links_mm: [f64; 3],
    /// Extension of cells 1..6, mm.
    pub cells_mm: [f64; CELLS_PER_TOWER],
    /// Twist θ of cells 1..6, rad.
    pub twists_rad: [f64; CELLS_PER_TOWER],
}

/// The robot's pose: front-plate centroid displacement from rest (back plate fixed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotPose {
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_rad: f64,
    pub beta_rad: f64,
    pub residual_mm: f64,
    pub left: TowerPose,
    pub right: TowerPose,
    pub solved: LoopPose,
}

/// A dynamic and a kinematic pose for the same servo angles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosePair {
    pub dynamic: RobotPose,
    pub kinematic: RobotPose,
}

/// One row of a trace: both towers and the plate pose at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceSample {
    pub t_s: f64,
    pub left: TowerSample,
    pub right: TowerSample,
    pub pose: RobotPose,
}

/// A simulated schedule: both towers' recorded steps and their states after each step.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    pub left: Vec<TraceStep>,
    pub right: Vec<TraceStep>,
    /// Both towers' states after each step of the schedule.
    pub states: Vec<(TowerState, TowerState)>,
    /// Simulated time until both plates rest after the last step, s.
    pub duration_s: f64,
}

impl Timeline {
    /// How many samples `sample_times(dt_s)` gives (known before sampling, to bound output).
    pub fn sample_count(&self, dt_s: f64) -> usize {
        sample_count(self.duration_s, dt_s)
    }

    /// 0, dt, 2 dt, … up to the duration, and the final instant.
    pub fn sample_times(&self, dt_s: f64) -> impl Iterator<Item = f64> + use<> {
        let t_end = self.duration_s;
        let n = (t_end / dt_s).floor() as usize;
        let tail = (t_end - n as f64 * dt_s > 1e-12).then_some(t_end);
        (0..=n).map(move |i| i as f64 * dt_s).chain(tail)
    }
}

/// How many samples a run lasting `duration_s` gives at `dt_s`: 0, dt, 2 dt, … and the end if
/// it falls between. Saturates instead of overflowing (a bound checked before any sampling).
pub fn sample_count(duration_s: f64, dt_s: f64) -> usize {
    let n = (duration_s / dt_s).floor();
    if !(n.is_finite() && n < 1e15) {
        return usize::MAX;
    }
    let extra = usize::from(duration_s - n * dt_s > 1e-12);
    (n as usize).saturating_add(1 + extra)
}

/// A planar rigid pose on the floor (mm, rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorPose {
    pub x_mm: f64,
    pub y_mm: f64,
    pub heading_rad: f64,
}

impl FloorPose {
    pub const IDENTITY: FloorPose = FloorPose {
        x_mm: 0.0,
        y_mm: 0.0,
        heading_rad: 0.0,
    };

    /// The inverse transform.
    pub fn inverse(&self) -> FloorPose {
        let (s, c) = self.heading_rad.sin_cos();
        FloorPose {
            x_mm: -(c * self.x_mm + s * self.y_mm),
            y_mm: -(-s * self.x_mm + c * self.y_mm),
            heading_rad: -self.heading_rad,
        }
    }

    /// The poses after 1, 2, …, `cycles` repetitions of the rigid motion `step` (in the moving
    /// frame) from `self`: where the body is after each crawl cycle. The one definition of
    /// "the pose after N cycles".
    pub fn repeated(self, step: FloorPose, cycles: usize) -> impl Iterator<Item = FloorPose> {
        (0..cycles).scan(self, move |pose, _| {
            *pose = pose.compose(&step);
            Some(*pose)
        })
    }

    /// self ∘ other (other expressed in self's frame).
    pub fn compose(&self, other: &FloorPose) -> FloorPose {
        let (s, c) = self.heading_rad.sin_cos();
        FloorPose {
            x_mm: self.x_mm + c * other.x_mm - s * other.y_mm,
            y_mm: self.y_mm + s * other.x_mm + c * other.y_mm,
            heading_rad: self.heading_rad + other.heading_rad,
        }
    }
}

/// The radius of the circular arc that turns by `heading_rad` over a chord of `chord_mm`:
/// chord / (2 sin(|ψ|/2)), mm; infinite without a turn.
pub fn turning_radius_mm(chord_mm: f64, heading_rad: f64) -> f64 {
    let half = (heading_rad.abs() / 2.0).sin();
    if half > 0.0 {
        chord_mm / (2.0 * half)
    } else {
        f64::INFINITY
    }
}

/// Locomotion metrics of one design (docs/model.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignMetrics {
    /// Forward locomotion D per cycle, mm.
    pub forward_mm: f64,
    /// Heading change ψ per cycle of the left gait, rad.
    pub heading_rad: f64,
    /// Turning radius ρ, mm (infinite when ψ = 0).
    pub radius_mm: f64,
    /// Turning curvature κ = 1/ρ, 1/m.
    pub curvature_per_m: f64,
}

/// A loop solve whose residual is above this does not close (docs/model.md §6), mm.
pub const LOOP_CLOSED_MM: f64 = 1e-6;

/// One design evaluation: the metrics and the events behind them (docs/model.md §12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    pub metrics: DesignMetrics,
    /// By position in the deployment order, for each cell the forward gait hands over: whether
    /// it passed its snap-through extension (the free-twist curve's energy maximum) before its
    /// hand-over; `None` for the cells the gait does not reach.
    pub snapped: [Option<bool>; CELLS_PER_TOWER],
    /// In some step of the forward or left gait a tower's plate did not move at all: the drive
    /// never overcame the feet.
    pub stalled: bool,
    /// Some loop solve of the forward or left gait did not close (residual above
    /// [`LOOP_CLOSED_MM`]).
    pub loop_open: bool,
}

/// The assembled model of the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    pub tower: TowerModel,
    pub spacing_mm: f64,
}

impl Robot {
    pub fn new(p: &Params) -> Robot {
        Robot {
            tower: TowerModel::new(p),
            spacing_mm: p.plate.spacing_mm,
        }
    }

    /// Checks a servo angle in degrees against the tower's range (0 to six cells' twist) and
    /// converts it to radians; the error names `name`, the value and the range.
    pub fn servo_rad(&self, name: &str, deg: f64) -> Result<f64, ServoRangeError> {
        let max_deg = self.tower.max_phi().to_degrees();
        if !deg.is_finite() || deg < 0.0 || deg > max_deg + 1e-9 {
            return Err(ServoRangeError {
                name: name.to_string(),
                deg,
                max_deg,
            });
        }
        Ok(deg.to_radians())
    }

    /// Link lengths r_j = 2 H1 + extensions of cells 2j−1 and 2j.
    pub fn links_mm(&self, cells: &[f64; CELLS_PER_TOWER]) -> [f64; 3] {
        let h1 = self.tower.cell().h1_mm;
        [0, 1, 2].map(|j| 2.0 * h1 + cells[2 * j] + cells[2 * j + 1])
    }

    /// Length of a folded tower, mm: the kinematic model's rest.
    pub fn rest_length_mm(&self) -> f64 {
        CELLS_PER_TOWER as f64 * self.tower.cell().h1_mm
    }

    /// Distance of the front-plate centroid from the back plate at the settled rest, mm: the
    /// dynamic model's rest, from which its positions are measured.
    pub fn settled_length_mm(&self) -> f64 {
        self.rest_length_mm() + self.tower.settled_mm()
    }

    /// The dynamic model's pose for two towers' cell extensions: the centroid's displacement
    /// from the settled rest (docs/model.md §5).
    pub fn pose(&self, left: &CellSet, right: &CellSet, prev: Option<&RobotPose>) -> RobotPose {
        self.pose_from(self.settled_length_mm(), left, right, prev)
    }

    /// Solves the loop for two towers' cell extensions; positions from a centroid at `rest_mm`
    /// ahead of the back plate.
    fn pose_from(
        &self,
        rest_mm: f64,
        left: &CellSet,
        right: &CellSet,
        prev: Option<&RobotPose>,
    ) -> RobotPose {
        let (ll, lr) = (self.links_mm(&left.ext_mm), self.links_mm(&right.ext_mm));
        let solved = solve_loop(
            self.spacing_mm,
            ll,
            lr,
            prev.map(|p| (p.beta_rad, p.heading_rad)),
        );
        RobotPose {
            x_mm: solved.centroid_mm[0],
            y_mm: solved.centroid_mm[1] - rest_mm,
            heading_rad: solved.psi_rad,
            beta_rad: solved.beta_rad,
            residual_mm: solved.residual_mm,
            left: TowerPose {
                links_mm: ll,
                cells_mm: left.ext_mm,
                twists_rad: left.twist_rad,
            },
            right: TowerPose {
                links_mm: lr,
                cells_mm: right.ext_mm,
                twists_rad: right.twist_rad,
            },
            solved,
        }
    }

    /// Kinematic pose at servo angles (rad).
    pub fn kinematic_pose(&self, phi_l: f64, phi_r: f64, prev: Option<&RobotPose>) -> RobotPose {
        let t = &self.tower;
        self.pose_from(
            self.rest_length_mm(),
            &t.kinematic_cells(phi_l),
            &t.kinematic_cells(phi_r),
            prev,
        )
    }

    /// Drives both servos from rest straight to (φL, φR) and holds until the plate rests.
    pub fn pose_pair(&self, phi_l: f64, phi_r: f64) -> Result<PosePair, TowerError> {
        let t = &self.tower;
        let mut l = t.rest_state()?;
        let mut r = l.clone();
        t.advance(&mut l, phi_l, None)?;
        t.advance(&mut r, phi_r, None)?;
        Ok(PosePair {
            dynamic: self.pose(&t.cells(&l), &t.cells(&r), None),
            kinematic: self.kinematic_pose(phi_l, phi_r, None),
        })
    }

    /// Stop-and-stare run of a schedule of (φL, φR) targets (rad): both towers start each
    /// step together, once both are at rest. Returns the tower states after each step.
    pub fn run_schedule(
        &self,
        schedule: &[(f64, f64)],
        mut trace: Option<(&mut Vec<TraceStep>, &mut Vec<TraceStep>)>,
    ) -> Result<Vec<(TowerState, TowerState)>, TowerError> {
        let t = &self.tower;
        let mut l = t.rest_state()?;
        let mut r = l.clone();
        let mut out = Vec::with_capacity(schedule.len());
        for &(pl, pr) in schedule {
            let start = l.t_s.max(r.t_s);
            l.t_s = start;
            r.t_s = start;
            // Identical towers with identical inputs follow identical trajectories (the model is
            // deterministic), so a symmetric step is integrated once.
            let symmetric = pl == pr && l == r;
            match trace.as_mut() {
                Some((tl, tr)) => {
                    let n = tl.len();
                    t.advance(&mut l, pl, Some(tl))?;
                    if symmetric {
                        tr.extend_from_slice(&tl[n..]);
                        r = l.clone();
                    } else {
                        t.advance(&mut r, pr, Some(tr))?;
                    }
                }
                None => {
                    t.advance(&mut l, pl, None)?;
                    if symmetric {
                        r = l.clone();
                    } else {
                        t.advance(&mut r, pr, None)?;
                    }
                }
            }
            out.push((l.clone(), r.clone()));
        }
        Ok(out)
    }

    /// One tower driven stop-and-stare through servo targets (rad): its state after each.
    /// A tower's motion does not depend on the other tower's, so gaits are assembled from
    /// independent runs (and a run shared by both towers or by two gaits is done once).
    pub fn tower_run(&self, targets: &[f64]) -> Result<Vec<TowerState>, TowerError> {
        let mut s = self.tower.rest_state()?;
        targets
            .iter()
            .map(|&phi| {
                self.tower.advance(&mut s, phi, None)?;
                Ok(s.clone())
            })
            .collect()
    }

    /// Both towers' states after each step of a schedule of (φL, φR) targets.
    fn gait_states(
        &self,
        schedule: &[(f64, f64)],
    ) -> Result<Vec<(TowerState, TowerState)>, TowerError> {
        let (left, right): (Vec<f64>, Vec<f64>) = schedule.iter().copied().unzip();
        let l = self.tower_run(&left)?;
        let r = if right == left {
            l.clone()
        } else {
            self.tower_run(&right)?
        };
        Ok(l.into_iter().zip(r).collect())
    }

    /// Table-1 gait, steps 0..=4: the dynamic and kinematic poses after each step.
    pub fn gait(&self, gait: Gait) -> Result<Vec<PosePair>, TowerError> {
        self.gait_prefix(gait, GAIT_STEPS)
    }

    /// The first `steps` steps of a Table-1 gait (plus the rest pose, step 0).
    pub fn gait_prefix(&self, gait: Gait, steps: usize) -> Result<Vec<PosePair>, TowerError> {
        let schedule = &gait.schedule_rad()[..steps.min(GAIT_STEPS)];
        let states = self.gait_states(schedule)?;
        Ok(self.assemble_gait(schedule, &states))
    }

    fn assemble_gait(
        &self,
        schedule: &[(f64, f64)],
        states: &[(TowerState, TowerState)],
    ) -> Vec<PosePair> {
        let mut out = vec![PosePair {
            dynamic: self.rest_pose(),
            kinematic: self.kinematic_pose(0.0, 0.0, None),
        }];
        for (k, (l, r)) in states.iter().enumerate() {
            let prev = out[k];
            let (pl, pr) = schedule[k];
            out.push(PosePair {
                dynamic: self.pose(
                    &self.tower.cells(l),
                    &self.tower.cells(r),
                    Some(&prev.dynamic),
                ),
                kinematic: self.kinematic_pose(pl, pr, Some(&prev.kinematic)),
            });
        }
        out
    }

    /// The dynamic model's pose at the settled rest (step 0 of every gait).
    pub fn rest_pose(&self) -> RobotPose {
        let settled = self
            .tower
            .cells(&self.tower.rest_state().unwrap_or_else(|_| {
                // Unreachable where called: the runs started at the settled rest.
                self.tower.folded_state()
            }));
        self.pose(&settled, &settled, None)
    }

    /// Integrates a stop-and-stare schedule once, keeping every step so that the motion can be
    /// sampled at any instant afterwards (a trace, an animation, a scrub bar).
    pub fn simulate(&self, schedule: &[(f64, f64)]) -> Result<Timeline, TowerError> {
        let (mut left, mut right) = (Vec::new(), Vec::new());
        let states = self.run_schedule(schedule, Some((&mut left, &mut right)))?;
        let duration_s = states.last().map(|(l, r)| l.t_s.max(r.t_s)).unwrap_or(0.0);
        Ok(Timeline {
            left,
            right,
            states,
            duration_s,
        })
    }

    /// Samples a timeline at increasing times, calling `each` with every sample (nothing is
    /// kept: the caller decides what to store).
    pub fn sample_timeline(
        &self,
        timeline: &Timeline,
        times: impl IntoIterator<Item = f64>,
        mut each: impl FnMut(TraceSample),
    ) {
        let (mut il, mut ir) = (0, 0);
        let mut prev: Option<RobotPose> = None;
        for t in times {
            let left = sample_at(&self.tower, &timeline.left, &mut il, t);
            let right = sample_at(&self.tower, &timeline.right, &mut ir, t);
            let pose = self.pose(&left.cells, &right.cells, prev.as_ref());
            prev = Some(pose);
            each(TraceSample {
                t_s: t,
                left,
                right,
                pose,
            });
        }
    }

    /// Dense trace of a schedule sampled every `dt_s` (plus the final instant).
    pub fn trace(
        &self,
        schedule: &[(f64, f64)],
        dt_s: f64,
    ) -> Result<Vec<TraceSample>, TowerError> {
        let timeline = self.simulate(schedule)?;
        let mut rows = Vec::with_capacity(timeline.sample_count(dt_s));
        self.sample_timeline(&timeline, timeline.sample_times(dt_s), |s| rows.push(s));
        Ok(rows)
    }

    /// Back-plate poses on the floor after each of `cycles` crawl cycles of a gait: each cycle
    /// expands through the gait's steps (back feet grip) and contracts as a perfect reversal
    /// (front feet grip), moving the body by the rigid transform rest → expanded front plate.
    pub fn crawl(&self, gait: Gait, cycles: usize) -> Result<Vec<FloorPose>, TowerError> {
        let expanded = self.gait(gait)?[GAIT_STEPS].dynamic;
        Ok(FloorPose::IDENTITY
            .repeated(self.cycle_transform(&expanded), cycles)
            .collect())
    }

    /// Rigid motion of the body over one cycle, in the back plate's frame.
    pub fn cycle_transform(&self, expanded: &RobotPose) -> FloorPose {
        // T = F_exp ∘ F_rest⁻¹ with F_rest a pure translation by the settled rest length along
        // +Y (the contraction returns the body to its settled rest).
        let front = FloorPose {
            x_mm: expanded.solved.centroid_mm[0],
            y_mm: expanded.solved.centroid_mm[1],
            heading_rad: expanded.heading_rad,
        };
        let back_to_rest = FloorPose {
            x_mm: 0.0,
            y_mm: -self.settled_length_mm(),
            heading_rad: 0.0,
        };
        front.compose(&back_to_rest)
    }

    /// D and κ of the current design.
    pub fn metrics(&self) -> Result<DesignMetrics, TowerError> {
        self.evaluate().map(|e| e.metrics)
    }

    /// D and κ of the current design with what happened on the way ([`Evaluation`]).
    pub fn evaluate(&self) -> Result<Evaluation, TowerError> {
        // The forward gait's towers and the left gait's right tower share one schedule.
        let (fwd, left_gait) = (Gait::Forward.schedule_rad(), Gait::Left.schedule_rad());
        let (slow, fast): (Vec<f64>, Vec<f64>) = left_gait.iter().copied().unzip();
        debug_assert!(fwd.iter().map(|p| p.0).eq(fast.iter().copied()));
        let run_fast = self.tower_run(&fast)?;
        let run_slow = self.tower_run(&slow)?;
        let rest = self.tower.rest_state()?;
        let stalled = [&run_fast, &run_slow].iter().any(|run| {
            std::iter::once(&rest)
                .chain(run.iter())
                .zip(run.iter())
                .any(|(before, after)| after.x[0] == before.x[0])
        });
        let snap_ext = snap_height_mm(self.tower.cell()) - self.tower.cell().h1_mm;
        let mut snapped = [None; CELLS_PER_TOWER];
        if let Some(end) = run_fast.last() {
            for (k, s) in snapped.iter_mut().enumerate().take(end.pos) {
                *s = Some(end.frozen_ext_mm[self.tower.order[k]] >= snap_ext);
            }
        }
        let last = |r: &[TowerState]| self.tower.cells(&r[GAIT_STEPS - 1]);
        let forward = self.pose(&last(&run_fast), &last(&run_fast), None);
        let mut loop_open = forward.residual_mm > LOOP_CLOSED_MM;
        let left = run_slow
            .iter()
            .zip(&run_fast)
            .fold(self.rest_pose(), |prev, (l, r)| {
                let p = self.pose(&self.tower.cells(l), &self.tower.cells(r), Some(&prev));
                loop_open |= p.residual_mm > LOOP_CLOSED_MM;
                p
            });
        let psi = left.heading_rad;
        let radius = turning_radius_mm(left.x_mm.hypot(left.y_mm), psi);
        Ok(Evaluation {
            metrics: DesignMetrics {
                forward_mm: forward.y_mm,
                heading_rad: psi,
                radius_mm: radius,
                curvature_per_m: if radius.is_finite() && radius > 0.0 {
                    1000.0 / radius
                } else {
                    0.0
                },
            },
            snapped,
            stalled,
            loop_open,
        })
    }
}

/// Samples a tower's recorded steps at `t`, advancing the cursor `i` (times are increasing).
fn sample_at(tower: &TowerModel, steps: &[TraceStep], i: &mut usize, t: f64) -> TowerSample {
    if steps.is_empty() {
        let rest = tower.rest_state().unwrap_or_else(|_| tower.folded_state());
        return TowerSample {
            t_s: t,
            phi_rad: 0.0,
            y_mm: rest.x[0],
            v_mm_s: 0.0,
            active_cell: tower.order[0] + 1,
            stuck: true,
            torque_nmm: 0.0,
            cells: tower.cells(&rest),
        };
    }
    while *i + 1 < steps.len() && steps[*i + 1].step.t0 <= t {
        *i += 1;
    }
    tower.sample(&steps[*i], t)
}
